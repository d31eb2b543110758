"""A feature-adaptive patch table (OpenSubdiv's scheme): faces whose
neighbourhood is regular become bicubic B-spline patches of 16 control
points; the rest are refined, and their children tried again, down to an
isolation level; what is still irregular there becomes an end cap: a
Gregory patch (as OpenSubdiv's), the B-spline patch fitted to it, or a
bilinear quad through its corners' limit positions.

Regular faces are quads whose four vertices are regular: valence 4 inside
with no sharp edges, valence 3 on a boundary (boundary patches), or a
one-face corner with the edge-and-corner rule (corner patches); at the
isolation level also vertices on infinitely sharp creases (see
:func:`regular_vertices`). Boundary, corner and crease patches get their
missing control points by linear extrapolation across the boundary, which
reproduces the boundary's infinitely sharp crease, so the GPU evaluates
every regular patch with the same B-spline basis. Every control point is a
stencil over the control mesh's vertices, so animating the mesh
re-evaluates a patch table with one sparse product.

Only the faces that are not yet patches are refined, with the ring of faces
their children need (:mod:`~demoengine.geometry.subdivision.adaptive`); the
patches are those a uniform refinement would select.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import sparse

from ...errors import ConfigError
from .adaptive import Region, base_region, limit_stencils_at, refine_region
from .evaluate import evaluate_bspline_compiled
from .gregory import bspline_end_caps, evaluate_gregory, gregory_points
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

    ``regular``: (16 P, V) stencils (float64; the GPU takes them as float32), the 4x4 control points of each B-spline
    patch row by row (u along a row, v down the columns; the patch's face
    corners are points 5, 6, 10, 9). ``irregular``: the end caps' points,
    as ``end_caps`` says: 20 a patch for "gregory" (OpenSubdiv's Gregory
    basis order, see :mod:`~demoengine.geometry.subdivision.gregory`), 16 for
    "bspline" (ordered as the regular patches'), 4 for "bilinear" (the
    corners' limit positions). :attr:`corner_limits` gives the exact limit
    stencils at the 4 corners of each end cap. For either kind,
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
    regular_boundary: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    regular_transition: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    irregular_boundary: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    end_caps: str = "gregory"
    end_cap_source: tuple | None = field(default=None, repr=False, compare=False)
    face_counts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    face_offsets: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    @cached_property
    def corner_limits(self) -> tuple[sparse.csr_matrix, sparse.csr_matrix, sparse.csr_matrix]:
        """(position, d/du, d/dv) exact limit stencils (4 F, control vertices)
        at the corners of the end caps, each taken on its end cap's side of a
        crease. Made when first asked for (only exact limit stencils and
        bilinear end caps need them), from the isolation level's piece kept
        in ``end_cap_source``."""
        level, stencils, faces, method = self.end_cap_source
        return _corner_limits(level, stencils, faces, method)

    @property
    def patch_counts(self) -> tuple[int, int]:
        """(regular, irregular) patches."""
        return len(self.regular_faces), len(self.irregular_faces)

    @property
    def nonzeros(self) -> int:
        """Stencil weights in the table."""
        return int(self.regular.nnz + self.irregular.nnz)

    def control_points(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(regular (P, 16, C), end caps (P, 20 or 4, C)) patch points for control-vertex values (V, C)."""
        regular = (self.regular @ values).reshape(-1, 16, values.shape[1])
        irregular = (self.irregular @ values).reshape(-1, END_CAP_POINTS[self.end_caps], values.shape[1])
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
        if self.end_caps == "gregory":
            return evaluate_gregory(irregular[patches], u, v)
        if self.end_caps == "bspline":
            return evaluate_bspline(irregular[patches], u, v)
        return evaluate_bilinear(irregular[patches], u, v)


    def locate(self, faces, u, v, subfaces=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """OpenSubdiv's PatchMap: for points (control face, u, v) (and, on
        faces that are not quads, sub-face), the patch holding each and the
        point's (u, v) in it. Returns (kind: 0 regular, 1 end cap, -1 none;
        patch index in its kind; local (u, v) (N, 2)). A point on an edge
        between patches is given to one of them."""
        faces = np.asarray(faces, dtype=np.int64)
        subfaces = np.full(len(faces), -1) if subfaces is None else np.asarray(subfaces, dtype=np.int64)
        points = np.stack([np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)], axis=1)
        inside = np.clip(points, 0.0, np.nextafter(1.0, 0.0))  # a point on the far edge looks in the last cell
        kind = np.full(len(faces), -1)
        patch = np.full(len(faces), -1)
        local = np.zeros((len(faces), 2))
        for which, domains, of_face, of_sub in ((0, self.regular_domains, self.regular_faces, self.regular_subfaces),
                                                (1, self.irregular_domains, self.irregular_faces,
                                                 self.irregular_subfaces)):
            looking = np.flatnonzero(kind < 0)
            if not len(looking) or not len(domains):
                continue
            found = find_cells(domains, of_face, of_sub, faces[looking], subfaces[looking], inside[looking])
            hit = looking[found >= 0]
            kind[hit], patch[hit] = which, found[found >= 0]
            local[hit] = local_parameters(domains[patch[hit]], points[hit])
        return kind, patch, local

    def face_varying(self, corner_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-corner data of the control mesh (texture coordinates: one row
        per face corner, in face order) at the four corners of every patch,
        (regular (P, 4, C), end caps (P, 4, C)), corners counter-clockwise from
        the patch's (0, 0): interpolated linearly over each control face (each
        sub-face of a polygon: its corner, its edges' midpoints and the face's
        centre), which is OpenSubdiv's linear face-varying interpolation.
        Inside a patch the data is bilinear in the patch's (u, v)."""
        return (self._corner_data(corner_values, self.regular_faces, self.regular_subfaces, self.regular_domains),
                self._corner_data(corner_values, self.irregular_faces, self.irregular_subfaces,
                                  self.irregular_domains))

    def _corner_data(self, corner_values, faces, subfaces, domains) -> np.ndarray:
        values = np.asarray(corner_values, dtype=np.float64)
        if values.ndim == 1:
            values = values[:, None]
        counts, offsets = self.face_counts, self.face_offsets
        if len(values) != counts.sum():
            raise ConfigError(f"{len(values)} corner values for a control mesh of {counts.sum()} face corners")
        corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        points = np.einsum("nij,kj->nki", domains[:, :, :2], corners) + domains[:, None, :, 2]  # (P, 4, 2)
        s, t = points[..., 0:1], points[..., 1:2]
        n = counts[faces]
        start = offsets[faces]
        quad = subfaces < 0
        k = np.where(quad, 0, subfaces)
        # The (sub-)face's own corners: a quad's four, or a sub-face's corner, next midpoint, centre, previous midpoint.
        first = values[start + k]
        following = values[start + (k + 1) % n]
        previous = values[start + (k + n - 1) % n]
        centre = np.zeros_like(first)
        for f in np.unique(faces[~quad]):  # polygons are few: their centres one by one
            rows = np.flatnonzero((faces == f) & ~quad)
            centre[rows] = values[offsets[f]:offsets[f] + counts[f]].mean(axis=0)
        c0 = first
        c1 = np.where(quad[:, None], following, (first + following) / 2)
        c2 = np.where(quad[:, None], values[start + (k + 2) % n], centre)
        c3 = np.where(quad[:, None], previous, (first + previous) / 2)
        c0, c1, c2, c3 = (a[:, None, :] for a in (c0, c1, c2, c3))
        return (1 - s) * (1 - t) * c0 + s * (1 - t) * c1 + s * t * c2 + (1 - s) * t * c3


