"""The limit position and tangents at every vertex of a uniform level, as
OpenSubdiv's limit stencil tables make them: each vertex is found in the
feature-adaptive patch table and the B-spline patch that holds it is
evaluated there (16 weights over its control points, themselves stencils
over the control mesh), which is exact, since regular patches are the
limit surface. The vertices no regular patch holds (extraordinary
vertices, features that have not decayed by the level) take the exact
masks of :mod:`~demoengine.geometry.subdivision.limit` at the corners of
the end-cap faces they are.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from .evaluate import LimitTable
from .limit import LimitStencils
from .mesh import ControlMesh, _check_level
from .patches import PatchTable, bspline_basis, build_patch_table, find_cells, local_parameters, locate_regular
from .topology import TopologyError

_CORNERS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
_UNIT = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def vertex_locations(mesh: ControlMesh, level: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(control face, sub-face, u, v) of every vertex of uniform level ``level``:
    where on the control mesh it lies. A quad's parameters run from its first
    corner (u towards the second); a face that is not a quad is split into
    sub-faces, one per corner, each from its corner (u towards the edge's
    midpoint, the face point at (1, 1)); sub-face -1 means a quad."""
    faces, subs, uv, _ = _corner_locations(mesh, level)
    return faces, subs, uv[:, 0], uv[:, 1]


def _corner_locations(mesh: ControlMesh, level: int):
    """Each vertex of ``level`` as a corner of one face of that level (its
    "side", which decides which tangent plane a crease vertex takes): the
    control face and sub-face, the vertex's (u, v) there, and the centre of
    that face. A face point is corner 2 of the child at its face's first
    corner, an edge point corner 1 of the child at the corner its edge leaves,
    a vertex point corner 0 of the child at the vertex's corner; the child
    faces of a level are numbered by their parent's corners."""
    base = mesh.base
    first = _side_corners(base)
    depth = max(level, 1)  # a polygon has no parameters of its own: level 0 vertices are read as level 1's
    face = position = None
    for k in range(depth):
        parent = mesh.level(k)
        if k == 0:
            corner = first
        else:
            corner = parent.face_offsets[face] + position
        face = np.concatenate([parent.face_offsets, parent.edge_owner[:, 0], corner])
        position = np.concatenate([np.full(parent.face_count, 2), np.ones(parent.edge_count, np.int64),
                                   np.zeros(parent.vertex_count, np.int64)])
    if level == 0:  # the base vertices are the vertex points of level 1
        face, position = face[-base.vertex_count:], position[-base.vertex_count:]
    domains, face_of, sub_of = _face_domains(mesh, depth)
    chosen = domains[face]
    uv = _in_face(chosen, _CORNERS[position])
    centre = _in_face(chosen, np.full((len(face), 2), 0.5))
    return face_of[face], sub_of[face], uv, centre


def _face_domains(mesh: ControlMesh, depth: int):
    """For every face of level ``depth`` (>= 1): its (2, 3) map into its control
    face's (or sub-face's) parameters, the control face, and the sub-face."""
    base = mesh.base
    domains = np.tile(_UNIT, (base.face_count, 1, 1))
    face_of, sub_of = np.arange(base.face_count), np.full(base.face_count, -1)
    for k in range(depth):
        parent = mesh.level(k)
        polygon = parent.face_counts != 4
        owner = parent.corner_face
        within = np.arange(len(parent.corner_vertex)) - parent.face_offsets[owner]
        here, after, before = _CORNERS[within % 4], _CORNERS[(within + 1) % 4], _CORNERS[(within + 3) % 4]
        inner = np.stack([(after - here) / 2, (before - here) / 2, here], axis=2)
        outer = domains[owner]
        child = np.matmul(outer[:, :, :2], inner)
        child[:, :, 2] += outer[:, :, 2]
        child[polygon[owner]] = _UNIT
        sub_of = np.where(polygon[owner], within, sub_of[owner])
        face_of, domains = face_of[owner], child
    return domains, face_of, sub_of


