"""Lookup tables (demoengine/lookup): the maximum error a table reports is the
one its lookups show, against a dense NumPy evaluation; it shrinks with
resolution and precision; the GPU's filtered texture reads what the CPU's
interpolation says; the faux BRDF reconstructs a (N.L, N.H) model to its
quantization and reports, truthfully, what an isotropic table cannot hold
of a Lafortune lacquer."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import run_fragment
from demoengine.errors import ConfigError
from demoengine.gpu import SamplerState, Texture2D
from demoengine.lookup import bake_table, faux_brdf, lacquer

DOMAIN = ((0.0, 1.0), (0.0, 2.0))


def wavy(x, y):
    return np.stack([np.sin(3 * x) * y + 0.2 * x * x, np.cos(2 * y) * x], axis=-1)


@pytest.mark.parametrize("precision", ["unorm8", "half", "float"])
def test_the_reported_error_is_the_one_a_lookup_sees(precision):
    table = bake_table(wavy, (32, 16), DOMAIN, precision)
    rng = np.random.default_rng(1)
    x, y = rng.random(20000), rng.random(20000) * 2
    seen = np.abs(table.lookup(x, y) - wavy(x, y)).max(axis=0)
    assert np.all(seen <= 1.05 * table.max_error + 1e-9)
    assert np.all(seen >= 0.5 * table.max_error)
    assert table.stored.dtype == {"unorm8": np.uint8, "half": np.float16, "float": np.float32}[precision]
    assert table.stored.shape == (16, 32, 2) and table.resolution == (32, 16)


def test_errors_shrink_with_resolution_and_precision():
    coarse, fine = (bake_table(wavy, (n, n), DOMAIN, "float").max_error for n in (16, 32))
    assert np.all((fine / coarse > 0.15) & (fine / coarse < 0.4))  # linear interpolation: about n^-2
    eight = bake_table(wavy, (64, 64), DOMAIN, "unorm8")
    quantum = (eight.value_range[1] - eight.value_range[0]) / 255
    assert np.all(eight.max_error >= 0.4 * quantum)  # rounding to 8 bits shows
    assert np.all(bake_table(wavy, (64, 64), DOMAIN, "float").max_error < eight.max_error)


def test_one_and_three_variables_and_the_texture_coordinates():
    line = bake_table(lambda x: x ** 3, 9, ((0.0, 2.0),), "float")
    assert line.stored.shape == (9, 1)
    np.testing.assert_allclose(line.lookup(np.linspace(0, 2, 9))[:, 0], np.linspace(0, 2, 9) ** 3, rtol=1e-6)
    volume = bake_table(lambda x, y, z: x + 2 * y + 3 * z, (4, 5, 6), ((0, 1), (0, 1), (0, 1)), "float")
    assert volume.stored.shape == (6, 5, 4, 1) and volume.max_error[0] < 1e-5  # linear: exact
    # The domain's ends land on the first and last texel centres.
    scale, bias = line.coordinates()[0]
    assert 0.0 * scale + bias == pytest.approx(0.5 / 9) and 2.0 * scale + bias == pytest.approx(8.5 / 9)


def test_the_gpu_reads_what_the_table_says(device):
    table = bake_table(wavy, (32, 16), DOMAIN, "unorm8")
    rgba = np.zeros((16, 32, 4), np.uint8)
    rgba[..., :2] = table.stored
    texture = Texture2D.from_array(device, rgba, sampling=SamplerState(mipmap=None, wrap="clamp"))
    (sx, bx), (sy, by) = table.coordinates()
    body = f"""#version 410 core
