"""Time Machine's dynamic bump (shaders/aging/dynamic_bump.glsl,
lookup/surround.py): the GPU's normals of height x growth x time equal
NumPy's central differences of the scaled field within 1e-3; they grow with
time; the surround map's one fetch equals the four fetches within the
8-bit quantisation; a coarser mip level merges the bumps."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from conftest import run_fragment
from demoengine.errors import ConfigError
from demoengine.gpu import SamplerState, Texture2D
from demoengine.lookup import bump_normals, surround_map

SIZE = 64
SCALE = 0.02  # heights in texture-coordinate units


def bubbles(seed: int = 2):
    rng = np.random.default_rng(seed)
    height = gaussian_filter(rng.random((SIZE, SIZE)), 2.0, mode="wrap")
    height = (height - height.min()) / np.ptp(height)
    growth = 0.3 + 0.7 * gaussian_filter(rng.random((SIZE, SIZE)), 6.0, mode="wrap")
    return height, growth / growth.max()


def gpu_slopes(device, texture_array, body_call: str, time: float, lod: float = 0.0, size: int = SIZE) -> np.ndarray:
    texture = Texture2D.from_array(device, texture_array, mipmaps=True,
                                   sampling=SamplerState(wrap="repeat"))
    body = f"""#version 410 core
#include "aging/dynamic_bump.glsl"
uniform sampler2D u_map;
in vec2 v_uv;
out vec4 color;
void main() {{
    vec2 slope = {body_call}(u_map, v_uv, {lod:.1f}, {time:.6f}, {SCALE:.6f});
    color = vec4(bump_normal(slope), 1.0);
}}"""
    try:
        return run_fragment(device, body, (size, size), textures={"u_map": texture})[::-1, :, :3]
    finally:
        texture.release()


@pytest.mark.parametrize("time", [5.0, 40.0])
def test_the_gpus_normals_are_numpys_finite_differences(device, time):
    height, growth = bubbles()
    packed = np.stack([height, np.zeros_like(height), np.zeros_like(height), growth], -1).astype(np.float32)
    normals = gpu_slopes(device, packed, "dynamic_bump_slope", time)
    expected = bump_normals(height, growth, time, SCALE)
    assert np.abs(normals - expected).max() < 1e-3
    tilt = np.degrees(np.arccos(np.clip(expected[..., 2], -1, 1))).max()
    assert tilt > (20 if time > 10 else 3)  # the bumps are there, steeper with time


def test_the_surround_map_equals_the_four_fetches_within_8_bit_quantisation(device):
    height, growth = bubbles()
    time = 30.0
    eight = lambda a: np.rint(np.clip(a, 0, 1) * 255).astype(np.uint8)  # noqa: E731
    fetches = gpu_slopes(device, np.stack([eight(height), eight(height), eight(height), eight(growth)], -1),
                         "dynamic_bump_slope", time)
    surround = gpu_slopes(device, eight(surround_map(height * growth)), "surround_bump_slope", time)
    # Slopes from either differ by at most the quantisation of the two values each difference takes
    # (a height x growth product of 8-bit values, or an 8-bit product): about 2 quanta a value.
    slope_fetch, slope_surround = (-n[..., :2] / n[..., 2:] for n in (fetches, surround))
    allowed = 2 * (2.5 / 255) * time * SCALE / (2.0 / SIZE)
    assert np.abs(slope_fetch - slope_surround).max() < allowed
    assert np.abs(slope_fetch).max() > 10 * allowed  # the bumps are much more than the rounding


def test_a_surround_maps_coarser_level_is_the_box_filtered_slope(device):
    """Read at level 2 (one 16 x 16 texel a pixel), the surround map's slope is the mean of the finest
    central differences over each 4 x 4 block, as NumPy takes it from the same 8-bit texels."""
    height, growth = bubbles()
    time, level = 30.0, 2
    surround = np.rint(np.clip(surround_map(height * growth), 0, 1) * 255).astype(np.uint8)
    normals = gpu_slopes(device, surround, "surround_bump_slope", time, lod=float(level), size=SIZE >> level)
    values = surround / 255.0
    fine = np.stack([values[..., 1] - values[..., 0], values[..., 3] - values[..., 2]], -1) * time * SCALE * SIZE / 2
    block = 1 << level
    expected = fine.reshape(SIZE // block, block, SIZE // block, block, 2).mean(axis=(1, 3))
    slopes = -normals[..., :2] / normals[..., 2:]
    # Each level's 8-bit average rounds: half a quantum a level, in each of the difference's two values.
    allowed = 2 * (level * 0.5 / 255) * time * SCALE * SIZE / 2
    assert np.abs(slopes - expected).max() < allowed
    assert np.abs(expected).max() > 10 * allowed


def test_a_coarser_level_merges_the_bumps(device):
    height, growth = bubbles()
    packed = np.stack([height, np.zeros_like(height), np.zeros_like(height), growth], -1).astype(np.float32)
    fine = gpu_slopes(device, packed, "dynamic_bump_slope", 30.0, lod=0.0)
    coarse = gpu_slopes(device, packed, "dynamic_bump_slope", 30.0, lod=2.0)
    spread = lambda n: np.std(n[..., 0])  # noqa: E731
    assert spread(coarse) < 0.8 * spread(fine)


def test_surround_maps_pack_the_neighbours_and_refuse_what_is_not_a_field():
    field = np.arange(12.0).reshape(3, 4) / 12
    packed = surround_map(field)
    assert packed[1, 1].tolist() == [field[1, 0], field[1, 2], field[0, 1], field[2, 1]]
    assert packed[0, 0, 0] == field[0, 3]  # repeat wraps
    assert surround_map(field, "clamp")[0, 0, 0] == field[0, 0]
    with pytest.raises(ConfigError):
        surround_map(np.zeros((2, 2, 2)))
    with pytest.raises(ConfigError):
        surround_map(field, "mirror")
