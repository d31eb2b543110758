"""The seed's claim, measured: accumulated-matrix skinning ("sum the weighted
matrices, then transform each quantity once") is faster than per-bone
skinning ("transform each quantity by each bone, then blend") "when doing
>2 vertex quantities and >2 bones".

Both forms run for 1 to 8 bones a vertex and 1 to 3 quantities (position;
+ normal; + tangent), in one run:

* on the GPU: a vertex shader of each form over ``--vertices`` vertices,
  bone matrices fetched from a float texture as the engine's
  render/deform.glsl does (three texels a bone), its outputs captured with
  transform feedback (so nothing is compiled away), checked against NumPy
  first; timed with GL timer queries on a GPU, and on a software
  rasterizer by the wall clock between two glFinish calls (llvmpipe runs
  vertex shaders on the calling thread as it draws, and its timer queries
  read about zero for that work);
* in NumPy: the same two forms over ``--numpy-vertices`` vertices.

Each cell is per-bone time / accumulated time: above 1, accumulating wins.

    python bench/skinning.py [--vertices 1000000] [--numpy-vertices 200000] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import moderngl
import numpy as np

from demoengine.gpu import Device
from timing import median_ms

BONES = range(1, 9)
QUANTITIES = (1, 2, 3)
QUANTITY_NAMES = ("position", "normal", "tangent")
PALETTE = 64  # bones in the matrix palette
NOISE = 0.05  # how far apart repeated measurements of one cell fall here

VERTEX = """#version 410 core
in vec3 in_position;
in vec3 in_normal;
in vec3 in_tangent;
in uvec4 in_joints0;
in uvec4 in_joints1;
in vec4 in_weights0;
in vec4 in_weights1;
uniform sampler2D u_bones;  // a bone's 3x4 matrix as three RGBA32F texels (its rows)
out vec3 out_position;
#if QUANTITIES > 1
out vec3 out_normal;
#endif
#if QUANTITIES > 2
out vec3 out_tangent;
#endif

uint joint(int i) { return i < 4 ? in_joints0[i] : in_joints1[i - 4]; }
float weight(int i) { return i < 4 ? in_weights0[i] : in_weights1[i - 4]; }
vec4 row(uint bone, int r) { return texelFetch(u_bones, ivec2(int(bone) * 3 + r, 0), 0); }

void main() {
    vec4 p = vec4(in_position, 1.0);
#ifdef ACCUMULATED
    vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0);
    for (int i = 0; i < BONES; ++i) {
        uint b = joint(i);
        float w = weight(i);
        r0 += w * row(b, 0);
        r1 += w * row(b, 1);
        r2 += w * row(b, 2);
    }
    out_position = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
#if QUANTITIES > 1
    out_normal = vec3(dot(r0.xyz, in_normal), dot(r1.xyz, in_normal), dot(r2.xyz, in_normal));
#endif
#if QUANTITIES > 2
    out_tangent = vec3(dot(r0.xyz, in_tangent), dot(r1.xyz, in_tangent), dot(r2.xyz, in_tangent));
#endif
#else
    out_position = vec3(0.0);
#if QUANTITIES > 1
    out_normal = vec3(0.0);
#endif
#if QUANTITIES > 2
    out_tangent = vec3(0.0);
#endif
    for (int i = 0; i < BONES; ++i) {
        uint b = joint(i);
        float w = weight(i);
        vec4 r0 = row(b, 0), r1 = row(b, 1), r2 = row(b, 2);
        out_position += w * vec3(dot(r0, p), dot(r1, p), dot(r2, p));
#if QUANTITIES > 1
        out_normal += w * vec3(dot(r0.xyz, in_normal), dot(r1.xyz, in_normal), dot(r2.xyz, in_normal));
#endif
#if QUANTITIES > 2
        out_tangent += w * vec3(dot(r0.xyz, in_tangent), dot(r1.xyz, in_tangent), dot(r2.xyz, in_tangent));
#endif
    }
