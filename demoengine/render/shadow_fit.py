"""Where each shadow map looks: an orthographic box fitted to the view for
directional lights, a perspective frustum along the cone for spot lights."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import transforms

_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)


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
    crawl as the camera turns or moves."""
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    centre = receivers.mean(axis=0)
    radius = float(np.max(np.linalg.norm(receivers - centre, axis=1)))
    # The light's frame is fixed in the world (only its box moves), so that
    # snapping the box to whole texels keeps texels where they were.
    light_view = transforms.look_at(-d, np.zeros(3), _up_for(d)).astype(np.float64)
    points = transforms.transform_points(light_view, receivers)
    if stable:
        half = max(radius, 1e-3)
        grid = 2.0 * half / map_size
        middle = np.round(transforms.transform_points(light_view, centre[None])[0, :2] / grid) * grid
        lo_xy, hi_xy = middle - half, middle + half
    else:
        lo_xy, hi_xy = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    lo, hi = casters
    box = transforms.transform_points(light_view, lo + (hi - lo) * (_CUBE * 0.5 + 0.5))
    lo_xy = np.maximum(lo_xy, box[:, :2].min(axis=0))
    hi_xy = np.minimum(hi_xy, box[:, :2].max(axis=0))
    hi_xy = np.maximum(hi_xy, lo_xy + 1e-3)
    texel = float(np.max(hi_xy - lo_xy)) / map_size
    depth = -points[:, 2]
    near, far = min(depth.min(), float(-box[:, 2].max())), depth.max()
    margin = 0.01 * max(far - near, 1e-3)
    projection = transforms.orthographic(lo_xy[0], hi_xy[0], lo_xy[1], hi_xy[1], near - margin, far + margin)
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
