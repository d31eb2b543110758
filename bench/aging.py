"""Time Machine's aging materials at full-screen coverage, with and without
their lookup tables, measured in the same run.

Each material covers a 1280 x 720 frame (a panel filling an orthographic
view, lit by the demo's masked, shadowed spotlight), dressed as the demo
dresses the truck and aged 30 years. Per material: the scene pass's GPU
time from the renderer's timers and the frame's wall time until glFinish
(llvmpipe runs the fragment work on the CPU's cores, and its timers do not
separate passes reliably, so the wall time is the figure to read here); the
image difference between the table and no-table permutations (8-bit, max
and mean); and texture reads and arithmetic counted from the surface's own
GLSL file (the driver reports no instruction counts), beside the seed's
instruction and texture counts for the 2003 shaders. Only the paint has a
table with a computed twin so far (the rust interpolation); its faux-BRDF
table has none (without it the paint is Lambert, a different look, so it is
not timed as a permutation).

    python bench/aging.py [--size 1280x720] [--frames 9] [--json]
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
from importlib.resources import files

import numpy as np

from demoengine.cli import parse_size
from demoengine.demos.content import looking_at, mesh_node
from demoengine.demos.timemachine import TimeMachineDemo
from demoengine.geometry import primitives
from demoengine.gpu import Device, RenderTarget
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.scene import Camera, Light, Material, Scene
from demoengine.surfaces import get_surface
from timing import median_ms

#: The seed's counts for the 2003 shaders: (instructions, textures).
SEED = {"paint": (60, 11), "chrome": (31, 6), "wood": (23, 8), "glass": (24, 4)}
AGE = 30.0


def source_counts(surface_name: str) -> tuple[int, int]:
    """(arithmetic operators and calls, texture reads) in a surface's own GLSL file."""
    text = (files("demoengine") / "shaders" / get_surface(surface_name).shader).read_text()
    code = "\n".join(line.split("//")[0] for line in text.splitlines() if not line.strip().startswith("#"))
    reads = len(re.findall(r"\b(texture|textureLod|texelFetch)\s*\(", code))
    arithmetic = len(re.findall(r"(?<![+\-*/=<>!])[+\-*/](?![+\-*/=])", code)) + \
        len(re.findall(r"\b(mix|clamp|pow|exp2|log2|dot|cross|normalize|max|min|sqrt|length)\s*\(", code))
    return arithmetic, reads


def panel_scene(material: Material, demo: TimeMachineDemo, aspect: float):
    """The material on a panel filling an orthographic view from above, under the demo's spotlight."""
    spot = demo.scene.find("spot").light
    panel = mesh_node("panel", primitives.plane((2.0 * aspect, 2.0)), material)
    light = looking_at("spot", (0.0, 6.0, 2.0), (0.0, 0.0, 0.0), light=Light(
        "spot", intensity=spot.intensity, color=spot.color, outer_cone_angle=spot.outer_cone_angle,
        inner_cone_angle=spot.inner_cone_angle, cast_shadows=True, mask=spot.mask))
    camera = looking_at("top", (0.0, 5.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                        camera=Camera("orthographic", xmag=aspect, ymag=1.0, near=0.1, far=20.0))
    return View(Scene([panel, light, camera]), camera, msaa=0,
                ambient=AmbientOptions((0.08, 0.09, 0.11), (0.04, 0.035, 0.03)))


def without_tables(material: Material) -> Material:
    """The material with its computed twins in place of its tables (the rust table's slot emptied)."""
    return Material(material.surface, dict(material.params),
                    {slot: ref for slot, ref in material.textures.items() if slot != "rust_table"},
                    name=material.name + "-computed")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=parse_size, default=(1280, 720))
    parser.add_argument("--frames", type=int, default=9)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    width, height = args.size
    rows = []
    with Device.headless() as device:
        demo = TimeMachineDemo(device)
        demo.view_at(AGE / 60.0 * demo.duration)
        timed, untimed = Renderer(device, timing=True), Renderer(device)
        target = RenderTarget(device, (width, height), color=("srgba8",), depth="depth24")
        configs = [("paint", "tables", demo.materials["paint"]),
                   ("paint", "computed", without_tables(demo.materials["paint"])),
                   ("wood", "-", demo.materials["wood"]), ("chrome", "-", demo.materials["chrome"]),
                   ("glass", "-", demo.materials["glass"])]
        images = {}
        print(f"aging materials at {width}x{height}, {AGE:.0f} years, on {device.capabilities.renderer}")
        print(f"{'material':>8} {'tables':>9} {'gpu ms':>8} {'frame ms':>9} {'ops':>5} {'reads':>6}"
              f" {'seed instr':>11} {'seed tex':>9}")
        for name, mode, material in configs:
            view = panel_scene(material, demo, width / height)
            for renderer in (timed, untimed):  # compile and upload before timing
                renderer.render(view, target)
            device.gl.finish()
            gpu = []
            for _ in range(args.frames):
                gpu.append(timed.render(view, target).gpu_ms.get("scene"))
                device.gl.finish()

            def frame():
                untimed.render(view, target)
                device.gl.finish()
            wall = median_ms(frame, args.frames, warm=0)
            images[name, mode] = target.read()[..., :3].astype(np.int64)
            ops, reads = source_counts(material.surface)
            timers = [g for g in gpu if g is not None]
            row = {"material": name, "tables": mode,
                   "gpu_ms": round(statistics.median(timers), 3) if timers else None,
                   "frame_ms": round(wall, 3), "source_ops": ops, "source_texture_reads": reads,
                   "samplers_filled": len(material.textures), "seed_instructions": SEED[name][0],
                   "seed_textures": SEED[name][1]}
            rows.append(row)
            gpu_text = f"{row['gpu_ms']:.2f}" if row["gpu_ms"] is not None else "-"
            print(f"{name:>8} {mode:>9} {gpu_text:>8} {row['frame_ms']:>9.2f} {ops:>5} {reads:>6}"
                  f" {SEED[name][0]:>11} {SEED[name][1]:>9}")
        difference = np.abs(images["paint", "tables"] - images["paint", "computed"])
        with_table = next(r for r in rows if r["tables"] == "tables")
        computed = next(r for r in rows if r["tables"] == "computed")
        ratio = computed["frame_ms"] / with_table["frame_ms"]
        print(f"paint, rust table vs computed: image difference max {int(difference.max())}/255, mean "
              f"{difference.mean():.4f}; computed / table frame time {ratio:.3f}x (the seed: tables 2x faster)")
        target.release()
        timed.release()
        untimed.release()
        demo.release()
    if args.json:
        print(json.dumps({"size": [width, height], "age_years": AGE, "rows": rows,
                          "paint_table_difference_max": int(difference.max()),
                          "paint_table_difference_mean": round(float(difference.mean()), 5),
                          "paint_computed_over_table": round(ratio, 4)}))


if __name__ == "__main__":
    main()
