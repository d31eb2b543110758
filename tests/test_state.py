"""Pipeline state: the cache changes only what differs, and each field
really reaches GL (checked against NumPy on 1x1 float targets)."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import PipelineState, RenderTarget, StateCache
from demoengine.gpu.state import STATE_FIELDS

from conftest import fragment_pass


class RecordingBackend:
    """Forwards to the real backend and records every state-setting call."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = []

    def __getattr__(self, name):
        attr = getattr(self.inner, name)
        if name not in STATE_FIELDS:
            return attr

        def record(value):
            self.calls.append((name, value))
            attr(value)
        return record


@pytest.fixture
def recording_cache(device):
    backend = RecordingBackend(device.state._gl)
    cache = StateCache(device, backend=backend)
    yield cache, backend
    device.state.reset()  # the device's own cache must not trust what this one did


def test_applying_the_same_state_twice_changes_nothing(recording_cache):
    cache, backend = recording_cache
    state = PipelineState(blend="alpha", cull="none")
    assert cache.apply(state) == len(STATE_FIELDS)  # first apply sets everything
    backend.calls.clear()
    assert cache.apply(state) == 0
    assert cache.apply(PipelineState(blend="alpha", cull="none")) == 0  # equal value, other object
    assert backend.calls == []
    assert cache.changes == len(STATE_FIELDS)


def test_only_differing_fields_are_set_and_counted(recording_cache):
    cache, backend = recording_cache
    cache.apply(PipelineState())
    backend.calls.clear()
    before = cache.changes
    assert cache.apply(PipelineState(depth_write=False, blend="additive")) == 2
    assert sorted(backend.calls) == [("blend", "additive"), ("depth_write", False)]
    assert cache.changes == before + 2
    cache.reset()
    backend.calls.clear()
    assert cache.apply(PipelineState()) == len(STATE_FIELDS)
    assert len(backend.calls) == len(STATE_FIELDS)


def test_texture_binds_are_skipped_when_already_bound(device, recording_cache):
    from demoengine.gpu import Texture2D
    cache, _ = recording_cache
    texture = Texture2D(device, (2, 2))
    cache.bind_texture(3, texture)
    cache.bind_texture(3, texture)
    assert cache.texture_binds == 1
    other = Texture2D(device, (2, 2))
    cache.bind_texture(3, other)
    assert cache.texture_binds == 2
    texture.release()
    other.release()


WRITE = """
uniform vec4 u_color;
uniform float u_depth;
layout(location = 0) out vec4 c;
void main() { c = u_color; gl_FragDepth = u_depth; }
"""


@pytest.fixture
def pixel(device):
    target = RenderTarget(device, (1, 1), color=("rgba32f",), depth="depth24")
    program_pass = fragment_pass(device, WRITE)
    yield target, program_pass
    target.release()


def draw(device, target, program_pass, state, color, depth=0.5):
    program_pass.state = state
    program_pass.draw(target, params={"u_color": tuple(color), "u_depth": depth})


SRC = np.array([0.8, 0.2, 0.1, 0.25])
DST = np.array([0.2, 0.4, 0.6, 0.5])


@pytest.mark.parametrize("mode,expected", [
    ("opaque", SRC),
    ("alpha", np.r_[SRC[:3] * SRC[3] + DST[:3] * (1 - SRC[3]), SRC[3] + DST[3] * (1 - SRC[3])]),
    ("premultiplied", SRC + DST * (1 - SRC[3])),
    ("additive", SRC + DST),
    ("multiply", SRC * DST),
])
def test_blend_modes_match_their_equations(device, pixel, mode, expected):
    target, program_pass = pixel
    target.clear(color=tuple(DST))
    draw(device, target, program_pass, PipelineState(depth_test=False, cull="none", blend=mode), SRC)
    np.testing.assert_allclose(target.read()[0, 0], expected, atol=1e-6)


def test_depth_test_function_and_write_mask(device, pixel):
    target, program_pass = pixel
    a, b = (1, 0, 0, 1), (0, 1, 0, 1)
    test = PipelineState(cull="none")
    target.clear(depth=1.0)
    draw(device, target, program_pass, test, a, depth=0.3)
    draw(device, target, program_pass, test, b, depth=0.6)       # farther: rejected
    assert target.read()[0, 0].tolist() == list(a)
    draw(device, target, program_pass, test.replace(depth_func=">"), b, depth=0.6)
    assert target.read()[0, 0].tolist() == list(b)
    target.clear(depth=1.0)
    draw(device, target, program_pass, test.replace(depth_write=False), a, depth=0.3)
    draw(device, target, program_pass, test, b, depth=0.6)       # nothing was written: passes
    assert target.read()[0, 0].tolist() == list(b)
    target.clear(depth=0.1)
    draw(device, target, program_pass, test.replace(depth_test=False), a, depth=0.9)
    assert target.read()[0, 0].tolist() == list(a)


