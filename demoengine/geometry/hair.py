"""Strand hair as NumPy arrays: roots scattered over a scalp region of a
mesh, guide strands grown through a combing field (the seed's "hair combing
tool" as a library function: a procedural vector field plus noise), child
strands interpolated between guides, the skin weights that make roots follow
a skinned head, and camera-facing ribbons to draw them (the vertex stage
turns each ribbon to the pass's eye; ``render/mesh.vert.glsl``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .deform import strongest_influences


@dataclass(frozen=True)
class ScalpPoints:
    """Points on a mesh's triangles: which triangle, barycentric weights of
    its three corners, the positions and the interpolated unit normals."""

    triangles: np.ndarray
    barycentric: np.ndarray
    positions: np.ndarray
    normals: np.ndarray

    def __len__(self) -> int:
        return len(self.triangles)


def scalp_points(positions: np.ndarray, normals: np.ndarray, indices: np.ndarray, mask: np.ndarray,
                 count: int, seed: int = 0) -> ScalpPoints:
    """``count`` points scattered over the triangles of a scalp, as dense as
    the ``mask`` (per vertex, in [0, 1]: a vertex group, or a mask texture
    sampled at the vertices) averaged over each triangle, times its area."""
    positions = np.asarray(positions, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    triangles = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    mask = np.asarray(mask, dtype=np.float64).reshape(-1)
    if len(mask) != len(positions) or np.any(mask < 0) or not np.all(np.isfinite(mask)):
        raise ConfigError(f"a scalp mask needs one weight >= 0 per vertex ({len(positions)}), got {mask.shape}")
    corners = positions[triangles]
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    density = area * mask[triangles].mean(axis=1)
    if count < 1 or density.sum() <= 0:
        raise ConfigError(f"cannot grow {count} roots: the scalp mask covers no area",
                          hint="give the scalp's vertices weights above 0")
    rng = np.random.default_rng(seed)
    chosen = rng.choice(len(triangles), size=count, p=density / density.sum())
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    barycentric = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)  # uniform over each triangle
    points = np.einsum("nk,nkc->nc", barycentric, corners[chosen])
    normal = np.einsum("nk,nkc->nc", barycentric, normals[triangles[chosen]])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    return ScalpPoints(chosen, barycentric, points, normal)


@dataclass(frozen=True)
class CombField:
    """A combing field over a head: hair flows away from the ``parting``
    point over the surface, swept along ``sweep`` and pulled by
    ``gravity``; what a strand follows, step by step, as it grows."""

    parting: tuple[float, float, float] = (0.0, 1.0, 0.0)
    sweep: tuple[float, float, float] = (0.0, 0.0, -0.6)
    gravity: float = 0.8
    spread: float = 1.0

    def __call__(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """The unit combing direction at each point, with the local surface normal (or the strand's)."""
        away = points - np.asarray(self.parting, dtype=np.float64)
        away -= normals * np.einsum("nc,nc->n", away, normals)[:, None]  # along the surface
        away /= np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-9)
        flow = self.spread * away + np.asarray(self.sweep) + np.array([0.0, -self.gravity, 0.0])
        return flow / np.maximum(np.linalg.norm(flow, axis=1, keepdims=True), 1e-9)


def grow_strands(roots: ScalpPoints, field: CombField, *, length: float, segments: int = 12,
                 stiffness: float = 0.5, noise: float = 0.15, lift: float = 0.1,
                 head: tuple | None = None, seed: int = 0) -> np.ndarray:
    """Guide strands, (strands, segments + 1, 3): each leaves its root along
    the scalp normal and, every step of ``length / segments``, turns towards
    the field by ``1 - stiffness`` of the way, plus smooth ``noise`` (fixed
    by ``seed``); ``lift`` keeps some of the normal's direction so hair has
    volume. ``head`` (centre, radius or three radii) is a sphere or an
    axis-aligned ellipsoid the strands are kept out of (pushed out along
    the line from its centre)."""
    if segments < 1 or length <= 0 or not 0 <= stiffness < 1:
        raise ConfigError(f"strands need segments >= 1, length > 0, stiffness in [0, 1): got {segments}, "
                          f"{length}, {stiffness}")
    rng = np.random.default_rng(seed)
    step = length / segments
    count = len(roots)
    jitter = rng.normal(0.0, 1.0, (count, segments, 3))
    jitter = np.cumsum(jitter, axis=1) / np.sqrt(np.arange(1, segments + 1))[None, :, None]  # smooth along it
    strands = np.empty((count, segments + 1, 3))
    strands[:, 0] = roots.positions
    direction = roots.normals.copy()
    for k in range(segments):
        point = strands[:, k]
        pull = field(point, roots.normals) + lift * roots.normals
        direction = stiffness * direction + (1 - stiffness) * pull + noise * jitter[:, k]
        direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
        strands[:, k + 1] = point + step * direction
        if head is not None:
            centre, radii = np.asarray(head[0], dtype=np.float64), np.broadcast_to(np.asarray(head[1], float), 3)
            offset = strands[:, k + 1] - centre
            scaled = np.linalg.norm(offset / radii, axis=1, keepdims=True)
            inside = scaled[:, 0] < 1.0
            strands[inside, k + 1] = centre + offset[inside] / np.maximum(scaled[inside], 1e-12)
    return strands


