"""Depth of field against the thin lens: the circle of confusion from the
depth buffer (read back from the GPU pass), the sheared lens frusta, and the
invariants every technique must keep."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.effects import TECHNIQUES, DepthOfField, DepthOfFieldOptions, coc_scale_bias, thin_lens_coc
from demoengine.effects.dof import focus_zone, lens_offsets, sheared_projection
from demoengine.errors import ConfigError
from demoengine.geometry import transforms
from demoengine.gpu import RenderTarget, Texture2D
from demoengine.output import write_image
from demoengine.render import Renderer, View
from demoengine.render.post import PostContext
from demoengine.scene import Camera, Light, Scene, ShadowSettings, Texture

from scenes import facing_quad, lens_camera, placed, visible_half_height

SIZE = (128, 128)
#: Every technique with its default options, and the multisample technique's other pattern.
CONFIGURATIONS = [{"technique": t} for t in TECHNIQUES] + [{"technique": "multisample", "pattern": "rotated_grid",
                                                             "samples": 5}]


def hdr_context(renderer, view, size) -> PostContext:
    """The view's frame prepared and drawn into the renderer's HDR target, as a post pass sees it."""
    frame = renderer.prepare(view, size)
    hdr = renderer.hdr_target_like(size, 0)
    renderer.draw_scene(frame, hdr)
    return renderer.post_context(frame, hdr)


def window_depth(camera: Camera, z, aspect: float = 1.0) -> np.ndarray:
    """The depth-buffer value in [0, 1] of points z metres in front of the camera."""
    clip = camera.projection_matrix(aspect).astype(np.float64) @ np.stack(
        [np.zeros_like(z), np.zeros_like(z), -z, np.ones_like(z)])
    return 0.5 * clip[2] / clip[3] + 0.5


def render(renderer, scene, camera, configuration: dict | None = None, size=SIZE, **options) -> np.ndarray:
    """The frame as float sRGB values in [0, 1], without depth of field or
    with ``configuration`` (DepthOfFieldOptions fields) updated by ``options``."""
    post = [] if configuration is None else [DepthOfField(renderer.device,
                                                          DepthOfFieldOptions(**{**configuration, **options}))]
    try:
        return renderer.render_image(View(scene, camera, msaa=0, post=post), size).astype(np.float64) / 255.0
    finally:
        for p in post:
            p.release()


# -- the circle of confusion ---------------------------------------------------------
@pytest.mark.parametrize("far", [20.0, None])
@pytest.mark.parametrize("focus", [0.3, 2.0, 15.0])
def test_scale_and_bias_give_the_thin_lens_coc_at_every_depth(focus, far):
    camera = Camera(fov_y=math.radians(35), near=0.1, far=far, f_number=2.0, focus_distance=focus)
    z = np.geomspace(0.1, 19.9, 50)
    scale, bias = coc_scale_bias(camera, camera.near, camera.far)
    from_depth = np.abs(window_depth(camera, z) * scale + bias)
    # the projection matrix is float32, as GL gets it: agreement to float
    # precision, relative to the largest CoC (near the focus the CoC cancels)
    expected = thin_lens_coc(camera, z)
    np.testing.assert_allclose(from_depth, expected, rtol=0, atol=2e-5 * expected.max())
    assert thin_lens_coc(camera, focus) == 0.0


def test_the_gpu_pass_computes_the_thin_lens_coc_from_the_depth_buffer(device, renderer):
    distances = [0.12, 0.3, 0.5, 0.9, 2.5, 7.0]
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    size = (192, 32)
    aspect = size[0] / size[1]
    # one strip per distance, each filling a sixth of the width
    for i, z in enumerate(distances):
        half = visible_half_height(z)
        width = 2 * half * aspect / len(distances)
        scene.add(facing_quad(f"strip{i}", z, (width, 2.2 * half), centre=(-half * aspect + width * (i + 0.5), 0.0)))
    view = View(scene, camera, msaa=0)
    context = hdr_context(renderer, view, size)
    dof = DepthOfField(device, DepthOfFieldOptions(show_coc=True, max_coc=0.25))
    readback = RenderTarget(device, size, color=("rgba32f",), depth=None)
    try:
        cam = camera.camera
        dof.apply(context, context.hdr.color_textures[0], readback)
        shown = readback.read()[16]
    finally:
        dof.release()
        readback.release()
    columns = [int((i + 0.5) * size[0] / len(distances)) for i in range(len(distances))]
    expected = thin_lens_coc(cam, np.array(distances)) / cam.sensor_height
    np.testing.assert_allclose(shown[columns, 0], expected, rtol=2e-5, atol=1e-6)
    np.testing.assert_allclose(shown[columns, 1], expected * np.sign(np.array(distances) - cam.focus_distance),
                               rtol=2e-5, atol=1e-6)
    np.testing.assert_allclose(shown[columns, 2], window_depth(cam, np.array(distances), aspect), atol=2e-7)


def test_focus_zone_ends_where_the_coc_reaches_the_threshold():
    camera = Camera(fov_y=math.radians(40), f_number=1.4, focus_distance=0.5)
    front, back = focus_zone(camera, 0.01)
    assert front < 0.5 < back
    np.testing.assert_allclose(thin_lens_coc(camera, [front, back]) / camera.sensor_height, 0.01, rtol=1e-12)
    # beyond the CoC of infinity the zone has no far end
    assert focus_zone(camera, 1.0)[1] == math.inf


def test_a_lens_cannot_focus_nearer_than_its_focal_length():
    camera = Camera(fov_y=math.radians(40), focus_distance=0.02)
    with pytest.raises(ConfigError, match="focal length"):
        coc_scale_bias(camera, 0.01, 1.0)


# -- the accumulation buffer's lens ----------------------------------------------------
def test_sheared_frusta_keep_the_focus_plane_and_shift_the_rest_by_the_coc():
    camera = Camera(fov_y=math.radians(40), near=0.05, far=20, f_number=1.4, focus_distance=0.5)
    offsets = lens_offsets(camera, 32)
    radius = 0.5 * camera.aperture * 0.5 / (0.5 - camera.focal_length)
    assert np.linalg.norm(offsets, axis=1).max() <= radius
    assert np.linalg.norm(offsets.mean(axis=0)) < 0.05 * radius  # centred on the axis

    def image_y(point, offset):
        view = transforms.translation((-offset[0], -offset[1], 0.0))
        clip = sheared_projection(camera, 1.0, offset).astype(np.float64) @ view @ np.append(point, 1.0)
        return clip[:2] / clip[3] * 0.5  # in image heights from the centre

    rng = np.random.default_rng(3)
    for point in rng.uniform([-0.1, -0.1, 0], [0.1, 0.1, 0], (5, 3)) + [0, 0, -0.5]:
        for offset in offsets[:4]:
            np.testing.assert_allclose(image_y(point, offset), image_y(point, (0, 0)), atol=1e-6)
    # a point off the focus plane sweeps a disc as wide as the thin-lens CoC
    z = 2.0
    edge = np.array([radius, 0.0])
    sweep = image_y(np.array([0, 0, -z]), edge)[0] - image_y(np.array([0, 0, -z]), -edge)[0]
    np.testing.assert_allclose(abs(sweep), thin_lens_coc(camera, z) / camera.sensor_height, rtol=1e-6)


def test_the_ground_truth_blurs_a_small_light_into_a_disc_of_the_thin_lens_coc(renderer):
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    z = 2.0
    light_size = 2 * visible_half_height(z) * 2 / SIZE[1]  # two pixels across
    scene.add(facing_quad("light", z, (light_size, light_size), color=(1.0, 1.0, 1.0, 1.0)))
    image = render(renderer, scene, camera, {"technique": "ground_truth"}, lens_samples=256)[..., 0]
    lit_columns = np.flatnonzero(image.max(axis=0) > 0.02)
    measured = lit_columns.max() - lit_columns.min() + 1 - 2  # less the light's own width
    expected = thin_lens_coc(camera.camera, z) / camera.camera.sensor_height * SIZE[1]
    assert abs(measured - expected) <= 2.0, (measured, expected)


# -- invariants, every technique ---------------------------------------------------------
def test_a_constant_colour_image_is_unchanged_by_every_technique(renderer):
    color = (0.35, 0.5, 0.2, 1.0)
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    for i, (z, x) in enumerate([(0.15, -0.03), (0.5, 0.05), (1.5, -0.2), (6.0, 0.0)]):
        scene.add(facing_quad(f"q{i}", z, (z * 0.4, z * 0.4), centre=(x * z, 0.0), color=color))
    plain = View(scene, camera, msaa=0, background=color[:3])
    expected = renderer.render_image(plain, SIZE).astype(np.float64) / 255.0
    assert np.ptp(expected[..., :3].reshape(-1, 3), axis=0).max() == 0.0
    for technique in CONFIGURATIONS:
        post = [DepthOfField(renderer.device, DepthOfFieldOptions(**technique))]
        got = renderer.render_image(View(scene, camera, msaa=0, background=color[:3], post=post), SIZE) / 255.0
        post[0].release()
        assert np.abs(got - expected).max() <= 1 / 255 + 1e-9, technique


def noise_texture(seed: int = 7, size: int = 64) -> Texture:
    rng = np.random.default_rng(seed)
    return Texture(rng.integers(0, 256, (size, size, 4), dtype=np.uint8) | np.uint8(0), colorspace="srgb",
                   name="noise")


def test_pixels_on_the_focus_plane_are_unchanged_by_every_technique(renderer, artifacts):
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    texture = noise_texture()
    half = visible_half_height(0.5)
    scene.add(facing_quad("in focus", 0.5, (half, half), texture=texture))
    scene.add(facing_quad("behind", 3.0, (6.0, 6.0), texture=texture))
    sharp = render(renderer, scene, camera)
    inner = (slice(40, 88), slice(40, 88))  # the focus quad spans 32..96; keep clear of its edge
    for technique in CONFIGURATIONS:
        got = render(renderer, scene, camera, technique)
        difference = np.abs(got - sharp)[inner].max()
        if difference > 1 / 255 + 1e-9:
            write_image(artifacts / f"{'-'.join(map(str, technique.values()))}.png", (got * 255).astype(np.uint8))
        assert difference <= 1 / 255 + 1e-9, (technique, difference)


def test_blur_grows_with_distance_from_the_focus_plane(renderer, artifacts):
    """Four strips of noise that look alike from the camera, at the focus
    plane and ever farther behind it; the blur's loss of contrast (standard
    deviation) must grow strictly from strip to strip."""
    distances = [0.5, 0.7, 1.2, 3.0]
    size = (192, 64)
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    texture = noise_texture(11, 32)
    for i, z in enumerate(distances):
        half = visible_half_height(z)
        width = 2 * half * 3 / len(distances)  # the image is three times as wide as high
        scene.add(facing_quad(f"strip{i}", z, (width, 2.2 * half), centre=(-3 * half + width * (i + 0.5), 0.0),
                              texture=texture))
    strips = [(slice(12, 52), slice(48 * i + 10, 48 * i + 38)) for i in range(len(distances))]
    sharp = render(renderer, scene, camera, size=size)
    for technique in CONFIGURATIONS:
        got = render(renderer, scene, camera, technique, size=size, max_coc=0.2)
        contrast = [got[s][..., :3].std() / sharp[s][..., :3].std() for s in strips]
        if not np.all(np.diff(contrast) < 0):
            write_image(artifacts / f"{'-'.join(map(str, technique.values()))}.png", (got * 255).astype(np.uint8))
        assert contrast[0] > 0.97, (technique, contrast)
        assert np.all(np.diff(contrast) < -0.02), (technique, contrast)


def halo(image: np.ndarray, ring: np.ndarray, background) -> float:
    """Mean distance from the background colour over a ring of background pixels."""
    return float(np.abs(image[ring][:, :3] - background).mean())


def test_layered_dof_has_less_halo_than_simple_around_a_sharp_object(renderer, artifacts):
    """A sharp white square at the focus plane before a uniform grey wall far
    behind. Light from the square must not spread onto the wall (the ground
    truth shows none): the halo is the mean distance from the wall's colour
    over a ring 2 to 8 pixels outside the square, and layered must have less
    than a quarter of simple's."""
    grey = 0.2
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    half = visible_half_height(0.5)
    scene.add(facing_quad("sharp", 0.5, (half * 0.75, half * 0.75)))
    scene.add(facing_quad("wall", 4.0, (8.0, 8.0), color=(grey, grey, grey, 1.0)))
    sharp = render(renderer, scene, camera)
    wall = sharp[2, 2, :3]
    rows, columns = np.mgrid[:SIZE[1], :SIZE[0]]
    square = sharp[..., 0] > 0.9
    distance = np.maximum(np.abs(rows - 63.5), np.abs(columns - 63.5)) - (np.ptp(np.flatnonzero(square[64])) + 1) / 2
    ring = (distance >= 2) & (distance <= 8)
    halos = {}
    for technique in ("simple", "layered", "ground_truth"):
        got = render(renderer, scene, camera, {"technique": technique})
        halos[technique] = halo(got, ring, wall)
        write_image(artifacts / f"{technique}.png", (got * 255).astype(np.uint8))
    assert halos["simple"] > 0.01, halos  # the artifact exists: about 4/255 on average
    assert halos["layered"] < halos["simple"] / 4, halos
    assert halos["ground_truth"] < halos["simple"] / 4, halos


