"""A feature-adaptive patch table (OpenSubdiv's scheme): faces whose
neighbourhood is regular become bicubic B-spline patches of 16 control
points; the rest are refined, and their children tried again, down to an
isolation level; what is still irregular there is drawn as bilinear quads
through the limit positions of its corners.

Regular faces are quads whose four vertices are regular: valence 4 inside
with no sharp edges, valence 3 on a boundary (boundary patches), or a
one-face corner with the edge-and-corner rule (corner patches). Boundary
and corner patches get their missing control points by linear
extrapolation across the boundary, which reproduces the boundary's
infinitely sharp crease, so the GPU evaluates every regular patch with the
same B-spline basis. Every control point is a stencil over the control
mesh's vertices, so animating the mesh re-evaluates a patch table with one
sparse product.

The table is built from uniform refinement of the whole mesh, of which only
the faces the feature-adaptive walk selects are kept (OpenSubdiv refines
only near the features; the selected patches are the same).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from ...errors import ConfigError
from .limit import limit_stencils
from .mesh import ControlMesh
from .topology import INFINITE, Level

# The 4x4 grid position of each face corner and, for the corner's three outer
# neighbours (-u', -v', diagonal), their grid positions, for corners 0..3.
_CORNER_SLOT = (5, 6, 10, 9)
_OUTER_SLOTS = ((4, 1, 0), (2, 7, 3), (11, 14, 15), (13, 8, 12))
# The grid rows or columns a boundary edge 0..3 of the face leaves empty.
_EDGE_SLOTS = ((0, 1, 2, 3), (3, 7, 11, 15), (12, 13, 14, 15), (0, 4, 8, 12))


@dataclass(frozen=True)
class PatchTable:
    """Patches over a control mesh.

    ``regular``: (16 P, V) stencils, the 4x4 control points of each B-spline
    patch row by row (u along a row, v down the columns; the patch's face
    corners are points 5, 6, 10, 9). ``irregular``: (4 P, V) stencils, the
    limit positions of the corners of each bilinear quad. For either kind,
    ``*_faces`` is the control face it lies in, ``*_levels`` the refinement
    level it was made at, and ``*_domains`` the (2, 3) affine map from the
    patch's (u, v, 1) to the control face's parameters (for a control face
    that is not a quad, to those of its sub-face ``*_subfaces``)."""

    regular: sparse.csr_matrix
    regular_faces: np.ndarray
    regular_subfaces: np.ndarray
    regular_levels: np.ndarray
    regular_domains: np.ndarray
    irregular: sparse.csr_matrix
    irregular_faces: np.ndarray
    irregular_subfaces: np.ndarray
    irregular_levels: np.ndarray
    irregular_domains: np.ndarray
    isolation: int

    @property
    def patch_counts(self) -> tuple[int, int]:
        """(regular, irregular) patches."""
        return len(self.regular_faces), len(self.irregular_faces)

    @property
    def nonzeros(self) -> int:
        """Stencil weights in the table."""
        return int(self.regular.nnz + self.irregular.nnz)

    def control_points(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(regular (P, 16, C), irregular (P, 4, C)) patch points for control-vertex values (V, C)."""
        regular = (self.regular @ values).reshape(-1, 16, values.shape[1])
        irregular = (self.irregular @ values).reshape(-1, 4, values.shape[1])
        return regular, irregular

    def evaluate(self, values: np.ndarray, kind: str, patches, u, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, d/du and d/dv of ``kind`` ("regular" or "irregular") patches
        ``patches`` at parameters ``u``, ``v`` (arrays of one length)."""
        patches = np.asarray(patches, dtype=np.int64)
        u = np.asarray(u, dtype=np.float64)
        v = np.asarray(v, dtype=np.float64)
        regular, irregular = self.control_points(values)
        if kind == "regular":
            return evaluate_bspline(regular[patches], u, v)
        return evaluate_bilinear(irregular[patches], u, v)


def bspline_basis(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The uniform cubic B-spline's four weights and their derivatives at t: (N, 4) each."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1.0 - t
    weights = np.concatenate([s ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3], 1) / 6
    derivatives = np.concatenate([-3 * s ** 2, 9 * t ** 2 - 12 * t, -9 * t ** 2 + 6 * t + 3, 3 * t ** 2], 1) / 6
    return weights, derivatives


def evaluate_bspline(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bicubic B-spline patches (N, 16, C) at (u, v): position, d/du, d/dv."""
    grid = points.reshape(len(points), 4, 4, -1)  # [patch, row (v), column (u), component]
    bu, du = bspline_basis(u)
    bv, dv = bspline_basis(v)
    position = np.einsum("nj,ni,njic->nc", bv, bu, grid)
    d_u = np.einsum("nj,ni,njic->nc", bv, du, grid)
    d_v = np.einsum("nj,ni,njic->nc", dv, bu, grid)
    return position, d_u, d_v


def evaluate_bilinear(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bilinear quads (N, 4, C), corners counter-clockwise from (0, 0): position, d/du, d/dv."""
    u, v = u[:, None], v[:, None]
    c0, c1, c2, c3 = points[:, 0], points[:, 1], points[:, 2], points[:, 3]
    position = (1 - u) * (1 - v) * c0 + u * (1 - v) * c1 + u * v * c2 + (1 - u) * v * c3
    return position, (1 - v) * (c1 - c0) + v * (c2 - c3), (1 - u) * (c3 - c0) + u * (c2 - c1)


def regular_vertices(level: Level) -> np.ndarray:
    """Vertices around which the scheme is the uniform B-spline's: valence 4
    and smooth inside, valence 3 on a boundary with only the boundary sharp,
    or a one-face corner that the boundary rule keeps sharp."""
    rings = level.rings()
    sharp = level.sharp_edge_count()
    quads = rings.all_quads & level.vertex_used
    smooth_vertex = level.vertex_sharpness == 0
    interior = ~level.is_boundary_vertex & (rings.face_count == 4) & (sharp == 0) & smooth_vertex
    boundary = level.is_boundary_vertex & (rings.face_count == 2) & (rings.edge_count == 3) & (sharp == 2) & smooth_vertex
    corner = level.is_boundary_vertex & (rings.face_count == 1) & (rings.edge_count == 2) & (sharp == 2) & \
        (level.vertex_sharpness >= INFINITE)
    return quads & (interior | boundary | corner)


def gather_regular(level: Level, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grid, combination, found) for candidate quad faces: the (P, 16) grid
    vertices (-1 where missing), each control point as a (P, 16, 16)
    combination of the grid's points (missing ones extrapolated), and which
    faces are regular (their missing points lie exactly across boundary edges)."""
    rings = level.rings()
    count = len(faces)
    grid = np.full((count, 16), -1, dtype=np.int64)
    offsets = level.face_offsets[faces]
    boundary_edge = np.zeros((count, 4), dtype=bool)
    for k in range(4):
        corner = offsets + k
        vertex = level.corner_vertex[corner]
        position = np.argmax(rings.corner[vertex] == corner[:, None], axis=1)
        edges, faces_around = rings.edge_count[vertex], rings.face_count[vertex]
        grid[:, _CORNER_SLOT[k]] = vertex
        for offset, slot, table, limit in ((2, _OUTER_SLOTS[k][0], rings.other, edges),
                                           (3, _OUTER_SLOTS[k][1], rings.other, edges),
                                           (2, _OUTER_SLOTS[k][2], rings.diagonal, faces_around)):
            index = (position + offset) % 4
            present = index < limit
            grid[present, slot] = table[vertex[present], index[present]]
        boundary_edge[:, k] = level.is_boundary_edge[level.corner_edge[corner]]
    expected = np.zeros((count, 16), dtype=bool)
    for k in range(4):
        expected[np.ix_(boundary_edge[:, k], _EDGE_SLOTS[k])] = True
    found = np.all((grid < 0) == expected, axis=1)
    combination = np.zeros((count, 16, 16))
    combination[:, np.arange(16), np.arange(16)] = (grid >= 0)
    # Extrapolate across boundaries: columns of the middle rows, then whole rows.
    for edge, (outer, inner, far) in ((3, (4, 5, 6)), (3, (8, 9, 10)), (1, (7, 6, 5)), (1, (11, 10, 9))):
        rows = boundary_edge[:, edge]
        combination[rows, outer] = 2 * combination[rows, inner] - combination[rows, far]
    for edge, triples in ((0, [(j, j + 4, j + 8) for j in range(4)]), (2, [(j + 12, j + 8, j + 4) for j in range(4)])):
        rows = boundary_edge[:, edge]
        for outer, inner, far in triples:
            combination[rows, outer] = 2 * combination[rows, inner] - combination[rows, far]
    # The end columns of the outer rows, where only the column lies across a boundary.
    for column_edge, row_edge, (outer, inner, far) in ((3, 0, (0, 1, 2)), (3, 2, (12, 13, 14)),
                                                       (1, 0, (3, 2, 1)), (1, 2, (15, 14, 13))):
        rows = boundary_edge[:, column_edge] & ~boundary_edge[:, row_edge]
        combination[rows, outer] = 2 * combination[rows, inner] - combination[rows, far]
    return grid, combination, found


def _child_domains(level: Level, faces: np.ndarray, domains: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The child faces of ``faces`` (one per corner) and their domains: the
    child at corner k spans corner k, the midpoints of edges k and k - 1, and
    the centre, in the parent's parameters (for quads)."""
    counts = level.face_counts[faces]
    within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    children = np.repeat(level.face_offsets[faces], counts) + within  # child faces are numbered by parent corner
    parent = np.repeat(np.arange(len(faces)), counts)
    k = children - level.face_offsets[faces[parent]]
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    here, after, before = corners[k % 4], corners[(k + 1) % 4], corners[(k + 3) % 4]
    local = np.stack([(after - here) / 2, (before - here) / 2, here], axis=2)  # (N, 2, 3): u axis, v axis, origin
    outer = domains[parent]
    composed = np.einsum("nij,njk->nik", outer[:, :, :2], local)
    composed[:, :, 2] += outer[:, :, 2]
    return children, composed


def build_patch_table(mesh: ControlMesh, isolation: int = 3) -> PatchTable:
    """The feature-adaptive patch table of ``mesh``, isolating irregular
    features down to level ``isolation``."""
    if not 0 <= int(isolation) <= 6:
        raise ConfigError(f"isolation level {isolation} is outside 0..6",
                          hint="deeper isolation multiplies the patches by four per level; 3 is usual")
    base = mesh.base
    identity = np.tile(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), (base.face_count, 1, 1))
    active = np.arange(base.face_count)
    base_face, subface, domains = active.copy(), np.full(base.face_count, -1), identity
    regular_parts, irregular = [], None
    for depth in range(int(isolation) + 1):
        level = mesh.level(depth)
        regular_vertex = regular_vertices(level)
        quad = level.face_counts[active] == 4
        corners_regular = np.zeros(len(active), dtype=bool)
        quads = active[quad]
        if len(quads):
            corner_vertices = level.corner_vertex[level.face_offsets[quads][:, None] + np.arange(4)]
            corners_regular[quad] = np.all(regular_vertex[corner_vertices], axis=1)
        candidates = np.flatnonzero(corners_regular)
        grid, combination, found = gather_regular(level, active[candidates])
        chosen = candidates[found]
        if len(chosen):
            regular_parts.append((depth, active[chosen], grid[found], combination[found], base_face[chosen],
                                  subface[chosen], domains[chosen]))
        rest = np.ones(len(active), dtype=bool)
        rest[chosen] = False
        if depth == int(isolation):
            irregular = (depth, active[rest], base_face[rest], subface[rest], domains[rest])
            break
        children, child_domains = _child_domains(level, active[rest], domains[rest])
        parent = np.repeat(np.flatnonzero(rest), level.face_counts[active[rest]])
        child_base, child_sub = base_face[parent], subface[parent]
        if depth == 0:  # the children of a control face that is not a quad are its sub-faces
            not_quad = base.face_counts[child_base] != 4
            child_sub = np.where(not_quad, children - base.face_offsets[child_base], child_sub)
            child_domains[not_quad] = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        active, base_face, subface, domains = children, child_base, child_sub, child_domains
    return _assemble(mesh, regular_parts, irregular, int(isolation))


def _assemble(mesh: ControlMesh, regular_parts, irregular, isolation: int) -> PatchTable:
    V = mesh.vertex_count
    blocks, faces, subs, levels, domains = [], [], [], [], []
    for depth, _, grid, combination, base_face, subface, domain in regular_parts:
        count = len(grid)
        patch, slot, source = np.nonzero(combination)
        rows = patch * 16 + slot
        cols = grid[patch, source]
        local = sparse.coo_matrix((combination[patch, slot, source], (rows, cols)),
                                  shape=(16 * count, mesh.level(depth).vertex_count)).tocsr()
        blocks.append(local @ mesh.stencils(depth))
        faces.append(base_face)
        subs.append(subface)
        levels.append(np.full(count, depth))
        domains.append(domain)
    regular = sparse.vstack(blocks, format="csr") if blocks else sparse.csr_matrix((0, V))
    depth, irregular_faces, base_face, subface, domain = irregular
    level = mesh.level(depth)
    corners = level.corner_vertex[level.face_offsets[irregular_faces][:, None] + np.arange(4)] \
        if len(irregular_faces) else np.zeros((0, 4), dtype=np.int64)
    if len(irregular_faces):
        limits = limit_stencils(mesh, depth).position
        irregular_stencils = limits[corners.ravel()]
    else:
        irregular_stencils = sparse.csr_matrix((0, V))

    def join(parts, empty):
        return np.concatenate(parts) if parts else empty
    return PatchTable(
        regular.astype(np.float32), join(faces, np.zeros(0, np.int64)), join(subs, np.zeros(0, np.int64)),
        join(levels, np.zeros(0, np.int64)), join(domains, np.zeros((0, 2, 3))),
        irregular_stencils.astype(np.float32).tocsr(), base_face, subface, np.full(len(irregular_faces), depth),
        domain, isolation)
