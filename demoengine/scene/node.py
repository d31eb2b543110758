"""Scene-graph nodes: a name, a local transform, children, and what the node
carries (a mesh, a camera, a light). Nodes never draw themselves; the
renderer reads them. World matrices live in the owning :class:`Scene`'s
arrays, so that a whole hierarchy updates in a few vectorized steps."""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ..errors import ConfigError
from .versioned import TrackedValues

_IDENTITY_ROTATION = (0.0, 0.0, 0.0, 1.0)
#: The local-transform components, by the attribute that holds each.
TRANSFORM_PATHS = {"translation": "_translation", "rotation": "_rotation", "scale": "_scale"}


def _instance_value(node, name: str, value):
    """A per-instance value as a float or a tuple of floats (its surface checks the rest when drawn)."""
    array = np.asarray(value, dtype=np.float64) if not isinstance(value, str) else None
    if array is None or array.ndim > 1 or array.size not in (1, 2, 3, 4) or not np.all(np.isfinite(array)):
        raise ConfigError(f"per-instance value {name} = {value!r} is not 1 to 4 finite numbers")
    return float(array) if array.ndim == 0 else tuple(float(v) for v in array)


def _vector(value, size: int, what: str) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64).reshape(-1)
    if array.shape != (size,) or not np.isfinite(array).all():  # the method: 3x less overhead per node
        raise ConfigError(f"node {what} must be {size} finite numbers, got {value!r}")
    return array


