"""Catmull-Clark subdivision against OpenSubdiv, measured in the same run:
the numbers that decide whether the Ogre demo can animate in real time.

The mesh is a cube-sphere of 4,056 quads (a cube with 26 x 26 quads a face,
pushed out to a sphere), whose 8 cube corners are extraordinary (valence 3).
Each quantity is timed in alternating rounds, this core then OpenSubdiv
(C++, one thread, through bench/osd_driver.cpp, which this script compiles
with g++ when OpenSubdiv is installed: ``apt-get install libosd-dev``),
and the medians are compared:

- stencil table build, levels 1-3: from the raw face arrays to the table
  (this core: ControlMesh + stencil_table; OpenSubdiv: TopologyRefiner +
  RefineUniform + StencilTableFactory);
- per frame, positions: the refined vertices of a moved frame
  (StencilEvaluator.apply; StencilTable::UpdateValues);
- limit stencil build, levels 2-3: the limit position and both tangents at
  every refined vertex, fused for evaluation (limit_stencils and its
  LimitTable; LimitStencilTableFactory at the same (face, u, v) locations);
- per frame, positions + normals: limit positions, tangents and unit normals
  at those locations (LimitTable.evaluate, one pass over the fused table;
  LimitStencilTable::UpdateValues + UpdateDerivs + the same normals);
- patch table build at isolation 3 (build_patch_table; RefineAdaptive +
  PatchTableFactory with Gregory basis end caps).

OpenSubdiv's refined and limit positions are checked against this core's
(refined ones by nearest neighbour, as the two order vertices differently).
This core's per-frame kernel is numba's on both cores when the ``fast``
extra is installed, SciPy's otherwise; the header says which. The bars
(issue 12) apply at levels 2 and 3.

    python bench/subdivision.py [--rounds 7] [--repeats 10] [--json]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from demoengine.geometry.subdivision import (ControlMesh, StencilEvaluator, build_patch_table, limit_stencils,
                                             stencil_table)
from demoengine.geometry.subdivision.evaluate import kernel_name
from timing import median_ms

DRIVER = Path(__file__).with_name("osd_driver.cpp")
HEADER = Path("/usr/include/opensubdiv/far/stencilTableFactory.h")


def cube_sphere(divisions: int = 26) -> ControlMesh:
    """A cube of divisions x divisions quads a face, its vertices on the unit sphere."""
    return ControlMesh(*cube_sphere_arrays(divisions))


def cube_sphere_arrays(divisions: int = 26) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cube-sphere's face counts, face vertex indices and positions."""
    t = np.linspace(-1.0, 1.0, divisions + 1)
    a, b = np.meshgrid(t, t, indexing="ij")
    points, quads = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            grid = np.zeros((divisions + 1, divisions + 1, 3))
            u_axis, v_axis = [k for k in range(3) if k != axis]
            grid[..., axis] = sign
            grid[..., u_axis], grid[..., v_axis] = a, b
            base = sum(len(p) for p in points)
            points.append(grid.reshape(-1, 3))
            i, j = np.meshgrid(np.arange(divisions), np.arange(divisions), indexing="ij")
            corner = base + i * (divisions + 1) + j
            quads.append(np.stack([corner, corner + divisions + 1, corner + divisions + 2, corner + 1], -1)
                         .reshape(-1, 4))
    points = np.concatenate(points)
    quads = np.concatenate(quads)
    unique, inverse = np.unique(np.round(points, 9), axis=0, return_inverse=True)
    quads = inverse.reshape(-1)[quads]
    corners = unique[quads]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 3] - corners[:, 0])
    inward = np.sum(normal * corners.mean(axis=1), axis=1) < 0
    quads[inward] = quads[inward][:, ::-1]  # every quad counter-clockwise seen from outside
    sphere = unique / np.linalg.norm(unique, axis=1, keepdims=True)
    return np.full(len(quads), 4), quads.ravel(), sphere


def moved_frame(positions: np.ndarray) -> np.ndarray:
    """The control vertices of an animated frame, as osd_driver.cpp moves them."""
    scale = 1.0 + 0.05 * np.sin(0.7 * np.arange(len(positions), dtype=np.float32))
    return (positions * scale[:, None]).astype(np.float32)


