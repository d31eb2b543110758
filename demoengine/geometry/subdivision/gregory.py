"""Gregory end caps: the 20 points of a Gregory patch for a quad that is
still irregular at the isolation level, as OpenSubdiv 3.5 computes them
(Far's GregoryConverter, after Loop, Schaefer, Ni and Castano 2009), so the
patches match OpenSubdiv's: for each corner i the limit point P, the edge
points Ep (towards corner i + 1) and Em (towards corner i - 1), and the face
points Fp and Fm, at rows 5 i .. 5 i + 4. Each point is a combination of the
level's vertices around the face.

The patch is a bicubic Bezier patch whose four interior points blend the
two face points of their corner rationally (Fp near the edge of Ep, Fm near
the edge of Em), so neighbouring patches share their cross-boundary
tangents. Where OpenSubdiv approximates, this does too: a sharp corner's
edge points are 2/3 of the corner and 1/3 of its neighbour, a dart is read
as smooth.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import sparse

from .refine import CORNER, vertex_rules
from .topology import INFINITE, Level

#: Catmark's scale of limit tangents for Gregory edge points by valence (OpenSubdiv's table).
_TANGENT_SCALE = (0.0, 0.0, 0.0, 8.1281572906372312e-01, 0.5, 3.6364406329142801e-01, 2.8751379706077085e-01,
                  2.3868786685851678e-01, 2.0454364190756097e-01, 1.7922903958061159e-01, 1.5965737079986253e-01,
                  1.4404233443011302e-01, 1.3127568415883017e-01, 1.2063172212675841e-01, 1.1161437506676930e-01,
                  1.0387245516114274e-01, 9.7150019090724835e-02, 9.1255917505950648e-02, 8.6044378511602668e-02,
                  8.1402211336798411e-02, 7.7240129516184072e-02, 7.3486719751997026e-02, 7.0084157479797987e-02,
                  6.6985104030725440e-02, 6.4150420569810074e-02, 6.1547457638637268e-02, 5.9148757447233989e-02,
                  5.6931056818776957e-02, 5.4874512279256417e-02, 5.2962091433796134e-02)


def tangent_scale(valence: int) -> float:
    """The scale OpenSubdiv gives the limit tangent of an interior vertex of ``valence``."""
    if valence < len(_TANGENT_SCALE):
        return _TANGENT_SCALE[valence]
    cos = math.cos(2.0 * math.pi / valence)
    return 16.0 / valence / ((cos + 5.0) + math.sqrt((cos + 9.0) * (cos + 1.0)))


class _Corner:
    """One corner of a patch face: its vertex, the ring around it as
    OpenSubdiv orders it (edge end, face diagonal, edge end, ... counter-
    clockwise; a boundary or crease side from its first sharp edge), the
    patch face's place in that ring, and its kind."""

    def __init__(self, level: Level, rules: np.ndarray, face: int, k: int):
        rings = level.rings()
        corner = int(level.face_offsets[face]) + k
        v = int(level.corner_vertex[corner])
        self.vertex = v
        ring_faces = int(rings.face_count[v])
        ring_corners = rings.corner[v].tolist()
        self.apart = corner not in ring_corners
        if self.apart:  # where sheets of a non-manifold edge meet: a sharp corner with plain face points
            self.sharp, self.boundary, self.faces, self.at, self.ring, self.valence = True, False, 0, 0, [], 0
            self.regular, self.cos = False, 1.0
            return
        at = ring_corners.index(corner)
        edges, ends, diagonals = rings.edge[v].tolist(), rings.other[v].tolist(), rings.diagonal[v].tolist()
        count = int(rings.edge_count[v])
        sharp = [i for i, s in enumerate(level.edge_sharpness[edges[:count]].tolist()) if s >= INFINITE]
        self.sharp = bool(rules[v] == CORNER)
        boundary = bool(level.is_boundary_vertex[v])
        if not boundary and len(sharp) == 2:  # an infinitely sharp crease: the face's side reads as a boundary
            a, b = sharp
            start, stop = (a, b) if a <= at < b else (b, a + ring_faces)
            faces = [(start + i) % ring_faces for i in range(stop - start)]
            edge_ends = [ends[(start + i) % ring_faces] for i in range(stop - start + 1)]
            boundary, at = True, (at - start) % ring_faces
        elif boundary:
            faces = list(range(ring_faces))
            edge_ends = ends[:ring_faces + 1]
        else:
            faces = list(range(ring_faces))
            edge_ends = ends[:ring_faces]
        self.boundary = boundary
        self.faces = len(faces)
        self.at = at
        ring = []
        for i in range(len(faces)):
            ring += [edge_ends[i], diagonals[faces[i]]]
        if boundary:
            ring.append(edge_ends[-1])
        self.ring = ring
        self.valence = self.faces + boundary
        self.regular = (self.faces << boundary) == 4 and not self.sharp
        if self.regular:
            self.cos = 0.0
        else:
            self.cos = math.cos((math.pi if boundary else 2.0 * math.pi) / self.faces)


