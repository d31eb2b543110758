"""Deformation on the CPU in NumPy, as glTF defines it: morph targets first,
then matrix-palette skinning. This is the reference the GPU path is tested
against, and what exporting a baked pose or skinning a subdivision control
mesh on the CPU uses.

Linear skinning is the seed's "accumulated matrix" form: per vertex the
weighted joint matrices are summed first, then position, normal and tangent
are transformed once by the sum (normals by its cofactor, which stays right
under non-uniform scale).

Dual-quaternion skinning (UsdSkel's ``dualQuaternion`` method, Kavan et
al. 2008) keeps a twisted or bent joint's volume where the linear sum
collapses it: each joint matrix is split into a rotation, a translation
and a symmetric stretch (its polar decomposition, as Gf's Factor does);
the stretches are blended linearly and applied first, then the joints'
rigid parts are blended as unit dual quaternions (each turned onto the
hemisphere of the strongest joint's) and normalized, as UsdSkel's
``_SkinPointsDQS`` and Hydra's skinning kernel do.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from .transforms import quaternion_multiply

#: How a skin blends its joints: the accumulated matrix (glTF's) or dual quaternions (UsdSkel's).
SKINNING_METHODS = ("linear", "dual_quaternion")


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


# Row and column picks of the cofactor as two products of gathered entries: column j of the result
# is the cross product of the input's columns j+1 and j+2, component i from rows i+1 and i+2.
_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])
_ROW_NEXT, _ROW_AFTER, _COL_NEXT, _COL_AFTER = _NEXT[:, None], _AFTER[:, None], _NEXT[None, :], _AFTER[None, :]


def cofactor_and_determinant(linear: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cofactor matrices (..., 3, 3) of linear maps (..., 3, 3), sign corrected (see
    :func:`cofactor`), and the maps' determinants (...): both from one set of 2x2 minors, by
    four gathers rather than three ``np.cross`` calls (a frame's normal matrices, every frame)."""
    m = np.asarray(linear)
    result = (m[..., _ROW_NEXT, _COL_NEXT] * m[..., _ROW_AFTER, _COL_AFTER]
              - m[..., _ROW_AFTER, _COL_NEXT] * m[..., _ROW_NEXT, _COL_AFTER])
    det = (m[..., :, 0] * result[..., :, 0]).sum(axis=-1)
    return result * np.where(det < 0, -1.0, 1.0)[..., None, None], det


def cofactor(linear: np.ndarray) -> np.ndarray:
    """The cofactor matrices (..., 3, 3) of linear maps (..., 3, 3), sign
    corrected: the inverse transpose times the absolute determinant, so
    they carry normals the right way, and are defined when singular."""
    return cofactor_and_determinant(linear)[0]


def skin(positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, matrices: np.ndarray, *,
         normals: np.ndarray | None = None, tangents: np.ndarray | None = None, method: str = "linear"):
    """Skinning by ``method`` (one of :data:`SKINNING_METHODS`; joints and weights (N, K), any K).
    Linear: per vertex ``S = sum_k weights[k] * matrices[joints[k]]``, the position by S, the normal
    by S's cofactor and the tangent's direction by S. Dual quaternion: the position by the blended
    stretch, then by the blended rigid motion; normal and tangent likewise (the normal by the
    stretch's cofactor). Normals and tangents come back normalized (a tangent's w, its handedness, is
    kept). Returns (positions, normals, tangents), None where none was given."""
    if method not in SKINNING_METHODS:
        raise ConfigError(f"skinning method {method!r} is not one of {SKINNING_METHODS}")
    joints = np.asarray(joints, dtype=np.int64)
    weights = np.asarray(weights, dtype=np.float64)
    matrices = np.asarray(matrices, dtype=np.float64)
    if joints.shape != weights.shape or joints.shape[0] != len(positions):
        raise ConfigError(f"joints {joints.shape} and weights {weights.shape} must both be (vertices, influences)")
    if len(joints) and (joints.min() < 0 or joints.max() >= len(matrices)):
        raise ConfigError(f"joint indices must be in 0..{len(matrices) - 1}")
    positions = np.asarray(positions, np.float64)
    if method == "linear":
        summed = np.einsum("nk,nkij->nij", weights, matrices[joints])
        linear, offset = summed[:, :3, :3], summed[:, :3, 3]
    else:
        real, dual, stretch = dual_quaternion_parts(matrices)
        rotation, offset = _blend_rigid(real, dual, joints, weights)
        total = weights.sum(axis=1)
        blended = np.einsum("nk,nkij->nij", weights, stretch[joints]) / np.where(total != 0, total, 1.0)[:, None, None]
        linear = rotation @ blended
    skinned = np.einsum("nij,nj->ni", linear, positions) + offset
    out_normals = out_tangents = None
    if normals is not None:
        out_normals = _unit(np.einsum("nij,nj->ni", cofactor(linear), np.asarray(normals, np.float64)))
    if tangents is not None:
        tangents = np.asarray(tangents, np.float64)
        directions = _unit(np.einsum("nij,nj->ni", linear, tangents[:, :3]))
        out_tangents = np.concatenate([directions, tangents[:, 3:]], axis=1)
    return skinned, out_normals, out_tangents