# -- configuration ---------------------------------------------------------------------
def test_options_reject_unknown_techniques_and_patterns():
    with pytest.raises(ConfigError, match="technique"):
        DepthOfFieldOptions(technique="bokeh")
    with pytest.raises(ConfigError, match="pattern"):
        DepthOfFieldOptions(pattern="spiral")
    with pytest.raises(ConfigError, match="max_coc"):
        DepthOfFieldOptions(max_coc=2.0)


def test_techniques_that_redraw_the_scene_must_come_first(device, renderer):
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    scene.add(facing_quad("q", 1.0, (1.0, 1.0)))
    post = [DepthOfField(device, DepthOfFieldOptions(technique="simple")),
            DepthOfField(device, DepthOfFieldOptions(technique="layered"))]
    with pytest.raises(ConfigError, match="first HDR post pass"):
        renderer.render_image(View(scene, camera, post=post), (32, 32))
    for p in post:
        p.release()


def test_an_orthographic_camera_is_refused(device, renderer):
    scene = Scene()
    camera = scene.add(facing_quad("cam", 0.0, (1.0, 1.0)))
    camera.camera = Camera("orthographic")
    dof = DepthOfField(device)
    with pytest.raises(ConfigError, match="perspective"):
        renderer.render_image(View(scene, camera, post=[dof]), (16, 16))
    dof.release()


