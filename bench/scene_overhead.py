"""The renderer against a bare moderngl loop, in one run, on one 256x256 target.

Scenes of N cubes, each its own node, eight materials, half of them behind
the camera (outside the frustum). Three ways to draw them:

* renderer, shared mesh: every cube uses one mesh, so culling leaves N/2
  draws that instancing turns into a handful of batches;
* renderer, distinct meshes: every cube has a mesh of its own, so nothing can
  be instanced and each visible cube is its own draw (the worst case);
* bare: moderngl alone, every cube drawn with one uniform update (its model
  matrix), no culling, the eight colours set when they change; with one
  vertex array for all the cubes when the renderer's scene shares a mesh,
  and one per cube when it does not, so both sides bind the same.

All use the same unlit shading and no multisampling. "cpu" is the time of the
call (the renderer's render(), the bare loop); "frame" adds glFinish.

    python bench/scene_overhead.py [--counts 2000 10000] [--repeats 9] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from demoengine.geometry import primitives, transforms
from demoengine.gpu import Buffer, Device, PipelineState, RenderTarget, VertexArray, VertexBinding
from demoengine.render import Renderer, View
from demoengine.scene import Camera, Material, Mesh, Node, Primitive, Scene

SIZE = (256, 256)
MATERIALS = 8
BARE_VERTEX = """
in vec3 in_position;
uniform mat4 u_model;
uniform mat4 u_view_projection;
void main() { gl_Position = u_view_projection * u_model * vec4(in_position, 1.0); }
"""
BARE_FRAGMENT = """
uniform vec4 u_color;
layout(location = 0) out vec4 frag_color;
void main() { frag_color = u_color; }
"""


def colours() -> list[tuple[float, float, float, float]]:
    return [(0.2 + 0.1 * i, 0.9 - 0.1 * i, 0.5, 1.0) for i in range(MATERIALS)]


def cube_positions(count: int) -> np.ndarray:
    """Half the cubes on a grid in front of the camera, half behind it."""
    rng = np.random.default_rng(0)
    side = int(np.ceil(np.sqrt(count / 2)))
    i = np.arange(count)
    front = i < count // 2
    grid = i % (count // 2)
    x = (grid % side - side / 2) * 0.5 + rng.uniform(-0.1, 0.1, count)
    y = (grid // side - side / 2) * 0.5 + rng.uniform(-0.1, 0.1, count)
    z = np.where(front, -side * 0.6, side * 0.6)
    return np.stack([x, y, z], -1)


def build_scene(count: int, shared: bool) -> tuple[Scene, Node]:
    box = primitives.box((0.3, 0.3, 0.3))
    materials = [Material("unlit", {"color": c}) for c in colours()]
    shared_primitives = [Primitive({"POSITION": box.positions}, box.indices, material=m) for m in materials]
    scene = Scene()
    for i, position in enumerate(cube_positions(count)):
        material = i * MATERIALS // count
        # Distinct meshes get arrays of their own: nothing could tell them alike.
        prim = shared_primitives[material] if shared else Primitive({"POSITION": box.positions.copy()},
                                                                    box.indices.copy(), material=materials[material])
        scene.add(Node(f"cube{i}", translation=position, mesh=Mesh([prim])))
    camera = scene.add(Node("camera", camera=Camera(near=0.1, far=500.0)))
    return scene, camera


def time_renderer(device, renderer, count, shared, repeats):
    scene, camera = build_scene(count, shared)
    view = View(scene, camera, msaa=0)
    target = RenderTarget(device, SIZE, depth=None)
    renderer.render(view, target)  # uploads and compiles
    device.finish()
    cpu, frame = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        stats = renderer.render(view, target)
        cpu.append(time.perf_counter() - start)
        device.finish()
        frame.append(time.perf_counter() - start)
    target.release()
    return statistics.median(cpu) * 1e3, statistics.median(frame) * 1e3, stats


def time_bare(device, count, shared, repeats):
    ctx = device._ctx  # the bare loop is moderngl itself, on the same context
    program = ctx.program(vertex_shader="#version 410 core\n" + BARE_VERTEX,
                          fragment_shader="#version 410 core\n" + BARE_FRAGMENT)
    box = primitives.box((0.3, 0.3, 0.3))
    buffers, vertex_arrays = [], []
    for _ in range(1 if shared else count):
        vbo, ibo = ctx.buffer(box.positions.tobytes()), ctx.buffer(box.indices.tobytes())
        buffers += [vbo, ibo]
        vertex_arrays.append(ctx.vertex_array(program, [(vbo, "3f", "in_position")], ibo, index_element_size=4))
    vaos = vertex_arrays * count if shared else vertex_arrays
    models = [np.ascontiguousarray(transforms.translation(p).T).tobytes() for p in cube_positions(count)]
    colour_of = [i * MATERIALS // count for i in range(count)]
    colour_bytes = [np.float32(c).tobytes() for c in colours()]
    projection = transforms.perspective(np.radians(45), SIZE[0] / SIZE[1], 0.1, 500.0)
    fbo = ctx.framebuffer([ctx.texture(SIZE, 4)])
    u_model, u_colour = program["u_model"], program["u_color"]
    program["u_view_projection"].write(np.ascontiguousarray(projection.T).tobytes())

    def frame_once():
        fbo.use()
        fbo.clear()
        ctx.enable_only(0x0B71 | 0x0B44)  # DEPTH_TEST | CULL_FACE
        current = -1
        for model, colour, vao in zip(models, colour_of, vaos):
            if colour != current:
                u_colour.write(colour_bytes[colour])
                current = colour
            u_model.write(model)
            vao.render()

    frame_once()
    device.finish()
    cpu, frame = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        frame_once()
        cpu.append(time.perf_counter() - start)
        device.finish()
        frame.append(time.perf_counter() - start)
    ctx.detect_framebuffer(0).use()  # never delete the bound framebuffer (moderngl would rebind it)
    for obj in (*vertex_arrays, *buffers, fbo, program):
        obj.release()
    device.state.reset()  # the bare loop changed GL state behind the cache
    return statistics.median(cpu) * 1e3, statistics.median(frame) * 1e3


def run(counts, repeats) -> dict:
    device = Device.headless()
    renderer = Renderer(device)
    rows = []
    for count in counts:
        for shared in (True, False):
            bare_cpu, bare_frame = time_bare(device, count, shared, repeats)
            cpu, frame, stats = time_renderer(device, renderer, count, shared, repeats)
            rows.append({
                "objects": count, "mesh": "shared" if shared else "distinct",
                "renderer_cpu_ms": cpu, "renderer_frame_ms": frame,
                "bare_cpu_ms": bare_cpu, "bare_frame_ms": bare_frame,
                "cpu_ratio": cpu / bare_cpu, "frame_ratio": frame / bare_frame,
                "draws": stats.draws, "instances": stats.instances, "culled": stats.culled,
                "triangles": stats.triangles, "state_changes": stats.state_changes,
                "program_binds": stats.program_binds,
                "stages_ms": {k: round(v, 3) for k, v in stats.cpu_ms.items()},
            })
    renderer.release()
    renderer_name = device.capabilities.renderer
    device.release()
    return {"renderer": renderer_name, "size": list(SIZE), "repeats": repeats, "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[2000, 10000])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    result = run(args.counts, args.repeats)
    print(f"scene overhead, {result['size'][0]}x{result['size'][1]}, median of {result['repeats']}, "
          f"{result['renderer']}")
    print(f"{'objects':>8} {'mesh':>9} {'cpu ms':>8} {'bare':>8} {'ratio':>6} {'frame ms':>9} {'bare':>8} "
          f"{'ratio':>6} {'draws':>6} {'inst':>6} {'culled':>6}")
    for r in result["rows"]:
        print(f"{r['objects']:>8} {r['mesh']:>9} {r['renderer_cpu_ms']:8.2f} {r['bare_cpu_ms']:8.2f} "
              f"{r['cpu_ratio']:6.2f} {r['renderer_frame_ms']:9.2f} {r['bare_frame_ms']:8.2f} "
              f"{r['frame_ratio']:6.2f} {r['draws']:>6} {r['instances']:>6} {r['culled']:>6}")
    for r in result["rows"]:
        print(f"  {r['objects']} {r['mesh']}: stages {r['stages_ms']}, state changes {r['state_changes']}, "
              f"program binds {r['program_binds']}")
    by_key = {(r["objects"], r["mesh"]): r for r in result["rows"]}
    if (10000, "shared") in by_key:
        r = by_key[(10000, "shared")]
        print(f"bar: renderer frame faster than bare at 10,000 objects -> "
              f"{'met' if r['frame_ratio'] < 1.0 else 'NOT met'} ({r['frame_ratio']:.2f})")
    if (2000, "distinct") in by_key:
        r = by_key[(2000, "distinct")]
        print(f"bar: renderer cpu under 1.3x bare at 2,000 distinct objects -> "
              f"{'met' if r['cpu_ratio'] < 1.3 else 'NOT met'} ({r['cpu_ratio']:.2f})")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
