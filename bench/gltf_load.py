"""Loading a 1,000,000-triangle .glb: demoengine.io.load against trimesh.load
of the same file, in one run (median of several loads each).

The file is a grid of positions, normals, texture coordinates and 32-bit
indices written by demoengine's writer (and accepted by the Khronos
validator, see the tests). Both loaders decode every accessor; the engine's
also checks every size and index against the file before allocating.

    python bench/gltf_load.py [--triangles 1000000] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from demoengine import io
from demoengine.geometry import primitives
from demoengine.scene import Material, Mesh, Node, Primitive, Scene


def write_grid(path: Path, triangles: int) -> int:
    side = int(math.ceil(math.sqrt(triangles / 2)))
    grid = primitives.plane((10.0, 10.0), segments=side)
    primitive = Primitive({"POSITION": grid.positions, "NORMAL": grid.normals, "TEXCOORD_0": grid.texcoords},
                          grid.indices.reshape(-1), material=Material("pbr", {"roughness": 0.5}))
    io.save(Scene([Node("grid", mesh=Mesh([primitive], name="grid"))]), path)
    return grid.triangle_count


def median_seconds(load, path: Path, repeats: int) -> float:
    load(path)  # warm the file cache and imports
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        load(path)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def load_trimesh(path: Path):
    import trimesh
    scene = trimesh.load(str(path), process=False)
    return sum(len(g.faces) for g in scene.geometry.values())


def load_demoengine(path: Path):
    scene = io.load(path)
    return sum(p.triangle_count for n in scene.nodes if n.mesh for p in n.mesh.primitives)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--triangles", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "grid.glb"
        triangles = write_grid(path, args.triangles)
        assert load_demoengine(path) == triangles == load_trimesh(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours = median_seconds(load_demoengine, path, args.repeats)
            theirs = median_seconds(load_trimesh, path, args.repeats)
        size = path.stat().st_size
    import trimesh
    figures = {"triangles": triangles, "file_bytes": size, "demoengine_ms": ours * 1e3,
               "trimesh_ms": theirs * 1e3, "ratio": ours / theirs, "trimesh_version": trimesh.__version__}
    print(f"loading a {triangles:,}-triangle .glb ({size / 1e6:.1f} MB), median of {args.repeats}")
    print(f"  demoengine.io.load  {figures['demoengine_ms']:8.1f} ms")
    print(f"  trimesh.load        {figures['trimesh_ms']:8.1f} ms  (trimesh {trimesh.__version__})")
    print(f"  ratio (ours / trimesh) {figures['ratio']:.2f}: {'not slower' if figures['ratio'] <= 1.0 else 'SLOWER'}")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
