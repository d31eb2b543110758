"""Time Machine's aging materials at full-screen coverage, each with its
lookup tables and without them (their computed twins), measured in the
same run, round by round: every permutation one frame a round, so that
a shared machine's drift falls on all of them alike (timed one after the
other, the paint's 1.60x did not reproduce).

Each material covers a 1280 x 720 frame (a panel filling an orthographic
view, lit by the demo's masked, shadowed spotlight), dressed as the demo
dresses the truck and aged 30 years. A material's tables are its texture
slots declared as tables (Surface.table_slots): the paint's faux BRDF
(computed: the Lafortune model it came from), rust interpolation, bubble
surround map (computed: four fetches) and highlight table (computed:
pow()); the wood's, chrome's and glass's highlight table. Per material and
permutation: the scene pass's GPU time from the renderer's timers and the
frame's wall time until glFinish (llvmpipe runs the fragment work on the
CPU's cores, and its timers do not separate passes reliably, so the wall
time is the figure to read there); the image difference between the
permutations (8-bit, max and mean); and the colour pass's fragment
program's instruction and texture counts, from the driver where it reports
them (Mesa's NIR), else from the expanded source, beside the seed's counts
for the 2003 shaders (which lit one light with one hard shadow lookup; the
programs here light the demo's spotlight with soft shadows and a fill
light), and what that lighting costs: the counts of the same program
without its shadow filtering, without the spot's mask, with the first light
alone and without the environment. The paint is also timed without each of
its tables alone.

    python bench/aging.py [--size 1280x720] [--frames 9] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import replace

import numpy as np

from demoengine.cli import parse_size
from demoengine.demos.content import looking_at, mesh_node
from demoengine.demos.timemachine import TimeMachineDemo
from demoengine.geometry import primitives
from demoengine.gpu import Device, RenderTarget
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.scene import Camera, Light, Material, Scene
from demoengine.surfaces import get_surface
from shader_counts import driver_counts, source_counts

#: The seed's counts for the 2003 shaders: (instructions, textures).
SEED = {"paint": (60, 11), "chrome": (31, 6), "wood": (23, 8), "glass": (24, 4)}
AGE = 30.0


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


def without(material: Material, slots) -> Material:
    """The material with ``slots`` emptied: the surface computes what those tables held."""
    return Material(material.surface, dict(material.params),
                    {slot: ref for slot, ref in material.textures.items() if slot not in slots},
                    name=f"{material.name}-without-{'-'.join(slots)}")


def permutations(demo: TimeMachineDemo):
    """(material, tables, Material): each material with all its tables and with none; the paint also
    without each one alone."""
    for name in ("paint", "wood", "chrome", "glass"):
        material = demo.materials[name]
        tables = get_surface(material.surface).table_slots
        yield name, "all", material
        yield name, "none", without(material, tables)
        if len(tables) > 1:
            for slot in tables:
                yield name, f"no {slot}", without(material, (slot,))


def spending(renderer: Renderer, material: Material) -> dict[str, dict[str, str]]:
    """What the material's colour program spends on its lighting: its sources as drawn, then (where it
    has them) without the shadow maps' filtering, without the spot's projected mask, with the first
    light alone (no fill light) and without the environment, each a program variant of its own (the
    counts' differences are what each costs)."""
    variant, program = next((v, p) for v, p in renderer.variants.compiled() if p is colour_program(renderer, material))
    from demoengine.render.layout import surface_layout
    surface = get_surface(material.surface)
    layout = surface_layout(surface)
    ways = {"as drawn": variant}
    if variant.shadows:
        ways["no shadows"] = replace(variant, shadows=0)
    if variant.masks:
        ways["no mask"] = replace(variant, masks=0)
    if len(variant.lights) > 1:
        ways["first light alone"] = replace(variant, lights=variant.lights[:1], shadows=min(variant.shadows, 1),
                                            masks=min(variant.masks, 1))
    if variant.environment:
        ways["no environment"] = replace(variant, environment=False)
    return {way: {stage: source.text for stage, source in renderer.variants.program(chosen, surface, layout)
                  .sources.items()} for way, chosen in ways.items()}


def colour_program(renderer: Renderer, material: Material):
    """The colour pass's program the renderer drew ``material`` with (its single-instance variant where
    it made both: the fragment stages differ only in where the instance's parameters come from)."""
    found = sorted(((variant.instanced, id(program)), program) for variant, program in renderer.variants.compiled()
                   if variant.pass_kind == "color" and variant.surface == material.surface
                   and {slot for slot, _ in variant.textures} == set(material.textures))
    if not found:
        raise LookupError(f"no colour program drew {material.name!r}")
    return found[0][1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=parse_size, default=(1280, 720))
    parser.add_argument("--frames", type=int, default=9)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    width, height = args.size
    rows, images, sources = [], {}, {}
    with Device.headless() as device:
        demo = TimeMachineDemo(device)
        demo.view_at(AGE / 60.0 * demo.duration)
        timed, untimed = Renderer(device, timing=True), Renderer(device)
        target = RenderTarget(device, (width, height), color=("srgba8",), depth="depth24")
        renderer_name = device.capabilities.renderer
        cases = [(name, tables, material, panel_scene(material, demo, width / height))
                 for name, tables, material in permutations(demo)]
        for *_, view in cases:
            for renderer in (timed, untimed):  # compile and upload before timing
                renderer.render(view, target)
        device.gl.finish()
        gpu, walls = [[] for _ in cases], [[] for _ in cases]
        for _ in range(args.frames):  # round by round
            for case, (*_, view) in enumerate(cases):
                gpu[case].append(timed.render(view, target).gpu_ms.get("scene"))
                device.gl.finish()
                clock = time.perf_counter()
                untimed.render(view, target)
                device.gl.finish()
                walls[case].append((time.perf_counter() - clock) * 1e3)
        for case, (name, tables, material, view) in enumerate(cases):
            untimed.render(view, target)
            images[name, tables] = target.read()[..., :3].astype(np.int64)
            program = colour_program(untimed, material)
            label = f"{name}/{tables}"
            sources[label] = {stage: source.text for stage, source in program.sources.items()}
            if tables == "all":  # what its lighting costs, way by way
                sources.update({f"{name}/spends/{way}": texts for way, texts in spending(untimed, material).items()})
            timers = [g for g in gpu[case] if g is not None]
            rows.append({"material": name, "tables": tables, "label": label,
                         "gpu_ms": round(statistics.median(timers), 3) if timers else None,
                         "frame_ms": round(statistics.median(walls[case]), 3),
                         "samplers_filled": len(material.textures),
                         "source": source_counts(sources[label]["fragment"]),
                         "seed_instructions": SEED[name][0], "seed_textures": SEED[name][1]})
        target.release()
        timed.release()
        untimed.release()
        demo.release()
    compiled = driver_counts(sources)
    for row in rows:
        row["driver"] = compiled[row["label"]] if compiled else None
        difference = np.abs(images[row["material"], row["tables"]] - images[row["material"], "all"])
        row["difference_max"], row["difference_mean"] = int(difference.max()), round(float(difference.mean()), 5)
    report(rows, width, height, renderer_name, compiled is not None)
    spent = spends(compiled) if compiled else {}
    for name, ways in spent.items():
        print(f"{name:>8}: its lighting as drawn {ways['as drawn']['alu']} alu / {ways['as drawn']['texture']} tex; "
              + ", ".join(f"{way} {counts['alu'] - ways['as drawn']['alu']:+d} alu / "
                          f"{counts['texture'] - ways['as drawn']['texture']:+d} tex"
                          for way, counts in ways.items() if way != "as drawn"))
    if args.json:
        print(json.dumps({"size": [width, height], "age_years": AGE, "renderer": renderer_name, "rows": rows,
                          "without_over_with": ratios(rows), "spends": spent}))


def spends(compiled: dict) -> dict:
    """Per material, the counts of its colour program's lighting variants (``spending``), by way."""
    found: dict = {}
    for label, counts in compiled.items():
        name, kind, *way = label.split("/")
        if kind == "spends":
            found.setdefault(name, {})[way[0]] = counts
    return found


def ratios(rows) -> dict:
    """Per material: its frame and GPU times without its tables over with them."""
    found = {}
    for name in SEED:
        both = {row["tables"]: row for row in rows if row["material"] == name}
        gpu = both["none"]["gpu_ms"] / both["all"]["gpu_ms"] if both["all"]["gpu_ms"] and both["none"]["gpu_ms"] \
            else None
        found[name] = {"frame": round(both["none"]["frame_ms"] / both["all"]["frame_ms"], 4),
                       "gpu": round(gpu, 4) if gpu else None}
    return found


def report(rows, width, height, renderer_name: str, from_driver: bool) -> None:
    """The table of rows, then each material's ratio."""
    counted = "Mesa's NIR, static" if from_driver else "- (the driver reports none)"
    print(f"aging materials at {width}x{height}, {AGE:.0f} years, on {renderer_name}")
    print(f"alu/tex: the colour pass's fragment program as compiled ({counted}); src: its expanded source, "
          "every permutation's branch; diff: 8-bit image difference from the material with all its tables")
    print(f"{'material':>8} {'tables':>20} {'gpu ms':>7} {'frame ms':>8} {'alu':>4} {'tex':>3} {'src ops':>7}"
          f" {'src tex':>7} {'diff max':>8} {'diff mean':>9} {'seed instr':>10} {'seed tex':>8}")
    for row in rows:
        counts = row["driver"] or {"alu": "-", "texture": "-"}
        gpu = f"{row['gpu_ms']:.2f}" if row["gpu_ms"] is not None else "-"
        print(f"{row['material']:>8} {row['tables']:>20} {gpu:>7} {row['frame_ms']:>8.2f} {counts['alu']:>4}"
              f" {counts['texture']:>3} {row['source']['alu']:>7} {row['source']['texture']:>7}"
              f" {row['difference_max']:>8} {row['difference_mean']:>9.4f}"
              f" {row['seed_instructions']:>10} {row['seed_textures']:>8}")
    for name, found in ratios(rows).items():
        print(f"{name:>8}: without its tables / with them: frame time {found['frame']:.3f}x, GPU time "
              f"{found['gpu'] or '-'}x (the seed: tables 2x faster)")


if __name__ == "__main__":
    main()
