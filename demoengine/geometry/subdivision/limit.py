"""Limit positions and limit tangents of a level's vertices: where each
vertex goes when refinement continues forever, and the surface's two
tangents there, as stencils over the control vertices.

The masks are OpenSubdiv's for Catmull-Clark: smooth vertices of any
valence (Halstead et al.), infinitely sharp creases and boundaries (the
cubic B-spline's 1/6, 2/3, 1/6 along the crease; Biermann et al. across
it), corners. They are exact where only smooth, infinitely sharp and corner
features remain, so a level with semi-sharp features is refined further
first (until every finite sharpness has decayed) and the masks are applied
to the vertices' descendants there.

Darts (a vertex where one infinitely sharp edge ends) are the exception:
OpenSubdiv gives them the smooth masks, which the refinement does not
converge to. Here their masks are the dominant and subdominant left
eigenvectors of the dart's local subdivision matrix, which are exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import sparse

from .evaluate import LimitTable
from .refine import CORNER, CREASE, SMOOTH, vertex_rules
from .topology import INFINITE, Level, Rings


@dataclass(frozen=True)
class LimitStencils:
    """Stencils (level vertices, control vertices) for the limit position and
    the two limit tangents; the normal is ``cross(tangent_u, tangent_v)``.
    They live in one :class:`~demoengine.geometry.subdivision.evaluate.LimitTable`
    (``evaluate`` runs it every frame); the three CSR matrices are made from
    it when first asked for."""

    table: LimitTable

    @cached_property
    def position(self) -> sparse.csr_matrix:
        """Limit position stencils."""
        return self.table.matrix(0)

    @cached_property
    def tangent_u(self) -> sparse.csr_matrix:
        """First limit tangent stencils."""
        return self.table.matrix(1)

    @cached_property
    def tangent_v(self) -> sparse.csr_matrix:
        """Second limit tangent stencils."""
        return self.table.matrix(2)

    def evaluate(self, values: np.ndarray, kernel: str = "auto") -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                          np.ndarray]:
        """(positions, tangent u, tangent v, unit normals), float32, for control-vertex positions (V, 3)."""
        return self.table.evaluate(values, kernel)


def levels_to_exactness(level: Level) -> int:
    """Refinements until no finite sharpness is left (and every face is a quad)."""
    finite = np.concatenate([level.edge_sharpness, level.vertex_sharpness])
    finite = finite[(finite > 0) & (finite < INFINITE)]
    needed = int(math.ceil(finite.max())) if len(finite) else 0
    if np.any(level.face_counts != 4):
        needed = max(needed, 1)
    return needed


def _crease_ends(level: Level, rings: Rings, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ring positions (first < second) of the two sharp edges at crease vertices."""
    edge = rings.edge[rows]
    sharp = (edge >= 0) & (level.edge_sharpness[np.maximum(edge, 0)] > 0)
    width = sharp.shape[1]
    first = np.argmax(sharp, axis=1)
    second = width - 1 - np.argmax(sharp[:, ::-1], axis=1)
    return first, second


def _assemble(level: Level, rings: Rings, rows: np.ndarray, vertex: np.ndarray, edge: np.ndarray,
              face: np.ndarray) -> sparse.csr_matrix:
    """A (len(rows), V) mask matrix from per-row weights on the vertex, its
    ring's edge ends and its ring's quad diagonals."""
    V = level.vertex_count
    local = np.arange(len(rows))
    parts_r, parts_c, parts_v = [local], [rows], [vertex]
    for weights, columns in ((edge, rings.other[rows]), (face, rings.diagonal[rows])):
        keep = (weights != 0) & (columns >= 0)
        parts_r.append(np.broadcast_to(local[:, None], weights.shape)[keep])
        parts_c.append(columns[keep])
        parts_v.append(weights[keep])
    return sparse.coo_matrix((np.concatenate(parts_v), (np.concatenate(parts_r), np.concatenate(parts_c))),
                             shape=(len(rows), V)).tocsr()


