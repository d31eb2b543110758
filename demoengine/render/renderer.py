"""The renderer: the only part of the engine that issues draws.

One frame: update world transforms; cull every drawable's world box against
the view frustum in one vectorized test; sort the visible draws (opaque by
pass, program, material and primitive, then front to back; blended back to
front); group runs of the same (primitive, material) into instanced
batches; draw a shadow map per shadow-casting light; draw the scene in
linear HDR, multisampled; resolve and encode to sRGB into the target.
"""

from __future__ import annotations

import time
import warnings
import weakref
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..geometry.bounds import transform_boxes
from ..gpu import Buffer, Device, GpuTimers, PipelineState, RenderTarget
from ..scene import Material, Scene
from ..scene.versioned import last_change
from .culling import boxes_in_frustum, frustum_planes
from .effects import RenderWarning, get_effect
from .post import PostChain
from .queue import PASS_BLEND, BatchPlan, DrawList, build_draw_list, plan_batches, sort_draws
from .resources import GpuResources
from .shadow_fit import directional_shadow_matrix, spot_shadow_matrix, view_slice_corners
from .uniforms import MAX_LIGHTS, MAX_SHADOWS, pack_frame, pack_lights
from .view import View

_MAT4_BYTES = 64
_SHADOW_STATE = PipelineState(cull="none", polygon_offset=(2.0, 4.0), color_mask=(False,) * 4)


@dataclass
class FrameStats:
    """What one frame did. Counts cover every pass (shadow maps included)
    unless named otherwise; ``cpu_ms`` has the stages transforms, culling,
    sorting, batching (shadow-map fitting and culling, batch plans, the
    instance upload) and submission; ``gpu_ms`` has the passes shadows,
    scene and post, when the renderer times them."""

    objects: int = 0
    visible: int = 0
    culled: int = 0
    draws: int = 0
    instances: int = 0
    triangles: int = 0
    shadow_maps: int = 0
    state_changes: int = 0
    program_binds: int = 0
    texture_binds: int = 0
    cpu_ms: dict = field(default_factory=dict)
    gpu_ms: dict = field(default_factory=dict)


@dataclass
class _ShadowJob:
    light: object
    matrix: np.ndarray
    normal_offset: float
    perspective: bool
    draws: np.ndarray
    plan: BatchPlan | None = None


