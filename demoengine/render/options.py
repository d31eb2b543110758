"""Effect options as dataclasses: every field has a default, a unit and a
range, declared once (Filament's Options.h), and checked on creation."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from ..errors import ConfigError


def option(default, *, unit: str = "", range: tuple[float, float] | None = None, doc: str = ""):
    """A dataclass field with its unit, range and description."""
    return field(default=default, metadata={"unit": unit, "range": range, "doc": doc})


def validate_options(options) -> None:
    """Raise ConfigError for any field outside its declared range."""
    for f in fields(options):
        bounds = f.metadata.get("range")
        value = getattr(options, f.name)
        if bounds is None or value is None:
            continue
        values = value if isinstance(value, (tuple, list)) else (value,)
        if any(not bounds[0] <= v <= bounds[1] for v in values):
            unit = f" {f.metadata['unit']}" if f.metadata.get("unit") else ""
            raise ConfigError(f"{type(options).__name__}.{f.name} = {value!r} is outside "
                              f"{bounds[0]}..{bounds[1]}{unit}")


@dataclass
class ShadowOptions:
    """Shadow mapping for a view (per-light map size and filter are in the
    light's :class:`~demoengine.scene.light.ShadowSettings`)."""

    enabled: bool = option(True, doc="draw shadow maps for lights that cast shadows")
    distance: float = option(40.0, unit="m", range=(0.1, 1e5),
                             doc="how far from the camera a directional light's map reaches")
    stable: bool = option(True, doc="snap directional maps to texels so edges do not shimmer as the camera moves")

    def __post_init__(self):
        validate_options(self)


@dataclass
class AmbientOptions:
    """A sky-and-ground hemisphere of ambient light, in linear RGB radiance."""

    sky_color: tuple[float, float, float] = option((0.30, 0.34, 0.42), range=(0.0, 1e6),
                                                   doc="radiance from straight above")
    ground_color: tuple[float, float, float] = option((0.10, 0.09, 0.08), range=(0.0, 1e6),
                                                      doc="radiance from straight below")

    def __post_init__(self):
        validate_options(self)
