"""The renderer: the only part of the engine that issues draws.

A frame is prepared once (Filament's split): world rows of moved nodes,
what the camera sees (one vectorized frustum test), the lights, and every
shadow map, drawn once. Then passes run over it: the main colour pass, and
any scene redraws a post effect asks for (another projection, a lens
offset), which reuse the frame's shadows. A pass sorts its visible draws
(opaque by pass, program and group, front to back; blended back to front),
cuts runs of one group into instanced batches, uploads their instance
data once, and submits. A plain view (no post effects, an sRGB target) is
drawn straight into the target, pre-exposed and encoded by the target;
otherwise into a linear HDR target that the post chain reads.
"""

from __future__ import annotations

import time
import warnings
import weakref
from contextlib import nullcontext
from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..gpu import Buffer, Device, FullscreenPass, GpuTimers, PipelineState, RenderTarget, Texture2D
from ..scene import Material, Scene
from ..scene.pose import joint_matrices, morph_weights
from ..surfaces.surface import DISPLACEMENT_SLOT
from .culling import boxes_in_frustum, frustum_planes
from .draws import BASE_FLOATS, DrawList
from .frame import Deformation, Frame, FrameStats, ScenePass, ShadowJob
from .post import PostChain, PostContext
from .queue import plan_batches, sort_draws
from .resources import GpuResources, RenderWarning, morph_attributes
from .subdivision import SubdivisionDraws, displacement_bound, tessellated_attributes
from .shadow_fit import directional_shadow_matrix, spot_shadow_matrix, view_slice_corners
from .environment import EnvironmentCache, pack_environment
from .tables import TABLES, LookupTables
from .blocks import pack_aligned
from .uniforms import LIGHT_KIND_CODES, MAX_LIGHTS, MAX_SHADOWS, instance_bytes, pack_deform, pack_frame, pack_lights
from .variants import ATTRIBUTE_DEFINES, JOINT_TEXELS_PER_ROW, RIBBON_ATTRIBUTES, ProgramVariants, Variant
from .view import View

_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
#: Slope-scaled and constant depth offset of shadow-map draws, against acne.
SHADOW_POLYGON_OFFSET = (2.0, 4.0)
#: The frame's sampler uniforms a colour program may read: shadow maps and the environment's maps
#: (the lookup tables of render/tables.py come after them).
FRAME_TEXTURES = ("u_shadow_maps", "u_light_masks", "u_env_specular", "u_env_irradiance", "u_env_hilight")
#: The full-screen pass that lays weighted blended transparency over the frame.
OIT_RESOLVE = "render/oit_resolve.frag.glsl"
#: Accumulation targets kept, one per target drawn into (the frame's, and a post pass's redraws').
OIT_TARGETS_KEPT = 4
#: Group-state modes of subdivision surfaces: the GPU's patches, the CPU's triangles.
TESSELLATED_MODES = ("patches", "tessellated")
#: Morph weights this small are left out of a draw's active targets.
MORPH_WEIGHT_EPSILON = 1e-6


class _GroupState:
    """What the renderer keeps for one draw group in one kind of pass, beside
    the scene data (three.js's WebGLProperties): the program variant and its
    program, the vertex array's draw call, the pipeline state, the textures
    to bind; and the same for batches of one instance (``single``), whose
    program reads its instance without indexing by gl_InstanceID (a
    per-vertex gather on a software rasterizer)."""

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
        self.single: _GroupState | None = None
        # A topology to draw every vertex with, in order (None: the primitive's, indexed); for subdivision
        # surfaces, how the frame's surface is drawn (TESSELLATED_MODES).
        self.mode = mode


class _PassTables:
    """The group states of one kind of pass over one grouping of a draw list,
    with the per-group arrays the sort and the batching read: pass, program,
    instance parameter slots, bytes per instance, instances per draw (as
    the programs were compiled for), triangles."""

    def __init__(self, states, draw_list, variants: ProgramVariants):
        self.states = states
        groups = draw_list.groups
        self.pass_index = np.array([g.pass_index for g in groups], dtype=np.int64)
        self.program_id = np.array([s.program_id for s in states], dtype=np.int64)
        self.slots = np.array([g.layout.slot_count for g in groups], dtype=np.int64)
        self.strides = np.array([instance_bytes(k) for k in self.slots.tolist()], dtype=np.int64)
        self.capacities = np.array([variants.capacity(k) for k in self.slots.tolist()], dtype=np.int64)
        # Tessellated groups count what the frame made of them (Frame.tessellated).
        self.triangles = np.array([0 if g.tessellated else g.primitive.triangle_count for g in groups],
                                  dtype=np.int64)