@lru_cache(maxsize=None)
def _interior_weights(n: int, at: int):
    """(P, Ep, Em) weights over (vertex, ring) of a smooth interior corner of valence ``n``."""
    width = 1 + 2 * n
    p = np.zeros(width)
    p[0] = n / (n + 5.0)
    p[1::2] = 4.0 / (n * (n + 5.0))
    p[2::2] = 1.0 / (n * (n + 5.0))
    tangent = np.zeros(width)
    coeff = tangent_scale(n) * 0.5 / (n + 5.0)
    for i in range(n):
        c = coeff * math.cos(2.0 * math.pi * i / n)
        previous, following = (i - 1) % n, (i + 1) % n
        tangent[1 + 2 * previous] += 2 * c
        tangent[2 + 2 * previous] += c
        tangent[1 + 2 * i] += 4 * c
        tangent[2 + 2 * i] += c
        tangent[1 + 2 * following] += 2 * c

    def along(edge):  # the tangent turned so that its largest weight is on ring edge ``edge``
        rotated = np.zeros(width)
        rotated[1:] = np.roll(tangent[1:], 2 * edge)
        return (p + rotated).tolist()
    return p.tolist(), along(at), along((at + 1) % n)


@lru_cache(maxsize=None)
def _boundary_weights(valence: int, at: int):
    """(P, Ep, Em) weights over (vertex, ring) of a smooth boundary corner of ``valence`` edges."""
    faces = valence - 1
    width = 2 * valence
    last = width - 1
    p = np.zeros(width)
    p[0], p[1], p[last] = 4.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0
    k, theta = float(faces), math.pi / faces
    c, s = math.cos(theta), math.sin(theta)
    div = 1.0 / (3.0 * k + c)
    tangent = np.zeros(width)
    tangent[0] = -4.0 * s * div / 3.0
    tangent[1] = tangent[last] = -((1.0 + 2.0 * c) * math.sqrt(1.0 + c)) * div / math.sqrt(1.0 - c) / 3.0
    tangent[2] = s * div / 3.0
    for i in range(1, valence - 1):
        tangent[1 + 2 * i] = 4.0 * math.sin(theta * i) * div / 3.0
        tangent[2 + 2 * i] = (math.sin(theta * i) + math.sin(theta * (i + 1))) * div / 3.0

    def towards(edge):
        if edge in (0, faces):  # along the boundary: two weights
            point = np.zeros(width)
            point[0], point[1 if edge == 0 else last] = 2.0 / 3.0, 1.0 / 3.0
            return point.tolist()
        angle = theta * edge
        point = tangent * math.sin(angle) + p
        point[1] += math.cos(angle) / 6.0
        point[last] -= math.cos(angle) / 6.0
        return point.tolist()
    return p.tolist(), towards(at), towards(at + 1)


