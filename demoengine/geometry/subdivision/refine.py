"""Catmull-Clark refinement of one level, as OpenSubdiv's default rules give
it: face points, edge points and vertex points, with infinitely sharp
boundaries, semi-sharp edge and vertex creases blended by their fractional
sharpness, and sharpness decaying per level (uniformly, or by Chaikin's rule
as in DeRose, Kass and Truong 1998).

A level's refinement is a sparse matrix from its vertices to the child
level's vertices, ordered face points, then edge points, then vertex points.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from .topology import INFINITE, Level

SMOOTH, CREASE, CORNER = 0, 1, 2
#: Sharpness decay: "uniform" (OpenSubdiv's CREASE_UNIFORM), "chaikin" (CREASE_CHAIKIN, OpenSubdiv's results
#: exactly), "chaikin_clamped" (Chaikin's decay, but an edge point never blends by more than its crease mask).
CREASE_METHODS = ("uniform", "chaikin", "chaikin_clamped")


def decrement(sharpness: np.ndarray) -> np.ndarray:
    """Sharpness one level down: one less, never below zero, infinite stays infinite."""
    return np.where(sharpness >= INFINITE, INFINITE, np.maximum(sharpness - 1.0, 0.0))


def vertex_rules(level: Level, edge_sharpness: np.ndarray, vertex_sharpness: np.ndarray) -> np.ndarray:
    """Each vertex's rule: corner when the vertex is sharp or three or more of its
    edges are, crease with exactly two, smooth otherwise (a dart is smooth)."""
    count = level.sharp_edge_count(edge_sharpness)
    return np.where((vertex_sharpness > 0) | (count > 2), CORNER, np.where(count == 2, CREASE, SMOOTH))


def child_edge_sharpness(level: Level, method: str) -> tuple[np.ndarray, np.ndarray]:
    """Sharpness of the two children of every edge: the one at the edge's first
    vertex and the one at its second. Uniform: one less. Chaikin: at each end,
    three quarters of the edge's own sharpness and one quarter of the mean of
    the other semi-sharp edges there, less one."""
    s = level.edge_sharpness
    if method == "uniform":
        child = decrement(s)
        return child, child.copy()
    semi = (s > 0) & (s < INFINITE)
    ends = level.edges
    total = np.zeros(level.vertex_count)
    count = np.zeros(level.vertex_count)
    for side in (0, 1):
        np.add.at(total, ends[semi, side], s[semi])
        np.add.at(count, ends[semi, side], 1.0)
    result = []
    for side in (0, 1):
        v = ends[:, side]
        others = count[v] - semi
        mean = np.where(others > 0, (total[v] - np.where(semi, s, 0.0)) / np.maximum(others, 1), 0.0)
        blended = np.where(others > 0, 0.75 * s + 0.25 * mean, s)
        child = np.where(s >= INFINITE, INFINITE, np.where(s > 0, np.maximum(blended - 1.0, 0.0), 0.0))
        result.append(child)
    return result[0], result[1]


def _incidence(level: Level) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertex, edge, other end) for both ends of every edge."""
    e = np.arange(level.edge_count)
    vertex = np.concatenate([level.edges[:, 0], level.edges[:, 1]])
    other = np.concatenate([level.edges[:, 1], level.edges[:, 0]])
    return vertex, np.concatenate([e, e]), other


def fractional_weights(level: Level, parent_edge, child_at_end, parent_vertex, child_vertex) -> np.ndarray:
    """OpenSubdiv's transition weight per vertex: the mean parent sharpness of
    the features (the vertex, its incident edges) that are sharp now and smooth
    in the child, clamped to 1; 0 where nothing makes that transition."""
    vertex, edge, _ = _incidence(level)
    transition = (parent_edge[edge] > 0) & (child_at_end <= 0)
    total = np.bincount(vertex[transition], weights=parent_edge[edge][transition],
                        minlength=level.vertex_count).astype(np.float64)
    count = np.bincount(vertex[transition], minlength=level.vertex_count).astype(np.float64)
    corner = (parent_vertex > 0) & (child_vertex <= 0)
    total += np.where(corner, parent_vertex, 0.0)
    count += corner
    return np.where(count > 0, np.minimum(total / np.maximum(count, 1.0), 1.0), 0.0)


