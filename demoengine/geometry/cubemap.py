"""Cube-map geometry in GL's convention, and resampling a panorama into faces.

GL picks a face by the direction's largest component and maps the other two
to (s, t) on it (OpenGL 4.5 core, table 8.19). A face image's row ``i`` holds
``t = (i + 0.5) / n`` and column ``j`` holds ``s = (j + 0.5) / n``.

Panoramas are equirectangular (latitude-longitude), top row looking up (+Y):
longitude is measured from -Z (the centre column looks down -Z, the engine's
forward) towards +X, so ``u = 0.5 + atan2(x, -z) / 2pi`` and
``v = acos(y) / pi``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError


def face_directions(size: int) -> np.ndarray:
    """Unit directions through every texel centre: shape (6, size, size, 3), faces
    in GL order +X, -X, +Y, -Y, +Z, -Z."""
    coords = (np.arange(size, dtype=np.float64) + 0.5) / size * 2.0 - 1.0
    tc, sc = np.meshgrid(coords, coords, indexing="ij")  # rows follow t, columns follow s
    one = np.ones_like(sc)
    faces = np.stack([
        np.stack([one, -tc, -sc], -1),   # +X: sc = -z, tc = -y
        np.stack([-one, -tc, sc], -1),   # -X: sc = +z, tc = -y
        np.stack([sc, one, tc], -1),     # +Y: sc = +x, tc = +z
        np.stack([sc, -one, -tc], -1),   # -Y: sc = +x, tc = -z
        np.stack([sc, -tc, one], -1),    # +Z: sc = +x, tc = -y
        np.stack([-sc, -tc, -one], -1),  # -Z: sc = -x, tc = -y
    ])
    return faces / np.linalg.norm(faces, axis=-1, keepdims=True)


def direction_to_equirect(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) in [0, 1] of unit directions in an equirectangular panorama."""
    x, y, z = directions[..., 0], directions[..., 1], directions[..., 2]
    u = 0.5 + np.arctan2(x, -z) / (2.0 * np.pi)
    v = np.arccos(np.clip(y, -1.0, 1.0)) / np.pi
    return u, v


def sample_equirect(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Bilinear lookup in a panorama: wraps around in longitude, clamps at the poles."""
    height, width = image.shape[:2]
    data = image.astype(np.float64).reshape(height, width, -1)
    x = u * width - 0.5
    y = np.clip(v * height - 0.5, 0.0, height - 1.0)
    x0 = np.floor(x).astype(np.int64)
    y0 = np.floor(y).astype(np.int64)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    x1 = (x0 + 1) % width
    x0 = x0 % width
    y1 = np.minimum(y0 + 1, height - 1)
    top = data[y0, x0] * (1 - fx) + data[y0, x1] * fx
    bottom = data[y1, x0] * (1 - fx) + data[y1, x1] * fx
    result = top * (1 - fy) + bottom * fy
    return result if image.ndim == 3 else result[..., 0]


def equirect_to_cube(image: np.ndarray, size: int) -> np.ndarray:
    """Resample a panorama (rows, columns[, channels]) into six faces of
    ``size`` texels a side, float64, GL face order. The panorama should be
    about twice as wide as it is tall; the lookup is bilinear, so keep ``size``
    near ``width / 4`` or build mipmaps of the panorama first for smaller faces."""
    image = np.asarray(image)
    if image.ndim not in (2, 3) or image.shape[0] < 2 or image.shape[1] < 2:
        raise ConfigError(f"a panorama of shape {image.shape} is not an image",
                          hint="give a (rows, columns[, channels]) array, about 2:1 wide")
    if int(size) < 1:
        raise ConfigError(f"cube face size {size} must be at least 1")
    u, v = direction_to_equirect(face_directions(int(size)))
    return sample_equirect(image, u, v)
