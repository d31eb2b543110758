"""Frustum culling of many boxes in one vectorized test."""

from __future__ import annotations

import numpy as np


def frustum_planes(view_projection: np.ndarray) -> np.ndarray:
    """The six planes (left, right, bottom, top, near, far) of a GL clip
    space, as (6, 4) rows (a, b, c, d) with unit normals pointing inwards:
    a point p is inside a plane when a*x + b*y + c*z + d >= 0
    (Gribb and Hartmann's extraction from the matrix rows)."""
    m = np.asarray(view_projection, dtype=np.float64)
    planes = m[3] + _PLANE_SIGNS * m[_PLANE_ROWS]  # the rows w + x, w - x, w + y, w - y, w + z, w - z
    length = np.sqrt((planes[:, :3] ** 2).sum(axis=1, keepdims=True))
    return planes / np.where(length > 0, length, 1.0)


_PLANE_ROWS = np.array([0, 0, 1, 1, 2, 2])
_PLANE_SIGNS = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])[:, None]


def boxes_in_frustum(planes: np.ndarray, lows: np.ndarray, highs: np.ndarray) -> np.ndarray:
    """Which axis-aligned boxes (lows, highs: (N, 3)) may be visible: False
    only for boxes wholly outside some plane, so no visible box is culled
    (a box near a frustum corner can be kept though outside)."""
    centre = (np.asarray(lows, dtype=np.float64) + highs) * 0.5
    extent = (np.asarray(highs, dtype=np.float64) - lows) * 0.5
    return centred_in_frustum(planes, centre, extent)


def centred_in_frustum(planes: np.ndarray, centres: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """:func:`boxes_in_frustum` of boxes given by their centres and half extents (N, 3), for callers that
    keep them (the static chunks' members, whose boxes do not move)."""
    distance = centres @ planes[:, :3].T + planes[:, 3]          # (N, 6)
    reach = extents @ np.abs(planes[:, :3]).T                    # (N, 6)
    return np.all(distance + reach >= 0.0, axis=1)


def cull(planes: np.ndarray, lows: np.ndarray, highs: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Which of the ``candidates`` (a mask over the boxes) may be visible: the frustum test run on them
    alone (the rows merged into static chunks, and hidden ones, are most of a large static scene)."""
    rows = np.flatnonzero(candidates)
    kept = np.zeros(len(candidates), dtype=bool)
    kept[rows[boxes_in_frustum(planes, lows[rows], highs[rows])]] = True
    return kept
