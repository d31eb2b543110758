"""Curvature per vertex, for shading that depends on how fast a surface
bends (pre-integrated skin reads it as the ``_CURVATURE`` attribute)."""

from __future__ import annotations

import numpy as np


def vertex_curvature(positions: np.ndarray, normals: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Each vertex's mean absolute normal curvature over its edges, in 1 /
    position units: along edge (i, j) the normal curvature is
    (n_j - n_i) . (p_j - p_i) / |p_j - p_i|^2, which is exactly 1/r on a
    sphere of radius r and 0 on a plane. Vertices on no edge get 0."""
    positions = np.asarray(positions, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    triangles = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    i, j = edges[:, 0], edges[:, 1]
    step = positions[j] - positions[i]
    length2 = np.einsum("ij,ij->i", step, step)
    valid = length2 > 0
    curvature = np.abs(np.einsum("ij,ij->i", normals[j] - normals[i], step)[valid]) / length2[valid]
    total = np.bincount(i[valid], curvature, len(positions)) + np.bincount(j[valid], curvature, len(positions))
    count = np.bincount(i[valid], minlength=len(positions)) + np.bincount(j[valid], minlength=len(positions))
    return np.divide(total, count, out=np.zeros(len(positions)), where=count > 0).astype(np.float32)
