"""Render targets: MRT, depth, multisampling and resolve, resize, clear."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import PipelineState, RenderTarget

from conftest import fragment_pass

MRT = """
layout(location = 0) out vec4 a;
layout(location = 1) out vec4 b;
layout(location = 2) out vec4 c;
void main() {
    a = vec4(1.0, 0.0, 0.0, 1.0);
    b = vec4(0.0, 0.5, 0.0, 0.25);
    c = vec4(gl_FragCoord.xy, 7.0, 8.0);
}
"""


def test_each_attachment_reads_back_its_own_colour(device):
    target = RenderTarget(device, (3, 2), color=("rgba8", "rgba16f", "rgba32f"), depth=None)
    target.clear()
    fragment_pass(device, MRT).draw(target)
    np.testing.assert_array_equal(target.read(0), np.broadcast_to([255, 0, 0, 255], (2, 3, 4)))
    np.testing.assert_array_equal(target.read(1), np.broadcast_to(np.float16([0, 0.5, 0, 0.25]), (2, 3, 4)))
    coords = target.read(2)
    assert coords.dtype == np.float32
    # Top row first: the first row read holds the pixels with the largest y.
    np.testing.assert_array_equal(coords[0, :, 1], 1.5)
    np.testing.assert_array_equal(coords[1, :, 1], 0.5)
    np.testing.assert_array_equal(coords[0, :, 0], [0.5, 1.5, 2.5])
    with pytest.raises(ConfigError):
        target.read(3)
    target.release()


EDGE = """
layout(location = 0) out vec4 c;
void main() { c = vec4(1.0); }
"""


def draw_diagonal(device, target):
    """A triangle through the target's diagonal, drawn with a depth of 0.5."""
    from demoengine.gpu import Buffer, VertexArray, VertexBinding, VertexFormat
    device.shaders.add_source("test/diag.vert.glsl",
                              "in vec2 in_position; void main() { gl_Position = vec4(in_position, 0.0, 1.0); }")
    device.shaders.add_source("test/diag.frag.glsl", EDGE)
    program = device.programs.get(vertex="test/diag.vert.glsl", fragment="test/diag.frag.glsl")
    buffer = Buffer(device, np.array([[-1, -1], [1, -1], [1, 1]], np.float32))
    vao = VertexArray(device, program, [VertexBinding(buffer, [("in_position", VertexFormat(2))])])
    target.use()
    device.state.apply(PipelineState(cull="none"))
    vao.draw()
    vao.release()
    buffer.release()


def test_multisampling_resolves_edges_to_partial_coverage(device):
    single = RenderTarget(device, (16, 16), color=("rgba32f",), depth="depth24")
    multi = RenderTarget(device, (16, 16), color=("rgba32f",), depth="depth24", samples=4)
    for target in (single, multi):
        target.clear()
        draw_diagonal(device, target)
    hard = single.read()[..., 0]
    soft = multi.read()[..., 0]
    assert set(np.unique(hard)) <= {0.0, 1.0}
    assert np.any((soft > 0.0) & (soft < 1.0))  # edge pixels partly covered
    interior = (hard == 1.0) & (np.roll(hard, 1, 1) == 1.0) & (np.roll(hard, -1, 0) == 1.0)
    np.testing.assert_array_equal(soft[interior], 1.0)
    # The resolved depth is the triangle's depth where it is fully covered.
    np.testing.assert_allclose(multi.read_depth()[interior], 0.5, atol=1e-6)
    # Coverage is conserved: the mean is the triangle's half of the image.
    assert abs(soft.mean() - 0.5) < 0.02
    single.release()
    multi.release()


def test_resize_reallocates_and_still_renders(device):
    target = RenderTarget(device, (4, 4), color=("rgba8",), depth="depth24", samples=2)
    target.resize((10, 6))
    assert target.size == (10, 6)
    target.clear(color=(0.0, 1.0, 0.0, 1.0))
    image = target.read()
    assert image.shape == (6, 10, 4)
    np.testing.assert_array_equal(image[..., 1], 255)
    assert target.read_depth().shape == (6, 10)
    target.release()


