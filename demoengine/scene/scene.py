"""The scene: root nodes, and every node's world matrix in one (N, 4, 4)
array, updated in one vectorized step per depth level, parents before
children, recomputing only the nodes that moved and their descendants."""

from __future__ import annotations

import weakref

from typing import Iterable, Iterator

import numpy as np

from ..errors import ConfigError
from ..geometry.transforms import compose_trs
from .node import TRANSFORM_PATHS, Node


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
        # Every node's local TRS, rows its nodes read and write in place; which are placed by a matrix.
        self._trs = {path: np.zeros((0, width)) for path, width in (("translation", 3), ("rotation", 4),
                                                                    ("scale", 3))}
        self._by_matrix = np.zeros(0, dtype=bool)
        self._moved = np.zeros(0, dtype=bool)  # which nodes' locals changed since the last update
        self._any_moved = False  # whether any is (update's check, made several times a frame)
        self._plan: tuple = (None, None)  # _jump_plan's last: (its key, its steps)
        self._structure_dirty = True
        self._visibility_dirty = True
        self.structure_version = 0
        self.content_version = 0
        self.transform_version = 0
        #: Counts changes of effective visibility or layers (``visible``, ``layers``).
        self.visibility_version = 0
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
        if not self._structure_dirty:  # a rebuild moves every node
            self._moved[node._index] = True
            self._any_moved = True

    def _placed_by_matrix(self, node: Node, by_matrix: bool) -> None:
        if not self._structure_dirty:
            self._by_matrix[node._index] = by_matrix

    def _assign_transforms(self, indices: np.ndarray, path: str, values: np.ndarray) -> None:
        """Node.assign_transforms for nodes of this scene at ``indices``: one write into their rows."""
        for index in indices[self._by_matrix[indices]]:  # their matrices' parts first
            self._nodes[index]._matrix_to_trs()
        self._trs[path][indices] = values
        self._moved[indices] = True
        self._any_moved = True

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
        for path, name in TRANSFORM_PATHS.items():  # the nodes' parts gathered, then read from the rows
            width = self._trs[path].shape[1]  # 3, or a quaternion's 4
            rows = self._trs[path] = np.array([getattr(n, name) for n in nodes]).reshape(count, width)
            for node, row in zip(nodes, rows):
                setattr(node, name, row)
        self._by_matrix = np.fromiter((n._matrix is not None for n in nodes), dtype=bool, count=count)
        self._moved = np.ones(count, dtype=bool)
        self._any_moved = True
        self._structure_dirty = False
        self._visibility_dirty = True

    # -- update -----------------------------------------------------------------------
    def update(self) -> int:
        """Recompute the world matrices of moved nodes and their descendants,
        and effective visibility; return the number of matrices recomputed."""
        self._rebuild_if_needed()
        if self._visibility_dirty:
            self._update_visibility()
        if not self._any_moved:
            self.last_update_count = 0
            return 0
        self._any_moved = False
        moved = np.flatnonzero(self._moved)
        if not len(moved):
            self.last_update_count = 0
            return 0
        self._moved[:] = False
        self._update_locals(moved)
        dirty = self._below(moved)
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
        none. A chain of depth d takes log2(d) batched steps, not d; which
        nodes each step composes depends only on the dirty set, so the steps
        are planned once for the set an animation moves frame after frame."""
        rounds, rooted, ancestors = self._jump_plan(dirty)
        product = self._local[dirty]
        for pending, via in rounds:
            product[pending] = np.matmul(product[via], product[pending])  # the right side is read first
        product[rooted] = np.matmul(self._world64[ancestors], product[rooted])
        self._world64[dirty] = product
        self._world[dirty] = product

    def _jump_plan(self, dirty: np.ndarray) -> tuple[list, np.ndarray, np.ndarray]:
        """_update_worlds' steps for ``dirty``: each round's composed slots and the slots they compose
        with, then the slots whose chains end under a clean ancestor and those ancestors (kept for the
        last set planned)."""
        key = (self.structure_version, dirty.tobytes())
        if self._plan[0] == key:
            return self._plan[1]
        ancestor = self._parents[dirty]
        slot = np.full(len(self._nodes), -1, dtype=np.int64)
        slot[dirty] = np.arange(len(dirty))
        rounds = []
        while True:
            pending = np.flatnonzero((ancestor >= 0) & (slot[np.maximum(ancestor, 0)] >= 0))
            if not len(pending):
                break
            via = slot[ancestor[pending]]
            rounds.append((pending, via))
            ancestor[pending] = ancestor[via]
        rooted = np.flatnonzero(ancestor >= 0)
        plan = (rounds, rooted, ancestor[rooted])
        self._plan = (key, plan)
        return plan

    def _update_locals(self, moved: np.ndarray) -> None:
        """The local matrices of the ``moved`` nodes: from their TRS rows at once, or their matrices."""
        by_matrix = self._by_matrix[moved]
        trs = moved[~by_matrix]
        if len(trs):
            self._local[trs] = compose_trs(self._trs["translation"][trs], self._trs["rotation"][trs],
                                           self._trs["scale"][trs])
        for index in moved[by_matrix]:
            self._local[index] = self._nodes[index]._matrix

    def _update_visibility(self) -> None:
        nodes = self._nodes
        hidden = np.flatnonzero(~np.fromiter((n._visible for n in nodes), dtype=bool, count=len(nodes)))
        self._visible = ~self._below(hidden)  # a hidden node hides its subtree
        self._layers = np.fromiter((n._layers for n in nodes), dtype=np.int64, count=len(nodes))
        self._visibility_dirty = False
        self.visibility_version += 1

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
