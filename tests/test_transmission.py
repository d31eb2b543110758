"""KHR_materials_transmission and KHR_materials_volume against a NumPy
evaluation of the glTF Sample Viewer's model (render/transmission.glsl): a
glass pane in front of a red and blue wall, lit by nothing (so what it
shows is the light through it), with the view ray refracted through its
thickness, absorbed by Beer-Lambert's law, a light behind it shining
through, blended draws laid over it, and a viewport of a larger target."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from demoengine import io
from demoengine.gpu import RenderTarget
from demoengine.render import AmbientOptions, View
from demoengine.render.environment import BRDF_LUT_SIZE, BRDF_SAMPLES, split_sum_table
from demoengine.scene import Light, Material, Mesh, Node, Scene, Texture, TextureRef
from scenes import LENS_FOV_Y, facing_quad, lens_camera, placed
from test_second_of_a_kind import quad_primitive

SIZE = (64, 64)
WALL_DISTANCE, EDGE_X = 6.0, 1.2  # the wall is red left of x = EDGE_X, blue right of it
RED, BLUE = (0.8, 0.2, 0.1), (0.1, 0.3, 0.9)
DARK = AmbientOptions(sky_color=(0.0, 0.0, 0.0), ground_color=(0.0, 0.0, 0.0))


def glass_scene(params: dict | None, *, scale: float = 1.0, extra=()) -> tuple[Scene, Node]:
    """The wall, and a 2 m pane of pbr ``params`` at 2 m (scaled by ``scale``), facing the lens camera."""
    camera = lens_camera(focus=2.0, far=50.0)
    nodes = [camera, *extra,
             facing_quad("red", WALL_DISTANCE, (8.0, 12.0), centre=(EDGE_X - 4.0, 0.0), color=(*RED, 1.0)),
             facing_quad("blue", WALL_DISTANCE, (8.0, 12.0), centre=(EDGE_X + 4.0, 0.0), color=(*BLUE, 1.0))]
    if params is not None:
        pane = Node("pane", mesh=Mesh([quad_primitive(Material("pbr", params, name="glass"))]),
                    translation=(0.0, 0.0, -2.0), scale=(scale,) * 3)
        nodes.append(pane)
    return Scene(nodes), camera


def frame(renderer, scene, camera, size=SIZE, **view):
    """Linear radiance, RGB, top row first, and the frame's stats."""
    target = RenderTarget(renderer.device, size, color=("rgba32f",), depth="depth24")
    try:
        stats = renderer.render(View(scene, camera, msaa=0, ambient=DARK, **view), target)
        return target.read()[..., :3].astype(np.float64), stats
    finally:
        target.release()


def single_scatter(n_dot_v: np.ndarray, roughness: float) -> np.ndarray:
    """f0 A + f90 B of a dielectric (f0 0.04, f90 1) from the split-sum table, bilinear as the shader reads it."""
    table = split_sum_table(BRDF_LUT_SIZE, BRDF_SAMPLES)
    x, y = np.asarray(n_dot_v) * (BRDF_LUT_SIZE - 1), roughness * (BRDF_LUT_SIZE - 1)
    x0, y0 = np.minimum(np.floor(x).astype(int), BRDF_LUT_SIZE - 2), min(int(y), BRDF_LUT_SIZE - 2)
    fx, fy = x - x0, y - y0
    rows = table[y0] * (1 - fy) + table[y0 + 1] * fy
    terms = rows[x0] * (1 - fx)[..., None] + rows[x0 + 1] * fx[..., None]
    return 0.04 * terms[..., 0] + terms[..., 1]


def pixel_rays(size=SIZE) -> np.ndarray:
    """The unit directions from the lens camera through every pixel's centre: (rows, top first, columns, 3)."""
    tangent = math.tan(LENS_FOV_Y / 2.0)
    columns, rows = np.meshgrid(np.arange(size[0]) + 0.5, np.arange(size[1]) + 0.5)
    rays = np.stack([(columns / size[0] * 2.0 - 1.0) * tangent * size[0] / size[1],
                     (1.0 - rows / size[1] * 2.0) * tangent, -np.ones(rows.shape)], axis=-1)
    return rays / np.linalg.norm(rays, axis=-1, keepdims=True)


