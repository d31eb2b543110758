"""The control mesh, and uniform refinement to any level through stencil
tables: sparse matrices from control-vertex values to refined-vertex values."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .evaluate import StencilEvaluator
from .refine import CREASE_METHODS, child_level, refinement_matrix
from .topology import BOUNDARY_RULES, Level, TopologyError


class ControlMesh:
    """A subdivision surface's control mesh: polygons of any size over
    ``positions`` (V, 3), open boundaries and holes allowed.

    ``edge_creases`` is ``(pairs (E, 2), sharpness (E,))`` and ``vertex_creases``
    ``(vertices (K,), sharpness (K,))``; sharpness 10 or more is infinitely
    sharp. ``boundary`` is ``"edge_only"`` (boundary edges infinitely sharp,
    corners follow the crease rule) or ``"edge_and_corner"`` (corners of one
    face stay put). ``crease_method`` is ``"uniform"`` (OpenSubdiv's default:
    sharpness drops by one per level), ``"chaikin"`` (as OpenSubdiv's
    CREASE_CHAIKIN, whose edge points may blend by more than 1 where a child
    is a dart) or ``"chaikin_clamped"`` (the same decay, edge blends clamped
    to 1, so no refined point leaves its stencil's convex hull). Edges of
    three or more faces are subdivided as infinitely sharp creases, with a
    :class:`~demoengine.geometry.subdivision.topology.TopologyWarning`;
    bow-ties and bad winding raise a
    :class:`~demoengine.geometry.subdivision.topology.TopologyError` naming
    the edge or vertex.
    """

    def __init__(self, face_counts, face_indices, positions, *, boundary: str = "edge_only",
                 edge_creases=None, vertex_creases=None, crease_method: str = "uniform"):
        if crease_method not in CREASE_METHODS:
            raise TopologyError(f"crease method {crease_method!r} is not one of {CREASE_METHODS}")
        if boundary not in BOUNDARY_RULES:
            raise TopologyError(f"boundary interpolation {boundary!r} is not one of {BOUNDARY_RULES}")
        self.positions = np.ascontiguousarray(positions, dtype=np.float64)
        if self.positions.ndim != 2 or len(self.positions) == 0:
            raise TopologyError(f"positions of shape {self.positions.shape} are not (vertices, components)")
        vertex_sharpness = None
        if vertex_creases is not None:
            vertices, values = vertex_creases
            vertex_sharpness = np.zeros(len(self.positions))
            vertices = np.asarray(vertices, dtype=np.int64).reshape(-1)
            if len(vertices) and (vertices.min() < 0 or vertices.max() >= len(self.positions)):
                raise TopologyError("creased vertices must be vertices of the mesh")
            vertex_sharpness[vertices] = np.asarray(values, dtype=np.float64).reshape(-1)
        pairs, sharpness = edge_creases if edge_creases is not None else (None, None)
        self.crease_method = crease_method
        self.boundary = boundary
        self.base = Level(face_counts, face_indices, len(self.positions), boundary=boundary,
                          crease_edges=pairs, crease_sharpness=sharpness, vertex_sharpness=vertex_sharpness)
        self._levels = [self.base]
        self._steps: list[sparse.csr_matrix] = []

    @property
    def vertex_count(self) -> int:
        """Control vertices."""
        return self.base.vertex_count

    def level(self, n: int) -> Level:
        """The topology after ``n`` refinements (refined once, then kept)."""
        while len(self._levels) <= n:
            self._levels.append(child_level(self._levels[-1], self.crease_method))
        return self._levels[n]

    def step(self, n: int) -> sparse.csr_matrix:
        """The refinement matrix from level ``n`` to level ``n + 1`` (made once, then kept)."""
        while len(self._steps) <= n:
            self._steps.append(refinement_matrix(self.level(len(self._steps)), self.crease_method))
        return self._steps[n]

    def stencils(self, n: int) -> sparse.csr_matrix:
        """Level ``n``'s vertices as combinations of the control vertices."""
        total = sparse.identity(self.vertex_count, format="csr")
        for k in range(n):
            total = (self.step(k) @ total).tocsr()
        return total


@dataclass(frozen=True)
class RefinedMesh:
    """A uniformly refined mesh: quads (face counts all 4 after the first
    level), their vertex indices, and the refined vertex values."""

    face_counts: np.ndarray
    face_indices: np.ndarray
    positions: np.ndarray


def _check_level(level: int) -> int:
    if not 0 <= int(level) <= 8:
        raise TopologyError(f"subdivision level {level} is outside 0..8")
    return int(level)


def stencil_table(mesh: ControlMesh, level: int) -> sparse.csr_matrix:
    """The sparse (refined vertices, control vertices) matrix of ``level``:
    ``table @ values`` refines positions or any per-vertex data (colours,
    baked occlusion) in one product. Each row sums to 1. Face-varying data
    such as UVs can be interpolated linearly over the refined faces' corners,
    which is enough for texture coordinates."""
    table = mesh.stencils(_check_level(level))
    table.sum_duplicates()
    table.eliminate_zeros()
    return table.astype(np.float32)


def refine_uniform(mesh: ControlMesh, level: int) -> RefinedMesh:
    """The mesh refined ``level`` times: every face split into quads each time."""
    n = _check_level(level)
    topology = mesh.level(n)
    positions = StencilEvaluator(stencil_table(mesh, n)).apply(mesh.positions)
    return RefinedMesh(topology.face_counts.copy(), topology.corner_vertex.copy(), positions)
