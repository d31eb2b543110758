"""Procedural environments as radiance (linear RGB, W sr^-1 m^-2 in the
engine's relative units) over unit directions, for image-based lighting
without a file: a photographic studio (soft boxes over a dark cyclorama),
a clear sky (a gradient from horizon to zenith, a sun with its glow, and a
ground below) and a barn by day (dark planks round an open door)."""

from __future__ import annotations

import numpy as np


def _smooth_box(directions: np.ndarray, centre, right, up, half_width: float, half_height: float,
                softness: float = 0.15) -> np.ndarray:
    """1 inside a rectangle of angular half sizes (radians) around ``centre``,
    falling to 0 over ``softness`` of its size; 0 behind it."""
    centre = np.asarray(centre, float) / np.linalg.norm(centre)
    right = np.asarray(right, float) / np.linalg.norm(right)
    up = np.asarray(up, float) / np.linalg.norm(up)
    forward = directions @ centre
    x = np.arctan2(directions @ right, forward)
    y = np.arctan2(directions @ up, forward)

    def edge(value, half):
        return np.clip((half - np.abs(value)) / (softness * half) + 0.5, 0.0, 1.0)
    return np.where(forward > 0, edge(x, half_width) * edge(y, half_height), 0.0)


def studio_radiance(directions: np.ndarray) -> np.ndarray:
    """A studio: a key soft box above front left, a fill strip at the right,
    a rim box behind, a faint top light, over a cyclorama dark grey above and
    lighter grey below (radiance (..., 3))."""
    d = np.asarray(directions, dtype=np.float64)
    y = d[..., 1]
    floor = np.where(y < 0, 0.10, 0.035 + 0.02 * y)[..., None] * np.array([1.0, 0.98, 0.95])
    key = _smooth_box(d, (-0.6, 0.55, 0.6), (0.7, 0, 0.7), (0.35, 0.9, -0.35), 0.35, 0.25)
    fill = _smooth_box(d, (1.0, 0.1, 0.35), (-0.33, 0, 0.94), (0, 1, 0), 0.08, 0.5)
    rim = _smooth_box(d, (0.2, 0.35, -1.0), (1, 0, 0.2), (0, 1, 0.3), 0.3, 0.15)
    top = _smooth_box(d, (0.0, 1.0, 0.0), (1, 0, 0), (0, 0, -1), 0.4, 0.4, softness=0.6)
    return (floor + key[..., None] * np.array([9.0, 8.6, 8.0]) + fill[..., None] * np.array([2.6, 2.8, 3.0])
            + rim[..., None] * np.array([6.0, 6.0, 6.0]) + top[..., None] * np.array([0.6, 0.6, 0.6]))


def sky_radiance(directions: np.ndarray, sun_elevation: float = 35.0, sun_azimuth: float = 30.0) -> np.ndarray:
    """A clear sky (radiance (..., 3)): blue at the zenith brightening to the
    horizon, a sun of 2 degrees with a glow around it at ``sun_elevation``
    above the horizon and ``sun_azimuth`` degrees from -Z towards +X, and a
    ground of albedo 0.2 lit by them below the horizon."""
    d = np.asarray(directions, dtype=np.float64)
    elevation, azimuth = np.radians(sun_elevation), np.radians(sun_azimuth)
    sun = np.array([np.cos(elevation) * np.sin(azimuth), np.sin(elevation), -np.cos(elevation) * np.cos(azimuth)])
    y = d[..., 1]
    up = np.clip(y, 0.0, 1.0)[..., None]
    zenith, horizon = np.array([0.18, 0.32, 0.75]), np.array([0.75, 0.85, 1.0])
    sky = horizon + (zenith - horizon) * np.sqrt(up)
    cosine = np.clip(d @ sun, -1.0, 1.0)
    angle = np.arccos(cosine)
    glow = 0.6 * np.exp(-angle / 0.12)[..., None] * np.array([1.0, 0.9, 0.7])
    disc = np.clip((np.radians(1.0) - angle) / np.radians(0.25) + 0.5, 0.0, 1.0)[..., None]
    sky = sky + glow + disc * np.array([4000.0, 3700.0, 3300.0])
    ground = np.array([0.2, 0.18, 0.15]) * (0.4 + 0.6 * max(np.sin(elevation), 0.0))
    blend = np.clip(y / 0.02 + 0.5, 0.0, 1.0)[..., None]  # a soft horizon, one degree wide
    return ground * (1 - blend) + sky * blend


def barn_radiance(directions: np.ndarray, door_azimuth: float = 80.0, door_width: float = 90.0,
                  door_height: float = 28.0) -> np.ndarray:
    """Inside a barn by day (radiance (..., 3)): walls of dark vertical planks under a darker roof, a
    concrete floor, and a wide open door ``door_width`` degrees across about ``door_azimuth`` (degrees
    from +Z towards +X), from the ground up to ``door_height`` degrees, through which a sunlit yard and
    the sky shine: what a car's flat windows and smooth paint mirror there, a bright opening in the dark."""
    d = np.asarray(directions, dtype=np.float64)
    elevation = np.degrees(np.arcsin(np.clip(d[..., 1], -1.0, 1.0)))
    azimuth = np.degrees(np.arctan2(d[..., 0], d[..., 2]))
    planks = 0.7 + 0.3 * np.abs(np.sin(np.radians(azimuth) * 36.0)) ** 0.3  # ten-degree planks, dark seams
    wall = np.array([0.05, 0.032, 0.018]) * planks[..., None]
    inside = np.where((elevation < 0)[..., None], np.array([0.07, 0.068, 0.064]),
                      np.where((elevation > 35.0)[..., None], np.array([0.018, 0.013, 0.009]), wall))
    sky = np.array([1.2, 1.45, 1.9]) + np.array([0.6, 0.5, 0.3]) * np.exp(-np.clip(elevation, 0, None) / 6.0)[..., None]
    # The yard: sunlit ground with ruts and tufts (ripples over azimuth and depression), the barn's shadow
    # across its near part, a line of trees on the horizon; what a flat window mirrors shows its lines.
    ground = 0.8 + 0.2 * np.sin(np.radians(azimuth) * 23.0 + 0.3 * elevation) * np.sin(np.radians(elevation) * 41.0)
    shade = 0.45 + 0.55 * np.clip((elevation + 14.0) / 6.0, 0.0, 1.0)
    yard = np.array([0.62, 0.53, 0.38]) * (ground * shade)[..., None]
    crowns = 2.5 + 2.0 * np.abs(np.sin(np.radians(azimuth) * 7.0)) * np.abs(np.sin(np.radians(azimuth) * 17.0 + 1.0))
    trees = (elevation >= 0) & (elevation < crowns)
    outside = np.where((elevation < 0)[..., None], yard,
                       np.where(trees[..., None], np.array([0.12, 0.15, 0.08]), sky))
    off = np.abs((azimuth - door_azimuth + 180.0) % 360.0 - 180.0)
    def soft(degrees):  # 0 to 1 across an edge a degree and a half wide
        return np.clip(degrees / 1.5 + 0.5, 0.0, 1.0)
    door = soft(door_width / 2 - off) * soft(door_height - elevation) * soft(elevation + 12.0)  # the yard 12 deg down
    return inside * (1 - door[..., None]) + outside * door[..., None]
