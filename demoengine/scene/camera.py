"""Cameras: the projection, and the physical lens that depth of field needs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..geometry import transforms


@dataclass
class Camera:
    """A perspective or orthographic camera looking down its node's -Z.

    Perspective: ``fov_y`` (radians), ``aspect`` (None: the viewport's),
    ``near`` and ``far`` in metres (``far`` None: infinitely far, as glTF
    allows). Orthographic: ``xmag`` and ``ymag`` are half the view's width and
    height in metres. The lens, for depth of field: ``sensor_height`` (metres,
    35 mm film's 24 mm by default) ties ``fov_y`` to the focal length;
    ``f_number`` is the aperture's f-stop and ``focus_distance`` the distance
    in focus, in metres.
    """

    projection: str = "perspective"
    fov_y: float = math.radians(45.0)
    aspect: float | None = None
    near: float = 0.1
    far: float | None = 1000.0
    xmag: float = 1.0
    ymag: float = 1.0
    sensor_height: float = 0.024
    f_number: float = 2.8
    focus_distance: float = 10.0
    name: str = ""
    extras: dict = field(default_factory=dict)
    extensions: dict = field(default_factory=dict)

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError when a field is out of range."""
        if self.projection not in ("perspective", "orthographic"):
            raise ConfigError(f"camera projection {self.projection!r} is not perspective or orthographic")
        if not 0 < self.fov_y < math.pi:
            raise ConfigError(f"camera fov_y {self.fov_y} rad is outside (0, pi)")
        near_ok = self.near >= 0 if self.projection == "orthographic" else self.near > 0
        if not near_ok or (self.far is not None and self.far <= self.near):
            raise ConfigError(f"camera near {self.near} and far {self.far} need 0 < near < far "
                              "(0 <= near for orthographic cameras)")
        if self.aspect is not None and self.aspect <= 0:
            raise ConfigError(f"camera aspect {self.aspect} must be positive")
        if self.f_number <= 0 or self.focus_distance <= 0 or self.sensor_height <= 0:
            raise ConfigError("camera f_number, focus_distance and sensor_height must be positive")

    @property
    def focal_length(self) -> float:
        """Focal length in metres, from the field of view and sensor height."""
        return self.sensor_height / (2.0 * math.tan(self.fov_y / 2.0))

    @focal_length.setter
    def focal_length(self, value: float) -> None:
        if value <= 0:
            raise ConfigError(f"focal length {value} must be positive")
        self.fov_y = 2.0 * math.atan(self.sensor_height / (2.0 * value))

    @property
    def aperture(self) -> float:
        """The aperture's diameter in metres: focal length / f-number."""
        return self.focal_length / self.f_number

    def projection_matrix(self, aspect: float | None = None) -> np.ndarray:
        """The projection (float32) for ``aspect`` (the camera's own if it has one)."""
        self.validate()
        aspect = self.aspect or aspect or 1.0
        if self.projection == "orthographic":
            far = self.far if self.far is not None else 1000.0
            return transforms.orthographic(-self.xmag, self.xmag, -self.ymag, self.ymag, self.near, far)
        if self.far is None:
            f = 1.0 / math.tan(self.fov_y / 2.0)
            m = np.zeros((4, 4), dtype=np.float32)
            m[0, 0], m[1, 1] = f / aspect, f
            m[2, 2], m[2, 3], m[3, 2] = -1.0, -2.0 * self.near, -1.0
            return m
        return transforms.perspective(self.fov_y, aspect, self.near, self.far)