def middle_row_rays(size=SIZE) -> np.ndarray:
    """The unit view directions through the pixel centres of the row just below the middle."""
    return pixel_rays(size)[size[1] // 2]


def test_a_thin_pane_passes_what_lies_behind_it_tinted_by_its_colour_less_its_reflection(renderer):
    """A thin pane (thickness 0) of transmission 0.6, unlit: each pixel is the wall behind it times
    0.6 x base colour x (1 - f0 A - f90 B), in the frame's exposure (0.5: the copy of the frame is
    pre-exposed, and divided back); without transmission the pane is black, and the frame has one
    colour pass more only where something transmits."""
    base = (0.9, 0.6, 0.3)
    wall, plain = frame(renderer, *glass_scene(None), exposure=0.5)
    params = {"base_color": (*base, 1.0), "metallic": 0.0, "roughness": 0.0, "transmission": 0.6}
    glass, stats = frame(renderer, *glass_scene(params), exposure=0.5)
    opaque, _ = frame(renderer, *glass_scene({**params, "transmission": 0.0}), exposure=0.5)
    assert stats.passes == plain.passes + 1
    rays = middle_row_rays()
    expected = wall[SIZE[1] // 2] * 0.6 * np.asarray(base) * (1.0 - single_scatter(-rays[:, 2], 0.045))[:, None]
    row = glass[SIZE[1] // 2]
    inside = np.abs(np.arange(SIZE[0]) - 49.6) > 2  # off the wall's edge (the mip blurs it a little)
    np.testing.assert_allclose(row[inside], expected[inside], rtol=1.5e-2, atol=1e-4)
    assert opaque.max() < 1e-4


def test_a_volume_refracts_by_thickness_ior_and_scale_and_absorbs_by_beer_lambert(renderer):
    """A pane of thickness 3.2 on a node scaled 1.25 (4 m of glass, ior 1.5): each pixel shows the wall
    where the view ray refracted into the pane leaves it projects (NumPy: Snell's law, the exit point
    projected), so the wall's edge moves outwards by several pixels; inside each colour the light is
    the wall's times (1 - f0 A - f90 B) x attenuation_color ^ (4 m / attenuation_distance)."""
    wall, _ = frame(renderer, *glass_scene(None))
    colour, distance = np.array([0.5, 0.8, 1.0]), 8.0
    glass, _ = frame(renderer, *glass_scene({"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.0,
                                             "transmission": 1.0, "thickness": 3.2, "attenuation_distance": distance,
                                             "attenuation_color": tuple(colour)}, scale=1.25))
    exit_column, edge_column = exit_columns(1.5, 4.0), wall_edge_column()
    seen_red = exit_column < edge_column
    row = glass[SIZE[1] // 2]
    drawn_red = row[:, 0] > row[:, 2]
    assert int(seen_red.sum()) - int((wall[SIZE[1] // 2][:, 0] > wall[SIZE[1] // 2][:, 2]).sum()) >= 4  # it moves
    assert abs(int(drawn_red.sum()) - int(seen_red.sum())) <= 1, (drawn_red.sum(), seen_red.sum())
    kept = (1.0 - single_scatter(-middle_row_rays()[:, 2], 0.045))[:, None] * colour ** (4.0 / distance)
    far_from_edge = np.abs(exit_column - edge_column) > 3
    expected = np.where(seen_red[:, None], RED, BLUE) * kept
    np.testing.assert_allclose(row[far_from_edge], expected[far_from_edge], rtol=1.5e-2, atol=1e-4)


def exit_columns(ior: float, length: float) -> np.ndarray:
    """Where the view ray of each pixel of the middle row, refracted into the pane at 2 m by ``ior``
    (Snell's law), leaves it ``length`` further on, projected back: a fractional column."""
    rays = middle_row_rays()
    at_pane = rays * (2.0 / -rays[:, 2])[:, None]
    sine = np.hypot(rays[:, 0], rays[:, 1]) / ior
    lateral = rays[:, :2] / np.maximum(np.hypot(rays[:, 0], rays[:, 1]), 1e-12)[:, None] * sine[:, None]
    exit_point = at_pane + np.c_[lateral, -np.sqrt(1.0 - sine ** 2)] * length
    projection = lens_camera().camera.projection_matrix(SIZE[0] / SIZE[1])
    return (projection[0, 0] * exit_point[:, 0] / -exit_point[:, 2] + 1.0) * 0.5 * SIZE[0] - 0.5


def wall_edge_column() -> float:
    """The fractional column where the wall turns from red to blue."""
    projection = lens_camera().camera.projection_matrix(SIZE[0] / SIZE[1])
    return (projection[0, 0] * EDGE_X / WALL_DISTANCE + 1.0) * 0.5 * SIZE[0] - 0.5


def test_dispersion_refracts_each_colour_by_its_own_index(renderer):
    """KHR_materials_dispersion 20 on the 4 m pane of ior 1.5: red is refracted by 1.25, blue by 1.75
    (the spread (ior - 1) x 20 / 20 about 1.5), so in each channel the wall's edge lies where NumPy
    puts it for that channel's ior, and the two channels' edges lie apart."""
    glass, _ = frame(renderer, *glass_scene({"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.0,
                                             "transmission": 1.0, "thickness": 4.0, "dispersion": 20.0}))
    row, edge = glass[SIZE[1] // 2], wall_edge_column()
    red_side = {0: row[:, 0] > 0.4, 2: row[:, 2] < 0.4}  # the wall's red reads high in R and low in B
    seen = {channel: exit_columns(ior, 4.0) < edge for channel, ior in ((0, 1.25), (2, 1.75))}
    for channel in (0, 2):
        assert abs(int(red_side[channel].sum()) - int(seen[channel].sum())) <= 1, channel
    assert int(seen[2].sum()) - int(seen[0].sum()) >= 4  # the colours part


def test_a_light_behind_a_pane_shines_through_it_in_its_mirrored_lobe(renderer):
    """A directional light of 3 lux behind a rough pane (roughness 0.5, ior 1.5), shining at the
    camera, and no wall: the pane's centre is 3 x base x (1 - F) D V of the GGX lobe mirrored
    through it (n.h = n.v = n.l' = 1: F = 0.04, D = 1 / (pi alpha^2), V = 1/4, alpha = 0.25)."""
    base = np.array([0.9, 0.6, 0.3])
    sun = placed("sun", (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0))
    camera = lens_camera(focus=2.0, far=50.0)
    pane = Node("pane", mesh=Mesh([quad_primitive(Material("pbr", {
        "base_color": (*base, 1.0), "metallic": 0.0, "roughness": 0.5, "transmission": 1.0}))]),
        translation=(0.0, 0.0, -2.0))
    image, _ = frame(renderer, Scene([camera, sun, pane]), camera)
    centre = image[SIZE[1] // 2 - 1:SIZE[1] // 2 + 1, SIZE[0] // 2 - 1:SIZE[0] // 2 + 1].mean(axis=(0, 1))
    alpha = 0.25
    np.testing.assert_allclose(centre, 3.0 * base * 0.96 * 0.25 / (math.pi * alpha ** 2), rtol=2e-2)


def test_blended_draws_are_laid_over_transmitting_ones_and_not_seen_through_them(renderer):
    """A half-transparent grey square in front of the pane: where it is, the frame is half the square's
    grey over the pane's own light (drawn after the pane, over it, and not refracted by it); elsewhere
    the pane is as without the square."""
    params = {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.0, "transmission": 1.0}
    bare, _ = frame(renderer, *glass_scene(params))
    square = facing_quad("square", 1.5, (0.4, 0.4), color=(0.5, 0.5, 0.5, 0.5))
    square.mesh.primitives[0].material.alpha_mode = "blend"
    covered, _ = frame(renderer, *glass_scene(params, extra=[square]))
    middle = (slice(SIZE[1] // 2 - 2, SIZE[1] // 2 + 2), slice(SIZE[0] // 2 - 2, SIZE[0] // 2 + 2))
    np.testing.assert_allclose(covered[middle], 0.5 * 0.5 + 0.5 * bare[middle], rtol=1e-2)
    np.testing.assert_allclose(covered[:8], bare[:8], atol=1e-5)


def test_a_pane_in_a_viewport_of_a_larger_target_refracts_as_drawn_alone(renderer):
    """Drawn straight into an sRGB target's viewport (48 x 48 at 24, 8 of a 96 x 64 target), a refracting
    pane shows the same pixels as drawn alone into a 48 x 48 target: the copy of the frame is the
    view's viewport alone, read where the exit point projects in it (the mistake: copying the whole
target, whose coordinates the projection does not give)."""
    params = {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.2, "transmission": 1.0,
              "thickness": 3.0}

    def drawn(size, viewport=None):
        target = RenderTarget(renderer.device, size, color=("srgba8",), depth="depth24")
        try:
            target.clear((0.0, 1.0, 0.0, 1.0))
            renderer.render(View(*glass_scene(params), msaa=0, ambient=DARK, viewport=viewport), target)
            return target.read()[..., :3].astype(np.int32)
        finally:
            target.release()
    alone = drawn((48, 48))
    inset = drawn((96, 64), viewport=(24, 8, 48, 48))
    assert np.abs(inset[64 - 8 - 48:64 - 8, 24:72] - alone).max() <= 1
    assert (inset[:, :20] == (0, 255, 0)).all()  # outside the viewport: untouched


def test_transmission_and_volume_round_trip_as_their_extensions(tmp_path):
    """transmission, thickness, attenuation and their two maps are written as KHR_materials_transmission
    and KHR_materials_volume (an infinite attenuation distance, glTF's default, left out), read back as
    they were, and the Khronos validator accepts the file."""
    from khronos import khronos_reports
    maps = {name: TextureRef(Texture(np.full((2, 2, 4), value, np.uint8), colorspace="linear"))
            for name, value in (("transmission_map", 128), ("thickness_map", 200))}
    material = Material("pbr", {"metallic": 0.0, "transmission": 0.9, "thickness": 0.25,
                                "attenuation_color": (0.9, 0.5, 0.2)}, maps)
    path = tmp_path / "glass.gltf"
    from demoengine.demos.content import mesh_node
    from demoengine.geometry import primitives
    io.save(Scene([mesh_node("glass", primitives.box(), material)]), path, embed=True)
    written = json.loads(path.read_text())["materials"][0]["extensions"]
    assert written["KHR_materials_transmission"]["transmissionFactor"] == pytest.approx(0.9)
    assert "transmissionTexture" in written["KHR_materials_transmission"]
    volume = written["KHR_materials_volume"]
    assert volume["thicknessFactor"] == pytest.approx(0.25) and "thicknessTexture" in volume
    assert volume["attenuationColor"] == pytest.approx([0.9, 0.5, 0.2]) and "attenuationDistance" not in volume
    loaded = io.load(path).nodes[0].mesh.primitives[0].material
    assert loaded.params["transmission"] == pytest.approx(0.9) and loaded.params["thickness"] == pytest.approx(0.25)
    assert math.isinf(loaded.params.get("attenuation_distance", math.inf))
    assert set(loaded.textures) == {"transmission_map", "thickness_map"}
    report, = khronos_reports([path])
    assert report["errors"] == 0 and report["warnings"] == 0, report
