"""Reveal and velocity maps (shaders/aging/reveal.glsl): a texel's layer
switches exactly when time crosses its reveal value, read back from a float
target against NumPy at times just before, at and just after reveal values;
the smooth window and the velocity growth equal NumPy's."""

from __future__ import annotations

import numpy as np

from conftest import run_fragment
from demoengine.gpu import SamplerState, Texture2D

SIZE = (32, 16)


def reveal_map(seed: int = 4) -> np.ndarray:
    """Reveal times in years, 0 to 60, one a texel (float32, so they reach the GPU exactly)."""
    return (np.random.default_rng(seed).random((SIZE[1], SIZE[0])) * 60.0).astype(np.float32)


def run(device, reveal: np.ndarray, expression: str, time: float) -> np.ndarray:
    texture = Texture2D.from_array(device, np.repeat(reveal[..., None], 4, axis=-1),
                                   sampling=SamplerState(mipmap=None, filter="nearest", wrap="clamp"))
    body = f"""#version 410 core
#include "aging/reveal.glsl"
uniform sampler2D u_reveal;
uniform float u_time;
out vec4 color;
void main() {{
    float n = texelFetch(u_reveal, ivec2(gl_FragCoord.xy), 0).r;
    color = vec4({expression}, n, 0.0, 1.0);
}}"""
    try:
        image = run_fragment(device, body, SIZE, textures={"u_reveal": texture}, params={"u_time": float(time)})
    finally:
        texture.release()
    return image[::-1]  # bottom row first: row r is the map's row r


def test_a_texels_layer_switches_exactly_when_time_crosses_its_reveal_value(device):
    reveal = reveal_map()
    chosen = reveal.reshape(-1)[[3, 100, 257, 400]]
    times = [t for n in chosen for t in (np.nextafter(n, np.float32(-1)), n, np.nextafter(n, np.float32(100)))]
    switched_some = 0
    for time in times:
        image = run(device, reveal, "revealed(u_time, n)", float(time))
        np.testing.assert_array_equal(image[..., 1], reveal)  # the map arrived exactly
        np.testing.assert_array_equal(image[..., 0], (np.float32(time) > reveal).astype(np.float32))
        switched_some += int(image[..., 0].sum())
    assert 0 < switched_some < len(times) * reveal.size


def test_the_window_and_the_velocity_equal_numpys(device):
    reveal = reveal_map()
    for time, rate in ((12.0, 0.25), (40.0, 0.1)):
        window = run(device, reveal, f"revealing(u_time, n, {rate})", time)[..., 0]
        np.testing.assert_allclose(window, np.clip(rate * (time - reveal), 0, 1), atol=1e-6)
    velocity = reveal / 600.0  # a rate per year
    grown = run(device, velocity.astype(np.float32), "grown(u_time, n)", 30.0)[..., 0]
    np.testing.assert_allclose(grown, np.clip(velocity * 30.0, 0, 1), atol=1e-6)


def test_the_rust_interpolation_with_its_table_equals_it_without_within_the_tables_error(device):
    """The same shader function both ways (RUST_TABLE on and off), at every
    texel of two reveal maps and three ages: they differ by no more than the
    table reports (plus the 8-bit texture's own filtering), and the table is
    what is read (a wrong table would differ)."""
    from demoengine.lookup import rust_depth, rust_table
    rng = np.random.default_rng(6)
    light = (rng.random((SIZE[1], SIZE[0])) * 40.0).astype(np.float32)
    deep = (light + 5.0 + rng.random(light.shape) * 20.0).astype(np.float32)  # RUST_YEARS apart at least
    table = rust_table()
    (su, bu), (sv, bv) = table.coordinates()
    low, high = table.value_range[:, 0]
    maps = Texture2D.from_array(device, np.stack([light, deep, light, deep], -1),
                                sampling=SamplerState(mipmap=None, filter="nearest", wrap="clamp"))
    lut = Texture2D.from_array(device, np.repeat(table.stored, 4, axis=-1),
                               sampling=SamplerState(mipmap=None, wrap="clamp"))
    body = """#version 410 core
#include "aging/rust.glsl"
uniform sampler2D u_maps;
uniform float u_age;
#ifdef RUST_TABLE
uniform sampler2D u_rust_table;
uniform vec4 u_rust_coordinates;
uniform vec2 u_rust_range;
#endif
out vec4 color;
void main() {
    vec4 texel = texelFetch(u_maps, ivec2(gl_FragCoord.xy), 0);
#ifdef RUST_TABLE
    float depth = rust_depth_table(u_rust_table, u_rust_coordinates, u_rust_range, u_age, texel.r, texel.g);
#else
    float depth = rust_depth(u_age, texel.r, texel.g);
#endif
    color = vec4(depth, 0.0, 0.0, 1.0);
}"""
    means = []
    try:
        for age in (10.0, 30.0, 55.0):
            computed = run_fragment(device, body, SIZE, textures={"u_maps": maps}, params={"u_age": age})[::-1, :, 0]
            np.testing.assert_allclose(computed, rust_depth(age - light, deep - light), atol=1e-5)
            baked = run_fragment(device, body, SIZE, textures={"u_maps": maps, "u_rust_table": lut},
                                 params={"u_age": age, "u_rust_coordinates": (su, bu, sv, bv),
                                         "u_rust_range": (low, high)},
                                 defines={"RUST_TABLE": True})[::-1, :, 0]
            assert np.abs(baked - computed).max() <= table.max_error[0] + 1.5 / 255
            means.append(computed.mean())
            assert ((computed > 0.05) & (computed < 0.95)).any()  # each age has texels part way
    finally:
        maps.release()
        lut.release()
    assert means[0] < 0.5 < means[-1]  # the rust deepens with age
    assert table.max_error[0] < 0.02