uniform sampler2D u_table;
in vec2 v_uv;
out vec4 color;
void main() {{
    vec2 point = v_uv * vec2(1.0, 2.0);  // the domain
    color = texture(u_table, point * vec2({sx}, {sy}) + vec2({bx}, {by}));
}}"""
    size = (40, 24)
    try:
        image = run_fragment(device, body, size, textures={"u_table": texture})[::-1]  # bottom row first
    finally:
        texture.release()
    u, v = np.meshgrid((np.arange(size[0]) + 0.5) / size[0], (np.arange(size[1]) + 0.5) / size[1])
    expected = table.lookup(u.ravel(), 2 * v.ravel()).reshape(size[1], size[0], 2)
    low, high = table.value_range
    read = low + image[..., :2] * (high - low)
    assert np.abs(read - expected).max() < 2.0 / 255 * (high - low).max()


def test_tables_refuse_what_they_cannot_hold():
    with pytest.raises(ConfigError):
        bake_table(wavy, (1, 16), DOMAIN)
    with pytest.raises(ConfigError):
        bake_table(lambda a, b, c, d: a, (2, 2, 2, 2), DOMAIN * 2)
    with pytest.raises(ConfigError):
        bake_table(wavy, (8, 8), DOMAIN, "unorm16")
    with pytest.raises(ConfigError, match="shape"):
        bake_table(lambda x, y: np.zeros(3), (8, 8), DOMAIN)


class BlinnPhong:
    """A model that is a function of (N.L, N.H) alone: the faux table can hold it."""

    def evaluate(self, light, view):
        half = light + view
        half /= np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-12)
        return np.tile([0.2, 0.3, 0.4], (len(light), 1)) / np.pi + \
            np.array([0.5, 0.4, 0.3]) * np.clip(half[:, 2:3], 0, 1) ** 60


def test_the_faux_brdf_holds_a_function_of_nl_and_nh_and_reports_what_it_cannot():
    exact = faux_brdf(BlinnPhong(), shininess=60.0)
    assert exact.rms_error < 0.005 and exact.max_error < 0.03  # 8 bits and the filter, no more
    paint = faux_brdf(lacquer())
    assert paint.rms_error > 2 * exact.rms_error  # Lafortune's lobes depend on more than (N.L, N.H)
    # The report is true: measured again at other random directions, it holds.
    again = faux_brdf(lacquer(), seed=9)
    assert again.rms_error == pytest.approx(paint.rms_error, rel=0.2)
    # Factoring the highlight out is what lets 64 x 64 hold it.
    unfactored = faux_brdf(lacquer(), shininess=0.0, floor=1.0)
    assert unfactored.rms_error > 1.3 * paint.rms_error and unfactored.max_error > paint.max_error
    # The lacquer's colour shifts: bluer towards the highlight than away from it.
    colour = paint.table.values
    away, toward = colour[20, 40], colour[63, 40]  # N.H = 0.32 and 1 at N.L = 0.63
    assert toward[2] / toward.sum() > away[2] / away.sum() + 0.1
    assert paint.table.stored.shape == (64, 64, 3) and paint.table.precision == "unorm8"


def test_the_shaders_lafortune_model_is_numpys(device):
    """shaders/lib/lafortune.glsl at random pairs of directions (a texel each) against
    LafortuneModel.evaluate, with the parameters the paint would be given (LafortuneModel.params)."""
    rng = np.random.default_rng(4)
    count = 256
    light, view = (v / np.linalg.norm(v, axis=1, keepdims=True) for v in rng.normal(size=(2, count, 3)))
    light[:, 2], view[:, 2] = np.abs(light[:, 2]), np.abs(view[:, 2])
    model = lacquer()
    params = {f"u_{name}": value for name, value in model.params().items()}
    directions = np.zeros((2, count, 4), np.float32)
    directions[0, :, :3], directions[1, :, :3] = light, view
    texture = Texture2D.from_array(device, directions, sampling=SamplerState(filter="nearest", mipmap=None))
    arguments = ", ".join(params)  # in the order lafortune_brdf takes them
    declarations = "\n".join(f"uniform vec3 {name};" for name in params)
    body = f"""#version 410 core
#include "lib/lafortune.glsl"
{declarations}
uniform sampler2D u_directions;
out vec4 color;
void main() {{
    int i = int(gl_FragCoord.x);
    vec3 l = texelFetch(u_directions, ivec2(i, 0), 0).xyz, v = texelFetch(u_directions, ivec2(i, 1), 0).xyz;
    color = vec4(lafortune_brdf({arguments}, vec3(0.0, 0.0, 1.0), l, v), 1.0);
}}"""
    try:
        image = run_fragment(device, body, (count, 1), textures={"u_directions": texture}, params=params)
    finally:
        texture.release()
    expected = model.evaluate(light, view)
    np.testing.assert_allclose(image[0, :, :3], expected, rtol=2e-4, atol=1e-6)
    assert expected.std(axis=0).min() > 0.05  # the directions reach the lobes and miss them


def test_a_lafortune_model_becomes_the_paints_parameters():
    from demoengine.lookup import LafortuneModel
    from demoengine.surfaces import get_surface
    params = lacquer().params()
    declared = {p.name for p in get_surface("aging_paint").params}
    assert set(params) <= declared and len(params) == 9
    assert params["lobe_2_exponent"] == (40.0, 60.0, 90.0)
    one = LafortuneModel((0.5, 0.5, 0.5), (((1.0, 1.0, 1.0), -1.0, 1.0, 20.0),)).params()
    assert one["lobe_1_cxy"] == (-1.0, -1.0, -1.0) and one["lobe_2_rho"] == (0.0, 0.0, 0.0)  # absent: dark
    with pytest.raises(ConfigError, match="lobes"):
        LafortuneModel((0.5,) * 3, (((1.0,) * 3, -1.0, 1.0, 20.0),) * 3).params()
