"""Ambient occlusion baked from depth maps, on the GPU, for machines
without embreex: the mesh's depth seen from many directions (a Fibonacci
sphere), and for each vertex and each direction in its hemisphere whether
something lies between it and the outside that way; the cosine-weighted
fraction of open directions is its occlusion, as the ray method gives. A
map only knows the outermost surface along its direction, so a maximum
distance is kept only for it: an occluder behind a nearer one beyond the
distance still counts."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import ConfigError
from ..geometry import transforms
from ..geometry.occlusion import BakedOcclusion
from ..gpu import Buffer, Device, PipelineState, RenderTarget, VertexArray, VertexBinding, VertexFormat

DEPTH_VERTEX = "bake/depth.vert.glsl"
#: Texels a side of each direction's depth map.
MAP_SIZE = 512


def sphere_directions(count: int) -> np.ndarray:
    """``count`` unit directions spread evenly over the sphere (a Fibonacci lattice)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    angle = np.pi * (1.0 + 5.0 ** 0.5) * i
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    return np.stack([r * np.cos(angle), r * np.sin(angle), z], axis=1)


def bake_occlusion_depth_maps(device: Device, positions: np.ndarray, normals: np.ndarray, indices: np.ndarray, *,
                              directions: int = 256, max_distance: float | None = None, map_size: int = MAP_SIZE,
                              bent_normals: bool = False, progress: Callable[[int, int], None] | None = None,
                              vertices: np.ndarray | None = None) -> BakedOcclusion:
    """Occlusion of every vertex (or of those ``vertices`` index, in that order) from ``directions``
    depth maps of the whole mesh (see the module's note)."""
    positions = np.asarray(positions, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    triangles = np.ascontiguousarray(np.asarray(indices, dtype=np.uint32).reshape(-1))
    if directions < 1 or not len(triangles):
        raise ConfigError(f"depth-map occlusion needs directions >= 1 and triangles (got {directions}, "
                          f"{len(triangles) // 3})")
    centre = 0.5 * (positions.min(axis=0) + positions.max(axis=0))
    radius = float(np.linalg.norm(positions - centre, axis=1).max()) or 1.0
    mesh_positions = positions
    if vertices is not None:
        positions, normals = positions[vertices], normals[vertices]
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    texel = 2.0 * radius / map_size
    program = device.programs.get(vertex=DEPTH_VERTEX)
    vertex_buffer = Buffer(device, mesh_positions.astype(np.float32))
    index_buffer = Buffer(device, triangles)
    array = VertexArray(device, program, [VertexBinding(vertex_buffer, [("in_position", VertexFormat(3))])],
                        index_buffer)
    target = RenderTarget(device, (map_size, map_size), color=(), depth="depth24", label="occlusion")
    state = PipelineState(cull="none")
    lit, weight = np.zeros(len(positions)), np.zeros(len(positions))
    bent = np.zeros_like(positions) if bent_normals else None
    try:
        for k, d in enumerate(sphere_directions(directions)):
            eye = centre + 2.0 * radius * d
            view = transforms.look_at(eye, centre, (0.0, 1.0, 0.0) if abs(d[1]) < 0.99 else (1.0, 0.0, 0.0))
            projection = transforms.orthographic(-radius, radius, -radius, radius, radius, 3.0 * radius)
            matrix = projection @ view
            target.clear(depth=1.0)
            target.use()
            device.state.apply(state)
            program.set("u_view_projection", matrix.astype(np.float32))
            array.draw("triangles")
            depth = target.read_depth()[::-1]  # rows from the bottom, as the projection counts them
            facing = unit @ d
            ahead = facing > 0.0
            moved = positions[ahead] + unit[ahead] * 1.5 * texel  # off the surface by more than a texel's slope
            seen = _unblocked(depth, matrix, moved, max_distance / (2.0 * radius) if max_distance is not None else None)
            w = facing[ahead]
            lit[ahead] += w * seen
            weight[ahead] += w
            if bent is not None:
                bent[ahead] += (w * seen)[:, None] * d
            if progress is not None:
                progress(k + 1, directions)
    finally:
        for resource in (target, array, vertex_buffer, index_buffer):
            resource.release()
    occlusion = np.divide(lit, weight, out=np.ones_like(lit), where=weight > 0)
    if bent is not None:
        length = np.linalg.norm(bent, axis=1, keepdims=True)
        bent = np.where(length > 1e-12, bent / np.maximum(length, 1e-12), unit).astype(np.float32)
    return BakedOcclusion(occlusion.astype(np.float32), bent, int(directions),
                          None if max_distance is None else float(max_distance))


def _unblocked(depth: np.ndarray, matrix: np.ndarray, points: np.ndarray, reach: float | None) -> np.ndarray:
    """Which ``points`` the depth map drawn through ``matrix`` sees: nothing nearer the map at their
    texel, or (``reach``, in the map's depth units) nothing nearer within that depth of them."""
    size = depth.shape[0]
    clip = np.c_[points, np.ones(len(points))] @ matrix.T
    column = np.clip(((clip[:, 0] * 0.5 + 0.5) * size).astype(int), 0, size - 1)
    row = np.clip(((clip[:, 1] * 0.5 + 0.5) * size).astype(int), 0, size - 1)
    own = clip[:, 2] * 0.5 + 0.5
    nearest = depth[row, column]
    blocked = nearest < own - 1e-6
    if reach is not None:
        blocked &= own - nearest <= reach
    return ~blocked
