"""Time Machine's aging wood (surfaces/aging.py, shaders/surfaces/aging_wood.glsl),
drawn by the renderer into a float target, one texel a pixel, lit by one
light straight down (N.L = N.H = 1, no ambient): every pixel equals the
layer NumPy selects for it, lit once, (Kd / pi + Ks (b + 8) / (8 pi)) E. A
texel turns to the crack layer exactly when the age passes its reveal
time; the wood fades at its velocity map's rate; revealed cracks bend the
normal."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.colorspace import srgb_decode
from demoengine.demos.content import looking_at, mesh_node
from demoengine.geometry import primitives
from demoengine.lookup import rust_table_params, surround_map
from demoengine.render import AmbientOptions, View
from demoengine.scene import Camera, Light, Material, Scene, Texture, TextureRef, TextureSampler
from scenes import float_frame, top_down_camera

SIZE = 32
LIGHT = 2.0  # lux, straight down
SPAN = np.float32(60.0)
#: The GPU's decode of the sRGB grain map differs from the formula (llvmpipe's: 0.23% of a bright
#: texel, 1e-4 of radiance on a dark one); a layer chosen wrongly differs by a quarter or more.
RTOL, ATOL = 3e-3, 4e-4
PARAMS = {"color": (0.6, 0.4, 0.25), "faded_color": (0.5, 0.48, 0.45), "fade_rate": 0.04,
          "specular": (0.05, 0.04, 0.03), "shininess": 16.0, "crack_darkening": 0.6, "crack_bump": 0.0}


def maps(seed: int = 3):
    rng = np.random.default_rng(seed)
    grain = (rng.random((SIZE, SIZE, 3)) * 120 + 100).astype(np.uint8)
    fade = rng.random((SIZE, SIZE)).astype(np.float32)
    reveal = rng.random((SIZE, SIZE)).astype(np.float32)  # crack reveal time over 60 years
    depth = (0.4 + 0.6 * rng.random((SIZE, SIZE))).astype(np.float32)
    return grain, fade, reveal, depth


def lit_panel(device, material, *, tilt: float = 0.0, illuminance: float = LIGHT, ambient=None,
              camera=None, specular=None) -> np.ndarray:
    """A 2 m panel drawn one texel a pixel by a top-down camera (or ``camera``) into a float target, lit by
    one sun leaning ``tilt`` from straight down (towards +x) and by ``ambient`` (none unless given); the
    material reads its highlights from ``specular`` (a lookup.specular_table) where one is given."""
    if specular is not None:
        clamped = TextureSampler(mipmaps=False, wrap_s="clamp", wrap_t="clamp")
        material = Material(material.surface, dict(material.params), {
            **material.textures, "specular_table": TextureRef(Texture(specular.stored, colorspace="linear"), clamped)})
    panel = mesh_node("panel", primitives.plane((2.0, 2.0)), material)
    sun = looking_at("sun", (10 * np.sin(tilt), 10 * np.cos(tilt), 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                     light=Light("directional", intensity=illuminance))
    camera = camera or top_down_camera(1.0)
    sky = ambient or AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return float_frame(device, View(Scene([panel, sun, camera]), camera, msaa=0, ambient=sky), (SIZE, SIZE))


def draw(device, age: float, *, tilt: float = 0.0, specular=None, **params) -> np.ndarray:
    grain, fade, reveal, depth = maps()
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    crack = np.stack([reveal, depth, np.zeros_like(reveal), np.ones_like(reveal)], -1)
    material = Material("aging_wood", {**PARAMS, **params, "age": age}, {
        "grain_map": TextureRef(Texture(grain), nearest),
        "fade_map": TextureRef(Texture(np.repeat(fade[..., None], 4, -1), colorspace="linear"), nearest),
        "crack_map": TextureRef(Texture(crack, colorspace="linear"), nearest)})
    return lit_panel(device, material, tilt=tilt, specular=specular)


def expected(age: float, **params) -> tuple[np.ndarray, np.ndarray]:
    """NumPy's layer for every texel at ``age``, lit once; and which texels are cracked."""
    p = {**PARAMS, **params}
    grain, fade, reveal, depth = maps()
    grain = srgb_decode(grain / 255.0)
    luma = grain @ np.array([0.2126, 0.7152, 0.0722])
    fresh_kd = np.asarray(p["color"]) * grain
    faded_kd = np.asarray(p["faded_color"]) * (0.7 * luma[..., None] + 0.3 * grain)
    amount = np.clip(age * p["fade_rate"] * fade, 0, 1)[..., None]
    kd = (1 - amount) * fresh_kd + amount * faded_kd
    ks = (1 - amount) * np.asarray(p["specular"]) + amount * np.asarray(p["specular"]) * 0.2
    b = np.exp2((1 - amount) * np.log2(p["shininess"]) + amount * np.log2(max(1.0, p["shininess"] * 0.25)))
    cracked = np.float32(age) > reveal * SPAN  # float32, as the shader multiplies
    kd = np.where(cracked[..., None], kd * (1 - p["crack_darkening"] * depth[..., None]), kd)
    ks = np.where(cracked[..., None], 0.0, ks)
    b = np.where(cracked[..., None], 1.0, b)
    return (kd / np.pi + ks * (b + 8) / (8 * np.pi)) * LIGHT, cracked