def test_the_colour_source_needs_no_mipmaps_of_its_own(device, renderer):
    """The simple technique builds the source's mip chain itself."""
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    scene.add(facing_quad("q", 2.0, (4.0, 4.0), texture=noise_texture()))
    view = View(scene, camera, msaa=0)
    context = hdr_context(renderer, view, SIZE)
    source = Texture2D(device, SIZE, "rgba16f")
    source.write(context.hdr.read())
    out = RenderTarget(device, SIZE, color=("rgba16f",), depth=None)
    dof = DepthOfField(device)
    try:
        dof.apply(context, source, out)
        assert source.levels == 8
        assert np.isfinite(out.read()).all() and out.read()[..., :3].max() > 0.1
    finally:
        for resource in (dof, out, source):
            resource.release()


def test_timing_counts_a_redrawn_scene_towards_the_post_pass(device):
    timed = Renderer(device, timing=True)
    scene, camera = Scene(), lens_camera()
    scene.add(camera)
    scene.add(facing_quad("q", 1.0, (1.0, 1.0)))
    dof = DepthOfField(device, DepthOfFieldOptions(technique="layered"))
    target = RenderTarget(device, (32, 32), depth=None)
    try:
        stats = timed.render(View(scene, camera, post=[dof]), target)
        assert stats.gpu_ms["post"] is not None and stats.gpu_ms["post"] > 0
    finally:
        for resource in (dof, target, timed):
            resource.release()