def vertex_locations(mesh: ControlMesh, level: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(control face, u, v) of every level-``level`` vertex, for an all-quad
    control mesh: where OpenSubdiv's limit stencils are asked for the same
    points as this core's limit masks give."""
    domains = np.tile(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), (mesh.base.face_count, 1, 1))
    base_face = np.arange(mesh.base.face_count)
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for k in range(level):  # the child faces of level k are numbered by their parent's corners
        parent = mesh.level(k)
        c = np.arange(len(parent.corner_vertex))
        within = c - parent.face_offsets[parent.corner_face]
        here, after, before = corners[within % 4], corners[(within + 1) % 4], corners[(within + 3) % 4]
        local = np.stack([(after - here) / 2, (before - here) / 2, here], axis=2)
        outer = domains[parent.corner_face]
        child = np.einsum("nij,njk->nik", outer[:, :, :2], local)
        child[:, :, 2] += outer[:, :, 2]
        domains, base_face = child, base_face[parent.corner_face]
    top = mesh.level(level)
    first = np.full(top.vertex_count, -1)
    first[top.corner_vertex[::-1]] = np.arange(len(top.corner_vertex))[::-1]  # each vertex's first corner
    within = first - top.face_offsets[top.corner_face[first]]
    uv = np.einsum("nij,nj->ni", domains[top.corner_face[first]],
                   np.concatenate([corners[within], np.ones((len(first), 1))], axis=1))
    return base_face[top.corner_face[first]], uv[:, 0], uv[:, 1]