@pytest.mark.parametrize("age", [0.0, 12.0, 35.0])
def test_every_pixel_is_the_layer_numpy_selects_lit_once(device, age):
    image = draw(device, age)
    reference, cracked = expected(age)
    np.testing.assert_allclose(image, reference, rtol=RTOL, atol=ATOL)
    if age > 0:
        assert 0.05 < cracked.mean() < 0.95


def test_a_texel_cracks_exactly_when_the_age_passes_its_reveal_time(device):
    _, _, reveal, _ = maps()
    texel = (5, 9)
    moment = np.float32(reveal[texel]) * SPAN  # what the shader compares the age with
    before, at, after = np.nextafter(moment, np.float32(0)), moment, np.nextafter(moment, np.float32(100))
    states = []
    for age in (before, at, after):
        image = draw(device, float(age))
        reference, cracked = expected(float(age))
        np.testing.assert_allclose(image, reference, rtol=RTOL, atol=ATOL)
        states.append(bool(cracked[texel]))
    assert states == [False, False, True]  # "if (time > n)": at n itself, not yet


def test_the_fade_rate_and_the_darkening_are_what_the_pixels_show(device):
    still = draw(device, 30.0, fade_rate=0.0, crack_darkening=0.0)
    np.testing.assert_allclose(still, expected(30.0, fade_rate=0.0, crack_darkening=0.0)[0], rtol=RTOL, atol=ATOL)
    # No fading and no darkening: every texel but the cracks' lost highlight is the new wood's.
    new, cracked = expected(0.0)[0], expected(30.0)[1]
    np.testing.assert_allclose(still[~cracked], new[~cracked], rtol=RTOL, atol=ATOL)


def test_revealed_cracks_bend_the_normal(device):
    flat = draw(device, 40.0)
    bent = draw(device, 40.0, crack_bump=0.01)
    young_flat, young_bent = draw(device, 0.0), draw(device, 0.0, crack_bump=0.01)
    np.testing.assert_array_equal(young_flat, young_bent)  # no crack yet, nothing to bend
    changed = np.abs(bent - flat).max(axis=2) > 1e-3
    assert changed.mean() > 0.1
    assert (bent.sum(axis=2) <= flat.sum(axis=2) + 1e-4).mean() > 0.6  # tilted normals catch less light


# -- paint ------------------------------------------------------------------------------------------------------
TILT = np.radians(40.0)  # the light leans 40 degrees from straight down; the camera looks straight down
PAINT = {"paint_color": (0.9, 0.85, 1.0), "bleach_color": (0.6, 0.55, 0.5), "bleach_rate": 0.02,
         "bubble_scale": 0.0, "light_rust_color": (0.5, 0.25, 0.1), "deep_rust_color": (0.2, 0.08, 0.03),
         "rust_specular": (0.03, 0.02, 0.01), "rust_shininess": 6.0, "brdf_shininess": 60.0, "brdf_floor": 0.05}


@pytest.fixture(scope="module")
def lacquer_table():
    from demoengine.lookup import faux_brdf, lacquer
    return faux_brdf(lacquer())


def paint_maps(seed: int = 8):
    rng = np.random.default_rng(seed)
    oxidation = rng.random((SIZE, SIZE)).astype(np.float32)
    light = (rng.random((SIZE, SIZE)) * 0.7).astype(np.float32)  # reveal times over 60 years
    deep = np.minimum(light + 5 / 60 + rng.random((SIZE, SIZE)).astype(np.float32) * 0.3, 1.0).astype(np.float32)
    heights = rng.random((SIZE, SIZE)).astype(np.float32)
    return oxidation, light, deep, heights


