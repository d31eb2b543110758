"""Hostile files, each loaded (and, where it loads, drawn at 64x64) in a
child process of its own with a 20 s timeout and a 4 GiB address-space
limit, counted per kind by what happened: refused with an AssetError,
loaded (and drawn), refused with another of the engine's errors, another
exception (a traceback a user would see), a timeout, or over memory. The
bar: none of the last three, for glTF and for USD.

Every case is generated here from a seed (nothing is committed as an opaque
blob): glTF mutants (random values put at random places of a small valid
file's JSON, random bytes changed in its GLB), glTF files that are valid
but multiply work or memory (scene entries over one big hierarchy, a morph
target bomb, 200,000 keys, a 5,000-deep chain, absurd counts), URIs that
point at pipes, devices, NUL characters or outside the folder; USD stages
that are broken text, truncated crate files, compose in cycles, use FIFOs
as layers or textures, hold NaN points or samples, creases out of range,
and stages deep or wide.

    python bench/hostile.py [--mutants 24] [--timeout 20] [--json]
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: What the child does with one file: set the limit, load it, draw it small; its exit status says how it went.
CHILD = r"""
import resource, sys
limit = int(sys.argv[2])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def outcome():
    from demoengine import io
    from demoengine.errors import AssetError, DemoEngineError
    try:
        asset = io.read_asset(sys.argv[1])
        from demoengine.demos.scene_file import SceneFileDemo
        from demoengine.gpu import Device
        from demoengine.render import Renderer
        with Device.headless() as device:
            renderer = Renderer(device)
            demo = SceneFileDemo(asset, sys.argv[1])
            demo.render(renderer, 0.0, (64, 64), msaa=0)
        return 0
    except AssetError:
        return 3
    except DemoEngineError as exc:
        print(type(exc).__name__, str(exc).splitlines()[0][:200], file=sys.stderr)
        return 4
    except MemoryError:
        return 5
    except Exception as exc:
        print(type(exc).__name__, str(exc).splitlines()[0][:200] if str(exc) else "", file=sys.stderr)
        return 6


sys.exit(outcome())
"""
OUTCOMES = {0: "loaded", 3: "refused", 4: "engine error", 5: "over memory", 6: "other exception"}


# -- glTF ---------------------------------------------------------------------------------------
def _data_uri(payload: bytes) -> str:
    return "data:application/octet-stream;base64," + base64.b64encode(payload).decode()


def base_gltf() -> dict:
    """A small valid file: a skinned, morphing, animated quad with a material, a camera and a light."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    indices = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    joints = np.array([[0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], np.uint8)
    weights = np.array([[1, 0, 0, 0]] * 4, np.float32)
    delta = np.full((4, 3), 0.1, np.float32)
    ibm = np.stack([np.eye(4, dtype=np.float32)] * 2)
    times = np.array([0.0, 1.0], np.float32)
    rotations = np.array([[0, 0, 0, 1], [0, 0, 0.7071068, 0.7071068]], np.float32)
    chunks, views, accessors, offset = [], [], [], 0
    for array, kind, component in ((positions, "VEC3", 5126), (indices, "SCALAR", 5123), (joints, "VEC4", 5121),
                                   (weights, "VEC4", 5126), (delta, "VEC3", 5126), (ibm, "MAT4", 5126),
                                   (times, "SCALAR", 5126), (rotations, "VEC4", 5126)):
        data = array.tobytes()
        data += b"\0" * (-len(data) % 4)
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": array.nbytes})
        accessor = {"bufferView": len(views) - 1, "componentType": component, "count": len(array), "type": kind}
        if array is positions or array is delta or array is times:
            accessor.update(min=np.min(array.reshape(len(array), -1), 0).tolist(),
                            max=np.max(array.reshape(len(array), -1), 0).tolist())
        accessors.append(accessor)
        chunks.append(data)
        offset += len(data)
    blob = b"".join(chunks)
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 3, 4]}],
        "nodes": [{"name": "quad", "mesh": 0, "skin": 0}, {"name": "root", "children": [2]},
                  {"name": "tip", "translation": [0, 1, 0]}, {"name": "camera", "camera": 0, "translation": [0, 0, 3]},
                  {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 2, "WEIGHTS_0": 3}, "indices": 1,
                                    "material": 0, "targets": [{"POSITION": 4}]}], "weights": [0.5]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.2, 1], "roughness": 0.5}}],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": 5}],
        "animations": [{"samplers": [{"input": 6, "output": 7}],
                        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5}]}},
        "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(blob), "uri": _data_uri(blob)}],
    }