def gregory_points(level: Level, faces: np.ndarray) -> sparse.csr_matrix:
    """(20 F, level vertices) Gregory points of quad ``faces``, OpenSubdiv's order."""
    rules = vertex_rules(level, level.edge_sharpness, level.vertex_sharpness)
    sizes, cols, vals = [], [], []  # per point: its size; all points' vertices and weights, flat
    for number, face in enumerate(np.asarray(faces)):
        corners = [_Corner(level, rules, int(face), k) for k in range(4)]
        quad = [c.vertex for c in corners]
        points = [[None] * 5 for _ in range(4)]  # per corner: P, Ep, Em, Fp, Fm as (vertices, weights)
        for k, c in enumerate(corners):
            points[k][0], points[k][1], points[k][2] = _edge_points(c, quad, k)
        for k in range(4):
            points[k][3], points[k][4] = _face_points(corners, points, quad, k)
        for k in range(4):
            for j in range(5):
                vertices, weights = points[k][j]
                sizes.append(len(vertices))
                cols += vertices
                vals += weights
    if not sizes:
        return sparse.csr_matrix((0, level.vertex_count))
    # Repeated vertices within a point (combinations of combinations) are summed by the conversion.
    rows = np.repeat(np.arange(len(sizes)), sizes)  # points in order: 20 a face, 5 a corner
    return sparse.coo_matrix((np.array(vals), (rows, np.array(cols, dtype=np.int64))),
                             shape=(20 * len(faces), level.vertex_count)).tocsr()


def _point(vertices, weights) -> tuple[list, list]:
    """A point as (vertices, weights), plain lists: the points are small, and
    NumPy's per-call cost would dominate building them."""
    return list(vertices), list(weights)


def _sum(*terms) -> tuple[list, list]:
    """A combination of points given as (coefficient, (vertices, weights))."""
    vertices, weights = [], []
    for coefficient, (v, w) in terms:
        vertices += v
        weights += [coefficient * x for x in w]
    return vertices, weights


def _edge_points(c: _Corner, quad: list[int], k: int):
    """P, Ep and Em of corner ``k``."""
    following, previous = quad[(k + 1) % 4], quad[(k + 3) % 4]
    if c.sharp:  # OpenSubdiv's approximation at a sharp corner
        return (_point([c.vertex], [1.0]), _point([c.vertex, following], [2.0 / 3.0, 1.0 / 3.0]),
                _point([c.vertex, previous], [2.0 / 3.0, 1.0 / 3.0]))
    if not c.boundary:
        weights = _interior_weights(c.faces, c.at)
    elif c.faces > 1:
        weights = _boundary_weights(c.valence, c.at)
    else:  # a one-face corner
        return (_point([c.vertex, following, previous], [4.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0]),
                _point([c.vertex, following], [2.0 / 3.0, 1.0 / 3.0]),
                _point([c.vertex, previous], [2.0 / 3.0, 1.0 / 3.0]))
    vertices = [c.vertex] + c.ring
    return tuple((vertices, w) for w in weights)


def _face_points(corners: list[_Corner], points, quad: list[int], k: int):
    """Fp and Fm of corner ``k`` (its edge points and its neighbours' must be known)."""
    c = corners[k]
    following, previous = (k + 1) % 4, (k + 3) % 4
    regular_plus = c.regular and corners[following].regular
    regular_minus = c.regular and corners[previous].regular
    copied_plus = copied_minus = False
    if c.boundary:
        on_plus, on_minus = c.at == 0, c.at == c.faces - 1
        if c.faces > 1:
            if on_plus:
                regular_plus, copied_plus = regular_minus, not regular_minus
            if on_minus:
                regular_minus, copied_minus = regular_plus, not regular_plus
        else:
            regular_plus = regular_minus = True
    regular_point = _point([quad[k], quad[previous], quad[following], quad[(k + 2) % 4]],
                           [4.0 / 9.0, 2.0 / 9.0, 2.0 / 9.0, 1.0 / 9.0])
    if c.apart:
        return regular_point, regular_point
    plus = minus = None
    if regular_plus:
        plus = regular_point
    elif not copied_plus:
        plus = _irregular_face_point(c, corners[following], points[k][0], points[k][1], points[following][2],
                                     c.at, 1.0)
    if regular_minus:
        minus = regular_point
    elif not copied_minus:
        minus = _irregular_face_point(c, corners[previous], points[k][0], points[k][2], points[previous][1],
                                      (c.at + 1) % max(c.valence, 1), -1.0)
    if copied_plus:
        plus = minus
    if copied_minus:
        minus = plus
    return plus, minus