class Node:
    """A node of the scene graph.

    The local transform is either translation, rotation (a unit quaternion
    (x, y, z, w)) and scale, composed as T * R * S like glTF, or an explicit
    ``matrix``; setting either form replaces the other. ``visible`` hides the
    node and its subtree; ``layers`` is a bit mask a view can filter on;
    ``cast_shadows`` puts the node's mesh in shadow passes; ``static`` says
    it will not move, so the renderer merges its mesh with others from the
    first frame (render/merging.py; unmarked nodes merge once they stay
    still a while, and any node that moves leaves its merge); ``weights``
    overrides its mesh's default morph-target weights; ``instance_params``
    overrides, for this node alone, the per-instance parameters of its
    materials' surfaces (a colour per node, still drawn in one batch).
    """

    def __init__(self, name: str = "", *, translation=(0.0, 0.0, 0.0), rotation=_IDENTITY_ROTATION,
                 scale=(1.0, 1.0, 1.0), matrix=None, mesh=None, camera=None, light=None, skin=None,
                 children=(), visible: bool = True, layers: int = 1, cast_shadows: bool = True,
                 static: bool = False, weights=None, instance_params: dict | None = None, extras: dict | None = None,
                 extensions: dict | None = None):
        self.name = name
        # Own arrays, or in a scene rows of its TRS arrays (Scene._rebuild_if_needed): written in place.
        self._translation = _vector(translation, 3, "translation").copy()
        self._rotation = _vector(rotation, 4, "rotation").copy()
        self._scale = _vector(scale, 3, "scale").copy()
        self._matrix = None
        self._mesh, self._camera, self._light, self._skin = mesh, camera, light, skin
        self._visible = bool(visible)
        self._layers = int(layers)
        self._cast_shadows = bool(cast_shadows)
        self._static = bool(static)
        self.weights = None if weights is None else np.asarray(weights, dtype=np.float32)
        self._instance_params = TrackedValues(instance_params, self, _instance_value, Node._instance_params_changed)
        self.extras = dict(extras or {})
        self.extensions = dict(extensions or {})  # ones the engine does not know, kept for saving
        self._parent: Node | None = None
        self._children: list[Node] = []
        self._scene = None
        self._index = -1
        if matrix is not None:
            self.matrix = matrix
        for child in children:
            self.add(child)

    # -- transform ------------------------------------------------------------
    @property
    def translation(self) -> np.ndarray:
        """Local translation (x, y, z) in metres."""
        return self._translation.copy()

    @translation.setter
    def translation(self, value) -> None:
        translation = _vector(value, 3, "translation")
        self._matrix_to_trs()
        self._translation[:] = translation
        self._moved()

    def _matrix_to_trs(self) -> None:
        """Before one TRS part is set on a node placed by a matrix: the matrix's parts become the node's
        TRS (as glTF readers take them), so the other parts stay where the matrix had them (shear is lost)."""
        if self._matrix is not None:
            from ..geometry.transforms import decompose
            self._translation[:], self._rotation[:], self._scale[:] = decompose(self._matrix)
            self._matrix = None
            if self._scene is not None:
                self._scene._placed_by_matrix(self, False)

    @property
    def rotation(self) -> np.ndarray:
        """Local rotation as a unit quaternion (x, y, z, w)."""
        return self._rotation.copy()

    @rotation.setter
    def rotation(self, value) -> None:
        q = _vector(value, 4, "rotation")
        length = np.linalg.norm(q)
        if length == 0:
            raise ConfigError("node rotation quaternion has zero length")
        self._matrix_to_trs()
        self._rotation[:] = q / length
        self._moved()

    @property
    def scale(self) -> np.ndarray:
        """Local scale factors (x, y, z)."""
        return self._scale.copy()

    @scale.setter
    def scale(self, value) -> None:
        scale = _vector(value, 3, "scale")
        self._matrix_to_trs()
        self._scale[:] = scale
        self._moved()

    @property
    def matrix(self) -> np.ndarray | None:
        """The explicit local matrix, or None when the node uses TRS."""
        return None if self._matrix is None else self._matrix.copy()

    @matrix.setter
    def matrix(self, value) -> None:
        m = np.asarray(value, dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ConfigError(f"node matrix must be a finite 4x4 array, got shape {m.shape}")
        self._matrix = m.copy()
        if self._scene is not None:
            self._scene._placed_by_matrix(self, True)
        self._moved()

    def local_matrix(self) -> np.ndarray:
        """The local transform as a 4x4 float64 matrix."""
        from ..geometry.transforms import compose_trs
        if self._matrix is not None:
            return self._matrix.copy()
        return compose_trs(self._translation, self._rotation, self._scale)

    @property
    def world_matrix(self) -> np.ndarray:
        """The node's world matrix (float32). In a scene it comes from the
        scene's arrays, updated first if anything moved."""
        if self._scene is not None:
            return self._scene.world_matrix(self)
        return self.composed_world_matrix().astype(np.float32)

    def composed_world_matrix(self) -> np.ndarray:
        """The world matrix composed from the local matrices up the parents, in double precision (what a
        file writer wants; the scene's arrays hold float32)."""
        m = self.local_matrix()
        node = self._parent
        while node is not None:
            m = node.local_matrix() @ m
            node = node._parent
        return m

    # -- what the node carries ------------------------------------------------
    def _content_property(name: str, doc: str):
        attribute = "_" + name

        def get(self):
            return getattr(self, attribute)

        def set_(self, value):
            setattr(self, attribute, value)
            if self._scene is not None:
                self._scene._content_changed()
        return property(get, set_, doc=doc)

    mesh = _content_property("mesh", "The :class:`~demoengine.scene.mesh.Mesh` drawn at this node, or None.")
    camera = _content_property("camera", "The :class:`~demoengine.scene.camera.Camera` at this node, or None.")
    light = _content_property("light", "The :class:`~demoengine.scene.light.Light` at this node, or None.")
    skin = _content_property("skin", "The :class:`~demoengine.scene.mesh.Skin` deforming this node's mesh.")
    cast_shadows = _content_property("cast_shadows", "Whether the node's mesh is drawn into shadow maps.")
    static = _content_property("static", "Whether the node is declared not to move: merged from the first frame.")
    del _content_property

    @property
    def instance_params(self) -> TrackedValues:
        """Per-instance parameter values for this node's draws, by parameter name."""
        return self._instance_params

    @instance_params.setter
    def instance_params(self, values: dict) -> None:
        self._instance_params = TrackedValues(values, self, _instance_value, Node._instance_params_changed)
        self._instance_params_changed()

    def _instance_params_changed(self) -> None:
        if self._scene is not None:
            self._scene._instance_params_changed(self)

    @property
    def visible(self) -> bool:
        """Whether the node and its subtree are drawn."""
        return self._visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self._visible = bool(value)
        if self._scene is not None:
            self._scene._visibility_changed()

    @property
    def layers(self) -> int:
        """Bit mask of the layers the node belongs to (a view draws ``view.layers & layers``)."""
        return self._layers

    @layers.setter
    def layers(self, value: int) -> None:
        self._layers = int(value)
        if self._scene is not None:
            self._scene._visibility_changed()

    # -- hierarchy --------------------------------------------------------------
    @property
    def parent(self) -> "Node | None":
        """The parent node, or None for a root."""
        return self._parent

    @property
    def children(self) -> tuple["Node", ...]:
        """The child nodes, in order."""
        return tuple(self._children)

    @property
    def scene(self):
        """The :class:`Scene` this node is in, or None."""
        return self._scene

    def add(self, child: "Node") -> "Node":
        """Make ``child`` the last child of this node (moving it from its old parent)."""
        # Only a node with children can be an ancestor: a leaf is added without walking up.
        if child is self or (child._children and any(a is child for a in self.ancestors())):
            raise ConfigError(f"adding node {child.name!r} under {self.name!r} would make a cycle")
        if child._parent is not None:
            child._parent.remove(child)
        elif child._scene is not None:
            child._scene.remove(child)
        child._parent = self
        self._children.append(child)
        if self._scene is not None:
            self._scene._attach(child)
        return child

    def remove(self, child: "Node") -> None:
        """Detach a child (and its subtree)."""
        if child._parent is not self:
            raise ConfigError(f"node {child.name!r} is not a child of {self.name!r}")
        self._children.remove(child)
        child._parent = None
        if self._scene is not None:
            self._scene._detach(child)

    def ancestors(self) -> Iterator["Node"]:
        """The parent, its parent, and so on up to the root."""
        node = self._parent
        while node is not None:
            yield node
            node = node._parent

    def traverse(self) -> Iterator["Node"]:
        """This node and its descendants, parents before children (depth first)."""
        stack = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node._children))

    def _moved(self) -> None:
        if self._scene is not None:
            self._scene._mark_moved(self)

    def __repr__(self) -> str:
        return f"Node({self.name!r})"