def morph_bomb(vertices: int, targets: int) -> dict:
    """A mesh whose ``targets`` morph targets all share one accessor: a few MB that, drawn, once made
    a texture of every target's deltas (1,000 of 100,000 vertices: 3.9 GB at the first frame)."""
    positions = np.random.default_rng(3).random((vertices, 3)).astype(np.float32)
    delta = np.full((vertices, 3), 0.001, np.float32)
    blob = positions.tobytes() + delta.tobytes()
    bounds = {"min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]}
    return {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 0,
                                        "targets": [{"POSITION": 1}] * targets}], "weights": [0.1] * targets}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": vertices, "type": "VEC3", **bounds},
                          {"bufferView": 1, "componentType": 5126, "count": vertices, "type": "VEC3",
                           "min": [0.001] * 3, "max": [0.001] * 3}],
            "bufferViews": [{"buffer": 0, "byteLength": positions.nbytes},
                            {"buffer": 0, "byteOffset": positions.nbytes, "byteLength": delta.nbytes}],
            "buffers": [{"byteLength": len(blob), "uri": _data_uri(blob)}]}


HOSTILE_VALUES = [-1, 0, 1, 2 ** 31, 10 ** 12, -(10 ** 12), 1e30, -1e30, 1e-40, 0.5, "x", "", [], {}, None, True,
                  [1e30] * 16, [0, 0, 0, 0], [float(2 ** 53)] * 3, "../../etc/passwd", "data:,", "%00.bin"]


def json_paths(node, prefix=()):
    """The path (keys and indices) of every value inside a JSON document, parents before children."""
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return
    for key, value in items:
        yield prefix + (key,)
        yield from json_paths(value, prefix + (key,))


def json_mutant(rng, base: dict) -> dict:
    """``base`` with 1-3 of its values (anywhere, the buffer's URI aside) replaced by hostile ones."""
    document = json.loads(json.dumps(base))
    paths = [p for p in json_paths(document) if p[:1] != ("buffers",) or p[-1] != "uri"]
    for _ in range(int(rng.integers(1, 4))):
        path = paths[int(rng.integers(len(paths)))]
        holder = document
        try:
            for key in path[:-1]:
                holder = holder[key]
            holder[path[-1]] = HOSTILE_VALUES[int(rng.integers(len(HOSTILE_VALUES)))]
        except (KeyError, IndexError, TypeError):  # an earlier change took the place away
            continue
    return document


def glb_bytes(document: dict) -> bytes:
    """The document as a GLB of its JSON and its buffer's bytes."""
    import struct
    document = json.loads(json.dumps(document))
    blob = base64.b64decode(document["buffers"][0].pop("uri").split(",", 1)[1])
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    body = struct.pack("<I", len(text)) + b"JSON" + text + struct.pack("<I", len(blob)) + b"BIN\0" + blob
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def gltf_cases(folder: Path, mutants: int, seed: int = 1) -> dict[str, list[Path]]:
    """Hostile glTF files by kind."""
    rng = np.random.default_rng(seed)
    base = base_gltf()
    cases: dict[str, list[Path]] = {}

    def add(kind, name, data):
        path = folder / name
        path.write_bytes(data if isinstance(data, bytes) else json.dumps(data).encode())
        cases.setdefault(kind, []).append(path)
    for i in range(mutants):
        add("gltf: mutated JSON", f"json-{i}.gltf", json_mutant(rng, base))
    whole = glb_bytes(base)
    for i in range(mutants):
        damaged = bytearray(whole)
        for at in rng.integers(0, len(damaged), int(rng.integers(1, 8))):
            damaged[at] = int(rng.integers(256))
        add("gltf: mutated GLB bytes", f"bytes-{i}.glb", bytes(damaged))
    tree = [{"children": list(range(1, 3000))}] + [{} for _ in range(2999)]
    add("gltf: work multiplied", "scenes.gltf", {"asset": {"version": "2.0"}, "nodes": tree,
                                                  "scenes": [{"nodes": [0]}] * 3000})
    chain = [{"children": [i + 1]} for i in range(4999)] + [{}]
    add("gltf: work multiplied", "chain.gltf", {"asset": {"version": "2.0"}, "nodes": chain, "scenes": [{"nodes": [0]}]})
    add("gltf: work multiplied", "morph-bomb.gltf", morph_bomb(100_000, 1000))
    keys = np.arange(200000, dtype=np.float32) / 30
    blob = keys.tobytes() + np.tile(np.array([0, 0, 0, 1], np.float32), 200000).tobytes()
    many = json.loads(json.dumps(base))
    many["buffers"].append({"byteLength": len(blob), "uri": _data_uri(blob)})
    many["bufferViews"] += [{"buffer": 1, "byteOffset": 0, "byteLength": keys.nbytes},
                            {"buffer": 1, "byteOffset": keys.nbytes, "byteLength": keys.nbytes * 4}]
    many["accessors"] += [{"bufferView": 8, "componentType": 5126, "count": 200000, "type": "SCALAR",
                           "min": [0.0], "max": [float(keys[-1])]},
                          {"bufferView": 9, "componentType": 5126, "count": 200000, "type": "VEC4"}]
    many["animations"][0]["samplers"][0] = {"input": 8, "output": 9}
    add("gltf: work multiplied", "keys.gltf", many)
    for name, change in (("count", ("accessors", 0, "count", 10 ** 9)), ("length", ("buffers", 0, "byteLength", 2 ** 40)),
                         ("views", ("bufferViews", 0, "byteLength", 2 ** 40))):
        document = json.loads(json.dumps(base))
        document[change[0]][change[1]][change[2]] = change[3]
        add("gltf: absurd sizes", f"{name}.gltf", document)
    os.mkfifo(folder / "pipe.bin")
    for name, uri in (("pipe", "pipe.bin"), ("device", "/dev/zero"), ("nul", "a\u0000b.bin"), ("nul-escaped", "a%00b.bin"),
                      ("outside", "../../x.bin"), ("scheme", "http://example.com/x.bin")):
        document = json.loads(json.dumps(base))
        document["buffers"][0]["uri"] = uri
        add("gltf: URIs", f"uri-{name}.gltf", document)
    for name, place, value in (("nan", ("nodes", 2, "translation"), [float("nan"), 0, 0]),
                               ("huge", ("nodes", 2, "translation"), [3e38, 0, 0]),
                               ("joints", ("skins", 0, "joints"), [1]),
                               ("surface", ("materials", 0, "extensions"), {"DEMOENGINE_surface": {"surface": "none"}})):
        document = json.loads(json.dumps(base))
        document[place[0]][place[1]][place[2]] = value
        add("gltf: wrong values", f"value-{name}.gltf",
            json.dumps(document, allow_nan=True).encode() if name == "nan" else document)
    return cases


