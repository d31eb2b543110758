"""The renderer: the frame's stages in order, over the modules that do them.

A frame is prepared once (Filament's split): world rows of moved nodes,
what the camera sees (one vectorized frustum test), the deformation
(render/deformation.py), the subdivision surfaces' tessellation, the
lights and every shadow map (render/shadows.py), drawn once. Then passes
run over it (render/passes.py executes each, of a kind in
render/pass_kinds.py): the main colour pass and the order-independent
one, and any scene redraws a post effect asks for (another projection, a
lens offset), which reuse the frame's shadows. A plain view (no post
effects, an sRGB target) is drawn straight into the target, pre-exposed
and encoded by the target; otherwise into a linear HDR target from the
renderer's target pool (render/targets.py) that the post chain reads.
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..gpu import Buffer, Device, FullscreenPass, GpuTimers, RenderTarget
from ..scene import Material, Scene
from .culling import cull, frustum_planes
from .deformation import DeformationUploads
from .draws import DrawList
from .merging import VERTEX_BUDGET, visible_members
from .capture import capture
from .frame import Frame, FrameStats, ScenePass
from .passes import PassExecutor
from .post import PostChain, PostContext
from .resources import GpuResources
from .shadows import CUBE_CORNERS, ShadowMaps, frame_lights
from .subdivision import SubdivisionDraws
from .environment import EnvironmentCache, pack_environment
from .tables import LookupTables
from .targets import TargetPool, TargetSpec
from .uniforms import pack_frame, pack_lights
from .variants import ProgramVariants
from .view import View

#: The full-screen pass that lays weighted blended transparency over the frame.
OIT_RESOLVE = "render/oit_resolve.frag.glsl"
#: Accumulation targets kept, one per target drawn into (the frame's, and a post pass's redraws').
OIT_TARGETS_KEPT = 4
#: Weighted blended transparency's sums, 32-bit (see Renderer._draw_order_independent).
OIT_SPEC = TargetSpec(color=("rgba32f", "r32f"), depth=None)


class Renderer:
    """Draws views of scenes on one device.

    ``timing=True`` measures each pass's GPU time (waiting for the GPU at the
    end of the frame to read it), reported in :attr:`FrameStats.gpu_ms`;
    :attr:`last_stats` keeps the statistics of the last frame.
    ``merge_budget``: the vertices each scene's static chunks may hold
    (render/merging.py: what does not move is merged into few draws; 0:
    nothing is merged). ``cull_members``: whether the camera's passes draw
    only the chunks' members in view (each chunk one indirect multi-draw),
    which costs the CPU a test of every member's box a frame and spares
    the vertex stage the rest; None: on a software rasterizer, whose
    vertex stage runs on one core, not on a GPU, which draws a whole chunk
    sooner than the CPU culls it.
    """

    def __init__(self, device: Device, *, timing: bool = False, merge_budget: int = VERTEX_BUDGET,
                 cull_members: bool | None = None):
        self.device = device
        self.timing = timing
        if merge_budget < 0:
            raise ConfigError(f"merge_budget {merge_budget} is negative", hint="0 merges nothing")
        self.merge_budget = int(merge_budget)
        self.cull_members = device.capabilities.is_software if cull_members is None else bool(cull_members)
        self.resources = GpuResources(device)
        self.variants = ProgramVariants(device)
        alignment = max(16, device.capabilities.uniform_buffer_offset_alignment)
        self.default_material = Material("pbr", name="default")  # glTF's: white, metallic 1, roughness 1
        self._lights_block = Buffer(device, size=len(pack_lights([], [])), dynamic=True, label="lights-block")
        self._bindings = {name: device.state.block_binding(name)
                          for name in ("Frame", "Lights", "Instances", "SurfaceParams", "Deform")}
        self.environments = EnvironmentCache(device)
        self.tables = LookupTables(device)
        self.subdivisions = SubdivisionDraws(device)
        self.deformations = DeformationUploads(device, self.resources, alignment, self._bindings["Deform"])
        self.passes = PassExecutor(device, self.resources, self.variants, self.subdivisions, self.tables,
                                   self.deformations, alignment, self._bindings)
        self.targets = TargetPool(device)
        self.shadow_maps = ShadowMaps(device)  # kept while what they were drawn from is unchanged
        self.post = PostChain(device, self.targets)
        self._hdr: RenderTarget | None = None
        self._image_target: RenderTarget | None = None
        self._oit_resolve: FullscreenPass | None = None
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
        changes, textures, uploaded = state.changes, state.texture_binds, self.device.uploaded_bytes
        frame = self.prepare(view, size)
        samples = self.samples_of(view)
        clock = time.perf_counter()
        if not view.post and target.is_srgb and target.depth_format is not None and target.samples == samples:
            target.set_viewport(viewport)
            self._draw_scene(frame, target, ScenePass(), srgb=True, viewport=viewport)
            target.set_viewport(None)
            frame.stats.cpu_ms["scene"] = (time.perf_counter() - clock) * 1e3
        else:
            hdr = self._hdr = self.targets.get(("hdr",), size, _hdr_spec(samples), label="hdr")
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
        stats.uploaded_bytes = self.device.uploaded_bytes - uploaded
        if self._timers is not None:
            stats.gpu_ms = self._timers.milliseconds()
        self.last_stats = stats
        return stats

    def post_context(self, frame: Frame, hdr: RenderTarget) -> PostContext:
        """What the post passes of ``frame`` get: the frame, its HDR target, the chain, a redraw of the
        frame's scene, and HDR targets at its samples per pixel to draw it into, from the target pool."""
        spec = _hdr_spec(self.samples_of(frame.view))
        return PostContext(frame, hdr, self.post,
                           redraw=lambda target, scene_pass: self.draw_scene(frame, target, scene_pass),
                           scene_target=lambda key, size: self.targets.get(("scene", key), size, spec,
                                                                           label="scene-redraw"))

    def render_image(self, view: View, size: tuple[int, int]) -> np.ndarray:
        """Draw ``view`` at ``size`` (width, height) and return (rows, columns, 4)
        uint8 sRGB, top row first. The target is kept for the next call."""
        spec = TargetSpec(("srgba8",), "depth24", self.samples_of(view))
        target = self._image_target = self.targets.get(("image",), size, spec, label="image")
        self.render(view, target)
        return target.read()

    def warm(self, views, like: RenderTarget, size: tuple[int, int] = (64, 36)) -> int:
        """Make what frames of ``views`` drawn into targets ``like`` this one need before the first is
        shown: every program variant their passes select (compiled), their geometry, textures and
        tables uploaded, their environments baked, by drawing each once (its viewport aside) into a
        small target of ``size`` with ``like``'s formats and samples, let go after. ``views`` is
        drawn as it yields them, so a generator may pose one scene for each (``demo.view_at``). Views at several
        times of a timeline catch the variants a later moment selects (a material whose feature
        turns on), which would otherwise stall that frame to compile. Returns the programs it
        compiled."""
        before = self.device.programs.misses
        target = RenderTarget(self.device, size, like.color_formats, like.depth_format, samples=like.samples,
                              label="warm")
        try:
            for view in views:
                self.render(replace(view, viewport=None), target)
            self.device.finish()
        finally:
            target.release()
        return self.device.programs.misses - before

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

        def draw(size):
            none = np.zeros(draw_list.count, dtype=bool)
            frame = Frame(None, size, draw_list, np.eye(4), np.eye(4), np.eye(4), none, none, [], [], FrameStats(),
                          self.deformations.prepare(draw_list))
            block = pack_frame(np.eye(4), np.eye(4), np.zeros(3), 1.0, (0, 0, 0), (0, 0, 0), 0.0, size)
            self.passes.execute(frame, "capture", np.array([row]), np.zeros(1), block, srgb=False)

        attachments = capture(self.device, node.mesh.primitives[primitive].vertex_count, 3, draw)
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

    def hdr_target_like(self, size: tuple[int, int], samples: int = 0) -> RenderTarget:
        """A new HDR target (rgba16f colour, depth texture) like the renderer's own, with ``samples``
        capped by the device, for the caller to draw frames into and release."""
        spec = _hdr_spec(self.device.capabilities.usable_samples(samples))
        return RenderTarget(self.device, size, color=spec.color, depth=spec.depth, samples=spec.samples, label="hdr")

    def release(self) -> None:
        """Free the renderer's GPU objects (programs stay in the device's cache)."""
        for resource in (self._lights_block, self.passes, self.deformations, self.post, self.targets,
                         self.resources, self.environments, self.tables, self.subdivisions):
            resource.release()
        if self._oit_resolve is not None:
            self._oit_resolve.release()
        self._hdr = self._image_target = None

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
        alive = draw_list.alive(scene, view.layers)
        planes = frustum_planes(projection @ view_matrix)
        visible = cull(planes, draw_list.world_lows, draw_list.world_highs, alive)
        members = visible_members(planes, draw_list, visible) if self.cull_members and draw_list.merges.chunks else {}
        stats.objects = draw_list.node_rows
        stats.merged = draw_list.merges.merged
        stats.visible = int(visible.sum())
        stats.culled = int(alive.sum()) - stats.visible
        clock = self._lap(stats, "culling", clock)
        deformation = self.deformations.prepare(draw_list)
        clock = self._lap(stats, "deform", clock)
        tessellated = self.subdivisions.prepare(view, draw_list, np.flatnonzero(alive & draw_list.tessellated),
                                                projection @ view_matrix, size[1])
        clock = self._lap(stats, "tessellation", clock)

        lights, shadows = frame_lights(view, scene, light_nodes, draw_list, alive, view_matrix, projection)
        frame = Frame(view, size, draw_list, camera_world, view_matrix, projection, alive, visible, lights, [], stats,
                      deformation, tessellated, members)
        with self._measure("shadows"):
            frame.shadows = [self.shadow_maps.draw(frame, job, slot, self.targets, self.passes.execute)
                             for slot, job in enumerate(shadows)]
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
        draw_list = DrawList(scene, self.default_material, self.merge_budget)
        cached = scene.mirrors[self] = (draw_list, [n for n in scene.nodes if n.light is not None])
        return cached

    # -- passes -------------------------------------------------------------------------------
    def _draw_scene(self, frame: Frame, target: RenderTarget, scene_pass: ScenePass, *, srgb: bool,
                    viewport=None) -> None:
        """One colour pass over the frame into ``target`` (pre-exposed linear;
        encoded by the target when ``srgb``), and the order-independent pass over it."""
        view = frame.view
        view_matrix = frame.view_matrix if scene_pass.view_matrix is None else \
            np.asarray(scene_pass.view_matrix, dtype=np.float64)
        projection = frame.projection if scene_pass.projection is None else \
            np.asarray(scene_pass.projection, dtype=np.float64)
        draws = np.flatnonzero(self._pass_visible(frame, view_matrix, projection))
        draw_list = frame.draw_list
        centres = (draw_list.world_lows[draws] + draw_list.world_highs[draws]) * 0.5
        depth = -(centres @ view_matrix[2, :3] + view_matrix[2, 3])
        background = np.asarray(view.background, dtype=np.float64) * view.exposure
        target.clear(color=scene_pass.clear if scene_pass.clear is not None else (*background, 1.0),
                     viewport=viewport)
        block = pack_frame(view_matrix, projection, np.linalg.inv(view_matrix)[:3, 3], view.exposure,
                           view.ambient.sky_color, view.ambient.ground_color, view.time, frame.size)
        textures = self._frame_textures(frame)
        edges = self.device.lines() if view.wireframe else nullcontext()
        # The camera's own passes draw only the chunks' members it sees; another frustum draws them all.
        members = frame.members if scene_pass.view_matrix is None and scene_pass.projection is None else {}
        with self._measure("scene"), edges:
            self._draw_color(frame, target, draws, depth, block, textures, srgb, members)
        if draw_list.order_independent[draws].any():
            with self._measure("transparency"):
                self._draw_order_independent(frame, target, draws, depth, block, textures, srgb, members)

    def _draw_color(self, frame: Frame, target: RenderTarget, draws: np.ndarray, depth: np.ndarray, block: bytes,
                    textures: dict, srgb: bool, members: dict) -> None:
        """The colour pass; where some draws transmit light (glass: KHR_materials_transmission), in
        three steps: the opaque and masked draws, then the transmitting ones over a mipmapped copy of
        that frame (which they sample refracted and blurred), then the blended ones over both."""
        execute, draw_list = self.passes.execute, frame.draw_list
        if not draw_list.transmitting[draws].any():
            execute(frame, "color", draws, depth, block, srgb=srgb, frame_textures=textures, members=members)
            return
        blended = draw_list.blended[draws]
        execute(frame, "color", draws[~blended], depth[~blended], block, srgb=srgb, frame_textures=textures,
                members=members)
        region = target.viewport  # the view's part of the target (the direct path may draw into a part)
        behind = self.targets.get(("transmission",), region[2:], TargetSpec(target.color_formats[:1], None, 0),
                                  label="transmission")
        target.copy_into(behind, region)
        source = behind.color_textures[0]
        source.build_mipmaps()
        source.set_sampling(wrap="clamp")
        target.use()
        execute(frame, "transmission", draws, depth, block, srgb=srgb,
                frame_textures={**textures, "u_transmission_source": [source]})
        if blended.any():
            execute(frame, "color", draws[blended], depth[blended], block, srgb=srgb, frame_textures=textures)

    @staticmethod
    def _pass_visible(frame: Frame, view_matrix: np.ndarray, projection: np.ndarray) -> np.ndarray:
        """What a scene pass sees: the frame's cull, redone where the pass's frustum is another."""
        if view_matrix is frame.view_matrix and projection is frame.projection:
            return frame.visible
        view_projection = projection @ view_matrix
        candidates = frame.visible if _inside(view_projection, frame.projection @ frame.view_matrix) else frame.alive
        draw_list = frame.draw_list
        return cull(frustum_planes(view_projection), draw_list.world_lows, draw_list.world_highs, candidates)

    def _frame_textures(self, frame: Frame) -> dict:
        """The frame's textures by sampler uniform (shadow maps, light masks, the environment's maps),
        with the Lights block written and bound."""
        environment = frame.view.environment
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
        return textures

    def _draw_order_independent(self, frame: Frame, target: RenderTarget, draws: np.ndarray, depth: np.ndarray,
                                block: bytes, textures: dict, srgb: bool, members: dict) -> None:
        """Weighted blended transparency: the draws accumulate into two float
        targets that test against ``target``'s depth, then one full-screen
        pass lays their weighted mean over ``target``. The sums are 32-bit:
        a hundred strands of weight ~300 (the weight function at a metre)
        and highlights above 1 overflow half floats."""
        accumulation = self.targets.get(("oit", id(target)), target.size,
                                        TargetSpec(OIT_SPEC.color, None, target.samples), depth_of=target, label="oit")
        self.targets.trim("oit", OIT_TARGETS_KEPT)  # a post pass's redraws into its own targets keep theirs
        accumulation.clear(color=(0.0, 0.0, 0.0, 1.0), depth=None)
        accumulation.set_viewport(target.viewport)
        self.passes.execute(frame, "oit", draws, depth, block, srgb=False, frame_textures=textures, members=members)
        accumulation.resolve()
        if self._oit_resolve is None:
            self._oit_resolve = FullscreenPass(self.device, OIT_RESOLVE)
        self._oit_resolve.state = self.passes.pipeline(depth_test=False, depth_write=False, cull="none",
                                                       blend="alpha", srgb_write=srgb)
        self._oit_resolve.draw(target, textures={"u_accumulated": accumulation.color_textures[0],
                                                 "u_weights": accumulation.color_textures[1]})

    def _measure(self, name: str):
        # Timer queries cannot nest: scene redraws inside a post pass count towards it.
        if self._timers is None or self._timers.active is not None:
            return nullcontext()
        return self._timers.measure(name)


def _hdr_spec(samples: int) -> TargetSpec:
    """The renderer's HDR target: rgba16f colour and a depth texture, at ``samples`` per pixel."""
    return TargetSpec(("rgba16f",), "depth24", samples)


def _inside(view_projection: np.ndarray, outer: np.ndarray) -> bool:
    """Whether the frustum of ``view_projection`` lies inside that of
    ``outer`` (so culling against it may start from what ``outer`` kept)."""
    corners = np.c_[CUBE_CORNERS, np.ones(8)] @ np.linalg.inv(view_projection).T
    if np.any(corners[:, 3] <= 1e-12):
        return False  # a corner at infinity
    points = corners[:, :3] / corners[:, 3:4]
    planes = frustum_planes(outer)
    distance = points @ planes[:, :3].T + planes[:, 3]
    scale = max(1.0, float(np.abs(points).max()))
    return bool(np.all(distance >= -1e-6 * scale))