def _side_corners(level) -> np.ndarray:
    """Each vertex's corner in the face whose side of a crease or corner its
    tangent plane takes, as OpenSubdiv takes it (Sdc's crease and corner
    tangent masks): its faces counter-clockwise from its boundary, or, inside,
    from its lowest-numbered face; a vertex on a crease takes the span of faces
    from the first of its two sharp edges in that order, any other (a corner,
    where every face has a plane of its own) the first face."""
    rings = level.rings()
    corners, edges = rings.corner, rings.edge
    count = (corners >= 0).sum(axis=1)
    faces = np.where(corners >= 0, level.corner_face[np.maximum(corners, 0)], np.iinfo(np.int64).max)
    shift = np.where(level.is_boundary_vertex, 0, np.argmin(faces, axis=1))  # where each ring starts
    width = corners.shape[1]
    order = (shift[:, None] + np.arange(width)[None, :]) % np.maximum(count, 1)[:, None]  # ring index by place
    sharp = (edges >= 0) & (level.edge_sharpness[np.maximum(edges, 0)] > 0)
    sharp_in_order = np.take_along_axis(sharp, order, axis=1) & (np.arange(width)[None, :] < count[:, None])
    crease = (sharp_in_order.sum(axis=1) == 2) & ~level.is_boundary_vertex
    place = np.where(crease, np.argmax(sharp_in_order, axis=1), 0)
    chosen = order[np.arange(level.vertex_count), place]
    return np.maximum(corners[np.arange(level.vertex_count), chosen], 0)  # (0 for a vertex no face uses)