def cell_keys(faces: np.ndarray, subfaces: np.ndarray, resolution: np.ndarray, i: np.ndarray,
              j: np.ndarray) -> np.ndarray:
    """One integer per dyadic cell: (control face, sub-face, resolution k, column i, row j) of a
    cell 2^-k wide in the face's (or sub-face's) parameters."""
    return (((np.asarray(faces, np.int64) * 64 + np.asarray(subfaces) + 1) * 16 + resolution) << 16) | (i << 8) | j


def _cell_index(domains: np.ndarray, faces: np.ndarray, subfaces: np.ndarray):
    """Sorted cell keys of patches with maps ``domains`` (their squares' centres), their order, their
    sizes and their resolutions."""
    size = np.linalg.norm(domains[:, :, 0], axis=1)
    resolution = np.rint(-np.log2(size)).astype(np.int64)
    centre = domains[:, :, 2] + 0.5 * (domains[:, :, 0] + domains[:, :, 1])
    cells = 2 ** resolution
    keys = cell_keys(faces, subfaces, resolution, np.floor(centre[:, 0] * cells).astype(np.int64),
                     np.floor(centre[:, 1] * cells).astype(np.int64))
    order = np.argsort(keys)
    return keys[order], order, size, resolution


def find_cells(domains, faces_of, subfaces_of, faces, subfaces, inside: np.ndarray) -> np.ndarray:
    """For points ``inside`` (N, 2) strictly within a cell of (control face,
    sub-face), the patch (of those with ``domains``) whose square holds each,
    or -1."""
    keys, order, _, resolution = _cell_index(domains, faces_of, subfaces_of)
    found = np.full(len(inside), -1, dtype=np.int64)
    looking = np.arange(len(inside))
    for k in np.unique(resolution):
        if not len(looking):
            break
        n = 2 ** int(k)
        cell = np.floor(inside[looking] * n).astype(np.int64)
        wanted = cell_keys(faces[looking], subfaces[looking], k, cell[:, 0], cell[:, 1])
        at = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
        hit = keys[at] == wanted
        found[looking[hit]] = order[at[hit]]
        looking = looking[~hit]
    return found