class OpenSubdiv:
    """bench/osd_driver.cpp, compiled once (cached by its source's hash) and
    kept running over the benchmark's mesh; ``ask`` sends one command."""

    def __init__(self, counts: np.ndarray, indices: np.ndarray, positions: np.ndarray, folder: Path):
        source = DRIVER.read_bytes()
        cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "demoengine-bench"
        binary = cache / f"osd_driver-{hashlib.sha256(source).hexdigest()[:12]}"
        if not binary.is_file():
            cache.mkdir(parents=True, exist_ok=True)
            built = subprocess.run(["g++", "-O2", "-std=c++17", str(DRIVER), "-losdCPU", "-o", str(binary)],
                                   capture_output=True, text=True)
            if built.returncode:
                raise RuntimeError(f"g++ could not build {DRIVER.name}: {built.stderr[-400:]}")
        self.folder = folder
        mesh_file = folder / "mesh.bin"
        mesh_file.write_bytes(np.array([len(positions), len(counts)], np.int32).tobytes()
                              + np.asarray(counts, np.int32).tobytes() + np.asarray(indices, np.int32).tobytes()
                              + np.asarray(positions, np.float32).tobytes())
        self.process = subprocess.Popen([str(binary), str(mesh_file)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True)
        self.version = _opensubdiv_version()

    def ask(self, command: str) -> dict:
        """The driver's JSON answer to one command."""
        self.process.stdin.write(command + "\n")
        self.process.stdin.flush()
        answer = json.loads(self.process.stdout.readline())
        if "error" in answer:
            raise RuntimeError(answer["error"])
        return answer

    def refined(self, level: int) -> np.ndarray:
        """OpenSubdiv's refined vertices of the moved frame."""
        path = self.folder / "refined.bin"
        self.ask(f"dump {level} {path}")
        return np.fromfile(path, dtype=np.float32).reshape(-1, 3)

    def limits(self, locations, repeats: int) -> float:
        """Build the limit stencil table at ``locations`` (face, u, v); return the median build ms."""
        faces, u, v = locations
        path = self.folder / "locations.bin"
        path.write_bytes(np.array([len(faces)], np.int32).tobytes() + faces.astype(np.int32).tobytes()
                         + u.astype(np.float32).tobytes() + v.astype(np.float32).tobytes())
        return self.ask(f"limit {path} {repeats}")["ms"]

    def limit_values(self) -> tuple[np.ndarray, np.ndarray]:
        """(limit positions, unit normals) of the moved frame at the last locations."""
        path = self.folder / "limit.bin"
        self.ask(f"limit_dump {path}")
        both = np.fromfile(path, dtype=np.float32).reshape(2, -1, 3)
        return both[0], both[1]

    def close(self) -> None:
        """Stop the driver."""
        self.process.stdin.close()
        self.process.wait()


def _opensubdiv_version() -> str:
    try:
        return subprocess.run(["dpkg-query", "-W", "-f=${Version}", "libosd-dev"], capture_output=True,
                              text=True).stdout.strip() or "unknown version"
    except OSError:
        return "unknown version"


def opensubdiv_peer(arrays, folder: Path):
    """OpenSubdiv, or why it is not measured."""
    if not HEADER.is_file():
        return None, "OpenSubdiv not installed: not measured (apt-get install libosd-dev)"
    if shutil.which("g++") is None:
        return None, "g++ not found: OpenSubdiv not measured"
    try:
        return OpenSubdiv(*arrays, folder), None
    except (OSError, RuntimeError) as exc:
        return None, f"OpenSubdiv not measured: {exc}"


def alternate(ours, theirs, rounds: int, repeats: int) -> tuple[float, float]:
    """Median ms of ``ours()`` and of ``theirs(repeats)`` (a median of its own
    over ``repeats`` runs), in ``rounds`` alternating rounds."""
    mine, peer = [], []
    for _ in range(rounds):
        mine.append(median_ms(ours, repeats, warm=0))
        peer.append(theirs(repeats))
    return float(np.median(mine)), float(np.median(peer))


def apart(ours: np.ndarray, theirs: np.ndarray) -> float:
    """The largest distance from one of OpenSubdiv's points to the nearest of ours."""
    return float(cKDTree(ours).query(theirs)[0].max()) if len(ours) == len(theirs) else float("inf")


def run(rounds: int, repeats: int) -> dict:
    arrays = cube_sphere_arrays()
    counts, indices, positions = arrays
    frame = moved_frame(positions.astype(np.float32))
    with tempfile.TemporaryDirectory() as folder:
        peer, missing = opensubdiv_peer(arrays, Path(folder))
        try:
            return _measure(arrays, frame, peer, missing, rounds, repeats)
        finally:
            if peer is not None:
                peer.close()


def _measure(arrays, frame, peer, missing, rounds: int, repeats: int) -> dict:
    rows = []
    none = (lambda n: float("nan"))
    build_repeats = max(1, repeats // 5)
    for level in (1, 2, 3):
        mesh = ControlMesh(*arrays)
        table = stencil_table(mesh, level)
        row = {"level": level, "refined_vertices": table.shape[0], "triangles": 2 * mesh.level(level).face_count,
               "nonzeros": int(table.nnz)}
        row["build_ms"], row["osd_build_ms"] = alternate(
            lambda: stencil_table(ControlMesh(*arrays), level),
            (lambda n: peer.ask(f"stencils {level} {n}")["ms"]) if peer else none, rounds, build_repeats)
        evaluator = StencilEvaluator(table)
        row["positions_ms"], row["osd_positions_ms"] = alternate(
            lambda: evaluator.apply(frame), (lambda n: peer.ask(f"update {level} {n}")["ms"]) if peer else none,
            rounds, repeats)
        if peer is not None:
            row["osd_weights"] = peer.ask(f"stencils {level} 1")["weights"]
            row["osd_apart"] = apart(evaluator.apply(frame), peer.refined(level))
        if level >= 2:
            locations = vertex_locations(mesh, level)
            limits = limit_stencils(mesh, level)

            def positions_and_normals():
                p, _, _, n = limits.evaluate(frame)
                return p, n

            row["limit_build_ms"], row["osd_limit_build_ms"] = alternate(
                lambda: limit_stencils(ControlMesh(*arrays), level).table,
                (lambda n: peer.limits(locations, n)) if peer else none, rounds, build_repeats)
            row["positions_normals_ms"], row["osd_positions_normals_ms"] = alternate(
                positions_and_normals, (lambda n: peer.ask(f"limit_update {n}")["ms"]) if peer else none,
                rounds, repeats)
            if peer is not None:
                ours_p, ours_n = positions_and_normals()
                theirs_p, theirs_n = peer.limit_values()
                row["osd_limit_apart"] = float(np.abs(ours_p - theirs_p).max())
                row["osd_normal_degrees"] = float(np.degrees(np.arccos(np.clip(
                    np.sum(ours_n * theirs_n, axis=1), -1, 1))).max())
        rows.append(row)
    patches = build_patch_table(ControlMesh(*arrays), isolation=3)
    regular, irregular = patches.patch_counts
    patch = {"isolation": 3, "regular": regular, "irregular": irregular, "nonzeros": patches.nonzeros}
    patch["build_ms"], patch["osd_build_ms"] = alternate(
        lambda: build_patch_table(ControlMesh(*arrays), isolation=3),
        (lambda n: peer.ask(f"patches 3 {n}")["ms"]) if peer else none, rounds, 1)
    if peer is not None:
        counted = peer.ask("patches 3 1")
        patch.update(osd_regular=counted["regular"], osd_irregular=counted["irregular"])
    return {"mesh": "cube-sphere, 4,056 quads, 8 valence-3 vertices", "rounds": rounds, "repeats": repeats,
            "levels": rows, "patch_table": patch, "kernel": kernel_name(),
            "opensubdiv": f"OpenSubdiv {peer.version} (libosd-dev), one thread" if peer else missing}


#: The bars of issue 12: this core's time over OpenSubdiv's, at most.
BARS = {"positions_ms": 1.5, "positions_normals_ms": 1.5, "build_ms": 4.0, "limit_build_ms": 4.0}
PATCH_BAR = 10.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=7, help="alternating rounds (default 7)")
    parser.add_argument("--repeats", type=int, default=10, help="runs per round of each per-frame figure")
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    result = run(args.rounds, args.repeats)
    kernel = "numba, both cores" if result["kernel"] == "numba" else "SciPy (no numba: the fast extra)"
    print(f"{result['mesh']}; {result['opensubdiv']}; this core's per-frame kernel: {kernel}; "
          f"medians of {result['rounds']} alternating rounds")
    names = {"build_ms": "stencil table build", "positions_ms": "per frame, positions",
             "limit_build_ms": "limit stencil build", "positions_normals_ms": "per frame, positions + normals"}
    print(f"{'level':>5} {'quantity':<32} {'this core':>10} {'OpenSubdiv':>11} {'ratio':>6} {'bar':>5}")
    for r in result["levels"]:
        for key, name in names.items():
            if key not in r:
                continue
            ours, theirs = r[key], r[f"osd_{key}"]
            ratio = ours / theirs if theirs == theirs else float("nan")
            barred = r["level"] >= 2
            verdict = "" if ratio != ratio or not barred else ("met" if ratio <= BARS[key] else "NOT MET")
            r[f"{key[:-3]}_ratio"] = ratio
            bar = f"{BARS[key]:5.1f}" if barred else f"{'-':>5}"
            print(f"{r['level']:>5} {name:<32} {ours:8.2f} ms {theirs:8.2f} ms {ratio:6.2f} {bar} {verdict}")
    p = result["patch_table"]
    ratio = p["build_ms"] / p["osd_build_ms"] if p["osd_build_ms"] == p["osd_build_ms"] else float("nan")
    p["ratio"] = ratio
    print(f"{'iso 3':>5} {'patch table build':<32} {p['build_ms']:8.2f} ms {p['osd_build_ms']:8.2f} ms {ratio:6.2f} "
          f"{PATCH_BAR:5.1f} {'' if ratio != ratio else 'met' if ratio <= PATCH_BAR else 'NOT MET'}")
    print(f"patches: {p['regular']:,} regular + {p['irregular']:,} Gregory end caps here"
          + (f"; OpenSubdiv {p['osd_regular']:,} regular + {p['osd_irregular']:,} Gregory end caps"
             if "osd_regular" in p else ""))
    for r in result["levels"]:
        line = f"level {r['level']}: {r['refined_vertices']:,} vertices, {r['nonzeros']:,} weights"
        if "osd_weights" in r:
            line += (f" (OpenSubdiv {r['osd_weights']:,}); refined positions {r['osd_apart']:.1e} apart")
        if "osd_limit_apart" in r:
            line += (f"; limit positions {r['osd_limit_apart']:.1e} apart, normals within "
                     f"{r['osd_normal_degrees']:.2g} degrees")
        print(line)
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