#endif
}
"""


def random_rig(count: int, seed: int = 0) -> dict:
    """Vertices (position, normal, tangent), 8 joints and weights each
    (normalized over the first k for every k at use), and a bone palette."""
    rng = np.random.default_rng(seed)
    bones = rng.normal(size=(PALETTE, 3, 4)).astype(np.float32)
    return {"position": rng.normal(size=(count, 3)).astype(np.float32),
            "normal": rng.normal(size=(count, 3)).astype(np.float32),
            "tangent": rng.normal(size=(count, 3)).astype(np.float32),
            "joints": rng.integers(0, PALETTE, size=(count, 8)).astype(np.uint8),
            "weights": rng.random((count, 8)).astype(np.float32),
            "bones": bones}


def weights_for(rig: dict, bones: int) -> np.ndarray:
    """The weights of the first ``bones`` influences, normalized; zero after."""
    weights = rig["weights"].copy()
    weights[:, bones:] = 0.0
    return weights / weights.sum(axis=1, keepdims=True)


# -- the GPU ------------------------------------------------------------------------------------
class GpuSkinning:
    """Both forms as transform-feedback programs over one rig's vertex buffers."""

    def __init__(self, device: Device, rig: dict):
        ctx = self.ctx = device.gl
        self.device, self.rig, self.count = device, rig, len(rig["position"])
        self.inputs = {name: ctx.buffer(np.ascontiguousarray(rig[name]).tobytes())
                       for name in ("position", "normal", "tangent")}
        joints = rig["joints"]
        self.inputs["joints0"] = ctx.buffer(np.ascontiguousarray(joints[:, :4]).tobytes())
        self.inputs["joints1"] = ctx.buffer(np.ascontiguousarray(joints[:, 4:]).tobytes())
        self.bones = ctx.texture((PALETTE * 3, 1), 4, rig["bones"].reshape(-1, 4).tobytes(), dtype="f4")
        self.output = ctx.buffer(reserve=self.count * 12 * 3)
        # Transform feedback discards the primitives, but a draw still needs a complete framebuffer.
        self.framebuffer = ctx.simple_framebuffer((1, 1))
        self.weights: dict[int, tuple] = {}
        self.programs: dict[tuple, tuple] = {}

    def _weights(self, bones: int):
        if bones not in self.weights:
            weights = weights_for(self.rig, bones)
            self.weights[bones] = (self.ctx.buffer(np.ascontiguousarray(weights[:, :4]).tobytes()),
                                   self.ctx.buffer(np.ascontiguousarray(weights[:, 4:]).tobytes()))
        return self.weights[bones]

    def _program(self, accumulated: bool, bones: int, quantities: int):
        key = (accumulated, bones, quantities)
        if key not in self.programs:
            defines = f"#define BONES {bones}\n#define QUANTITIES {quantities}\n"
            defines += "#define ACCUMULATED\n" if accumulated else ""
            source = VERTEX.replace("#version 410 core\n", "#version 410 core\n" + defines)
            varyings = [f"out_{q}" for q in QUANTITY_NAMES[:quantities]]
            program = self.ctx.program(vertex_shader=source, varyings=varyings)
            program["u_bones"].value = 0
            weights0, weights1 = self._weights(bones)
            inputs = self.inputs
            buffers = [(inputs["position"], "3f", "in_position"), (inputs["joints0"], "4u1", "in_joints0"),
                       (inputs["joints1"], "4u1", "in_joints1"), (weights0, "4f", "in_weights0"),
                       (weights1, "4f", "in_weights1")]
            buffers += [(inputs[q], "3f", f"in_{q}") for q in QUANTITY_NAMES[1:quantities]]
            vao = self.ctx.vertex_array(program, [b for b in buffers if b[2] in program])
            self.programs[key] = (program, vao)
        return self.programs[key]

    @property
    def clock(self) -> str:
        """What :meth:`run` times with."""
        return "wall clock between glFinish calls" if self.device.capabilities.is_software else "GL timer queries"

    def run(self, accumulated: bool, bones: int, quantities: int) -> float:
        """One pass over every vertex; its time in milliseconds (see :attr:`clock`)."""
        _, vao = self._program(accumulated, bones, quantities)
        self.bones.use(0)
        self.framebuffer.use()
        if self.device.capabilities.is_software:
            self.ctx.finish()
            start = time.perf_counter()
            vao.transform(self.output, mode=moderngl.POINTS, vertices=self.count)
            self.ctx.finish()
            return (time.perf_counter() - start) * 1e3
        query = self.device.timer_query()
        with query:
            vao.transform(self.output, mode=moderngl.POINTS, vertices=self.count)
        return query.elapsed / 1e6

    def outputs(self, accumulated: bool, bones: int, quantities: int) -> np.ndarray:
        """The captured outputs (N, quantities, 3) of one pass."""
        self.run(accumulated, bones, quantities)
        data = np.frombuffer(self.output.read(self.count * 12 * quantities), dtype=np.float32)
        return data.reshape(self.count, quantities, 3)


# -- NumPy --------------------------------------------------------------------------------------
def numpy_accumulated(rig: dict, weights: np.ndarray, bones: int, quantities: int) -> list[np.ndarray]:
    """Sum the weighted matrices, then transform each quantity once."""
    matrices = np.einsum("nk,nkij->nij", weights[:, :bones], rig["bones"][rig["joints"][:, :bones]])
    out = [np.einsum("nij,nj->ni", matrices[:, :, :3], rig["position"]) + matrices[:, :, 3]]
    out += [np.einsum("nij,nj->ni", matrices[:, :, :3], rig[q]) for q in QUANTITY_NAMES[1:quantities]]
    return out


def numpy_per_bone(rig: dict, weights: np.ndarray, bones: int, quantities: int) -> list[np.ndarray]:
    """Transform each quantity by each bone, then blend."""
    out = [np.zeros_like(rig["position"]) for _ in range(quantities)]
    for i in range(bones):
        matrices = rig["bones"][rig["joints"][:, i]]
        w = weights[:, i, None]
        out[0] += w * (np.einsum("nij,nj->ni", matrices[:, :, :3], rig["position"]) + matrices[:, :, 3])
        for k, q in enumerate(QUANTITY_NAMES[1:quantities], start=1):
            out[k] += w * np.einsum("nij,nj->ni", matrices[:, :, :3], rig[q])
    return out


