"""Meshes: primitives with vertex attributes as NumPy arrays (glTF's names),
indices, a draw mode and a material; room for morph targets and a skin."""

from __future__ import annotations

import re
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from ..geometry.deform import SKINNING_METHODS
from ..normalized import to_fractions
from .versioned import Versioned

#: Draw modes, as glTF numbers them 0..6.
MODES = ("points", "lines", "line_loop", "line_strip", "triangles", "triangle_strip", "triangle_fan")

_ATTRIBUTE = re.compile(r"^(POSITION|NORMAL|TANGENT|(TEXCOORD|COLOR|JOINTS|WEIGHTS)_\d+|_[A-Z0-9_]+)$")
_COMPONENTS = {"POSITION": (3,), "NORMAL": (3,), "TANGENT": (4,), "TEXCOORD": (2,), "COLOR": (3, 4),
               "JOINTS": (4,), "WEIGHTS": (4,)}
_TARGET_ATTRIBUTES = ("POSITION", "NORMAL", "TANGENT")
#: Attributes whose integer data stand for fractions unless said otherwise (glTF's core
#: types for them are normalized bytes and shorts); other integers stand for their values.
_NORMALIZED_BY_DEFAULT = ("COLOR_", "TEXCOORD_", "WEIGHTS_")


def normalized_by_default(name: str, array: np.ndarray) -> bool:
    """Whether integer data of attribute ``name`` stand for fractions when nothing says otherwise."""
    return np.asarray(array).dtype.kind in "iu" and name.startswith(_NORMALIZED_BY_DEFAULT)


def _check_attribute(name: str, array: np.ndarray, count: int | None, where: str) -> np.ndarray:
    if not _ATTRIBUTE.match(name):
        raise ConfigError(f"vertex attribute name {name!r} is not a glTF name", where=where,
                          hint="use POSITION, NORMAL, TANGENT, TEXCOORD_n, COLOR_n, JOINTS_n, WEIGHTS_n "
                               "or _CUSTOM")
    array = np.asarray(array)
    if array.ndim == 1:
        array = array[:, None]
    base = name.split("_")[0] if not name.startswith("_") else None
    expected = _COMPONENTS.get(base)
    if array.ndim != 2 or (expected and array.shape[1] not in expected):
        raise ConfigError(f"attribute {name} has shape {array.shape}, expected (count, {expected})", where=where)
    if count is not None and len(array) != count:
        raise ConfigError(f"attribute {name} has {len(array)} elements, POSITION has {count}", where=where)
    if array.dtype.kind not in "fiu":
        raise ConfigError(f"attribute {name} has non-numeric type {array.dtype}", where=where)
    if base == "JOINTS" and array.dtype not in (np.uint8, np.uint16):
        if array.dtype.kind not in "iu" and not np.array_equal(array, np.round(array)) or \
                (len(array) and (array.min() < 0 or array.max() > 65535)):
            raise ConfigError(f"attribute {name} holds {array.dtype} values that are not joint indices 0..65535",
                              where=where, hint="glTF's JOINTS_n are unsigned bytes or shorts")
        array = array.astype(np.uint16)  # glTF's joint indices are unsigned bytes or shorts
    return np.ascontiguousarray(array)


#: How a glTF file may keep a primitive's geometry: as plain accessors (None), in a Draco stream, or in
#: views compressed by meshoptimizer's codec.
COMPRESSIONS = (None, "draco", "meshopt")


