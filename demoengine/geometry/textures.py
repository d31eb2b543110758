"""Procedural textures from fixed parameters (the demos ship no image files)."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError


def checkerboard(size: int = 256, squares: int = 8, color_a=(230, 230, 230, 255),
                 color_b=(40, 40, 40, 255)) -> np.ndarray:
    """A (size, size, 4) uint8 checkerboard of ``squares`` x ``squares`` cells,
    the top-left cell in ``color_a``. Colours are 8-bit sRGB RGBA."""
    if size < 1 or squares < 1 or size % squares:
        raise ConfigError(f"checkerboard of {size} texels cannot hold {squares} equal squares",
                          hint="make size a multiple of squares")
    cell = size // squares
    index = (np.arange(size) // cell)
    parity = (index[:, None] + index[None, :]) % 2
    return np.where(parity[..., None] == 0, np.asarray(color_a, np.uint8), np.asarray(color_b, np.uint8))
