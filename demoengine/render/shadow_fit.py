"""Where each shadow map looks: an orthographic box fitted to the view for
directional lights, a perspective frustum along the cone for spot lights."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import transforms

_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
_UNIT_CUBE = _CUBE * 0.5 + 0.5


def _up_for(direction: np.ndarray) -> np.ndarray:
    return np.array([0.0, 0.0, 1.0]) if abs(direction[1]) > 0.99 else np.array([0.0, 1.0, 0.0])


def view_slice_corners(view: np.ndarray, projection: np.ndarray, distance: float) -> np.ndarray:
    """World-space corners (8, 3) of the camera frustum from the near plane to
    ``distance`` metres in front of the camera (or the far plane, if nearer);
    works for infinitely far perspective projections too."""
    p = np.asarray(projection, dtype=np.float64)
    clip_z = -p[2, 2] * distance + p[2, 3]
    clip_w = -p[3, 2] * distance + p[3, 3]
    far_ndc = min(clip_z / clip_w, 1.0)
    ndc = _CUBE.copy()
    ndc[:, 2] = np.where(_CUBE[:, 2] < 0, -1.0, far_ndc)
    return transforms.transform_points(np.linalg.inv(p @ np.asarray(view, dtype=np.float64)), ndc)


def directional_shadow_matrix(direction, receivers: np.ndarray, casters: tuple[np.ndarray, np.ndarray],
                              map_size: int, stable: bool) -> tuple[np.ndarray, float]:
    """The world-to-shadow-clip matrix of a directional light travelling along
    ``direction`` that covers the ``receivers`` points (the view slice), no
    wider than the ``casters`` box (the scene's content: past it there is
    nothing to shadow), with every caster between them and the light; and
    the size of one shadow texel in metres. ``stable`` sizes the map by the
    slice's bounding sphere and snaps it to whole texels, so edges do not
    crawl as the camera turns or moves. (It runs for the sun every frame: the
    receivers and the box's corners go into the light's frame in one product,
    and the bounds are taken in floats.)"""
    d = np.asarray(direction, dtype=np.float64)
    d = d / math.sqrt(float(d @ d))
    receivers = np.asarray(receivers, dtype=np.float64)
    # The light's frame is fixed in the world (only its box moves), so that
    # snapping the box to whole texels keeps texels where they were.
    light_view = transforms.look_at(-d, np.zeros(3), _up_for(d)).astype(np.float64)
    lo, hi = casters
    corners = lo + (hi - lo) * _UNIT_CUBE
    rotation, offset = light_view[:3, :3], light_view[:3, 3]
    in_light = np.concatenate([receivers, corners]) @ rotation.T + offset  # the light's view is rigid
    points, box = in_light[:len(receivers)], in_light[len(receivers):]
    low, high = points.min(axis=0).tolist(), points.max(axis=0).tolist()
    box_low, box_high = box.min(axis=0).tolist(), box.max(axis=0).tolist()
    if stable:
        centre = receivers.mean(axis=0)
        radius = math.sqrt(float(((receivers - centre) ** 2).sum(axis=1).max()))
        half = max(radius, 1e-3)
        grid = 2.0 * half / map_size
        middle = (rotation @ centre + offset)[:2].tolist()
        middle = [round(v / grid) * grid for v in middle]
        lo_x, lo_y, hi_x, hi_y = middle[0] - half, middle[1] - half, middle[0] + half, middle[1] + half
    else:
        lo_x, lo_y, hi_x, hi_y = low[0], low[1], high[0], high[1]
    lo_x, lo_y = max(lo_x, box_low[0]), max(lo_y, box_low[1])
    hi_x, hi_y = max(min(hi_x, box_high[0]), lo_x + 1e-3), max(min(hi_y, box_high[1]), lo_y + 1e-3)
    texel = max(hi_x - lo_x, hi_y - lo_y) / map_size
    near, far = min(-high[2], -box_high[2]), -low[2]
    margin = 0.01 * max(far - near, 1e-3)
    projection = transforms.orthographic(lo_x, hi_x, lo_y, hi_y, near - margin, far + margin)
    return projection.astype(np.float64) @ light_view, texel


def spot_shadow_matrix(position, direction, outer_cone_angle: float, near: float, far: float,
                       map_size: int) -> tuple[np.ndarray, float]:
    """The world-to-shadow-clip matrix of a spot light's cone, and the size of
    one shadow texel at one metre from the light."""
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    p = np.asarray(position, dtype=np.float64)
    fov = min(2.0 * outer_cone_angle * 1.05, math.radians(170.0))
    light_view = transforms.look_at(p, p + d, _up_for(d)).astype(np.float64)
    projection = transforms.perspective(fov, 1.0, near, max(far, near * 1.01)).astype(np.float64)
    return projection @ light_view, 2.0 * math.tan(fov / 2.0) / map_size
