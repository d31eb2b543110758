"""Textures: exact round trips, mip chains, orientation, sRGB decoding,
depth compare, arrays, samplers, and the errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import RenderTarget, Sampler, SamplerState, Texture2D, Texture3D, TextureArray

from conftest import run_fragment

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("shape,dtype,srgb", [
    ((5, 7, 4), np.uint8, False), ((5, 7, 3), np.uint8, False), ((3, 9), np.uint8, False),
    ((6, 5, 2), np.uint8, False), ((4, 6, 4), np.uint8, True), ((5, 3, 3), np.uint8, True),
    ((4, 4, 4), np.float16, False), ((3, 5, 4), np.float32, False), ((7, 3), np.float32, False),
])
def test_upload_and_readback_round_trip_exactly(device, shape, dtype, srgb):
    if dtype == np.uint8:
        data = RNG.integers(0, 256, size=shape, dtype=np.uint8)
    else:
        data = RNG.normal(scale=100.0, size=shape).astype(dtype)
    texture = Texture2D.from_array(device, data, srgb=srgb)
    back = texture.read()
    assert back.dtype == data.dtype and back.shape == data.shape
    np.testing.assert_array_equal(back, data)
    assert texture.format.srgb == srgb
    data2 = data[::-1].copy()
    texture.write(data2)
    np.testing.assert_array_equal(texture.read(), data2)
    texture.release()


def box_down(level: np.ndarray) -> np.ndarray:
    h, w = level.shape[:2]
    return level.reshape(h // 2, 2, w // 2, 2, -1).mean(axis=(1, 3))


def test_each_mip_level_averages_the_level_above(device):
    data = RNG.uniform(0, 1, size=(32, 64, 4)).astype(np.float32)
    texture = Texture2D.from_array(device, data, mipmaps=True)
    assert texture.levels == 7
    for level in range(1, texture.levels):
        above = texture.read(level - 1)
        below = texture.read(level)
        if min(above.shape[:2]) < 2:  # a 1-row level halves along one axis only
            expected = above.reshape(1, -1, 2, 4).mean(axis=2)
        else:
            expected = box_down(above)
        np.testing.assert_allclose(below, expected.reshape(below.shape), atol=1e-6)


def test_8bit_mip_levels_average_within_rounding(device):
    data = RNG.integers(0, 256, size=(16, 16, 4), dtype=np.uint8)
    texture = Texture2D.from_array(device, data, mipmaps=True)
    expected = box_down(data.astype(np.float64))
    assert np.abs(texture.read(1).astype(np.float64) - expected).max() <= 1.0


SAMPLE = """
uniform sampler2D u_tex;
uniform vec2 u_size;
layout(location = 0) out vec4 c;
void main() {
    // Pixel (x, y) of the output, counted from the top row, samples texel (x, y).
    vec2 pixel = vec2(gl_FragCoord.x, u_size.y - gl_FragCoord.y);
    c = texture(u_tex, pixel / u_size);
}
"""


def test_texture_coordinate_origin_is_the_top_left_of_the_image(device):
    data = np.zeros((4, 8, 4), dtype=np.float32)
    data[0, 0] = (1, 0, 0, 1)      # top-left texel
    data[3, 7] = (0, 0, 1, 1)      # bottom-right texel
    texture = Texture2D.from_array(device, data, sampling=SamplerState(filter="nearest", mipmap=None))
    out = run_fragment(device, SAMPLE, size=(8, 4), textures={"u_tex": texture}, params={"u_size": (8, 4)})
    np.testing.assert_array_equal(out, data)


def test_srgb_textures_are_decoded_to_linear_by_the_gpu(device):
    values = np.arange(256, dtype=np.uint8)
    data = np.stack([values, values[::-1], values, np.full(256, 255, np.uint8)], -1).reshape(1, 256, 4)
    texture = Texture2D.from_array(device, data, srgb=True, sampling=SamplerState(filter="nearest", mipmap=None))
    out = run_fragment(device, SAMPLE, size=(256, 1), textures={"u_tex": texture}, params={"u_size": (256, 1)})
    c = data[0, :, :3] / 255.0
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(out[0, :, :3], linear, atol=2e-3)
    np.testing.assert_allclose(out[0, :, 3], 1.0)


def test_sampler_object_overrides_the_textures_filtering(device):
    data = np.array([[[0.0] * 4, [1.0] * 4]], dtype=np.float32)  # 2x1: black, white
    texture = Texture2D.from_array(device, data, sampling=SamplerState(filter="nearest", mipmap=None))
    middle = """
    uniform sampler2D u_tex; layout(location = 0) out vec4 c;
    void main() { c = texture(u_tex, vec2(0.5, 0.5)); }
    """
    assert run_fragment(device, middle, textures={"u_tex": texture})[0, 0, 0] in (0.0, 1.0)
    linear = Sampler(device, filter="linear", mipmap=None, wrap="clamp")
    np.testing.assert_allclose(run_fragment(device, middle, textures={"u_tex": (texture, linear)})[0, 0, 0], 0.5)
    # Without the sampler the texture's own nearest filtering is back.
    assert run_fragment(device, middle, textures={"u_tex": texture})[0, 0, 0] in (0.0, 1.0)
    linear.release()


def test_wrap_modes(device):
    data = np.array([[[0.25] * 4, [0.75] * 4]], dtype=np.float32)
    texture = Texture2D.from_array(device, data)
    outside = """
    uniform sampler2D u_tex; layout(location = 0) out vec4 c;
    void main() { c = texture(u_tex, vec2(1.25, 0.5)); }
    """
    repeat = Sampler(device, filter="nearest", mipmap=None, wrap="repeat")
    clamp = Sampler(device, filter="nearest", mipmap=None, wrap="clamp")
    border = Sampler(device, filter="nearest", mipmap=None, wrap="border", border_color=(0.5, 0.5, 0.5, 0.5))
    assert run_fragment(device, outside, textures={"u_tex": (texture, repeat)})[0, 0, 0] == 0.25
    assert run_fragment(device, outside, textures={"u_tex": (texture, clamp)})[0, 0, 0] == 0.75
    assert run_fragment(device, outside, textures={"u_tex": (texture, border)})[0, 0, 0] == 0.5


SHADOW_LOOKUP = """
uniform sampler2DShadow u_depth;
uniform float u_ref;
layout(location = 0) out vec4 c;
void main() { c = vec4(texture(u_depth, vec3(gl_FragCoord.xy / 4.0, u_ref))); }
"""


def test_depth_texture_compare_mode_samples_as_a_shadow_map(device):
    target = RenderTarget(device, (4, 4), color=(), depth="depth24")
    target.clear(depth=0.5)
    depth = target.depth_texture
    np.testing.assert_allclose(target.read_depth(), 0.5, atol=1e-6)
    depth.set_sampling(compare="<=", mipmap=None, filter="nearest", wrap="clamp")
    nearer = run_fragment(device, SHADOW_LOOKUP, size=(4, 4), textures={"u_depth": depth}, params={"u_ref": 0.25})
    farther = run_fragment(device, SHADOW_LOOKUP, size=(4, 4), textures={"u_depth": depth}, params={"u_ref": 0.75})
    np.testing.assert_array_equal(nearer[..., 0], 1.0)  # 0.25 <= 0.5: lit
    np.testing.assert_array_equal(farther[..., 0], 0.0)  # 0.75 > 0.5: in shadow
    target.release()


ARRAY_LOOKUP = """
uniform sampler2DArray u_layers;
layout(location = 0) out vec4 c;
void main() { c = texture(u_layers, vec3(0.5, 0.5, floor(gl_FragCoord.x))); }
"""


def test_texture_array_layers_hold_their_own_data(device):
    data = RNG.normal(size=(5, 1, 1, 4)).astype(np.float32)
    layers = TextureArray.from_array(device, data)
    assert layers.layers == 5
    np.testing.assert_array_equal(layers.read(), data)
    out = run_fragment(device, ARRAY_LOOKUP, size=(5, 1), textures={"u_layers": layers})
    np.testing.assert_array_equal(out[0], data[:, 0, 0])
    layers.write(data * 2)
    np.testing.assert_array_equal(layers.read(), data * 2)
    layers.release()


def test_bad_texture_input_is_a_config_error(device):
    with pytest.raises(ConfigError, match="uint8"):
        Texture2D.from_array(device, np.zeros((2, 2, 4)), format="rgba8")
    with pytest.raises(ConfigError, match="channels"):
        Texture2D.from_array(device, np.zeros((2, 2, 5), np.uint8))
    with pytest.raises(ConfigError, match="cannot make a texture"):
        Texture2D.from_array(device, np.zeros((2, 2), np.int64))
    with pytest.raises(ConfigError, match="sRGB"):
        Texture2D.from_array(device, np.zeros((2, 2), np.uint8), srgb=True)
    with pytest.raises(ConfigError, match="outside"):
        Texture2D(device, (device.capabilities.max_texture_size + 1, 4))
    with pytest.raises(ConfigError, match="unknown texture format"):
        Texture2D(device, (4, 4), "rgb565")
    texture = Texture2D(device, (4, 4), "rgba8")
    with pytest.raises(ConfigError, match="4x4"):
        texture.write(np.zeros((2, 2, 4), np.uint8))
    with pytest.raises(ConfigError, match="mip level"):
        texture.read(3)
    with pytest.raises(ConfigError):
        SamplerState(wrap="mirror")
    with pytest.raises(ConfigError):
        texture.set_sampling(wrap="border")
    texture.release()


def test_wrap_can_differ_along_t(device):
    data = np.array([[[0.25] * 4, [0.75] * 4], [[0.5] * 4, [1.0] * 4]], dtype=np.float32)  # 2x2
    texture = Texture2D.from_array(device, data)
    outside = """
    uniform sampler2D u_tex; layout(location = 0) out vec4 c;
    void main() { c = texture(u_tex, vec2(1.25, 1.25)); }
    """
    mixed = Sampler(device, filter="nearest", mipmap=None, wrap="repeat", wrap_t="clamp")
    # s repeats to 0.25 (column 0); t clamps to the last row.
    assert run_fragment(device, outside, textures={"u_tex": (texture, mixed)})[0, 0, 0] == 0.5
    texture.set_sampling(filter="nearest", mipmap=None, wrap="clamp", wrap_t="repeat")
    assert run_fragment(device, outside, textures={"u_tex": texture})[0, 0, 0] == 0.75
    with pytest.raises(ConfigError):
        SamplerState(wrap="border", wrap_t="clamp")


VOLUME_LOOKUP = """
uniform sampler3D u_volume;
layout(location = 0) out vec4 c;
void main() { c = texture(u_volume, vec3(0.5, 0.5, (floor(gl_FragCoord.x) + 0.5) / 3.0)); }
"""


def test_a_3d_texture_holds_each_slice_and_is_sampled_by_depth(device):
    data = RNG.normal(size=(3, 1, 1, 4)).astype(np.float32)
    volume = Texture3D.from_array(device, data)
    assert volume.size == (1, 1, 3)
    np.testing.assert_array_equal(volume.read(), data)
    out = run_fragment(device, VOLUME_LOOKUP, size=(3, 1), textures={"u_volume": volume})
    np.testing.assert_allclose(out[0], data[:, 0, 0], atol=1e-6)
    volume.release()
    with pytest.raises(ConfigError, match="3D textures"):
        Texture3D(device, (2, 2, 2), "srgba8")


def test_images_are_decoded_by_io_and_a_bad_one_is_an_asset_error(tmp_path):
    """io.images.decode_image: PNG bytes and files to pixels (palette images as RGBA), anything else an
    AssetError naming where; scene textures decode through it on first use."""
    import io as bytes_io
    from PIL import Image
    from demoengine.errors import AssetError
    from demoengine.io.images import decode_image
    from demoengine.scene import Texture
    pixels = np.arange(48, dtype=np.uint8).reshape(4, 4, 3)
    buffer = bytes_io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="PNG")
    np.testing.assert_array_equal(decode_image(buffer.getvalue(), "here"), pixels)
    Image.fromarray(pixels).convert("P").save(tmp_path / "palette.png")
    assert decode_image(tmp_path / "palette.png", "here").shape == (4, 4, 4)
    with pytest.raises(AssetError, match="the image is not readable") as refused:
        decode_image(b"not an image", "texture 'x'")
    assert "texture 'x'" in str(refused.value)
    with pytest.raises(AssetError, match="does not exist"):
        decode_image(tmp_path / "missing.png", "here")
    np.testing.assert_array_equal(Texture(encoded=buffer.getvalue(), mime_type="image/png").image, pixels)