class Primitive(Versioned):
    """One draw's worth of geometry: attributes (name -> (count, components)
    array), optional indices, a mode from :data:`MODES`, a material, and morph
    targets (each a dict of POSITION / NORMAL / TANGENT displacements).

    Attributes may be stored compactly, as KHR_mesh_quantization allows:
    integers that stand for their values (positions in a node's scale) or,
    when ``normalized`` names them, for fractions (c / max, [-1, 1] when
    signed). ``normalized`` None takes glTF's core rule: integer COLOR_n,
    TEXCOORD_n and WEIGHTS_n are normalized, others are not. The GPU reads
    them as stored; :meth:`values` gives the numbers they stand for.
    ``compression`` (``"draco"``: KHR_draco_mesh_compression, ``"meshopt"``:
    EXT_meshopt_compression) is how a file keeps it: what it was read from,
    and what the glTF writer writes."""

    def __init__(self, attributes: Mapping[str, np.ndarray], indices: np.ndarray | None = None, *,
                 mode: str = "triangles", material=None, targets: Sequence[Mapping[str, np.ndarray]] = (),
                 name: str = "", extras: dict | None = None, extensions: dict | None = None,
                 subdivision=None, baked_occlusion: dict | None = None, normalized=None,
                 variants: Mapping[str, object] | None = None, compression: str | None = None):
        if "POSITION" not in attributes:
            raise ConfigError("a primitive needs a POSITION attribute", where=f"primitive {name!r}")
        if mode not in MODES:
            raise ConfigError(f"primitive mode {mode!r} is not one of {MODES}", where=f"primitive {name!r}")
        if compression not in COMPRESSIONS:
            raise ConfigError(f"primitive compression {compression!r} is not one of {COMPRESSIONS}",
                              where=f"primitive {name!r}")
        self.name = name
        self.mode = mode
        self.compression = compression
        #: The material each named variant draws it with (KHR_materials_variants); others: its own.
        self.variants = dict(variants or {})
        self.material = material
        self.extras = dict(extras or {})
        self.extensions = dict(extensions or {})  # ones the engine does not know, kept for saving
        self.subdivision = subdivision  # a SubdivisionSurface over these vertices, or None
        # How the _OCCLUSION attribute was baked (rays, distance), when it was.
        self.baked_occlusion = dict(baked_occlusion) if baked_occlusion is not None else None
        self._attributes: dict[str, np.ndarray] = {}
        self._attribute_versions: dict[str, int] = {}
        self._normalized: set[str] = set()
        self._values: dict[str, tuple[int, np.ndarray]] = {}
        self._indices: np.ndarray | None = None
        self._index_version = 0
        said = None if normalized is None else frozenset(normalized)
        self.set_attribute("POSITION", attributes["POSITION"], normalized=None if said is None else "POSITION" in said)
        for key, value in attributes.items():
            if key != "POSITION":
                self.set_attribute(key, value, normalized=None if said is None else key in said)
        self.indices = indices
        if subdivision is not None:
            subdivision.check_vertices(self.vertex_count, f"primitive {name!r}")
        self.targets = [self._check_target(t, i) for i, t in enumerate(targets)]

    @property
    def attributes(self) -> Mapping[str, np.ndarray]:
        """The vertex attributes (read-only; change them with :meth:`set_attribute`)."""
        return MappingProxyType(self._attributes)

    def normalized(self, name: str) -> bool:
        """Whether attribute ``name``'s integers stand for fractions (its GPU format normalizes them)."""
        return name in self._normalized

    def values(self, name: str) -> np.ndarray:
        """The numbers attribute ``name`` stands for: float data as stored, integers as their values or,
        normalized, their fractions (float32, made once per version of the attribute) — what the CPU
        computes with, where the GPU reads the compact data."""
        array = self._attributes[name]
        if array.dtype.kind == "f":
            return array
        version = self._attribute_versions[name]
        held = self._values.get(name)
        if held is None or held[0] != version:
            converted = to_fractions(array) if name in self._normalized else array.astype(np.float32)
            held = self._values[name] = (version, converted)
        return held[1]

    def attribute_version(self, name: str) -> int:
        """How many times attribute ``name`` was set (the renderer uploads only what changed)."""
        return self._attribute_versions[name]

    @property
    def material(self):
        """The :class:`~demoengine.scene.material.Material` it is drawn with (None: the renderer's default):
        its own, or the one the selected variant maps it to."""
        return self._material

    @material.setter
    def material(self, material) -> None:
        self.base_material = self._material = material
        self.touch()

    def select_variant(self, name: str | None) -> None:
        """Draw with the material variant ``name`` maps to; None, or a variant it has none for: its own
        material (``base_material``, what files keep as the primitive's material)."""
        self._material = self.variants.get(name, self.base_material) if name is not None else self.base_material
        self.touch()

    def set_attribute(self, name: str, array: np.ndarray, *, normalized: bool | None = None) -> None:
        """Add or replace a vertex attribute. New values of the same shape and
        type (the same array edited in place, or another one) are a change of
        values, which the renderer writes into the existing GPU buffer; a new
        attribute, shape or type is a change of layout. ``normalized``: whether
        integer data stand for fractions (None: glTF's core rule by name)."""
        count = None if name == "POSITION" else self.vertex_count
        where = f"primitive {self.name!r}"
        checked = _check_attribute(name, array, count, where)
        normalized = normalized_by_default(name, checked) if normalized is None else bool(normalized)
        if normalized and (checked.dtype.kind not in "iu" or checked.dtype.itemsize > 2):
            raise ConfigError(f"attribute {name} of {checked.dtype} cannot be normalized", where=where,
                              hint="only 8- and 16-bit integers stand for fractions")
        if normalized and name.startswith("JOINTS_"):
            raise ConfigError(f"attribute {name} holds joint indices, which are never normalized", where=where)
        previous = self._attributes.get(name)
        was_normalized = name in self._normalized
        self._normalized.discard(name)
        if normalized:
            self._normalized.add(name)
        self._attributes[name] = checked
        self._attribute_versions[name] = self._attribute_versions.get(name, 0) + 1
        if name == "POSITION":
            self._bounds = None
        if previous is not None and previous.shape == checked.shape and previous.dtype == checked.dtype \
                and was_normalized == normalized:
            self.touch_data()
        else:
            self.touch()

    @property
    def indices(self) -> np.ndarray | None:
        """Vertex indices (uint32 or uint16), or None to draw vertices in order."""
        return self._indices

    @indices.setter
    def indices(self, value) -> None:
        previous = self._indices
        self._index_version += 1
        if value is None:
            self._indices = None
        else:
            index = np.asarray(value).reshape(-1)
            if index.dtype.kind not in "iu" or (len(index) and (index.min() < 0 or index.max() >= self.vertex_count)):
                raise ConfigError(f"indices must be integers in 0..{self.vertex_count - 1}",
                                  where=f"primitive {self.name!r}")
            self._indices = np.ascontiguousarray(index, dtype=np.uint16 if index.dtype.itemsize <= 2 else np.uint32)
        if previous is not None and self._indices is not None and previous.shape == self._indices.shape \
                and previous.dtype == self._indices.dtype:
            self.touch_data()
        else:
            self.touch()

    @property
    def index_version(self) -> int:
        """How many times the indices were set (the renderer uploads only what changed)."""
        return self._index_version

    def _check_target(self, target: Mapping[str, np.ndarray], number: int) -> dict[str, np.ndarray]:
        where = f"primitive {self.name!r} morph target {number}"
        checked = {}
        for key, value in target.items():
            if key not in _TARGET_ATTRIBUTES:
                raise ConfigError(f"morph targets displace {_TARGET_ATTRIBUTES}, not {key}", where=where)
            array = np.asarray(value, dtype=np.float32)
            if array.shape != (self.vertex_count, 3):
                raise ConfigError(f"target {key} has shape {array.shape}, expected ({self.vertex_count}, 3)",
                                  where=where)
            checked[key] = array
        return checked

    @property
    def vertex_count(self) -> int:
        """Vertices in the primitive."""
        return len(self._attributes["POSITION"])

    @property
    def element_count(self) -> int:
        """Vertices the draw reads: the index count, or the vertex count."""
        return len(self._indices) if self._indices is not None else self.vertex_count

    @property
    def triangle_count(self) -> int:
        """Triangles one draw makes (0 for points and lines)."""
        n = self.element_count
        if self.mode == "triangles":
            return n // 3
        if self.mode in ("triangle_strip", "triangle_fan"):
            return max(0, n - 2)
        return 0

    def elements(self) -> np.ndarray:
        """What the draw makes, each element its vertices: (triangles, 3) with strips and fans unrolled
        as glTF winds them (a strip's odd triangles' first two swapped), (segments, 2) with strips and
        loops unrolled, or (points, 1) — for writers of formats that list elements out."""
        order = self._indices.astype(np.int64) if self._indices is not None else np.arange(self.vertex_count)
        k = np.arange(max(len(order) - 2, 0))
        if self.mode == "triangles":
            return order[:len(order) // 3 * 3].reshape(-1, 3)
        if self.mode == "triangle_strip":
            odd = k % 2
            return order[np.stack([k + odd, k + 1 - odd, k + 2], axis=1)]
        if self.mode == "triangle_fan":
            return order[np.stack([np.zeros_like(k), k + 1, k + 2], axis=1)]
        if self.mode == "lines":
            return order[:len(order) // 2 * 2].reshape(-1, 2)
        if self.mode in ("line_strip", "line_loop"):
            closing = self.mode == "line_loop" and len(order) > 2
            ends = np.r_[order[1:], order[:1]] if closing else order[1:]
            return np.stack([order[:len(ends)], ends], axis=1)
        return order.reshape(-1, 1)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Object-space (min, max) of POSITION (morph targets at rest)."""
        if self._bounds is None:
            p = self.values("POSITION")
            self._bounds = (p.min(axis=0).astype(np.float64), p.max(axis=0).astype(np.float64))
        return self._bounds


class Mesh:
    """Primitives drawn together at a node, with default morph weights."""

    def __init__(self, primitives: Sequence[Primitive], *, name: str = "", weights=None,
                 target_names: Sequence[str] = (), extras: dict | None = None, extensions: dict | None = None):
        self.primitives = list(primitives)
        self.name = name
        self.weights = None if weights is None else np.asarray(weights, dtype=np.float32)
        self.target_names = list(target_names)
        self.extras = dict(extras or {})
        self.extensions = dict(extensions or {})

    @property
    def target_count(self) -> int:
        """Morph targets of the primitive that has the most."""
        return max((len(p.targets) for p in self.primitives), default=0)


class Skin:
    """Joints (nodes) and their inverse bind matrices (J, 4, 4); the skinned
    vertex is sum_i w_i * world(joint_i) * inverse_bind_i * p (``method``
    "linear", glTF's), or those matrices blended as dual quaternions
    ("dual_quaternion", UsdSkel's: geometry/deform.py)."""

    def __init__(self, joints: Sequence, inverse_bind_matrices=None, *, skeleton=None, name: str = "",
                 method: str = "linear", extras: dict | None = None):
        if method not in SKINNING_METHODS:
            raise ConfigError(f"skin {name!r}: skinning method {method!r} is not one of {SKINNING_METHODS}")
        self.method = method
        self.joints = list(joints)
        if inverse_bind_matrices is None:
            inverse_bind_matrices = np.tile(np.eye(4, dtype=np.float32), (len(self.joints), 1, 1))
        ibm = np.asarray(inverse_bind_matrices, dtype=np.float32)
        if ibm.shape != (len(self.joints), 4, 4):
            raise ConfigError(f"skin {name!r} has {len(self.joints)} joints but inverse bind matrices of "
                              f"shape {ibm.shape}")
        self.inverse_bind_matrices = ibm
        self.skeleton = skeleton
        self.name = name
        self.extras = dict(extras or {})