# -- USD ----------------------------------------------------------------------------------------
def usd_quad(path: Path):
    """A new stage at ``path`` holding one quad mesh at /m: (stage, mesh), to be spoilt and saved."""
    from pxr import Usd, UsdGeom
    stage = Usd.Stage.CreateNew(str(path))
    mesh = UsdGeom.Mesh.Define(stage, "/m")
    mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
    mesh.CreateFaceVertexCountsAttr([4])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    return stage, mesh


def write_usd_crease_past_the_points(path: Path) -> None:
    """A subdivision quad whose crease names vertex 99 of its 4."""
    stage, mesh = usd_quad(path)
    mesh.CreateSubdivisionSchemeAttr("catmullClark")
    mesh.CreateCreaseIndicesAttr([0, 99])
    mesh.CreateCreaseLengthsAttr([2])
    mesh.CreateCreaseSharpnessesAttr([2.0])
    stage.Save()


def usd_cases(folder: Path) -> dict[str, list[Path]]:
    """Hostile USD files by kind (needs Pixar's library: the usd extra)."""
    from pxr import Gf, Usd, UsdGeom, UsdLux
    cases: dict[str, list[Path]] = {}

    def quad(name):
        return usd_quad(folder / name)

    def add(kind, name):
        cases.setdefault(kind, []).append(folder / name)
    (folder / "broken.usda").write_text('#usda 1.0\ndef Mesh "m" {\n  point3f[] points = [(0, 0\n')
    add("usd: damaged", "broken.usda")
    stage, _ = quad("whole.usdc")
    stage.Save()
    whole = (folder / "whole.usdc").read_bytes()
    for cut in (64, 200, len(whole) // 2):
        (folder / f"cut-{cut}.usdc").write_bytes(whole[:cut])
        add("usd: damaged", f"cut-{cut}.usdc")
    for a, b in (("cycle_a", "cycle_b"), ("cycle_b", "cycle_a")):
        (folder / f"{a}.usda").write_text(f'#usda 1.0\ndef Xform "{a}" (references = @./{b}.usda@</{b}>) {{}}\n')
    add("usd: composition", "cycle_a.usda")
    os.mkfifo(folder / "pipe.usda")
    (folder / "sublayer.usda").write_text('#usda 1.0\n(\n    subLayers = [@./pipe.usda@]\n)\n')
    add("usd: composition", "sublayer.usda")
    os.mkfifo(folder / "pipe.png")
    (folder / "texture.usda").write_text(
        '#usda 1.0\ndef Material "m" {\n  token outputs:surface.connect = </m/pbr.outputs:surface>\n'
        '  def Shader "pbr" {\n    uniform token info:id = "UsdPreviewSurface"\n'
        '    color3f inputs:diffuseColor.connect = </m/tex.outputs:rgb>\n    token outputs:surface\n  }\n'
        '  def Shader "tex" {\n    uniform token info:id = "UsdUVTexture"\n    asset inputs:file = @./pipe.png@\n'
        '    float3 outputs:rgb\n  }\n}\n'
        'def Mesh "quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {\n  int[] faceVertexCounts = [4]\n'
        '  int[] faceVertexIndices = [0, 1, 2, 3]\n  point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]\n'
        '  rel material:binding = </m>\n}\n')
    add("usd: composition", "texture.usda")
    stage, mesh = quad("nan-points.usda")
    mesh.GetPointsAttr().Set([(0, 0, 0), (float("nan"), 0, 0), (1, 1, 0), (0, 1, 0)])
    stage.Save()
    add("usd: wrong values", "nan-points.usda")
    write_usd_crease_past_the_points(folder / "crease.usda")
    add("usd: wrong values", "crease.usda")
    stage, _ = quad("nan-sample.usda")
    op = UsdGeom.Xform.Define(stage, "/x").AddTranslateOp()
    for t, x in ((0, 0.0), (12, float("nan")), (24, 1.0)):
        op.Set(Gf.Vec3d(x, 0, 0), t)
    intensity = UsdLux.SphereLight.Define(stage, "/lamp").CreateIntensityAttr()
    intensity.Set(1.0, 0)
    intensity.Set(float("nan"), 12)
    stage.Save()
    add("usd: wrong values", "nan-sample.usda")
    stage, mesh = quad("faces.usda")
    mesh.GetFaceVertexIndicesAttr().Set([0, 1, 2, 70000])
    stage.Save()
    add("usd: wrong values", "faces.usda")
    stage = Usd.Stage.CreateNew(str(folder / "deep.usdc"))
    path = ""
    for depth in range(2000):
        path += f"/n{depth}"
        UsdGeom.Xform.Define(stage, path)
    stage.Save()
    add("usd: work multiplied", "deep.usdc")
    stage = Usd.Stage.CreateNew(str(folder / "wide.usdc"))
    UsdGeom.Xform.Define(stage, "/root")
    for i in range(5000):
        UsdGeom.Xform.Define(stage, f"/root/n{i}")
    stage.Save()
    add("usd: work multiplied", "wide.usdc")
    return cases


def run_case(path: Path, timeout: float, limit: int) -> tuple[str, str]:
    """What loading ``path`` in a child process did (OUTCOMES, "timeout"), and what it said."""
    try:
        result = subprocess.run([sys.executable, "-c", CHILD, str(path), str(limit)], capture_output=True, text=True,
                                timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", ""
    if result.returncode < 0:  # killed: the address-space limit met inside a library that does not raise
        return "over memory", f"signal {-result.returncode}"
    said = result.stderr.strip().splitlines()[-1] if result.stderr.strip() else ""
    outcome = OUTCOMES.get(result.returncode, "other exception")
    if outcome == "other exception" and "MemoryError" in result.stderr:
        outcome = "over memory"
    return outcome, said


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=int, default=24, help="random glTF mutants of each kind (default 24)")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds a case may take (default 20)")
    parser.add_argument("--memory", type=float, default=4.0, help="GiB of address space a case may take (default 4)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    limit = int(args.memory * 1024 ** 3)
    columns = ("refused", "loaded", "engine error", "other exception", "timeout", "over memory")
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        (folder / "gltf").mkdir()
        cases = gltf_cases(folder / "gltf", args.mutants)
        try:
            (folder / "usd").mkdir()
            cases.update(usd_cases(folder / "usd"))
        except ImportError:
            print("USD: not measured (pip install 'demoengine[usd]')")
        table, problems = {}, []
        print(f"{'kind':<28}" + "".join(f"{c:>16}" for c in columns))
        for kind, paths in cases.items():
            counts = dict.fromkeys(columns, 0)
            for path in paths:
                outcome, said = run_case(path, args.timeout, limit)
                counts[outcome] += 1
                if outcome in ("other exception", "timeout", "over memory"):
                    problems.append({"kind": kind, "file": path.name, "outcome": outcome, "said": said})
            table[kind] = counts
            print(f"{kind:<28}" + "".join(f"{counts[c]:>16}" for c in columns))
    bad = {fmt: sum(row[c] for kind, row in table.items() if kind.startswith(fmt)
                    for c in ("other exception", "timeout", "over memory")) for fmt in ("gltf", "usd")}
    seconds = time.perf_counter() - started
    print(f"bar: 0 other exceptions, timeouts or over memory: glTF {bad['gltf']}, USD {bad['usd']} "
          f"({sum(len(p) for p in cases.values())} cases in {seconds:.0f} s)")
    for problem in problems:
        print(f"  {problem['kind']}: {problem['file']}: {problem['outcome']} {problem['said']}")
    if args.json:
        print(json.dumps({"kinds": table, "bad": bad, "problems": problems, "seconds": round(seconds, 1),
                          "timeout_s": args.timeout, "memory_gib": args.memory}))


if __name__ == "__main__":
    main()
