"""Punctual lights in KHR_lights_punctual's terms, with shadow settings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ConfigError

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

    map_size: int = 2048
    samples: int = 8
    radius: float = 1.5
    normal_bias: float = 1.0

    def __post_init__(self):
        if not 16 <= int(self.map_size) <= MAX_SHADOW_MAP_SIZE:
            raise ConfigError(f"shadow map size {self.map_size} is outside 16..{MAX_SHADOW_MAP_SIZE}")
        if not 1 <= int(self.samples) <= MAX_SHADOW_SAMPLES:
            raise ConfigError(f"shadow samples {self.samples} is outside 1..{MAX_SHADOW_SAMPLES}")
        if self.radius < 0 or self.normal_bias < 0:
            raise ConfigError("shadow radius and normal_bias must not be negative")


@dataclass
class Light:
    """A light at its node, shining down the node's -Z (directional and spot).

    ``intensity`` is in lux (lm/m^2) for directional lights and candela
    (lm/sr) for point and spot lights, as KHR_lights_punctual defines;
    ``color`` is linear RGB. ``range`` (metres, None: infinite) is where a
    point or spot light's influence ends. Spot cones are half-angles in
    radians, ``0 <= inner < outer <= pi/2``. Directional and spot lights can
    cast shadows.
    """

    kind: str = "directional"
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    range: float | None = None
    inner_cone_angle: float = 0.0
    outer_cone_angle: float = math.pi / 4.0
    cast_shadows: bool = False
    shadow: ShadowSettings = field(default_factory=ShadowSettings)
    name: str = ""
    extras: dict = field(default_factory=dict)
    extensions: dict = field(default_factory=dict)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError when a field is out of range."""
        if self.kind not in LIGHT_KINDS:
            raise ConfigError(f"light kind {self.kind!r} is not one of {LIGHT_KINDS}")
        if self.intensity < 0 or (self.range is not None and self.range <= 0):
            raise ConfigError("light intensity must not be negative and range must be positive")
        if not 0 <= self.inner_cone_angle < self.outer_cone_angle <= math.pi / 2:
            raise ConfigError(f"spot cone angles inner {self.inner_cone_angle} and outer "
                              f"{self.outer_cone_angle} need 0 <= inner < outer <= pi/2")
        if self.cast_shadows and self.kind == "point":
            raise ConfigError("point lights cannot cast shadows yet (they need cube shadow maps)",
                              hint="use a spot light, or set cast_shadows=False")