class Renderer:
    """Draws views of scenes on one device.

    ``timing=True`` measures each pass's GPU time (waiting for the GPU at the
    end of the frame to read it), reported in :attr:`FrameStats.gpu_ms`.
    """

    def __init__(self, device: Device, *, timing: bool = False):
        self.device = device
        self.timing = timing
        self.resources = GpuResources(device)
        caps = device.capabilities
        self.instance_capacity = max(1, min(1024, caps.max_uniform_block_size // _MAT4_BYTES))
        self._slot_alignment = max(1, caps.uniform_buffer_offset_alignment // _MAT4_BYTES)
        self.default_material = Material("pbr", {"metallic": 0.0, "roughness": 0.6}, name="default")
        self._draw_lists: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._program_ids: dict[int, int] = {}
        self._frame_block = Buffer(device, size=256, dynamic=True, label="frame-block")
        self._lights_block = Buffer(device, size=4096, dynamic=True, label="lights-block")
        self._instances = Buffer(device, size=_MAT4_BYTES * self.instance_capacity * 2, dynamic=True,
                                 label="instances")
        self._bindings = {name: device.state.block_binding(name) for name in ("Frame", "Lights", "Instances")}
        self._depth_program = device.programs.get(vertex="render/depth.vert.glsl",
                                                  defines={"INSTANCE_CAPACITY": self.instance_capacity})
        self.post = PostChain(device)
        self._hdr: RenderTarget | None = None
        self._shadow_targets: dict[tuple[int, int], RenderTarget] = {}
        self._timers = GpuTimers(device) if timing else None

    # -- public -------------------------------------------------------------------
    def render(self, view: View, target: RenderTarget) -> FrameStats:
        """Draw ``view`` into ``target`` (8-bit colour): the scene in linear HDR,
        the view's post-processing passes, the sRGB encoding."""
        viewport = view.viewport or (0, 0, target.width, target.height)
        width, height = int(viewport[2]), int(viewport[3])
        if width < 1 or height < 1:
            raise ConfigError(f"viewport {viewport} has no area")
        stats = self.render_hdr(view, (width, height))
        clock = time.perf_counter()
        with self._measure("post"):
            self.post.run(self, view, self._hdr, target, tuple(int(v) for v in viewport))
        stats.cpu_ms["post"] = (time.perf_counter() - clock) * 1e3
        if self._timers is not None:
            stats.gpu_ms = self._timers.milliseconds()
        return stats

    def render_hdr(self, view: View, size: tuple[int, int], *, target: RenderTarget | None = None,
                   view_matrix: np.ndarray | None = None, projection: np.ndarray | None = None,
                   clear: tuple[float, float, float, float] | None = None) -> FrameStats:
        """Draw the scene in linear HDR into ``target`` (rgba16f colour and a
        depth texture, multisampled or not; the renderer's own when None),
        resolved. ``view_matrix`` and ``projection`` replace the camera's (for
        lens sampling, depth layers); ``clear`` is the colour and alpha where
        no surface is drawn (None: the view's background, alpha 1)."""
        stats = FrameStats()
        state = self.device.state
        changes0, textures0 = state.changes, state.texture_binds
        clock = time.perf_counter()
        scene = view.scene

        scene.update()
        draw_list, light_nodes = self._draw_list(scene)
        self.resources.collect()  # after the draw list, which may have held the last references
        clock = self._lap(stats, "transforms", clock)

        width, height = int(size[0]), int(size[1])
        camera_world = np.asarray(view.camera.world_matrix, dtype=np.float64)
        if view_matrix is None:
            view_matrix = np.linalg.inv(camera_world)
        else:
            view_matrix = np.asarray(view_matrix, dtype=np.float64)
            camera_world = np.linalg.inv(view_matrix)
        if projection is None:
            projection = view.camera.camera.projection_matrix(width / height)
        projection = np.asarray(projection, dtype=np.float64)
        models, lows, highs, alive, in_view = self._visible(view, draw_list, projection @ view_matrix)
        stats.objects = draw_list.count
        stats.visible = int(in_view.sum())
        stats.culled = int(alive.sum()) - stats.visible
        clock = self._lap(stats, "culling", clock)

        self._resolve_groups(draw_list)
        visible = np.flatnonzero(in_view)
        groups = draw_list.group_index[visible]
        keys = self._group_keys(draw_list)
        centres = (lows[visible] + highs[visible]) * 0.5
        depth = -(centres @ view_matrix[2, :3] + view_matrix[2, 3])
        order = visible[sort_draws(keys[0][groups], keys[1][groups], keys[2][groups], keys[3][groups], depth)]
        clock = self._lap(stats, "sorting", clock)

        lights, jobs = self._lights(view, scene, light_nodes, draw_list, lows, highs, alive,
                                    view_matrix, projection)
        slot = 0
        for job in jobs:
            job.plan = self._plan(draw_list, job.draws, slot)
            slot = job.plan.end_slot
        main_plan = self._plan(draw_list, order, slot)
        self._write_instances(models, [(job.draws, job.plan) for job in jobs] + [(order, main_plan)],
                              main_plan.end_slot)
        clock = self._lap(stats, "batching", clock)

        shadow_maps = self._draw_shadows(draw_list, jobs, stats)
        if target is None:
            target = self._hdr = self.hdr_target_like((width, height), view.msaa, reuse=self._hdr)
        self._draw_scene(view, draw_list, camera_world, view_matrix, projection, lights, jobs, shadow_maps,
                         main_plan, target, clear or (*view.background, 1.0), stats)
        stats.shadow_maps = len(jobs)
        stats.state_changes = state.changes - changes0
        stats.texture_binds = state.texture_binds - textures0
        self._lap(stats, "submission", clock)
        return stats

    def depth_range(self, view: View, aspect: float) -> tuple[float, float] | None:
        """The nearest and farthest distance in front of the camera (metres
        along its view axis) that the bounding boxes of the drawables in view
        reach, clamped to the camera's near and far; None when nothing is in
        view. Depth layers and lens effects use it to bound their work."""
        scene = view.scene
        scene.update()
        draw_list, _ = self._draw_list(scene)
        camera = view.camera.camera
        view_matrix = np.linalg.inv(np.asarray(view.camera.world_matrix, dtype=np.float64))
        projection = np.asarray(camera.projection_matrix(aspect), dtype=np.float64)
        _, lows, highs, _, in_view = self._visible(view, draw_list, projection @ view_matrix)
        if not in_view.any():
            return None
        lows, highs = lows[in_view], highs[in_view]
        corners = np.stack([np.where(np.array(bits, bool), highs, lows)
                            for bits in np.ndindex(2, 2, 2)], axis=1)  # (boxes, 8, 3)
        depths = -(corners @ view_matrix[2, :3] + view_matrix[2, 3])
        far = camera.far if camera.far is not None else np.inf
        return (float(np.clip(depths.min(), camera.near, far)), float(np.clip(depths.max(), camera.near, far)))

    def render_image(self, view: View, size: tuple[int, int]) -> np.ndarray:
        """Draw ``view`` at ``size`` (width, height) and return (rows, columns, 4) uint8 sRGB."""
        target = RenderTarget(self.device, size, color=("rgba8",), depth=None, label="image")
        try:
            self.render(view, target)
            return target.read()
        finally:
            target.release()

    @property
    def hdr_target(self) -> RenderTarget | None:
        """The linear HDR colour and depth of the last frame (resolved)."""
        return self._hdr

    def hdr_target_like(self, size: tuple[int, int], samples: int = 0, *,
                        reuse: RenderTarget | None = None) -> RenderTarget:
        """An HDR target (rgba16f colour, depth texture) like the renderer's
        own, with ``samples`` capped by the device: ``reuse`` resized when its
        sample count matches, else a new one (``reuse`` is released)."""
        samples = min(samples, self.device.capabilities.max_samples)
        if reuse is not None and reuse.samples == samples:
            reuse.resize(size)
            return reuse
        if reuse is not None:
            reuse.release()
        return RenderTarget(self.device, size, color=("rgba16f",), depth="depth24", samples=samples, label="hdr")

    def release(self) -> None:
        """Free the renderer's GPU objects (programs stay in the device's cache)."""
        for resource in (self._frame_block, self._lights_block, self._instances, self.post, self.resources):
            resource.release()
        for target in [self._hdr, *self._shadow_targets.values()]:
            if target is not None:
                target.release()

    # -- frame stages ---------------------------------------------------------------
    @staticmethod
    def _lap(stats: FrameStats, stage: str, since: float) -> float:
        now = time.perf_counter()
        stats.cpu_ms[stage] = (now - since) * 1e3
        return now

    def _draw_list(self, scene: Scene) -> tuple[DrawList, list]:
        """The scene's drawables and light nodes, rebuilt when its structure or content changed."""
        versions = (scene.structure_version, scene.content_version)
        cached = self._draw_lists.get(scene)
        if cached is not None and cached[0] == versions:
            return cached[1], cached[2]
        draw_list = build_draw_list(scene, self.default_material)
        light_nodes = [n for n in scene.nodes if n.light is not None]
        self._draw_lists[scene] = (versions, draw_list, light_nodes)
        return draw_list, light_nodes

    def _visible(self, view: View, draw_list: DrawList, view_projection: np.ndarray):
        """World matrices and boxes of the drawables, which are alive (visible,
        on the view's layers) and which of those the frustum keeps."""
        scene = view.scene
        models = scene.world[draw_list.node_index]
        lows, highs = self._world_boxes(draw_list, models, scene.transform_version)
        node_index = draw_list.node_index
        alive = scene.visible[node_index] & ((scene.layers[node_index] & view.layers) != 0)
        in_view = alive & boxes_in_frustum(frustum_planes(view_projection), lows, highs)
        return models, lows, highs, alive, in_view

    @staticmethod
    def _world_boxes(draw_list: DrawList, models: np.ndarray, transform_version: int):
        """World boxes of every drawable, recomputed only when something moved."""
        cached = draw_list.world_boxes
        if cached is None or cached[0] != transform_version:
            cached = draw_list.world_boxes = (transform_version,
                                              *transform_boxes(models, draw_list.lows, draw_list.highs))
        return cached[1], cached[2]

    def _resolve_groups(self, draw_list: DrawList) -> None:
        """Pick each group's program and state from its effect's declaration,
        again whenever its material or primitive changed."""
        if draw_list.resolved_at == last_change():
            return
        draw_list.resolved_at = last_change()
        for group in draw_list.groups:
            version = (group.material.version, group.primitive.version)
            if group.resolved_version == version:
                continue
            material, primitive = group.material, group.primitive
            effect = get_effect(material.effect)
            effect.check_material(material)
            defines = effect.defines(material, primitive.attributes)
            defines["INSTANCE_CAPACITY"] = self.instance_capacity
            group.program = self.device.programs.get(vertex=effect.vertex, fragment=effect.fragment,
                                                     defines=defines)
            group.program_id = self._program_ids.setdefault(id(group.program), len(self._program_ids))
            blended = group.pass_index == PASS_BLEND
            group.state = PipelineState(cull="none" if material.double_sided else "back",
                                        blend="alpha" if blended else "opaque", depth_write=not blended)
            group.effect = effect
            group.textures = [(slot.uniform, slot.name) for slot in effect.textures if defines.get(slot.define)]
            group.scene_draw = group.shadow_draw = None  # made when first drawn
            group.triangles = primitive.triangle_count
            group.resolved_version = version
            draw_list.keys = None

    @staticmethod
    def _group_keys(draw_list: DrawList) -> tuple[np.ndarray, ...]:
        """Per-group sort keys (pass, program, material, primitive), rebuilt after groups resolve."""
        if draw_list.keys is None:
            g = draw_list.groups
            draw_list.keys = (np.array([x.pass_index for x in g], dtype=np.int64),
                              np.array([x.program_id for x in g], dtype=np.int64),
                              np.array([x.material_id for x in g], dtype=np.int64),
                              np.array([x.primitive_id for x in g], dtype=np.int64))
        return draw_list.keys

    def _lights(self, view, scene, light_nodes, draw_list, lows, highs, alive, view_matrix, projection):
        """The frame's lights and a shadow job for each that casts shadows."""
        visible = scene.visible
        active = [n for n in light_nodes if visible[n._index]]
        if len(active) > MAX_LIGHTS:
            warnings.warn(f"the scene has {len(active)} lights; the first {MAX_LIGHTS} are used",
                          RenderWarning, stacklevel=3)
            active = active[:MAX_LIGHTS]
        lights, jobs = [], []
        casters = caster_box = None
        if view.shadows.enabled and any(n.light.cast_shadows for n in active):
            casters = alive & draw_list.casts_shadows
            if casters.any():
                caster_box = (lows[casters].min(axis=0), highs[casters].max(axis=0))
        for node in active:
            light = node.light
            light.validate()
            matrix = node.world_matrix.astype(np.float64)
            position = matrix[:3, 3]
            direction = -matrix[:3, 2] / np.linalg.norm(matrix[:3, 2])
            slot = -1
            if light.cast_shadows and view.shadows.enabled and caster_box is not None:
                if len(jobs) == MAX_SHADOWS:
                    warnings.warn(f"more than {MAX_SHADOWS} lights cast shadows; light {node.name!r} "
                                  "lights without them", RenderWarning, stacklevel=3)
                else:
                    job = self._shadow_job(light, position, direction, view, view_matrix, projection,
                                           caster_box, casters, lows, highs)
                    slot = len(jobs)
                    jobs.append(job)
            lights.append((light, position, direction, slot))
        return lights, jobs

    def _shadow_job(self, light, position, direction, view, view_matrix, projection, caster_box, casters,
                    lows, highs) -> _ShadowJob:
        size = light.shadow.map_size
        if light.kind == "directional":
            receivers = view_slice_corners(view_matrix, projection, view.shadows.distance)
            matrix, texel = directional_shadow_matrix(direction, receivers, caster_box, size, view.shadows.stable)
            perspective = False
        else:
            corners = caster_box[0] + (caster_box[1] - caster_box[0]) * np.array(
                [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
            farthest = float(np.max(np.linalg.norm(corners - position, axis=1)))
            far = min(light.range, farthest) if light.range else farthest
            matrix, texel = spot_shadow_matrix(position, direction, light.outer_cone_angle,
                                               max(far * 1e-3, 0.01), far, size)
            perspective = True
        in_light = casters & boxes_in_frustum(frustum_planes(matrix), lows, highs)
        draws = np.flatnonzero(in_light)
        return _ShadowJob(light, matrix, light.shadow.normal_bias * texel, perspective, draws)

    def _plan(self, draw_list: DrawList, draws: np.ndarray, first_slot: int) -> BatchPlan:
        return plan_batches(draw_list.group_index[draws], self.instance_capacity, self._slot_alignment, first_slot)

    def _write_instances(self, models: np.ndarray, passes, slot_count: int) -> None:
        """One upload of every pass's model matrices (column-major), each at its
        batch's slot; the padding after the last slot keeps a whole block bindable."""
        data = np.zeros((slot_count + self.instance_capacity, 4, 4), dtype=np.float32)
        for draws, plan in passes:
            data[plan.draw_slots] = models[draws].transpose(0, 2, 1)
        payload = data.tobytes()
        self._instances.orphan(max(len(payload), self._instances.size))
        self._instances.write(payload)

    def _submit(self, draw_list: DrawList, plan: BatchPlan, shadow: bool, stats: FrameStats, use_group=None):
        """Issue a plan's batches; ``use_group`` binds a group's program and
        material when either differs from the last group's."""
        groups = draw_list.groups
        bind = self._instances.uniform_block_binder()
        binding = self._bindings["Instances"]
        block = self.instance_capacity * _MAT4_BYTES
        previous = program = material = draw = None
        for g, slot, count in zip(plan.group.tolist(), plan.slot.tolist(), plan.count.tolist()):
            group = groups[g]
            if group is not previous:
                previous = group
                if use_group is not None and (group.program is not program or group.material is not material):
                    program, material = group.program, group.material
                    use_group(group)
                draw = (group.shadow_draw if shadow else group.scene_draw) or self._prepare_draw(group, shadow)
            bind(binding, slot * _MAT4_BYTES, block)
            draw(count)
        triangles = np.array([g.triangles for g in groups], dtype=np.int64)
        stats.draws += len(plan.count)
        stats.instances += int(plan.count.sum())
        stats.triangles += int((triangles[plan.group] * plan.count).sum())

    def _prepare_draw(self, group, shadow: bool):
        """The group's draw function for the scene or the shadow pass, made when first drawn."""
        program = self._depth_program if shadow else group.program
        draw = self.resources.vertex_array(program, group.primitive).prepare(group.primitive.mode)
        if shadow:
            group.shadow_draw = draw
        else:
            group.scene_draw = draw
        return draw

    def _draw_shadows(self, draw_list: DrawList, jobs, stats: FrameStats) -> list:
        maps = []
        state = self.device.state
        with self._measure("shadows"):
            for slot, job in enumerate(jobs):
                size = job.light.shadow.map_size
                target = self._shadow_targets.get((slot, size))
                if target is None:
                    target = RenderTarget(self.device, (size, size), color=(), depth="depth24",
                                          label=f"shadow{slot}")
                    target.depth_texture.set_sampling(compare="<=", mipmap=None, wrap="clamp")
                    self._shadow_targets[(slot, size)] = target
                target.clear(depth=1.0)
                state.apply(_SHADOW_STATE)
                self._depth_program.set("u_light_view_projection", job.matrix)
                stats.program_binds += 1
                self._submit(draw_list, job.plan, True, stats)
                maps.append(target.depth_texture)
        return maps

    def _draw_scene(self, view, draw_list, camera_world, view_matrix, projection, lights, jobs, shadow_maps,
                    plan, hdr: RenderTarget, clear, stats: FrameStats) -> None:
        ambient = view.ambient
        self._frame_block.write(pack_frame(view_matrix, projection, camera_world[:3, 3], view.exposure,
                                           ambient.sky_color, ambient.ground_color, view.time, hdr.size))
        self._lights_block.write(pack_lights(lights, [(j.matrix, j.light, j.normal_offset, j.perspective)
                                                      for j in jobs]))
        self._frame_block.bind_to_uniform_block(self._bindings["Frame"])
        self._lights_block.bind_to_uniform_block(self._bindings["Lights"])
        state = self.device.state
        resources = self.resources
        shadows = [shadow_maps[s] if s < len(shadow_maps) else resources.unused_shadow_map
                   for s in range(MAX_SHADOWS)]
        programs = set()
        current = [None]

        def use_group(group):
            program, material = group.program, group.material
            if program is not current[0]:
                current[0] = program
                stats.program_binds += 1
            if program not in programs:  # first use this frame: the frame's shadow maps
                programs.add(program)
                if group.effect.lit:
                    for slot, shadow in enumerate(shadows):
                        program.bind_texture("u_shadow_maps", shadow, index=slot)
            state.apply(group.state)
            program.update(group.effect.uniform_values(material), skip_missing=True)
            refs = material.textures
            for uniform, slot_name in group.textures:
                ref = refs[slot_name]
                program.bind_texture(uniform, resources.texture(ref.texture), resources.sampler(ref.sampler))

        with self._measure("scene"):
            hdr.clear(color=clear)
            self._submit(draw_list, plan, False, stats, use_group)
        hdr.resolve()

    def _measure(self, name: str):
        # A scene drawn again inside a post pass (depth layers, lens samples)
        # counts towards that pass: timer queries cannot nest.
        if self._timers is None or self._timers.active is not None:
            return nullcontext()
        return self._timers.measure(name)
