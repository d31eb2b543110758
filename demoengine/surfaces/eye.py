"""An eye's surface: iris, pupil and sclera drawn by the angle from the
gaze, under a cornea that reflects the environment sharply. Its shading
code is ``shaders/surfaces/eye.glsl``."""

from __future__ import annotations

from ..params import Param
from .registry import register_surface
from .surface import Surface

EYE = register_surface(Surface(
    "eye", "surfaces/eye.glsl",
    doc="An eyeball whose v texture coordinate is the angle from the gaze over pi: iris, pupil, sclera, "
        "and a clear cornea reflecting the environment and the lights.",
    params=(
        Param("iris_color", "color3", (0.12, 0.32, 0.45), range=(0.0, 1.0), per_instance=True,
              doc="the iris's albedo, linear RGB"),
        Param("sclera_color", "color3", (0.78, 0.75, 0.72), range=(0.0, 1.0), doc="the white of the eye"),
        Param("iris_angle", "float", 0.62, unit="rad", range=(0.05, 1.5),
              doc="the iris's edge, as the angle from the gaze"),
        Param("pupil_angle", "float", 0.24, unit="rad", range=(0.01, 1.0),
              doc="the pupil's edge (dilation), as the angle from the gaze"),
        Param("cornea_roughness", "float", 0.06, range=(0.0, 1.0), doc="how sharp the cornea's highlight is"),
    ),
    base_color="iris_color",
))
