"""The post-processing chain: HDR passes before the sRGB encoding, display
passes after it, ping-pong targets, the view's viewport on the last pass."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.effects import ColorMatrix, ColorMatrixOptions
from demoengine.errors import ConfigError
from demoengine.gpu import FullscreenPass, RenderTarget
from demoengine.render import View
from demoengine.render.post import PostPass
from demoengine.scene import Scene

from scenes import lens_camera


def srgb(linear):
    linear = np.asarray(linear, dtype=np.float64)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


class Scale(PostPass):
    """An HDR pass multiplying the frame by a weight."""

    def __init__(self, device, weight: float):
        self.weight = weight
        self._pass = FullscreenPass(device, "post/scale.frag.glsl")

    def apply(self, context, source, destination) -> None:
        self._pass.draw(destination, textures={"u_color": source}, params={"u_weight": self.weight})

    def release(self) -> None:
        self._pass.release()


def empty_view(post, **fields) -> View:
    scene = Scene()
    camera = scene.add(lens_camera())
    return View(scene, camera, background=(0.1, 0.1, 0.1), post=post, **fields)


def test_hdr_passes_run_before_the_encoding_and_display_passes_after(device, renderer):
    post = [ColorMatrix(device, ColorMatrixOptions(brightness=0.5)), Scale(device, 2.0), Scale(device, 1.5)]
    image = renderer.render_image(empty_view(post), (8, 8))
    expected = 0.5 * srgb(0.1 * 2.0 * 1.5)  # both HDR scales (ping-pong), the encode, then the grade
    assert np.abs(image[..., :3] / 255.0 - expected).max() <= 1 / 255
    for p in post:
        p.release()


def test_the_last_pass_writes_only_the_views_viewport(device, renderer):
    post = [Scale(device, 3.0), ColorMatrix(device, ColorMatrixOptions(saturation=0.0))]
    target = RenderTarget(device, (32, 32), color=("rgba8",), depth=None)
    try:
        target.clear(color=(1.0, 0.0, 0.0, 1.0))
        renderer.render(empty_view(post, viewport=(8, 4, 16, 20)), target)
        image = target.read()
    finally:
        target.release()
        for p in post:
            p.release()
    inside = np.zeros((32, 32), bool)
    inside[32 - 24:32 - 4, 8:24] = True  # rows count from the top; the viewport's y from the bottom
    assert np.abs(image[inside][:, :3] / 255.0 - srgb(0.3)).max() <= 1 / 255
    assert (image[~inside][:, :3] == [255, 0, 0]).all()


def test_a_pass_with_an_unknown_stage_is_refused(device, renderer):
    bad = Scale(device, 1.0)
    bad.stage = "linear"
    with pytest.raises(ConfigError, match="stage"):
        renderer.render_image(empty_view([bad]), (8, 8))
    bad.release()


class Recorder(PostPass):
    """An HDR pass that copies its source and remembers what it read and wrote."""

    def __init__(self, device, seen: list):
        self.seen = seen
        self._pass = FullscreenPass(device, "post/scale.frag.glsl")

    def apply(self, context, source, destination) -> None:
        self.seen.append((source, destination.color_textures[0]))
        self._pass.draw(destination, textures={"u_color": source}, params={"u_weight": 1.0})

    def release(self) -> None:
        self._pass.release()


def test_each_pass_reads_the_last_ones_target_and_writes_another(device, renderer):
    seen: list = []
    post = [Recorder(device, seen) for _ in range(3)]
    try:
        renderer.render_image(empty_view(post), (8, 8))
    finally:
        for p in post:
            p.release()
    assert seen[0][0] is renderer.hdr_target.color_textures[0]
    for (source, written), (next_source, next_written) in zip(seen, seen[1:]):
        assert next_source is written and next_written is not written  # ping-pong: never read what is drawn
    assert all(source is not written for source, written in seen)


def test_a_float_target_receives_linear_values_beyond_one(device, renderer):
    """Renderer.render into an rgba32f target writes the frame's linear (pre-exposed) values, 3.0 as
    3.0, not sRGB-encoded and clamped at 1 as for an 8-bit target; with a display-stage pass (a grade
    works on display values) the result is decoded back to linear."""
    from demoengine.effects import ColorMatrix
    from demoengine.gpu import RenderTarget
    from demoengine.render import View
    from demoengine.scene import Scene
    from scenes import facing_quad, lens_camera
    camera = lens_camera(focus=2.0)
    scene = Scene([facing_quad("bright", 2.0, (4.0, 4.0), color=(3.0, 0.25, 0.5, 1.0)), camera])
    target = RenderTarget(device, (16, 16), color=("rgba32f",), depth=None)
    grade = ColorMatrix(device)
    try:
        renderer.render(View(scene, camera, msaa=0), target)
        np.testing.assert_allclose(target.read()[8, 8, :3], (3.0, 0.25, 0.5), rtol=2e-3)
        renderer.render(View(scene, camera, msaa=0, post=[grade]), target)
        np.testing.assert_allclose(target.read()[8, 8, :3], (1.0, 0.25, 0.5), rtol=2e-2)  # graded in [0, 1]
        eight = renderer.render_image(View(scene, camera, msaa=0), (16, 16))[8, 8, :3].astype(int)
        assert eight[0] == 255 and abs(eight[1] - 137) <= 1  # sRGB of 0.25 is 137
    finally:
        target.release()
        grade.release()
