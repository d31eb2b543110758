"""What the Dawn demo's frame costs, pass by pass, against the same frame
with the skin shader replaced by glTF's PBR surface, in the same run.

Three builds of the demo play the same frames of its timeline (spread over
its 12 seconds) at 1280x720, rounds alternating between them: the 2003 skin
(cube maps, blood by view-angle terms), the pre-integrated skin, and the
PBR replacement (the head and body materials swapped for "pbr" of the same
albedo, roughness 0.45, no maps), everything else alike: 25 blendshapes,
the skinned body, ~11,000 hair strands in the weighted blended pass, depth
of field and the grade. Per frame:

* GPU ms per pass from the renderer's timers (shadows, scene: the opaque
  pass; transparency: the hair and its resolve; post: depth of field, the
  grade, the sRGB encode), from a timed renderer, and the frame's wall
  time until glFinish from an untimed one (timer queries make the CPU
  wait). On a software rasterizer the vertex stage runs in the submitting
  thread, so skinning and morphing show up in CPU time;
* CPU ms: the renderer's stages (FrameStats.cpu_ms) and the demo's own
  posing (``view_at``: morph weights, joints, camera);
* skin frame ms: the wall time of the same frame with the hair hidden and
  no post passes, until glFinish: the skinned, morphing head and body
  alone, which is where the skin shader's cost shows on a rasterizer
  whose pass timers do not separate fragment work reliably (llvmpipe);
* active blendshapes: how many of the 25 have a weight in each frame.

The build time (procedural head, blendshapes, body, hair, maps) is measured
once per skin.

    python bench/dawn.py [--size 1280x720] [--frames 8] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from demoengine.cli import parse_size
from demoengine.demos.dawn import DURATION, DawnDemo
from demoengine.gpu import Device, RenderTarget
from demoengine.render import Renderer
from demoengine.scene import Material

PASSES = ("shadows", "scene", "transparency", "post")


#: The skin's albedo (the body's colour, the head's colour map's mean tone), linear RGB.
SKIN_ALBEDO = (0.6, 0.4, 0.31)


def pbr_replaced(demo: DawnDemo) -> DawnDemo:
    """The demo with its skin materials replaced by PBR of the skin's albedo."""
    for name in ("face", "body"):
        primitive = demo.scene.find(name).mesh.primitives[0]
        primitive.material = Material("pbr", {"base_color": (*SKIN_ALBEDO, 1.0), "metallic": 0.0, "roughness": 0.45},
                                      name=f"{name}-pbr")
    return demo


def skin_only_ms(renderer: Renderer, demo: DawnDemo, time_s: float, target: RenderTarget) -> float:
    """The frame at ``time_s`` without hair or post passes, wall time until glFinish."""
    view = demo.view_at(time_s)
    hair, post = demo.scene.find("hair"), view.post
    hair.visible, view.post = False, []
    try:
        clock = time.perf_counter()
        renderer.render(view, target)
        renderer.device.gl.finish()
        return (time.perf_counter() - clock) * 1e3
    finally:
        hair.visible, view.post = True, post


def frame_times(device, demos: dict, times: list[float], size) -> dict:
    """Per build: GPU ms per pass (median), frame wall ms (median), CPU ms, active blendshapes."""
    timed, untimed = Renderer(device, timing=True), Renderer(device)
    target = RenderTarget(device, size, color=("srgba8",), depth=None)
    results = {name: {"gpu": {p: [] for p in PASSES}, "frame": [], "skin": [], "cpu": [], "pose": [], "active": []}
               for name in demos}
    try:
        for name, demo in demos.items():  # compile and bake before timing
            untimed.render(demo.view_at(0.0), target)
            timed.render(demo.view_at(0.0), target)
        for t in times:
            for name, demo in demos.items():
                row = results[name]
                clock = time.perf_counter()
                view = demo.view_at(t)
                row["pose"].append((time.perf_counter() - clock) * 1e3)
                row["active"].append(demo.active_blendshapes(t))
                clock = time.perf_counter()
                stats = untimed.render(view, target)
                device.gl.finish()
                row["frame"].append((time.perf_counter() - clock) * 1e3)
                row["cpu"].append(sum(v for v in stats.cpu_ms.values()))
                gpu = timed.render(demo.view_at(t), target).gpu_ms
                for p in PASSES:
                    if gpu.get(p) is not None:
                        row["gpu"][p].append(gpu[p])
                row["skin"].append(skin_only_ms(untimed, demo, t, target))
    finally:
        target.release()
        timed.release()
        untimed.release()
    summary = {}
    for name, row in results.items():
        summary[name] = {
            "gpu_ms": {p: round(statistics.median(v), 2) for p, v in row["gpu"].items() if v},
            "frame_ms": round(statistics.median(row["frame"]), 1),
            "skin_frame_ms": round(statistics.median(row["skin"]), 1),
            "renderer_cpu_ms": round(statistics.median(row["cpu"]), 2),
            "pose_cpu_ms": round(statistics.median(row["pose"]), 3),
            "active_blendshapes": {"min": min(row["active"]), "mean": round(statistics.mean(row["active"]), 2),
                                   "max": max(row["active"])},
        }
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=8, help="frames of the timeline, evenly spread")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    size = parse_size(args.size)
    times = list(np.linspace(0.5, DURATION - 0.5, args.frames))
    with Device.headless() as device:
        builds, demos = {}, {}
        for name, skin in (("skin_2003", "2003"), ("skin_preintegrated", "modern"), ("pbr", "2003")):
            clock = time.perf_counter()
            demo = DawnDemo(device, skin=skin)
            builds[name] = round(time.perf_counter() - clock, 2)
            demos[name] = pbr_replaced(demo) if name == "pbr" else demo
        summary = frame_times(device, demos, times, size)
        renderer_name = device.capabilities.renderer
        for demo in demos.values():
            demo.release()
    pbr = summary["pbr"]
    print(f"Dawn at {size[0]}x{size[1]}, {args.frames} frames over {DURATION:g} s, on {renderer_name}")
    print(f"{'':20}{'frame ms':>9}{'skin ms':>9}" + "".join(f"{p + ' ms':>17}" for p in PASSES)
          + f"{'CPU ms':>9}{'build s':>9}")
    for name, row in summary.items():
        print(f"{name:20}{row['frame_ms']:>9.1f}{row['skin_frame_ms']:>9.1f}"
              + "".join(f"{row['gpu_ms'].get(p, float('nan')):>17.2f}" for p in PASSES)
              + f"{row['renderer_cpu_ms'] + row['pose_cpu_ms']:>9.1f}{builds[name]:>9.2f}")
    ratios = {name: {"frame": round(row["frame_ms"] / pbr["frame_ms"], 3),
                     "skin_frame": round(row["skin_frame_ms"] / pbr["skin_frame_ms"], 3),
                     "scene_pass_timer": round(row["gpu_ms"]["scene"] / pbr["gpu_ms"]["scene"], 3)}
              for name, row in summary.items() if name != "pbr"}
    for name, ratio in ratios.items():
        print(f"{name} / pbr: frame {ratio['frame']:.2f}x, skin-only frame {ratio['skin_frame']:.2f}x, "
              f"scene pass timer {ratio['scene_pass_timer']:.2f}x")
    active = summary["skin_2003"]["active_blendshapes"]
    print(f"active blendshapes a frame: {active['min']} to {active['max']} (mean {active['mean']}) of 25")
    if args.json:
        print(json.dumps({"size": list(size), "frames": args.frames, "renderer": renderer_name, "builds_s": builds,
                          "results": summary, "ratios_to_pbr": ratios}))


if __name__ == "__main__":
    main()