def _face_entries(level: Level, rows: np.ndarray, faces: np.ndarray, weights: np.ndarray):
    """Entries of ``weights`` times the face points of ``faces`` (on rows
    ``rows``), spelled out over the faces' vertices: (rows, columns, values)."""
    counts = level.face_counts[faces]
    corner = np.repeat(level.face_offsets[faces] - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
    return np.repeat(rows, counts), level.corner_vertex[corner], np.repeat(weights / counts, counts)


def _vertex_masks(level: Level, rule_sharpness: np.ndarray, rule: np.ndarray, weight: np.ndarray):
    """``weight[v]`` times the mask of ``rule[v]`` for every vertex: entries
    (rows, columns, values) over the level's vertices, and entries (rows,
    faces, values) over its face points. Crease masks use the edges sharp in
    ``rule_sharpness`` (one value per incidence)."""
    rows, cols, vals = [], [], []
    vertex, edge, other = _incidence(level)
    valence = level.vertex_edge_count.astype(np.float64)
    # Smooth: (n - 2)/n v + 1/n^2 (sum of edge ends + sum of face points).
    smooth = rule == SMOOTH
    vs = np.flatnonzero(smooth & (weight != 0) & level.vertex_used)
    n = valence[vs]
    rows += [vs]
    cols += [vs]
    vals += [weight[vs] * (n - 2) / n]
    pick = smooth[vertex] & (weight[vertex] != 0)
    rows += [vertex[pick]]
    cols += [other[pick]]
    vals += [weight[vertex[pick]] / valence[vertex[pick]] ** 2]
    corner_pick = np.flatnonzero(smooth[level.corner_vertex] & (weight[level.corner_vertex] != 0))
    face_rows = level.corner_vertex[corner_pick]
    through = (face_rows, level.corner_face[corner_pick], weight[face_rows] / valence[face_rows] ** 2)
    # Crease: 3/4 v + 1/8 each of the two crease ends.
    crease = (rule == CREASE) & (weight != 0)
    vc = np.flatnonzero(crease)
    rows += [vc]
    cols += [vc]
    vals += [0.75 * weight[vc]]
    pick = crease[vertex] & (rule_sharpness > 0)
    rows += [vertex[pick]]
    cols += [other[pick]]
    vals += [0.125 * weight[vertex[pick]]]
    # Corner: the vertex itself.
    corner = np.flatnonzero((rule == CORNER) & (weight != 0))
    rows += [corner]
    cols += [corner]
    vals += [weight[corner]]
    return (np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)), through


def refine_level(level: Level, method: str = "uniform") -> tuple[sparse.csr_matrix, Level]:
    """One Catmull-Clark step: the (F + E + V, V) refinement matrix and the child level."""
    return refinement_matrix(level, method), child_level(level, method)


def child_level(level: Level, method: str = "uniform") -> Level:
    """The topology one Catmull-Clark step makes, with its decayed sharpness (no matrix)."""
    child_first, child_second = child_edge_sharpness(level, method)
    return Level.refined(level, np.concatenate([child_first, child_second]), decrement(level.vertex_sharpness))


#: Above this many entries spelled out over the faces' vertices, face points go through a sparse product.
_SPELL_OUT = 200_000