class Renderer:
    """Draws views of scenes on one device.

    ``timing=True`` measures each pass's GPU time (waiting for the GPU at the
    end of the frame to read it), reported in :attr:`FrameStats.gpu_ms`;
    :attr:`last_stats` keeps the statistics of the last frame.
    """

    def __init__(self, device: Device, *, timing: bool = False):
        self.device = device
        self.timing = timing
        self.resources = GpuResources(device)
        self.variants = ProgramVariants(device)
        caps = device.capabilities
        self._align = max(16, caps.uniform_buffer_offset_alignment)
        self._max_block = caps.max_uniform_block_size
        self.default_material = Material("pbr", {"metallic": 0.0, "roughness": 0.6}, name="default")
        self._frame_block = Buffer(device, size=256, dynamic=True, label="frame-block")
        self._lights_block = Buffer(device, size=len(pack_lights([], [])), dynamic=True, label="lights-block")
        self._instances = Buffer(device, size=self._max_block * 2, dynamic=True, label="instances")
        self._params = Buffer(device, size=self._max_block, dynamic=True, label="surface-params")
        self._deform = Buffer(device, size=4096, dynamic=True, label="deform")
        self._joints: Texture2D | None = None
        self._bindings = {name: device.state.block_binding(name)
                          for name in ("Frame", "Lights", "Instances", "SurfaceParams", "Deform")}
        self.environments = EnvironmentCache(device)
        self.tables = LookupTables(device)
        self.subdivisions = SubdivisionDraws(device)
        # Per draw list: (its grouping, {(pass kind, light kinds, shadows, sRGB, environment, GPU patches,
        # light masks): _PassTables}).
        self._tables: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._params_for: tuple | None = None
        self._params_offsets = np.zeros(0, dtype=np.int64)
        self._program_ids: dict[int, int] = {}
        self._pipeline_states: dict[tuple, PipelineState] = {}
        self.post = PostChain(device)
        self._hdr: RenderTarget | None = None
        self._oit: dict = {}  # (target, size, samples, depth) -> (the depth it shares, accumulation target)
        self._oit_resolve: FullscreenPass | None = None
        self._image_target: RenderTarget | None = None
        self._shadow_targets: dict[tuple[int, int], RenderTarget] = {}
        self._timers = GpuTimers(device) if timing else None
        self.last_stats: FrameStats | None = None

    # -- public -----------------------------------------------------------------------------
    @property
    def default_msaa(self) -> int:
        """Samples per pixel of views that leave ``msaa`` None: 4 on a GPU; 0 on
        a software rasterizer, where 4x multisampling costs 2 to 3 times the
        frame (README, "What the defaults cost")."""
        return 0 if self.device.capabilities.is_software else min(4, self.device.capabilities.max_samples)

    def samples_of(self, view: View) -> int:
        """Samples per pixel a view is drawn with: the most the device has up to the view's (3 draws 2)."""
        samples = self.default_msaa if view.msaa is None else view.msaa
        return self.device.capabilities.usable_samples(samples)

    def render(self, view: View, target: RenderTarget) -> FrameStats:
        """Draw ``view`` into ``target``: into the view's viewport of it, or all
        of it. An sRGB target with depth and the view's sample count, for a
        view without post effects, is drawn into directly; anything else goes
        through a linear HDR target and the post chain, which encodes to sRGB
        for 8-bit targets and leaves a float target the linear values."""
        viewport = tuple(int(v) for v in (view.viewport or (0, 0, target.width, target.height)))
        size = (viewport[2], viewport[3])
        if size[0] < 1 or size[1] < 1:
            raise ConfigError(f"viewport {viewport} has no area")
        state = self.device.state
        changes, textures = state.changes, state.texture_binds
        frame = self.prepare(view, size)
        samples = self.samples_of(view)
        clock = time.perf_counter()
        if not view.post and target.is_srgb and target.depth_format is not None and target.samples == samples:
            target.set_viewport(viewport)
            self._draw_scene(frame, target, ScenePass(), srgb=True, viewport=viewport)
            target.set_viewport(None)
            frame.stats.cpu_ms["scene"] = (time.perf_counter() - clock) * 1e3
        else:
            hdr = self._hdr = self.hdr_target_like(size, samples, reuse=self._hdr)
            self._draw_scene(frame, hdr, ScenePass(), srgb=False)
            hdr.resolve()
            frame.stats.cpu_ms["scene"] = (time.perf_counter() - clock) * 1e3
            clock = time.perf_counter()
            with self._measure("post"):
                self.post.run(self.post_context(frame, hdr), target, viewport)
            frame.stats.cpu_ms["post"] = (time.perf_counter() - clock) * 1e3
        stats = frame.stats
        stats.state_changes = state.changes - changes
        stats.texture_binds = state.texture_binds - textures
        if self._timers is not None:
            stats.gpu_ms = self._timers.milliseconds()
        self.last_stats = stats
        return stats

    def post_context(self, frame: Frame, hdr: RenderTarget) -> PostContext:
        """What the post passes of ``frame`` get: the frame, its HDR target, the chain, a redraw of the
        frame's scene and HDR targets at its samples per pixel to draw it into."""
        samples = self.samples_of(frame.view)
        return PostContext(frame, hdr, self.post,
                           redraw=lambda target, scene_pass: self.draw_scene(frame, target, scene_pass),
                           scene_target=lambda size, reuse=None: self.hdr_target_like(size, samples, reuse=reuse))

    def render_image(self, view: View, size: tuple[int, int]) -> np.ndarray:
        """Draw ``view`` at ``size`` (width, height) and return (rows, columns, 4)
        uint8 sRGB, top row first. The target is kept for the next call."""
        target = self._image_target = self._target_like(size, self.samples_of(view), "srgba8", "image",
                                                        self._image_target)
        self.render(view, target)
        return target.read()

    def deformed_vertices(self, node, primitive: int = 0) -> dict[str, np.ndarray]:
        """A node's primitive (by index in its mesh) as the vertex stage of
        every pass computes it, read back from the GPU: world-space POSITION,
        NORMAL and TANGENT (those the primitive has; directions normalized),
        morphed and skinned at the scene's current pose. For tests against
        the NumPy reference, and for baking a pose."""
        scene = node.scene
        if scene is None or node.mesh is None or not 0 <= primitive < len(node.mesh.primitives):
            raise ConfigError(f"node {node.name!r} has no primitive {primitive} in a scene")
        scene.update()
        draw_list, _ = self._scene_data(scene)
        draw_list.refresh(scene)
        row = int(np.flatnonzero(draw_list.node_index == scene.index_of(node))[primitive])
        if draw_list.groups[draw_list.group_of[row]].tessellated:
            raise ConfigError(f"node {node.name!r}'s primitive {primitive} is a tessellated subdivision surface, "
                              "whose vertices the frame makes", hint="tessellate it on the CPU: "
                              "geometry.subdivision.tessellation.tessellate, or render/subdivision.control_values")
        count = node.mesh.primitives[primitive].vertex_count
        width = min(count, 1024)
        size = (width, -(-count // width))
        target = RenderTarget(self.device, size, color=("rgba32f",) * 3, depth=None, label="capture")
        try:
            target.clear()
            none = np.zeros(draw_list.count, dtype=bool)
            frame = Frame(None, size, draw_list, np.eye(4), np.eye(4), np.eye(4), none, none, [], [], FrameStats(),
                          self._deformation(draw_list))
            block = pack_frame(np.eye(4), np.eye(4), np.zeros(3), 1.0, (0, 0, 0), (0, 0, 0), 0.0, size)
            self._execute(frame, "capture", np.array([row]), np.zeros(1), block, srgb=False)
            attachments = [target.read_elements(i, count) for i in range(3)]
        finally:
            target.release()
        names = [n for n in ("POSITION", "NORMAL", "TANGENT") if n in node.mesh.primitives[primitive].attributes]
        values = {"POSITION": attachments[0][:, :3], "NORMAL": attachments[1][:, :3], "TANGENT": attachments[2]}
        return {name: values[name].astype(np.float64) for name in names}

    def draw_scene(self, frame: Frame, target: RenderTarget, scene_pass: ScenePass = ScenePass()) -> None:
        """Draw a prepared frame's scene again into an HDR target (see
        :meth:`hdr_target_like`), resolved: the typed scene-pass API post
        effects use (through :meth:`PostContext.draw_scene`). The frame's
        lights and shadow maps are reused; the cull is redone only as far as
        the pass's frustum differs from the camera's."""
        frame.stats.redraws += 1
        self._draw_scene(frame, target, scene_pass, srgb=False)
        target.resolve()

    @property
    def image_target(self) -> RenderTarget | None:
        """The sRGB target :meth:`render_image` draws into (with its depth), kept between calls."""
        return self._image_target

    @property
    def hdr_target(self) -> RenderTarget | None:
        """The linear HDR colour and depth of the last frame drawn through the post chain (resolved)."""
        return self._hdr

    def hdr_target_like(self, size: tuple[int, int], samples: int = 0, *,
                        reuse: RenderTarget | None = None) -> RenderTarget:
        """An HDR target (rgba16f colour, depth texture) like the renderer's
        own, with ``samples`` capped by the device: ``reuse`` resized when its
        sample count matches, else a new one (``reuse`` is released)."""
        return self._target_like(size, samples, "rgba16f", "hdr", reuse)

    def _target_like(self, size, samples: int, color: str, label: str, reuse: RenderTarget | None) -> RenderTarget:
        """A target of one ``color`` format with depth: ``reuse`` resized when
        its sample count (capped by the device) matches, else a new one
        (``reuse`` is released)."""
        samples = self.device.capabilities.usable_samples(samples)
        if reuse is not None and reuse.samples == samples:
            reuse.resize(size)
            return reuse
        if reuse is not None:
            reuse.release()
        return RenderTarget(self.device, size, color=(color,), depth="depth24", samples=samples, label=label)

    def release(self) -> None:
        """Free the renderer's GPU objects (programs stay in the device's cache)."""
        for resource in (self._frame_block, self._lights_block, self._instances, self._params, self._deform,
                         self.post, self.resources, self.environments, self.tables, self.subdivisions):
            resource.release()
        for _, accumulation in self._oit.values():
            accumulation.release()
        self._oit.clear()
        if self._oit_resolve is not None:
            self._oit_resolve.release()
        for target in [self._hdr, self._image_target, self._joints, *self._shadow_targets.values()]:
            if target is not None:
                target.release()

    # -- preparing a frame --------------------------------------------------------------------
    def prepare(self, view: View, size: tuple[int, int]) -> Frame:
        """Prepare the frame of ``view`` at ``size``: world rows of moved nodes,
        the camera's cull, the lights, and every shadow map, drawn. ``render``
        does this first; :meth:`draw_scene` then draws the frame into any HDR
        target, as often as needed, until this renderer prepares another
        frame (whose shadow maps take the place of these)."""
        stats = FrameStats()
        clock = time.perf_counter()
        scene = view.scene
        scene.update()
        draw_list, light_nodes = self._scene_data(scene)
        draw_list.refresh(scene)
        if draw_list.stale:
            draw_list, light_nodes = self._scene_data(scene)
        self.resources.collect()  # after the refresh, which may have let go of the last references
        self.subdivisions.collect()
        clock = self._lap(stats, "transforms", clock)

        camera_world = np.asarray(view.camera.world_matrix, dtype=np.float64)
        view_matrix = np.linalg.inv(camera_world)
        projection = np.asarray(view.camera.camera.projection_matrix(size[0] / size[1]), dtype=np.float64)
        node_index = draw_list.node_index
        alive = scene.visible[node_index] & ((scene.layers[node_index] & view.layers) != 0)
        visible = alive & boxes_in_frustum(frustum_planes(projection @ view_matrix), draw_list.world_lows,
                                           draw_list.world_highs)
        stats.objects = draw_list.count
        stats.visible = int(visible.sum())
        stats.culled = int(alive.sum()) - stats.visible
        clock = self._lap(stats, "culling", clock)
        deformation = self._deformation(draw_list)
        clock = self._lap(stats, "deform", clock)
        tessellated = self.subdivisions.prepare(view, draw_list, np.flatnonzero(alive & draw_list.tessellated),
                                                projection @ view_matrix, size[1])
        clock = self._lap(stats, "tessellation", clock)

        lights, shadows = self._lights(view, scene, light_nodes, draw_list, alive, view_matrix, projection)
        frame = Frame(view, size, draw_list, camera_world, view_matrix, projection, alive, visible, lights, [], stats,
                      deformation, tessellated)
        with self._measure("shadows"):
            frame.shadows = [self._draw_shadow(frame, job, slot) for slot, job in enumerate(shadows)]
        self._lap(stats, "lights", clock)
        return frame

    @staticmethod
    def _lap(stats: FrameStats, stage: str, since: float) -> float:
        now = time.perf_counter()
        stats.cpu_ms[stage] = (now - since) * 1e3
        return now

    def _scene_data(self, scene: Scene) -> tuple[DrawList, list]:
        """The scene's draw list and light nodes, rebuilt when its structure or
        content changed, or a primitive was given another material."""
        versions = (scene.structure_version, scene.content_version)
        cached = scene.mirrors.get(self)  # held by the scene: the draw list's nodes point back at it
        if cached is not None and cached[0].versions == versions and not cached[0].stale:
            return cached
        draw_list = DrawList(scene, self.default_material)
        cached = scene.mirrors[self] = (draw_list, [n for n in scene.nodes if n.light is not None])
        return cached

    def _lights(self, view, scene, light_nodes, draw_list, alive, view_matrix, projection):
        """The frame's lights (those with shadow maps first) and a shadow job for each that casts shadows."""
        shown = scene.visible[scene.indices_of(light_nodes)] if light_nodes else np.zeros(0, dtype=bool)
        active = [n for n, on in zip(light_nodes, shown.tolist()) if on]
        if len(active) > MAX_LIGHTS:
            warnings.warn(f"the scene has {len(active)} lights; the first {MAX_LIGHTS} are used",
                          RenderWarning, stacklevel=4)
            active = active[:MAX_LIGHTS]
        casters = alive & draw_list.casts
        caster_box = (draw_list.world_lows[casters].min(axis=0), draw_list.world_highs[casters].max(axis=0)) \
            if casters.any() else None
        shadowed, plain, jobs = [], [], []
        for node in active:
            light = node.light
            light.validate()
            matrix = node.world_matrix.astype(np.float64)
            entry = (light, matrix[:3, 3], -matrix[:3, 2] / np.linalg.norm(matrix[:3, 2]),
                     matrix[:3, 0] / np.linalg.norm(matrix[:3, 0]))
            if light.cast_shadows and view.shadows.enabled and caster_box is not None:
                if len(jobs) == MAX_SHADOWS:
                    warnings.warn(f"more than {MAX_SHADOWS} lights cast shadows; light {node.name!r} "
                                  "lights without them", RenderWarning, stacklevel=4)
                else:
                    jobs.append(self._shadow_job(light, entry[1], entry[2], view, view_matrix, projection,
                                                 caster_box))
                    shadowed.append(entry)
                    continue
            plain.append(entry)
        ordered, slots = [], 0
        for light, position, direction, right in shadowed + plain:  # masks take slots in the lights' order
            ordered.append((light, position, direction, right, slots if light.mask is not None else -1))
            slots += light.mask is not None
        return ordered, jobs

    def _deformation(self, draw_list: DrawList) -> Deformation | None:
        """This frame's joint matrices (every skinned node's, in one texture)
        and each deformed group's Deform block: its active morph targets as
        (target, weight) pairs and where its skin's joints start."""
        groups = [g for g in draw_list.groups if g.deformer is not None and not g.tessellated]
        if not groups:
            return None
        skinned = list({id(g.deformer): g.deformer for g in groups if g.deformer.skin is not None}.values())
        first_joint, matrices, start = {}, [], 0
        for node in skinned:
            first_joint[id(node)] = start
            matrices.append(joint_matrices(node))
            start += len(matrices[-1])
        joints = self._joint_texture(np.concatenate(matrices)) if matrices else None
        blocks = []
        for group in groups:
            node, primitive = group.deformer, group.primitive
            pairs = np.zeros((0, 2), dtype=np.float32)
            if primitive.targets:  # the targets' texture now, so a file beyond the device is refused first
                self.resources.morph_targets(primitive, node)
                weights = morph_weights(node, primitive)
                active = np.flatnonzero(np.abs(weights) > MORPH_WEIGHT_EPSILON)
                pairs = np.stack([active, weights[active]], axis=1)
            blocks.append(pack_deform(pairs, first_joint.get(id(node), 0), _even(len(primitive.targets))))
        offsets, payload = pack_aligned(blocks, self._align)
        self._deform.orphan(max(len(payload), self._deform.size))
        self._deform.write(payload)
        blocks = {group.index: (int(offset), len(block)) for group, offset, block in zip(groups, offsets, blocks)}
        return Deformation(blocks, joints)

    def _joint_texture(self, matrices: np.ndarray):
        """Joint matrices (J, 4, 4) as their top three rows, three RGBA32F texels
        a joint, JOINT_TEXELS_PER_ROW texels a row (the layout render/deform.glsl reads)."""
        rows = np.asarray(matrices, dtype=np.float32)[:, :3, :].reshape(-1, 4)
        height = -(-len(rows) // JOINT_TEXELS_PER_ROW)
        data = np.zeros((height * JOINT_TEXELS_PER_ROW, 4), dtype=np.float32)
        data[:len(rows)] = rows
        if self._joints is None or self._joints.size != (JOINT_TEXELS_PER_ROW, height):
            if self._joints is not None:
                self._joints.release()
            self._joints = Texture2D(self.device, (JOINT_TEXELS_PER_ROW, height), "rgba32f", label="joints")
        self._joints.write(data.reshape(height, JOINT_TEXELS_PER_ROW, 4))
        return self._joints

    @staticmethod
    def _shadow_job(light, position, direction, view, view_matrix, projection, caster_box) -> ShadowJob:
        size = light.shadow.map_size
        if light.kind == "directional":
            receivers = view_slice_corners(view_matrix, projection, view.shadows.distance)
            matrix, texel = directional_shadow_matrix(direction, receivers, caster_box, size, view.shadows.stable)
            return ShadowJob(light, matrix, light.shadow.normal_bias * texel)
        corners = caster_box[0] + (caster_box[1] - caster_box[0]) * (_CUBE * 0.5 + 0.5)
        farthest = float(np.max(np.linalg.norm(corners - position, axis=1)))
        far = min(light.range, farthest) if light.range else farthest
        matrix, texel = spot_shadow_matrix(position, direction, light.outer_cone_angle, max(far * 1e-3, 0.01), far,
                                           size)
        return ShadowJob(light, matrix, light.shadow.normal_bias * texel)

    def _draw_shadow(self, frame: Frame, job: ShadowJob, slot: int) -> ShadowJob:
        """Draw one shadow map: the casters in the light's frustum, depth only."""
        size = job.light.shadow.map_size
        target = self._shadow_targets.get((slot, size))
        if target is None:
            target = RenderTarget(self.device, (size, size), color=(), depth="depth24", label=f"shadow{slot}")
            target.depth_texture.set_sampling(compare="<=", mipmap=None, wrap="clamp")
            self._shadow_targets[(slot, size)] = target
        target.clear(depth=1.0)
        draw_list = frame.draw_list
        casters = frame.alive & draw_list.casts
        draws = np.flatnonzero(casters & boxes_in_frustum(frustum_planes(job.matrix), draw_list.world_lows,
                                                          draw_list.world_highs))
        centres = (draw_list.world_lows[draws] + draw_list.world_highs[draws]) * 0.5
        depth = centres @ job.matrix[2, :3]  # along the light, for early depth rejection
        camera = frame.camera_world[:3, 3]
        block = pack_frame(np.eye(4), job.matrix, camera, frame.view.exposure, (0, 0, 0), (0, 0, 0), frame.view.time,
                           (size, size))
        self._execute(frame, "depth", draws, depth, block, srgb=False)
        frame.stats.shadow_maps += 1
        return ShadowJob(job.light, job.matrix, job.normal_offset, target.depth_texture)

    # -- passes -------------------------------------------------------------------------------
    def _draw_scene(self, frame: Frame, target: RenderTarget, scene_pass: ScenePass, *, srgb: bool,
                    viewport=None) -> None:
        """One colour pass over the frame into ``target`` (pre-exposed linear;
        encoded by the target when ``srgb``)."""
        view = frame.view
        view_matrix = frame.view_matrix if scene_pass.view_matrix is None else \
            np.asarray(scene_pass.view_matrix, dtype=np.float64)
        projection = frame.projection if scene_pass.projection is None else \
            np.asarray(scene_pass.projection, dtype=np.float64)
        draw_list = frame.draw_list
        visible = frame.visible
        if scene_pass.view_matrix is not None or scene_pass.projection is not None:
            view_projection = projection @ view_matrix
            candidates = frame.visible if _inside(view_projection, frame.projection @ frame.view_matrix) else frame.alive
            visible = candidates & boxes_in_frustum(frustum_planes(view_projection), draw_list.world_lows,
                                                    draw_list.world_highs)
        draws = np.flatnonzero(visible)
        centres = (draw_list.world_lows[draws] + draw_list.world_highs[draws]) * 0.5
        depth = -(centres @ view_matrix[2, :3] + view_matrix[2, 3])
        camera_world = np.linalg.inv(view_matrix)
        background = np.asarray(view.background, dtype=np.float64) * view.exposure
        clear = scene_pass.clear if scene_pass.clear is not None else (*background, 1.0)
        target.clear(color=clear, viewport=viewport)
        ambient = view.ambient
        block = pack_frame(view_matrix, projection, camera_world[:3, 3], view.exposure, ambient.sky_color,
                           ambient.ground_color, view.time, frame.size)
        environment = view.environment
        maps = self.environments.maps(environment) if environment is not None else None
        textures = {"u_shadow_maps": [job.map for job in frame.shadows]}
        masked = [entry[0].mask for entry in frame.lights if entry[4] >= 0]
        if masked:
            textures["u_light_masks"] = [self.resources.texture(ref.texture) for ref in masked]
        if maps is not None:
            textures.update(self.environments.frame_textures(maps))
        self._lights_block.orphan()
        self._lights_block.write(pack_lights(frame.lights, [(j.matrix, j.light, j.normal_offset)
                                                            for j in frame.shadows], pack_environment(environment, maps)))
        self._lights_block.bind_to_uniform_block(self._bindings["Lights"])
        layered = draw_list.order_independent[draws]
        edges = self.device.lines() if view.wireframe else nullcontext()
        with self._measure("scene"), edges:
            self._execute(frame, "color", draws[~layered], depth[~layered], block, srgb=srgb,
                          frame_textures=textures)
        if layered.any():
            with self._measure("transparency"):
                self._draw_order_independent(frame, target, draws[layered], depth[layered], block, textures, srgb)

    def _draw_order_independent(self, frame: Frame, target: RenderTarget, draws: np.ndarray, depth: np.ndarray,
                                block: bytes, textures: dict, srgb: bool) -> None:
        """Weighted blended transparency: the draws accumulate into two float
        targets that test against ``target``'s depth, then one full-screen
        pass lays their weighted mean over ``target``. The sums are 32-bit:
        a hundred strands of weight ~300 (the weight function at a metre)
        and highlights above 1 overflow half floats."""
        key = (id(target), target.size, target.samples, id(target.draw_depth))
        held = self._oit.pop(key, None)
        if held is None:
            accumulation = RenderTarget(self.device, target.size, color=("rgba32f", "r32f"), depth=None,
                                        samples=target.samples, depth_of=target, label="oit")
            held = (target.draw_depth, accumulation)  # the depth held, so its id is not reused
        self._oit[key] = held  # most recent last; a post pass's redraws into its own targets keep theirs
        while len(self._oit) > OIT_TARGETS_KEPT:
            self._oit.pop(next(iter(self._oit)))[1].release()
        accumulation = held[1]
        accumulation.clear(color=(0.0, 0.0, 0.0, 1.0), depth=None)
        accumulation.set_viewport(target.viewport)
        self._execute(frame, "oit", draws, depth, block, srgb=False, frame_textures=textures)
        accumulation.resolve()
        if self._oit_resolve is None:
            self._oit_resolve = FullscreenPass(self.device, OIT_RESOLVE)
        self._oit_resolve.state = self._pipeline(depth_test=False, depth_write=False, cull="none", blend="alpha",
                                                 srgb_write=srgb)
        self._oit_resolve.draw(target, textures={"u_accumulated": accumulation.color_textures[0],
                                                 "u_weights": accumulation.color_textures[1]})

    def _execute(self, frame: Frame, kind: str, draws: np.ndarray, depth: np.ndarray, frame_block: bytes, *,
                 srgb: bool, frame_textures: dict | None = None) -> None:
        """Sort, batch, upload and submit one pass's draws (the bound target is drawn into).
        ``frame_textures``: the frame's textures by sampler uniform (shadow maps, the environment's maps)."""
        stats = frame.stats
        stats.passes += 1
        draw_list = frame.draw_list
        frame_textures = frame_textures or {}
        shaded = kind in ("color", "oit")
        lights = tuple(LIGHT_KIND_CODES[entry[0].kind] for entry in frame.lights) if shaded else ()
        masks = len(frame_textures.get("u_light_masks", ())) if shaded else 0
        environment = shaded and "u_env_specular" in frame_textures
        tables = self._pass_tables(draw_list, kind, lights, len(frame_textures.get("u_shadow_maps", ())), srgb,
                                   environment, any(d.patches is not None for d in frame.tessellated.values())
                                   if frame.tessellated else True, masks)
        groups = draw_list.group_of[draws]
        order = draws[sort_draws(tables.pass_index[groups], tables.program_id[groups], groups, depth)]
        strides = tables.strides
        plan = plan_batches(draw_list.group_of[order], strides, tables.capacities, self._align)
        if not len(plan.group):
            return
        self._upload_instances(draw_list, order, plan, tables.slots)
        self._frame_block.orphan()
        self._frame_block.write(frame_block)
        self._frame_block.bind_to_uniform_block(self._bindings["Frame"])
        self._bind_params(draw_list)

        state = self.device.state
        resources = self.resources
        bind = self._instances.uniform_block_binder()
        bind_params = self._params.uniform_block_binder()
        instances_binding, params_binding = self._bindings["Instances"], self._bindings["SurfaceParams"]
        states, groups_list = tables.states, draw_list.groups
        offsets = self._params_offsets
        block_bytes = tables.capacities * strides
        previous = program = None
        draw = None
        frame_bound: set[int] = set()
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
                        for uniform in st.frame_textures:
                            textures = frame_textures.get(uniform)
                            for index, texture in enumerate(textures if textures is not None
                                                            else (self.tables.get(uniform),)):
                                program.bind_texture(uniform, texture, index=index)
                state.apply(st.state)
                bind_params(params_binding, int(offsets[g]), group.layout.block.size)
                if group.deformer is not None and not group.tessellated:
                    self._bind_deformation(frame.deformation, group, program)
                refs = group.material.textures
                for uniform, slot in st.textures:
                    ref = refs[slot]
                    program.bind_texture(uniform, resources.texture(ref.texture), resources.sampler(ref.sampler))
                key = (group.primitive.data_version, resources.generation)
                if st.mode in TESSELLATED_MODES:
                    st.draw, st.draw_key = self._tessellated_draw(frame.tessellated[g], program, st.mode,
                                                                  group.material), None
                elif st.draw_key != key:
                    vertices = resources.vertex_array(program, group.primitive, indexed=st.mode is None)
                    st.draw = vertices.prepare(st.mode or group.primitive.mode)
                    st.draw_key = key
                draw = st.draw
                size = int(block_bytes[g]) if count > 1 else int(strides[g])
            bind(instances_binding, offset, size)
            draw(count)
        stats.draws += len(plan.count)
        stats.instances += int(plan.count.sum())
        stats.triangles += int((tables.triangles[plan.group] * plan.count).sum())
        if frame.tessellated:
            drawn = frame.tessellated
            stats.triangles += sum(drawn[g].triangles for g in plan.group.tolist() if g in drawn)

    def _tessellated_draw(self, surface, program, mode: str, material):
        """The draw of a subdivision group's surface this frame: its GPU patches (their
        hulls culled grown by what the material's displacement may add), or the CPU's triangles."""
        if mode == "patches":
            if program.has("u_displacement_bound"):
                program.set("u_displacement_bound", displacement_bound(material))
            return lambda count: surface.patches.draw(program)
        return self.resources.vertex_array(program, surface.mesh).prepare("triangles")

    def _bind_deformation(self, deformation: Deformation, group, program) -> None:
        """A deformed group's Deform block, morph target texture and the frame's joints."""
        offset, size = deformation.blocks[group.index]
        self._deform.bind_to_uniform_block(self._bindings["Deform"], offset, size)
        if group.primitive.targets and program.has("u_morph_targets"):
            program.bind_texture("u_morph_targets", self.resources.morph_targets(group.primitive))
        if deformation.joints is not None and program.has("u_joints"):
            program.bind_texture("u_joints", deformation.joints)

    def _upload_instances(self, draw_list: DrawList, order: np.ndarray, plan, slots: np.ndarray) -> None:
        """One upload of a pass's instance data: every draw's model and normal
        matrices and per-instance parameters at its batch's offset. The
        padding after the last batch keeps a whole block bindable there."""
        data = np.zeros((plan.end + self._max_block) // 4, dtype=np.float32)
        per_draw = slots[draw_list.group_of[order]]
        for count in np.unique(per_draw).tolist():
            chosen = np.flatnonzero(per_draw == count)
            rows = order[chosen]
            values = draw_list.base[rows]
            if count:
                values = np.concatenate([values, draw_list.instance_values[rows, :4 * count]], axis=1)
            positions = (plan.draw_offsets[chosen] // 4)[:, None] + np.arange(BASE_FLOATS + 4 * count)
            data[positions] = values
        self._instances.orphan(max(data.nbytes, self._instances.size))
        self._instances.write(data)

    def _bind_params(self, draw_list: DrawList) -> None:
        """Pack every group's SurfaceParams block, when the groups or their materials' values changed."""
        held = self._params_for
        if held is not None and held[0]() is draw_list and held[1:] == (draw_list.grouping, draw_list.values_version):
            return
        self._params_for = (weakref.ref(draw_list), draw_list.grouping, draw_list.values_version)
        self._params_offsets, payload = pack_aligned([g.layout.pack_block(g.material) for g in draw_list.groups],
                                                     self._align)
        self._params.orphan(max(len(payload), self._params.size))
        self._params.write(payload)

    # -- the renderer's tables per group ------------------------------------------------------
    def _pass_tables(self, draw_list: DrawList, kind: str, lights: tuple, shadows: int, srgb: bool,
                     environment: bool = False, gpu_patches: bool = True, masks: int = 0) -> _PassTables:
        """The group states of a draw list for one kind of pass (made again when its groups are);
        ``gpu_patches``: subdivision surfaces are tessellated on the GPU (else drawn as the CPU's triangles)."""
        held = self._tables.get(draw_list)
        made = (draw_list.grouping, self.device.programs.generation)  # shaders reloaded: draws made again
        if held is None or held[0] != made:
            held = self._tables[draw_list] = (made, {})
        key = (kind, lights, shadows, srgb, environment, gpu_patches, masks)
        tables = held[1].get(key)
        if tables is None:
            states = [self._group_state(g, kind, lights, shadows, srgb, environment, gpu_patches, masks)
                      for g in draw_list.groups]
            tables = held[1][key] = _PassTables(states, draw_list, self.variants)
        return tables

    def _group_state(self, group, kind: str, lights: tuple, shadows: int, srgb: bool,
                     environment: bool = False, gpu_patches: bool = True, masks: int = 0) -> _GroupState:
        material, primitive, surface, layout = group.material, group.primitive, group.surface, group.layout
        deform = _deform_axes(group)
        attributes = frozenset(a for a in primitive.attributes if a in ATTRIBUTE_DEFINES)
        mode = None
        if group.tessellated:  # posed on the CPU; drawn alone, as the GPU's patches or the CPU's triangles
            attributes = tessellated_attributes(primitive)
            deform = {"instanced": False}
            if gpu_patches:
                deform["patches"] = self.subdivisions.tables(primitive).tessellation.table.end_caps
                mode = "patches"
            else:
                attributes -= {"TANGENT"}
                mode = "tessellated"
        textures = []
        for slot in surface.textures:
            ref = material.textures.get(slot.name)
            if ref is None:
                continue
            if slot.name == DISPLACEMENT_SLOT and not group.tessellated:
                warnings.warn(f"material {material.name!r} has a displacement map, which moves tessellated "
                              f"subdivision surfaces only; primitive {primitive.name!r} is drawn undisplaced",
                              RenderWarning, stacklevel=5)
                continue
            if slot.kind == "2d" and f"TEXCOORD_{ref.texcoord}" not in primitive.attributes:
                warnings.warn(f"material {material.name!r} samples {slot.name} with TEXCOORD_{ref.texcoord}, "
                              "which the primitive lacks; the slot is drawn empty", RenderWarning, stacklevel=5)
                continue
            textures.append((slot.name, int(ref.texcoord)))
        if kind == "capture":  # every vertex a point, as the other passes deform and place it
            variant = Variant("capture", None, attributes, layout.slot_count, (), **deform)
            program = self.variants.program(variant, None, None)
            state = self._pipeline(depth_test=False, depth_write=False, cull="none")
            program_id = self._program_ids.setdefault(id(program), len(self._program_ids))
            return _GroupState(variant, None, None, program, program_id, state, [], (), mode="points")
        if kind == "depth":
            masked = material.alpha_mode != "opaque"  # blended casters cast where alpha reaches the cutoff
            shape = attributes & RIBBON_ATTRIBUTES if "_RIBBON" in attributes else frozenset()
            if group.tessellated:  # the surface's own attributes (and its displacement map) in every pass
                shape = attributes
            displaced = tuple(t for t in textures if t[0] == DISPLACEMENT_SLOT and group.tessellated)
            variant = Variant("depth", surface.name if masked else None, attributes if masked else shape,
                              layout.slot_count, tuple(textures) if masked else displaced,
                              "mask" if masked else "opaque", **deform)
            state = self._pipeline(cull="none", polygon_offset=SHADOW_POLYGON_OFFSET, color_mask=(False,) * 4)
            program = self.variants.program(variant, surface if masked else None, layout)
        else:
            blended = material.alpha_mode == "blend"
            variant = Variant(kind, surface.name, attributes, layout.slot_count, tuple(textures),
                              material.alpha_mode, material.double_sided, lights if surface.lit else (),
                              shadows if surface.lit else 0, masks if surface.lit else 0,
                              environment=environment and surface.lit, **deform)
            state = self._pipeline(cull="none" if material.double_sided else surface.cull,
                                   blend="weighted" if kind == "oit" else surface.blend if blended else "opaque",
                                   depth_write=surface.depth_write and not blended, depth_test=surface.depth_test,
                                   polygon_offset=surface.polygon_offset, front_face="cw" if group.mirrored else "ccw",
                                   srgb_write=srgb)
            program = self.variants.program(variant, surface, layout)
        bound = [(f"u_{name}", name) for name, _ in variant.textures if program.has(f"u_{name}")]
        program_id = self._program_ids.setdefault(id(program), len(self._program_ids))
        frame_textures = tuple(name for name in (*FRAME_TEXTURES, *TABLES) if program.has(name))
        return _GroupState(variant, surface if variant.surface else None,
                           layout if variant.surface or variant.displaced else None, program, program_id, state, bound,
                           frame_textures, mode)

    def _single_form(self, st: _GroupState) -> _GroupState:
        """The group state for batches of one instance, made when first needed."""
        variant = replace(st.variant, instanced=False)
        program = self.variants.program(variant, st.surface, st.layout)
        st.single = _GroupState(variant, st.surface, st.layout, program,
                                self._program_ids.setdefault(id(program), len(self._program_ids)), st.state,
                                st.textures, st.frame_textures, st.mode)
        return st.single

    def _pipeline(self, **fields) -> PipelineState:
        """One pipeline state object per distinct state, so the state cache compares by identity."""
        key = tuple(sorted(fields.items()))
        state = self._pipeline_states.get(key)
        if state is None:
            state = self._pipeline_states[key] = PipelineState(**fields)
        return state

    def _measure(self, name: str):
        # Timer queries cannot nest: scene redraws inside a post pass count towards it.
        if self._timers is None or self._timers.active is not None:
            return nullcontext()
        return self._timers.measure(name)


def _even(count: int) -> int:
    return count + count % 2


def _deform_axes(group) -> dict:
    """The vertex-feature axes of a group's variants: its morph targets (held
    in an even count of Deform block slots) and what they move, and its
    skin's influences per vertex."""
    node, primitive = group.deformer, group.primitive
    if node is None:
        return {}
    axes = {}
    if primitive.targets:
        axes.update(morph_targets=_even(len(primitive.targets)), morph_attributes=morph_attributes(primitive))
    if node.skin is not None:
        names = primitive.attributes
        if "JOINTS_0" not in names or "WEIGHTS_0" not in names:
            raise ConfigError(f"node {node.name!r} has a skin, but primitive {primitive.name!r} has no JOINTS_0 "
                              "and WEIGHTS_0", hint="give the primitive its joints and weights, or the node no skin")
        axes["skin_influences"] = 8 if "JOINTS_1" in names and "WEIGHTS_1" in names else 4
    return axes


def _inside(view_projection: np.ndarray, outer: np.ndarray) -> bool:
    """Whether the frustum of ``view_projection`` lies inside that of
    ``outer`` (so culling against it may start from what ``outer`` kept)."""
    corners = np.c_[_CUBE, np.ones(8)] @ np.linalg.inv(view_projection).T
    if np.any(corners[:, 3] <= 1e-12):
        return False  # a corner at infinity
    points = corners[:, :3] / corners[:, 3:4]
    planes = frustum_planes(outer)
    distance = points @ planes[:, :3].T + planes[:, 3]
    scale = max(1.0, float(np.abs(points).max()))
    return bool(np.all(distance >= -1e-6 * scale))
