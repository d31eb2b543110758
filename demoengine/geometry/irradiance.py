"""The irradiance of an environment cube, by the clamped cosine convolved
over its texels: what a Lambertian surface facing each direction receives,
exactly as the texels say (nine SH coefficients approximate it, and ring
around a bright sun; importance sampling it on the GPU misses the sun).

The source is first averaged down to ``source_size`` texels a side (solid
angle weighted, so its light is kept): the cosine is smooth, so a texel
of a few degrees changes the sum by far less than a percent.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .cubemap import face_directions
from .spherical_harmonics import texel_solid_angles

#: Output directions convolved at once (bounds the weight matrix to a few MB).
_CHUNK = 1024


def downsample_cube(faces: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """A cube (6, n, n, c) averaged down to (6, size, size, c) with each output texel the solid-angle
    weighted mean of the n / size squared texels it covers, and the output texels' solid angles."""
    n = faces.shape[1]
    if n % size:
        raise ConfigError(f"a cube of {n} texels a side does not average down to {size}")
    step = n // size
    solid = texel_solid_angles(n)[None, :, :, None]
    weighted = (faces * solid).reshape(6, size, step, size, step, -1).sum(axis=(2, 4))
    covered = np.broadcast_to(solid, (6, n, n, 1)).reshape(6, size, step, size, step, 1).sum(axis=(2, 4))
    return weighted / covered, covered[..., 0]


def cosine_convolution(faces: np.ndarray, size: int, source_size: int = 64) -> np.ndarray:
    """Irradiance / pi (the radiance a white Lambertian surface reflects) of a radiance cube (6, n, n, 3)
    at every texel direction of a (6, size, size, 3) cube."""
    faces = np.asarray(faces, dtype=np.float64)
    source, solid = downsample_cube(faces, min(source_size, faces.shape[1]))
    directions = face_directions(source.shape[1]).reshape(-1, 3)
    solid = solid.reshape(-1)
    radiance = source.reshape(-1, 3) * solid[:, None]
    normals = face_directions(size).reshape(-1, 3)
    out = np.empty((len(normals), 3))
    for start in range(0, len(normals), _CHUNK):
        cosines = np.maximum(normals[start:start + _CHUNK] @ directions.T, 0.0)
        # over the sum of the same weights (pi, up to the texel quadrature): a constant convolves to itself
        out[start:start + _CHUNK] = (cosines @ radiance) / (cosines @ solid)[:, None]
    return out.reshape(6, size, size, 3)