def refinement_matrix(level: Level, method: str = "uniform") -> sparse.csr_matrix:
    """The (F + E + V, V) matrix of one Catmull-Clark step: the child level's
    face points, edge points and vertex points from the level's vertices.
    The rules give entries on vertices and entries on face points; a small
    level spells the face points out over their vertices and converts once
    (sparse products cost more in overhead than in work there), a large one
    multiplies by the face-point matrix (less memory)."""
    V, E, F = level.vertex_count, level.edge_count, level.face_count
    faces = np.arange(F)
    direct, through = [], [(faces, faces, np.ones(F))]  # face points: the average of the face's vertices
    # Edge points: smooth (1/4 each end, 1/4 each face point), crease (the midpoint) where both of the
    # edge's children stay sharp; otherwise a sharp edge blends the two by its sharpness, as OpenSubdiv
    # does (Sdc's edge-vertex mask given Vtr's child rule). Under uniform decay that is a sharpness of at
    # most 1; under Chaikin's an edge whose child point is a dart (one half still sharp) may blend by more
    # than 1, unclamped ("chaikin_clamped" keeps it at 1).
    child_first, child_second = child_edge_sharpness(level, method)
    both = (child_first > 0) & (child_second > 0)
    w = np.where(both, 1.0, level.edge_sharpness)
    if method == "chaikin_clamped":  # no weight above 1: edge points stay within their stencil's hull
        w = np.minimum(w, 1.0)
    e = np.arange(E)
    direct.append((F + np.repeat(e, 2), level.edges.ravel(), np.repeat(0.25 * (1 - w) + 0.5 * w, 2)))
    two = np.flatnonzero(level.edge_face_count == 2)
    through.append((F + np.repeat(two, 2), level.edge_faces[two].ravel(), np.repeat(0.25 * (1 - w[two]), 2)))
    # Vertex points: the parent rule, blended towards the child's where sharpness runs out.
    child_at_end = np.concatenate([child_first, child_second])
    parent_at_end = np.concatenate([level.edge_sharpness, level.edge_sharpness])
    child_vertex = decrement(level.vertex_sharpness)
    parent_rule = vertex_rules(level, level.edge_sharpness, level.vertex_sharpness)
    vertex, _, _ = _incidence(level)
    child_count = np.bincount(vertex[child_at_end > 0], minlength=V)
    child_rule = np.where((child_vertex > 0) | (child_count > 2), CORNER, np.where(child_count == 2, CREASE, SMOOTH))
    blend = (parent_rule != child_rule) & level.vertex_used
    fraction = np.where(blend, fractional_weights(level, level.edge_sharpness, child_at_end,
                                                  level.vertex_sharpness, child_vertex), 1.0)
    for rule_sharpness, rule, weight in ((parent_at_end, parent_rule, fraction),
                                         (child_at_end, child_rule, np.where(blend, 1 - fraction, 0.0))):
        (rows, cols, vals), (face_rows, face_cols, face_vals) = _vertex_masks(level, rule_sharpness, rule, weight)
        direct.append((F + E + rows, cols, vals))
        through.append((F + E + face_rows, face_cols, face_vals))
    shape = (F + E + V, V)
    rows, cols, vals = (np.concatenate(part) for part in zip(*through))
    if level.face_counts[cols].sum() <= _SPELL_OUT:
        direct.append(_face_entries(level, rows, cols, vals))
        rows, cols, vals = (np.concatenate(part) for part in zip(*direct))
        return sparse.coo_matrix((vals, (rows, cols)), shape=shape).tocsr()
    face_points = sparse.csr_matrix((1.0 / level.face_counts[level.corner_face], level.corner_vertex,
                                     np.concatenate([level.face_offsets, [len(level.corner_vertex)]])), shape=(F, V))
    via_faces = sparse.coo_matrix((vals, (rows, cols)), shape=(shape[0], F)).tocsr() @ face_points
    rows, cols, vals = (np.concatenate(part) for part in zip(*direct))
    return (sparse.coo_matrix((vals, (rows, cols)), shape=shape).tocsr() + via_faces).tocsr()


def descendant_vertices(level: Level, vertices: np.ndarray) -> np.ndarray:
    """The child-level index of the vertex point each vertex becomes."""
    return level.face_count + level.edge_count + np.asarray(vertices)
