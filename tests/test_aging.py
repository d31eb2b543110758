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
from demoengine.render import AmbientOptions, View
from demoengine.scene import Light, Material, Scene, Texture, TextureRef, TextureSampler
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


def draw(device, age: float, **params) -> np.ndarray:
    grain, fade, reveal, depth = maps()
    nearest = TextureSampler(filter="nearest", mipmaps=False, wrap_s="clamp", wrap_t="clamp")
    crack = np.stack([reveal, depth, np.zeros_like(reveal), np.ones_like(reveal)], -1)
    material = Material("aging_wood", {**PARAMS, **params, "age": age}, {
        "grain_map": TextureRef(Texture(grain), nearest),
        "fade_map": TextureRef(Texture(np.repeat(fade[..., None], 4, -1), colorspace="linear"), nearest),
        "crack_map": TextureRef(Texture(crack, colorspace="linear"), nearest)})
    floor = mesh_node("planks", primitives.plane((2.0, 2.0)), material)
    sun = looking_at("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                     light=Light("directional", intensity=LIGHT))
    camera = top_down_camera(1.0)
    dark = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return float_frame(device, View(Scene([floor, sun, camera]), camera, msaa=0, ambient=dark), (SIZE, SIZE))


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