def limit_masks(level: Level, rows: np.ndarray, faces: np.ndarray | None = None
                ) -> tuple[sparse.csr_matrix, sparse.csr_matrix, sparse.csr_matrix]:
    """Position, tangent-u and tangent-v masks of vertices ``rows`` of a level
    whose faces are quads and whose sharpness is zero or infinite. On an
    infinitely sharp crease the surface has a tangent plane on each side:
    the tangents are those of the side of ``faces`` (a face at each row's
    vertex), or of the side counter-clockwise after the crease's first edge
    in the vertex's ring when no faces are given."""
    rings = level.rings()
    rule = vertex_rules(level, level.edge_sharpness, level.vertex_sharpness)[rows]
    n = rings.face_count[rows].astype(np.float64)
    width = rings.edge.shape[1]
    i = np.arange(width)[None, :].astype(np.float64)
    count = len(rows)
    pos = [np.zeros(count), np.zeros((count, width)), np.zeros((count, width))]
    tu = [np.zeros(count), np.zeros((count, width)), np.zeros((count, width))]
    tv = [np.zeros(count), np.zeros((count, width)), np.zeros((count, width))]

    smooth = (rule == SMOOTH) & (n > 2)
    s = np.flatnonzero(smooth)
    ns = n[s][:, None]
    inside = i < ns
    f = 1.0 / (ns * (ns + 5.0))
    pos[0][s] = 1.0 - ns[:, 0] * 5.0 * f[:, 0]
    pos[1][s] = np.where(inside, 4.0 * f, 0.0)
    pos[2][s] = np.where(inside, f, 0.0)
    theta = 2.0 * np.pi / ns
    lam = 5.0 / 16.0 + (np.cos(theta) + np.cos(theta / 2) * np.sqrt(2.0 * (9.0 + np.cos(theta)))) / 16.0
    scale = 1.0 / (4.0 * lam - 1.0)
    tu[1][s] = np.where(inside, 4.0 * np.cos(i * theta), 0.0)
    tu[2][s] = np.where(inside, scale * (np.cos(i * theta) + np.cos((i + 1) * theta)), 0.0)
    tv[1][s] = np.where(inside, 4.0 * np.cos((i - 1) * theta), 0.0)
    tv[2][s] = np.where(inside, scale * (np.cos((i - 1) * theta) + np.cos(i * theta)), 0.0)

    c = np.flatnonzero(rule == CREASE)
    if len(c):
        first, second = _crease_ends(level, rings, rows[c])
        valence = rings.edge_count[rows[c]]
        if faces is not None:  # the span of faces holding the given face, going round past the ring's end if need be
            at = _ring_position(level, rings, rows[c], np.asarray(faces)[c])
            other = (~level.is_boundary_vertex[rows[c]]) & ((at < first) | (at >= second))
            first, second = np.where(other, second, first), np.where(other, first + valence, second)
        pos[0][c] = 2.0 / 3.0
        pos[1][c, first % valence] = 1.0 / 6.0
        pos[1][c, second % valence] = 1.0 / 6.0
        tu[1][c, first % valence] = 0.5
        tu[1][c, second % valence] = -0.5
        _crease_cross_tangent(tv, c, first, second, valence)
        _exact_crease_cross_tangent(tv, c, first, second, valence, rings.all_quads[rows[c]])

    darts = np.flatnonzero(smooth & (level.sharp_edge_count()[rows] == 1))
    if len(darts):
        _dart_masks(level, rings, rows, darts, (pos, tu, tv))

    corner = np.flatnonzero((rule == CORNER) | ((rule == SMOOTH) & (n <= 2)))
    pos[0][corner] = 1.0
    tu[0][corner] = tv[0][corner] = -1.0
    tu[1][corner, 0] = 1.0
    tv[1][corner, 1] = 1.0
    return tuple(_assemble(level, rings, rows, *mask) for mask in (pos, tu, tv))


