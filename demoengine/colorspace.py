"""The sRGB transfer function (IEC 61966-2-1) in NumPy, for the few colours
the CPU converts itself (clear colours of sRGB targets, layered textures
that the GPU cannot decode)."""

from __future__ import annotations

import numpy as np


def srgb_encode(linear) -> np.ndarray:
    """sRGB-encoded values in [0, 1] of linear values (clamped to [0, 1] first)."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded) -> np.ndarray:
    """Linear values of sRGB-encoded values in [0, 1]."""
    x = np.asarray(encoded, dtype=np.float64)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))
