"""The topology of one subdivision level (OpenSubdiv's Vtr): faces as
corner lists, unique edges, which faces each edge joins, sharpness of edges
and vertices, and the counter-clockwise ring of edges and faces around each
vertex. Everything is arrays; nothing loops over vertices in Python.

Faces wind counter-clockwise seen from outside. A corner is one face's use
of one vertex; ``corner_edge[c]`` is the edge from that vertex to the next
corner's. Around a vertex, counter-clockwise, edge ``i`` and edge ``i + 1``
bound face ``i`` (OpenSubdiv's convention); a boundary vertex's ring starts
at its leading boundary edge.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ...errors import DemoEngineError

#: Sharpness that never decays: boundary edges, corners (OpenSubdiv's SHARPNESS_INFINITE).
INFINITE = 10.0
BOUNDARY_RULES = ("edge_only", "edge_and_corner")


class TopologyError(DemoEngineError):
    """A control mesh the scheme cannot subdivide: a bow-tie, badly wound, degenerate."""


class TopologyWarning(UserWarning):
    """A control mesh that subdivides, but not as a manifold surface would (edges of three or more faces)."""


class Level:
    """One level's topology and sharpness. ``checked=False`` skips the
    manifold and bow-tie checks, for pieces cut from a checked level."""

    def __init__(self, face_counts: np.ndarray, face_vertices: np.ndarray, vertex_count: int, *,
                 boundary: str = "edge_only", crease_edges: np.ndarray | None = None,
                 crease_sharpness: np.ndarray | None = None, vertex_sharpness: np.ndarray | None = None,
                 checked: bool = True):
        if boundary not in BOUNDARY_RULES:
            raise TopologyError(f"boundary interpolation {boundary!r} is not one of {BOUNDARY_RULES}")
        self.boundary = boundary
        counts = np.asarray(face_counts, dtype=np.int64).reshape(-1)
        verts = np.asarray(face_vertices, dtype=np.int64).reshape(-1)
        if len(counts) == 0 or np.any(counts < 3):
            raise TopologyError("every face needs 3 or more vertices")
        if counts.sum() != len(verts):
            raise TopologyError(f"face counts add up to {counts.sum()} but there are {len(verts)} face indices")
        if len(verts) and (verts.min() < 0 or verts.max() >= vertex_count):
            raise TopologyError(f"face indices must lie in 0..{vertex_count - 1}")
        self.vertex_count = int(vertex_count)
        self.face_counts = counts
        self.face_offsets = np.cumsum(counts) - counts
        self.corner_vertex = verts
        self.corner_face = np.repeat(np.arange(len(counts)), counts)
        position = np.arange(len(verts)) - self.face_offsets[self.corner_face]
        self.corner_next = self.face_offsets[self.corner_face] + (position + 1) % counts[self.corner_face]
        self.corner_prev = self.face_offsets[self.corner_face] + (position - 1) % counts[self.corner_face]
        self._build_edges()
        self._rings = None
        if checked:
            self._check_manifold()
        else:  # a piece cut from a checked level (feature-adaptive refinement): bow-ties at the cut are fine
            self.vertex_used = np.bincount(verts, minlength=self.vertex_count) > 0
        self._build_sharpness(crease_edges, crease_sharpness, vertex_sharpness)
        if checked:
            self._check_fans()

    @classmethod
    def refined(cls, parent: "Level", half_sharpness: np.ndarray, vertex_sharpness: np.ndarray) -> "Level":
        """The child of one Catmull-Clark step of ``parent``, built from the
        parent's arrays with no sorting and no checks (a refinement of a
        checked level is manifold and consistently wound by construction).

        Child vertices are the parent's face points, edge points, then vertex
        points; child face ``c`` is the quad at parent corner ``c`` (its vertex
        point, the point of the corner's edge, the face point, the point of
        the previous corner's edge). Child edge ``e`` is parent edge ``e``'s
        half at its first end, ``E + e`` the half at its second, ``2E + c`` the
        one from corner ``c``'s face point to its edge's point.
        ``half_sharpness`` (2E,) gives the halves' sharpness in that order,
        ``vertex_sharpness`` (V,) the vertex points'."""
        F, E, V = parent.face_count, parent.edge_count, parent.vertex_count
        corners = len(parent.corner_vertex)
        level = cls.__new__(cls)
        level.boundary = parent.boundary
        level.vertex_count = F + E + V
        c = np.arange(corners)
        edge, previous = parent.corner_edge, parent.corner_edge[parent.corner_prev]
        quads = np.stack([F + E + parent.corner_vertex, F + edge, parent.corner_face, F + previous], axis=1)
        level.face_counts = np.full(corners, 4)
        level.face_offsets = 4 * c
        level.corner_vertex = quads.ravel()
        level.corner_face = np.repeat(c, 4)
        k = np.tile(np.arange(4), corners)
        level.corner_next = level.corner_face * 4 + (k + 1) % 4
        level.corner_prev = level.corner_face * 4 + (k + 3) % 4
        # Edges: the two halves of every parent edge, then one inside each parent face per corner.
        first_end = parent.edges[:, 0]
        half_at = lambda e, v: np.where(first_end[e] == v, e, E + e)  # noqa: E731 - the half of e at v
        level.edges = np.concatenate([np.stack([F + np.arange(E), F + E + parent.edges[:, 0]], 1),
                                      np.stack([F + np.arange(E), F + E + parent.edges[:, 1]], 1),
                                      np.stack([parent.corner_face, F + edge], 1)])
        level.corner_edge = np.stack([half_at(edge, parent.corner_vertex), 2 * E + c, 2 * E + parent.corner_prev,
                                      half_at(previous, parent.corner_vertex)], axis=1).ravel()
        level.edge_keys = level.edges[:, 0] * level.vertex_count + level.edges[:, 1]
        level._key_order = None
        level.edge_face_count = np.concatenate([parent.edge_face_count, parent.edge_face_count, np.full(corners, 2)])
        # Owners (corners an edge leaves from), smaller corner index first: parent owner o gives the half at its
        # vertex child corner 4o (k = 0) and the half at the far end child corner 4 next(o) + 3 (k = 3); the
        # edge inside a face at corner c is left by 4c + 1 and 4 next(c) + 2.
        owner = np.full((len(level.edges), 2), -1, dtype=np.int64)
        for side in (0, 1):
            o = parent.edge_owner[:, side]
            has = o >= 0
            here = half_at(np.flatnonzero(has), parent.corner_vertex[o[has]])
            far = np.where(here < E, here + E, here - E)
            owner[here, side] = 4 * o[has]
            owner[far, side] = 4 * parent.corner_next[o[has]] + 3
        owner[2 * E:, 0] = 4 * c + 1
        owner[2 * E:, 1] = 4 * parent.corner_next + 2
        swap = (owner[:, 1] >= 0) & (owner[:, 1] < owner[:, 0])
        owner[swap] = owner[swap][:, ::-1]
        level.edge_owner = owner
        level.edge_faces = np.where(owner >= 0, level.corner_face[np.maximum(owner, 0)], -1)
        level.is_boundary_edge = level.edge_face_count != 2
        level.vertex_used = np.concatenate([np.ones(F + E, dtype=bool), parent.vertex_used])
        sharp = np.concatenate([half_sharpness, np.zeros(corners)])
        sharp[level.is_boundary_edge] = INFINITE
        level.edge_sharpness = sharp
        level._count_and_mark(np.concatenate([np.zeros(F + E), vertex_sharpness]))
        level._rings = None
        return level

    @property
    def face_count(self) -> int:
        """Faces in the level."""
        return len(self.face_counts)

    @property
    def edge_count(self) -> int:
        """Unique edges in the level."""
        return len(self.edges)

    # -- edges ------------------------------------------------------------------------
    def _build_edges(self) -> None:
        a = self.corner_vertex
        b = self.corner_vertex[self.corner_next]
        if np.any(a == b):
            face = int(self.corner_face[np.flatnonzero(a == b)[0]])
            raise TopologyError(f"face {face} uses a vertex twice in a row (a degenerate edge)")
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        keys = lo * self.vertex_count + hi
        unique, first, inverse, uses = np.unique(keys, return_index=True, return_inverse=True, return_counts=True)
        self.edges = np.stack([lo[first], hi[first]], axis=1)
        self.corner_edge = inverse
        self.edge_face_count = uses
        self.edge_keys = unique
        self._key_order = np.arange(len(unique))  # the keys are sorted
        # The corners that own each edge (the edge leaves their vertex): one or two. A non-manifold edge (three
        # or more faces, as OpenSubdiv allows) keeps one: like a boundary, it has no face across.
        order = np.argsort(inverse, kind="stable")
        starts = np.cumsum(uses) - uses
        self.edge_owner = np.full((len(unique), 2), -1, dtype=np.int64)
        self.edge_owner[:, 0] = order[starts]
        second = uses == 2
        self.edge_owner[second, 1] = order[starts[second] + 1]
        self.edge_faces = np.where(self.edge_owner >= 0, self.corner_face[np.maximum(self.edge_owner, 0)], -1)
        self.is_boundary_edge = uses != 2  # nothing across: a boundary, or a non-manifold edge

    def _check_manifold(self) -> None:
        many = np.flatnonzero(self.edge_face_count > 2)
        if len(many):
            a, b = self.edges[many[0]]
            warnings.warn(TopologyWarning(
                f"{len(many)} edges are shared by three or more faces (the first, ({a}, {b}), by "
                f"{self.edge_face_count[many[0]]}); they are subdivided as infinitely sharp creases, as "
                "OpenSubdiv does"), stacklevel=4)
        two = np.flatnonzero(self.edge_face_count == 2)
        first, second = self.edge_owner[two, 0], self.edge_owner[two, 1]
        same = self.corner_vertex[first] == self.corner_vertex[second]
        if np.any(same):
            a, b = self.edges[two[np.flatnonzero(same)[0]]]
            raise TopologyError(f"the two faces at edge ({a}, {b}) wind the same way round it",
                                hint="flip one of them so that every face winds counter-clockwise from outside")
        used = np.zeros(self.vertex_count, dtype=bool)
        used[self.corner_vertex] = True
        self.vertex_used = used

    def _check_fans(self) -> None:
        """Refuse a vertex whose faces form more than one fan (a bow-tie): its ring, walked from one corner
        across the edges its faces share, misses some of its faces. Where the sheets of a non-manifold edge
        meet that is allowed."""
        on_many = np.zeros(self.vertex_count, dtype=bool)
        on_many[self.edges[self.edge_face_count > 2].ravel()] = True
        bowtie = np.flatnonzero((self.rings().face_count < self.vertex_face_count) & ~on_many)
        if len(bowtie):
            raise TopologyError(f"vertex {bowtie[0]} joins {self._fan_count(bowtie[0])} separate fans of faces "
                                "(a bow-tie)", hint="give each fan its own copy of the vertex")

    def _fan_count(self, vertex: int) -> int:
        """How many fans of faces meet at ``vertex``: its corners joined where two of its faces share an edge."""
        two = np.flatnonzero(self.edge_face_count == 2)
        owner0, owner1 = self.edge_owner[two, 0], self.edge_owner[two, 1]
        # At an edge's start vertex, its owner corner meets the other face's corner at that vertex,
        # which is the next corner after the other owner.
        join_a = np.concatenate([owner0, owner1])
        join_b = np.concatenate([self.corner_next[owner1], self.corner_next[owner0]])
        corners = len(self.corner_vertex)
        graph = coo_matrix((np.ones(len(join_a)), (join_a, join_b)), shape=(corners, corners))
        _, label = connected_components(graph, directed=False)
        return len(np.unique(label[self.corner_vertex == vertex]))

    # -- sharpness --------------------------------------------------------------------
    def _build_sharpness(self, crease_edges, crease_sharpness, vertex_sharpness) -> None:
        sharp = np.zeros(len(self.edges))
        if crease_edges is not None and len(crease_edges):
            pairs = np.asarray(crease_edges, dtype=np.int64).reshape(-1, 2)
            values = np.asarray(crease_sharpness, dtype=np.float64).reshape(-1)
            if len(values) != len(pairs):
                raise TopologyError("every creased edge needs one sharpness value")
            index = self.find_edges(pairs)
            missing = np.flatnonzero(index < 0)
            if len(missing):
                a, b = pairs[missing[0]]
                raise TopologyError(f"creased edge ({a}, {b}) is not an edge of the mesh")
            np.maximum.at(sharp, index, np.clip(values, 0.0, INFINITE))
        sharp[self.is_boundary_edge] = INFINITE
        self.edge_sharpness = sharp
        vsharp = np.zeros(self.vertex_count)
        if vertex_sharpness is not None:
            values = np.asarray(vertex_sharpness, dtype=np.float64).reshape(-1)
            if len(values) != self.vertex_count:
                raise TopologyError("vertex sharpness needs one value per vertex")
            vsharp = np.clip(values, 0.0, INFINITE)
        self._count_and_mark(vsharp)

    def _count_and_mark(self, vsharp: np.ndarray) -> None:
        """Edges and faces per vertex, the boundary rule's corners, boundary vertices."""
        self.vertex_edge_count = np.bincount(self.edges.ravel(), minlength=self.vertex_count)
        self.vertex_face_count = np.bincount(self.corner_vertex, minlength=self.vertex_count)
        if self.boundary == "edge_and_corner":
            corners = (self.vertex_face_count == 1) & (self.vertex_edge_count == 2)
            vsharp = np.where(corners, INFINITE, vsharp)
        self.vertex_sharpness = vsharp
        self.is_boundary_vertex = np.zeros(self.vertex_count, dtype=bool)
        self.is_boundary_vertex[self.edges[self.is_boundary_edge].ravel()] = True

    def find_edges(self, pairs: np.ndarray) -> np.ndarray:
        """Edge indices of vertex pairs (-1 where there is no such edge)."""
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        keys = np.minimum(pairs[:, 0], pairs[:, 1]) * self.vertex_count + np.maximum(pairs[:, 0], pairs[:, 1])
        if self._key_order is None:
            self._key_order = np.argsort(self.edge_keys)
        ordered = self.edge_keys[self._key_order]
        found = np.minimum(np.searchsorted(ordered, keys), len(ordered) - 1)
        return np.where(ordered[found] == keys, self._key_order[found], -1)

    def sharp_edge_count(self, sharpness: np.ndarray | None = None) -> np.ndarray:
        """Per vertex, how many incident edges are sharp (sharpness > 0)."""
        sharpness = self.edge_sharpness if sharpness is None else sharpness
        sharp_ends = self.edges[sharpness > 0].ravel()
        return np.bincount(sharp_ends, minlength=self.vertex_count)

    # -- rings ------------------------------------------------------------------------
    def rings(self) -> "Rings":
        """The ordered edge and face ring around every vertex (made once)."""
        if self._rings is None:
            self._rings = Rings(self)
        return self._rings

    def ccw_next_corner(self) -> np.ndarray:
        """For each corner, the corner of the next face counter-clockwise
        around its vertex (-1 at a boundary)."""
        edge = self.corner_edge[self.corner_prev]  # the edge from the previous corner to this vertex
        owners = self.edge_owner[edge].copy()       # (C, 2): the corners that own that edge
        owners[self.edge_face_count[edge] != 2] = -1  # nothing across a boundary or non-manifold edge
        vertex = self.corner_vertex
        first = np.where(owners[:, 0] >= 0, self.corner_vertex[np.maximum(owners[:, 0], 0)], -1)
        second = np.where(owners[:, 1] >= 0, self.corner_vertex[np.maximum(owners[:, 1], 0)], -1)
        return np.where(first == vertex, owners[:, 0], np.where(second == vertex, owners[:, 1], -1))


class Rings:
    """For every vertex, its corners, edges and faces in counter-clockwise
    order as (V, width) arrays padded with -1: ``corner[v, i]`` is face ``i``'s
    corner at ``v``, ``edge[v, i]`` edge ``i``, ``other[v, i]`` the far end of
    edge ``i``, ``diagonal[v, i]`` the vertex of face ``i`` opposite ``v`` (for
    quads). Interior vertices have as many edges as faces; boundary ones one
    edge more."""

    def __init__(self, level: Level):
        following = level.ccw_next_corner()
        preceding = np.full_like(following, -1)
        has_next = following >= 0
        preceding[following[has_next]] = np.flatnonzero(has_next)
        vertex = level.corner_vertex
        # Start each ring at a corner with nothing before it (boundary), else anywhere.
        start = np.full(level.vertex_count, -1, dtype=np.int64)
        start[vertex] = np.arange(len(vertex))               # some corner of each vertex
        boundary_starts = np.flatnonzero(preceding < 0)
        start[vertex[boundary_starts]] = boundary_starts
        width = int(level.vertex_face_count.max(initial=0)) + 1
        corner = np.full((level.vertex_count, width), -1, dtype=np.int64)
        current = start.copy()
        current[~level.vertex_used] = -1
        for i in range(width - 1):
            corner[:, i] = current
            alive = current >= 0
            step = np.full_like(current, -1)
            step[alive] = following[current[alive]]
            step[step == start] = -1          # back at the start: the ring closed
            current = step
        self.corner = corner
        self.face_count = np.sum(corner >= 0, axis=1)
        self.is_boundary = level.is_boundary_vertex
        edge = np.full((level.vertex_count, width), -1, dtype=np.int64)
        valid = corner >= 0
        edge[valid] = level.corner_edge[corner[valid]]
        # A boundary ring ends with the trailing edge: the one into its last corner.
        last = np.where(self.face_count > 0, self.face_count - 1, 0)
        rows = np.flatnonzero(self.is_boundary & (self.face_count > 0))
        edge[rows, self.face_count[rows]] = level.corner_edge[level.corner_prev[corner[rows, last[rows]]]]
        self.edge = edge
        self.edge_count = np.sum(edge >= 0, axis=1)
        ends = level.edges[np.maximum(edge, 0)]
        self.other = np.where(edge >= 0, np.where(ends[..., 0] == np.arange(level.vertex_count)[:, None],
                                                  ends[..., 1], ends[..., 0]), -1)
        quad = np.zeros(corner.shape, dtype=bool)
        quad[valid] = level.face_counts[level.corner_face[corner[valid]]] == 4
        diagonal = np.full(corner.shape, -1, dtype=np.int64)
        diagonal[valid] = level.corner_vertex[level.corner_next[level.corner_next[corner[valid]]]]
        self.diagonal = np.where(quad, diagonal, -1)
        self.all_quads = np.all(quad | ~valid, axis=1)