def child_strands(guides: np.ndarray, roots: ScalpPoints, *, neighbours: int = 3, clump: float = 0.3,
                  frizz: float = 0.0, seed: int = 0) -> np.ndarray:
    """Strands from ``roots`` shaped like the guides nearest them: each takes
    the inverse-square-distance blend of its ``neighbours`` guides' offsets
    from their roots, drawn ``clump`` of the way towards its nearest guide by
    the tip, plus ``frizz`` (noise growing to the tip, in length units)."""
    from scipy.spatial import cKDTree
    guides = np.asarray(guides, dtype=np.float64)
    k = min(neighbours, len(guides))
    distance, nearest = cKDTree(guides[:, 0]).query(roots.positions, k=k)
    distance, nearest = distance.reshape(len(roots), k), nearest.reshape(len(roots), k)
    weights = 1.0 / np.maximum(distance, 1e-9) ** 2
    weights /= weights.sum(axis=1, keepdims=True)
    offsets = guides - guides[:, :1]
    shape = np.einsum("nk,nkvc->nvc", weights, offsets[nearest])
    children = roots.positions[:, None] + shape
    along = np.linspace(0.0, 1.0, guides.shape[1])[None, :, None]
    children += clump * along * (guides[nearest[:, 0]] - children)
    if frizz:
        children[:, 1:] += frizz * along[:, 1:] * np.random.default_rng(seed).normal(0.0, 1.0, children[:, 1:].shape)
    return children


def root_skin(joints: np.ndarray, weights: np.ndarray, indices: np.ndarray, roots: ScalpPoints,
              influences: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Each root's joints and weights: its triangle's corners' weights blended
    by its barycentric position, the strongest ``influences`` kept and
    renormalized (JOINTS_0 and WEIGHTS_0 for every vertex of its strand).
    A root then moves exactly with the skinned scalp where its triangle's
    corners share their weights (a scalp bound to the head); across a
    change of weights, linear blend skinning of blended weights departs from
    the blend of the skinned corners by the joints' relative motion times
    the weights' change, which is small where weights vary smoothly."""
    triangles = np.asarray(indices, dtype=np.int64).reshape(-1, 3)[roots.triangles]
    joints = np.asarray(joints)[triangles].reshape(len(roots), -1)
    weights = (np.asarray(weights, dtype=np.float64)[triangles] * roots.barycentric[:, :, None]).reshape(len(roots), -1)
    dense = np.zeros((len(roots), int(joints.max()) + 1))
    np.add.at(dense, (np.repeat(np.arange(len(roots)), joints.shape[1]), joints.ravel()), weights.ravel())
    return strongest_influences(dense, influences)


def ribbons(strands: np.ndarray, *, root_width: float, tip_width: float | None = None) -> tuple[dict, np.ndarray]:
    """Camera-facing ribbons over strands (strands, points, 3), their width
    tapering from ``root_width`` to ``tip_width``: ``curve_ribbons`` of them."""
    strands = np.asarray(strands, dtype=np.float64)
    if strands.ndim != 3 or strands.shape[1] < 2 or strands.shape[2] != 3:
        raise ConfigError(f"strands must be (strands, points >= 2, 3), got {strands.shape}")
    tip_width = root_width if tip_width is None else tip_width
    widths = root_width + (tip_width - root_width) * np.linspace(0.0, 1.0, strands.shape[1])
    return curve_ribbons(list(strands), [widths] * len(strands))


def curve_ribbons(curves, widths) -> tuple[dict, np.ndarray]:
    """Camera-facing ribbons over polylines of any lengths (each (points >= 2, 3)) of ``widths`` (one a
    point each): two vertices a point, on the centreline, with TANGENT the curve's direction,
    ``_RIBBON`` the signed half width, TEXCOORD_0 (across, along) in [0, 1] (along by point count); and
    the triangles' indices."""
    curves = [np.asarray(curve, np.float64) for curve in curves]
    widths = [np.asarray(width, np.float64).reshape(-1) for width in widths]
    if not curves:
        raise ConfigError("ribbons need at least one curve")
    for curve, width in zip(curves, widths):
        if curve.ndim != 2 or len(curve) < 2 or curve.shape[1] != 3 or len(width) != len(curve):
            raise ConfigError(f"a ribbon's curve must be (points >= 2, 3) with a width a point, got {curve.shape} "
                              f"and {width.shape}")
    counts = np.array([len(curve) for curve in curves])
    points, width = np.concatenate(curves), np.concatenate(widths)
    start = np.repeat(np.cumsum(counts) - counts, counts)
    end = start + np.repeat(counts, counts) - 1
    index = np.arange(len(points))
    following, preceding = np.minimum(index + 1, end), np.maximum(index - 1, start)
    tangent = points[following] - points[preceding]  # np.gradient's direction: central inside, one-sided at ends
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    along = (index - start) / (end - start)
    side = np.array([-1.0, 1.0])
    attributes = {
        "POSITION": np.repeat(points, 2, axis=0).astype(np.float32),
        "TANGENT": np.c_[np.repeat(tangent, 2, axis=0), np.ones(2 * len(points))].astype(np.float32),
        "_RIBBON": (0.5 * width[:, None] * side).reshape(-1).astype(np.float32),
        "TEXCOORD_0": np.stack(np.broadcast_arrays((side[None, :] + 1) / 2, along[:, None]), -1).reshape(-1, 2)
        .astype(np.float32),
    }
    first = 2 * index[index < end]  # each segment: its start point's two vertices and the next point's
    quads = np.stack([first, first + 1, first + 2, first + 1, first + 3, first + 2], axis=1)
    return attributes, quads.reshape(-1, 3).astype(np.uint32)
