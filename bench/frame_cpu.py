"""What the engine's own CPU spends on a frame (issue 29's measure): every
built-in demo, a 1,000-node scene and a skinned character of 100 joints and
50 morph targets, at 1280x720, each in a child process under Mesa's
``GALLIUM_NOOP=1`` (the driver accepts every GL call and draws nothing, so
a frame's wall time is the engine's CPU plus the driver's submission: what
a real GPU would wait for) and, for comparison, under llvmpipe. Under
GALLIUM_NOOP the cases run round by round (each case once a round, so a
shared machine's drift falls on all of them alike) and each case's round of
median frame time is the one reported. Per case: the median frame ms (posing the
view included), the renderer's stages (FrameStats.cpu_ms), draws, program
binds, state changes and the bytes uploaded to buffers and textures, each
figure beside its bar (2.0 ms a demo, 1.5 ms the node scene, 1.0 ms the
character).

    python bench/frame_cpu.py [--size 1280x720] [--frames 10] [--rounds 3] [--llvmpipe-frames 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

CASES = ("check", "toys", "dawn", "timemachine", "ogre", "nodes", "character")
#: The bar of each case's CPU ms per frame under GALLIUM_NOOP (issue 29).
BARS = {"nodes": 1.5, "character": 1.0}
DEMO_BAR = 2.0


def case_demo(case: str, device):
    """The demo a case plays: a built-in one, or a scene as ``render FILE`` shows it."""
    from demoengine.demos import DEMOS, get_demo
    if case in DEMOS:
        return get_demo(case, device)
    import numpy as np
    from demoengine.demos.content import mesh_node
    from demoengine.demos.scene_file import SceneFileDemo
    from demoengine.demos.tentacle import tentacle
    from demoengine.geometry import primitives, transforms
    from demoengine.io import Asset
    from demoengine.scene import Material, Scene
    if case == "nodes":  # 1,000 boxes of 10 shapes, each its own material, on a 10 x 10 x 10 grid
        rng = np.random.default_rng(1)
        shapes = [primitives.box((0.5, 0.3 + 0.05 * k, 0.4)) for k in range(10)]
        nodes = [mesh_node(f"box {i}", shapes[i % 10], Material("pbr", {
            "base_color": (*rng.random(3), 1.0), "metallic": 0.0, "roughness": 0.5}),
            matrix=transforms.translation((i % 10, (i // 10) % 10, i // 100))) for i in range(1000)]
        scene = Scene(nodes)
    else:  # the tentacle: 100 joints, 50 morph targets (a few active at a time), 4 influences a vertex
        scene = tentacle(rings=96, segments=32, joints=100, influences=4, targets=50, active=4, seconds=4.0)
    return SceneFileDemo(Asset([scene], 0), case)


def child(case: str, size: tuple[int, int], frames: int) -> dict:
    """One case's frames in this process (its driver as the environment chose): medians per frame."""
    from demoengine.gpu import Device, RenderTarget
    from demoengine.render import Renderer
    device = Device.headless()
    renderer = Renderer(device)
    target = RenderTarget(device, size, color=("srgba8",), depth=None)
    demo = case_demo(case, device)
    length = getattr(demo, "duration", 0.0) or 4.0
    # Compiles, bakes and first uploads are not a frame's: the renderer warmed at the frames' times first.
    renderer.warm((demo.view_at(length * (k + 0.5) / frames) for k in range(frames)), target)
    walls, stages, counts = [], {}, {"draws": [], "program_binds": [], "state_changes": [], "uploaded_bytes": []}
    for k in range(frames):
        t = length * (k + 0.5) / frames
        clock = time.perf_counter()
        stats = renderer.render(demo.view_at(t), target)
        device.gl.finish()
        walls.append((time.perf_counter() - clock) * 1e3)
        for stage, ms in stats.cpu_ms.items():
            stages.setdefault(stage, []).append(ms)
        for name in counts:
            counts[name].append(getattr(stats, name))
    return {"frame_ms": statistics.median(walls),
            "stages_ms": {stage: statistics.median(v) for stage, v in stages.items()},
            **{name: int(statistics.median(v)) for name, v in counts.items()},
            "renderer": device.capabilities.renderer}


def run_child(case: str, size, frames: int, noop: bool) -> dict:
    """``child`` in a fresh process, GALLIUM_NOOP on or off; its last line is its JSON."""
    env = dict(os.environ)
    env.pop("GALLIUM_NOOP", None)
    if noop:
        env["GALLIUM_NOOP"] = "1"
    result = subprocess.run([sys.executable, __file__, "--child", case, "--size", f"{size[0]}x{size[1]}",
                             "--frames", str(frames)], env=env, capture_output=True, text=True, timeout=600)
    if result.returncode:
        raise SystemExit(f"{case} ({'noop' if noop else 'llvmpipe'}) failed:\n{result.stderr[-2000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=10, help="frames a case under GALLIUM_NOOP")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of every case under GALLIUM_NOOP")
    parser.add_argument("--llvmpipe-frames", type=int, default=3, help="frames a case under llvmpipe")
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.lower().split("x"))
    if args.child is not None:
        print(json.dumps(child(args.child, size, args.frames)))
        return
    figures = {}
    cases = args.cases.split(",")
    print(f"the engine's CPU per frame at {size[0]}x{size[1]}: GALLIUM_NOOP=1 (median of {args.frames}, the median "
          f"of {args.rounds} rounds) beside llvmpipe (median of {args.llvmpipe_frames}), the bar beside each")
    rounds = {case: [] for case in cases}
    for _ in range(args.rounds):  # round by round: every case once a round
        for case in cases:
            rounds[case].append(run_child(case, size, args.frames, True))
    for case in cases:
        noop = sorted(rounds[case], key=lambda run: run["frame_ms"])[len(rounds[case]) // 2]
        drawn = run_child(case, size, args.llvmpipe_frames, False)
        bar = BARS.get(case, DEMO_BAR)
        figures[case] = {"noop": noop, "noop_rounds_ms": [run["frame_ms"] for run in rounds[case]],
                         "llvmpipe": drawn, "bar_ms": bar, "within_bar": noop["frame_ms"] <= bar}
        heaviest = sorted(noop["stages_ms"].items(), key=lambda kv: -kv[1])[:3]
        spread = ", ".join(f"{ms:.1f}" for ms in figures[case]["noop_rounds_ms"])
        print(f"  {case:12s} noop {noop['frame_ms']:7.1f} ms [{spread}] (bar {bar:.1f}: "
              f"{'met' if noop['frame_ms'] <= bar else 'not met'})   llvmpipe {drawn['frame_ms']:7.1f} ms   "
              f"draws {noop['draws']:4d}  binds {noop['program_binds']:3d}  changes {noop['state_changes']:4d}  "
              f"uploads {noop['uploaded_bytes'] / 1024:7.1f} KB   "
              + ", ".join(f"{stage} {ms:.1f}" for stage, ms in heaviest))
    first = next(iter(figures.values()), None)
    if first is not None:
        print(f"  drivers: {first['noop']['renderer']} / {first['llvmpipe']['renderer']}")
    if args.json:
        print(json.dumps({"size": list(size), "cases": figures}))


if __name__ == "__main__":
    main()