def _in_face(domains: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Points (u, v) of faces with affine maps ``domains`` in their control face's parameters."""
    return np.matmul(domains[:, :, :2], uv[:, :, None])[:, :, 0] + domains[:, :, 2]


def limit_stencils(mesh: ControlMesh, level: int) -> LimitStencils:
    """The limit position and tangents of every vertex of ``level``, as
    stencils over the control vertices (normal: ``cross(tangent_u,
    tangent_v)``), fused for per-frame evaluation."""
    n = _check_level(level)
    table = build_patch_table(mesh, isolation=min(max(n, 1), 6), exact=True)
    faces, subs, uv, centre = _corner_locations(mesh, n)
    patch, local = locate_regular(table, faces, subs, centre, uv)
    local_u, local_v = local[:, 0], local[:, 1]
    covered = np.flatnonzero(patch >= 0)
    rest = np.flatnonzero(patch < 0)
    points = patch[covered][:, None] * 16 + np.arange(16)
    lengths = np.diff(table.regular.indptr)
    simple = np.all(lengths[points] == 1, axis=1)  # every control point one control vertex (most patches)
    plain, plain_points = covered[simple], points[simple]
    # The general rows (patches whose points are combinations, end-cap corners): entries, made canonical.
    count = int((~simple).sum())
    basis = _basis(local_u[covered[~simple]], local_v[covered[~simple]])
    rows, columns, weights = _patch_entries(table, np.arange(count), points[~simple], basis)
    if len(rest):
        corner = _end_cap_corners(table, faces[rest], subs[rest], centre[rest], uv[rest])
        extra = _mask_entries(table, count + np.arange(len(rest)), corner)
        rows, columns = np.concatenate([rows, extra[0]]), np.concatenate([columns, extra[1]])
        weights = np.concatenate([weights, extra[2]])
    shape = (count + len(rest), mesh.vertex_count)
    # Three conversions of the same (row, column) entries give one structure (duplicates summed, zeros kept).
    general = [sparse.coo_matrix((weights[:, k], (rows, columns)), shape=shape).tocsr() for k in range(3)]
    # The table: the plain rows first (16 entries each, straight from the basis: their control points are
    # control vertices with weight 1, as rows summing to 1 with one entry must be), then the general ones.
    head = 16 * len(plain)
    table_weights = np.empty((3, head + general[0].nnz), dtype=np.float32)
    first = table.regular.indptr[plain_points]
    _basis(local_u[plain], local_v[plain], out=table_weights[:, :head].reshape(3, len(plain), 16))
    for k in range(3):
        table_weights[k, head:] = general[k].data
    indices = np.concatenate([table.regular.indices[first].ravel(), general[0].indices])
    indptr = np.concatenate([np.arange(0, head, 16), head + general[0].indptr])
    order = np.concatenate([plain, covered[~simple], rest])
    return LimitStencils(LimitTable(indptr, indices, table_weights, order, mesh.vertex_count))


def _basis(u: np.ndarray, v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(3, n, 16) bicubic B-spline weights of the 16 control points (row by
    row), and of their u and v derivatives, at (u, v) (into ``out`` when given)."""
    bu, du = bspline_basis(u)
    bv, dv = bspline_basis(v)
    basis = (np.empty((3, len(u), 16)) if out is None else out).reshape(3, len(u), 4, 4)
    bu, du, bv, dv = (a.astype(basis.dtype, copy=False) for a in (bu, du, bv, dv))
    np.multiply(bv[:, :, None], bu[:, None, :], out=basis[0])
    np.multiply(bv[:, :, None], du[:, None, :], out=basis[1])
    np.multiply(dv[:, :, None], bu[:, None, :], out=basis[2])
    return basis.reshape(3, len(u), 16)


def _patch_entries(table: PatchTable, rows: np.ndarray, points: np.ndarray,
                   basis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, control vertex, (position, d/du, d/dv) weight) entries of patches
    evaluated with ``basis``: each basis weight times its control point's stencil."""
    regular = table.regular
    point = points.ravel()
    lengths = np.diff(regular.indptr)[point]
    total = int(lengths.sum())
    source = np.repeat(regular.indptr[point] - np.cumsum(lengths) + lengths, lengths) + np.arange(total)
    entry_rows = np.repeat(np.repeat(rows, 16), lengths)
    entry_weights = np.repeat(basis.reshape(3, -1).T, lengths, axis=0) * regular.data[source][:, None]
    return entry_rows, regular.indices[source].astype(np.int64), entry_weights


def _end_cap_corners(table: PatchTable, faces, subs, inside: np.ndarray, points: np.ndarray) -> np.ndarray:
    """For points no regular patch holds, the end-cap corner (4 patch + k) each is, taken on the end cap
    that holds the point ``inside`` its face (so a crease vertex keeps its side)."""
    found = find_cells(table.irregular_domains, table.irregular_faces, table.irregular_subfaces, faces, subs, inside)
    if np.any(found < 0):
        raise TopologyError("a vertex lies in no patch of the table (an internal error: please report it)")
    local = np.rint(local_parameters(table.irregular_domains[found], points)).astype(np.int64)
    corner = np.array([[0, 3], [1, 2]])[local[:, 0], local[:, 1]]  # (u, v) = (0,0) (1,0) (1,1) (0,1)
    return 4 * found + corner


def _mask_entries(table: PatchTable, rows: np.ndarray, corners: np.ndarray):
    """Entries of the exact limit masks the patch table keeps at end-cap corners,
    on the union of the three stencils' vertices (absent weights as zeros)."""
    parts = [m[corners].tocoo() for m in table.corner_limits]
    width = parts[0].shape[1]
    keys = np.concatenate([p.row.astype(np.int64) * width + p.col for p in parts])
    union, slot = np.unique(keys, return_inverse=True)
    weights = np.zeros((len(union), 3))
    start = 0
    for k, p in enumerate(parts):
        np.add.at(weights[:, k], slot[start:start + p.nnz], p.data)
        start += p.nnz
    return rows[union // width], union % width, weights