def test_layers_stay_inside_the_cameras_range(device, renderer):
    """A focus zone reaching past the far plane leaves no layer beyond it:
    a wall behind the far plane stays invisible, as without depth of field."""
    scene, camera = Scene(), lens_camera(far=0.8, f_number=16.0)
    scene.add(camera)
    scene.add(facing_quad("q", 0.5, (0.2, 0.2), texture=noise_texture()))
    scene.add(facing_quad("beyond far", 1.2, (4.0, 4.0), color=(1.0, 1.0, 1.0, 1.0)))
    sharp = render(renderer, scene, camera)
    assert sharp[2, 2, :3].max() == 0.0  # the wall is clipped away
    got = render(renderer, scene, camera, {"technique": "layered"}, layer_coc=0.05)
    assert np.abs(got - sharp)[48:80, 48:80].max() <= 1 / 255 + 1e-9
    assert got[:8, :8, :3].max() == 0.0


def shadowed_lens_scene():
    """Quads before and behind the focus, a floor, and a sun casting shadows."""
    scene, camera = Scene(), lens_camera(focus=0.5)
    scene.add(camera)
    scene.add(facing_quad("near", 0.3, (0.1, 0.1), centre=(-0.05, 0.0), texture=noise_texture()))
    scene.add(facing_quad("far", 2.0, (1.5, 1.5), texture=noise_texture(3)))
    sun = placed("sun", (1.0, 3.0, 2.0), (0.0, 0.0, -1.0),
                 light=Light("directional", intensity=3.0, cast_shadows=True, shadow=ShadowSettings(map_size=256)))
    scene.add(sun)
    return scene, camera


@pytest.mark.parametrize("technique,redraws", [("ground_truth", 64), ("layered", 3)])
def test_scene_redraws_reuse_the_frames_one_shadow_map(device, renderer, technique, redraws):
    scene, camera = shadowed_lens_scene()
    dof = DepthOfField(device, DepthOfFieldOptions(technique=technique, lens_samples=64))
    target = RenderTarget(device, (48, 32), depth=None)
    try:
        stats = renderer.render(View(scene, camera, msaa=0, post=[dof]), target)
    finally:
        dof.release()
        target.release()
    assert stats.shadow_maps == 1 and stats.redraws == redraws
    assert stats.passes == 1 + 1 + redraws  # the shadow map, the main pass, the redraws
