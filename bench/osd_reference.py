"""Make tests/data/opensubdiv_reference.json: OpenSubdiv 3.5's answers for
small creased and boundary shapes (the patch counts of its feature-adaptive
table with Gregory end caps, how many patches have transition masks, its
refined vertex positions, and its control vertices' limit normals from
Sdc's masks, which say which side of a crease and which face of a corner
it takes), and its
surface inside the Gregory end caps of a cube (limit positions and normals
at points near the extraordinary corners, isolation 3), which the tests
compare this core with. The shapes' arrays are stored beside the
answers, so the tests build exactly what OpenSubdiv was given.

Needs OpenSubdiv (apt-get install libosd-dev) and g++, through
bench/osd_driver.cpp. Run from the repository root:

    .venv/bin/python bench/osd_reference.py
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from subdivision import DRIVER, HEADER, moved_frame

INFINITE = 10.0
OUTPUT = Path(__file__).resolve().parent.parent / "tests" / "data" / "opensubdiv_reference.json"


def cube() -> tuple[list, list, list]:
    positions = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return [4] * 6, sum(faces, []), positions


def grid(n: int) -> tuple[list, list, list]:
    """An open n x n grid of vertices with a gentle bump (x = column, y = row)."""
    positions = [[j, i, 0.1 * np.sin(j) * np.cos(i)] for i in range(n) for j in range(n)]
    faces = [[i * n + j, i * n + j + 1, (i + 1) * n + j + 1, (i + 1) * n + j] for i in range(n - 1) for j in range(n - 1)]
    return [4] * len(faces), sum(faces, []), positions


def shapes() -> dict:
    counts, indices, positions = cube()
    ring = [[1, 3], [3, 7], [7, 5], [5, 1]]  # the edges around face 5 (x = 1)
    n = 8
    g_counts, g_indices, g_positions = grid(n)
    middle = n // 2
    across = [[middle * n + j, middle * n + j + 1] for j in range(n - 1)]
    down = [[i * n + middle, (i + 1) * n + middle] for i in range(n - 1)]
    return {
        "cube with a sharp ring around a face": dict(counts=counts, indices=indices, positions=positions,
                                                     creases=ring, sharpness=[INFINITE] * 4),
        "grid with crossing sharp lines": dict(counts=g_counts, indices=g_indices, positions=g_positions,
                                               creases=across + down, sharpness=[INFINITE] * (len(across) + len(down))),
        "grid with one sharp line": dict(counts=g_counts, indices=g_indices, positions=g_positions,
                                         creases=across, sharpness=[INFINITE] * len(across)),
        "grid with corners": dict(counts=g_counts, indices=g_indices, positions=g_positions, creases=[], sharpness=[],
                                  boundary=1),
        "cube with semi-sharp edges": dict(counts=counts, indices=indices, positions=positions,
                                           creases=[[0, 1], [1, 3]], sharpness=[2.5, 1.5]),
        "cube with a Chaikin crease ending in darts": dict(counts=counts, indices=indices, positions=positions,
                                                           creases=[[0, 1], [1, 3], [3, 2]],
                                                           sharpness=[2.0, 1.3, 0.6], chaikin=1),
        "cube with a Chaikin edge point that becomes a dart": dict(counts=counts, indices=indices,
                                                                   positions=positions, creases=[[0, 2], [2, 3]],
                                                                   sharpness=[2.72, 0.47], chaikin=1),
    }


def mesh_file(shape: dict) -> bytes:
    creases = np.asarray(shape["creases"], np.int32).reshape(-1, 2)
    parts = [np.array([len(shape["positions"]), len(shape["counts"])], np.int32),
             np.asarray(shape["counts"], np.int32), np.asarray(shape["indices"], np.int32),
             np.asarray(shape["positions"], np.float32), np.array([len(creases)], np.int32), creases,
             np.asarray(shape["sharpness"], np.float32), np.array([0], np.int32),
             np.array([shape.get("boundary", 0), shape.get("chaikin", 0)], np.int32)]
    return b"".join(p.tobytes() for p in parts)


def fan_reference(binary: Path, folder: Path) -> dict:
    """Three quads on one edge (OpenSubdiv's "fan"): its refined positions at levels 1 to 3."""
    positions = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, -0.5, 0.9], [0, -0.5, 0.9], [1, -0.5, -0.9],
                 [0, -0.5, -0.9]]
    faces = [[0, 1, 2, 3], [1, 0, 5, 4], [0, 1, 6, 7]]
    shape = dict(counts=[4, 4, 4], indices=sum(faces, []), positions=positions, creases=[], sharpness=[])
    (folder / "fan.bin").write_bytes(mesh_file(shape))
    refined = {}
    for level in (1, 2, 3):
        out = folder / f"fan-{level}.bin"
        subprocess.run([str(binary), str(folder / "fan.bin")], input=f"refine {level} {out}\n", capture_output=True,
                       text=True, check=True)
        refined[str(level)] = np.fromfile(out, dtype=np.float32).reshape(-1, 3).round(6).tolist()
    return {**shape, "refined": refined}


