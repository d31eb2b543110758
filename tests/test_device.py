"""Device creation, capabilities, and clear errors when no context can be made."""

from __future__ import annotations

import moderngl
import numpy as np
import pytest

from demoengine.errors import ConfigError, DeviceError
from demoengine.gpu import Device


def test_capabilities_describe_the_context(device):
    caps = device.capabilities
    assert caps.gl_version >= (4, 1)
    assert caps.renderer
    assert caps.max_texture_size >= 4096
    assert caps.max_samples >= 1
    assert caps.tessellation == (caps.gl_version >= (4, 0))
    info = caps.as_dict()
    assert info["gl_version"] == "%d.%d" % caps.gl_version
    assert set(info) >= {"renderer", "max_texture_size", "max_samples", "tessellation", "software"}


def test_missing_egl_library_names_the_package_to_install():
    with pytest.raises(DeviceError) as info:
        Device.headless(egl_library="libEGL-not-installed.so.1")
    message = str(info.value)
    assert "libEGL-not-installed.so.1" in message and "libegl1" in message


def test_missing_gl_library_is_a_device_error():
    with pytest.raises(DeviceError, match="libgl1-mesa-dri"):
        Device.headless(gl_library="libGL-not-installed.so.1")


def test_a_version_the_driver_lacks_is_a_device_error():
    with pytest.raises(DeviceError) as info:
        Device.headless(min_version=(9, 9))
    assert "9.9" in str(info.value) and "offers OpenGL" in str(info.value)


def test_wrap_uses_a_context_made_elsewhere_and_leaves_it_alive():
    ctx = moderngl.create_context(standalone=True, backend="egl", require=410)
    device = Device.wrap(ctx)
    assert device.capabilities.gl_version >= (4, 1)
    device.release()
    assert ctx.version_code >= 410  # still usable: the device did not own it
    ctx.release()
    with pytest.raises(DeviceError, match="moderngl.Context"):
        Device.wrap(object())


def test_headless_device_as_a_context_manager_releases():
    with Device.headless() as device:
        device.programs.get(vertex="fullscreen.vert.glsl", fragment="constant.frag.glsl")
        assert len(device.programs) == 1 and not device.released
    assert device.released and len(device.programs) == 0  # its programs went with it
    device.release()  # a second release is harmless
    assert device.released


def test_two_devices_on_one_thread_switch_with_make_current(device):
    from demoengine.gpu import RenderTarget
    other = Device.headless()
    target = RenderTarget(other, (2, 2), depth=None)
    target.clear(color=(0.0, 1.0, 0.0, 1.0))
    device.make_current()
    own = RenderTarget(device, (2, 2), depth=None)
    own.clear(color=(1.0, 0.0, 0.0, 1.0))
    assert own.read()[0, 0].tolist() == [255, 0, 0, 255]
    own.release()
    other.make_current()
    assert target.read()[0, 0].tolist() == [0, 255, 0, 255]
    target.release()
    other.release()
    device.make_current()


def test_a_buffer_binds_itself_as_a_storage_block(device):
    """A compute stage doubling the numbers of a storage block, bound whole and from an offset; it
    has the uniforms it uses, not those the compiler dropped."""
    from demoengine.gpu import Buffer
    from demoengine.gpu.compute import ComputeProgram
    device.shaders.add_source("tests/double.comp.glsl", "#version 430 core\nlayout(local_size_x = 4) in;\n"
                              "layout(std430, binding = 3) buffer Numbers { float numbers[]; };\n"
                              "uniform float u_factor;\nuniform float u_unused;\n"
                              "void main() { numbers[gl_GlobalInvocationID.x] *= u_factor; }\n")
    program = ComputeProgram(device, "tests/double.comp.glsl")
    assert program.has("u_factor") and not program.has("u_unused") and not program.has("u_nothing")
    program.set("u_factor", 2.0)
    buffer = Buffer(device, np.arange(128, dtype=np.float32))
    try:
        buffer.bind_to_storage_block(3)
        program.run(2)  # the first 8
        buffer.bind_to_storage_block(3, offset=256, size=16)  # numbers 64..67 (256: a multiple of any alignment)
        program.run(1)
        expected = np.arange(128, dtype=np.float32)
        expected[:8] *= 2
        expected[64:68] *= 2
        np.testing.assert_array_equal(buffer.read_array(np.float32), expected)
    finally:
        buffer.release()
        program.release()


def test_the_device_counts_the_bytes_written_to_buffers_and_textures(device):
    """Buffers made with data and written, textures made with data and written whole or in a block:
    every byte once, the block where it was put; a buffer reserved empty, or orphaned, uploads nothing."""
    from demoengine.gpu import Buffer, Texture2D
    before = device.uploaded_bytes
    buffer = Buffer(device, np.zeros(64, np.float32))  # 256
    buffer.write(np.ones(16, np.float32), offset=64)  # 64
    reserved = Buffer(device, size=1024)
    reserved.orphan()
    texture = Texture2D.from_array(device, np.zeros((8, 4, 4), np.uint8))  # 128
    texture.write(np.full((8, 4, 4), 7, np.uint8))  # 128
    texture.write_region(np.full((2, 3, 4), 9, np.uint8), 1, 5)  # 24
    try:
        assert device.uploaded_bytes - before == 256 + 64 + 128 + 128 + 24
        expected = np.full((8, 4, 4), 7, np.uint8)
        expected[5:7, 1:4] = 9
        np.testing.assert_array_equal(texture.read(), expected)
        with pytest.raises(ConfigError, match="overruns"):
            texture.write_region(np.zeros((2, 3, 4), np.uint8), 2, 5)
    finally:
        for resource in (buffer, reserved, texture):
            resource.release()
