"""Catmull-Clark stencil evaluation for an animated control mesh, the number
that decides whether the Ogre demo can animate in real time.

The mesh is a cube-sphere of 4,056 quads (a cube with 26 x 26 quads a face,
pushed out to a sphere), whose 8 cube corners are extraordinary (valence 3).
For levels 1, 2 and 3: the time to build the stencil tables (once per
topology), then the per-frame re-evaluation as the median of many runs:
positions alone (one sparse product, like OpenSubdiv's Far
StencilTable::UpdateValues), and positions plus normals (three products:
position and the two limit tangents, then cross products). Then the
feature-adaptive patch table's size.

The peer, measured in the same run when it is installed: OpenSubdiv itself
(C++, one thread) through the pyOpenSubdiv package (``pip install
pyOpenSubdiv``; OpenSubdiv 3.4.4 built for x86-64 Linux), called on the
NumPy arrays directly. That binding exposes uniform refinement only (Far
TopologyRefiner::RefineUniform and PrimvarRefiner::Interpolate from the
control mesh), not a stencil table, so what is compared is refinement
from scratch: OpenSubdiv's refine-and-interpolate against this core's
control mesh, stencil table and one product. Its refined vertices are
checked against ours first. OpenSubdiv's per-frame stencil evaluation is
not measured: no binding here offers it.

    python bench/subdivision.py [--repeats 50] [--json]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import time

import numpy as np

from scipy.spatial import cKDTree

from demoengine.geometry.subdivision import ControlMesh, build_patch_table, limit_stencils, stencil_table
from timing import median_ms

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


class OpenSubdiv:
    """OpenSubdiv's uniform refinement through pyOpenSubdiv's C entry points,
    given NumPy arrays (its Python wrapper converts vertex by vertex)."""

    def __init__(self):
        from pyOpenSubdiv.clib import load_library
        self.lib = lib = load_library.load_library()
        lib.subdivider_settings.argtypes = [ctypes.c_int, ctypes.c_int]
        lib.subdivider_refine_topology.argtypes = [ctypes.c_int, ctypes.c_int] + [ctypes.c_void_p] * 3
        lib.nn_verts.restype = ctypes.c_int
        lib.new_vertices.argtypes = [ctypes.c_void_p]

    def refine(self, counts, indices, positions, level: int) -> np.ndarray:
        """The level-``level`` vertices (float32, OpenSubdiv's order)."""
        counts, indices = (np.ascontiguousarray(a, dtype=np.int32) for a in (counts, indices))
        positions = np.ascontiguousarray(positions, dtype=np.float32)
        self.lib.subdivider_settings(level, 0)
        self.lib.subdivider_refine_topology(len(positions), len(counts), positions.ctypes.data, indices.ctypes.data,
                                            counts.ctypes.data)
        refined = np.zeros((self.lib.nn_verts(), 3), dtype=np.float32)
        self.lib.new_vertices(refined.ctypes.data)
        return refined


def opensubdiv_peer():
    """OpenSubdiv, or why it is not measured."""
    try:
        return OpenSubdiv(), None
    except (ImportError, OSError) as exc:
        return None, f"pyOpenSubdiv is not installed or cannot load ({exc}): pip install pyOpenSubdiv"


def from_scratch(counts, indices, positions, level: int) -> np.ndarray:
    """This core's refinement from the control mesh alone: topology, stencil table, one product."""
    return stencil_table(ControlMesh(counts, indices, positions), level) @ positions


def run(repeats: int) -> dict:
    rows = []
    rng = np.random.default_rng(0)
    peer, missing = opensubdiv_peer()
    arrays = cube_sphere_arrays()
    scratch_repeats = max(3, repeats // 10)
    for level in (1, 2, 3):
        start = time.perf_counter()
        mesh = cube_sphere()
        table = stencil_table(mesh, level)
        limits = limit_stencils(mesh, level)
        tangent_u, tangent_v = limits.tangent_u.astype(np.float32), limits.tangent_v.astype(np.float32)
        build_ms = (time.perf_counter() - start) * 1e3
        # An animated frame: the control vertices move (a wobble), the stencils do not.
        base = mesh.positions.astype(np.float32)
        frame = base * (1.0 + 0.05 * rng.standard_normal((len(base), 1)).astype(np.float32))

        def positions():
            return table @ frame

        def positions_and_normals():
            p = table @ frame
            n = np.cross(tangent_u @ frame, tangent_v @ frame)
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            return p, n

        topology = mesh.level(level)
        row = {"level": level, "faces": mesh.base.face_count, "refined_vertices": table.shape[0],
               "triangles": 2 * topology.face_count, "nonzeros": int(table.nnz), "build_ms": build_ms,
               "positions_ms": median_ms(positions, repeats),
               "positions_normals_ms": median_ms(positions_and_normals, repeats),
               "scratch_ms": median_ms(lambda: from_scratch(*arrays, level), scratch_repeats)}
        if peer is not None:
            theirs = peer.refine(*arrays, level)
            ours = from_scratch(*arrays, level)
            apart = cKDTree(ours).query(theirs)[0].max() if len(theirs) == len(ours) else np.inf
            if not apart < 1e-5:
                raise SystemExit(f"OpenSubdiv's level-{level} vertices ({len(theirs)}) are not ours "
                                 f"({len(ours)}): {apart} apart")
            row.update(opensubdiv_scratch_ms=median_ms(lambda: peer.refine(*arrays, level), scratch_repeats),
                       opensubdiv_apart=float(apart))
            row["scratch_ratio"] = row["scratch_ms"] / row["opensubdiv_scratch_ms"]
        rows.append(row)
    start = time.perf_counter()
    patches = build_patch_table(cube_sphere(), isolation=3)
    patch_ms = (time.perf_counter() - start) * 1e3
    regular, irregular = patches.patch_counts
    return {"mesh": "cube-sphere, 4,056 quads, 8 valence-3 vertices", "repeats": repeats, "levels": rows,
            "opensubdiv": "measured" if peer is not None else f"not measured: {missing}",
            "patch_table": {"isolation": 3, "regular": regular, "irregular": irregular,
                            "nonzeros": patches.nonzeros, "build_ms": patch_ms}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    result = run(args.repeats)
    print(f"{result['mesh']}; medians of {result['repeats']} frames, one thread")
    print(f"{'level':>5} {'triangles':>10} {'vertices':>9} {'nonzeros':>10} {'build ms':>9} {'pos ms':>8} "
          f"{'pos+nrm ms':>10} {'scratch ms':>11} {'OSD scratch':>12} {'ratio':>6}")
    for r in result["levels"]:
        osd = f"{r['opensubdiv_scratch_ms']:12.1f}" if "opensubdiv_scratch_ms" in r else f"{'-':>12}"
        ratio = f"{r['scratch_ratio']:6.2f}" if "scratch_ratio" in r else ""
        print(f"{r['level']:>5} {r['triangles']:>10,} {r['refined_vertices']:>9,} {r['nonzeros']:>10,} "
              f"{r['build_ms']:9.1f} {r['positions_ms']:8.3f} {r['positions_normals_ms']:10.3f} "
              f"{r['scratch_ms']:11.1f} {osd} {ratio}")
    p = result["patch_table"]
    print(f"patch table, isolation {p['isolation']}: {p['regular']:,} B-spline patches, {p['irregular']:,} "
          f"bilinear quads at the isolation level, {p['nonzeros']:,} stencil weights, built in {p['build_ms']:.0f} ms")
    print(f"OpenSubdiv (refinement from scratch, the same run): {result['opensubdiv']}; its per-frame stencil "
          "evaluation is not measured (no binding offers it)")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