def dual_quaternion_parts(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint matrices (J, 4, 4) as unit dual quaternions and stretches: the rotation R of each upper
    3x3 L = R P (its polar decomposition; a mirror is left in P) as the real part (J, 4), (x, y, z, w),
    the translation t as the dual part ``0.5 (t, 0) * real``, and the symmetric stretch P (J, 3, 3),
    exactly the identity where L is a rotation (within 1e-6, as UsdSkel tells a joint without scale)."""
    from scipy.spatial.transform import Rotation
    matrices = np.asarray(matrices, np.float64)
    u, sigma, vt = np.linalg.svd(matrices[:, :3, :3])
    mirrored = np.linalg.det(u @ vt) < 0
    u[mirrored, :, 2] *= -1.0
    sigma[mirrored, 2] *= -1.0
    rotation = u @ vt
    stretch = np.einsum("jki,jk,jkl->jil", vt, sigma, vt)
    stretch[np.abs(stretch - np.eye(3)).max(axis=(1, 2)) <= 1e-6] = np.eye(3)
    real = Rotation.from_matrix(rotation).as_quat()
    pure = np.concatenate([matrices[:, :3, 3], np.zeros((len(matrices), 1))], axis=1)
    return real, 0.5 * quaternion_multiply(pure, real), stretch


def _blend_rigid(real: np.ndarray, dual: np.ndarray, joints: np.ndarray, weights: np.ndarray):
    """Per vertex the rotation matrix (N, 3, 3) and translation (N, 3) of its joints' dual quaternions
    blended by weight: each turned onto the hemisphere of the strongest joint's real part (the first
    of equals), summed, and normalized (the rotation's length divided out, then the dual part made
    orthogonal to the real); a sum of length under 1e-10 is the identity."""
    from scipy.spatial.transform import Rotation
    pivot = real[np.take_along_axis(joints, np.argmax(weights, axis=1)[:, None], axis=1)[:, 0]]
    signs = np.where(np.einsum("nkc,nc->nk", real[joints], pivot) < 0, -1.0, 1.0)
    signed = weights * signs
    blend_real = np.einsum("nk,nkc->nc", signed, real[joints])
    blend_dual = np.einsum("nk,nkc->nc", signed, dual[joints])
    length = np.linalg.norm(blend_real, axis=1, keepdims=True)
    degenerate = length[:, 0] < 1e-10
    blend_real, blend_dual = blend_real / np.where(degenerate[:, None], 1.0, length), \
        blend_dual / np.where(degenerate[:, None], 1.0, length)
    blend_real[degenerate], blend_dual[degenerate] = (0.0, 0.0, 0.0, 1.0), 0.0
    blend_dual -= np.sum(blend_real * blend_dual, axis=1, keepdims=True) * blend_real
    conjugate = blend_real * np.array([-1.0, -1.0, -1.0, 1.0])
    translation = 2.0 * quaternion_multiply(blend_dual, conjugate)[:, :3]
    return Rotation.from_quat(blend_real).as_matrix(), translation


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