def draw_paint(device, faux, age: float, *, rust_table=None, brdf_table=True, surround=False, ambient=None,
               illuminance=LIGHT, color_map=None, camera=None, specular=None, grain=None, **params) -> np.ndarray:
    oxidation, light, deep, heights = paint_maps()
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    four = lambda *channels: np.stack(list(channels) + [np.ones_like(channels[0])] * (4 - len(channels)), -1)  # noqa
    table = faux.table
    textures = {"paint_brdf_map": TextureRef(Texture(table.stored, colorspace="linear"),
                                             TextureSampler(mipmaps=False, wrap_s="clamp", wrap_t="clamp")),
                "oxidation_map": TextureRef(Texture(four(oxidation), colorspace="linear"), nearest),
                "rust_map": TextureRef(Texture(four(light, deep), colorspace="linear"), nearest),
                "bubble_map": TextureRef(Texture(four(heights, heights, heights, np.full_like(heights, 0.5)),
                                                 colorspace="linear"), TextureSampler(wrap_s="repeat"))}
    if not brdf_table:
        del textures["paint_brdf_map"]
    if surround:  # of the bubble map's height x growth, packed in 8 bits
        packed = np.rint(surround_map(heights * 0.5) * 255).astype(np.uint8)
        textures["bubble_surround"] = TextureRef(Texture(packed, colorspace="linear"), TextureSampler(wrap_s="repeat"))
    if color_map is not None:
        textures["paint_color_map"] = TextureRef(Texture(color_map), nearest)
    if grain is not None:
        textures["rust_grain_map"] = TextureRef(Texture(grain, colorspace="linear"), nearest)
    values = {**PAINT, **faux.params(), **params, "age": age}
    if rust_table is not None:
        textures["rust_table"] = TextureRef(Texture(np.repeat(rust_table.stored, 3, -1), colorspace="linear"),
                                            TextureSampler(mipmaps=False, wrap_s="clamp", wrap_t="clamp"))
        values.update(rust_table_params(rust_table))
    return lit_panel(device, Material("aging_paint", values, textures), tilt=TILT, illuminance=illuminance,
                     ambient=ambient, camera=camera, specular=specular)


def expected_paint(faux, age: float, grain=None, **params) -> tuple[np.ndarray, np.ndarray]:
    """NumPy's paint at ``age``: the lacquer bleached, or rust (with the rust grain map ``grain``'s albedo,
    reveal and depth shifts where one is given; its height is left to the shader's derivatives)."""
    from demoengine.lookup import rust_depth
    p = {"rust_grain_edge": 2.5, "rust_grain_depth": 0.6, **PAINT, **params}
    oxidation, light, deep, _ = paint_maps()
    grain = np.full((SIZE, SIZE, 4), 0.5, np.float32) if grain is None else grain
    shift = grain[..., 1] - np.float32(0.5)
    n_dot_l, n_dot_h = np.cos(TILT), np.cos(TILT / 2)
    lacquer = faux.table.lookup([n_dot_l], [n_dot_h])[0] * faux.intensity(np.array([n_dot_h]))[0]
    bleached = np.clip(age * p["bleach_rate"] * oxidation, 0, 1)[..., None]
    paint = (1 - bleached) * lacquer * np.asarray(p["paint_color"]) + bleached * np.asarray(p["bleach_color"]) / \
        np.pi * n_dot_l
    rusted = np.float32(age) > light * SPAN - shift * np.float32(p["rust_grain_edge"])  # float32, as the shader
    depth = np.clip(rust_depth(age - light * SPAN, (deep - light) * SPAN) + shift * p["rust_grain_depth"], 0, 1)
    kd = ((1 - depth[..., None]) * np.asarray(p["light_rust_color"]) + depth[..., None] *
          np.asarray(p["deep_rust_color"])) * 2 * grain[..., :1]
    b = p["rust_shininess"]
    rust = (kd / np.pi + np.asarray(p["rust_specular"]) * (b + 8) / (8 * np.pi) * n_dot_h ** b) * n_dot_l
    return np.where(rusted[..., None], rust, paint) * LIGHT, rusted


@pytest.mark.parametrize("age", [0.0, 20.0, 40.0])
def test_paint_is_the_lacquer_bleached_or_rusted_as_numpy_chooses(device, lacquer_table, age):
    image = draw_paint(device, lacquer_table, age)
    reference, rusted = expected_paint(lacquer_table, age)
    # The GPU filters the 8-bit table with its own weights: within a quantum of the table's range.
    quantum = lacquer_table.table.value_range[1].max() / 255 * LIGHT
    np.testing.assert_allclose(image, reference, atol=quantum + 1e-5, rtol=1e-3)
    if age == 20.0:
        assert 0.2 < rusted.mean() < 0.8  # paint and rust both in the frame


