"""Static batching (Unity's static batching, Panda3D's flattenStrong):
drawables that do not move are merged, per merge class (one material batch
class, one vertex layout, casting or not), into chunks: one primitive each
whose vertices are pre-transformed into world space and carry their node's
per-instance parameters as attributes (``_INSTANCE_k``, which
render/mesh.vert.glsl reads in place of the Instances block). A chunk is one
draw of one instance with an identity model, culled as a whole by its box,
its triangles kept sorted along :data:`SORT_DIRECTIONS` so that a frame
draws them front to back; where the renderer culls members (a software
rasterizer), the camera's passes draw only the members in view, by one
indirect multi-draw of :meth:`Chunk.commands`.

A drawable joins a chunk when its node is declared ``static`` (from the
first frame) or has stayed still for :data:`SETTLE_FRAMES` frames, and
leaves it when its node moves, is hidden, changes layers, gets other
per-instance values or its primitive other data: its vertices in the chunk
collapse to a point (degenerate triangles draw nothing) and it is drawn
apart. A chunk left by more than half its members is dissolved and its
members merged again. Merged vertices are bounded by a budget: beyond it,
drawables are instanced as before.

The DrawList (render/draws.py) keeps the chunks as rows after its node rows;
this module decides who merges and builds the chunks' geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene import Primitive
from .culling import centred_in_frustum

#: Frames a drawable must stay unchanged before it merges (a node marked ``static`` merges at once).
SETTLE_FRAMES = 8
#: Vertices a chunk holds at most: chunks stay small enough to be culled apart.
CHUNK_VERTICES = 16384
#: Merged vertices one scene's draw list keeps at most (about 50-80 bytes each, on the GPU and in memory).
VERTEX_BUDGET = 500_000
#: Per-instance parameter vec4s a merged vertex carries at most (each is a vertex attribute).
MAX_INSTANCE_SLOTS = 4
#: Modes that merge: triangles (strips and fans unrolled).
MERGED_MODES = ("triangles", "triangle_strip", "triangle_fan")
#: The directions a chunk's triangles are kept sorted along, one index section each (the six axes and
#: eight diagonals: any view lies within 35 degrees of one): a frame draws the section nearest its
#: camera's forward, its drawables front to back, so that the depth test spares what they hide.
SORT_DIRECTIONS = np.concatenate([np.eye(3), -np.eye(3), np.array(np.meshgrid((-1, 1), (-1, 1), (-1, 1)))
                                  .reshape(3, -1).T / np.sqrt(3)])
#: How each attribute a merged vertex may carry is brought into world space.
MOVED_AS = {"POSITION": "point", "NORMAL": "normal", "_BENT_NORMAL": "normal", "TANGENT": "tangent",
            "_CURVATURE": "curvature", "TEXCOORD_0": "copied", "TEXCOORD_1": "copied", "COLOR_0": "copied",
            "_OCCLUSION": "copied"}


def visible_members(planes: np.ndarray, draw_list, visible: np.ndarray) -> dict:
    """For each chunk of the draw list in ``visible``, by the chunk's id: the positions (in its ``rows``) of
    its members still in it whose boxes are inside the frustum ``planes``. One vectorized test over every
    member's box (kept with the chunks: merged members do not move): a chunk's draw then skips its
    members out of view."""
    merges, n = draw_list.merges, draw_list.node_rows
    chunks = merges.chunks
    shown = visible[n:n + len(chunks)]
    if not shown.any():
        return {}
    centres, extents, ends = merges.member_boxes()
    inside = centred_in_frustum(planes, centres, extents)
    found = {}
    for k in np.flatnonzero(shown).tolist():
        chunk = chunks[k]
        found[id(chunk)] = np.flatnonzero(inside[ends[k] - len(chunk.rows):ends[k]] & chunk.live)
    return found


def instance_attribute(slot: int) -> str:
    """The merged vertex attribute carrying per-instance parameter vec4 ``slot``."""
    return f"_INSTANCE_{slot}"


def layout_signature(primitive) -> tuple | None:
    """What primitives must share to merge into one chunk (attribute names and widths, as floats), or
    None where a primitive cannot merge: not triangles, morphed, or with an attribute a merged vertex
    cannot carry (a strand's ribbon, skinning influences)."""
    if primitive.mode not in MERGED_MODES or primitive.targets or not all(name in MOVED_AS
                                                                          for name in primitive.attributes):
        return None
    return tuple(sorted((name, array.shape[1] if array.ndim > 1 else 1)
                        for name, array in primitive.attributes.items()))


def mergeable_group(group) -> bool:
    """Whether a draw group's drawables may merge: rigid, not tessellated, opaque or masked (blended draws
    are sorted one by one), not transmitting (its thickness reads the node's scale), with at most
    :data:`MAX_INSTANCE_SLOTS` per-instance vec4s."""
    return (group.deformer is None and not group.tessellated and group.material.alpha_mode != "blend"
            and not group.transmitting and group.layout.slot_count <= MAX_INSTANCE_SLOTS)


def spatial_order(centres: np.ndarray) -> np.ndarray:
    """An order of points along a Morton (Z-order) curve of their bounding box, so that runs of it are
    compact in space (chunks that cull well)."""
    low, high = centres.min(axis=0), centres.max(axis=0)
    cells = ((centres - low) / np.where(high > low, high - low, 1.0) * 1023).astype(np.uint64)
    code = np.zeros(len(centres), dtype=np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((cells[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return np.argsort(code, kind="stable")


@dataclass(eq=False)
class Chunk:
    """One merged draw: its primitive (whose indices are one section per SORT_DIRECTIONS entry), the
    draw-list rows merged into it (``rows``, with each one's first vertex and vertex count in the
    primitive), which are still in it (``live``), its merge class, layers and whether it casts shadows
    (its world box is its primitive's bounds: the vertices are in world space)."""

    primitive: Primitive
    rows: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    live: np.ndarray
    merge_class: int
    layers: int
    casts: bool
    firsts: np.ndarray  # (sections, members): where each member's indices start in each section
    index_counts: np.ndarray
    centres: np.ndarray  # each member's world box, centre and half extents, as merged
    extents: np.ndarray

    def commands(self, section: int, members: np.ndarray) -> np.ndarray:
        """Indirect draw commands (count, instances, first index, base vertex, base instance) that draw
        the ``members`` (positions in ``rows``) of one section, in the section's order, runs of members
        side by side in it joined into one command."""
        firsts = self.firsts[section, members]
        order = np.argsort(firsts)
        firsts, counts = firsts[order], self.index_counts[members][order]
        if not len(firsts):
            return np.zeros((0, 5), dtype=np.uint32)
        joined = np.flatnonzero(np.r_[True, firsts[1:] != firsts[:-1] + counts[:-1]])
        commands = np.zeros((len(joined), 5), dtype=np.uint32)
        commands[:, 0] = np.add.reduceat(counts, joined)
        commands[:, 1] = 1
        commands[:, 2] = firsts[joined]
        return commands

    @property
    def hollow(self) -> bool:
        """Whether more than half its members left (it is dissolved and its members merged again)."""
        return 2 * int(self.live.sum()) < len(self.rows)

    def leave(self, members: np.ndarray) -> None:
        """Take the members at positions ``members`` (of ``rows``) out: their vertices collapse to their
        first, so their triangles draw nothing, and the positions are uploaded again."""
        positions = self.primitive.attributes["POSITION"]
        for start, count in zip(self.starts[members].tolist(), self.counts[members].tolist()):
            positions[start:start + count] = positions[start]
        self.live[members] = False
        self.primitive.set_attribute("POSITION", positions)


def sort_section(view_matrix: np.ndarray) -> int:
    """The index section (of SORT_DIRECTIONS) a view draws chunks with: the direction nearest its forward."""
    forward = -np.asarray(view_matrix, dtype=np.float64)[2, :3]
    return int(np.argmax(SORT_DIRECTIONS @ forward))


def sorted_sections(index_counts: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangle indices of merged drawables (each one's ``index_counts`` indices in a row, in order), once
    per SORT_DIRECTIONS entry, the drawables ordered along it by their ``centres``: the sections laid end
    to end; and where each drawable's indices start in each section, counted from the first section's
    start (S, drawables)."""
    starts = np.cumsum(index_counts) - index_counts
    total = int(index_counts.sum())
    sections, placed = [], np.zeros((len(SORT_DIRECTIONS), len(index_counts)), dtype=np.int64)
    for k, direction in enumerate(SORT_DIRECTIONS):
        order = np.argsort(centres @ direction, kind="stable")
        lengths = index_counts[order]
        firsts = np.cumsum(lengths) - lengths
        placed[k, order] = k * total + firsts
        sections.append(np.repeat(starts[order] - firsts, lengths) + np.arange(total))
    return np.concatenate(sections), placed


def merged_geometry(parts: list) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray]:
    """The attributes and triangle indices of drawables merged in world space, and each one's vertex
    and index counts. ``parts``: per primitive, (primitive, models (m, 4, 4), normal matrices (m, 3, 3), mirrored
    (m,), per-instance values (m, 4k)) of its m drawables; mirrored ones are wound the other way, so
    every merged triangle faces as its drawable's did."""
    columns: dict[str, list] = {}
    triangles, counts, index_counts, offset = [], [], [], 0
    for primitive, models, normals, mirrored, values in parts:
        m, vertices = len(models), primitive.vertex_count
        linear = models[:, :3, :3]
        for name, kind in ((n, MOVED_AS[n]) for n in primitive.attributes):
            data = primitive.values(name).astype(np.float64)
            if kind == "point":
                moved = np.einsum("mij,vj->mvi", linear, data) + models[:, None, :3, 3]
            elif kind == "normal":
                moved = np.einsum("mij,vj->mvi", normals, data)
            elif kind == "tangent":
                moved = np.concatenate([np.einsum("mij,vj->mvi", linear, data[:, :3]),
                                        np.broadcast_to(data[None, :, 3:], (m, vertices, 1))], axis=2)
            elif kind == "curvature":  # per length: the node's scale (cube root of volume) divides it
                scale = np.cbrt(np.abs(np.linalg.det(linear)))
                moved = data.reshape(1, vertices, -1) / np.where(scale > 0, scale, 1.0)[:, None, None]
            else:
                moved = np.broadcast_to(data.reshape(1, vertices, -1), (m, vertices, data.size // vertices))
            columns.setdefault(name, []).append(moved.reshape(m * vertices, -1))
        for slot in range(values.shape[1] // 4):
            columns.setdefault(instance_attribute(slot), []).append(np.repeat(values[:, 4 * slot:4 * slot + 4],
                                                                              vertices, axis=0))
        elements = primitive.elements()
        wound = np.where(mirrored[:, None, None], elements[None, :, ::-1], elements[None])
        triangles.append((wound + (offset + vertices * np.arange(m))[:, None, None]).reshape(-1))
        counts.append(np.full(m, vertices, dtype=np.int64))
        index_counts.append(np.full(m, elements.size, dtype=np.int64))
        offset += m * vertices
    attributes = {name: np.concatenate(pieces).astype(np.float32) for name, pieces in columns.items()}
    return (attributes, np.concatenate(triangles).astype(np.uint32), np.concatenate(counts),
            np.concatenate(index_counts))


def chunk_runs(vertex_counts: np.ndarray, limit: int = CHUNK_VERTICES) -> list[np.ndarray]:
    """Cut drawables (in order, each ``vertex_counts`` vertices) into consecutive runs of at most
    ``limit`` vertices (a drawable larger than the limit alone); positions into the input."""
    runs, start, total = [], 0, 0
    for index, count in enumerate(vertex_counts.tolist()):
        if total and total + count > limit:
            runs.append(np.arange(start, index))
            start, total = index, 0
        total += count
    if start < len(vertex_counts):
        runs.append(np.arange(start, len(vertex_counts)))
    return runs


class Merges:
    """Who of one draw list's node rows is merged, into which chunk, and since when each has stayed
    still: :meth:`step` runs once a refresh, after the rows are up to date."""

    def __init__(self, static: np.ndarray, budget: int = VERTEX_BUDGET):
        self.budget = int(budget)
        self.chunks: list[Chunk] = []
        count = len(static)
        #: Per node row, the chunk it is drawn in (-1: drawn apart) and its place among the chunk's rows.
        self.chunk_of = np.full(count, -1, dtype=np.int64)
        self._member_at = np.zeros(count, dtype=np.int64)
        self._frame = 0
        self._still_since = np.where(static, -SETTLE_FRAMES, 1)  # placed by the list's first refresh
        self._visibility = -1
        self._tried: bytes | None = None  # the candidates last tried (nothing new: no new try)
        self._boxes = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64))

    @property
    def merged(self) -> int:
        """Node rows drawn in chunks."""
        return int((self.chunk_of >= 0).sum())

    def step(self, draw_list, scene, changed: np.ndarray, regrouped: bool) -> bool:
        """Let rows that ``changed`` (moved, revalued, new data) leave their chunks, and the hidden, those
        that changed layers or (after a regrouping) their merge class; dissolve hollow chunks; merge the
        rows that have settled. True when the chunks are others (the draw list lays its rows out again)."""
        self._frame += 1
        left = 0
        if self._frame > 1:  # the list's first refresh places every row: no row moved
            self._still_since[changed] = self._frame
            left += self._leave(changed)
        merged = np.flatnonzero(self.chunk_of >= 0)
        if len(merged) and scene.visibility_version != self._visibility:
            nodes = draw_list.node_index[merged]
            layers = np.array([c.layers for c in self.chunks], dtype=np.int64)[self.chunk_of[merged]]
            left += self._leave(merged[~scene.visible[nodes] | (scene.layers[nodes] != layers)])
        self._visibility = scene.visibility_version
        if regrouped and len(merged):
            classes = np.array([c.merge_class for c in self.chunks], dtype=np.int64)
            left += self._leave(merged[draw_list.merge_class[merged] != classes[self.chunk_of[merged]]])
        relaid = (left > 0 or regrouped) and self._dissolve(draw_list)
        settled = (self._frame - self._still_since >= SETTLE_FRAMES) & (self.chunk_of < 0) & \
            (draw_list.merge_class >= 0) & scene.visible[draw_list.node_index]
        tried = np.packbits(settled).tobytes()
        if relaid or tried != self._tried:  # new candidates (or freed ones): try merging them
            self._tried = tried
            relaid |= self._form(draw_list, np.flatnonzero(settled), scene.layers[draw_list.node_index])
        return relaid

    def _leave(self, rows: np.ndarray) -> int:
        """Take the merged ones of ``rows`` out of their chunks; how many there were."""
        if not len(rows) or not self.chunks:
            return 0
        rows = rows[self.chunk_of[rows] >= 0]
        for chunk in np.unique(self.chunk_of[rows]).tolist():
            leaving = rows[self.chunk_of[rows] == chunk]
            self.chunks[chunk].leave(self._member_at[leaving])
        self.chunk_of[rows] = -1
        return len(rows)

    def _dissolve(self, draw_list) -> bool:
        """Drop chunks left by more than half their members, or whose material none of them draws with
        any more; their members are drawn apart (and merge again, settled)."""
        kept = []
        for chunk in self.chunks:
            live = chunk.rows[chunk.live]
            material = draw_list.material_index(chunk.primitive.material)
            if chunk.hollow or len(live) < 2 or not np.any(draw_list.material_of[live] == material):
                self.chunk_of[live] = -1
            else:
                kept.append(chunk)
        if len(kept) == len(self.chunks):
            return False
        self._renumber(kept)
        return True

    def member_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every chunk's members' boxes, chunk after chunk: centres and half extents (world space, as
        merged), and where each chunk's members end."""
        return self._boxes

    def _renumber(self, chunks: list[Chunk]) -> None:
        self.chunks = chunks
        self._boxes = (np.concatenate([c.centres for c in chunks]) if chunks else np.zeros((0, 3)),
                       np.concatenate([c.extents for c in chunks]) if chunks else np.zeros((0, 3)),
                       np.cumsum([len(c.rows) for c in chunks], dtype=np.int64))
        for index, chunk in enumerate(chunks):
            live = chunk.rows[chunk.live]
            self.chunk_of[live] = index
            self._member_at[live] = np.flatnonzero(chunk.live)

    def _form(self, draw_list, rows: np.ndarray, layers: np.ndarray) -> bool:
        """Merge settled rows: per merge class and layers, in Morton order of their boxes' centres, cut
        into chunks of at most CHUNK_VERTICES, while the budget lasts; classes of one row stay apart."""
        if len(rows) < 2:
            return False
        used = sum(chunk.primitive.vertex_count for chunk in self.chunks)
        sizes = np.array([p.vertex_count for p in draw_list.primitives], dtype=np.int64)
        vertices = sizes[draw_list.primitive_of[rows]]
        keys = np.stack([draw_list.merge_class[rows], layers[rows]], axis=1)
        classes, class_of = np.unique(keys, axis=0, return_inverse=True)
        made = []
        for index, (merge_class, layer) in enumerate(classes.tolist()):
            members = rows[class_of.reshape(-1) == index]
            if len(members) < 2:
                continue
            centres = (draw_list.world_lows[members] + draw_list.world_highs[members]) * 0.5
            members = members[spatial_order(centres)]
            counts = vertices[np.searchsorted(rows, members)]
            for run in chunk_runs(counts, CHUNK_VERTICES):
                run = run[np.cumsum(counts[run]) <= self.budget - used]  # as much as the budget holds
                if len(run) < 2:
                    continue
                used += int(counts[run].sum())
                made.append(_chunk(draw_list, members[run], merge_class, layer))
        if not made:
            return False
        self._renumber(self.chunks + made)
        return True


def _chunk(draw_list, rows: np.ndarray, merge_class: int, layers: int) -> Chunk:
    """A chunk of node rows of one merge class: their geometry merged in world space, drawn with the first
    row's material (which every row's batch class shares)."""
    by_primitive = draw_list.primitive_of[rows]
    parts, ordered = [], []
    width = 4 * draw_list.groups[draw_list.group_of[rows[0]]].layout.slot_count
    for index in np.unique(by_primitive).tolist():
        members = rows[by_primitive == index]
        base = draw_list.base[members].astype(np.float64)
        models = base[:, :16].reshape(-1, 4, 4).transpose(0, 2, 1)
        normals = base[:, 16:].reshape(-1, 3, 4)[:, :, :3].transpose(0, 2, 1)
        parts.append((draw_list.primitives[index], models, normals, draw_list.mirrored[members],
                      draw_list.instance_values[members, :width].astype(np.float64)))
        ordered.append(members)
    attributes, indices, counts, index_counts = merged_geometry(parts)
    members = np.concatenate(ordered)
    centres = (draw_list.world_lows[members] + draw_list.world_highs[members]) * 0.5
    sections, firsts = sorted_sections(index_counts, centres)
    material = draw_list.materials[draw_list.material_of[rows[0]]]
    primitive = Primitive(attributes, indices[sections].astype(np.uint16 if len(counts) and counts.sum() <= 65536
                                                              else np.uint32),
                          material=material, name=f"merged class {merge_class}")
    extents = (draw_list.world_highs[members] - draw_list.world_lows[members]) * 0.5
    return Chunk(primitive, members, np.cumsum(counts) - counts, counts, np.ones(len(members), dtype=bool),
                 merge_class, int(layers), bool(draw_list.node_casts[members[0]]), firsts, index_counts,
                 centres, extents)
