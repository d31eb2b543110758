"""The scene: root nodes, and every node's world matrix in one (N, 4, 4)
array, updated in one vectorized step per depth level, parents before
children, recomputing only the nodes that moved and their descendants."""

from __future__ import annotations

import weakref

from typing import Iterable, Iterator

import numpy as np

from ..errors import ConfigError
from ..geometry.transforms import compose_trs
from .node import Node


class Scene:
    """Root nodes, world transforms and effective visibility.

    ``update()`` brings ``world`` (float32, one matrix per node in
    ``nodes`` order) up to date and returns how many matrices it recomputed.
    ``structure_version`` changes when nodes are added or removed,
    ``content_version`` when what a node carries changes, and
    ``transform_version`` whenever a world matrix does (``world_versions``
    says which), ``instance_version`` when a node's per-instance values do
    (``instance_versions`` says which); the renderer rebuilds what depends
    on each only when it changes.
    """

    def __init__(self, roots: Iterable[Node] = (), name: str = ""):
        self.name = name
        self.animations: list = []
        #: The demo's motion as data (a scene/timeline.Timeline), saved with the scene; None: none.
        self.timeline = None
        #: What each renderer that drew the scene keeps for it (its draw list),
        #: keyed weakly by renderer, so that it lives exactly as long as the scene.
        self.mirrors: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self.extras: dict = {}
        self.extensions: dict = {}
        #: The names of the scene's material variants (KHR_materials_variants), in the file's order.
        self.variants: list[str] = []
        #: The variant selected (None: every primitive in its own material).
        self.variant: str | None = None
        self._roots: list[Node] = []
        self._nodes: list[Node] = []
        self._parents = np.zeros(0, dtype=np.int64)
        self._local = np.zeros((0, 4, 4))
        self._world64 = np.zeros((0, 4, 4))  # kept in double so deep hierarchies do not drift
        self._world = np.zeros((0, 4, 4), dtype=np.float32)
        self._visible = np.zeros(0, dtype=bool)
        self._layers = np.zeros(0, dtype=np.int64)
        self._world_versions = np.zeros(0, dtype=np.int64)
        self._instance_versions = np.zeros(0, dtype=np.int64)
        self.instance_version = 0
        self._moved: dict[int, Node] = {}
        self._structure_dirty = True
        self._visibility_dirty = True
        self.structure_version = 0
        self.content_version = 0
        self.transform_version = 0
        self.last_update_count = 0
        for root in roots:
            self.add(root)

    # -- structure ----------------------------------------------------------------
    @property
    def roots(self) -> tuple[Node, ...]:
        """The root nodes, in order."""
        return tuple(self._roots)

    def add(self, node: Node) -> Node:
        """Add ``node`` (and its subtree) as a new root."""
        if node._parent is not None:
            node._parent.remove(node)
        if node._scene is not None:
            node._scene.remove(node)
        self._roots.append(node)
        self._attach(node)
        return node

    def remove(self, node: Node) -> None:
        """Take a node and its subtree out of the scene."""
        if node._scene is not self:
            raise ConfigError(f"node {node.name!r} is not in scene {self.name!r}")
        if node._parent is not None:
            node._parent.remove(node)
        else:
            self._roots.remove(node)
            self._detach(node)

    @property
    def nodes(self) -> list[Node]:
        """Every node, parents before children; ``node`` is ``nodes[index_of(node)]``."""
        self._rebuild_if_needed()
        return list(self._nodes)

    def index_of(self, node: Node) -> int:
        """The node's row in ``world``."""
        self._rebuild_if_needed()
        if node._scene is not self:
            raise ConfigError(f"node {node.name!r} is not in scene {self.name!r}")
        return node._index

    def indices_of(self, nodes) -> np.ndarray:
        """The rows in ``world`` of several nodes, as an int64 array."""
        self._rebuild_if_needed()
        nodes = list(nodes)
        stranger = next((n for n in nodes if n._scene is not self), None)
        if stranger is not None:
            raise ConfigError(f"node {stranger.name!r} is not in scene {self.name!r}")
        return np.fromiter((n._index for n in nodes), dtype=np.int64, count=len(nodes))

    def traverse(self) -> Iterator[Node]:
        """Every node, parents before children."""
        return iter(self.nodes)

    def select_variant(self, name: str | None) -> None:
        """Draw every primitive of the scene in the material variant ``name`` (one of ``variants``) maps it
        to, or in its own where it has none for it; None: every primitive in its own material."""
        if name is not None and name not in self.variants:
            raise ConfigError(f"the scene has no material variant {name!r}",
                              hint="its variants: " + (", ".join(map(repr, self.variants)) or "none"))
        for node in self.nodes:
            if node.mesh is not None:
                for primitive in node.mesh.primitives:
                    primitive.select_variant(name)
        self.variant = name

    def find(self, name: str) -> Node | None:
        """The first node called ``name``, or None."""
        return next((n for n in self.nodes if n.name == name), None)

    def _attach(self, node: Node) -> None:
        """A subtree joined the scene."""
        for n in node.traverse():
            n._scene = self
        self._structure_changed()

    def _detach(self, node: Node) -> None:
        """A subtree left the scene."""
        for n in node.traverse():
            n._scene, n._index = None, -1
        self._structure_changed()

    def _structure_changed(self) -> None:
        self._structure_dirty = True
        self.structure_version += 1

    def _content_changed(self) -> None:
        self.content_version += 1

    def _visibility_changed(self) -> None:
        self._visibility_dirty = True

    def _mark_moved(self, node: Node) -> None:
        self._moved[id(node)] = node

    def _instance_params_changed(self, node: Node) -> None:
        self.instance_version += 1
        if not self._structure_dirty:
            self._instance_versions[node._index] = self.instance_version

    def _rebuild_if_needed(self) -> None:
        if not self._structure_dirty:
            return
        # Nodes are numbered depth first, so a subtree is the range [i, ends[i]): an
        # entry None on the stack closes the subtree of the node pushed before it.
        nodes, parents, ends, opened = [], [], [], []
        stack: list = [(root, -1) for root in reversed(self._roots)]
        while stack:
            entry = stack.pop()
            if entry is None:
                ends[opened.pop()] = len(nodes)
                continue
            node, parent = entry
            node._index = len(nodes)
            nodes.append(node)
            parents.append(parent)
            ends.append(0)
            opened.append(node._index)
            stack.append(None)
            stack.extend((child, node._index) for child in reversed(node._children))
        self._nodes = nodes
        self._parents = np.asarray(parents, dtype=np.int64)
        self._subtree_end = np.asarray(ends, dtype=np.int64)
        count = len(nodes)
        self._local = np.zeros((count, 4, 4))
        self._world64 = np.zeros((count, 4, 4))
        self._world = np.zeros((count, 4, 4), dtype=np.float32)
        self._world_versions = np.zeros(count, dtype=np.int64)
        self.instance_version += 1
        self._instance_versions = np.full(count, self.instance_version, dtype=np.int64)
        self._moved = {id(n): n for n in nodes}
        self._structure_dirty = False
        self._visibility_dirty = True

    # -- update -----------------------------------------------------------------------
    def update(self) -> int:
        """Recompute the world matrices of moved nodes and their descendants,
        and effective visibility; return the number of matrices recomputed."""
        self._rebuild_if_needed()
        if self._visibility_dirty:
            self._update_visibility()
        if not self._moved:
            self.last_update_count = 0
            return 0
        moved = [n for n in self._moved.values() if n._scene is self]
        self._moved = {}
        self._update_locals(moved)
        dirty = self._below(np.fromiter((n._index for n in moved), dtype=np.int64, count=len(moved)))
        self._update_worlds(np.flatnonzero(dirty))
        self.last_update_count = int(dirty.sum())
        self.transform_version += 1
        self._world_versions[dirty] = self.transform_version
        return self.last_update_count

    def _below(self, roots: np.ndarray) -> np.ndarray:
        """Which nodes are ``roots`` or below one of them (a mask)."""
        marks = np.zeros(len(self._nodes) + 1, dtype=np.int64)
        np.add.at(marks, roots, 1)
        np.subtract.at(marks, self._subtree_end[roots], 1)
        return np.cumsum(marks[:-1]) > 0

    def _update_worlds(self, dirty: np.ndarray) -> None:
        """World matrices of the ``dirty`` nodes (every descendant of a dirty
        node is dirty) by pointer jumping: each node holds the product of the
        local matrices from just below an ancestor down to itself, and each
        round composes it with that ancestor's product, halving the rest of
        the chain, until the ancestor is clean (its world is current) or
        none. A chain of depth d takes log2(d) batched steps, not d."""
        count = len(self._nodes)
        product = self._local[dirty]
        ancestor = self._parents[dirty]
        slot = np.full(count, -1, dtype=np.int64)
        slot[dirty] = np.arange(len(dirty))
        while True:
            pending = np.flatnonzero((ancestor >= 0) & (slot[np.maximum(ancestor, 0)] >= 0))
            if not len(pending):
                break
            via = slot[ancestor[pending]]
            product[pending] = np.matmul(product[via], product[pending])  # the right side is read first
            ancestor[pending] = ancestor[via]
        rooted = ancestor >= 0
        product[rooted] = np.matmul(self._world64[ancestor[rooted]], product[rooted])
        self._world64[dirty] = product
        self._world[dirty] = product

    def _update_locals(self, moved: list[Node]) -> None:
        trs = [n for n in moved if n._matrix is None]
        if trs:
            index = np.fromiter((n._index for n in trs), dtype=np.int64, count=len(trs))
            self._local[index] = compose_trs(np.array([n._translation for n in trs]),
                                             np.array([n._rotation for n in trs]),
                                             np.array([n._scale for n in trs]))
        for n in moved:
            if n._matrix is not None:
                self._local[n._index] = n._matrix

    def _update_visibility(self) -> None:
        nodes = self._nodes
        hidden = np.flatnonzero(~np.fromiter((n._visible for n in nodes), dtype=bool, count=len(nodes)))
        self._visible = ~self._below(hidden)  # a hidden node hides its subtree
        self._layers = np.fromiter((n._layers for n in nodes), dtype=np.int64, count=len(nodes))
        self._visibility_dirty = False

    @property
    def world(self) -> np.ndarray:
        """World matrices (N, 4, 4) float32 in ``nodes`` order, up to date."""
        self.update()
        return self._world

    @property
    def world_versions(self) -> np.ndarray:
        """Per node, the ``transform_version`` at which its world matrix last changed."""
        self.update()
        return self._world_versions

    @property
    def instance_versions(self) -> np.ndarray:
        """Per node, the ``instance_version`` at which its ``instance_params`` last changed."""
        self._rebuild_if_needed()
        return self._instance_versions

    @property
    def visible(self) -> np.ndarray:
        """Effective visibility per node (hidden when any ancestor is hidden)."""
        self.update()
        return self._visible

    @property
    def layers(self) -> np.ndarray:
        """Layer masks per node."""
        self.update()
        return self._layers

    def world_matrix(self, node: Node) -> np.ndarray:
        """One node's world matrix (a copy)."""
        return self.world[self.index_of(node)].copy()

    def bounds(self, *, exact: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
        """World-space (min, max) of every visible mesh, at the current pose
        (skinned and morphed meshes as they are deformed now); None when the
        scene has no visible mesh. Deformed meshes get the conservative box
        culling uses (:func:`~demoengine.scene.pose.posed_box`), or with
        ``exact`` the box of their vertices posed on the CPU (for framing)."""
        from ..geometry.bounds import transform_boxes
        from .pose import posed_box, posed_points_box
        world, visible = self.world, self.visible
        lows, highs = [], []
        for node in self._nodes:
            if node._mesh is None or not visible[node._index]:
                continue
            for primitive in node._mesh.primitives:
                if node._skin is not None or primitive.targets:
                    box_lo, box_hi = (posed_points_box if exact else posed_box)(node, primitive)
                else:
                    lo, hi = primitive.bounds
                    (box_lo,), (box_hi,) = transform_boxes(world[node._index][None], lo[None], hi[None])
                lows.append(box_lo)
                highs.append(box_hi)
        if not lows:
            return None
        return np.min(lows, axis=0), np.max(highs, axis=0)
