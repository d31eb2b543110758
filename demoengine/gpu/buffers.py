"""GPU buffers, and vertex arrays that bind them to a program's attributes by name."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Callable, Sequence

import moderngl
import numpy as np

from ..errors import ConfigError
from ..normalized import to_fractions
from .device import Device

_MODES = {
    "points": moderngl.POINTS, "lines": moderngl.LINES, "line_strip": moderngl.LINE_STRIP,
    "line_loop": moderngl.LINE_LOOP, "triangles": moderngl.TRIANGLES,
    "triangle_strip": moderngl.TRIANGLE_STRIP, "triangle_fan": moderngl.TRIANGLE_FAN,
    "patches": moderngl.PATCHES,
}
#: Primitive topologies by name (glTF's modes, and tessellation patches).
TOPOLOGIES = tuple(_MODES)

#: Scalar types of vertex data, their NumPy dtypes and moderngl's codes (read as integers).
_SCALARS = {"float32": (np.float32, "f"), "float16": (np.float16, "f2"), "int8": (np.int8, "i1"),
            "uint8": (np.uint8, "u1"), "int16": (np.int16, "i2"), "uint16": (np.uint16, "u2"),
            "int32": (np.int32, "i4"), "uint32": (np.uint32, "u4")}
# What GL can read as normalized floats through moderngl: only unsigned bytes.
_NORMALIZED = {"uint8": "f1"}


@dataclass(frozen=True)
class VertexFormat:
    """How one vertex attribute is stored: ``components`` (1 to 4) of
    ``scalar`` (``float32``, ``float16``, ``int8``, ``uint8``, ``int16``,
    ``uint16``, ``int32``, ``uint32``). Integers reach ``ivec``/``uvec``
    inputs as integers and ``vec`` inputs as their values (GL converts them:
    KHR_mesh_quantization's positions), unless ``normalized``, which reads
    unsigned bytes as fractions in [0, 1]. moderngl 5.13 normalizes no other
    type (its formats have only ``f1``; ``VertexArray.bind(normalize=True)``
    is refused), so :func:`vertex_data` divides those at upload."""

    components: int
    scalar: str = "float32"
    normalized: bool = False

    def __post_init__(self):
        if not 1 <= int(self.components) <= 4 or self.scalar not in _SCALARS:
            raise ConfigError(f"vertex format of {self.components} x {self.scalar!r} is not 1 to 4 of "
                              f"{tuple(_SCALARS)}")
        if self.normalized and self.scalar not in _NORMALIZED:
            raise ConfigError(f"normalized {self.scalar} vertex data cannot be read by this backend",
                              hint="convert it with vertex_data(), which gives float32")

    @property
    def nbytes(self) -> int:
        """Bytes of one vertex's value."""
        return self.components * np.dtype(_SCALARS[self.scalar][0]).itemsize

    def _code(self) -> str:
        code = _NORMALIZED[self.scalar] if self.normalized else _SCALARS[self.scalar][1]
        return f"{self.components}{code}"


def vertex_data(array: np.ndarray, *, normalized: bool = False) -> tuple[np.ndarray, VertexFormat]:
    """The data to upload for an attribute array (vertices, components) and
    its format: float64 becomes float32; integer data is kept as integers, or,
    with ``normalized``, read as floats (unsigned bytes by the GPU, other
    integers divided here: unsigned to [0, 1], signed to [-1, 1] as glTF
    and GL define it)."""
    array = np.asarray(array)
    components = 1 if array.ndim == 1 else array.shape[1]
    kind = array.dtype.kind
    if kind == "f":
        scalar = "float16" if array.dtype == np.float16 else "float32"
        return np.ascontiguousarray(array, dtype=_SCALARS[scalar][0]), VertexFormat(components, scalar)
    if kind not in "iu" or array.dtype.itemsize > 4:
        raise ConfigError(f"vertex data of type {array.dtype} is not a float or an integer of up to 32 bits")
    scalar = f"{'u' if kind == 'u' else ''}int{8 * array.dtype.itemsize}"
    if not normalized:
        return np.ascontiguousarray(array), VertexFormat(components, scalar)
    if scalar in _NORMALIZED:
        return np.ascontiguousarray(array), VertexFormat(components, scalar, normalized=True)
    return to_fractions(array, np.float64).astype(np.float32), VertexFormat(components)


def _as_bytes(data) -> memoryview:
    """The bytes of an array or bytes-like object, without copying contiguous data."""
    if isinstance(data, (bytes, bytearray, memoryview)):
        return memoryview(data).cast("B")
    return memoryview(np.ascontiguousarray(data)).cast("B")


class Buffer:
    """A block of GPU memory: vertices, indices, instance data or uniform blocks."""

    def __init__(self, device: Device, data=None, *, size: int | None = None,
                 dynamic: bool = False, label: str | None = None):
        if data is None and not size:
            raise ConfigError("a buffer needs data or a size in bytes")
        payload = _as_bytes(data) if data is not None else None
        if payload is not None and len(payload) == 0:
            raise ConfigError("a buffer cannot be empty", hint="give at least one element")
        self.device = device
        self.label = label or ""
        self._buffer = device.gl.buffer(payload, reserve=0 if payload else int(size), dynamic=dynamic)
        device.uploaded_bytes += len(payload) if payload is not None else 0

    @property
    def size(self) -> int:
        """Size in bytes."""
        return self._buffer.size

    def write(self, data, offset: int = 0) -> None:
        """Write an array or bytes at ``offset`` bytes; it must fit."""
        payload = _as_bytes(data)
        if offset < 0 or offset + len(payload) > self.size:
            raise ConfigError(f"writing {len(payload)} bytes at offset {offset} overruns a buffer "
                              f"of {self.size} bytes", hint="orphan() it to a larger size first")
        self._buffer.write(payload, offset=offset)
        self.device.uploaded_bytes += len(payload)

    def orphan(self, size: int | None = None) -> None:
        """Give the buffer fresh storage (of ``size`` bytes), so that rewriting it
        every frame does not wait for draws still reading the old contents."""
        self._buffer.orphan(size if size is not None else -1)

    def read(self) -> bytes:
        """The whole buffer's bytes."""
        return self._buffer.read()

    def read_array(self, dtype, shape: Sequence[int] | None = None) -> np.ndarray:
        """The buffer's contents viewed as a NumPy array."""
        array = np.frombuffer(self.read(), dtype=dtype)
        return array.reshape(shape) if shape is not None else array

    def bind_to_uniform_block(self, binding: int, offset: int = 0, size: int = -1) -> None:
        """Bind the buffer (or ``size`` bytes from ``offset``, a multiple of the
        device's uniform_buffer_offset_alignment) to a uniform-block binding point."""
        self._buffer.mglo.bind_to_uniform_block(binding, offset, size)

    def bind_to_storage_block(self, binding: int, offset: int = 0, size: int = -1) -> None:
        """Bind the buffer (or ``size`` bytes from ``offset``) to a shader-storage-block binding point
        (``layout(std430, binding = N) buffer``: OpenGL 4.3)."""
        self._buffer.bind_to_storage_buffer(binding, offset=offset, size=size)

    def uniform_block_binder(self) -> Callable[[int, int, int], None]:
        """``bind_to_uniform_block`` as a bare function of (binding, offset,
        size), for loops that rebind a range of this buffer once per draw."""
        return self._buffer.mglo.bind_to_uniform_block

    def release(self) -> None:
        """Free the GPU memory."""
        self._buffer.release()


@dataclass(frozen=True)
class VertexBinding:
    """A buffer and the attributes interleaved in it, in order, each as
    (attribute name, :class:`VertexFormat`); ``per_instance`` advances once
    per instance instead of once per vertex."""

    buffer: Buffer
    attributes: tuple[tuple[str, VertexFormat], ...]
    per_instance: bool = False

    def __init__(self, buffer: Buffer, attributes: Sequence[tuple[str, VertexFormat]], per_instance: bool = False):
        for name, fmt in attributes:
            if not isinstance(fmt, VertexFormat):
                raise ConfigError(f"vertex attribute {name!r} has format {fmt!r}, not a VertexFormat",
                                  hint="e.g. VertexFormat(3) for three floats, VertexFormat(4, 'uint8', True)")
        object.__setattr__(self, "buffer", buffer)
        object.__setattr__(self, "attributes", tuple((str(n), f) for n, f in attributes))
        object.__setattr__(self, "per_instance", per_instance)


@dataclass(eq=False)
class VertexArray:
    """Vertex buffers (and an optional index buffer) bound to one program.

    Attributes that a buffer holds but the program does not use (optimized
    away, or another pass's data) are skipped, so one set of mesh buffers
    serves every program that draws the mesh. An attribute the program reads
    that no buffer holds is an error. When the program is rebuilt from
    edited shaders, it binds the vertex array again (``bind``); draws
    prepared before then draw the old code, so their holders make them again.
    """

    device: Device
    program: "Program"
    bindings: Sequence[VertexBinding]
    index_buffer: Buffer | None = None
    index_size: int = 4
    _vao: object = field(init=False, repr=False)
    _render: object = field(init=False, repr=False)

    def __post_init__(self):
        self.bind()
        self.program._vertex_arrays.add(self)

    def bind(self) -> None:
        """Make the GL vertex array of the buffers for the program's current code."""
        active = self.program.attributes
        provided = {name for b in self.bindings for name, _ in b.attributes}
        missing = sorted(set(active) - provided - {n for n in active if n.startswith("gl_")})
        if missing:
            raise ConfigError(f"program {self.program.label!r} reads attributes {missing} that no "
                              "vertex buffer provides",
                              hint="add them to a VertexBinding, or remove them from the shader")
        content = []
        for binding in self.bindings:
            formats, names = [], []
            for name, fmt in binding.attributes:
                if name in active:
                    formats.append(fmt._code())
                    names.append(name)
                else:
                    formats.append(f"{fmt.nbytes}x")
            if not names:
                continue
            layout = " ".join(formats) + ("/i" if binding.per_instance else "")
            content.append((binding.buffer._buffer, layout, *names))
        index = self.index_buffer._buffer if self.index_buffer is not None else None
        self._vao = self.device.gl.vertex_array(self.program._program, content, index,
                                                  index_element_size=self.index_size)
        # Straight to moderngl's C object: draws are the hot path of every frame.
        self._render = self._vao.mglo.render

    def draw(self, mode: str = "triangles", *, count: int = -1, first: int = 0,
             instances: int = 1, patch_vertices: int | None = None) -> None:
        """Draw ``count`` vertices (or indices; -1: all) ``instances`` times."""
        try:
            gl_mode = _MODES[mode]
        except KeyError:
            raise ConfigError(f"draw mode {mode!r} is not one of {sorted(_MODES)}") from None
        if gl_mode == moderngl.PATCHES:
            if not patch_vertices:
                raise ConfigError("drawing patches needs patch_vertices")
            self.device.state.set_patch_vertices(int(patch_vertices))
        self._render(gl_mode, count, first, instances)

    def draw_indirect(self, commands: Buffer, mode: str = "triangles", *, count: int = -1, first: int = 0) -> None:
        """Draw the ``count`` commands (from the ``first``) of an indirect buffer in one multi-draw: five
        uint32 each, (count, instances, first index, base vertex, base instance) for indexed arrays."""
        gl_mode = _MODES.get(mode)
        if gl_mode is None or gl_mode == moderngl.PATCHES:
            raise ConfigError(f"cannot draw mode {mode!r} indirectly")
        self._vao.render_indirect(commands._buffer, gl_mode, count, first)

    def prepare(self, mode: str = "triangles", *, count: int = -1, first: int = 0) -> Callable[[int], None]:
        """A function of the instance count that draws with this mode, checked
        once here rather than at every draw (not for patches)."""
        gl_mode = _MODES.get(mode)
        if gl_mode is None or gl_mode == moderngl.PATCHES:
            raise ConfigError(f"cannot prepare draws of mode {mode!r}", hint="use draw() for patches")
        return partial(self._render, gl_mode, count, first)

    def release(self) -> None:
        """Free the vertex array object (the buffers stay)."""
        self._vao.release()