def _ring_position(level: Level, rings: Rings, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The position in each vertex's ring of a face at that vertex (quads)."""
    corners = level.face_offsets[faces][:, None] + np.arange(4)
    corner = corners[np.arange(len(faces)), np.argmax(level.corner_vertex[corners] == vertices[:, None], axis=1)]
    return np.argmax(rings.corner[vertices] == corner[:, None], axis=1)


def _crease_cross_tangent(tv, c, first, second, valence) -> None:
    """The tangent across a crease, into the counter-clockwise span of faces
    from ring edge ``first`` to ``second`` (positions taken round the ring,
    modulo ``valence``; Biermann et al.'s weights)."""
    interior = second - first - 1
    at = interior == 1
    one, f1, n1 = c[at], first[at], valence[at]
    tv[0][one] = -4.0 / 6.0
    tv[1][one, f1 % n1] = -1.0 / 6.0
    tv[1][one, (f1 + 1) % n1] = 4.0 / 6.0
    tv[1][one, (f1 + 2) % n1] = -1.0 / 6.0
    tv[2][one, f1 % n1] = 1.0 / 6.0
    tv[2][one, (f1 + 1) % n1] = 1.0 / 6.0
    at = interior == 0
    none, f0, n0 = c[at], first[at], valence[at]
    tv[0][none] = -6.0
    tv[1][none, f0 % n0] = 3.0
    tv[1][none, (f0 + 1) % n0] = 3.0
    many = np.flatnonzero(interior > 1)
    for row, a, b, n in zip(c[many], first[many], second[many], valence[many]):
        k = float(b - a)
        theta = np.pi / k
        denominator = 1.0 / (k * (3.0 + np.cos(theta)))
        r = (np.cos(theta) + 1.0) / np.sin(theta)
        tv[0][row] = 4.0 * r * (np.cos(theta) - 1.0) * denominator
        tv[1][row, a % n] = tv[1][row, b % n] = -r * (1.0 + 2.0 * np.cos(theta)) * denominator
        tv[2][row, a % n] = np.sin(theta) * denominator
        for j in range(1, int(k)):
            tv[1][row, (a + j) % n] = 4.0 * np.sin(j * theta) * denominator
            tv[2][row, (a + j) % n] = (np.sin(j * theta) + np.sin((j + 1) * theta)) * denominator


def _quad_fan(faces: int, *, closed: bool, sharp: tuple) -> np.ndarray:
    """The local Catmull-Clark matrix of a fan of quads about a centre, but
    for the centre's own row (its rule is the caller's): points centre, edge
    ends e_0.. (as many as faces when the fan is closed, one more when open),
    quad diagonals f_i between e_i and e_{i+1}; edge points of the edges in
    ``sharp`` are midpoints, the others smooth; row = child point."""
    edges = faces if closed else faces + 1
    size = 1 + edges + faces
    centre, edge, diagonal = 0, np.arange(1, edges + 1), np.arange(edges + 1, size)
    face_points = np.zeros((faces, size))
    for i in range(faces):
        face_points[i, [centre, edge[i], diagonal[i], edge[(i + 1) % edges]]] = 0.25
    matrix = np.zeros((size, size))
    for i in range(edges):
        if i in sharp:
            matrix[edge[i], [centre, edge[i]]] = 0.5
        else:
            matrix[edge[i], [centre, edge[i]]] = 0.25
            matrix[edge[i]] += 0.25 * (face_points[i - 1] + face_points[i])
    matrix[diagonal] = face_points
    return matrix


def crease_subdivision_matrix(faces: int) -> np.ndarray:
    """The local Catmull-Clark matrix of a crease vertex (or a boundary one)
    on the side of ``faces`` quads between its two sharp edges: points ordered
    centre, edge ends e_0..e_k (e_0 and e_k along the crease), quad diagonals
    f_0..f_{k-1} (f_i between e_i and e_{i+1}); row = child point. The side
    refines on its own, so the matrix is closed."""
    matrix = _quad_fan(faces, closed=False, sharp=(0, faces))
    matrix[0, [0, 1, faces + 1]] = [0.75, 0.125, 0.125]  # the crease's rule at the centre
    return matrix


def crease_cross_tangent(faces: int) -> np.ndarray:
    """The exact limit tangent across a crease into a side of ``faces`` quads,
    over (centre, e_0..e_k, f_0..f_{k-1}): the left eigenvector of the side's
    subdivision matrix that is symmetric about the span's middle with the
    largest eigenvalue below 1 (the tangent along, (e_0 - e_k) / 2, is
    antisymmetric), turned to point into the side."""
    k = faces
    size = 2 * k + 2
    mirror = np.concatenate([[0], np.arange(k + 1, 0, -1), np.arange(2 * k + 1, k + 1, -1)])
    # The matrix commutes with the mirror, so its symmetric vectors form an invariant subspace: solve there
    # (a degenerate eigenvalue, as the regular side's 1/2 along and across, would mix the two otherwise).
    orbits = sorted({tuple(sorted((i, int(mirror[i])))) for i in range(size)})
    basis = np.zeros((size, len(orbits)))
    for column, orbit in enumerate(orbits):
        basis[list(orbit), column] = 1.0
    reduced = np.linalg.pinv(basis) @ crease_subdivision_matrix(k).T @ basis
    values, vectors = np.linalg.eig(reduced)
    values, vectors = values.real, vectors.real
    candidates = np.flatnonzero(values < 1.0 - 1e-9)
    tangent = basis @ vectors[:, candidates[np.argmax(values[candidates])]]
    angles = (np.pi if k > 1 else np.pi / 2) * np.arange(k + 1) / k  # a flat fan on the side of +y
    ring = np.concatenate([[[0.0, 0.0]], np.stack([np.cos(angles), np.sin(angles)], 1),
                           np.stack([np.cos(angles[:-1]) + np.cos(angles[1:]), np.sin(angles[:-1]) + np.sin(angles[1:])],
                                    1)])
    if (tangent @ ring)[1] < 0:
        tangent = -tangent
    return tangent / np.abs(tangent).max()


def _exact_crease_cross_tangent(tv, c, first, second, valence, all_quads) -> None:
    """Replace the cross tangent of crease vertices whose side is not two
    quads by the exact one (Biermann et al.'s weights are exact only for the
    modified rules of their paper, which OpenSubdiv does not use)."""
    span = second - first
    for k in np.unique(span[(span != 2) & all_quads]):
        exact = crease_cross_tangent(int(k))
        picked = np.flatnonzero((span == k) & all_quads)
        rows = c[picked]
        tv[0][rows] = exact[0]
        tv[1][rows] = 0.0
        tv[2][rows] = 0.0
        for j in range(int(k) + 1):
            tv[1][rows, (first[picked] + j) % valence[picked]] = exact[1 + j]
        for j in range(int(k)):
            tv[2][rows, (first[picked] + j) % valence[picked]] = exact[k + 2 + j]


def dart_subdivision_matrix(valence: int) -> np.ndarray:
    """The local Catmull-Clark matrix of a dart among quads: points ordered
    centre, edge ends e_0..e_{n-1} (e_0 across the sharp edge), quad diagonals
    f_0..f_{n-1} (f_i between e_i and e_{i+1}); row = child point."""
    n = valence
    matrix = _quad_fan(n, closed=True, sharp=(0,))
    face_points = matrix[n + 1:]
    matrix[0, 0] = (n - 2) / n  # the smooth rule at the centre
    matrix[0, 1:n + 1] += 1.0 / n ** 2
    matrix[0] += face_points.sum(axis=0) / n ** 2
    return matrix


def dart_masks(valence: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position, tangent 1, tangent 2) masks of a dart over (centre, edge
    ends, diagonals): the left eigenvectors of eigenvalue 1 and of the two
    next largest, the tangents turned so that their cross product points
    out of a counter-clockwise ring."""
    matrix = dart_subdivision_matrix(valence).T
    values, vectors = np.linalg.eig(matrix)
    order = np.argsort(-np.abs(values))
    values, vectors = values[order], vectors[:, order]
    position = vectors[:, 0].real / vectors[:, 0].real.sum()
    t1, t2 = _subdominant_pair(matrix, values[1:3], vectors[:, 1:3])
    # Orient on a flat counter-clockwise ring: t1 x t2 along +z.
    angles = 2 * np.pi * np.arange(valence) / valence
    ring = np.concatenate([[[0.0, 0.0]], np.stack([np.cos(angles), np.sin(angles)], 1),
                           np.stack([np.cos(angles) + np.cos(angles + 2 * np.pi / valence),
                                     np.sin(angles) + np.sin(angles + 2 * np.pi / valence)], 1)])
    a, b = t1 @ ring, t2 @ ring
    if a[0] * b[1] - a[1] * b[0] < 0:
        t2 = -t2
    return position, t1, t2


def _subdominant_pair(matrix: np.ndarray, values: np.ndarray, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two real vectors spanning the eigenspace of ``matrix``'s two subdominant eigenvalues ``values``
    (with ``eig``'s ``vectors``). Where the two are one double eigenvalue (a valence-4 dart: 1/2), ``eig``
    may give it as a conjugate pair of rounding, whose real parts are one vector twice: the
    eigenspace is then the null space of ``matrix - value I``, taken orthonormal."""
    if abs(values[0] - values[1]) < 1e-8 * abs(values[0]):
        value = float(values[0].real)
        _, singular, rows = np.linalg.svd(matrix - value * np.eye(len(matrix)))
        if singular[-2] < 1e-8:
            return rows[-1], rows[-2]
    if abs(values[0].imag) > 1e-12:  # a true complex pair: its real invariant plane
        return vectors[:, 0].real, vectors[:, 0].imag
    return vectors[:, 0].real, vectors[:, 1].real


def _dart_masks(level: Level, rings: Rings, rows: np.ndarray, darts: np.ndarray, masks) -> None:
    """Replace the smooth masks of dart vertices by their exact ones."""
    edges = rings.edge[rows[darts]]
    sharp = (edges >= 0) & (level.edge_sharpness[np.maximum(edges, 0)] > 0)
    start = np.argmax(sharp, axis=1)
    valences = rings.face_count[rows[darts]]
    for valence in np.unique(valences):
        exact = dart_masks(int(valence))
        picked = np.flatnonzero(valences == valence)
        local = (np.arange(valence)[None, :] - start[picked][:, None]) % valence  # ring slot -> mask slot
        for mask, weights in zip(masks, exact):
            rows_here = darts[picked]
            mask[0][rows_here] = weights[0]
            mask[1][rows_here] = 0.0
            mask[2][rows_here] = 0.0
            mask[1][rows_here[:, None], np.arange(valence)[None, :]] = weights[1:valence + 1][local]
            mask[2][rows_here[:, None], np.arange(valence)[None, :]] = weights[valence + 1:][local]
