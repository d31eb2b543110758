"""Baking ambient occlusion into scene content: each mesh's vertices get the
``_OCCLUSION`` attribute (and ``_BENT_NORMAL`` when asked) from rays cast
with embreex (``geometry.occlusion``) or, without it, from GPU depth maps
(``render.occlusion``); the primitive records how in its
``baked_occlusion`` (the scene file's DEMOENGINE_baked_occlusion).
Subdivision surfaces are baked at their control vertices, which the
stencils then interpolate like any vertex value."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .errors import ConfigError
from .geometry.occlusion import BakedOcclusion, bake_occlusion
from .geometry.primitives import vertex_normals
from .scene import Mesh

METHODS = ("auto", "rays", "depth_maps")


def rays_available() -> bool:
    """Whether embreex (the ``bake`` extra) can be imported."""
    try:
        import embreex  # noqa: F401
    except ImportError:
        return False
    return True


def bake_mesh(mesh: Mesh, *, rays: int = 64, max_distance: float | None = None, method: str = "auto",
              bent_normals: bool = False, device=None, seed: int = 0,
              progress: Callable[[int, int], None] | None = None) -> BakedOcclusion:
    """Bake ``mesh``'s triangle primitives together (each occludes the others)
    and store the result on each one; returns the whole mesh's values.
    ``method`` ``"depth_maps"`` (or ``"auto"`` without embreex) needs ``device``."""
    if method not in METHODS:
        raise ConfigError(f"occlusion method {method!r} is not one of {METHODS}")
    parts = [p for p in mesh.primitives if p.mode == "triangles"]
    if not parts:
        raise ConfigError(f"mesh {mesh.name!r} has no triangle primitives to bake", hint="bake triangle meshes")
    positions, normals, indices, base = [], [], [], 0
    for primitive in parts:
        points = np.asarray(primitive.attributes["POSITION"], dtype=np.float64)
        triangles = primitive.indices if primitive.indices is not None else np.arange(len(points))
        triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        normal = primitive.attributes.get("NORMAL")
        positions.append(points)
        normals.append(np.asarray(normal, np.float64) if normal is not None else vertex_normals(points, triangles))
        indices.append(triangles + base)
        base += len(points)
    positions, normals, indices = np.concatenate(positions), np.concatenate(normals), np.concatenate(indices)
    use_rays = method == "rays" or (method == "auto" and rays_available())
    if use_rays:
        baked = bake_occlusion(positions, normals, indices, rays=rays, max_distance=max_distance,
                               bent_normals=bent_normals, seed=seed, progress=progress)
    else:
        if device is None:
            raise ConfigError("baking occlusion from depth maps needs a GPU device",
                              hint="pass device=..., or install embreex (the bake extra) to cast rays")
        from .render.occlusion import bake_occlusion_depth_maps
        baked = bake_occlusion_depth_maps(device, positions, normals, indices, directions=rays,
                                          max_distance=max_distance, bent_normals=bent_normals, progress=progress)
    start = 0
    for primitive in parts:
        stop = start + primitive.vertex_count
        primitive.set_attribute("_OCCLUSION", baked.occlusion[start:stop])
        if baked.bent_normals is not None:
            primitive.set_attribute("_BENT_NORMAL", baked.bent_normals[start:stop])
        primitive.baked_occlusion = baked.extension()
        start = stop
    return baked


def bake_file(source: str | Path, destination: str | Path, *, rays: int = 64, max_distance: float | None = None,
              method: str = "auto", bent_normals: bool = False, device=None,
              progress: Callable[[int, int], None] | None = None) -> Path:
    """Read a scene file, bake every mesh, write the result (atomically, as ``io.save`` writes)."""
    from .io import read_asset, save
    asset = read_asset(source)
    meshes = [m for m in asset.meshes if any(p.mode == "triangles" for p in m.primitives)]
    if not meshes:
        raise ConfigError("the file has no triangle meshes to bake", where=str(source))
    total = sum(sum(p.vertex_count for p in m.primitives if p.mode == "triangles") for m in meshes)
    done = 0
    for mesh in meshes:
        count = sum(p.vertex_count for p in mesh.primitives if p.mode == "triangles")
        report = None if progress is None else (lambda d, n, offset=done: progress(offset + d * count // n, total))
        bake_mesh(mesh, rays=rays, max_distance=max_distance, method=method, bent_normals=bent_normals,
                  device=device, progress=report)
        done += count
    return save(asset, destination)