def _irregular_face_point(near: _Corner, far: _Corner, p, e_near, e_far, edge: int, sign: float):
    """OpenSubdiv's face point next to ring edge ``edge`` of the near corner."""
    valence, ring = near.valence, near.ring
    before, after = (edge + valence - 1) % valence, (edge + 1) % valence
    slots = [(2 * before, -sign / 9.0), (2 * before + 1, -sign / 18.0), (2 * edge + 1, sign / 18.0),
             (2 * after, sign / 9.0)]
    extra = _point([ring[s] for s, _ in slots if s < len(ring)], [w for s, w in slots if s < len(ring)])
    return _sum((far.cos / 3.0, p), ((3.0 - 2.0 * near.cos - far.cos) / 3.0, e_near), (2.0 * near.cos / 3.0, e_far),
                (1.0, extra))


# Gregory points to the 16 points of a B-spline patch (OpenSubdiv's BSplineConverter::convertFromGregory): each
# B-spline point combines the Gregory points of one corner quadrant with one of three weight sets.
_CORNER_WEIGHTS = np.array([49, -42, -42, 36, -14, -14, 12, 12, 4], dtype=np.float64)
_BOUNDARY_WEIGHTS = np.array([-14, 12, 7, -6, 4, -2], dtype=np.float64)
_INTERIOR_WEIGHTS = np.array([4, -2, -2, 1], dtype=np.float64)
_P = ((3, 1, 2, 0, 8, 18, 7, 16, 13), (8, 6, 7, 5, 3, 13, 12, 1, 18), (13, 11, 12, 10, 18, 8, 17, 6, 3),
      (18, 16, 17, 15, 13, 3, 2, 11, 8))
_EP = ((3, 1, 8, 7, 18, 13), (8, 6, 13, 12, 3, 18), (13, 11, 18, 17, 8, 3), (18, 16, 3, 2, 13, 8))
_EM = ((3, 2, 18, 16, 8, 13), (8, 7, 3, 1, 13, 18), (13, 12, 8, 6, 18, 3), (18, 17, 13, 11, 3, 8))
_F = ((3, 8, 18, 13), (8, 13, 3, 18), (13, 18, 8, 3), (18, 3, 13, 8))
_BSPLINE_ROWS = ((_P[0], _CORNER_WEIGHTS), (_EP[0], _BOUNDARY_WEIGHTS), (_EM[1], _BOUNDARY_WEIGHTS),
                 (_P[1], _CORNER_WEIGHTS), (_EM[0], _BOUNDARY_WEIGHTS), (_F[0], _INTERIOR_WEIGHTS),
                 (_F[1], _INTERIOR_WEIGHTS), (_EP[1], _BOUNDARY_WEIGHTS), (_EP[3], _BOUNDARY_WEIGHTS),
                 (_F[3], _INTERIOR_WEIGHTS), (_F[2], _INTERIOR_WEIGHTS), (_EM[2], _BOUNDARY_WEIGHTS),
                 (_P[3], _CORNER_WEIGHTS), (_EM[3], _BOUNDARY_WEIGHTS), (_EP[2], _BOUNDARY_WEIGHTS),
                 (_P[2], _CORNER_WEIGHTS))


def _gregory_to_bspline() -> np.ndarray:
    """The (16, 20) matrix from Gregory points to B-spline points, rows in the B-spline grid's order (row by
    row from corner 0, u along a row)."""
    matrix = np.zeros((16, 20))
    for row, (indices, weights) in enumerate(_BSPLINE_ROWS):
        np.add.at(matrix[row], list(indices), weights)
    return matrix


#: Gregory points to the control points of the B-spline patch that OpenSubdiv's B-spline end caps use.
GREGORY_TO_BSPLINE = _gregory_to_bspline()


