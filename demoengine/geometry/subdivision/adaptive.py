"""Feature-adaptive refinement (OpenSubdiv's ``RefineAdaptive``): only the
faces that are not yet regular patches are refined, with the ring of faces
around them that their children's values need, level after level.

Each depth is a :class:`Region`: a piece of the mesh at that depth with its
own vertex numbering, the stencils of its vertices over the control
vertices, and its active faces (the children of the faces refined at the
depth above; every face at depth 0). The piece refined at depth d holds the
faces to refine and every face sharing a vertex with them. That is enough
for the children of the refined faces and their one-ring to be exact: a
face point needs its face, an edge point the edge's two faces, a vertex
point the faces around the vertex, and every child vertex the patches of
the next depth read is one of those for a vertex of a refined face. Values
at the piece's cut edge are wrong and never read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .limit import levels_to_exactness, limit_masks
from .refine import refine_level
from .topology import Level

_UNIT = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_CORNERS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


@dataclass
class Region:
    """One depth of adaptive refinement. ``stencils`` is (level vertices,
    control vertices), exact for every vertex an active face or its
    one-ring uses. ``faces`` are the active faces, ``base_face`` the control
    face each lies in, ``subface`` its sub-face when that control face is not
    a quad (-1 otherwise), ``domains`` the (2, 3) affine maps from each active
    face's (u, v, 1) to the control face's (or sub-face's) parameters."""

    depth: int
    level: Level
    stencils: sparse.csr_matrix
    faces: np.ndarray
    base_face: np.ndarray
    subface: np.ndarray
    domains: np.ndarray


def base_region(level: Level) -> Region:
    """Depth 0: the whole control mesh, every face active."""
    faces = np.arange(level.face_count)
    return Region(0, level, sparse.identity(level.vertex_count, format="csr"), faces, faces.copy(),
                  np.full(level.face_count, -1), np.tile(_UNIT, (level.face_count, 1, 1)))


def face_ring(level: Level, faces: np.ndarray) -> np.ndarray:
    """``faces`` and every face sharing a vertex with one of them (sorted)."""
    marked = np.zeros(level.vertex_count, dtype=bool)
    chosen = np.zeros(level.face_count, dtype=bool)
    chosen[faces] = True
    marked[level.corner_vertex[chosen[level.corner_face]]] = True
    touching = np.zeros(level.face_count, dtype=bool)
    np.logical_or.at(touching, level.corner_face, marked[level.corner_vertex])
    return np.flatnonzero(touching)


def piece(level: Level, faces: np.ndarray) -> tuple[Level, np.ndarray]:
    """The sub-mesh of ``faces`` (sorted) as a Level of its own, with its
    creases and vertex sharpness, and the parent vertex of each of its
    vertices. Its cut edge is a boundary; where the cut makes a vertex a
    bow-tie the piece still builds (such vertices are never read)."""
    corners = np.flatnonzero(np.isin(level.corner_face, faces, assume_unique=False))
    vertices, local = np.unique(level.corner_vertex[corners], return_inverse=True)
    used_edges = np.unique(level.corner_edge[corners])
    sharp = used_edges[(level.edge_sharpness[used_edges] > 0) & ~level.is_boundary_edge[used_edges]]
    pairs = np.searchsorted(vertices, level.edges[sharp])
    sub = Level(level.face_counts[faces], local, len(vertices), boundary=level.boundary, crease_edges=pairs,
                crease_sharpness=level.edge_sharpness[sharp], vertex_sharpness=level.vertex_sharpness[vertices],
                checked=False)
    return sub, vertices


def refine_piece(level: Level, stencils: sparse.csr_matrix, faces: np.ndarray, method: str):
    """Refine ``faces`` of ``level`` with their ring: (the piece's faces, the
    piece, its parent vertices, the child level, the child's stencils)."""
    kept = face_ring(level, faces)
    sub, vertices = piece(level, kept)
    step, child = refine_level(sub, method)
    return kept, sub, vertices, child, (step @ stencils[vertices]).tocsr()


def refine_region(region: Region, refine: np.ndarray, method: str) -> Region:
    """The next depth: ``refine`` (indices into ``region.faces``) refined, with
    their ring; the new active faces are the children of those faces."""
    level = region.level
    targets = region.faces[refine]
    kept, sub, _, child, stencils = refine_piece(level, region.stencils, targets, method)
    local = np.searchsorted(kept, targets)  # the refined faces in the piece's numbering
    counts = sub.face_counts[local]
    within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    children = np.repeat(sub.face_offsets[local], counts) + within  # child faces are numbered by parent corner
    parent = np.repeat(refine, counts)
    base_face, subface = region.base_face[parent], region.subface[parent]
    here, after, before = _CORNERS[within % 4], _CORNERS[(within + 1) % 4], _CORNERS[(within + 3) % 4]
    inner = np.stack([(after - here) / 2, (before - here) / 2, here], axis=2)  # (N, 2, 3): u axis, v axis, origin
    outer = region.domains[parent]
    domains = np.einsum("nij,njk->nik", outer[:, :, :2], inner)
    domains[:, :, 2] += outer[:, :, 2]
    if region.depth == 0:  # the children of a control face that is not a quad are its sub-faces
        not_quad = level.face_counts[targets][np.repeat(np.arange(len(targets)), counts)] != 4
        subface = np.where(not_quad, within, subface)
        domains[not_quad] = _UNIT
    return Region(region.depth + 1, child, stencils, children, base_face, subface, domains)


def limit_stencils_at(level: Level, stencils: sparse.csr_matrix, rows: np.ndarray, method: str,
                      faces: np.ndarray | None = None):
    """Limit position and tangent stencils (over the control vertices) of
    vertices ``rows`` of a piece: the piece around them is refined locally
    until every finite sharpness has decayed (and every face is a quad), and
    the exact masks are applied to their descendants there. ``faces`` (a face
    at each row's vertex) say which side of an infinitely sharp crease the
    tangents belong to; the descendant keeps the side (the child of a face at
    the vertex's corner lies in that face)."""
    for _ in range(levels_to_exactness(level)):
        marked = np.zeros(level.vertex_count, dtype=bool)
        marked[rows] = True
        around = np.unique(level.corner_face[marked[level.corner_vertex]])
        kept, sub, vertices, level, stencils = refine_piece(level, stencils, around, method)
        if faces is not None:  # the child at the vertex's corner of its face
            local_faces = np.searchsorted(kept, faces)
            local_rows = np.searchsorted(vertices, rows)
            corners = sub.face_offsets[local_faces][:, None] + np.arange(sub.face_counts.max())
            corners = np.minimum(corners, len(sub.corner_vertex) - 1)
            hit = sub.corner_vertex[corners] == local_rows[:, None]
            faces = corners[np.arange(len(rows)), np.argmax(hit, axis=1)]
        rows = sub.face_count + sub.edge_count + np.searchsorted(vertices, rows)  # their vertex points
    return tuple((mask @ stencils).tocsr() for mask in limit_masks(level, rows, faces))
