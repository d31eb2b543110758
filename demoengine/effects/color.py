"""Colour matrices after Haeberli's "Matrix Operations for Image Processing"
(1993): hue rotation about the grey axis, saturation in the plane across it,
brightness about black, contrast about mid-grey; composed on the CPU into
one 4x4 matrix and applied per pixel as three dot products (the offset in
the fourth column), on display values after the sRGB encoding."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..gpu import FullscreenPass, RenderTarget, Texture2D
from ..params import check_fields, param_field
from ..render.post import PostContext, PostPass

#: Haeberli's luminance weights for linear RGB.
LUMINANCE = np.array([0.3086, 0.6094, 0.0820])


def hue_rotation(angle: float) -> np.ndarray:
    """Rotation by ``angle`` radians about the grey axis (1, 1, 1)."""
    axis = np.ones(3) / np.sqrt(3.0)
    c, s = np.cos(angle), np.sin(angle)
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    m = np.eye(4)
    m[:3, :3] = c * np.eye(3) + s * cross + (1 - c) * np.outer(axis, axis)
    return m


def saturation(amount: float) -> np.ndarray:
    """Scale in the plane perpendicular to grey, keeping luminance: 0 turns
    every colour into its luminance, 1 changes nothing."""
    m = np.eye(4)
    m[:3, :3] = (1 - amount) * np.tile(LUMINANCE, (3, 1)) + amount * np.eye(3)
    return m


def brightness(amount: float) -> np.ndarray:
    """Scale about black."""
    return np.diag([amount, amount, amount, 1.0])


def contrast(amount: float) -> np.ndarray:
    """Scale about mid-grey (0.5, 0.5, 0.5)."""
    m = np.diag([amount, amount, amount, 1.0])
    m[:3, 3] = 0.5 * (1 - amount)
    return m


@dataclass
class ColorMatrixOptions:
    """A colour grade; every field is animatable (``grade.options.saturation``)."""

    hue: float = param_field("float", 0.0, unit="rad", range=(-np.pi * 4, np.pi * 4), doc="rotation about the grey axis")
    saturation: float = param_field("float", 1.0, range=(0.0, 4.0), doc="0 grey, 1 unchanged")
    brightness: float = param_field("float", 1.0, range=(0.0, 4.0), doc="scale about black")
    contrast: float = param_field("float", 1.0, range=(0.0, 4.0), doc="scale about mid-grey")

    def __post_init__(self):
        check_fields(self)


def color_matrix(options: ColorMatrixOptions) -> np.ndarray:
    """The 4x4 matrix of a grade: hue first, then saturation, brightness, contrast."""
    return (contrast(options.contrast) @ brightness(options.brightness) @ saturation(options.saturation)
            @ hue_rotation(options.hue))


class ColorMatrix(PostPass):
    """The grade as a display-stage pass: each output channel is one dot
    product of a matrix row with (r, g, b, 1), clamped to [0, 1]."""

    stage = "display"
    effect = "color_matrix"
    options_type = ColorMatrixOptions

    def __init__(self, device, options: ColorMatrixOptions | None = None):
        self.options = options or ColorMatrixOptions()
        self._pass = FullscreenPass(device, "post/color_matrix.frag.glsl")
        self._rows: tuple = (None, None)  # (the grade's values, its matrix's three rows)

    def apply(self, context: PostContext, source: Texture2D, destination: RenderTarget) -> None:
        """Grade ``source`` into ``destination`` (the matrix composed again only when the grade changed)."""
        options = self.options
        check_fields(options)
        grade = (options.hue, options.saturation, options.brightness, options.contrast)
        if self._rows[0] != grade:
            self._rows = (grade, color_matrix(options)[:3].astype(np.float32))
        self._pass.draw(destination, textures={"u_color": source}, params={"u_rows": self._rows[1]})

    def release(self) -> None:
        """Free the pass's vertex array."""
        self._pass.release()