def bspline_end_caps(gregory: sparse.csr_matrix) -> sparse.csr_matrix:
    """(16 F, V) B-spline end caps from (20 F, V) Gregory points: each patch's
    Gregory points mapped to 16 B-spline points that approximate it (the
    rational interior blend is dropped; the corners, edges and their tangents
    are kept)."""
    count = gregory.shape[0] // 20
    change = sparse.block_diag([sparse.csr_matrix(GREGORY_TO_BSPLINE)] * count, format="csr") if count else \
        sparse.csr_matrix((0, 0))
    return (change @ gregory).tocsr() if count else sparse.csr_matrix((0, gregory.shape[1]))


def evaluate_gregory_net(points: np.ndarray, u: float = 0.5, v: float = 0.5) -> np.ndarray:
    """The 4 x 4 Bezier nets (N, 16, C), rows along v, of Gregory patches (N, 20, C) at (u, v): each
    interior point its corner's two face points blended there."""
    n = len(points)
    u = np.broadcast_to(np.asarray(u, dtype=np.float64), (n,))
    v = np.broadcast_to(np.asarray(v, dtype=np.float64), (n,))
    net = _gregory_net(points, u[:, None], v[:, None])
    return np.stack([net[i, j] for j in range(4) for i in range(4)], axis=1)


def _gregory_net(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> dict:
    """The Bezier net {(i along u, j along v): (N, C)} of Gregory patches at (u, v) (N, 1) each."""
    g = lambda i: points[:, i]  # noqa: E731
    eps = 1e-12

    def blend(a, b, wa, wb):
        return (wa * a + wb * b) / np.maximum(wa + wb, eps)
    interior = {
        (1, 1): blend(g(3), g(4), u, v),                  # corner 0: Fp0 near v = 0, Fm0 near u = 0
        (2, 1): blend(g(8), g(9), v, 1 - u),              # corner 1: Fp1 near u = 1, Fm1 near v = 0
        (2, 2): blend(g(13), g(14), 1 - u, 1 - v),        # corner 2: Fp2 near v = 1, Fm2 near u = 1
        (1, 2): blend(g(18), g(19), 1 - v, u),            # corner 3: Fp3 near u = 0, Fm3 near v = 1
    }
    return {(0, 0): g(0), (1, 0): g(1), (2, 0): g(7), (3, 0): g(5),
            (0, 1): g(2), (3, 1): g(6),
            (0, 2): g(16), (3, 2): g(12),
            (0, 3): g(15), (1, 3): g(17), (2, 3): g(11), (3, 3): g(10), **interior}


def evaluate_gregory(points: np.ndarray, u: np.ndarray, v: np.ndarray):
    """Gregory patches (N, 20, C) at (u, v): position, d/du, d/dv. The
    interior Bezier points blend each corner's face points: Fp weighs most
    along the edge of Ep, Fm along the edge of Em (the derivatives treat the
    blend as fixed at the point, which is exact on the edges and at corners,
    where neighbouring patches meet)."""
    u = np.asarray(u, dtype=np.float64)[:, None]
    v = np.asarray(v, dtype=np.float64)[:, None]
    net = _gregory_net(points, u, v)
    bu, du = _bernstein(u[:, 0])
    bv, dv = _bernstein(v[:, 0])
    position = sum(bu[:, i, None] * bv[:, j, None] * net[i, j] for i in range(4) for j in range(4))
    d_u = sum(du[:, i, None] * bv[:, j, None] * net[i, j] for i in range(4) for j in range(4))
    d_v = sum(bu[:, i, None] * dv[:, j, None] * net[i, j] for i in range(4) for j in range(4))
    return position, d_u, d_v


def _bernstein(t: np.ndarray):
    s = 1.0 - t
    weights = np.stack([s ** 3, 3 * t * s ** 2, 3 * t ** 2 * s, t ** 3], axis=1)
    derivatives = np.stack([-3 * s ** 2, 3 * s ** 2 - 6 * t * s, 6 * t * s - 3 * t ** 2, 3 * t ** 2], axis=1)
    return weights, derivatives
