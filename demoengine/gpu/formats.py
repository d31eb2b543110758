"""Texture formats by name, and how NumPy arrays map onto them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

_GL_SRGB8 = 0x8C41
_GL_SRGB8_ALPHA8 = 0x8C43


@dataclass(frozen=True)
class TextureFormat:
    """A texel format: component count, moderngl dtype, the NumPy dtype of its
    data, and the GL internal format when moderngl's default is not the one
    wanted (sRGB)."""

    name: str
    components: int
    dtype: str
    numpy: np.dtype
    internal_format: int | None = None
    srgb: bool = False
    depth: bool = False

    @property
    def bytes_per_texel(self) -> int:
        """Bytes of one texel in client memory."""
        return self.components * self.numpy.itemsize


def _formats() -> dict[str, TextureFormat]:
    table = {}
    for prefix, n in (("r", 1), ("rg", 2), ("rgb", 3), ("rgba", 4)):
        table[f"{prefix}8"] = TextureFormat(f"{prefix}8", n, "f1", np.dtype(np.uint8))
        table[f"{prefix}16f"] = TextureFormat(f"{prefix}16f", n, "f2", np.dtype(np.float16))
        table[f"{prefix}32f"] = TextureFormat(f"{prefix}32f", n, "f4", np.dtype(np.float32))
    table["srgb8"] = TextureFormat("srgb8", 3, "f1", np.dtype(np.uint8), _GL_SRGB8, srgb=True)
    table["srgba8"] = TextureFormat("srgba8", 4, "f1", np.dtype(np.uint8), _GL_SRGB8_ALPHA8, srgb=True)
    table["depth24"] = TextureFormat("depth24", 1, "f4", np.dtype(np.float32), depth=True)
    return table


FORMATS = _formats()

_BY_DTYPE = {np.dtype(np.uint8): "8", np.dtype(np.float16): "16f", np.dtype(np.float32): "32f"}
_PREFIX = {1: "r", 2: "rg", 3: "rgb", 4: "rgba"}


def texture_format(name: str) -> TextureFormat:
    """Look up a format by name (``"rgba8"``, ``"srgba8"``, ``"rgba16f"``, ``"depth24"``...)."""
    try:
        return FORMATS[name]
    except KeyError:
        raise ConfigError(f"unknown texture format {name!r}",
                          hint="one of: " + ", ".join(sorted(FORMATS))) from None


def split_channels(array: np.ndarray, image_dims: int) -> tuple[tuple[int, ...], int]:
    """Split an image array's shape into (image shape, components): the last
    axis is the channel axis when the array has one more axis than an image."""
    if array.ndim == image_dims:
        return tuple(array.shape), 1
    if array.ndim == image_dims + 1 and 1 <= array.shape[-1] <= 4:
        return tuple(array.shape[:-1]), int(array.shape[-1])
    raise ConfigError(f"an image array of shape {array.shape} is not {image_dims}-dimensional "
                      "with 1 to 4 channels",
                      hint="give shape (rows, columns) or (rows, columns, channels)")


def format_for_array(array: np.ndarray, image_dims: int, *, srgb: bool = False) -> TextureFormat:
    """The format that holds ``array`` without conversion: uint8 to 8-bit
    (sRGB when asked), float16 to 16-bit float, float32 and float64 to 32-bit float."""
    _, components = split_channels(array, image_dims)
    dtype = np.dtype(np.float32) if array.dtype == np.float64 else array.dtype
    suffix = _BY_DTYPE.get(dtype)
    if suffix is None:
        raise ConfigError(f"cannot make a texture from {array.dtype} data",
                          hint="give uint8, float16 or float32 data")
    if srgb:
        if suffix != "8" or components not in (3, 4):
            raise ConfigError("sRGB textures hold 8-bit RGB or RGBA data",
                              hint="give a uint8 array with 3 or 4 channels, or srgb=False")
        return FORMATS["srgb8" if components == 3 else "srgba8"]
    return FORMATS[_PREFIX[components] + suffix]


def convert_for_format(array: np.ndarray, fmt: TextureFormat, image_dims: int) -> np.ndarray:
    """Cast ``array`` to the client dtype of ``fmt``, refusing casts that would
    silently rescale (float to 8-bit) or drop channels."""
    _, components = split_channels(array, image_dims)
    if components != fmt.components:
        raise ConfigError(f"format {fmt.name} has {fmt.components} channels, the array has {components}")
    if fmt.numpy == np.uint8 and array.dtype != np.uint8:
        raise ConfigError(f"format {fmt.name} takes uint8 data, got {array.dtype}",
                          hint="scale to 0..255 and cast to uint8 first, or use a float format")
    if fmt.numpy != np.uint8 and array.dtype.kind not in "fiu":
        raise ConfigError(f"format {fmt.name} takes numeric data, got {array.dtype}")
    return np.ascontiguousarray(array, dtype=fmt.numpy)
