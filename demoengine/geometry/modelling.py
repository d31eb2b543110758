"""Box modelling on quad meshes, the way a modeller builds a subdivision
cage: start from a box, pick faces, extrude them out (together, as a
region, or each on its own), move and scale what was extruded, and read
the result as a Catmull-Clark control mesh. Every operation keeps the mesh
a closed, consistently wound (counter-clockwise from outside) quad mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError


@dataclass
class QuadMesh:
    """Vertices (V, 3) and quads (F, 4) of vertex indices, wound
    counter-clockwise seen from outside; ``creases`` maps an edge (a pair of
    vertex indices, smaller first) to its sharpness."""

    positions: np.ndarray
    quads: np.ndarray
    creases: dict = field(default_factory=dict)

    @classmethod
    def box(cls, size=(1.0, 1.0, 1.0), centre=(0.0, 0.0, 0.0), splits: int = 1) -> "QuadMesh":
        """An axis-aligned box, each side cut into ``splits`` x ``splits`` quads."""
        if splits < 1:
            raise ConfigError(f"a box needs at least one split a side, not {splits}")
        half, centre = np.asarray(size, float) / 2, np.asarray(centre, float)
        grid = np.linspace(-1.0, 1.0, splits + 1)
        points, quads = [], []
        for axis in range(3):
            for sign in (1.0, -1.0):
                normal = sign * np.eye(3)[axis]
                u = sign * np.eye(3)[(axis + 1) % 3]
                v = np.cross(normal, u)  # u x v = normal: counter-clockwise from outside
                base = len(points)
                points += [normal + i * u + j * v for j in grid for i in grid]
                for j in range(splits):
                    for i in range(splits):
                        a = base + j * (splits + 1) + i
                        quads.append([a, a + 1, a + splits + 2, a + splits + 1])
        unique, remap = np.unique(np.round(np.array(points), 9), axis=0, return_inverse=True)
        return cls(unique * half + centre, remap.reshape(-1)[np.array(quads)])

    # -- reading ------------------------------------------------------------------------------
    @property
    def face_count(self) -> int:
        """Quads in the mesh."""
        return len(self.quads)

    def centroids(self) -> np.ndarray:
        """Each quad's centre (F, 3)."""
        return self.positions[self.quads].mean(axis=1)

    def normals(self) -> np.ndarray:
        """Each quad's unit normal (F, 3), from its diagonals."""
        p = self.positions[self.quads]
        n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)

    def select(self, predicate) -> np.ndarray:
        """The quads for which ``predicate(centroids, normals)`` (arrays of all quads) is true."""
        return np.flatnonzero(predicate(self.centroids(), self.normals()))

    def edges(self, faces=None) -> np.ndarray:
        """Every directed edge (4 F, 2) of the quads (or of ``faces``), quad by quad, in winding order."""
        quads = self.quads if faces is None else self.quads[np.asarray(faces, dtype=np.int64)]
        return np.stack([quads, np.roll(quads, -1, axis=1)], axis=2).reshape(-1, 2)

    def outline(self, faces) -> list[tuple[int, int]]:
        """The directed edges of a region of faces that it shares with the rest of the mesh."""
        directed = self.edges(faces).tolist()
        inside = {tuple(e) for e in directed}
        return [(a, b) for a, b in directed if (b, a) not in inside]

    # -- editing ------------------------------------------------------------------------------
    def extrude(self, faces, offset=(0.0, 0.0, 0.0), scale=1.0, pivot=None) -> np.ndarray:
        """Extrude ``faces`` as one region: its vertices are copied, moved by
        ``offset`` and scaled by ``scale`` (a number or three) about ``pivot``
        (default: the region's centre after the move), and a ring of quads
        joins the region's outline to its old place. Returns the indices of
        the moved vertices."""
        faces = np.unique(np.asarray(faces, dtype=np.int64))
        if not len(faces) or faces.min() < 0 or faces.max() >= len(self.quads):
            raise ConfigError(f"extrude needs faces of the mesh (0..{len(self.quads) - 1}), got {faces.tolist()}")
        region = self.quads[faces]
        outline = self.outline(faces)
        old = np.unique(region)
        new = np.arange(len(self.positions), len(self.positions) + len(old))
        renumber = dict(zip(old.tolist(), new.tolist()))
        self.positions = np.concatenate([self.positions, self.positions[old]])
        self.move(new, offset, scale, pivot)
        self.quads[faces] = np.vectorize(renumber.get)(region)
        sides = [[a, b, renumber[b], renumber[a]] for a, b in outline]
        if sides:
            self.quads = np.concatenate([self.quads, np.array(sides, dtype=self.quads.dtype)])
        return new

    def extrude_each(self, faces, distance: float, scale=1.0) -> list[np.ndarray]:
        """Extrude every face on its own along its normal by ``distance``
        (fingers, toes, spikes); returns each one's moved vertices."""
        normals = self.normals()
        return [self.extrude([f], normals[f] * distance, scale) for f in np.asarray(faces, dtype=np.int64).tolist()]

    def move(self, vertices, offset=(0.0, 0.0, 0.0), scale=1.0, pivot=None) -> None:
        """Move and scale vertices about ``pivot`` (default: their centre)."""
        vertices = np.asarray(vertices, dtype=np.int64)
        points = self.positions[vertices] + np.asarray(offset, float)
        centre = points.mean(axis=0) if pivot is None else np.asarray(pivot, float)
        self.positions[vertices] = centre + (points - centre) * np.asarray(scale, float)

    def crease(self, faces, sharpness: float) -> None:
        """Crease the outline of a region of faces (the edges it shares with the rest) to ``sharpness``."""
        for a, b in self.outline(faces):
            self.creases[(min(a, b), max(a, b))] = float(sharpness)

    def mirror_check(self, axis: int = 0) -> float:
        """The largest distance from a mirrored vertex to its nearest vertex (0 for a symmetric mesh)."""
        from scipy.spatial import cKDTree
        flipped = self.positions.copy()
        flipped[:, axis] *= -1
        return float(cKDTree(self.positions).query(flipped)[0].max())

    def subdivided(self, levels: int = 1) -> "QuadMesh":
        """The mesh after ``levels`` Catmull-Clark steps (the engine's
        refinement, creases honoured), as a new cage whose creases are the
        old ones' halves, one sharper step softer (the uniform decay), as a
        modeller's "subdivide and keep editing" does."""
        from .subdivision import refine_uniform
        mesh = self
        for _ in range(int(levels)):
            control = mesh.control_mesh()
            level = control.level(0)
            refined = refine_uniform(control, 1)
            faces, vertices = len(level.face_counts), level.vertex_count
            creases = {}
            for (a, b), sharpness in mesh.creases.items():
                if sharpness <= 1.0:
                    continue
                e = int(np.searchsorted(level.edge_keys, a * vertices + b))
                middle = faces + e
                for end in (faces + len(level.edges) + a, faces + len(level.edges) + b):
                    creases[(min(end, middle), max(end, middle))] = sharpness - 1.0
            mesh = QuadMesh(np.asarray(refined.positions, dtype=np.float64),
                            np.asarray(refined.face_indices, dtype=np.int64).reshape(-1, 4), creases)
        return mesh

    def control_mesh(self, **options):
        """The mesh as a Catmull-Clark control mesh, its creases included."""
        from .subdivision import ControlMesh
        creases = None
        if self.creases:
            pairs = np.array(list(self.creases), dtype=np.int64)
            creases = (pairs, np.array(list(self.creases.values())))
        return ControlMesh(np.full(len(self.quads), 4), self.quads.reshape(-1), self.positions, edge_creases=creases,
                           **options)
