"""The surfaces materials can name."""

from __future__ import annotations

from ..errors import ConfigError
from .surface import Surface

_SURFACES: dict[str, Surface] = {}


def register_surface(surface: Surface) -> Surface:
    """Make a surface available to materials by its name (replacing one of the same name)."""
    _SURFACES[surface.name] = surface
    return surface


def find_surface(name: str) -> Surface | None:
    """The registered surface called ``name``, or None."""
    return _SURFACES.get(name)


def get_surface(name: str) -> Surface:
    """The registered surface called ``name``."""
    surface = _SURFACES.get(name)
    if surface is None:
        raise ConfigError(f"no surface called {name!r}", hint="surfaces: " + ", ".join(sorted(_SURFACES)))
    return surface


def surface_names() -> list[str]:
    """Names of every registered surface."""
    return sorted(_SURFACES)
