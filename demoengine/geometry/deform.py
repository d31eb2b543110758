"""Deformation on the CPU in NumPy, as glTF defines it: morph targets first,
then matrix-palette skinning. This is the reference the GPU path is tested
against, and what exporting a baked pose or skinning a subdivision control
mesh on the CPU uses.

Skinning is the seed's "accumulated matrix" form: per vertex the weighted
joint matrices are summed first, then position, normal and tangent are
transformed once by the sum (normals by its cofactor, which stays right
under non-uniform scale).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError


def morph(base: np.ndarray, deltas: Sequence[np.ndarray | None], weights) -> np.ndarray:
    """``base`` (N, 3) plus each target's deltas (N, 3) times its weight; a
    target without deltas for this attribute (None) adds nothing."""
    result = np.array(base, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64).reshape(-1)
    if len(weights) != len(deltas):
        raise ConfigError(f"{len(weights)} morph weights for {len(deltas)} targets")
    for weight, delta in zip(weights.tolist(), deltas):
        if delta is not None and weight != 0.0:
            result += weight * np.asarray(delta, dtype=np.float64)
    return result


def skin_matrices(joint_worlds: np.ndarray, inverse_binds: np.ndarray, node_world: np.ndarray) -> np.ndarray:
    """The joint matrices (J, 4, 4) of a skin in its mesh node's space:
    ``inverse(node world) @ joint world @ inverse bind`` (glTF's definition,
    so that the node's own transform, applied after skinning, cancels)."""
    return np.linalg.inv(np.asarray(node_world, dtype=np.float64)) @ np.asarray(joint_worlds, np.float64) \
        @ np.asarray(inverse_binds, np.float64)


def cofactor(linear: np.ndarray) -> np.ndarray:
    """The cofactor matrices (..., 3, 3) of linear maps (..., 3, 3), sign
    corrected: the inverse transpose times the absolute determinant, so
    they carry normals the right way, and are defined when singular."""
    c0, c1, c2 = linear[..., :, 0], linear[..., :, 1], linear[..., :, 2]
    result = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=-1)
    det = np.einsum("...i,...i->...", c0, result[..., :, 0])
    return result * np.where(det < 0, -1.0, 1.0)[..., None, None]


def skin(positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, matrices: np.ndarray, *,
         normals: np.ndarray | None = None, tangents: np.ndarray | None = None):
    """Accumulated-matrix skinning: per vertex ``S = sum_k weights[k] *
    matrices[joints[k]]`` (joints and weights (N, K), any K), then the
    position by S, the normal by S's cofactor and the tangent's direction by
    S, both normalized (a tangent's w, its handedness, is kept). Returns
    (positions, normals, tangents), None where none was given."""
    joints = np.asarray(joints, dtype=np.int64)
    weights = np.asarray(weights, dtype=np.float64)
    matrices = np.asarray(matrices, dtype=np.float64)
    if joints.shape != weights.shape or joints.shape[0] != len(positions):
        raise ConfigError(f"joints {joints.shape} and weights {weights.shape} must both be (vertices, influences)")
    if len(joints) and (joints.min() < 0 or joints.max() >= len(matrices)):
        raise ConfigError(f"joint indices must be in 0..{len(matrices) - 1}")
    summed = np.einsum("nk,nkij->nij", weights, matrices[joints])
    linear = summed[:, :3, :3]
    skinned = np.einsum("nij,nj->ni", linear, np.asarray(positions, np.float64)) + summed[:, :3, 3]
    out_normals = out_tangents = None
    if normals is not None:
        out_normals = _unit(np.einsum("nij,nj->ni", cofactor(linear), np.asarray(normals, np.float64)))
    if tangents is not None:
        tangents = np.asarray(tangents, np.float64)
        directions = _unit(np.einsum("nij,nj->ni", linear, tangents[:, :3]))
        out_tangents = np.concatenate([directions, tangents[:, 3:]], axis=1)
    return skinned, out_normals, out_tangents


def _unit(vectors: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors / np.where(length > 0, length, 1.0)


def strongest_influences(weights: np.ndarray, count: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """JOINTS_n and WEIGHTS_n from dense per-joint weights (vertices, joints):
    each vertex's ``count`` strongest joints, strongest first (ties in joint
    order), their weights renormalized; fewer joints than ``count`` are
    padded with weight 0."""
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape[1] < count:
        weights = np.pad(weights, ((0, 0), (0, count - weights.shape[1])))
    order = np.argsort(-weights, axis=1, kind="stable")[:, :count]
    kept = np.take_along_axis(weights, order, axis=1)
    kept /= np.maximum(kept.sum(axis=1, keepdims=True), 1e-12)
    return order.astype(np.uint16), kept.astype(np.float32)