def assign_transforms(nodes, path: str, values) -> None:
    """Set one local-transform component (``path`` in TRANSFORM_PATHS) of many
    nodes at once, node i to row i of ``values`` (N, 3, or N, 4 for
    rotations, which are normalized): what the property setters do, checked
    for the whole batch in one step, for animation."""
    if path not in TRANSFORM_PATHS:
        raise ConfigError(f"{path!r} is not a transform component", hint="one of " + ", ".join(TRANSFORM_PATHS))
    values = np.array(values, dtype=np.float64)
    width = 4 if path == "rotation" else 3
    if values.shape != (len(nodes), width) or not np.all(np.isfinite(values)):
        raise ConfigError(f"node {path}s must be {len(nodes)} rows of {width} finite numbers, "
                          f"got shape {values.shape}")
    if path == "rotation":
        lengths = np.linalg.norm(values, axis=1, keepdims=True)
        if np.any(lengths == 0):
            bad = nodes[int(np.flatnonzero(lengths[:, 0] == 0)[0])]
            raise ConfigError(f"node {bad.name!r} rotation quaternion has zero length")
        values /= lengths
    scene = nodes[0]._scene if len(nodes) else None
    if scene is not None and all(node._scene is scene for node in nodes):  # one write into its TRS rows
        scene._assign_transforms(scene.indices_of(nodes), path, values)
        return
    attribute = TRANSFORM_PATHS[path]
    for node, row in zip(nodes, values):
        node._matrix_to_trs()
        getattr(node, attribute)[:] = row
        node._moved()
