"""Baking ambient occlusion into scene content: each mesh's vertices get the
``_OCCLUSION`` attribute (and ``_BENT_NORMAL`` when asked) from rays cast
with embreex (``geometry.occlusion``) or, without it, from GPU depth maps
(``render.occlusion``), against the whole scene (``bake_scene``: a floor
beside a wall darkens along it) or the mesh alone (``bake_mesh``); the
primitive records how in its ``baked_occlusion`` (the scene file's
DEMOENGINE_baked_occlusion).
Subdivision surfaces are baked at their control vertices, which the
stencils then interpolate like any vertex value."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .errors import ConfigError
from .geometry.occlusion import DEFAULT_RAYS, BakedOcclusion, bake_occlusion, rays_available
from .geometry.primitives import vertex_normals
from .scene import Mesh

METHODS = ("auto", "rays", "depth_maps")


def triangle_parts(mesh: Mesh) -> list:
    """The primitives of ``mesh`` that bake: its triangle lists."""
    return [p for p in mesh.primitives if p.mode == "triangles"]


def _geometry(parts, node=None, world=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, normals (made from the triangles where a primitive has none; the bakes make them unit)
    and triangles of ``parts`` joined, posed at ``node`` (morphs and skin as they are now) and moved by
    ``world``."""
    from .scene.pose import pose
    positions, normals, indices, base = [], [], [], 0
    for primitive in parts:
        posed = pose(node, primitive) if node is not None and (node.skin is not None or primitive.targets) else {}
        points = np.asarray(posed.get("POSITION", primitive.values("POSITION")), dtype=np.float64)
        triangles = primitive.indices if primitive.indices is not None else np.arange(len(points))
        triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        normal = posed.get("NORMAL", primitive.values("NORMAL") if "NORMAL" in primitive.attributes else None)
        normal = np.asarray(normal, np.float64) if normal is not None else vertex_normals(points, triangles)
        if world is not None:
            points = points @ world[:3, :3].T + world[:3, 3]
            normal = normal @ np.linalg.inv(world[:3, :3])  # the inverse transpose, on row vectors
        positions.append(points)
        normals.append(normal)
        indices.append(triangles + base)
        base += len(points)
    return np.concatenate(positions), np.concatenate(normals), np.concatenate(indices)


def _occlusion(positions, normals, indices, *, vertices=None, rays, max_distance, method, bent_normals, device,
               seed, progress) -> BakedOcclusion:
    """Occlusion at ``vertices`` (default all) of a triangle set against all of it, by ``method``."""
    if method not in METHODS:
        raise ConfigError(f"occlusion method {method!r} is not one of {METHODS}")
    if method == "rays" or (method == "auto" and rays_available()):
        return bake_occlusion(positions, normals, indices, rays=rays, max_distance=max_distance,
                              bent_normals=bent_normals, seed=seed, progress=progress, vertices=vertices)
    if device is None:
        raise ConfigError("baking occlusion from depth maps needs a GPU device",
                          hint="pass device=..., or install embreex (the bake extra) to cast rays")
    from .render.occlusion import bake_occlusion_depth_maps
    return bake_occlusion_depth_maps(device, positions, normals, indices, directions=rays, max_distance=max_distance,
                                     bent_normals=bent_normals, progress=progress, vertices=vertices)


def _store(parts, occlusion: np.ndarray, bent: np.ndarray | None, described: dict) -> None:
    """Write per-vertex occlusion (and bent normals) over ``parts`` in order, and how they were baked."""
    start = 0
    for primitive in parts:
        stop = start + primitive.vertex_count
        primitive.set_attribute("_OCCLUSION", occlusion[start:stop].astype(np.float32))
        if bent is not None:
            primitive.set_attribute("_BENT_NORMAL", bent[start:stop].astype(np.float32))
        primitive.baked_occlusion = dict(described)
        start = stop


def bake_mesh(mesh: Mesh, *, rays: int = DEFAULT_RAYS, max_distance: float | None = None, method: str = "auto",
              bent_normals: bool = False, device=None, seed: int = 0,
              progress: Callable[[int, int], None] | None = None) -> BakedOcclusion:
    """Bake ``mesh`` alone: its triangle primitives together (each occludes the
    others, nothing else does), stored on each one; returns the whole mesh's
    values. ``method`` ``"depth_maps"`` (or ``"auto"`` without embreex) needs ``device``."""
    parts = triangle_parts(mesh)
    if not parts:
        raise ConfigError(f"mesh {mesh.name!r} has no triangle primitives to bake", hint="bake triangle meshes")
    baked = _occlusion(*_geometry(parts), rays=rays, max_distance=max_distance, method=method,
                       bent_normals=bent_normals, device=device, seed=seed, progress=progress)
    _store(parts, baked.occlusion, baked.bent_normals, baked.extension())
    return baked


def shown_nodes(scene) -> list:
    """The visible nodes of ``scene`` that carry a mesh with triangles (what occludes in ``bake_scene``)."""
    scene.update()
    visible = scene.visible
    return [n for n in scene.nodes if n.mesh is not None and visible[scene.indices_of([n])[0]]
            and triangle_parts(n.mesh)]


def _vertex_count(mesh: Mesh) -> int:
    return sum(p.vertex_count for p in triangle_parts(mesh))