def test_clear_ignores_the_current_write_masks(device):
    target = RenderTarget(device, (2, 2), color=("rgba8",), depth="depth24")
    target.use()
    device.state.apply(PipelineState(depth_write=False, color_mask=(False, False, False, False)))
    target.clear(color=(1.0, 1.0, 1.0, 1.0), depth=0.25)
    np.testing.assert_array_equal(target.read(), 255)
    np.testing.assert_allclose(target.read_depth(), 0.25, atol=1e-6)
    # The masks still hold for draws after the clear.
    black = fragment_pass(device, "layout(location = 0) out vec4 c; void main() { c = vec4(0.0); }")
    black.state = device.state.current.replace(depth_test=False, cull="none")
    black.draw(target)
    np.testing.assert_array_equal(target.read(), 255)
    device.state.apply(PipelineState())
    target.release()


def test_target_errors(device):
    with pytest.raises(ConfigError):
        RenderTarget(device, (4, 4), color=(), depth=None)
    with pytest.raises(ConfigError, match="samples"):
        RenderTarget(device, (4, 4), samples=device.capabilities.max_samples * 2)
    no_depth = RenderTarget(device, (4, 4), depth=None)
    with pytest.raises(ConfigError, match="no depth"):
        no_depth.read_depth()
    no_depth.release()


def test_an_srgb_target_is_cleared_to_what_a_draw_of_the_colour_stores(device):
    from demoengine.gpu import PipelineState
    target = RenderTarget(device, (4, 4), color=("srgba8",), depth=None)
    linear = RenderTarget(device, (1, 1), depth=None)
    assert target.is_srgb and not linear.is_srgb
    linear.release()
    drawn = fragment_pass(device, "uniform vec4 u_c; layout(location = 0) out vec4 c; void main() { c = u_c; }")
    drawn.state = PipelineState(depth_test=False, cull="none", srgb_write=True)
    for value in (0.5, 0.2, 0.0031, 0.9):
        colour = (value, value / 2, 1.0 - value, 1.0)
        target.clear(color=colour)
        cleared = target.read()[0, 0]
        drawn.draw(target, params={"u_c": colour})
        np.testing.assert_array_equal(target.read()[0, 0], cleared)
    target.clear(color=(0.0, 0.0, 0.0, 1.0))
    target.clear(color=(1.0, 1.0, 1.0, 1.0), viewport=(0, 0, 2, 2))  # the bottom-left quarter only
    image = target.read()[..., 0]
    assert image[2:, :2].min() == 255 and image[:2].max() == 0 and image[:, 2:].max() == 0
    target.release()


def test_a_target_can_test_against_another_targets_depth_and_keep_it_through_clears(device):
    """Drawn with depth_of, a far full-screen draw is hidden where the owner's
    depth is nearer; clearing the colour with depth None leaves that depth."""
    owner = RenderTarget(device, (4, 4), color=("rgba8",), depth="depth24")
    owner.clear(depth=0.25)
    layered = RenderTarget(device, (4, 4), color=("rgba16f",), depth=None, depth_of=owner)
    layered.clear(color=(0.0, 0.0, 0.0, 1.0), depth=None)
    np.testing.assert_allclose(owner.read_depth(), 0.25, atol=1e-6)
    for z, expected in ((0.9, 0.0), (-0.9, 1.0)):  # NDC z 0.9 is depth 0.95: behind; -0.9 is 0.05: in front
        draw = fragment_pass(device, "layout(location = 0) out vec4 c; void main() { c = vec4(1.0); "
                                     f"gl_FragDepth = {z * 0.5 + 0.5}; }}")
        draw.state = PipelineState(depth_test=True, depth_write=False, cull="none")
        layered.clear(color=(0.0, 0.0, 0.0, 1.0), depth=None)
        draw.draw(layered)
        np.testing.assert_allclose(layered.read()[..., 0], expected)
    with pytest.raises(ConfigError, match="cannot share the depth"):
        RenderTarget(device, (8, 8), color=("rgba8",), depth=None, depth_of=owner)
    with pytest.raises(ConfigError, match="declares none of its own"):
        RenderTarget(device, (4, 4), color=("rgba8",), depth="depth24", depth_of=owner)
    with pytest.raises(ConfigError, match="resize that target first"):
        layered.resize((8, 8))
    layered.release()
    owner.release()


