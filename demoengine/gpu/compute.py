"""Compute programs: one GLSL compute stage from the shader library
(includes, defines, errors mapped back to files and lines), uniforms set by
name, textures and image levels bound, and dispatches followed by the
memory barrier their results need.

Compute shaders are OpenGL 4.3; a device without them raises
:class:`~demoengine.errors.DeviceError` naming what needs them.
"""

from __future__ import annotations

from typing import Mapping

import moderngl
import numpy as np

from ..errors import ConfigError, DeviceError, ParameterError
from .device import Device
from .gltypes import gl_type

#: Image formats a compute stage can read and write, by the engine's format name (= GLSL's qualifier).
IMAGE_FORMATS = ("rgba32f", "rgba16f", "rg32f", "rg16f", "r32f", "r16f", "rgba8", "rg8", "r8")


def require_compute(device: Device, what: str) -> None:
    """Refuse a device without compute shaders, saying what needed them."""
    if not device.capabilities.compute:
        found = "%d.%d" % device.capabilities.gl_version
        raise DeviceError(f"{what} needs compute shaders (OpenGL 4.3); this device offers OpenGL {found}",
                          hint="use a driver with OpenGL 4.3 or later (Mesa, NVIDIA and AMD on Linux have it)")


class ComputeProgram:
    """A compiled compute stage. ``set`` writes a uniform, ``bind_texture`` a
    sampler's texture, ``bind_image`` one level of a texture as an image
    unit; its uniform blocks read from the binding point every program shares
    for their name (``device.state.block_binding``), as a draw program's do;
    ``run`` dispatches work groups and waits for their writes to be visible
    to texture fetches and image loads that follow."""

    def __init__(self, device: Device, file: str, defines: Mapping[str, object] | None = None):
        require_compute(device, f"compute program {file!r}")
        from .program import UniformInfo, _UniformWriter, _describe_failure  # Program's checks and messages
        self.device = device
        self.label = file
        source = device.shaders.expand(file, defines)  # compiled through ProgramCache.compute, once a device
        try:
            self._program = device.gl.compute_shader(source.text)
        except moderngl.Error as exc:
            raise _describe_failure(str(exc), {"compute": source}, file) from None
        self._units: dict[str, int] = {}
        self._writers: dict[str, _UniformWriter] = {}
        for name in self._program:
            member = self._program[name]
            if isinstance(member, moderngl.UniformBlock):
                member.binding = device.state.block_binding(name)
            if not isinstance(member, moderngl.Uniform):
                continue
            kind = gl_type(member.gl_type).kind
            if kind == "sampler":
                member.value = len(self._units)
                self._units[name] = len(self._units)
            elif kind != "opaque":
                info = UniformInfo(name, gl_type(member.gl_type), member.array_length, member.location)
                self._writers[name] = _UniformWriter(self, info, member)

    def set(self, name: str, value) -> None:
        """Set uniform ``name``, its type and shape checked as :meth:`Program.set` checks them (an
        unknown name is an error)."""
        writer = self._writers.get(name)
        if writer is None:
            raise ParameterError(f"compute program has no active uniform {name!r}", where=self.label,
                                 hint="the compiler drops uniforms the shader does not use")
        writer(value)

    def has(self, name: str) -> bool:
        """Whether the compiled stage uses uniform ``name`` (the compiler drops the rest)."""
        return name in self._writers

    def bind_texture(self, name: str, texture) -> None:
        """Put ``texture`` on the unit of sampler uniform ``name``."""
        if name not in self._units:
            raise ParameterError(f"compute program has no active sampler {name!r}", where=self.label)
        self.device.state.bind_texture(self._units[name], texture, None)

    def bind_image(self, unit: int, texture, level: int = 0, *, read: bool = False, write: bool = True) -> None:
        """Bind mip ``level`` of ``texture`` (all its faces or layers) to image unit ``unit``."""
        if texture.format.name not in IMAGE_FORMATS:
            raise ConfigError(f"texture format {texture.format.name!r} cannot be an image",
                              hint=f"use one of {IMAGE_FORMATS}")
        texture.bind_image(unit, level, read=read, write=write)

    def run(self, x: int, y: int = 1, z: int = 1) -> None:
        """Dispatch (x, y, z) work groups, then make their writes visible."""
        self._program.run(int(x), int(y), int(z))
        self.device.gl.memory_barrier()

    def release(self) -> None:
        """Free the GPU program."""
        self._program.release()


def read_cube_level(texture, face: int, level: int) -> np.ndarray:
    """One face of one mip level of a float or unorm cube map, top row first,
    as float32 (N, N, 4): copied through a compute stage, since GL reads back
    only level 0 of a cube face."""
    if not 0 <= level < texture.levels:
        raise ConfigError(f"cube map {texture.label!r} has {texture.levels} levels, not {level + 1}")
    size = max(1, texture.size >> level)
    program = texture.device.programs.compute("gpu/read_cube_level.comp.glsl", {"IMAGE_FORMAT": texture.format.name})
    buffer = texture.device.gl.buffer(reserve=size * size * 16)
    try:
        program.bind_image(0, texture, level, read=True, write=False)
        buffer.bind_to_storage_buffer(0)
        program.set("u_face", int(face))
        program.set("u_size", int(size))
        program.run((size + 7) // 8, (size + 7) // 8)
        data = np.frombuffer(buffer.read(), dtype=np.float32).reshape(size, size, 4)
    finally:
        buffer.release()
    return data.copy()
