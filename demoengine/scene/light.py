"""Punctual lights in KHR_lights_punctual's terms, with shadow settings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from ..params import check_fields, param_field

LIGHT_KINDS = ("directional", "point", "spot")
MAX_SHADOW_MAP_SIZE = 4096
MAX_SHADOW_SAMPLES = 16


@dataclass
class ShadowSettings:
    """How a light's shadow map is made and filtered.

    ``map_size``: texels a side (16 to 4096). ``samples``: percentage-closer
    filter taps (1 to 16), jittered and rotated per pixel. ``radius``: the
    filter radius in shadow-map texels (0 for a hard edge). ``normal_bias``:
    how far, in shadow-map texels, a receiver is pushed along its normal
    before the lookup, against acne.
    """

    map_size: int = param_field("int", 2048, unit="texels", range=(16, MAX_SHADOW_MAP_SIZE), animatable=False)
    samples: int = param_field("int", 8, range=(1, MAX_SHADOW_SAMPLES), doc="filter taps")
    radius: float = param_field("float", 1.5, unit="texels", range=(0.0, 1e3), doc="filter radius")
    normal_bias: float = param_field("float", 1.0, unit="texels", range=(0.0, 1e3),
                                     doc="how far a receiver moves along its normal before the lookup")

    def __post_init__(self):
        check_fields(self, "shadow settings")


@dataclass
class Light:
    """A light at its node, shining down the node's -Z (directional and spot).

    ``intensity`` is in lux (lm/m^2) for directional lights and candela
    (lm/sr) for point and spot lights, as KHR_lights_punctual defines;
    ``color`` is linear RGB. ``range`` (metres, None: infinite) is where a
    point or spot light's influence ends. Spot cones are half-angles in
    radians, ``0 <= inner < outer <= pi/2``. Directional and spot lights can
    cast shadows. A spot light's ``mask`` (a TextureRef of a 2D texture)
    is projected through its cone, multiplying its light: the image as the
    light sees it looking down its -Z, its top towards the node's +Y, its
    edges at the outer cone (Time Machine's spotlight mask).
    """

    kind: str = param_field("enum", "directional", choices=LIGHT_KINDS, animatable=False)
    color: tuple[float, float, float] = param_field("color3", (1.0, 1.0, 1.0), range=(0.0, 1e6), doc="linear RGB")
    intensity: float = param_field("float", 1.0, unit="lx or cd", range=(0.0, 1e12))
    range: float | None = param_field("float", None, unit="m", range=(1e-9, 1e12), optional=True,
                                      doc="where a point or spot light's influence ends (None: infinite)")
    inner_cone_angle: float = param_field("float", 0.0, unit="rad", range=(0.0, math.pi / 2))
    outer_cone_angle: float = param_field("float", math.pi / 4.0, unit="rad", range=(0.0, math.pi / 2))
    cast_shadows: bool = param_field("bool", False, animatable=False)
    shadow: ShadowSettings = field(default_factory=ShadowSettings)
    mask: object = None  # a TextureRef projected through a spot light's cone, or None
    name: str = ""
    extras: dict = field(default_factory=dict)
    extensions: dict = field(default_factory=dict)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError when a field is outside its declaration or the cone is empty."""
        where = f"light {self.name!r}"
        check_fields(self, where)
        if not self.inner_cone_angle < self.outer_cone_angle:
            raise ConfigError(f"spot cone angles inner {self.inner_cone_angle} and outer "
                              f"{self.outer_cone_angle} need 0 <= inner < outer <= pi/2", where=where)
        if self.mask is not None and (self.kind != "spot" or getattr(self.mask, "texture", None) is None
                                      or self.mask.texture.kind != "2d"):
            raise ConfigError("a light's mask is a TextureRef of a 2D texture, projected through a spot light's "
                              "cone", where=where, hint="give a spot light TextureRef(Texture(image)), or no mask")
        if self.cast_shadows and self.kind == "point":
            raise ConfigError("point lights cannot cast shadows yet (they need cube shadow maps)", where=where,
                              hint="use a spot light, or set cast_shadows=False")