def test_elements_come_back_in_drawing_order(device):
    """Element i drawn at texel (i % width, i // width) is row i of read_elements,
    across rows (the row order read() reverses)."""
    target = RenderTarget(device, (4, 3), color=("rgba32f",), depth=None)
    draw = fragment_pass(device, "layout(location = 0) out vec4 c; void main() { "
                                 "c = vec4(floor(gl_FragCoord.y) * 4.0 + floor(gl_FragCoord.x), 0.0, 0.0, 1.0); }")
    draw.draw(target)
    np.testing.assert_array_equal(target.read_elements(0, 10)[:, 0], np.arange(10))
    target.release()


def test_a_target_the_device_cannot_allocate_is_an_allocation_error_and_render_falls_back(device, monkeypatch,
                                                                                          tmp_path, capsys):
    """A multisampled target too large for the device's memory (a 12000x12000 one at 4x on llvmpipe:
    an incomplete framebuffer) is an AllocationError that frees what it made; ``render`` then draws the
    frame without multisampling, saying so, instead of a traceback."""
    import moderngl
    from demoengine.cli import main
    from demoengine.errors import AllocationError
    from demoengine.gpu import RenderTarget
    made = []
    original = RenderTarget._framebuffer_of

    def refuse_multisampled(self, colors, depth):
        made.extend(t for t in [*colors, depth] if t is not None)
        if self.samples:
            raise moderngl.Error("the framebuffer is not complete (INCOMPLETE_ATTACHMENT)")
        return original(self, colors, depth)
    monkeypatch.setattr(RenderTarget, "_framebuffer_of", refuse_multisampled)
    with pytest.raises(AllocationError, match="could not allocate a 64x32 target of rgba8, depth24 with 4 samples"):
        RenderTarget(device, (64, 32), color=("rgba8",), depth="depth24", samples=4)
    assert made and all(type(t._tex.mglo).__name__ == "InvalidObject" for t in made)  # freed
    assert main(["render", "check", "-o", str(tmp_path / "x.png"), "--size", "32x32", "--msaa", "4"]) == 0
    assert "drawing it without multisampling" in capsys.readouterr().err and (tmp_path / "x.png").exists()


@pytest.mark.parametrize("fmt,samples", [("rgba16f", 0), ("rgba16f", 4), ("srgba8", 0)])
def test_a_targets_colour_or_a_region_of_it_copies_into_another_as_stored(device, fmt, samples):
    """copy_into: the whole first attachment (resolved) or a region (x, y, w, h, y up) of it lands in a
    single-sample target of that size and format as it was stored; a copy of another size or format is
    a ConfigError."""
    source = RenderTarget(device, (32, 16), (fmt,), samples=samples)
    whole = RenderTarget(device, (32, 16), (fmt,), depth=None)
    part = RenderTarget(device, (8, 4), (fmt,), depth=None)
    try:
        source.clear((0.25, 0.5, 0.75, 1.0))
        source.clear((1.0, 0.0, 0.0, 1.0), depth=None, viewport=(20, 2, 8, 4))
        source.copy_into(whole)
        np.testing.assert_array_equal(whole.read(), source.read())
        source.copy_into(part, (20, 2, 8, 4))
        np.testing.assert_array_equal(part.read(), source.read()[16 - 6:16 - 2, 20:28])
        assert part.read()[..., 0].min() > part.read()[..., 2].max()  # the red region, nothing else
        with pytest.raises(ConfigError, match="cannot copy"):
            source.copy_into(part)
    finally:
        for target in (source, whole, part):
            target.release()
