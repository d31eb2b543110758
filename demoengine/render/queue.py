"""The render queue: every drawable of a scene as arrays, the sort that
orders a frame's visible draws, and the runs of identical (primitive,
material) draws that become instanced batches. Plain NumPy."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Passes in drawing order: opaque, alpha-tested, then blended.
PASS_OPAQUE, PASS_MASK, PASS_BLEND = 0, 1, 2
_PASS_OF_ALPHA_MODE = {"opaque": PASS_OPAQUE, "mask": PASS_MASK, "blend": PASS_BLEND}


def pass_of(material) -> int:
    """The pass a material draws in."""
    return _PASS_OF_ALPHA_MODE[material.alpha_mode] if material is not None else PASS_OPAQUE


@dataclass
class DrawGroup:
    """What one batch draws: a primitive with a material. The renderer fills
    in the program and pipeline state when it resolves the effect."""

    primitive: object
    material: object
    pass_index: int
    material_id: int
    primitive_id: int
    effect: object = None
    program: object = None
    program_id: int = -1
    scene_draw: object = None
    shadow_draw: object = None
    triangles: int = 0
    state: object = None
    textures: list = field(default_factory=list)
    resolved_version: tuple = ()


@dataclass
class DrawList:
    """Every (node, primitive) of a scene: ``node_index`` and ``group_index``
    per drawable, object-space boxes, and whether it casts shadows."""

    node_index: np.ndarray
    group_index: np.ndarray
    lows: np.ndarray
    highs: np.ndarray
    casts_shadows: np.ndarray
    groups: list[DrawGroup]
    keys: tuple | None = None  # per-group sort keys, filled by the renderer
    world_boxes: tuple | None = None  # (transform version, lows, highs), cached by the renderer
    resolved_at: int = -1  # the change count when the renderer last resolved the groups

    @property
    def count(self) -> int:
        """Drawables in the scene."""
        return len(self.node_index)


def build_draw_list(scene, default_material) -> DrawList:
    """Collect the scene's drawables; one group per distinct (primitive, material)."""
    nodes, group_of, lows, highs, casts = [], [], [], [], []
    groups: dict[tuple[int, int], int] = {}
    group_list: list[DrawGroup] = []
    material_ids: dict[int, int] = {}
    primitive_ids: dict[int, int] = {}
    for node in scene.nodes:
        if node.mesh is None:
            continue
        for primitive in node.mesh.primitives:
            material = primitive.material if primitive.material is not None else default_material
            key = (id(primitive), id(material))
            index = groups.get(key)
            if index is None:
                index = groups[key] = len(group_list)
                group_list.append(DrawGroup(
                    primitive, material, pass_of(material),
                    material_ids.setdefault(id(material), len(material_ids)),
                    primitive_ids.setdefault(id(primitive), len(primitive_ids))))
            lo, hi = primitive.bounds
            nodes.append(node._index)
            group_of.append(index)
            lows.append(lo)
            highs.append(hi)
            casts.append(bool(node.cast_shadows))
    return DrawList(np.asarray(nodes, dtype=np.int64), np.asarray(group_of, dtype=np.int64),
                    np.asarray(lows, dtype=np.float64).reshape(-1, 3),
                    np.asarray(highs, dtype=np.float64).reshape(-1, 3),
                    np.asarray(casts, dtype=bool), group_list)


def sort_draws(pass_index: np.ndarray, program_id: np.ndarray, material_id: np.ndarray,
               primitive_id: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The drawing order of draws given by per-draw keys: opaque and masked
    draws by pass, program, material, primitive, then front to back; blended
    draws after them, back to front. Ties keep their input order."""
    blended = pass_index == PASS_BLEND
    solid = np.flatnonzero(~blended)
    solid = solid[np.lexsort((depth[solid], primitive_id[solid], material_id[solid], program_id[solid],
                              pass_index[solid]))]
    transparent = np.flatnonzero(blended)
    transparent = transparent[np.argsort(-depth[transparent], kind="stable")]
    return np.concatenate([solid, transparent])


@dataclass
class BatchPlan:
    """Instanced batches over a sorted list of draws, as parallel arrays:
    batch ``i`` draws ``count[i]`` instances of group ``group[i]``, the sorted
    draws ``first[i]`` onwards, whose matrices sit from ``slot[i]`` in the
    instance buffer; ``draw_slots`` gives every draw's slot."""

    group: np.ndarray
    first: np.ndarray
    count: np.ndarray
    slot: np.ndarray
    draw_slots: np.ndarray
    end_slot: int


def plan_batches(groups: np.ndarray, capacity: int, align: int, first_slot: int = 0) -> BatchPlan:
    """Cut a sorted list of draws (their group ids) into runs of one group, no
    run longer than ``capacity`` instances, each starting at a slot that is a
    multiple of ``align``, from ``first_slot`` on."""
    n = len(groups)
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return BatchPlan(empty, empty, empty, empty, empty, first_slot)
    starts = np.flatnonzero(np.r_[True, groups[1:] != groups[:-1]])
    lengths = np.diff(np.r_[starts, n])
    chunks = -(-lengths // capacity)
    chunk_index = np.arange(chunks.sum()) - np.repeat(np.cumsum(chunks) - chunks, chunks)
    first = np.repeat(starts, chunks) + capacity * chunk_index
    count = np.minimum(capacity, np.repeat(starts + lengths, chunks) - first)
    first_slot = -(-first_slot // align) * align
    padded = -(-count // align) * align
    slot = first_slot + np.cumsum(padded) - padded
    draw_slots = np.repeat(slot - first, count) + np.arange(n)
    return BatchPlan(groups[first], first, count, slot, draw_slots, int(slot[-1] + padded[-1]))
