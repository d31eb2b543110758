"""The scene's drawables as arrays, and the groups that can share one
instanced draw. Plain data (NumPy): the GPU state the renderer keeps for a
group lives in the renderer's own tables, keyed by the group.

A drawable is one (node, primitive). Drawables share a group when they have
the same geometry (primitives holding the same arrays, as 10,000 cubes of
one box do, are the same geometry), a material of the same *batch class* (the same surface,
alpha mode, sidedness, textures and shared parameter values: they may
differ in per-instance parameters, so one Material per cube, each with its
colour, still batches), the same deformer and the same winding. Each
drawable carries the rows its instance needs: model and normal matrices,
updated only for nodes that moved, and its per-instance parameter values.

After the node rows come the rows of static chunks (render/merging.py):
drawables that do not move, merged into one primitive each in world space;
their node rows are then not drawn (:meth:`DrawList.alive`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ConfigError
from ..geometry.bounds import transform_boxes
from ..geometry.deform import cofactor_and_determinant
from ..scene.pose import deform_extents, posed_box
from ..scene.versioned import changed_since, last_change
from ..surfaces import ALPHA_MODES, Surface, get_surface
from .layout import SurfaceLayout, surface_layout
from .merging import SORT_DIRECTIONS, VERTEX_BUDGET, Merges, layout_signature, mergeable_group
from .pass_kinds import TRANSMISSION_FEATURE
from .uniforms import INSTANCE_BASE_BYTES

#: Passes in drawing order: opaque, alpha-tested, then blended.
PASS_OPAQUE, PASS_MASK, PASS_BLEND = 0, 1, 2
#: Floats of an instance before its parameters: model (16) and normal matrix (3 x vec4).
BASE_FLOATS = INSTANCE_BASE_BYTES // 4
#: The instance rows of a chunk, whose vertices are in world space: identity model and normal matrices.
IDENTITY_BASE = np.r_[np.eye(4).reshape(16), np.eye(3, 4).reshape(12)].astype(np.float32)


@dataclass(eq=False)
class DrawGroup:
    """What one instanced batch draws: a primitive with the first material of
    a batch class (whose shared values and textures every member has), its
    surface, the deformer (the node whose skin or morph weights deform it,
    or whose view a subdivision surface is tessellated to; None: rigid),
    whether the winding is mirrored, and the static chunk it draws (render/merging.py: its indices
    hold its triangles once per sort direction; a frame draws one), or None."""

    index: int
    primitive: object
    material: object
    surface: Surface
    layout: SurfaceLayout
    deformer: object
    mirrored: bool
    chunk: object = None

    @property
    def sections(self) -> int:
        """How many times its indices hold its triangles (a static chunk's sort directions; else once)."""
        return 1 if self.chunk is None else len(SORT_DIRECTIONS)

    @property
    def pass_index(self) -> int:
        """The pass it draws in, from its alpha mode."""
        return ALPHA_MODES.index(self.material.alpha_mode)

    @property
    def order_independent(self) -> bool:
        """Whether it draws in the weighted blended pass (a blended material of such a surface that
        does not transmit)."""
        return self.material.alpha_mode == "blend" and self.surface.order_independent and not self.transmitting

    @cached_property
    def features(self) -> tuple[str, ...]:
        """The defines of its material's feature parameters away from their defaults (Surface.features),
        asked once a grouping: the pass tables, the group states and the selections all read them."""
        return self.surface.features(self.material.params)

    @property
    def transmitting(self) -> bool:
        """Whether light comes through it from what is drawn behind (its material has the surface's
        transmission feature): it draws in the transmission pass, over the others."""
        return TRANSMISSION_FEATURE in self.features

    @property
    def tessellated(self) -> bool:
        """Whether it is a subdivision surface drawn tessellated (render/subdivision.py)."""
        return is_tessellated(self.primitive)

    @property
    def casts_shadows(self) -> bool:
        """Whether its material casts shadows."""
        return self.material.casts_shadows


def is_tessellated(primitive) -> bool:
    """Whether ``primitive`` is drawn as a tessellated subdivision surface (an adaptive one)."""
    surface = primitive.subdivision
    return surface is not None and surface.adaptive


def array_memory(array: np.ndarray) -> tuple[np.ndarray, tuple]:
    """The array that owns an array's memory, and a key for the memory itself
    (views of one array's memory, such as reshapes, share the key while the
    owner lives)."""
    owner = array
    while isinstance(owner.base, np.ndarray):
        owner = owner.base
    interface = array.__array_interface__
    return owner, (id(owner), interface["data"][0], array.nbytes, array.dtype.str, array.shape, interface["strides"])


def geometry_key(primitive) -> tuple:
    """What primitives must share to be one geometry on the GPU: the memory of
    every attribute, of the indices and of the morph targets' deltas, and
    the draw mode."""
    def memory(arrays: dict) -> tuple:
        return tuple(sorted((name, array_memory(array)[1]) for name, array in arrays.items()))
    indices = array_memory(primitive.indices)[1] if primitive.indices is not None else None
    return (primitive.mode, memory(primitive.attributes), indices, tuple(memory(t) for t in primitive.targets))


def batch_key(material, surface: Surface) -> tuple:
    """What materials must share to be drawn in one batch: everything but
    their per-instance parameters (the shared parameters' values last)."""
    textures = tuple(sorted((slot, id(ref.texture), ref.sampler, ref.texcoord, ref.offset, ref.rotation, ref.scale)
                            for slot, ref in material.textures.items()))
    shared = tuple(surface.value(material.params, p.name) for p in surface.uniform_params)
    return (material.surface, material.alpha_mode, material.double_sided, material.casts_shadows,
            material.alpha_cutoff, material.point_size, textures, shared)


def _first_index_of(keys: list) -> np.ndarray:
    """For each key, the index of the first equal key (the class it belongs to, named by its first member)."""
    first: dict = {}
    return np.array([first.setdefault(key, index) for index, key in enumerate(keys)], dtype=np.int64)


def normal_matrices(models: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normal matrices (N, 3, 3) of model matrices (N, 4, 4), and which are
    mirrored (negative determinant): the sign-corrected cofactor matrices
    (the inverse transpose up to a positive scale, defined for singular
    matrices too), scaled to unit size (the shader normalizes)."""
    linear = np.asarray(models, dtype=np.float64)[:, :3, :3]
    normals, det = cofactor_and_determinant(linear)
    mirrored = det < 0
    size = np.abs(normals).max(axis=(1, 2))
    return normals / np.where(size > 0, size, 1.0)[:, None, None], mirrored


def _drawables(scene, default_material):
    """A scene's drawables, one row per (node, primitive): the nodes, the distinct primitives and materials,
    each row's primitive, material and deformer (0: none; else a number per deformed node, which is drawn
    alone: its own weights or pose, or a surface tessellated to it), and the deformed nodes by number."""
    nodes, primitives, materials = [], [], []
    primitive_ids: dict[int, int] = {}
    material_ids: dict[int, int] = {}
    primitive_of, material_of, deformers = [], [], []
    deformer_ids: dict[int, int] = {}
    deformed: dict[int, object] = {}
    for node in scene.nodes:
        if node.mesh is None:
            continue
        for primitive in node.mesh.primitives:
            material = primitive.material if primitive.material is not None else default_material
            primitive_of.append(primitive_ids.setdefault(id(primitive), len(primitive_ids)))
            if len(primitives) < len(primitive_ids):
                primitives.append(primitive)
            material_of.append(material_ids.setdefault(id(material), len(material_ids)))
            if len(materials) < len(material_ids):
                materials.append(material)
            if node.skin is None and not primitive.targets and not is_tessellated(primitive):
                deformers.append(0)
            else:
                index = deformer_ids.setdefault(id(node), len(deformer_ids) + 1)
                deformed[index] = node
                deformers.append(index)
            nodes.append(node)
    return nodes, primitives, materials, primitive_of, material_of, deformers, deformed


class DrawList:
    """Every drawable of a scene, and its groups.

    Built when the scene's structure or content changes; :meth:`refresh`
    brings it up to date each frame, redoing only what changed: rows of
    moved nodes, primitives with new data, materials with new values, nodes
    with new per-instance values; and merges what stays still into chunks
    of at most ``merge_budget`` vertices in all (0: none).
    """

    def __init__(self, scene, default_material, merge_budget: int = VERTEX_BUDGET):
        self.versions = (scene.structure_version, scene.content_version)
        self._default_material = default_material
        #: Set when a primitive was given another material: the list must be built again.
        self.stale = False
        nodes, primitives, materials, primitive_of, material_of, deformers, self._deformers = \
            _drawables(scene, default_material)
        self.nodes = nodes
        #: Rows that are nodes' drawables (the chunks' rows follow them).
        self.node_rows = len(nodes)
        self.node_index = scene.indices_of(nodes)
        self.primitives, self.materials = primitives, materials
        self._node_primitives = len(primitives)
        # Which row of those lists an object is (its id, while the list holds it).
        self._primitive_index = {id(p): i for i, p in enumerate(primitives)}
        self._material_index = {id(m): i for i, m in enumerate(materials)}
        self.primitive_of = np.asarray(primitive_of, dtype=np.int64)
        self.material_of = np.asarray(material_of, dtype=np.int64)
        self.deformer_of = np.asarray(deformers, dtype=np.int64)
        self.deformed_rows = np.flatnonzero(self.deformer_of > 0)
        #: Rows drawn as tessellated subdivision surfaces.
        self.tessellated = np.fromiter((is_tessellated(p) for p in primitives), dtype=bool,
                                       count=len(primitives))[self.primitive_of] if nodes else np.zeros(0, bool)
        self._deform_extents: dict[int, tuple] = {}  # id(primitive) -> (versions, DeformExtents)
        count = len(nodes)
        self.node_casts = np.fromiter((n.cast_shadows for n in nodes), dtype=bool, count=count)
        self.lows, self.highs, self.world_lows, self.world_highs = (np.zeros((count, 3)) for _ in range(4))
        self.mirrored = np.zeros(count, dtype=bool)
        self.base = np.zeros((count, BASE_FLOATS), dtype=np.float32)
        #: Counts changes of the rows' instance data (``base``, ``instance_values``): a pass drawing the
        #: same rows in the same order uploads them again only when it moved on.
        self.rows_version = 0
        self._start_caches()
        #: What the groups were made of: the rows' keys (geometry, batch class, deformer, winding), and per
        #: material its batch class but for the shared values, and its features. Shared values alone
        #: change nothing else.
        self._group_signature: tuple | None = None
        self._world_stamp = -1
        self._instance_stamp = -1
        self._change_stamp = -1
        self.instance_width = 0
        self.instance_values = np.zeros((count, 0), dtype=np.float32)
        self._material_rows = np.zeros((len(materials), 0), dtype=np.float32)
        self._materials_changed: list[int] = []
        self.groups: list[DrawGroup] = []
        self.group_of = np.zeros(count, dtype=np.int64)
        self.casts = np.zeros(count, dtype=bool)
        self.order_independent = np.zeros(count, dtype=bool)  # drawn in the weighted blended pass
        self.transmitting = np.zeros(count, dtype=bool)  # drawn in the transmission pass
        self.blended = np.zeros(count, dtype=bool)  # alpha-blended (drawn after the others, back to front)
        self.opaque = np.zeros(count, dtype=bool)  # neither blended nor cut out (a depth pass reads no material)
        #: Per node row, the merge class it may merge in (-1: none); ids stay while the list lives.
        self.merge_class = np.full(count, -1, dtype=np.int64)
        self._merge_ids: dict[tuple, int] = {}
        self.merges = Merges(np.fromiter((n.static for n in nodes), dtype=bool, count=count), merge_budget)
        #: Count up whenever the groups are made again, and whenever a material's
        #: values change (the renderer's tables and parameter blocks follow them).
        self.grouping = 0
        self.values_version = 0
        self.refresh(scene)

    def _start_caches(self) -> None:
        """What the list keeps of each primitive and material, filled in by the first refresh."""
        self._primitive_versions = [None] * len(self.primitives)
        self._geometry_keys: list[tuple | None] = [None] * len(self.primitives)
        self._layout_keys: list[tuple | None] = [None] * len(self.primitives)  # merging.layout_signature
        self._material_versions = [None] * len(self.materials)
        self._surfaces: list[Surface | None] = [None] * len(self.materials)
        self._class_keys: list[tuple | None] = [None] * len(self.materials)
        self._features: list[tuple | None] = [None] * len(self.materials)  # each material's (Surface.features)

    @property
    def count(self) -> int:
        """Rows: the scene's drawables, then the chunks merging some of them."""
        return self.node_rows + len(self.merges.chunks)

    def material_index(self, material) -> int:
        """The row of the materials list ``material`` is (-1: none of the list's)."""
        return self._material_index.get(id(material), -1)

    def alive(self, scene, layers: int) -> np.ndarray:
        """Which rows a view drawing ``layers`` may draw: drawables of visible nodes in those layers that
        are not merged into a chunk, and the chunks in those layers."""
        node_index = self.node_index
        apart = scene.visible[node_index] & ((scene.layers[node_index] & layers) != 0) & (self.merges.chunk_of < 0)
        chunks = np.fromiter(((c.layers & layers) != 0 for c in self.merges.chunks), dtype=bool,
                             count=len(self.merges.chunks))
        return np.concatenate([apart, chunks])

    # -- keeping up with the scene -----------------------------------------------------------
    def refresh(self, scene) -> None:
        """Bring every row up to date with the scene (call after ``scene.update()``);
        when a primitive was given another material, set ``stale`` instead."""
        regroup, reshaped = False, np.zeros(0, dtype=np.int64)
        if self._change_stamp != last_change():
            changed = changed_since(self._change_stamp) if self._change_stamp >= 0 else None
            self._change_stamp = last_change()
            if changed is None:
                primitives, materials = range(len(self.primitives)), range(len(self.materials))
            else:  # only the primitives and materials that changed
                primitives = [i for i in (self._primitive_index.get(id(obj)) for obj in changed) if i is not None]
                materials = [i for i in (self._material_index.get(id(obj)) for obj in changed) if i is not None]
            regroup, reshaped = self._refresh_primitives(primitives)
            regroup |= self._refresh_materials(materials)
            if self.stale:
                return
        moved = np.flatnonzero(scene.world_versions[self.node_index] > self._world_stamp)
        self._world_stamp = scene.transform_version
        if len(moved):
            flipped, moved = self._refresh_transforms(scene.world[self.node_index[moved]], moved)
            regroup |= flipped
        if len(reshaped):  # new object boxes of rows that did not move
            models = self.base[reshaped, :16].reshape(-1, 4, 4).transpose(0, 2, 1)
            self.world_lows[reshaped], self.world_highs[reshaped] = transform_boxes(
                models, self.lows[reshaped], self.highs[reshaped])
        regrouped = self._group() if regroup or not self.groups else False
        if len(self.deformed_rows):
            self._refresh_deformed_bounds()
        changed = np.flatnonzero(scene.instance_versions[self.node_index] > self._instance_stamp)
        revalued = self._refresh_instance_values(changed)
        self._instance_stamp = scene.instance_version
        if self.merges.step(self, scene, np.concatenate([moved, reshaped, revalued]), regrouped):
            self._lay_out_chunks()
            self._group()

    def _refresh_deformed_bounds(self) -> None:
        """World boxes that hold each deformed row's current shape (see :func:`posed_box`)."""
        for row in self.deformed_rows.tolist():
            node, primitive = self.nodes[row], self.primitives[self.primitive_of[row]]
            versions = (primitive.version, primitive.data_version)
            cached = self._deform_extents.get(id(primitive))
            if cached is None or cached[0] != versions:
                cached = self._deform_extents[id(primitive)] = (versions, deform_extents(primitive))
            self.world_lows[row], self.world_highs[row] = posed_box(node, primitive, cached[1])

    def _refresh_primitives(self, indices) -> tuple[bool, np.ndarray]:
        """New object boxes for primitives with new data: whether a primitive's layout or geometry (the
        arrays it holds) changed, and the node rows whose object boxes are new (a chunk's box is its
        primitive's, in world space)."""
        regroup, reshaped = False, []
        for index in indices:
            primitive = self.primitives[index]
            versions = (primitive.version, primitive.data_version)
            seen = self._primitive_versions[index]
            if seen == versions:
                continue
            self._primitive_versions[index] = versions
            rows = np.flatnonzero(self.primitive_of == index)
            material = primitive.material if primitive.material is not None else self._default_material
            if material is not self.materials[self.material_of[rows[0]]]:
                self.stale = True
                return True, np.zeros(0, dtype=np.int64)
            key = geometry_key(primitive)
            regroup |= (seen is not None and seen[0] != versions[0]) or key != self._geometry_keys[index]
            self._geometry_keys[index] = key
            self.lows[rows], self.highs[rows] = primitive.bounds
            if index >= self._node_primitives:
                self.world_lows[rows], self.world_highs[rows] = primitive.bounds
                continue
            self._layout_keys[index] = layout_signature(primitive)
            reshaped.append(rows)
        return regroup, np.concatenate(reshaped) if reshaped else np.zeros(0, dtype=np.int64)

    def _refresh_materials(self, indices) -> bool:
        """Check changed materials against their surfaces; True when a batch class changed."""
        regroup = False
        for index in indices:
            material = self.materials[index]
            versions = (material.version, material.data_version)
            if self._material_versions[index] == versions:
                continue
            surface = get_surface(material.surface)
            seen = self._material_versions[index]
            if seen is None or seen[0] != versions[0] or self._surfaces[index] is not surface:
                surface.check_material(material)  # (values set since were checked as they were set)
            self._material_versions[index] = versions
            key = batch_key(material, surface)
            regroup |= self._class_keys[index] != key
            self._surfaces[index] = surface
            self._class_keys[index] = key
            self._features[index] = surface.features(material.params)
            self._materials_changed.append(index)
            self.values_version += 1
        return regroup

    def _refresh_transforms(self, models: np.ndarray, rows: np.ndarray) -> tuple[bool, np.ndarray]:
        """Instance matrices and world boxes of moved rows: whether a winding flipped, and the rows
        whose matrices are others (a node posed where it was has not moved)."""
        normals, mirrored = normal_matrices(models)
        self.rows_version += 1
        base = self.base
        rows_before = base[rows]
        padded = np.zeros((len(rows), 3, 4), dtype=np.float32)
        padded[:, :, :3] = normals.transpose(0, 2, 1)  # std140 mat3: three vec4 columns
        base[rows] = np.concatenate([models.transpose(0, 2, 1).reshape(len(rows), 16), padded.reshape(len(rows), 12)],
                                    axis=1)
        self.world_lows[rows], self.world_highs[rows] = transform_boxes(models, self.lows[rows], self.highs[rows])
        flipped = bool(np.any(self.mirrored[rows] != mirrored))
        self.mirrored[rows] = mirrored
        return flipped, rows[np.any(base[rows] != rows_before, axis=1)]

    def _per_draw(self, flags: list) -> np.ndarray:
        """A flag of each group, for each draw of it."""
        return np.array(flags, dtype=bool)[self.group_of] if flags else np.zeros(0, dtype=bool)

    def _group(self) -> bool:
        """Make the groups from the batch classes, primitives, deformers and windings; where they come
        out as before but for the classes' shared values (an animated parameter every member shares),
        keep them and the grouping: the pass tables and group states stay, the values go to the
        parameter blocks (``values_version``). Whether the groups were made again."""
        class_of = _first_index_of(self._class_keys)
        geometry_of = _first_index_of(self._geometry_keys)
        keys = np.stack([geometry_of[self.primitive_of], class_of[self.material_of], self.deformer_of,
                         self.mirrored.astype(np.int64)], axis=1) if self.count else np.zeros((0, 4), np.int64)
        signature = (keys.tobytes(), tuple(key[:-1] for key in self._class_keys), tuple(self._features))
        if signature == self._group_signature:  # only shared values changed: the groups select as before
            return False
        self._group_signature = signature
        unique, self.group_of = np.unique(keys, axis=0, return_inverse=True)
        self.group_of = self.group_of.reshape(-1)
        rows = unique.tolist()
        groups = []
        for index, (primitive, material, deformer, mirrored) in enumerate(rows):
            surface = self._surfaces[material]
            groups.append(DrawGroup(index, self.primitives[primitive], self.materials[material], surface,
                                    surface_layout(surface), self._deformers.get(deformer), bool(mirrored),
                                    self._chunk_of_primitive(primitive)))
        self.groups = groups
        self.casts = self.node_casts & self._per_draw([g.casts_shadows for g in groups])
        self.order_independent = self._per_draw([g.order_independent for g in groups])
        self.transmitting = self._per_draw([g.transmitting for g in groups])
        self.blended = self._per_draw([g.pass_index == PASS_BLEND for g in groups])
        self.opaque = self._per_draw([g.pass_index == PASS_OPAQUE for g in groups])
        self.grouping += 1
        width = 4 * max((g.layout.slot_count for g in groups), default=0)
        if width != self.instance_width:
            self.instance_width = width
            self.instance_values = np.zeros((self.count, width), dtype=np.float32)
            self._material_rows = np.zeros((len(self.materials), width), dtype=np.float32)
            self._materials_changed = list(range(len(self.materials)))
            self._instance_stamp = -1
        self._overridden = np.fromiter((bool(n.instance_params) for n in self.nodes), dtype=bool,
                                       count=self.node_rows)
        self._classify_merges(groups)
        names: dict[int, set] = {}
        for row, node in enumerate(self.nodes):
            names.setdefault(id(node), set()).update(p.name for p in self._surfaces[self.material_of[row]].instance_params)
        self._instance_names = names
        return True

    def _classify_merges(self, groups: list[DrawGroup]) -> None:
        """Each node row's merge class: its material's batch class, its primitive's vertex layout and its
        node's casting, where its group may merge (render/merging.py); -1 where it may not."""
        n = self.node_rows
        rows = np.flatnonzero(np.array([mergeable_group(g) for g in groups], dtype=bool)[self.group_of[:n]]) \
            if n else np.zeros(0, dtype=np.int64)
        self.merge_class = np.full(n, -1, dtype=np.int64)
        if not len(rows):
            return
        keys = np.stack([self.material_of[rows], self.primitive_of[rows], self.node_casts[rows]], axis=1)
        unique, which = np.unique(keys, axis=0, return_inverse=True)
        ids = []
        for material, primitive, casts in unique.tolist():
            layout = self._layout_keys[primitive]
            ids.append(-1 if layout is None else
                       self._merge_ids.setdefault((self._class_keys[material], layout, casts), len(self._merge_ids)))
        self.merge_class[rows] = np.array(ids, dtype=np.int64)[which.reshape(-1)]

    def _chunk_of_primitive(self, index: int):
        """The static chunk whose primitive is row ``index`` of the primitives list, or None."""
        return self.merges.chunks[index - self._node_primitives] if index >= self._node_primitives else None

    def _lay_out_chunks(self) -> None:
        """Lay the chunks' rows out after the node rows (made again whenever the chunks change): each
        its primitive in world space (identity instance rows, its box as its world box) with its material."""
        n, chunks = self.node_rows, self.merges.chunks
        count = len(chunks)
        own = self._node_primitives
        self.primitives = self.primitives[:own] + [c.primitive for c in chunks]
        self._primitive_index = {id(p): i for i, p in enumerate(self.primitives)}
        self._primitive_versions = self._primitive_versions[:own] + [(c.primitive.version, c.primitive.data_version)
                                                                      for c in chunks]
        self._geometry_keys = self._geometry_keys[:own] + [geometry_key(c.primitive) for c in chunks]
        self._layout_keys = self._layout_keys[:own] + [None] * count

        def rows(array: np.ndarray, tail) -> np.ndarray:
            return np.concatenate([array[:n], np.asarray(tail, dtype=array.dtype).reshape((count,) + array.shape[1:])])
        lows, highs = [c.primitive.bounds[0] for c in chunks], [c.primitive.bounds[1] for c in chunks]
        self.primitive_of = rows(self.primitive_of, own + np.arange(count))
        self.material_of = rows(self.material_of, [self._material_index[id(c.primitive.material)] for c in chunks])
        self.deformer_of = rows(self.deformer_of, np.zeros(count))
        self.tessellated = rows(self.tessellated, np.zeros(count))
        self.node_casts = rows(self.node_casts, [c.casts for c in chunks])
        self.lows, self.highs = rows(self.lows, lows), rows(self.highs, highs)
        self.world_lows, self.world_highs = rows(self.world_lows, lows), rows(self.world_highs, highs)
        self.mirrored = rows(self.mirrored, np.zeros(count))
        self.base = rows(self.base, np.tile(IDENTITY_BASE, (count, 1)))
        self.instance_values = rows(self.instance_values, np.zeros((count, self.instance_width)))
        self.rows_version += 1

    def _refresh_instance_values(self, rows: np.ndarray) -> np.ndarray:
        """The per-instance parameters of rows whose node or material changed: the node's value, else
        the material's, else the declared default. Returns the rows whose values are others."""
        if not self.instance_width:
            self._materials_changed = []
            return np.zeros(0, dtype=np.int64)
        if len(rows) < self.node_rows:  # (all of them: _group counted them) a node may have its first values
            self._overridden[rows] = np.fromiter((bool(self.nodes[r].instance_params) for r in rows.tolist()),
                                                 dtype=bool, count=len(rows))
        if self._materials_changed:
            for index in self._materials_changed:
                surface, material = self._surfaces[index], self.materials[index]
                layout = surface_layout(surface)
                row = layout.pack_instance({p.name: surface.value(material.params, p.name)
                                            for p in surface.instance_params})
                self._material_rows[index] = 0.0
                self._material_rows[index, :len(row)] = row
            self._materials_changed = []
            rows = np.arange(self.node_rows)
        if self._instance_stamp < 0:
            rows = np.arange(self.node_rows)
        if not len(rows):
            return rows
        self.rows_version += 1
        before = self.instance_values[rows]
        self.instance_values[rows] = self._material_rows[self.material_of[rows]]
        for row in rows[self._overridden[rows]].tolist():
            self._override(row)
        return rows[np.any(self.instance_values[rows] != before, axis=1)]

    def _override(self, row: int) -> None:
        """Pack a row whose node sets per-instance values of its own."""
        node = self.nodes[row]
        unknown = sorted(set(node.instance_params) - self._instance_names[id(node)])
        if unknown:
            raise ConfigError(f"{unknown} are not per-instance parameters of the node's surfaces",
                              where=f"node {node.name!r} instance_params",
                              hint="per-instance: " + (", ".join(sorted(self._instance_names[id(node)])) or "none"))
        surface, material = self._surfaces[self.material_of[row]], self.materials[self.material_of[row]]
        layout = surface_layout(surface)
        values = {}
        for param in surface.instance_params:
            value = node.instance_params.get(param.name)
            values[param.name] = (param.check(value, f"node {node.name!r} instance_params") if value is not None
                                  else surface.value(material.params, param.name))
        self.instance_values[row, :4 * layout.slot_count] = layout.pack_instance(values)