def test_color_mask(device, pixel):
    target, program_pass = pixel
    target.clear(color=(0.0, 0.0, 0.0, 0.0))
    draw(device, target, program_pass,
         PipelineState(depth_test=False, cull="none", color_mask=(False, True, False, True)), (1, 1, 1, 1))
    assert target.read()[0, 0].tolist() == [0, 1, 0, 1]
    device.state.apply(PipelineState())


def test_face_culling_and_winding(device, pixel):
    target, program_pass = pixel  # the full-screen triangle winds counter-clockwise
    for state, drawn in ((PipelineState(depth_test=False, cull="back"), True),
                         (PipelineState(depth_test=False, cull="front"), False),
                         (PipelineState(depth_test=False, cull="back", front_face="cw"), False),
                         (PipelineState(depth_test=False, cull="none", front_face="cw"), True)):
        target.clear()
        draw(device, target, program_pass, state, (1, 1, 1, 1))
        assert (target.read()[0, 0, 0] == 1.0) == drawn, state


def test_polygon_offset_pushes_depth_back(device):
    from test_target import draw_diagonal
    depths = []
    for offset in ((0.0, 0.0), (0.0, 4096.0)):
        target = RenderTarget(device, (8, 8), color=("rgba8",), depth="depth24")
        target.clear()
        device.state.apply(PipelineState(cull="none", polygon_offset=offset))
        draw_diagonal_keep_state(device, target)
        depths.append(target.read_depth()[7, 6])  # a pixel inside the lower-right triangle
        target.release()
    device.state.apply(PipelineState())
    assert depths[0] == pytest.approx(0.5, abs=1e-6)
    assert depths[1] > depths[0] + 1e-4


def draw_diagonal_keep_state(device, target):
    from demoengine.gpu import Buffer, VertexArray, VertexBinding, VertexFormat
    device.shaders.add_source("test/flat.vert.glsl",
                              "in vec2 in_position; void main() { gl_Position = vec4(in_position, 0.0, 1.0); }")
    device.shaders.add_source("test/flat.frag.glsl", "out vec4 c; void main() { c = vec4(1.0); }")
    program = device.programs.get(vertex="test/flat.vert.glsl", fragment="test/flat.frag.glsl")
    buffer = Buffer(device, np.array([[-1, -1], [1, -1], [1, 1]], np.float32))
    vao = VertexArray(device, program, [VertexBinding(buffer, [("in_position", VertexFormat(2))])])
    target.use()
    vao.draw()
    vao.release()
    buffer.release()


def test_invalid_state_is_a_config_error():
    for bad in ({"blend": "screen"}, {"depth_func": "<<"}, {"cull": "both"}, {"front_face": "left"},
                {"color_mask": (True, True)}, {"point_size": 0.0}):
        with pytest.raises(ConfigError):
            PipelineState(**bad)
    state = PipelineState(polygon_offset=(1, 2))
    assert state.polygon_offset == (1.0, 2.0)
    assert hash(state) == hash(PipelineState(polygon_offset=(1.0, 2.0)))


def test_srgb_write_encodes_what_a_shader_writes_into_an_srgb_target(device):
    target = RenderTarget(device, (1, 1), color=("srgba8",), depth=None)
    program_pass = fragment_pass(device, WRITE)
    stored = {}
    for encode in (False, True):
        draw(device, target, program_pass, PipelineState(depth_test=False, cull="none", srgb_write=encode),
             (0.5, 0.5, 0.5, 1.0))
        stored[encode] = int(target.read()[0, 0, 0])
    target.release()
    assert stored[False] == 128  # stored as written
    assert abs(stored[True] - 188) <= 1  # sRGB(0.5) = 0.7354 * 255; drivers may approximate by one level


def test_patch_vertices_go_through_the_cache(recording_cache):
    cache, _ = recording_cache
    changes = cache.changes
    cache.set_patch_vertices(16)
    cache.set_patch_vertices(16)
    assert cache.changes == changes + 1
    cache.set_patch_vertices(4)
    assert cache.changes == changes + 2
