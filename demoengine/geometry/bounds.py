"""Axis-aligned bounding boxes under transforms, batched."""

from __future__ import annotations

import numpy as np


def transform_boxes(matrices: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-space boxes of object-space boxes (lows, highs: (N, 3)) under affine
    matrices (N, 4, 4): the centre moves with the matrix and the half extent
    grows by the absolute value of its 3x3 part (Arvo's method), which is the
    tightest axis-aligned box around the transformed box."""
    m = np.asarray(matrices, dtype=np.float64)
    lows, highs = np.asarray(lows, dtype=np.float64), np.asarray(highs, dtype=np.float64)
    centre = (lows + highs) * 0.5
    extent = (highs - lows) * 0.5
    linear = m[:, :3, :3]
    world_centre = np.einsum("nij,nj->ni", linear, centre) + m[:, :3, 3]
    world_extent = np.einsum("nij,nj->ni", np.abs(linear), extent)
    return world_centre - world_extent, world_centre + world_extent
