"""The pass executor: one pass over a frame's draws, of a kind in
render/pass_kinds.py. It keeps what each draw group needs in each kind of
pass (three.js's WebGLProperties: the program variant and its program, the
vertex array's draw call, the pipeline state, the textures to bind), keyed
by a :class:`PassKey`; and per pass it sorts the draws (opaque by pass,
program and group, front to back; blended back to front), cuts runs of one
group into instanced batches, uploads their instance data once, and
submits them into the bound target.
"""

from __future__ import annotations

import warnings
import weakref
from dataclasses import dataclass, replace

import numpy as np

from ..gpu import Buffer, Device, PipelineState
from ..surfaces.surface import DISPLACEMENT_SLOT
from .blocks import pack_aligned
from .deformation import DeformationUploads, deform_axes
from .draws import BASE_FLOATS, DrawList
from .frame import Frame
from .merging import sort_section
from .pass_kinds import PASS_KINDS
from .queue import plan_batches, sort_draws
from .resources import GpuResources, RenderWarning
from .subdivision import SubdivisionDraws, displacement_bound, tessellated_attributes
from .tables import TABLES, LookupTables
from .uniforms import LIGHT_KIND_CODES, instance_bytes
from .variants import ATTRIBUTE_DEFINES, ProgramVariants, Variant

#: The frame's sampler uniforms a colour program may read: shadow maps, the environment's maps and, in
#: the transmission pass, the frame drawn behind (the lookup tables of render/tables.py come after them).
FRAME_TEXTURES = ("u_shadow_maps", "u_light_masks", "u_env_specular", "u_env_irradiance", "u_env_hilight",
                  "u_transmission_source")
#: The primitive modes that draw surfaces (the others draw points and lines).
TRIANGLE_MODES = ("triangles", "triangle_strip", "triangle_fan")
#: Group-state modes of subdivision surfaces: the GPU's patches, the CPU's triangles.
TESSELLATED_MODES = ("patches", "tessellated")


@dataclass(frozen=True)
class PassKey:
    """What the programs of one pass depend on beyond each group: the kind, the frame's lights (kind
    codes, shadowed first), shadow maps, masked lights and environment (for shaded kinds), whether the
    target encodes sRGB, and whether subdivision surfaces are the GPU's patches (else the CPU's
    triangles)."""

    kind: str
    lights: tuple = ()
    shadows: int = 0
    masks: int = 0
    environment: bool = False
    srgb: bool = False
    gpu_patches: bool = True

    @classmethod
    def of(cls, frame: Frame, kind: str, frame_textures: dict, srgb: bool) -> PassKey:
        """The key of a pass of ``kind`` over ``frame`` with its frame textures (by sampler uniform)."""
        gpu_patches = any(d.patches is not None for d in frame.tessellated.values()) if frame.tessellated else True
        if not PASS_KINDS[kind].shaded:
            return cls(kind, srgb=srgb, gpu_patches=gpu_patches)
        return cls(kind, tuple(LIGHT_KIND_CODES[entry[0].kind] for entry in frame.lights),
                   len(frame_textures.get("u_shadow_maps", ())), len(frame_textures.get("u_light_masks", ())),
                   "u_env_specular" in frame_textures, srgb, gpu_patches)


class GroupState:
    """What the executor keeps for one draw group in one kind of pass, beside
    the scene data: the program variant and its program, the vertex array's
    draw call, the pipeline state, the textures to bind; and the same for
    batches of one instance (``single``), whose program reads its instance
    without indexing by gl_InstanceID (a per-vertex gather on a software
    rasterizer)."""

    __slots__ = ("variant", "surface", "layout", "program", "program_id", "state", "textures", "draw", "draw_key",
                 "frame_textures", "single", "mode")

    def __init__(self, variant, surface, layout, program, program_id, state, textures, frame_textures, mode=None):
        self.variant, self.surface, self.layout = variant, surface, layout
        self.program = program
        self.program_id = program_id
        self.state = state
        self.textures = textures  # (sampler uniform, texture slot) the program reads
        self.frame_textures = frame_textures  # the sampler uniforms of the frame and the tables it reads
        self.draw = None
        self.draw_key = None
        self.single: GroupState | None = None
        # A topology to draw every vertex with, in order (None: the primitive's, indexed); for subdivision
        # surfaces, how the frame's surface is drawn (TESSELLATED_MODES).
        self.mode = mode


