"""Loading a 1,000,000-triangle .glb: demoengine.io.load against trimesh.load
of the same file, in one run (median of several loads each).

The file is a grid of positions, normals, texture coordinates and 32-bit
indices written by demoengine's writer (and accepted by the Khronos
validator, see the tests). Both loaders decode every accessor; the engine's
also checks every size and index against the file before allocating.

Node trees: files of ``--nodes`` nodes, side by side under one root and as
one chain that deep, loaded against parsing the same file's JSON alone
(trimesh is no peer here: it skips nodes without meshes).

The validation pass: for the grid and the wide tree, the time of the pass
alone (every object checked, nothing built) as a share of the whole load,
and ``validate`` (the pass collecting every problem, plus unused data).

Compressed geometry: the same grid written as the compressing tools write
it (bench/handmade_gltf.py: float, KHR_mesh_quantization, Draco,
EXT_meshopt_compression), each loaded in turn round by round (alternated,
so the machine's drift falls on all alike); file sizes and load times
beside the float file's.

    python bench/gltf_load.py [--triangles 1000000] [--nodes 100000] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import warnings
from pathlib import Path

import statistics
import time


from demoengine import io
from demoengine.io.container import open_container
from demoengine.io.gltf_read import Reader
from demoengine.io.validation import validate
from demoengine.geometry import primitives
from demoengine.scene import Material, Mesh, Node, Primitive, Scene
from handmade_gltf import VARIANTS, compressed_mesh
from timing import median_ms


def write_grid(path: Path, triangles: int) -> int:
    side = int(math.ceil(math.sqrt(triangles / 2)))
    grid = primitives.plane((10.0, 10.0), segments=side)
    primitive = Primitive({"POSITION": grid.positions, "NORMAL": grid.normals, "TEXCOORD_0": grid.texcoords},
                          grid.indices.reshape(-1), material=Material("pbr", {"roughness": 0.5}))
    io.save(Scene([Node("grid", mesh=Mesh([primitive], name="grid"))]), path)
    return grid.triangle_count


def write_node_tree(path: Path, count: int, chain: bool) -> None:
    """A .gltf of ``count`` named nodes: one chain, or children of one root."""
    nodes = [{"name": f"n{i}"} for i in range(count)]
    if chain:
        for i in range(count - 1):
            nodes[i]["children"] = [i + 1]
    else:
        nodes[0]["children"] = list(range(1, count))
    path.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": nodes, "scenes": [{"nodes": [0]}], "scene": 0}))


def node_tree_figures(folder: Path, count: int, repeats: int) -> dict:
    """Load ms of each node tree, and its ratio to parsing the JSON alone."""
    out = {}
    for shape in ("wide", "chain"):
        path = folder / f"{shape}.gltf"
        write_node_tree(path, count, shape == "chain")
        assert len(io.load(path).nodes) == count
        ours = median_seconds(io.load, path, max(1, repeats // 2))
        parse = median_seconds(lambda p: json.loads(p.read_text()), path, repeats)
        out[shape] = {"load_ms": ours * 1e3, "json_ms": parse * 1e3, "ratio": ours / parse}
    return out


def validation_figures(path: Path, repeats: int) -> dict:
    """ms of the validation pass alone, of the whole load, and of ``validate``."""
    options = io.LoadOptions()
    checked = median_seconds(lambda p: Reader(open_container(p, options), options), path, repeats)
    loaded = median_seconds(io.load, path, repeats)
    reported = median_seconds(validate, path, repeats)
    return {"pass_ms": checked * 1e3, "load_ms": loaded * 1e3, "pass_share": checked / loaded,
            "validate_ms": reported * 1e3}


def compressed_figures(folder: Path, triangles: int, repeats: int) -> dict:
    """Bytes and median load ms of the grid in every variant, loaded in turn each round."""
    side = int(math.ceil(math.sqrt(triangles / 2)))
    grid = primitives.plane((10.0, 10.0), segments=side)
    paths = {}
    for variant in VARIANTS:
        paths[variant] = folder / f"grid-{variant}.glb"
        paths[variant].write_bytes(compressed_mesh(grid.positions, grid.normals, grid.texcoords, grid.indices,
                                                   variant))
        assert load_demoengine(paths[variant]) == grid.triangle_count
    times: dict[str, list[float]] = {variant: [] for variant in VARIANTS}
    for _ in range(repeats):
        for variant, path in paths.items():
            start = time.perf_counter()
            load_demoengine(path)
            times[variant].append((time.perf_counter() - start) * 1e3)
    base = statistics.median(times["float"])
    return {variant: {"file_bytes": paths[variant].stat().st_size, "load_ms": statistics.median(times[variant]),
                      "ratio_to_float": statistics.median(times[variant]) / base} for variant in VARIANTS}


def median_seconds(load, path: Path, repeats: int) -> float:
    """The median seconds of ``load(path)``, after one load that warms the file cache and imports."""
    return median_ms(lambda: load(path), repeats) / 1e3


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
    parser.add_argument("--nodes", type=int, default=100_000)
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
        trees = node_tree_figures(Path(folder), args.nodes, args.repeats)
        checks = {"grid": validation_figures(path, args.repeats),
                  "wide": validation_figures(Path(folder) / "wide.gltf", max(1, args.repeats // 2))}
        compressed = compressed_figures(Path(folder), args.triangles, args.repeats)
    import trimesh
    figures = {"triangles": triangles, "file_bytes": size, "demoengine_ms": ours * 1e3,
               "trimesh_ms": theirs * 1e3, "ratio": ours / theirs, "trimesh_version": trimesh.__version__,
               "node_trees": {"nodes": args.nodes, **trees}, "validation": checks, "compressed": compressed}
    print(f"loading a {triangles:,}-triangle .glb ({size / 1e6:.1f} MB), median of {args.repeats}")
    print(f"  demoengine.io.load  {figures['demoengine_ms']:8.1f} ms")
    print(f"  trimesh.load        {figures['trimesh_ms']:8.1f} ms  (trimesh {trimesh.__version__})")
    print(f"  ratio (ours / trimesh) {figures['ratio']:.2f}: {'not slower' if figures['ratio'] <= 1.0 else 'SLOWER'}")
    print(f"loading {args.nodes:,} nodes (.gltf), against parsing its JSON alone")
    for shape, tree in trees.items():
        print(f"  {shape:<6} {tree['load_ms']:8.1f} ms  (JSON {tree['json_ms']:6.1f} ms: {tree['ratio']:.1f}x)")
    print("the validation pass (every object checked, nothing built), as a share of the load")
    for name, check in checks.items():
        print(f"  {name:<6} pass {check['pass_ms']:8.1f} ms of {check['load_ms']:8.1f} ms "
              f"({check['pass_share']:.0%}); validate {check['validate_ms']:8.1f} ms")
    print(f"the grid compressed (bench/handmade_gltf.py), loaded in turn each round, median of {args.repeats}")
    for variant, row in compressed.items():
        print(f"  {variant:<9} {row['file_bytes'] / 1e6:6.1f} MB {row['load_ms']:8.1f} ms  "
              f"({row['ratio_to_float']:.2f}x the float file's)")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
