"""A subdivision surface's control mesh as scene data: polygons (any number
of sides) over a primitive's vertices, with crease sharpness. The
Catmull-Clark core in ``demoengine.geometry.subdivision`` refines it; the
primitive's own indices stay a triangulated fallback of the same polygons."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError

SCHEMES = ("catmull_clark",)
BOUNDARIES = ("edge_only", "edge_and_corner")
#: Attributes a surface may carry one value a face corner (``face_varying``), and their widths.
FACE_VARYING = {"COLOR_0": (3, 4), "TEXCOORD_0": (2,)}


@dataclass
class SubdivisionSurface:
    """Face vertex counts (F,) and the faces' vertex indices (sum of counts,),
    in order; creased edges as vertex pairs (E, 2) with sharpness (E,),
    creased vertices (V,) with sharpness (V,); the scheme, the boundary
    interpolation rule, and either a uniform ``level`` or ``adaptive``
    refinement (to ``level`` as the isolation level). ``face_varying``: data
    one value a face corner (in face order), where one a vertex will not do
    (a colour a face, texture coordinates with seams): {attribute: (sum of
    counts, width)}, of FACE_VARYING;
    the tessellated surface takes it linearly over each face, over any
    vertex value of the same name."""

    face_counts: np.ndarray
    face_indices: np.ndarray
    edge_creases: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.uint32))
    edge_sharpness: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    vertex_creases: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint32))
    vertex_sharpness: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    scheme: str = "catmull_clark"
    boundary: str = "edge_only"
    level: int = 2
    adaptive: bool = False
    face_varying: dict = field(default_factory=dict)

    def __post_init__(self):
        self.face_counts = np.ascontiguousarray(self.face_counts, dtype=np.uint32).reshape(-1)
        self.face_indices = np.ascontiguousarray(self.face_indices, dtype=np.uint32).reshape(-1)
        self.edge_creases = np.ascontiguousarray(self.edge_creases, dtype=np.uint32).reshape(-1, 2)
        self.edge_sharpness = np.ascontiguousarray(self.edge_sharpness, dtype=np.float32).reshape(-1)
        self.vertex_creases = np.ascontiguousarray(self.vertex_creases, dtype=np.uint32).reshape(-1)
        self.vertex_sharpness = np.ascontiguousarray(self.vertex_sharpness, dtype=np.float32).reshape(-1)
        if self.scheme not in SCHEMES or self.boundary not in BOUNDARIES:
            raise ConfigError(f"subdivision scheme {self.scheme!r} / boundary {self.boundary!r} is not one of "
                              f"{SCHEMES} / {BOUNDARIES}")
        if np.any(self.face_counts < 3) or int(self.face_counts.sum()) != len(self.face_indices):
            raise ConfigError("subdivision faces need 3 or more vertices each, and face_indices as many "
                              "entries as the counts add up to")
        if len(self.edge_creases) != len(self.edge_sharpness) or \
                len(self.vertex_creases) != len(self.vertex_sharpness):
            raise ConfigError("every creased edge and vertex needs one sharpness value")
        if not 0 <= int(self.level) <= 8:
            raise ConfigError(f"subdivision level {self.level} is outside 0..8")
        self.face_varying = {name: self._corner_values(name, values) for name, values in self.face_varying.items()}

    def _corner_values(self, name: str, values) -> np.ndarray:
        """Face-varying ``values`` checked: a FACE_VARYING attribute, a row a face corner, finite."""
        if name not in FACE_VARYING:
            raise ConfigError(f"face-varying {name} is not one of {tuple(FACE_VARYING)}")
        values = np.ascontiguousarray(values, dtype=np.float32)
        if values.ndim != 2 or len(values) != len(self.face_indices) or values.shape[1] not in FACE_VARYING[name]:
            raise ConfigError(f"face-varying {name} holds {values.shape}; it takes one row a face corner "
                              f"({len(self.face_indices)}) of {' or '.join(map(str, FACE_VARYING[name]))} values")
        if not np.isfinite(values).all():
            raise ConfigError(f"face-varying {name} holds values that are not finite")
        values.setflags(write=False)
        return values

    def check_vertices(self, count: int, where: str = "") -> None:
        """Refuse a control mesh whose faces, creased edges or creased vertices name a vertex past
        ``count`` (the primitive's), with what and which."""
        for what, values in (("face indices", self.face_indices), ("creased edges", self.edge_creases),
                             ("creased vertices", self.vertex_creases)):
            if values.size and int(values.max()) >= count:
                raise ConfigError(f"the subdivision surface's {what} name vertex {int(values.max())}, of "
                                  f"{count} (0..{count - 1})", where=where or None)

    def triangulate(self) -> np.ndarray:
        """A fan triangulation of the polygons (T, 3): the fallback mesh."""
        return fan_triangles(self.face_counts, self.face_indices)


def fan_triangles(counts, corners) -> np.ndarray:
    """Polygons of ``counts`` corners each (their vertex numbers in order in ``corners``) as triangle
    fans (T, 3)."""
    counts = np.asarray(counts, np.int64)
    corners = np.asarray(corners)
    if len(counts) and (counts == 3).all():  # triangles already: each its own fan
        return corners.reshape(-1, 3).astype(np.uint32)
    starts = np.cumsum(counts) - counts
    per_face = counts - 2
    face = np.repeat(np.arange(len(counts)), per_face)
    k = np.arange(per_face.sum()) - np.repeat(np.cumsum(per_face) - per_face, per_face)
    return np.stack([corners[starts[face]], corners[starts[face] + k + 1],
                     corners[starts[face] + k + 2]], -1).astype(np.uint32)