# -- the run ------------------------------------------------------------------------------------
def measure(args) -> dict:
    rig = random_rig(args.vertices)
    small = {k: (v[:args.numpy_vertices] if k != "bones" else v) for k, v in rig.items()}
    figures = {"gpu": {}, "numpy": {}}
    with Device.headless() as device:
        gpu = GpuSkinning(device, rig)
        check = slice(0, min(args.vertices, 10_000))
        part = {k: (v[check] if k != "bones" else v) for k, v in rig.items()}
        for bones in BONES:
            for quantities in QUANTITIES:
                expected = np.stack(numpy_accumulated(part, weights_for(part, bones), bones, quantities), axis=1)
                for accumulated in (True, False):
                    error = np.abs(gpu.outputs(accumulated, bones, quantities)[check] - expected).max()
                    if not error < 1e-4 * max(1.0, np.abs(expected).max()):
                        raise SystemExit(f"the GPU's {'accumulated' if accumulated else 'per-bone'} form is off "
                                         f"by {error} at {bones} bones, {quantities} quantities")
        for bones in BONES:
            for quantities in QUANTITIES:
                rounds = {True: [], False: []}
                for _ in range(args.repeats):  # alternate the forms
                    for accumulated in (True, False):
                        rounds[accumulated].append(gpu.run(accumulated, bones, quantities))
                figures["gpu"][(bones, quantities)] = (statistics.median(rounds[True]),
                                                       statistics.median(rounds[False]))
        renderer, clock = device.capabilities.renderer, gpu.clock
    for bones in BONES:
        weights = weights_for(small, bones)
        for quantities in QUANTITIES:
            accumulated = median_ms(lambda: numpy_accumulated(small, weights, bones, quantities), args.repeats,
                                    warm=0)
            per_bone = median_ms(lambda: numpy_per_bone(small, weights, bones, quantities), args.repeats, warm=0)
            figures["numpy"][(bones, quantities)] = (accumulated, per_bone)
    return {"renderer": renderer, "clock": clock, **figures}


def summary(figures: dict) -> dict:
    """Ratio tables (per-bone / accumulated) and where the claim holds: a
    form is faster when the other takes at least NOISE longer (the spread
    of repeated cells here); closer than that they cost the same."""
    out = {}
    for where in ("gpu", "numpy"):
        ratios = {cell: per_bone / accumulated for cell, (accumulated, per_bone) in figures[where].items()}
        claim = [ratios[(b, 3)] for b in BONES if b > 2]
        out[where] = {
            "ratio": {f"{b} bones": {f"{q} quantities": round(ratios[(b, q)], 3) for q in QUANTITIES} for b in BONES},
            "accumulated_ms": {f"{b} bones": {f"{q} quantities": round(figures[where][(b, q)][0], 3)
                                              for q in QUANTITIES} for b in BONES},
            "claim_region_min_ratio": round(min(claim), 3),
            "claim_holds": bool(min(claim) >= 1 + NOISE),
            "accumulated_faster": sorted(f"{b}x{q}" for (b, q), r in ratios.items() if r >= 1 + NOISE),
            "per_bone_faster": sorted(f"{b}x{q}" for (b, q), r in ratios.items() if r <= 1 / (1 + NOISE)),
        }
    return out


def print_table(title: str, table: dict) -> None:
    print(title)
    print("  bones  " + "  ".join(f"{q} quantit{'y' if q == 1 else 'ies':<4}" for q in QUANTITIES))
    for b in BONES:
        row = table["ratio"][f"{b} bones"]
        print(f"  {b:>5}  " + "  ".join(f"{row[f'{q} quantities']:>14.2f}" for q in QUANTITIES))
    verdict = "holds" if table["claim_holds"] else "does not hold"
    cells = len(BONES) * len(QUANTITIES)
    faster, slower = len(table["accumulated_faster"]), len(table["per_bone_faster"])
    print(f"  claim (>2 bones, >2 quantities): {verdict}; smallest ratio there {table['claim_region_min_ratio']:.2f}")
    print(f"  accumulating is faster by {NOISE:.0%} or more in {faster} of {cells} cells, slower in {slower}, "
          f"the same within {NOISE:.0%} in {cells - faster - slower}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vertices", type=int, default=1_000_000, help="vertices a GPU pass (default 1,000,000)")
    parser.add_argument("--numpy-vertices", type=int, default=200_000, help="vertices a NumPy pass (default 200,000)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    figures = measure(args)
    tables = summary(figures)
    print(f"per-bone time / accumulated time (above 1: accumulating wins); GPU: {figures['renderer']}, "
          f"{args.vertices:,} vertices; NumPy: {args.numpy_vertices:,} vertices")
    print_table(f"GPU ({figures['clock']})", tables["gpu"])
    print_table("NumPy", tables["numpy"])
    if args.json:
        print(json.dumps({"renderer": figures["renderer"], "clock": figures["clock"], "vertices": args.vertices,
                          "numpy_vertices": args.numpy_vertices, **tables}))


if __name__ == "__main__":
    main()