def bake_scene(scene, meshes=None, *, rays: int = DEFAULT_RAYS, max_distance: float | None = None, method: str = "auto",
               bent_normals: bool = False, device=None, seed: int = 0,
               progress: Callable[[int, int], None] | None = None) -> dict:
    """Bake the meshes of ``scene``'s visible nodes (those in ``meshes``, default
    all) against the whole scene as it is posed now: every visible node's
    triangles, in world space, occlude every other's, so a floor beside a wall
    darkens along it. A mesh that several nodes show (instances) gets the mean
    of its instances' occlusion (its vertices hold one value each), bent normals
    the mean of theirs turned back into the mesh's space (through the node's
    transform; a skinned mesh's through its node, not its joints). Returns each
    baked mesh's values, by mesh."""
    shown = shown_nodes(scene)
    chosen = {id(m) for m in meshes} if meshes is not None else {id(n.mesh) for n in shown}
    pieces, baked_rows, base = [], [], 0
    for node in shown:
        points, normals, triangles = _geometry(triangle_parts(node.mesh), node,
                                               scene.world_matrix(node).astype(np.float64))
        pieces.append((points, normals, triangles + base))
        if id(node.mesh) in chosen:
            baked_rows.append((node, base, len(points)))
        base += len(points)
    if not baked_rows:
        raise ConfigError("the scene shows none of the meshes to bake", hint="bake meshes that visible nodes carry")
    positions, normals, indices = (np.concatenate(column) for column in zip(*pieces))
    vertices = np.concatenate([np.arange(start, start + count) for _, start, count in baked_rows])
    baked = _occlusion(positions, normals, indices, vertices=vertices, rays=rays, max_distance=max_distance,
                       method=method, bent_normals=bent_normals, device=device, seed=seed, progress=progress)
    results: dict = {}
    at = 0
    for node, _, count in baked_rows:  # each instance's values, summed per mesh
        occlusion = baked.occlusion[at:at + count].astype(np.float64)
        bent = None
        if baked.bent_normals is not None:
            bent = baked.bent_normals[at:at + count] @ scene.world_matrix(node)[:3, :3].astype(np.float64)
            bent /= np.maximum(np.linalg.norm(bent, axis=1, keepdims=True), 1e-12)
        held = results.setdefault(id(node.mesh), [node.mesh, np.zeros(count), None if bent is None else
                                                  np.zeros((count, 3)), 0])
        held[1] += occlusion
        if bent is not None:
            held[2] += bent
        held[3] += 1
        at += count
    out = {}
    for mesh, occlusion, bent, instances in results.values():
        occlusion = occlusion / instances
        if bent is not None:
            bent = bent / np.maximum(np.linalg.norm(bent, axis=1, keepdims=True), 1e-12)
        _store(triangle_parts(mesh), occlusion, bent, baked.extension())
        out[mesh] = BakedOcclusion(occlusion.astype(np.float32), None if bent is None else bent.astype(np.float32),
                                   baked.rays, baked.max_distance)
    return out


def bake_file(source: str | Path, destination: str | Path, *, rays: int = DEFAULT_RAYS, max_distance: float | None = None,
              method: str = "auto", bent_normals: bool = False, device=None, alone: bool = False,
              mesh: str | None = None, progress: Callable[[int, int], None] | None = None) -> Path:
    """Read a scene file, bake its meshes, write the result (atomically, as
    ``io.save`` writes). Occlusion comes from the whole default scene
    (``bake_scene``); with ``alone`` each mesh is baked against itself only.
    ``mesh`` names the one mesh to bake (by mesh or node name), the others
    left as they are. Meshes no scene node shows, and the meshes of a file
    without scenes (a library), are baked alone."""
    from .io import read_asset, save
    asset = read_asset(source)
    meshes = [m for m in asset.meshes if triangle_parts(m)]
    if not meshes:
        raise ConfigError("the file has no triangle meshes to bake", where=str(source))
    scene = asset.scene if asset.scenes else None
    if mesh is not None:
        named = [m for m in meshes if m.name == mesh] or \
            ([n.mesh for n in scene.nodes if n.name == mesh and any(n.mesh is m for m in meshes)] if scene is not None
             else [])
        if not named:
            raise ConfigError(f"--mesh {mesh!r}: the file has no triangle mesh or node of that name",
                              where=str(source), hint="meshes: " + ", ".join(repr(m.name) for m in meshes))
        meshes = named[:1]
    nodes = shown_nodes(scene) if scene is not None and not alone else []
    shown = {id(n.mesh) for n in nodes}
    together = [m for m in meshes if id(m) in shown]
    apart = [m for m in meshes if id(m) not in shown]
    baked_together = {id(m) for m in together}
    stages = [(None, sum(_vertex_count(n.mesh) for n in nodes if id(n.mesh) in baked_together))] if together else []
    stages += [(each, _vertex_count(each)) for each in apart]
    total, done = sum(count for _, count in stages), 0
    for each, count in stages:
        report = None if progress is None else (lambda d, n, offset=done, count=count:
                                                progress(offset + d * count // n, total))
        options = dict(rays=rays, max_distance=max_distance, method=method, bent_normals=bent_normals, device=device,
                       progress=report)
        if each is None:
            bake_scene(scene, together, **options)
        else:
            bake_mesh(each, **options)
        done += count
    return save(asset, destination)