def rust_grain_map(seed: int = 21) -> np.ndarray:
    """A random grain (albedo / 2, reveal shift, height, 1), one texel a pixel."""
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(0.2, 0.8, (SIZE, SIZE)), rng.random((SIZE, SIZE)), rng.random((SIZE, SIZE)),
                     np.ones((SIZE, SIZE))], -1).astype(np.float32)


@pytest.mark.parametrize("age", [20.0, 40.0])
def test_the_rust_grain_moves_the_rusts_edge_deepens_and_speckles_it_as_numpy_says(device, lacquer_table, age):
    """With a grain map (and no relief): a texel rusts when the age passes its reveal time moved by the
    grain's g x rust_grain_edge years, deepens by g x rust_grain_depth more, and its albedo is 2 r times
    the rust's; the paint between is as it was."""
    grain = rust_grain_map()
    image = draw_paint(device, lacquer_table, age, grain=grain, rust_grain_bump=0.0, rust_grain_edge=6.0)
    reference, rusted = expected_paint(lacquer_table, age, grain, rust_grain_edge=6.0)
    quantum = lacquer_table.table.value_range[1].max() / 255 * LIGHT
    np.testing.assert_allclose(image, reference, atol=quantum + 1e-5, rtol=1e-3)
    plain = expected_paint(lacquer_table, age)[1]
    assert (rusted != plain).mean() > 0.03  # the grain moved the edge of some texels either way
    assert rusted[~plain].any() and plain[~rusted].any()


def test_the_rust_grains_height_bends_the_rust_alone(device, lacquer_table):
    grain = rust_grain_map()
    flat = draw_paint(device, lacquer_table, 40.0, grain=grain, rust_grain_bump=0.0)
    bumped = draw_paint(device, lacquer_table, 40.0, grain=grain, rust_grain_bump=0.05)  # 5 cm over 6 cm texels
    rusted = expected_paint(lacquer_table, 40.0, grain)[1]
    changed = np.abs(bumped - flat).max(axis=2) > 1e-4
    assert changed[rusted].mean() > 0.5 and not changed[~rusted].any()


def test_paint_with_its_rust_table_equals_paint_without_within_the_tables_error(device, lacquer_table):
    from demoengine.lookup import rust_table
    table = rust_table()
    for age in (25.0, 45.0):
        computed = draw_paint(device, lacquer_table, age)
        baked = draw_paint(device, lacquer_table, age, rust_table=table)
        colours = np.abs(np.asarray(PAINT["light_rust_color"]) - PAINT["deep_rust_color"]).max()
        allowed = (table.max_error[0] + 1.5 / 255) * colours / np.pi * np.cos(TILT) * LIGHT
        assert np.abs(baked - computed).max() <= allowed + 1e-6
        assert np.abs(baked - computed).max() > 0  # the table is what was read


