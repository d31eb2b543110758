"""Rasterization against analytic coverage, and the full-screen pass."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import (TOPOLOGIES, Buffer, GpuTimers, PipelineState, RenderTarget, VertexArray, VertexBinding,
                            VertexFormat, vertex_data)

from conftest import fragment_pass


def triangle_program(device):
    device.shaders.add_source("test/tri.vert.glsl",
                              "in vec2 in_position; void main() { gl_Position = vec4(in_position, 0.0, 1.0); }")
    device.shaders.add_source("test/tri.frag.glsl", "layout(location = 0) out vec4 c; void main() { c = vec4(1.0); }")
    return device.programs.get(vertex="test/tri.vert.glsl", fragment="test/tri.frag.glsl")


@pytest.mark.parametrize("vertices", [
    [(-0.83, -0.71), (0.77, -0.52), (0.1, 0.91)],
    [(-0.95, 0.9), (-0.2, -0.93), (0.88, 0.31)],
    [(-0.6, -0.6), (0.61, -0.58), (-0.55, 0.63)],
])
def test_a_rasterized_triangle_covers_its_analytic_area(device, vertices):
    size = 256
    ndc = np.array(vertices, np.float32)
    buffer = Buffer(device, ndc)
    vao = VertexArray(device, triangle_program(device), [VertexBinding(buffer, [("in_position", VertexFormat(2))])])
    target = RenderTarget(device, (size, size), color=("r8",), depth=None)
    target.clear()
    target.use()
    device.state.apply(PipelineState(depth_test=False, cull="none"))
    vao.draw()
    covered = np.count_nonzero(target.read())
    pixels = (ndc + 1.0) * 0.5 * size
    (x0, y0), (x1, y1), (x2, y2) = pixels
    area = abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)) / 2.0
    assert abs(covered - area) / area < 0.01
    for resource in (vao, buffer, target):
        resource.release()


def test_vertex_array_skips_attributes_the_program_does_not_read(device):
    interleaved = np.array([[-1, -1, 9, 9, 9], [3, -1, 9, 9, 9], [-1, 3, 9, 9, 9]], np.float32)
    buffer = Buffer(device, interleaved)
    layout = [("in_position", VertexFormat(2)), ("in_unused", VertexFormat(3))]
    vao = VertexArray(device, triangle_program(device), [VertexBinding(buffer, layout)])
    target = RenderTarget(device, (4, 4), color=("r8",), depth=None)
    target.clear()
    target.use()
    device.state.apply(PipelineState(depth_test=False, cull="none"))
    vao.draw()
    np.testing.assert_array_equal(target.read(), 255)
    with pytest.raises(ConfigError, match="in_position"):
        VertexArray(device, triangle_program(device), [VertexBinding(buffer, [("in_other", VertexFormat(2))])])
    with pytest.raises(ConfigError, match="VertexFormat"):
        VertexBinding(buffer, [("in_position", "2f")])
    with pytest.raises(ConfigError, match="1 to 4"):
        VertexFormat(2, "float64")
    for resource in (vao, buffer, target):
        resource.release()


def test_fullscreen_pass_covers_every_pixel_with_its_centre_uv(device):
    width, height = 7, 5
    target = RenderTarget(device, (width, height), color=("rgba32f",), depth=None)
    target.clear()
    fragment_pass(device, "in vec2 v_uv; layout(location = 0) out vec4 c; void main() { c = vec4(v_uv, 1.0, 1.0); }"
                  ).draw(target)
    out = target.read()
    x = (np.arange(width) + 0.5) / width
    y = (np.arange(height) + 0.5) / height
    np.testing.assert_allclose(out[..., 0], np.broadcast_to(x, (height, width)), atol=1e-6)
    np.testing.assert_allclose(out[..., 1], np.broadcast_to(y[::-1, None], (height, width)), atol=1e-6)
    np.testing.assert_array_equal(out[..., 2], 1.0)
    target.release()


def test_gpu_timers_report_each_pass(device):
    target = RenderTarget(device, (64, 64), color=("rgba8",), depth=None)
    busy = fragment_pass(device, """
        layout(location = 0) out vec4 c;
        void main() { float s = 0.0; for (int i = 0; i < 64; ++i) s += sin(gl_FragCoord.x * float(i)); c = vec4(s); }
        """)
    timers = GpuTimers(device)
    with timers.measure("busy"):
        busy.draw(target)
    with timers.measure("clear"):
        target.clear()
    ms = timers.milliseconds()
    assert set(ms) == {"busy", "clear"}
    assert all(isinstance(v, float) and 0.0 <= v < 60_000 for v in ms.values())
    assert ms["busy"] > 0.0
    with pytest.raises(ConfigError, match="nest"):
        with timers.measure("outer"):
            with timers.measure("inner"):
                pass
    target.release()


@pytest.mark.parametrize("array,normalized,scalar,expected", [
    (np.zeros((3, 2), np.float64), False, "float32", np.zeros((3, 2), np.float32)),
    (np.full((3, 4), 255, np.uint8), True, "uint8", np.full((3, 4), 255, np.uint8)),   # the GPU divides
    (np.full((3, 2), 65535, np.uint16), True, "float32", np.ones((3, 2), np.float32)),  # divided here
    (np.full((3, 2), -32767, np.int16), True, "float32", -np.ones((3, 2), np.float32)),
    (np.full((3, 4), 7, np.uint16), False, "uint16", np.full((3, 4), 7, np.uint16)),    # joints stay integers
])
def test_vertex_data_converts_what_the_gpu_cannot_read(array, normalized, scalar, expected):
    data, fmt = vertex_data(array, normalized=normalized)
    assert fmt.scalar == scalar and fmt.components == array.shape[1]
    assert fmt.normalized == (scalar == "uint8" and normalized) and fmt.nbytes == data.itemsize * data.shape[1]
    np.testing.assert_array_equal(data, expected)
    assert data.dtype == expected.dtype


def test_vertex_formats_refuse_what_no_backend_reads():
    with pytest.raises(ConfigError, match="normalized int16"):
        VertexFormat(2, "int16", normalized=True)
    with pytest.raises(ConfigError, match="1 to 4"):
        VertexFormat(5)
    with pytest.raises(ConfigError, match="float or an integer"):
        vertex_data(np.zeros((2, 2), np.int64))
    assert "patches" in TOPOLOGIES and "triangles" in TOPOLOGIES
