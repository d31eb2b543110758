"""Catmull-Clark stencil evaluation for an animated control mesh, the number
that decides whether the Ogre demo can animate in real time.

The mesh is a cube-sphere of 4,056 quads (a cube with 26 x 26 quads a face,
pushed out to a sphere), whose 8 cube corners are extraordinary (valence 3),
as OpenSubdiv's figures below use. For levels 1, 2 and 3: the time to build
the stencil tables (once per topology), then the per-frame re-evaluation as
the median of many runs: positions alone (one sparse product, like
OpenSubdiv's Far StencilTable::UpdateValues), and positions plus normals
(three products: position and the two limit tangents, then cross products).
Then the feature-adaptive patch table's size.

OpenSubdiv's own CPU stencil evaluation (C++, one thread) takes about 1.3 ms
for positions at level 2 (685,178 nonzero weights) and about 7 ms at level 3
on this kind of machine; those are the issue's figures, printed beside ours
for comparison, not measured here.

    python bench/subdivision.py [--repeats 50] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from demoengine.geometry.subdivision import ControlMesh, build_patch_table, limit_stencils, stencil_table

OPENSUBDIV_MS = {2: 1.3, 3: 7.0}
OPENSUBDIV_NONZEROS = {2: 685_178}


def cube_sphere(divisions: int = 26) -> ControlMesh:
    """A cube of divisions x divisions quads a face, its vertices on the unit sphere."""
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
    return ControlMesh(np.full(len(quads), 4), quads.ravel(), sphere)


def median_ms(work, repeats: int) -> float:
    work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def run(repeats: int) -> dict:
    rows = []
    rng = np.random.default_rng(0)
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
        rows.append({"level": level, "faces": mesh.base.face_count, "refined_vertices": table.shape[0],
                     "triangles": 2 * topology.face_count, "nonzeros": int(table.nnz), "build_ms": build_ms,
                     "positions_ms": median_ms(positions, repeats),
                     "positions_normals_ms": median_ms(positions_and_normals, repeats),
                     "opensubdiv_ms": OPENSUBDIV_MS.get(level), "opensubdiv_nonzeros": OPENSUBDIV_NONZEROS.get(level)})
    start = time.perf_counter()
    patches = build_patch_table(cube_sphere(), isolation=3)
    patch_ms = (time.perf_counter() - start) * 1e3
    regular, irregular = patches.patch_counts
    return {"mesh": "cube-sphere, 4,056 quads, 8 valence-3 vertices", "repeats": repeats, "levels": rows,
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
          f"{'pos+nrm ms':>10} {'OSD ms':>7} {'OSD nonzeros':>13} {'ratio':>6}")
    for r in result["levels"]:
        osd = r["opensubdiv_ms"]
        ratio = f"{r['positions_ms'] / osd:6.2f}" if osd else f"{'':>6}"
        print(f"{r['level']:>5} {r['triangles']:>10,} {r['refined_vertices']:>9,} {r['nonzeros']:>10,} "
              f"{r['build_ms']:9.1f} {r['positions_ms']:8.3f} {r['positions_normals_ms']:10.3f} "
              f"{osd if osd else '':>7} {r['opensubdiv_nonzeros'] or '':>13} {ratio}")
    p = result["patch_table"]
    print(f"patch table, isolation {p['isolation']}: {p['regular']:,} B-spline patches, {p['irregular']:,} "
          f"bilinear quads at the isolation level, {p['nonzeros']:,} stencil weights, built in {p['build_ms']:.0f} ms")
    level2 = result["levels"][1]
    print(f"bar: level-2 positions within 1.5x of OpenSubdiv's 1.3 ms -> "
          f"{'met' if level2['positions_ms'] <= 1.5 * 1.3 else 'NOT met'} ({level2['positions_ms']:.3f} ms)")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
