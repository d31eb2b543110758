"""The gpu layer's overhead against bare moderngl, in one run.

Both loops draw the same N small quads into the same 256x256 target on the
same context, setting two parameters per draw (an offset and a colour):

* engine: ``StateCache.apply`` + ``Program.set`` (type- and shape-checked) +
  ``VertexArray.draw``;
* bare:   ``program["name"].value = ...`` + ``vao.render()``.

Each loop runs ``--repeats`` times, alternating, and the medians are compared:
"submit" is the CPU time of the loop alone, "frame" adds ``glFinish`` (the
rasterization, which is the same work on both sides).

    python bench/gpu_layer.py [--draws 2000] [--repeats 15] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from demoengine.gpu import Buffer, Device, PipelineState, RenderTarget, VertexArray, VertexBinding, VertexFormat

VERTEX = """
in vec2 in_position;
uniform vec2 u_offset;
void main() { gl_Position = vec4(in_position * 0.02 + u_offset, 0.0, 1.0); }
"""
FRAGMENT = """
uniform vec4 u_color;
layout(location = 0) out vec4 frag_color;
void main() { frag_color = u_color; }
"""


def run(draws: int, repeats: int) -> dict:
    device = Device.headless()
    device.shaders.add_source("bench/quad.vert.glsl", VERTEX)
    device.shaders.add_source("bench/quad.frag.glsl", FRAGMENT)
    program = device.programs.get(vertex="bench/quad.vert.glsl", fragment="bench/quad.frag.glsl")
    quad = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]], np.float32)
    buffer = Buffer(device, quad)
    vertex_array = VertexArray(device, program, [VertexBinding(buffer, [("in_position", VertexFormat(2))])])
    target = RenderTarget(device, (256, 256), color=("rgba8",), depth="depth24")

    rng = np.random.default_rng(0)
    offsets = [tuple(map(float, o)) for o in rng.uniform(-0.95, 0.95, size=(draws, 2))]
    colors = [tuple(map(float, c)) for c in rng.uniform(0, 1, size=(draws, 4))]
    state = PipelineState(depth_test=False, cull="none")

    # The bare loop uses the same context and objects, through moderngl alone.
    ctx = device.gl
    bare_program = program._program
    bare_vao = vertex_array._vao
    offset_uniform, color_uniform = bare_program["u_offset"], bare_program["u_color"]
    strip = 5  # moderngl.TRIANGLE_STRIP

    def engine_frame() -> float:
        target.use()
        start = time.perf_counter()
        for offset, color in zip(offsets, colors):
            device.state.apply(state)
            program.set("u_offset", offset)
            program.set("u_color", color)
            vertex_array.draw("triangle_strip")
        return time.perf_counter() - start

    def bare_frame() -> float:
        start = time.perf_counter()
        for offset, color in zip(offsets, colors):
            offset_uniform.value = offset
            color_uniform.value = color
            bare_vao.render(strip)
        return time.perf_counter() - start

    def timed(frame) -> tuple[float, float]:
        target.clear()
        device.finish()
        start = time.perf_counter()
        submit = frame()
        device.finish()
        return submit, time.perf_counter() - start

    device.state.apply(state)
    for frame in (engine_frame, bare_frame):  # warm up both paths
        timed(frame)
    engine, bare = [], []
    for _ in range(repeats):
        engine.append(timed(engine_frame))
        device.state.reset()  # the bare loop bypasses the cache; make it re-set everything
        bare.append(timed(bare_frame))
        device.state.apply(state)

    def median_ms(samples, index):
        return statistics.median(s[index] for s in samples) * 1e3

    figures = {
        "draws": draws,
        "repeats": repeats,
        "renderer": device.capabilities.renderer,
        "engine_submit_ms": median_ms(engine, 0),
        "bare_submit_ms": median_ms(bare, 0),
        "engine_frame_ms": median_ms(engine, 1),
        "bare_frame_ms": median_ms(bare, 1),
        "state_changes": device.state.changes,
    }
    figures["submit_ratio"] = figures["engine_submit_ms"] / figures["bare_submit_ms"]
    figures["frame_ratio"] = figures["engine_frame_ms"] / figures["bare_frame_ms"]
    for resource in (vertex_array, buffer, target):
        resource.release()
    device.release()
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--draws", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    f = run(args.draws, args.repeats)
    print(f"gpu layer vs bare moderngl: {f['draws']} draws, 2 parameters each, median of {f['repeats']}")
    print(f"renderer: {f['renderer']}")
    print(f"{'':10}{'engine ms':>12}{'bare ms':>12}{'ratio':>9}")
    print(f"{'submit':10}{f['engine_submit_ms']:12.2f}{f['bare_submit_ms']:12.2f}{f['submit_ratio']:9.3f}")
    print(f"{'frame':10}{f['engine_frame_ms']:12.2f}{f['bare_frame_ms']:12.2f}{f['frame_ratio']:9.3f}")
    print(f"bar: ratio under 1.3 -> {'met' if f['submit_ratio'] < 1.3 else 'NOT met'}")
    if args.json:
        print(json.dumps(f))


if __name__ == "__main__":
    main()