def oblique_camera(lean: float):
    """An orthographic camera leaning ``lean`` from straight down towards -x (away from the sun), so
    every pixel sees the panel from the one direction (-sin lean, cos lean, 0)."""
    return looking_at("oblique", (-5 * np.sin(lean), 5 * np.cos(lean), 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                      camera=Camera("orthographic", xmag=1.0, ymag=1.0, near=0.1, far=20.0))


@pytest.mark.parametrize("lean", [0.0, np.radians(35.0)])
def test_paint_without_its_faux_brdf_table_computes_the_model_the_table_came_from(device, lacquer_table, lean):
    """New paint (no rust, no bleaching) seen from (-sin lean, cos lean, 0) (the panel fills the
    frame's middle columns): without its table, the Lafortune model times N.L, as NumPy evaluates
    it; with it, the same within the error the table reports (relative to the model's peak)."""
    camera, columns = oblique_camera(lean), slice(SIZE // 2 - 6, SIZE // 2 + 6)
    computed = draw_paint(device, lacquer_table, 0.0, brdf_table=False, bleach_rate=0.0, camera=camera)
    baked = draw_paint(device, lacquer_table, 0.0, bleach_rate=0.0, camera=camera)
    light = np.array([[np.sin(TILT), 0.0, np.cos(TILT)]])  # the surface's frame: +z its normal
    view = np.array([[-np.sin(lean), 0.0, np.cos(lean)]])
    radiance = lacquer_table.model.evaluate(light, view)[0] * np.cos(TILT) * np.asarray(PAINT["paint_color"]) * LIGHT
    np.testing.assert_allclose(computed[:, columns], np.broadcast_to(radiance, (SIZE, 12, 3)), rtol=1e-3)
    difference = np.abs(baked - computed)[:, columns]
    quantum = lacquer_table.table.value_range[1].max() / 255  # the GPU's filter weights, as above
    assert difference.max() <= (lacquer_table.max_error * lacquer_table.peak + quantum) * LIGHT
    assert difference.max() > 0  # the table is what was read


def test_bubbles_grow_with_age(device, lacquer_table):
    flat = draw_paint(device, lacquer_table, 0.0, bubble_scale=0.002, bleach_rate=0.0)
    none = draw_paint(device, lacquer_table, 0.0, bubble_scale=0.0, bleach_rate=0.0)
    np.testing.assert_array_equal(flat, none)  # no growth yet
    young = draw_paint(device, lacquer_table, 10.0, bubble_scale=0.002, bleach_rate=0.0)
    old = draw_paint(device, lacquer_table, 30.0, bubble_scale=0.002, bleach_rate=0.0)
    smooth = draw_paint(device, lacquer_table, 30.0, bubble_scale=0.0, bleach_rate=0.0)
    rusted = expected_paint(lacquer_table, 30.0)[1]
    young_change = np.abs(young - draw_paint(device, lacquer_table, 10.0, bleach_rate=0.0, bubble_scale=0.0))
    old_change = np.abs(old - smooth)
    assert old_change[~rusted].mean() > 1.5 * young_change[~expected_paint(lacquer_table, 10.0)[1]].mean() > 0


def test_the_bubbles_surround_map_draws_the_paint_the_four_fetches_draw(device, lacquer_table):
    """One fetch of the surround map in place of four of the bubble map: the same bubbles, within the
    8-bit rounding of the packed products (small beside what the bubbles change)."""
    bubbles = {"bubble_scale": 0.002, "bleach_rate": 0.0}
    fetched = draw_paint(device, lacquer_table, 15.0, **bubbles)
    packed = draw_paint(device, lacquer_table, 15.0, surround=True, **bubbles)
    flat = draw_paint(device, lacquer_table, 15.0, bubble_scale=0.0, bleach_rate=0.0)
    difference, bubbled = np.abs(packed - fetched), np.abs(fetched - flat)
    assert 0 < difference.mean() < 0.05 * bubbled.mean()
    assert difference.max() < 0.1 * bubbled.max()


def test_the_ambient_light_sees_the_lacquers_albedo_and_the_colour_map(device, lacquer_table):
    """With only a sky above: radiance = lacquer albedo x paint colour x colour map x sky (new paint)."""
    sky = AmbientOptions((0.4, 0.5, 0.6), (0.0, 0.0, 0.0))
    grey = np.full((SIZE, SIZE, 3), 128, np.uint8)
    image = draw_paint(device, lacquer_table, 0.0, ambient=sky, illuminance=0.0, color_map=grey,
                       lacquer_albedo=(0.3, 0.1, 0.2))
    expected = np.array([0.3, 0.1, 0.2]) * np.asarray(PAINT["paint_color"]) * srgb_decode(128 / 255) * \
        np.array([0.4, 0.5, 0.6])
    np.testing.assert_allclose(image, np.broadcast_to(expected, image.shape), rtol=RTOL, atol=ATOL)
    doubled = draw_paint(device, lacquer_table, 0.0, ambient=sky, illuminance=0.0, color_map=grey,
                         lacquer_albedo=(0.6, 0.2, 0.4))
    np.testing.assert_allclose(doubled, 2 * image, rtol=1e-5)


# -- chrome -----------------------------------------------------------------------------------------------------
FACES_NEW = np.array([[1.0, 0.2, 0.2], [0.2, 1.0, 0.2], [1.5, 1.4, 1.3], [0.1, 0.1, 0.1], [0.2, 0.2, 1.0],
                      [0.9, 0.9, 0.2]])  # +X, -X, +Y (straight up), -Y, +Z, -Z
FACES_OLD = FACES_NEW[[1, 0, 3, 2, 5, 4]] * 0.5 + 0.1
CHROME = {"chrome_color": (0.9, 0.85, 0.8), "chrome_shininess": 400.0, "old_reflection_age": 40.0,
          "dust_color": (0.4, 0.35, 0.3), "dust_rate": 0.02, "rust_color": (0.45, 0.2, 0.08),
          "rust_specular": (0.02, 0.015, 0.01), "rust_shininess": 6.0, "bump_scale": 0.0}


def chrome_maps(seed: int = 12):
    rng = np.random.default_rng(seed)
    dust = rng.random((SIZE, SIZE)).astype(np.float32)
    reveal = rng.random((SIZE, SIZE)).astype(np.float32)
    height = (rng.random((SIZE, SIZE)) * (rng.random((SIZE, SIZE)) > 0.5)).astype(np.float32)
    return dust, reveal, height


def sky_cube(faces: np.ndarray) -> Texture:
    """A 4 x 4 cube of one colour a face, its sky (+Y) ramped across so a bent reflection sees
    another colour, but its centre (the four middle texels' mean, where a flat panel looks) the face's."""
    data = np.broadcast_to(np.c_[faces, np.ones(6)][:, None, None, :], (6, 4, 4, 4)).astype(np.float32).copy()
    data[2, :, :, :3] += (np.arange(4) - 1.5)[None, :, None] * 0.3
    return Texture(data, kind="cube", colorspace="linear")


def draw_chrome(device, age: float, illuminance: float = LIGHT, *, tilt=TILT, specular=None, **params) -> np.ndarray:
    dust, reveal, height = chrome_maps()
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    textures = {"new_environment": TextureRef(sky_cube(FACES_NEW)), "old_environment": TextureRef(sky_cube(FACES_OLD)),
                "dust_map": TextureRef(Texture(np.repeat(dust[..., None], 4, -1), colorspace="linear"), nearest),
                "rust_map": TextureRef(Texture(np.stack([reveal, height, height, height], -1), colorspace="linear"),
                                       nearest)}
    return lit_panel(device, Material("aging_chrome", {**CHROME, **params, "age": age}, textures), tilt=tilt,
                     illuminance=illuminance, specular=specular)


def expected_chrome(age: float, **params) -> tuple[np.ndarray, np.ndarray]:
    p = {**CHROME, **params}
    dust_map, reveal, _ = chrome_maps()
    n_dot_l, n_dot_h = np.cos(TILT), np.cos(TILT / 2)
    dust = np.clip(age * p["dust_rate"] * dust_map, 0, 1)[..., None]
    chrome, b = np.asarray(p["chrome_color"]), p["chrome_shininess"]
    lit = (np.asarray(p["dust_color"]) * dust / np.pi + chrome * (1 - dust) * (b + 8) / (8 * np.pi) * n_dot_h ** b)
    blend = min(age / p["old_reflection_age"], 1.0)
    seen = (1 - blend) * FACES_NEW[2] + blend * FACES_OLD[2]  # a flat panel seen from above reflects the sky
    chrome_radiance = lit * n_dot_l * LIGHT + chrome * (1 - dust) * seen
    rb = p["rust_shininess"]
    rust = (np.asarray(p["rust_color"]) / np.pi + np.asarray(p["rust_specular"]) * (rb + 8) / (8 * np.pi) *
            n_dot_h ** rb) * n_dot_l * LIGHT
    rusted = np.float32(age) > reveal * SPAN
    return np.where(rusted[..., None], rust, chrome_radiance), rusted


@pytest.mark.parametrize("age", [0.0, 20.0, 50.0])
def test_chrome_reflects_new_then_old_dims_with_dust_and_rusts_as_numpy_says(device, age):
    image = draw_chrome(device, age)
    reference, rusted = expected_chrome(age)
    np.testing.assert_allclose(image, reference, rtol=1e-3, atol=1e-5)
    if age == 20.0:
        assert 0.2 < rusted.mean() < 0.5


def test_revealed_damage_bends_the_reflection(device):
    """With the light off only the reflection is left: it changes beside revealed damage."""
    still, bumped = draw_chrome(device, 30.0, 0.0), draw_chrome(device, 30.0, 0.0, bump_scale=0.01)
    np.testing.assert_array_equal(draw_chrome(device, 0.0), draw_chrome(device, 0.0, bump_scale=0.01))
    rusted = expected_chrome(30.0)[1]
    changed = np.abs(bumped - still).max(axis=2) > 1e-3
    assert changed[~rusted].mean() > 0.2  # the bright chrome beside revealed damage reflects other directions


# -- glass ------------------------------------------------------------------------------------------------------
GLASS = {"interior_tint": (1.0, 0.9, 0.8), "glass_specular": (0.04, 0.04, 0.04), "glass_shininess": 800.0,
         "fog_color": (0.6, 0.58, 0.55), "fog_rate": 0.02, "fog_blur": 6.0}


def lamp_cube() -> np.ndarray:
    """A 64-texel interior whose -Y face (seen straight down through the lens) has a bright spot in the
    middle on dark: blurring it (coarser mip levels) dims the middle towards the face's mean."""
    data = np.full((6, 64, 64, 4), 0.05, np.float32)
    data[..., 3] = 1.0
    y, x = np.mgrid[0:64, 0:64]
    data[3, ..., :3] += (np.exp(-((x - 31.5) ** 2 + (y - 31.5) ** 2) / 40.0) * 3.0)[..., None]
    return data


def draw_glass(device, age: float, *, tilt=TILT, specular=None, **params) -> np.ndarray:
    fog = np.linspace(0.2, 1.0, SIZE * SIZE).reshape(SIZE, SIZE).astype(np.float32)
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    textures = {"interior": TextureRef(Texture(lamp_cube(), kind="cube", colorspace="linear")),
                "fog_map": TextureRef(Texture(np.repeat(fog[..., None], 4, -1), colorspace="linear"), nearest)}
    return lit_panel(device, Material("aging_glass", {**GLASS, **params, "age": age}, textures), tilt=tilt,
                     specular=specular)


def interior_centre(lod: np.ndarray) -> np.ndarray:
    """The -Y face's centre read at fractional mip levels, as the GPU's trilinear filter reads its box mips."""
    face = lamp_cube()[3, ..., :3].astype(np.float64)
    levels = [face]
    while levels[-1].shape[0] > 1:
        f = levels[-1]
        levels.append((f[0::2, 0::2] + f[1::2, 0::2] + f[0::2, 1::2] + f[1::2, 1::2]) / 4)
    centres = np.array([f[f.shape[0] // 2 - 1:f.shape[0] // 2 + 1, f.shape[1] // 2 - 1:f.shape[1] // 2 + 1]
                        .mean(axis=(0, 1)) if f.shape[0] > 1 else f[0, 0] for f in levels])
    lod = np.clip(lod, 0, len(levels) - 1)
    low = np.minimum(np.floor(lod).astype(int), len(levels) - 2)
    t = (lod - low)[..., None]
    return (1 - t) * centres[low] + t * centres[low + 1]


@pytest.mark.parametrize("age,blur", [(0.0, 6.0), (25.0, 6.0), (40.0, 6.0), (40.0, 0.0)])
def test_the_lens_fogs_scattering_what_is_behind_it(device, age, blur):
    """Seen straight down every pixel looks at the lamp's centre (the -Y face's) through the lens, at the
    mip level its fog scatters it to; the fog's albedo and what is left of the highlight are lit once."""
    image = draw_glass(device, age, fog_blur=blur)
    fog = np.clip(age * GLASS["fog_rate"] * np.linspace(0.2, 1.0, SIZE * SIZE).reshape(SIZE, SIZE), 0, 1)
    fog3 = fog[..., None]
    n_dot_l, n_dot_h = np.cos(TILT), np.cos(TILT / 2)
    b = np.exp2((1 - fog3) * np.log2(800.0) + fog3 * np.log2(80.0))
    lit = (np.asarray(GLASS["fog_color"]) * fog3 / np.pi + np.asarray(GLASS["glass_specular"]) * (1 - fog3) *
           (b + 8) / (8 * np.pi) * n_dot_h ** b) * n_dot_l * LIGHT
    behind = interior_centre(fog * blur) * np.asarray(GLASS["interior_tint"]) * (1 - fog3)
    np.testing.assert_allclose(image, lit + behind, rtol=0.01, atol=1e-4)
    if age == 40.0 and blur > 0:
        assert fog.max() > 0.75  # the most fogged part has lost the lamp


@pytest.mark.parametrize("age", [0.0, 40.0])
def test_the_glass_reflects_its_surroundings_by_fresnel_and_the_fog_dims_them(device, age):
    """A surroundings cube of one colour: seen straight down (the eye along the normal, Schlick's Fresnel
    at its least, Ks), what comes through gives way to it by Ks, and both fade as the lens fogs."""
    around = np.array([0.5, 1.0, 0.25])
    cube = np.concatenate([np.broadcast_to(around, (6, 8, 8, 3)), np.ones((6, 8, 8, 1))], -1).astype(np.float32)
    surroundings = TextureRef(Texture(cube, kind="cube", colorspace="linear"))
    plain = draw_glass(device, age)
    fog = np.linspace(0.2, 1.0, SIZE * SIZE).reshape(SIZE, SIZE).astype(np.float32)
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    material = Material("aging_glass", {**GLASS, "age": age}, {
        "interior": TextureRef(Texture(lamp_cube(), kind="cube", colorspace="linear")),
        "fog_map": TextureRef(Texture(np.repeat(fog[..., None], 4, -1), colorspace="linear"), nearest),
        "surroundings": surroundings})
    image = lit_panel(device, material, tilt=TILT)
    fogged = np.clip(age * GLASS["fog_rate"] * fog, 0, 1)[..., None]
    behind = interior_centre(fogged[..., 0] * GLASS["fog_blur"]) * np.asarray(GLASS["interior_tint"]) * (1 - fogged)
    specular = np.asarray(GLASS["glass_specular"])
    np.testing.assert_allclose(image, plain - specular * behind + specular * around * (1 - fogged), rtol=0.01,
                               atol=2e-4)


# -- the highlight's table --------------------------------------------------------------------------------------
def highlight_error(table, low: float, high: float) -> float:
    """The table's largest error against (N.H)^b itself over N.H in [0, 1] and b in [low, high] (NumPy, dense)."""
    n_dot_h, shininess = np.meshgrid(np.linspace(0.0, 1.0, 4097), np.geomspace(low, high, 33))
    read = table.lookup((shininess * (1 - n_dot_h)).ravel(), np.log2(shininess).ravel())[:, 0]
    return float(np.abs(read - (n_dot_h ** shininess).ravel()).max())


#: Per aging surface: how to draw it aged 30 years, the light leaning ``tilt`` (near the mirror direction for
#: the sharp highlights, so they are seen), and its layers' largest Ks and their exponents' range (the wood
#: fades to a quarter of its b and a crack is b = 1; the glass fogs to a tenth).
NEAR_MIRROR = np.radians(6.0)
HIGHLIGHTS = {
    "aging_wood": (lambda device, **kw: draw(device, 30.0, tilt=TILT, **kw), TILT, 0.05, 1.0, 16.0),
    "aging_paint": (lambda device, faux, **kw: draw_paint(device, faux, 30.0, **kw), TILT, 0.03, 6.0, 6.0),
    "aging_chrome": (lambda device, **kw: draw_chrome(device, 30.0, tilt=NEAR_MIRROR, **kw), NEAR_MIRROR, 0.9,
                     6.0, 400.0),
    "aging_glass": (lambda device, **kw: draw_glass(device, 30.0, tilt=NEAR_MIRROR, **kw), NEAR_MIRROR, 0.04,
                    80.0, 800.0),
}


@pytest.mark.parametrize("surface", sorted(HIGHLIGHTS))
def test_each_surface_with_the_highlights_table_equals_it_without_within_the_tables_error(device, lacquer_table,
                                                                                            surface):
    from demoengine.lookup import specular_table
    table = specular_table()
    drawn, tilt, ks, low, high = HIGHLIGHTS[surface]
    extra = (lacquer_table,) if surface == "aging_paint" else ()
    computed, baked = drawn(device, *extra), drawn(device, *extra, specular=table)
    # Each light adds Ks (b + 8) / (8 pi) x highlight x E N.L; the GPU's filter weights add a little.
    allowed = (highlight_error(table, low, high) + 2e-4) * ks * (high + 8) / (8 * np.pi) * LIGHT * np.cos(tilt)
    difference = np.abs(baked - computed).max()
    assert 0 < difference <= allowed, (difference, allowed)


def test_the_highlights_table_is_the_function_the_shader_indexes():
    """lookup/specular.py's constants are the ones shaders/aging/layers.glsl indexes the table by, and
    the reported error is the largest a lookup sees over every exponent (NumPy, denser still)."""
    import re
    from importlib.resources import files
    from demoengine.lookup import specular, specular_table
    text = (files("demoengine") / "shaders" / "aging" / "layers.glsl").read_text()
    assert float(re.search(r"#define SPECULAR_SPREAD ([0-9.]+)", text).group(1)) == specular.SPREAD
    assert float(re.search(r"#define SPECULAR_LOG2_SHININESS ([0-9.]+)", text).group(1)) == specular.LOG2_SHININESS
    table = specular_table()
    overall = highlight_error(table, 1.0, 4096.0)
    assert overall <= table.max_error[0] * 1.05 and table.max_error[0] < 0.03
    assert highlight_error(table, 8.0, 4096.0) < 1e-3  # the error is at b near 1, where N.H is near 0
    assert specular_table(precision="unorm8").max_error[0] >= table.max_error[0] * 0.9


def test_each_aging_surface_declares_the_tables_it_can_run_without():
    from demoengine.surfaces import get_surface
    tables = {name: get_surface(name).table_slots for name in HIGHLIGHTS}
    assert tables["aging_paint"] == ("paint_brdf_map", "bubble_surround", "rust_table", "specular_table")
    assert tables["aging_wood"] == tables["aging_chrome"] == tables["aging_glass"] == ("specular_table",)
    assert get_surface("pbr").table_slots == ()  # artists' maps are not tables
