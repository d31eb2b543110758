"""Screen-space adaptive tessellation of the Ogre against uniform
refinement, measured in the same run: what the adaptive rule saves at equal
screen error, and what a frame of it costs.

The creature is the Ogre's control mesh (demos/ogre_character.py: 2,490
quads, creased lips and brow, a nose and a heavy brow, isolated 3 levels
deep: 7,514 B-spline patches and 616 Gregory end caps), framed at five
distances: its height on screen from 15% of a 1280 x 720 frame to 240%
(the last two close-ups, where most of it is off-screen). At each:

* adaptive: the renderer's default rule (8 pixels a segment at most,
  0.5 pixels of error at most): triangles, and the largest distance in
  pixels between the triangles and the limit surface (measured on the CPU
  tessellation at every triangle's centre and edge middles, against the
  limit surface itself);
* uniform levels 1 to 4: every control edge cut into 2^level segments (the
  triangles uniform refinement would draw, at limit positions), with the
  same error measure; and the uniform level that first reaches the
  adaptive error, with its triangles over the adaptive ones;
* CPU ms per frame: the renderer's tessellation stage (posing, patch
  points, levels, upload), and the CPU tessellator alone;
* frame ms until glFinish, the GPU's tessellation stages drawing the
  creature (one light, its shadow map), adaptive and at the matching
  uniform level, and the same frame tessellated on the CPU. On llvmpipe
  the tessellation stages run on the CPU's cores.

    python bench/tessellation.py [--size 1280x720] [--repeats 5] [--quick] [--json]

``--quick`` measures three of the distances (15%, 60%, 240%) with 3 repeats
at the same size, so its figures are the full run's rows (about a minute on
two idle cores, under two on busy ones).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from demoengine.cli import parse_size
from demoengine.demos.content import looking_at, subdivision_primitive
from demoengine.demos.ogre_character import ogre_cage
from demoengine.geometry.subdivision.tessellation import screen_error, tessellate
from demoengine.gpu import Device, RenderTarget
from demoengine.render import Renderer, View
from demoengine.render.options import TessellationOptions
from demoengine.render.subdivision import control_values
from demoengine.scene import Camera, Light, Material, Mesh, Node, Scene
from timing import median_ms

#: The creature's height on screen, as a share of the frame's.
SHARES = (0.15, 0.3, 0.6, 1.2, 2.4)
QUICK_SHARES = (0.15, 0.6, 2.4)
FOV_Y = np.radians(40.0)
LEVELS = (1, 2, 3, 4)


def creature_scene():
    """The Ogre's cage as an adaptive surface, a key light with a shadow map, a camera."""
    cage = ogre_cage()
    primitive = subdivision_primitive(cage, Material("skin_ogre", {}), 3)
    sun = looking_at("sun", (3.0, 6.0, 4.0), (0.0, 1.0, 0.0), light=Light("directional", intensity=3.0))
    sun.light.cast_shadows = True
    camera = Node("camera", camera=Camera(fov_y=FOV_Y, near=0.05, far=100.0))
    scene = Scene([Node("ogre", mesh=Mesh([primitive])), sun, camera])
    return scene, camera, primitive, cage


