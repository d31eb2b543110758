"""One frame, prepared once and shared by every pass over it (Filament's
split): the drawables' world rows, what the camera sees, the lights and
the shadow maps, and the statistics the passes add to."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .draws import DrawList


@dataclass
class FrameStats:
    """What one frame did. Counts cover every pass (shadow maps and scene
    redraws included) unless named otherwise: ``passes`` drawn, of which
    ``shadow_maps`` were shadow maps and ``redraws`` scene passes that post
    effects asked for; ``shadow_maps_kept`` maps were used as the last frame
    left them, not drawn (render/shadows.py's ShadowMaps). ``cpu_ms`` has the
    stages transforms, culling, deform (morph weights and joint matrices
    gathered and uploaded), lights (fitting and drawing the shadow maps),
    scene (the main pass: sorting, batching, submission) and post; ``gpu_ms``
    has the passes shadows, scene, transparency (the weighted blended pass and
    its resolve, when anything draws in it) and post, when the renderer times
    them. ``uploaded_bytes``: what the frame wrote into GPU buffers and
    textures from the CPU (``Device.uploaded_bytes``; uniforms set one by one
    aside). ``objects``: the scene's drawables, of which ``merged`` are drawn
    in static chunks (render/merging.py); ``visible`` and ``culled`` count the
    rows the camera's cull kept and dropped, a chunk as one."""

    objects: int = 0
    merged: int = 0
    visible: int = 0
    culled: int = 0
    draws: int = 0
    instances: int = 0
    triangles: int = 0
    passes: int = 0
    shadow_maps: int = 0
    redraws: int = 0
    shadow_maps_kept: int = 0
    state_changes: int = 0
    program_binds: int = 0
    texture_binds: int = 0
    uploaded_bytes: int = 0
    cpu_ms: dict = field(default_factory=dict)
    gpu_ms: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ScenePass:
    """A request for one more drawing of the frame's scene, which a post
    effect makes through :meth:`PostContext.draw_scene`: another view matrix
    (a point on a lens) or projection (a depth slice, a sheared frustum),
    another clear colour (RGBA; None: the view's background, opaque). The
    frame's shadow maps and lights are reused as they are."""

    view_matrix: np.ndarray | None = None
    projection: np.ndarray | None = None
    clear: tuple[float, float, float, float] | None = None


@dataclass(frozen=True)
class ShadowJob:
    """A light's shadow map in this frame: where it looks (world to the
    map's clip space), how far receivers move along their normal against
    acne (metres; for a spot light, per metre of distance), and the map."""

    light: object
    matrix: np.ndarray
    normal_offset: float
    map: object = None


@dataclass
class Deformation:
    """The frame's deformation on the GPU: each deformed group's Deform block
    (byte offset and size in the renderer's deform buffer, by group index)
    and the texture of every skin's joint matrices (None without skins)."""

    blocks: dict
    joints: object = None


@dataclass
class Frame:
    """A view's frame at one size: everything the passes share.

    ``visible`` and ``alive`` are per drawable of ``draw_list`` (in view of
    the camera; shown at all, on the view's layers); ``lights`` lists
    (light, world position, travel direction), those with shadow maps first,
    one :class:`ShadowJob` each in ``shadows``; ``tessellated`` has this
    frame's surface of each subdivision group (render/subdivision.py), by
    group index; ``members`` the members of each static chunk in view of the
    camera (render/merging.py's ``visible_members``, by the chunk's id).
    """

    view: object
    size: tuple[int, int]
    draw_list: DrawList
    camera_world: np.ndarray
    view_matrix: np.ndarray
    projection: np.ndarray
    alive: np.ndarray
    visible: np.ndarray
    lights: list
    shadows: list
    stats: FrameStats
    deformation: Deformation | None = None
    tessellated: dict = field(default_factory=dict)
    members: dict = field(default_factory=dict)

    @property
    def aspect(self) -> float:
        """Width over height."""
        return self.size[0] / self.size[1]

    def depth_range(self) -> tuple[float, float] | None:
        """The nearest and farthest distance in front of the camera (metres
        along its view axis) that the boxes of the drawables in view reach,
        clamped to the camera's near and far; None when nothing is in view.
        Depth layers and lens effects use it to bound their work."""
        if not self.visible.any():
            return None
        draws = self.draw_list
        lows, highs = draws.world_lows[self.visible], draws.world_highs[self.visible]
        corners = np.stack([np.where(np.array(bits, bool), highs, lows) for bits in np.ndindex(2, 2, 2)], axis=1)
        depths = -(corners @ self.view_matrix[2, :3] + self.view_matrix[2, 3])
        camera = self.view.camera.camera
        far = camera.far if camera.far is not None else np.inf
        return (float(np.clip(depths.min(), camera.near, far)), float(np.clip(depths.max(), camera.near, far)))