def local_parameters(domains: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 2) of control-face parameters in the (u, v) of patches with
    maps ``domains`` (N, 2, 3): a patch's map is a scaled rotation (quarter
    turns), so its inverse is its transpose over the scale squared."""
    size = np.linalg.norm(domains[:, :, 0], axis=1)
    local = np.einsum("nji,nj->ni", domains[:, :, :2], points - domains[:, :, 2]) / (size ** 2)[:, None]
    return np.clip(local, 0.0, 1.0)


def locate_regular(table: "PatchTable", faces, subfaces, inside, points) -> tuple[np.ndarray, np.ndarray]:
    """For points of control faces, each given with a point ``inside`` the
    face it is taken on (the side that counts at a crease), the regular patch
    holding that face (-1 where none does) and the point's (u, v) in it."""
    found = find_cells(table.regular_domains, table.regular_faces, table.regular_subfaces, faces, subfaces, inside)
    local = np.zeros((len(found), 2))
    hit = found >= 0
    local[hit] = local_parameters(table.regular_domains[found[hit]], points[hit])
    return found, local


def bspline_basis(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The uniform cubic B-spline's four weights and their derivatives at t: (N, 4) each."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1.0 - t
    weights = np.concatenate([s ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3], 1) / 6
    derivatives = np.concatenate([-3 * s ** 2, 9 * t ** 2 - 12 * t, -9 * t ** 2 + 6 * t + 3, 3 * t ** 2], 1) / 6
    return weights, derivatives


def evaluate_bspline(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bicubic B-spline patches (N, 16, C) at (u, v): position, d/du, d/dv (a compiled loop with the fast
    extra; else the three tensor-product weights of each point in one batched product)."""
    compiled = evaluate_bspline_compiled(points, u, v)
    if compiled is not None:
        return compiled
    bu, du = bspline_basis(u)
    bv, dv = bspline_basis(v)
    weights = np.stack([bv[:, :, None] * bu[:, None, :], bv[:, :, None] * du[:, None, :],
                        dv[:, :, None] * bu[:, None, :]], axis=1).reshape(len(points), 3, 16)
    out = np.matmul(weights, np.asarray(points, dtype=np.float64).reshape(len(points), 16, -1))
    return out[:, 0], out[:, 1], out[:, 2]


def evaluate_bilinear(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bilinear quads (N, 4, C), corners counter-clockwise from (0, 0): position, d/du, d/dv."""
    u, v = u[:, None], v[:, None]
    c0, c1, c2, c3 = points[:, 0], points[:, 1], points[:, 2], points[:, 3]
    position = (1 - u) * (1 - v) * c0 + u * (1 - v) * c1 + u * v * c2 + (1 - u) * v * c3
    return position, (1 - v) * (c1 - c0) + v * (c2 - c3), (1 - u) * (c3 - c0) + u * (c2 - c1)


def level_sharpness(level: Level, smooth_semi_sharp: bool) -> tuple[np.ndarray, np.ndarray]:
    """(edge, vertex) sharpness as the patches read it: as it is, or with what
    semi-sharpness is left read as smooth (OpenSubdiv's reading at the
    isolation level, an approximation there)."""
    if not smooth_semi_sharp:
        return level.edge_sharpness, level.vertex_sharpness
    return (np.where(level.edge_sharpness >= INFINITE, INFINITE, 0.0),
            np.where(level.vertex_sharpness >= INFINITE, INFINITE, 0.0))


def regular_vertices(level: Level, *, sharp_patches: bool = False, approximate: bool = False) -> np.ndarray:
    """Vertices around which the scheme is the uniform B-spline's: valence 4
    and smooth inside, valence 3 on a boundary with only the boundary sharp,
    or a one-face corner that the boundary rule keeps sharp. With
    ``sharp_patches`` (OpenSubdiv does it at the isolation level) also those
    on infinitely sharp creases whose faces meet the crease as faces meet a
    boundary: valence 4 inside with two opposite sharp edges, or every edge
    infinitely sharp (each face a corner patch) where the corner rule keeps
    the vertex in place. ``approximate`` makes OpenSubdiv's approximations
    there: what semi-sharpness is left is read as smooth (see
    :func:`level_sharpness`), and a one-face corner whose boundary rule is the
    crease rule is taken as a corner patch."""
    rings = level.rings()
    edge_sharpness, vertex_sharpness = level_sharpness(level, approximate)
    sharp = level.sharp_edge_count(edge_sharpness)
    quads = rings.all_quads & level.vertex_used
    smooth_vertex = vertex_sharpness == 0
    interior = ~level.is_boundary_vertex & (rings.face_count == 4) & (sharp == 0) & smooth_vertex
    boundary = level.is_boundary_vertex & (rings.face_count == 2) & (rings.edge_count == 3) & (sharp == 2) & smooth_vertex
    corner = level.is_boundary_vertex & (rings.face_count == 1) & (rings.edge_count == 2) & (sharp == 2) & \
        (vertex_sharpness >= INFINITE)
    regular = interior | boundary | corner
    regular &= rings.face_count == level.vertex_face_count  # one fan: not where the sheets of a non-manifold edge meet
    if sharp_patches:
        ring_sharp = (rings.edge >= 0) & (edge_sharpness[np.maximum(rings.edge, 0)] >= INFINITE)
        infinite = ring_sharp.sum(axis=1)
        opposite = (ring_sharp[:, 0] & ring_sharp[:, 2]) | (ring_sharp[:, 1] & ring_sharp[:, 3]) \
            if ring_sharp.shape[1] >= 4 else np.zeros(level.vertex_count, dtype=bool)
        crease = ~level.is_boundary_vertex & (rings.face_count == 4) & (sharp == 2) & (infinite == 2) & opposite & \
            smooth_vertex
        fixed = (infinite >= 3) | (vertex_sharpness >= INFINITE) | approximate  # the corner rule holds it
        every = (infinite == rings.edge_count) & (sharp == infinite) & fixed & \
            ((vertex_sharpness == 0) | (vertex_sharpness >= INFINITE))
        regular |= crease | every
    return quads & regular


def gather_regular(level: Level, faces: np.ndarray, sharp: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grid, found, boundary) for candidate quad faces: the (P, 16) grid
    vertices (-1 where missing), which faces are regular (their missing
    points lie exactly across boundary edges), and each face's boundary mask
    (bit j: edge j, from corner j to corner j + 1, is a boundary, or one of
    the edges ``sharp`` marks: the points across those are there, and are
    replaced by extrapolation as across a boundary)."""
    rings = level.rings()
    count = len(faces)
    grid = np.full((count, 16), -1, dtype=np.int64)
    offsets = level.face_offsets[faces]
    boundary = np.zeros(count, dtype=np.uint8)
    expected = np.zeros((count, 16), dtype=bool)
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
        edge = level.corner_edge[corner]
        on_boundary = level.is_boundary_edge[edge]
        across = on_boundary | (sharp[edge] if sharp is not None else False)
        boundary |= across.astype(np.uint8) << k
        expected[np.ix_(on_boundary, _EDGE_SLOTS[k])] = True
    found = np.all((grid < 0) == expected, axis=1)
    return grid, found, boundary


def _extrapolation(mask: int) -> np.ndarray:
    """The (16, 16) combination of a patch's grid points that makes its 16
    control points when the edges in ``mask`` are boundaries: the points
    across them are extrapolated linearly (columns of the middle rows, then
    whole rows, then the end columns of rows only a column crosses)."""
    across = [bool(mask >> k & 1) for k in range(4)]
    missing = np.zeros(16, dtype=bool)
    for k in range(4):
        if across[k]:
            missing[list(_EDGE_SLOTS[k])] = True
    combination = np.diag((~missing).astype(np.float64))
    for edge, (outer, inner, far) in ((3, (4, 5, 6)), (3, (8, 9, 10)), (1, (7, 6, 5)), (1, (11, 10, 9))):
        if across[edge]:
            combination[outer] = 2 * combination[inner] - combination[far]
    for edge, triples in ((0, [(j, j + 4, j + 8) for j in range(4)]), (2, [(j + 12, j + 8, j + 4) for j in range(4)])):
        if across[edge]:
            for outer, inner, far in triples:
                combination[outer] = 2 * combination[inner] - combination[far]
    for column_edge, row_edge, (outer, inner, far) in ((3, 0, (0, 1, 2)), (3, 2, (12, 13, 14)),
                                                       (1, 0, (3, 2, 1)), (1, 2, (15, 14, 13))):
        if across[column_edge] and not across[row_edge]:
            combination[outer] = 2 * combination[inner] - combination[far]
    return combination


#: The extrapolation of every boundary mask.
EXTRAPOLATION = np.stack([_extrapolation(mask) for mask in range(16)])


def _edge_masks(level: Level, faces: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """Per quad face, a 4-bit mask: bit j set where ``flags`` holds for the
    face across edge j (from corner j to corner j + 1); -1 across a boundary."""
    mask = np.zeros(len(faces), dtype=np.uint8)
    for j in range(4):
        edge = level.corner_edge[level.face_offsets[faces] + j]
        pair = level.edge_faces[edge]
        across = np.where(pair[:, 0] == faces, pair[:, 1], pair[:, 0])
        hit = flags[np.maximum(across, 0)] & (across >= 0)
        mask |= (hit.astype(np.uint8) << j)
    return mask


def _boundary_masks(level: Level, faces: np.ndarray) -> np.ndarray:
    """Per quad face, bit j set where edge j lies on the mesh's boundary."""
    mask = np.zeros(len(faces), dtype=np.uint8)
    for j in range(4):
        mask |= level.is_boundary_edge[level.corner_edge[level.face_offsets[faces] + j]].astype(np.uint8) << j
    return mask


#: End caps the table can make, and the points each has.
END_CAP_POINTS = {"gregory": 20, "bspline": 16, "bilinear": 4}


def build_patch_table(mesh: ControlMesh, isolation: int = 3, *, exact: bool = False,
                      end_caps: str = "gregory") -> PatchTable:
    """The feature-adaptive patch table of ``mesh``, isolating irregular
    features down to level ``isolation``: faces that are regular become
    B-spline patches where they are, the others are refined (with only the
    ring of faces their children need) and tried again. At the isolation
    level, as OpenSubdiv does, faces along infinitely sharp creases become
    patches too (the crease read as a boundary, which is exact), and two
    approximations are made: what semi-sharpness is left is read as smooth,
    and one-face corners that follow the crease rule are corner patches
    (``exact`` keeps such faces as end caps instead). What is irregular there
    becomes an end cap: a Gregory patch (``end_caps="gregory"``, as
    OpenSubdiv's default), the B-spline patch OpenSubdiv fits to it
    (``"bspline"``: 16 points, the regular patches' basis, so the GPU needs
    one evaluator) or a bilinear quad through its corners' limit positions
    (``"bilinear"``)."""
    if end_caps not in END_CAP_POINTS:
        raise ConfigError(f"end caps {end_caps!r} are not one of {tuple(END_CAP_POINTS)}")
    if not 0 <= int(isolation) <= 6:
        raise ConfigError(f"isolation level {isolation} is outside 0..6",
                          hint="deeper isolation multiplies the patches by four per level; 3 is usual")
    region = base_region(mesh.base)
    parts = []
    while True:
        level = region.level
        last = region.depth == int(isolation)
        regular_vertex = regular_vertices(level, sharp_patches=last, approximate=last and not exact)
        quad = level.face_counts[region.faces] == 4
        corners_regular = np.zeros(len(region.faces), dtype=bool)
        quads = region.faces[quad]
        if len(quads):
            corner_vertices = level.corner_vertex[level.face_offsets[quads][:, None] + np.arange(4)]
            corners_regular[quad] = np.all(regular_vertex[corner_vertices], axis=1)
        candidates = np.flatnonzero(corners_regular)
        edge_sharpness, _ = level_sharpness(level, last and not exact)
        sharp = (edge_sharpness >= INFINITE) & ~level.is_boundary_edge if last else None
        grid, found, boundary = gather_regular(level, region.faces[candidates], sharp)
        chosen = candidates[found]
        rest = np.ones(len(region.faces), dtype=bool)
        rest[chosen] = False
        refined = np.zeros(level.face_count, dtype=bool)  # the faces refined further: end caps are not
        if not last:
            refined[region.faces[rest]] = True
        faces = region.faces[chosen]
        parts.append(_regular_part(region, chosen, grid[found], boundary[found], _edge_masks(level, faces, refined)))
        if region.depth == int(isolation) or not rest.any():
            break
        region = refine_region(region, np.flatnonzero(rest), mesh.crease_method)
    return _assemble(mesh, parts, region, np.flatnonzero(rest), int(isolation), end_caps)


def _regular_part(region: Region, chosen: np.ndarray, grid: np.ndarray, boundary: np.ndarray,
                  transition: np.ndarray) -> dict:
    """The B-spline patches of one depth: control point stencils over the
    control vertices, and their records. Patches away from boundaries come
    first (their 16 points are grid vertices, one entry a row, written
    straight into CSR form); the others extrapolate across their boundary."""
    order = np.argsort(boundary != 0, kind="stable")
    chosen, grid, boundary, transition = chosen[order], grid[order], boundary[order], transition[order]
    count, plain = len(chosen), int(np.sum(boundary == 0))
    index = np.arange(plain, count)
    combination = EXTRAPOLATION[boundary[index]]
    patch, slot, source = np.nonzero(combination)
    edged = sparse.csr_matrix((combination[patch, slot, source], (patch * 16 + slot, grid[index[patch], source])),
                              shape=(16 * (count - plain), region.level.vertex_count))
    local = sparse.csr_matrix((np.concatenate([np.ones(16 * plain), edged.data]),
                               np.concatenate([grid[:plain].ravel(), edged.indices]),
                               np.concatenate([np.arange(16 * plain), 16 * plain + edged.indptr])),
                              shape=(16 * count, region.level.vertex_count))
    stencils = local if region.depth == 0 else local @ region.stencils  # depth 0's stencils are the identity
    return {"stencils": stencils, "faces": region.base_face[chosen],
            "subfaces": region.subface[chosen], "levels": np.full(count, region.depth),
            "domains": region.domains[chosen], "boundary": boundary, "transition": transition}


def _assemble(mesh: ControlMesh, parts: list[dict], end: Region, rest: np.ndarray, isolation: int,
              end_caps: str) -> PatchTable:
    V = mesh.vertex_count
    level = end.level
    faces = end.faces[rest]
    if len(faces) and np.any(level.face_counts[faces] != 4):  # isolation 0 keeps polygons: none of them a patch
        raise ConfigError("an isolation level of 0 leaves faces that are not quads without patches",
                          hint="use isolation 1 or more for meshes with triangles or polygons")
    if end_caps == "bilinear":
        caps = _corner_limits(level, end.stencils, faces, mesh.crease_method)[0]
    else:
        caps = (gregory_points(level, faces) @ end.stencils).tocsr() if len(faces) else sparse.csr_matrix((0, V))
        if end_caps == "bspline":
            caps = bspline_end_caps(caps)

    def join(key, empty):
        return np.concatenate([p[key] for p in parts]) if parts else empty
    regular = sparse.vstack([p["stencils"] for p in parts], format="csr") if parts else sparse.csr_matrix((0, V))
    return PatchTable(
        regular.tocsr(), join("faces", np.zeros(0, np.int64)), join("subfaces", np.zeros(0, np.int64)),
        join("levels", np.zeros(0, np.int64)), join("domains", np.zeros((0, 2, 3))),
        caps, end.base_face[rest], end.subface[rest],
        np.full(len(faces), end.depth), end.domains[rest], isolation,
        regular_boundary=join("boundary", np.zeros(0, np.uint8)),
        regular_transition=join("transition", np.zeros(0, np.uint8)),
        irregular_boundary=_boundary_masks(level, faces), end_caps=end_caps,
        end_cap_source=(level, end.stencils, faces, mesh.crease_method), face_counts=mesh.base.face_counts, face_offsets=mesh.base.face_offsets)


def _corner_limits(level: Level, stencils: sparse.csr_matrix, faces: np.ndarray, method: str):
    """Exact limit stencils at the 4 corners of quad ``faces`` of a piece, each on its face's side."""
    if not len(faces):
        empty = sparse.csr_matrix((0, stencils.shape[1]))
        return empty, empty, empty
    corners = level.corner_vertex[level.face_offsets[faces][:, None] + np.arange(4)]
    return limit_stencils_at(level, stencils, corners.ravel(), method, np.repeat(faces, 4))
