"""Time Machine's dynamic bump on the CPU, and its fast path's texture: a
height field grown by time (height x growth x time) and its normals from
central differences (the GPU's ``shaders/aging/dynamic_bump.glsl`` does the
same per pixel), and the surround map, each texel holding its four
neighbours' values so one fetch gives both slopes."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError

WRAPS = ("repeat", "clamp")


def _neighbours(field: np.ndarray, wrap: str) -> tuple[np.ndarray, ...]:
    """(left, right, lower, upper) of every texel of ``field`` (rows, columns): rows run down
    the texture's v (row 0 at v = 0), columns along u."""
    if wrap not in WRAPS:
        raise ConfigError(f"surround wrap {wrap!r} is not one of {WRAPS}")
    mode = "wrap" if wrap == "repeat" else "edge"
    padded = np.pad(field, 1, mode=mode)
    return padded[1:-1, :-2], padded[1:-1, 2:], padded[:-2, 1:-1], padded[2:, 1:-1]


def surround_map(field: np.ndarray, wrap: str = "repeat") -> np.ndarray:
    """The surround map of ``field`` (rows, columns; values 0..1, typically
    height x growth): (rows, columns, 4) of the left, right, lower and upper
    neighbours, as the texture's sampler wraps (``repeat`` or ``clamp``)."""
    field = np.asarray(field, dtype=np.float64)
    if field.ndim != 2:
        raise ConfigError(f"a surround map is made from one channel (rows, columns), not {field.shape}")
    return np.stack(_neighbours(field, wrap), axis=-1)


def bump_normals(height: np.ndarray, growth: np.ndarray, time: float, scale: float,
                 wrap: str = "repeat") -> np.ndarray:
    """Tangent-space normals (rows, columns, 3) of height x growth x time x
    scale (texture-coordinate units) from central differences a texel apart."""
    field = np.asarray(height, np.float64) * np.asarray(growth, np.float64)
    left, right, lower, upper = _neighbours(field, wrap)
    rows, columns = field.shape
    slope_u = (right - left) * time * scale / (2.0 / columns)
    slope_v = (upper - lower) * time * scale / (2.0 / rows)
    normal = np.stack([-slope_u, -slope_v, np.ones_like(field)], axis=-1)
    return normal / np.linalg.norm(normal, axis=-1, keepdims=True)
