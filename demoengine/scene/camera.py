"""Cameras: the projection, and the physical lens that depth of field needs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..errors import ConfigError
from ..geometry import transforms
from ..params import Param, check_fields, param_field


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

    projection: str = param_field("enum", "perspective", choices=("perspective", "orthographic"), animatable=False)
    fov_y: float = param_field("float", math.radians(45.0), unit="rad", range=(1e-6, math.pi - 1e-6),
                               doc="vertical field of view")
    aspect: float | None = param_field("float", None, range=(1e-6, 1e6), optional=True,
                                       doc="width / height (None: the viewport's)")
    near: float = param_field("float", 0.1, unit="m", range=(0.0, 1e12), doc="near plane")
    far: float | None = param_field("float", 1000.0, unit="m", range=(0.0, 1e12), optional=True,
                                    doc="far plane (None: infinitely far)")
    xmag: float = param_field("float", 1.0, unit="m", range=(1e-9, 1e12), doc="orthographic half width")
    ymag: float = param_field("float", 1.0, unit="m", range=(1e-9, 1e12), doc="orthographic half height")
    sensor_height: float = param_field("float", 0.024, unit="m", range=(1e-6, 10.0))
    f_number: float = param_field("float", 2.8, range=(1e-3, 1e6), doc="the aperture's f-stop")
    focus_distance: float = param_field("float", 10.0, unit="m", range=(1e-6, 1e12), doc="distance in focus")
    name: str = ""
    extras: dict = field(default_factory=dict)
    extensions: dict = field(default_factory=dict)

    DERIVED_PARAMS: ClassVar[dict] = {"focal_length": Param(
        "focal_length", "float", 0.05, unit="m", range=(1e-6, 1e3), doc="sets fov_y through sensor_height")}

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ConfigError when a field is outside its declaration or the planes disagree."""
        check_fields(self, f"camera {self.name!r}")
        if (self.projection == "perspective" and self.near <= 0) or (self.far is not None and self.far <= self.near):
            raise ConfigError(f"camera near {self.near} and far {self.far} need 0 < near < far "
                              "(0 <= near for orthographic cameras)", where=f"camera {self.name!r}")

    @property
    def focal_length(self) -> float:
        """Focal length in metres, from the field of view and sensor height."""
        return self.sensor_height / (2.0 * math.tan(self.fov_y / 2.0))

    @focal_length.setter
    def focal_length(self, value: float) -> None:
        if not value > 0:
            raise ConfigError(f"focal length {value} must be positive", where=f"camera {self.name!r}")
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