def place(camera: Node, cage, share: float) -> None:
    """The camera looking at the creature's chest from where its height fills ``share`` of the frame."""
    low, high = cage.positions.min(axis=0), cage.positions.max(axis=0)
    centre = (low + high) / 2
    distance = (high[1] - low[1]) / share / (2 * np.tan(FOV_Y / 2)) + (high[2] - low[2]) / 2
    target = centre + [0.0, 0.15 * (high[1] - low[1]) if share > 1 else 0.0, 0.0]
    camera.matrix = looking_at("c", target + [0.0, 0.0, distance], target).matrix


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=parse_size, default=(1280, 720))
    parser.add_argument("--repeats", type=int, default=None, help="frames a median is taken of (default 5, quick 3)")
    parser.add_argument("--quick", action="store_true", help="three of the five distances, 3 repeats")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    repeats = args.repeats or (3 if args.quick else 5)
    shares = QUICK_SHARES if args.quick else SHARES
    width, height = args.size
    scene, camera, primitive, cage = creature_scene()
    node = scene.find("ogre")
    with Device.headless() as device:
        renderer = Renderer(device)
        target = RenderTarget(device, (width, height), color=("srgba8",), depth="depth24")
        tables = renderer.subdivisions.tables(primitive)
        tessellation = tables.tessellation
        values = control_values(node, primitive)
        quads, (regular, ends) = len(cage.quads), tessellation.table.patch_counts
        print(f"the Ogre: {quads:,} control quads, {regular:,} B-spline patches + {ends} Gregory end caps; "
              f"{width}x{height} on {device.capabilities.renderer}")
        print(f"{'height':>7} {'adaptive':>9} {'error':>6} " + " ".join(f"{'L' + str(k):>8} {'err':>5}"
                                                                    for k in LEVELS)
              + f" {'match':>6} {'x tris':>6} {'cpu ms':>7} {'cpu tess':>8} {'gpu frame':>9} {'uniform':>8}"
              f" {'cpu frame':>9}")
        rows = []
        fixed = {level: tessellate(tessellation, values, tessellation.fixed_levels(level)) for level in LEVELS}
        for share in shares:
            place(camera, cage, share)
            options = TessellationOptions()
            view = View(scene, camera, tessellation=options)
            frame = renderer.prepare(view, (width, height))
            view_projection = frame.projection @ frame.view_matrix
            model = node.world_matrix.astype(np.float64)
            levels = tessellation.levels(values, model, view_projection, height, options.pixels_per_segment,
                                         options.max_error)
            adaptive = tessellate(tessellation, values, levels)
            error = float(screen_error(tessellation, adaptive, values, model, view_projection, height).max())
            uniform = {}
            for level, result in fixed.items():  # the same triangles at every distance; their error on screen not
                uniform[level] = (len(result.indices), float(screen_error(tessellation, result, values, model,
                                                                          view_projection, height).max()))
            match = next((k for k in LEVELS if uniform[k][1] <= error), None)
            cpu_stage = median_ms(lambda: renderer.subdivisions.prepare(view, frame.draw_list,
                                                                       np.flatnonzero(frame.alive), view_projection,
                                                                       height), repeats)
            cpu_tessellator = median_ms(lambda: tessellate(tessellation, values, levels), repeats)

            def frame_ms(**choice):
                chosen = View(scene, camera, tessellation=TessellationOptions(**choice))

                def work():
                    renderer.render(chosen, target)
                    device.gl.finish()
                return median_ms(work, repeats)
            gpu = frame_ms()
            matched = frame_ms(level=match) if match is not None else None
            cpu_frame = frame_ms(method="cpu")
            row = {"height_share": share, "adaptive_triangles": len(adaptive.indices), "adaptive_error_px": error,
                   "uniform": {str(k): {"triangles": t, "error_px": e} for k, (t, e) in uniform.items()},
                   "matching_level": match,
                   "uniform_over_adaptive": uniform[match][0] / len(adaptive.indices) if match else None,
                   "cpu_stage_ms": cpu_stage, "cpu_tessellator_ms": cpu_tessellator, "gpu_frame_ms": gpu,
                   "matching_uniform_frame_ms": matched, "cpu_frame_ms": cpu_frame}
            rows.append(row)
            cells = " ".join(f"{t:>8,} {e:>5.2f}" for t, e in uniform.values())
            ratio = f"{row['uniform_over_adaptive']:>6.2f}" if match else f"{'-':>6}"
            level = str(match) if match else f">{LEVELS[-1]}"
            print(f"{share:>6.0%} {len(adaptive.indices):>9,} {error:>6.2f} {cells} {level:>6} {ratio}"
                  f" {cpu_stage:>7.1f} {cpu_tessellator:>8.1f} {gpu:>9.1f} "
                  f"{(f'{matched:.1f}' if matched is not None else '-'):>8} {cpu_frame:>9.1f}")
        wide = rows[0]
        print(f"seed: about 4,000 faces -> about 17,000 triangles; here {quads:,} control quads -> "
              f"{wide['adaptive_triangles']:,} triangles at the widest shot "
              f"({shares[0]:.0%} of {height} px, 8 px a segment, 0.5 px of error)")
        target.release()
        renderer.release()
    if args.json:
        print(json.dumps({"size": [width, height], "quick": args.quick, "repeats": repeats, "control_quads": quads,
                          "patches": [regular, ends], "distances": rows}))


if __name__ == "__main__":
    main()
