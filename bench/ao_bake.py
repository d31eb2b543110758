"""What baking ambient occlusion costs: the engine's ray bake against raw
embreex casting the same number of rays in the same run, and the GPU
depth-map method on the same mesh.

The mesh is a 48 x 24 sphere resting on a 40 x 40 plane (2,906 vertices).
The engine's bake builds the Embree scene, makes each vertex's stratified
cosine-weighted directions in its tangent frame and casts them in batches
(occlusion queries); the raw peer casts as many random rays of the same
length from the same origins, with nothing else to do. Rays per second for
both, and their ratio; seconds for the depth maps at the same count.

    python bench/ao_bake.py [--rays 256] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from demoengine.geometry import primitives
from demoengine.geometry.occlusion import bake_occlusion
from demoengine.gpu import Device
from demoengine.render.occlusion import bake_occlusion_depth_maps


def scene_mesh() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sphere = primitives.uv_sphere(0.5, 48, 24)
    plane = primitives.plane((4.0, 4.0), 40)
    positions = np.concatenate([sphere.positions + [0.0, 0.5, 0.0], plane.positions])
    normals = np.concatenate([sphere.normals, plane.normals])
    indices = np.concatenate([sphere.indices, plane.indices + len(sphere.positions)])
    return positions, normals, indices


def raw_embree(positions, indices, rays: int) -> float:
    """Seconds for raw embreex to cast ``rays`` random occlusion rays from every vertex."""
    from embreex import rtcore_scene
    from embreex.mesh_construction import TriangleMesh
    start = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    TriangleMesh(scene=scene, vertices=positions.astype(np.float32), indices=indices.astype(np.int32))
    rng = np.random.default_rng(0)
    per_batch = max(1, (1 << 18) // rays)
    for first in range(0, len(positions), per_batch):
        chunk = positions[first:first + per_batch]
        directions = rng.normal(size=(len(chunk) * rays, 3)).astype(np.float32)
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        origins = np.repeat(chunk, rays, axis=0).astype(np.float32)
        scene.run(origins, directions, dists=np.full(len(origins), 1e30, np.float32), query="OCCLUDED")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=256)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    positions, normals, indices = scene_mesh()
    total = len(positions) * args.rays
    bake_occlusion(positions, normals, indices, rays=8)  # warm the imports
    raw_embree(positions, indices, 8)
    engine = min(_timed(lambda: bake_occlusion(positions, normals, indices, rays=args.rays)) for _ in range(3))
    raw = min(raw_embree(positions, indices, args.rays) for _ in range(3))
    with Device.headless() as device:
        bake_occlusion_depth_maps(device, positions, normals, indices, directions=8)
        maps = min(_timed(lambda: bake_occlusion_depth_maps(device, positions, normals, indices,
                                                            directions=args.rays)) for _ in range(2))
        renderer = device.capabilities.renderer
    print(f"{len(positions)} vertices x {args.rays} rays ({total:,} rays), on {renderer}")
    print(f"engine bake      {engine:7.3f} s  {total / engine / 1e6:6.2f} M rays/s")
    print(f"raw embreex      {raw:7.3f} s  {total / raw / 1e6:6.2f} M rays/s")
    print(f"depth maps (GPU) {maps:7.3f} s  ({args.rays} directions)")
    print(f"engine / raw: {engine / raw:.2f}x the time")
    if args.json:
        print(json.dumps({"vertices": len(positions), "rays": args.rays, "engine_s": round(engine, 4),
                          "raw_embreex_s": round(raw, 4), "depth_maps_s": round(maps, 4),
                          "engine_mrays_per_s": round(total / engine / 1e6, 3),
                          "raw_mrays_per_s": round(total / raw / 1e6, 3), "engine_over_raw": round(engine / raw, 3)}))


def _timed(work) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
