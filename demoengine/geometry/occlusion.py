"""Ambient occlusion baked per vertex by casting rays (Embree through
embreex, the ``bake`` extra): for each vertex, cosine-weighted rays over
its hemisphere, stratified (a Hammersley set, shifted per vertex so
neighbours do not share their noise), each asking whether anything lies
within the maximum distance. The fraction that escape is the cosine-weighted
visibility, what a Lambertian surface under a uniform sky receives relative
to an open one; the mean escaping direction is the bent normal.

The depth-map method for machines without embreex draws on the GPU, so it
lives above this layer (``demoengine.bake``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import ConfigError

#: Rays a vertex (or depth-map directions) an occlusion bake casts unless told otherwise.
DEFAULT_RAYS = 64


@dataclass(frozen=True)
class BakedOcclusion:
    """Per vertex: ``occlusion`` (1 open, 0 enclosed), ``bent_normals`` (unit,
    or None when not asked for), and how they were baked."""

    occlusion: np.ndarray
    bent_normals: np.ndarray | None
    rays: int
    max_distance: float | None

    def extension(self) -> dict:
        """The scene file's DEMOENGINE_baked_occlusion object for it."""
        described = {"rays": int(self.rays)}
        if self.max_distance is not None:
            described["maxDistance"] = float(self.max_distance)
        return described


def hammersley(count: int) -> np.ndarray:
    """The 2D Hammersley set of ``count`` points in [0, 1)^2: i / count and the base-2 radical inverse of i."""
    i = np.arange(count, dtype=np.uint32)
    bits = i.copy()
    bits = ((bits << 16) | (bits >> 16)) & 0xFFFFFFFF
    bits = ((bits & 0x55555555) << 1) | ((bits & 0xAAAAAAAA) >> 1)
    bits = ((bits & 0x33333333) << 2) | ((bits & 0xCCCCCCCC) >> 2)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits & 0xF0F0F0F0) >> 4)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits & 0xFF00FF00) >> 8)
    return np.stack([(i + 0.5) / count, bits.astype(np.float64) / 2.0 ** 32], axis=1)


def cosine_directions(samples: np.ndarray) -> np.ndarray:
    """Points of [0, 1)^2 as directions about +Z with density cos(theta) / pi (Malley's method)."""
    radius, angle = np.sqrt(samples[..., 0]), 2.0 * np.pi * samples[..., 1]
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), np.sqrt(np.maximum(1.0 - samples[..., 0], 0.0))],
                    axis=-1)


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors square to each normal and to each other (Duff et al. 2017, no branches on the sign)."""
    n = normals
    sign = np.where(n[:, 2] >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return t, s


def rays_available() -> bool:
    """Whether embreex (the ``bake`` extra) can be imported."""
    try:
        import embreex  # noqa: F401
    except ImportError:
        return False
    return True


def _embree_scene(positions: np.ndarray, triangles: np.ndarray):
    try:
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
    except ImportError:
        raise ConfigError("baking occlusion by rays needs embreex", hint="pip install 'demoengine[bake]', or use "
                                                                         "the depth-map method") from None
    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene=scene, vertices=np.ascontiguousarray(positions, np.float32),
                 indices=np.ascontiguousarray(triangles, np.int32))
    return scene


def bake_occlusion(positions: np.ndarray, normals: np.ndarray, indices: np.ndarray, *, rays: int = DEFAULT_RAYS,
                   max_distance: float | None = None, offset: float | None = None, bent_normals: bool = False,
                   seed: int = 0, progress: Callable[[int, int], None] | None = None,
                   batch_rays: int = 1 << 18, vertices: np.ndarray | None = None) -> BakedOcclusion:
    """Occlusion of every vertex of a triangle mesh (or of those ``vertices``
    index, in that order) against the whole mesh.

    ``rays`` per vertex; ``max_distance`` how far a ray looks (None: any
    distance); ``offset`` how far along its normal a ray starts, against
    hitting its own surface (default 1e-4 of the mesh's size);
    ``progress(done, total)`` is called as vertices finish."""
    positions = np.asarray(positions, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    triangles = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    if rays < 1:
        raise ConfigError(f"occlusion needs at least one ray a vertex, not {rays}")
    if max_distance is not None and not max_distance > 0:
        raise ConfigError(f"the maximum ray distance must be above 0, not {max_distance}")
    if positions.shape != normals.shape or positions.ndim != 2 or positions.shape[1] != 3:
        raise ConfigError(f"positions {positions.shape} and normals {normals.shape} must both be (vertices, 3)")
    if not len(triangles):
        raise ConfigError("a mesh without triangles occludes nothing", hint="bake triangle primitives")
    size = float(np.ptp(positions, axis=0).max()) or 1.0
    offset = 1e-4 * size if offset is None else float(offset)
    scene = _embree_scene(positions, triangles)
    shifts = np.random.default_rng(seed).random((len(positions), 2))  # Cranley-Patterson rotation per vertex
    if vertices is not None:  # each keeps the rotation it has in the whole mesh's bake
        positions, normals, shifts = positions[vertices], normals[vertices], shifts[vertices]
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    count = len(positions)
    visible = np.zeros(count)
    bent = np.zeros((count, 3)) if bent_normals else None
    per_batch = max(1, batch_rays // rays)
    reach = np.float32(max_distance if max_distance is not None else 1e30)
    for start in range(0, count, per_batch):
        stop = min(start + per_batch, count)
        samples = (hammersley(rays)[None] + shifts[start:stop, None]) % 1.0
        local = cosine_directions(samples)                               # (n, rays, 3)
        t, s = tangent_frames(unit[start:stop])
        directions = local[..., :1] * t[:, None] + local[..., 1:2] * s[:, None] + local[..., 2:] * unit[start:stop, None]
        origins = np.broadcast_to((positions[start:stop] + offset * unit[start:stop])[:, None], directions.shape)
        hits = scene.run(np.ascontiguousarray(origins.reshape(-1, 3), np.float32),
                         np.ascontiguousarray(directions.reshape(-1, 3), np.float32),
                         dists=np.full(directions.shape[0] * rays, reach, np.float32), query="OCCLUDED")
        escaped = (np.asarray(hits).reshape(stop - start, rays) < 0)
        visible[start:stop] = escaped.mean(axis=1)
        if bent is not None:
            mean = (directions * escaped[..., None]).sum(axis=1)
            length = np.linalg.norm(mean, axis=1, keepdims=True)
            bent[start:stop] = np.where(length > 1e-12, mean / np.maximum(length, 1e-12), unit[start:stop])
        if progress is not None:
            progress(stop, count)
    return BakedOcclusion(visible.astype(np.float32), None if bent is None else bent.astype(np.float32), int(rays),
                          None if max_distance is None else float(max_distance))
