"""A frame's lights and shadow maps: which lights the frame holds (those
casting shadows first, at most MAX_LIGHTS and MAX_SHADOWS), where each
shadowed light's map looks (fitted to the casters and, for the sun, the
view's slice of receivers), and the maps themselves, drawn once a frame
as depth passes (render/pass_kinds.py's ``depth``) into the renderer's
target pool, and reused by every pass over the frame."""

from __future__ import annotations

import warnings
import weakref

import numpy as np

from .culling import cull, frustum_planes
from .draws import PASS_OPAQUE
from .frame import Frame, ShadowJob
from .resources import RenderWarning
from .shadow_fit import directional_shadow_matrix, spot_shadow_matrix, view_slice_corners
from .targets import TargetPool, TargetSpec
from .uniforms import MAX_LIGHTS, MAX_SHADOWS, pack_frame

CUBE_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
#: A shadow map: depth alone, sampled with comparison.
SHADOW_SPEC = TargetSpec(color=(), depth="depth24", shadow_depth=True)


def frame_lights(view, scene, light_nodes, draw_list, alive, view_matrix, projection):
    """The frame's lights (Light, position, direction, right, mask slot or -1; those with shadow maps
    first) and a :class:`ShadowJob` for each that casts shadows."""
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
                jobs.append(shadow_job(light, entry[1], entry[2], view, view_matrix, projection, caster_box))
                shadowed.append(entry)
                continue
        plain.append(entry)
    ordered, slots = [], 0
    for light, position, direction, right in shadowed + plain:  # masks take slots in the lights' order
        ordered.append((light, position, direction, right, slots if light.mask is not None else -1))
        slots += light.mask is not None
    return ordered, jobs


def shadow_job(light, position, direction, view, view_matrix, projection, caster_box) -> ShadowJob:
    """Where a light's shadow map looks: a directional light's fitted to the view's slice of receivers
    and the casters (``caster_box``, world low and high corners), a spot light's to its cone out to the
    farthest caster (or its range)."""
    size = light.shadow.map_size
    if light.kind == "directional":
        receivers = view_slice_corners(view_matrix, projection, view.shadows.distance)
        matrix, texel = directional_shadow_matrix(direction, receivers, caster_box, size, view.shadows.stable)
        return ShadowJob(light, matrix, light.shadow.normal_bias * texel)
    corners = caster_box[0] + (caster_box[1] - caster_box[0]) * (CUBE_CORNERS * 0.5 + 0.5)
    farthest = float(np.max(np.linalg.norm(corners - position, axis=1)))
    far = min(light.range, farthest) if light.range else farthest
    matrix, texel = spot_shadow_matrix(position, direction, light.outer_cone_angle, max(far * 1e-3, 0.01), far,
                                       size)
    return ShadowJob(light, matrix, light.shadow.normal_bias * texel)


class ShadowMaps:
    """A renderer's shadow maps, drawn into its target pool, one slot a shadowed light; a slot's map is
    kept while what it was drawn from is unchanged (what real-time engines call cached shadow maps): the
    same light at the same matrix, the same casters in its frustum, none of them moved, posed, re-laid
    (static chunks) or given other data, the same groups, and for casters that cut their alpha out the
    same material values. A static scene's lights (the Time Machine's spot) are drawn once; a posed or
    tessellated caster, which moves every frame, draws its map every frame."""

    def __init__(self, device):
        self.device = device
        self._held: dict[int, tuple] = {}  # slot: (draw list, light, target: weak references; what was drawn)

    def draw(self, frame: Frame, job: ShadowJob, slot: int, targets: TargetPool, execute) -> ShadowJob:
        """The job with its map (the pool's target of ``slot``): drawn by :func:`draw_shadow_map`, or
        kept as the slot holds it (``frame.stats.shadow_maps_kept``)."""
        size = job.light.shadow.map_size
        target = targets.get(("shadow", slot), (size, size), SHADOW_SPEC, label=f"shadow{slot}")
        draws = shadow_casters(frame, job)
        contents = _contents(frame, job, draws)
        if contents is not None:  # the pool resizes a target in place; reloaded shaders draw it again
            contents += (size, self.device.programs.generation)
        held = self._held.get(slot)
        if contents is not None and held is not None and held[0]() is frame.draw_list and held[1]() is job.light \
                and held[2]() is target and held[3] == contents:
            frame.stats.shadow_maps_kept += 1
            return ShadowJob(job.light, job.matrix, job.normal_offset, target.depth_texture)
        self._held.pop(slot, None)
        drawn = draw_shadow_map(frame, job, target, draws, execute)
        if contents is not None:
            self._held[slot] = (weakref.ref(frame.draw_list), weakref.ref(job.light), weakref.ref(target), contents)
        return drawn


def _contents(frame: Frame, job: ShadowJob, draws: np.ndarray) -> tuple | None:
    """What a shadow map drawn of ``draws`` now depends on, to compare with what a slot holds; None where a
    caster is posed or tessellated (each frame's own)."""
    draw_list = frame.draw_list
    if draw_list.deformer_of[draws].any() or draw_list.tessellated[draws].any():
        return None
    groups = [draw_list.groups[g] for g in np.unique(draw_list.group_of[draws]).tolist()]
    # Cut-out casters' depth passes read their materials and per-instance values; opaque ones neither.
    cut_out = draws[~draw_list.opaque[draws]]
    return (job.matrix.tobytes(), draws.tobytes(), draw_list.base[draws].tobytes(), draw_list.grouping,
            draw_list.instance_values[cut_out].tobytes(),
            tuple((g.material.version, g.material.data_version) for g in groups if g.pass_index != PASS_OPAQUE),
            tuple(g.primitive.data_version for g in groups))


def shadow_casters(frame: Frame, job: ShadowJob) -> np.ndarray:
    """The rows a shadow map draws: the frame's alive rows in the light's frustum."""
    draw_list = frame.draw_list
    return np.flatnonzero(cull(frustum_planes(job.matrix), draw_list.world_lows, draw_list.world_highs, frame.alive))


def draw_shadow_map(frame: Frame, job: ShadowJob, target, draws: np.ndarray, execute) -> ShadowJob:
    """Draw one shadow map into ``target``: the casters ``draws`` (:func:`shadow_casters`), depth only,
    nearest the light first; ``execute`` is the executor's :meth:`~PassExecutor.execute`. The job comes
    back with its map."""
    size = job.light.shadow.map_size
    target.clear(depth=1.0)
    draw_list = frame.draw_list
    centres = (draw_list.world_lows[draws] + draw_list.world_highs[draws]) * 0.5
    depth = centres @ job.matrix[2, :3]  # along the light, for early depth rejection
    block = pack_frame(np.eye(4), job.matrix, frame.camera_world[:3, 3], frame.view.exposure, (0, 0, 0), (0, 0, 0),
                       frame.view.time, (size, size))
    execute(frame, "depth", draws, depth, block, srgb=False)
    frame.stats.shadow_maps += 1
    return ShadowJob(job.light, job.matrix, job.normal_offset, target.depth_texture)