def gregory_reference(binary: Path, folder: Path) -> dict:
    """OpenSubdiv's limit surface (its patches, Gregory end caps at isolation
    3) at points of the cube's faces near their corners, all extraordinary,
    for the control vertices the driver moves (stored too)."""
    counts, indices, positions = cube()
    shape = dict(counts=counts, indices=indices, positions=positions, creases=[], sharpness=[])
    (folder / "cube.bin").write_bytes(mesh_file(shape))
    rng = np.random.default_rng(12)
    faces = np.repeat(np.arange(6), 16)
    corner = np.tile(np.repeat(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]), 4, axis=0), (6, 1))
    offset = rng.uniform(0.005, 0.12, size=(len(faces), 2))  # inside the corner cell of 1/8
    uv = np.abs(corner - offset)
    locations = folder / "locations.bin"
    locations.write_bytes(np.array([len(faces)], np.int32).tobytes() + faces.astype(np.int32).tobytes()
                          + uv[:, 0].astype(np.float32).tobytes() + uv[:, 1].astype(np.float32).tobytes())
    dump = folder / "limit.bin"
    subprocess.run([str(binary), str(folder / "cube.bin")], input=f"limit {locations} 1\nlimit_dump {dump}\n",
                   capture_output=True, text=True, check=True)
    values = np.fromfile(dump, dtype=np.float32).reshape(2, -1, 3)
    frame = moved_frame(np.asarray(positions, np.float32))
    return {"shape": "cube", "isolation": 3, "positions": frame.tolist(), "faces": faces.tolist(),
            "uv": uv.astype(np.float32).astype(float).tolist(), "limit": values[0].round(7).tolist(),
            "normals": values[1].round(7).tolist()}


def main() -> None:
    if not HEADER.is_file():
        raise SystemExit("OpenSubdiv is not installed (apt-get install libosd-dev)")
    with tempfile.TemporaryDirectory() as folder:
        binary = Path(folder) / "osd_driver"
        subprocess.run(["g++", "-O2", "-std=c++17", str(DRIVER), "-losdCPU", "-o", str(binary)], check=True)
        version = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "libosd-dev"], capture_output=True,
                                 text=True).stdout.strip()
        result = {"opensubdiv": version, "command": "python bench/osd_reference.py", "shapes": {}}
        for name, shape in shapes().items():
            path = Path(folder) / "mesh.bin"
            path.write_bytes(mesh_file(shape))
            refined, limits = Path(folder) / "refined.bin", Path(folder) / "limits.bin"
            commands = f"patches 3 1\npatches 2 1\nrefine 2 {refined}\nvertex_limit {limits}\n"
            answers = subprocess.run([str(binary), str(path)], input=commands, capture_output=True, text=True,
                                     check=True).stdout.splitlines()
            iso3, iso2 = json.loads(answers[0]), json.loads(answers[1])
            positions = np.fromfile(refined, dtype=np.float32).reshape(-1, 3)
            result["shapes"][name] = {**shape, "patches": {"3": [iso3["regular"], iso3["irregular"]],
                                                           "2": [iso2["regular"], iso2["irregular"]]},
                                      "with_transitions": {"3": iso3["with_transitions"],
                                                           "2": iso2["with_transitions"]},
                                      "refined_level_2": positions.round(6).tolist(),
                                      "vertex_limit_normals": np.fromfile(limits, dtype=np.float32).reshape(
                                          2, -1, 3)[1].round(6).tolist()}
        result["gregory"] = gregory_reference(binary, Path(folder))
        result["non_manifold"] = fan_reference(binary, Path(folder))
    OUTPUT.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {OUTPUT}")
    for name, shape in result["shapes"].items():
        print(f"  {name}: patches at isolation 3 {shape['patches']['3']}, 2 {shape['patches']['2']}")


if __name__ == "__main__":
    main()