class PassTables:
    """The group states of one pass key over one grouping of a draw list,
    with the per-group arrays the sort and the batching read: pass, program,
    instance parameter slots, bytes per instance, instances per draw (as
    the programs were compiled for), triangles."""

    def __init__(self, states, draw_list, variants: ProgramVariants):
        self.states = states
        groups = draw_list.groups
        self.pass_index = np.array([g.pass_index for g in groups], dtype=np.int64)
        self.program_id = np.array([s.program_id for s in states], dtype=np.int64)
        # What the sort groups by after the program: the group, but static chunks (one group each) as one,
        # so that they are drawn front to back among themselves.
        self.sort_group = np.array([len(groups) if g.sections > 1 else g.index for g in groups], dtype=np.int64)
        self.slots = np.array([g.layout.slot_count for g in groups], dtype=np.int64)
        self.strides = np.array([instance_bytes(k) for k in self.slots.tolist()], dtype=np.int64)
        self.capacities = np.array([variants.capacity(k) for k in self.slots.tolist()], dtype=np.int64)
        # Tessellated groups count what the frame made of them (Frame.tessellated).
        self.triangles = np.array([0 if g.tessellated else g.primitive.triangle_count // g.sections for g in groups],
                                  dtype=np.int64)
        self._plans: dict[tuple, object] = {}

    def plan(self, groups: np.ndarray, align: int):
        """The batch plan of a pass's sorted draws (their group ids), remembered by that sequence: a
        pass whose draws sort the same way frame after frame plans them once (a few of them kept)."""
        key = (align, groups.tobytes())
        plan = self._plans.get(key)
        if plan is None:
            if len(self._plans) >= 8:
                self._plans.clear()
            plan = self._plans[key] = plan_batches(groups, self.strides, self.capacities, align)
        return plan


class PassExecutor:
    """Runs passes for one renderer: owns the Frame, Instances and SurfaceParams buffers, the group
    states per draw list and pass key, and the pipeline state objects."""

    def __init__(self, device: Device, resources: GpuResources, variants: ProgramVariants,
                 subdivisions: SubdivisionDraws, tables: LookupTables, deformations: DeformationUploads,
                 alignment: int, bindings: dict):
        self.device, self.resources, self.variants = device, resources, variants
        self.subdivisions, self.tables, self.deformations = subdivisions, tables, deformations
        self._align, self._bindings = alignment, bindings
        self._max_block = device.capabilities.max_uniform_block_size
        self._frame_block = Buffer(device, size=256, dynamic=True, label="frame-block")
        self._instances: Buffer | None = None  # the pass's own, from _pass_buffers
        #: One instance buffer a pass of the frame, in the order they run, with what it holds: a pass
        #: whose draws, order and rows are what they were the frame before uploads nothing.
        self._pass_buffers: list[list] = []
        self._frame_of_passes, self._pass_ordinal = None, 0
        self._section = 0  # the index section static chunks draw this frame (merging.sort_section)
        self._members: dict = {}  # the pass's chunks' members in view (Frame.members); empty: all
        self._trimmed = 0  # triangles of chunks' members the pass left out
        #: Per static chunk, its last indirect commands: (section and members, buffer, commands, indices);
        #: the buffers of chunks that died, released at the next pass (the context current then).
        self._indirect: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._dead_commands: list[Buffer] = []
        self._params = Buffer(device, size=self._max_block, dynamic=True, label="surface-params")
        # Per draw list: (the programs' generation, {(grouping, PassKey): PassTables},
        # {(what selects a group, PassKey): GroupState}).
        self._tables: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._params_for: tuple | None = None
        #: Each material's packed SurfaceParams block by layout, with the versions it was packed at.
        self._packed: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._params_offsets = np.zeros(0, dtype=np.int64)
        self._program_ids: dict[int, int] = {}
        self._pipeline_states: dict[tuple, PipelineState] = {}

    # -- one pass ---------------------------------------------------------------------------
    def execute(self, frame: Frame, kind: str, draws: np.ndarray, depth: np.ndarray, frame_block: bytes, *,
                srgb: bool, frame_textures: dict | None = None, members: dict | None = None) -> None:
        """Sort, batch, upload and submit one pass's draws (those of ``draws`` its kind draws; the bound
        target is drawn into). ``depth``: each draw's sort depth; ``frame_textures``: the frame's
        textures by sampler uniform (shadow maps, the environment's maps); ``members``: the static chunks'
        members in view (Frame.members), for a pass through the frame's camera (others draw them all)."""
        frame.stats.passes += 1
        self._members, self._trimmed = members or {}, 0
        while self._dead_commands:
            self._dead_commands.pop().release()
        draw_list = frame.draw_list
        frame_textures = frame_textures or {}
        keep = PASS_KINDS[kind].keeps(draw_list, draws)
        if keep is not None:
            draws, depth = draws[keep], depth[keep]
        tables = self.pass_tables(draw_list, PassKey.of(frame, kind, frame_textures, srgb))
        groups = draw_list.group_of[draws]
        order = draws[sort_draws(tables.pass_index[groups], tables.program_id[groups], tables.sort_group[groups],
                                 depth)]
        plan = tables.plan(draw_list.group_of[order], self._align)
        if not len(plan.group):
            return
        if self._frame_of_passes is None or self._frame_of_passes() is not frame:
            self._frame_of_passes, self._pass_ordinal = weakref.ref(frame), 0
            self._section = sort_section(frame.view_matrix)
        self._upload_instances(draw_list, order, plan, tables.slots, self._pass_ordinal)
        self._pass_ordinal += 1
        self._frame_block.orphan()
        self._frame_block.write(frame_block)
        self._frame_block.bind_to_uniform_block(self._bindings["Frame"])
        self._bind_params(draw_list)
        self._submit(frame, tables, plan, frame_textures)
        stats = frame.stats
        stats.draws += len(plan.count)
        stats.instances += int(plan.count.sum())
        stats.triangles += int((tables.triangles[plan.group] * plan.count).sum()) - self._trimmed
        if frame.tessellated:
            drawn = frame.tessellated
            stats.triangles += sum(drawn[g].triangles for g in plan.group.tolist() if g in drawn)

    def _submit(self, frame: Frame, tables: PassTables, plan, frame_textures: dict) -> None:
        """Each batch of the plan: its group's program, state and bindings where they change, then the draw."""
        stats, draw_list, resources = frame.stats, frame.draw_list, self.resources
        bind = self._instances.uniform_block_binder()
        bind_params = self._params.uniform_block_binder()
        instances_binding, params_binding = self._bindings["Instances"], self._bindings["SurfaceParams"]
        states, groups_list, offsets = tables.states, draw_list.groups, self._params_offsets
        block_bytes = tables.capacities * tables.strides
        state, previous, program, draw, frame_bound = self.device.state, None, None, None, set()
        for g, offset, count in zip(plan.group.tolist(), plan.offset.tolist(), plan.count.tolist()):
            form = g if count > 1 else -1 - g
            if form != previous:
                previous = form
                group, st = groups_list[g], states[g]
                if count == 1:
                    st = st.single or self._single_form(st)
                if st.program is not program:
                    program = st.program
                    stats.program_binds += 1
                    if st.frame_textures and id(program) not in frame_bound:
                        frame_bound.add(id(program))
                        self._bind_frame_textures(program, st.frame_textures, frame_textures)
                state.apply(st.state)
                bind_params(params_binding, int(offsets[g]), group.layout.block.size)
                if group.deformer is not None and not group.tessellated:
                    self.deformations.bind(frame.deformation, group, program)
                refs = group.material.textures
                for uniform, slot in st.textures:
                    ref = refs[slot]
                    program.bind_texture(uniform, resources.texture(ref.texture), resources.sampler(ref.sampler))
                draw = st.draw if st.draw_key == (group.primitive.data_version, resources.generation) \
                    else self._group_draw(frame, g, group, st, program)
                size = int(block_bytes[g]) if count > 1 else int(tables.strides[g])
            bind(instances_binding, offset, size)
            draw(count)

    def _bind_frame_textures(self, program, uniforms: tuple, frame_textures: dict) -> None:
        for uniform in uniforms:
            textures = frame_textures.get(uniform)
            for index, texture in enumerate(textures if textures is not None else (self.tables.get(uniform),)):
                program.bind_texture(uniform, texture, index=index)

    def _group_draw(self, frame: Frame, g: int, group, st: GroupState, program):
        """A group's draw call this pass, kept while its geometry is the same: a tessellated surface's
        (made each frame), or the vertex array's (made again when the primitive's data changed)."""
        if st.mode in TESSELLATED_MODES:
            st.draw_key = None
            st.draw = self._tessellated_draw(frame.tessellated[g], program, st.mode, group.material)
            return st.draw
        resources = self.resources
        vertices = resources.vertex_array(program, group.primitive, indexed=st.mode is None)
        mode = st.mode or group.primitive.mode
        st.draw = self._chunk_draw(group, vertices, mode) if group.sections > 1 and st.mode is None else \
            vertices.prepare(mode)
        st.draw_key = (group.primitive.data_version, resources.generation)
        return st.draw

    def _chunk_draw(self, group, vertices, mode: str):
        """A static chunk's draw: the index section sorted along the frame's camera, all of it, or in a pass
        through the camera only its members in view, by one indirect multi-draw (runs of them side by
        side in the section one command each), whose commands are uploaded again only when they change."""
        chunk = group.chunk
        length = group.primitive.element_count // group.sections
        sections = [vertices.prepare(mode, count=length, first=k * length) for k in range(group.sections)]

        def draw(count: int) -> None:
            seen = self._members.get(id(chunk))
            if seen is None:
                sections[self._section](count)
                return
            key = (self._section, seen.tobytes())
            held = self._indirect.get(chunk)
            if held is None or held[0] != key:
                commands = chunk.commands(self._section, seen)
                buffer = held[1] if held is not None else self._commands_buffer(chunk, commands.nbytes)
                if len(commands):  # (none: the chunk's box is in view, none of its members)
                    buffer.orphan(commands.nbytes)
                    buffer.write(commands)
                held = self._indirect[chunk] = (key, buffer, len(commands), int(commands[:, 0].sum()))
            self._trimmed += (length - held[3]) // 3
            if held[2]:
                vertices.draw_indirect(held[1], mode, count=held[2])
        return draw

    def _commands_buffer(self, chunk, size: int) -> Buffer:
        """A buffer for a chunk's indirect commands, released after the chunk dies."""
        buffer = Buffer(self.device, size=max(size, 20), dynamic=True, label="chunk-commands")
        weakref.finalize(chunk, self._dead_commands.append, buffer)
        return buffer

    def _tessellated_draw(self, surface, program, mode: str, material):
        """The draw of a subdivision group's surface this frame: its GPU patches (their
        hulls culled grown by what the material's displacement may add), or the CPU's triangles."""
        if mode == "patches":
            if program.has("u_displacement_bound"):
                program.set("u_displacement_bound", displacement_bound(material))
            return lambda count: surface.patches.draw(program)
        return self.resources.vertex_array(program, surface.mesh).prepare("triangles")

    def _upload_instances(self, draw_list: DrawList, order: np.ndarray, plan, slots: np.ndarray,
                          ordinal: int) -> None:
        """One upload of a pass's instance data into the frame's ``ordinal``-th pass's buffer: every
        draw's model and normal matrices and per-instance parameters at its batch's offset; none where
        that buffer holds these draws in this order at these rows' versions already. The buffer holds a
        whole block's padding after the last batch, so a block is bindable there; the padding is
        storage, not written (no shader reads past its batch's instances)."""
        while len(self._pass_buffers) <= ordinal:
            self._pass_buffers.append([Buffer(self.device, size=self._max_block * 2, dynamic=True,
                                              label="instances"), None])
        held = self._pass_buffers[ordinal]
        self._instances = held[0]
        holds = (weakref.ref(draw_list), draw_list.rows_version, plan.end, order.tobytes(), slots.tobytes())
        if held[1] is not None and held[1][0]() is draw_list and held[1][1:] == holds[1:]:
            return
        held[1] = holds
        data = np.zeros(plan.end // 4, dtype=np.float32)
        per_draw = slots[draw_list.group_of[order]]
        for count in np.unique(per_draw).tolist():
            chosen = np.flatnonzero(per_draw == count)
            rows = order[chosen]
            values = draw_list.base[rows]
            if count:
                values = np.concatenate([values, draw_list.instance_values[rows, :4 * count]], axis=1)
            positions = (plan.draw_offsets[chosen] // 4)[:, None] + np.arange(BASE_FLOATS + 4 * count)
            data[positions] = values
        self._instances.orphan(max(plan.end + self._max_block, self._instances.size))
        self._instances.write(data)

    def _bind_params(self, draw_list: DrawList) -> None:
        """Pack the SurfaceParams blocks, when the groups or their materials' values changed: one block per
        material and surface layout, which every group drawing them binds."""
        held = self._params_for
        if held is not None and held[0]() is draw_list and held[1:] == (draw_list.grouping, draw_list.values_version):
            return
        self._params_for = (weakref.ref(draw_list), draw_list.grouping, draw_list.values_version)
        slot_of: dict[tuple, int] = {}  # groups of one material and layout share one block
        blocks, slots = [], []
        for group in draw_list.groups:
            slot = slot_of.setdefault((id(group.material), id(group.layout)), len(blocks))
            if slot == len(blocks):
                blocks.append(self._packed_block(group.material, group.layout))
            slots.append(slot)
        offsets, payload = pack_aligned(blocks, self._align)
        self._params_offsets = offsets[np.asarray(slots, dtype=np.int64)] if slots else offsets
        self._params.orphan(max(len(payload), self._params.size))
        self._params.write(payload)

    def _packed_block(self, material, layout) -> bytes:
        """A material's SurfaceParams block for ``layout``, packed again only when the material changed
        (a frame's animated materials repack; the others keep their bytes)."""
        held = self._packed.setdefault(material, {})
        versions = (material.version, material.data_version)
        packed = held.get(layout)
        if packed is None or packed[0] != versions:
            packed = held[layout] = (versions, layout.pack_block(material))
        return packed[1]

    # -- group states -------------------------------------------------------------------------
    def pass_tables(self, draw_list: DrawList, key: PassKey) -> PassTables:
        """The group states of a draw list for one pass key, made again when its groups are (or the
        shaders were reloaded). A group's state is kept across regroupings while what selects it is the
        same (its primitive, material and deformer, their layouts, its winding): materials whose shared
        values animate regroup the draw list every frame, and their programs stay what they were."""
        held = self._tables.get(draw_list)
        generation = self.device.programs.generation
        if held is None or held[0] != generation:
            held = self._tables[draw_list] = (generation, {}, {})  # (generation, tables, group states)
        made = (draw_list.grouping, key)
        tables = held[1].get(made)
        if tables is None:
            for stale in [k for k in held[1] if k[0] != draw_list.grouping]:
                del held[1][stale]
            states, current = held[2], [(_selects(g), key) for g in draw_list.groups]
            for state_key, group in zip(current, draw_list.groups):
                if state_key not in states:
                    states[state_key] = self._group_state(group, key)
            needed = set(current)  # states of this key the groups no longer select (older layouts) go
            for unused in [k for k in states if k[1] == key and k not in needed]:
                del states[unused]
            tables = held[1][made] = PassTables([states[k] for k in current], draw_list, self.variants)
        return tables

    def _group_state(self, group, key: PassKey) -> GroupState:
        kind = PASS_KINDS[key.kind]
        material, surface, layout = group.material, group.surface, group.layout
        deform, attributes, mode = self._vertex_axes(group, key)
        unlit = _unlit_primitive(group.primitive)
        lit = surface.lit and not unlit
        variant = Variant(key.kind, surface.name, attributes, layout.slot_count, self._texture_slots(group),
                          material.alpha_mode, material.double_sided, key.lights if lit else (),
                          key.shadows if lit else 0, key.masks if lit else 0, environment=key.environment and lit,
                          unlit_primitive=unlit, features=group.features, **deform).filtered()
        program = self.variants.program(variant, surface if variant.surface else None, layout)
        state = self._pass_state(group, key, kind)
        bound = [(f"u_{name}", name) for name, _ in variant.textures if program.has(f"u_{name}")]
        frame_textures = tuple(name for name in (*FRAME_TEXTURES, *TABLES) if program.has(name))
        return GroupState(variant, surface if variant.surface else None,
                          layout if variant.surface or variant.displaced else None, program, self._program_id(program),
                          state, bound, frame_textures, kind.mode or mode)

    def _vertex_axes(self, group, key: PassKey) -> tuple[dict, frozenset, str | None]:
        """A group's deformer axes, vertex attributes and draw mode: a tessellated subdivision surface is
        posed before it is drawn alone, as the GPU's patches or the CPU's triangles (which carry the
        same attributes, the tangent made as the evaluation stage makes it)."""
        attributes = frozenset(a for a in group.primitive.attributes if a in ATTRIBUTE_DEFINES)
        if not group.tessellated:
            return deform_axes(group), attributes, None
        attributes = tessellated_attributes(group.primitive)
        if key.gpu_patches:
            end_caps = self.subdivisions.tables(group.primitive).tessellation.table.end_caps
            return {"instanced": False, "patches": end_caps}, attributes, "patches"
        return {"instanced": False}, attributes, "tessellated"

    @staticmethod
    def _texture_slots(group) -> tuple:
        """(slot name, texture coordinate set) of the material's filled slots the primitive can draw."""
        material, primitive = group.material, group.primitive
        drawn = tessellated_attributes(primitive) if group.tessellated else primitive.attributes
        textures = []
        for slot in group.surface.textures:
            ref = material.textures.get(slot.name)
            if ref is None:
                continue
            if slot.name == DISPLACEMENT_SLOT and not group.tessellated:
                warnings.warn(f"material {material.name!r} has a displacement map, which moves tessellated "
                              f"subdivision surfaces only; primitive {primitive.name!r} is drawn undisplaced",
                              RenderWarning, stacklevel=7)
                continue
            if slot.kind == "2d" and f"TEXCOORD_{ref.texcoord}" not in drawn:
                warnings.warn(f"material {material.name!r} samples {slot.name} with TEXCOORD_{ref.texcoord}, "
                              "which the primitive lacks; the slot is drawn empty", RenderWarning, stacklevel=7)
                continue
            textures.append((slot.name, int(ref.texcoord)))
        return tuple(textures)

    def _pass_state(self, group, key: PassKey, kind) -> PipelineState:
        """The pipeline state of a group in a pass: the surface's and material's, where the kind starts
        from them, with the kind's overrides."""
        fields = {}
        if kind.surface_state:
            surface, material = group.surface, group.material
            blended = material.alpha_mode == "blend"
            fields = dict(cull="none" if material.double_sided else surface.cull,
                          blend=surface.blend if blended else "opaque",
                          depth_write=surface.depth_write and not blended, depth_test=surface.depth_test,
                          polygon_offset=surface.polygon_offset, front_face="cw" if group.mirrored else "ccw",
                          srgb_write=key.srgb)
        if kind.mode is None and group.primitive.mode == "points":
            fields["point_size"] = group.material.point_size
        fields.update(kind.state)
        return self.pipeline(**fields)

    def _single_form(self, st: GroupState) -> GroupState:
        """The group state for batches of one instance, made when first needed."""
        variant = replace(st.variant, instanced=False)
        program = self.variants.program(variant, st.surface, st.layout)
        st.single = GroupState(variant, st.surface, st.layout, program, self._program_id(program), st.state,
                               st.textures, st.frame_textures, st.mode)
        return st.single

    def _program_id(self, program) -> int:
        return self._program_ids.setdefault(id(program), len(self._program_ids))

    def pipeline(self, **fields) -> PipelineState:
        """One pipeline state object per distinct state, so the state cache compares by identity."""
        key = tuple(sorted(fields.items()))
        state = self._pipeline_states.get(key)
        if state is None:
            state = self._pipeline_states[key] = PipelineState(**fields)
        return state

    def release(self) -> None:
        """Free the executor's buffers."""
        for buffer in (self._frame_block, self._params, *(held[0] for held in self._pass_buffers),
                       *(held[1] for held in self._indirect.values()), *self._dead_commands):
            buffer.release()
        self._indirect.clear()
        self._dead_commands.clear()


def _selects(group) -> tuple:
    """What selects a group's state in a pass besides the pass key: its primitive and material (and
    their layout versions), the material's features, its deformer and winding. Objects by identity: the
    draw list holds them."""
    primitive, material = group.primitive, group.material
    return (id(primitive), primitive.version, id(material), material.version,
            group.features, id(group.surface), id(group.deformer), group.mirrored)


def _unlit_primitive(primitive) -> bool:
    """Points and lines without normals, which glTF draws unlit, in their colour (the Khronos
    PrimitiveModeNormalsTest): there is no surface to light."""
    return primitive.mode not in TRIANGLE_MODES and "NORMAL" not in primitive.attributes
