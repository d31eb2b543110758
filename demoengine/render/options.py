"""A view's options as dataclasses: every field declared once with its
default, unit and range (Filament's Options.h, through
:func:`demoengine.params.param_field`), and checked on creation."""

from __future__ import annotations

from dataclasses import dataclass

from ..params import check_fields, param_field


@dataclass
class ShadowOptions:
    """Shadow mapping for a view (per-light map size and filter are in the
    light's :class:`~demoengine.scene.light.ShadowSettings`)."""

    enabled: bool = param_field("bool", True, doc="draw shadow maps for lights that cast shadows")
    distance: float = param_field("float", 40.0, unit="m", range=(0.1, 1e5),
                                  doc="how far from the camera a directional light's map reaches")
    stable: bool = param_field("bool", True,
                               doc="snap directional maps to texels so edges do not shimmer as the camera moves")

    def __post_init__(self):
        check_fields(self)


@dataclass
class AmbientOptions:
    """A sky-and-ground hemisphere of ambient light, in linear RGB radiance."""

    sky_color: tuple[float, float, float] = param_field("color3", (0.30, 0.34, 0.42), range=(0.0, 1e6),
                                                        doc="radiance from straight above")
    ground_color: tuple[float, float, float] = param_field("color3", (0.10, 0.09, 0.08), range=(0.0, 1e6),
                                                           doc="radiance from straight below")

    def __post_init__(self):
        check_fields(self)


@dataclass
class TessellationOptions:
    """How subdivision surfaces are drawn: their limit surface tessellated
    each frame to what the camera sees (render/subdivision.py), in every
    pass of the frame at the camera's levels."""

    pixels_per_segment: float = param_field("float", 8.0, unit="px", range=(0.25, 1e4),
                                            doc="how long a tessellated edge may be on screen")
    max_error: float | None = param_field("float", 0.5, unit="px", range=(0.01, 1e4), optional=True,
                                          doc="how far the triangles may stray from the limit surface on screen "
                                              "(None: the length rule alone)")
    level: int | None = param_field("int", None, range=(0, 5), optional=True, animatable=False,
                                    doc="a fixed tessellation: every control edge cut into 2^level segments, as "
                                        "uniform refinement would (None: adaptive to the screen)")
    method: str = param_field("enum", "auto", choices=("auto", "gpu", "cpu"), animatable=False,
                              doc="tessellate in the GPU's tessellation stages, or on the CPU and draw the "
                                  "triangles (auto: the GPU where it can; on a software rasterizer the CPU for "
                                  "frames of under 100,000 triangles, which it draws sooner)")

    def __post_init__(self):
        check_fields(self)
