"""The GPU mirror of scene data: vertex and index buffers per primitive,
vertex arrays per (program, primitive), textures and samplers.

Everything is made on first use, cached by the scene object's identity and
checked against its ``version``, and released once the scene object has
been garbage collected (a weakref finalizer queues it; :meth:`collect`
frees it on the GL thread at the start of the next frame).
"""

from __future__ import annotations

import warnings
import weakref
from dataclasses import dataclass

import numpy as np

from ..gpu import Buffer, Device, Sampler, SamplerState, Texture2D, VertexArray, VertexBinding
from ..scene import Primitive, Texture, TextureSampler
from .effects import RenderWarning

_NORMALIZED_WHEN_INTEGER = ("COLOR_", "TEXCOORD_", "WEIGHTS_")


def attribute_format(name: str, array: np.ndarray) -> tuple[np.ndarray, str]:
    """The data to upload for a vertex attribute and its moderngl format.
    glTF's integer colours, texture coordinates and weights are normalized
    (unsigned ones read as [0, 1] by the GPU, signed ones divided here);
    joints and custom integers stay integers; everything else is float32."""
    components = array.shape[1]
    normalized = name.startswith(_NORMALIZED_WHEN_INTEGER)
    if array.dtype in (np.uint8, np.uint16):
        code = "f" if normalized else "u"
        return np.ascontiguousarray(array), f"{components}{code}{array.dtype.itemsize}"
    if array.dtype.kind == "i" and normalized:
        return (np.maximum(array / np.iinfo(array.dtype).max, -1.0)).astype(np.float32), f"{components}f"
    if array.dtype.kind in "iu":
        return np.ascontiguousarray(array), f"{components}{array.dtype.kind}{array.dtype.itemsize}"
    return np.ascontiguousarray(array, dtype=np.float32), f"{components}f"


@dataclass
class MeshBuffers:
    """A primitive's vertex buffers (one per attribute) and index buffer."""

    bindings: list[VertexBinding]
    index_buffer: Buffer | None
    index_size: int

    def release(self) -> None:
        """Free the buffers."""
        for binding in self.bindings:
            binding.buffer.release()
        if self.index_buffer is not None:
            self.index_buffer.release()


def _shader_attribute(name: str) -> str:
    return "in_" + name.lower().lstrip("_")


class _Entry:
    __slots__ = ("ref", "version", "value")

    def __init__(self, obj, version, value):
        self.ref = weakref.ref(obj)
        self.version = version
        self.value = value


def _texture_pixels(texture: Texture) -> tuple[np.ndarray, bool]:
    """Pixels ready for upload and whether the GPU should decode sRGB: grey
    images widen to RGB(A), since sRGB formats have three or four channels."""
    image = np.asarray(texture.image)
    if image.ndim == 2:
        image = image[..., None]
    channels = image.shape[2]
    if channels == 1:
        image = np.repeat(image, 3, axis=2)
    elif channels == 2:
        image = np.concatenate([np.repeat(image[..., :1], 3, axis=2), image[..., 1:]], axis=2)
    srgb = texture.colorspace == "srgb"
    if srgb and image.dtype != np.uint8:
        warnings.warn(f"texture {texture.name!r} holds {image.dtype} data marked sRGB; only 8-bit images "
                      "are decoded from sRGB, so it is used as linear", RenderWarning, stacklevel=4)
        srgb = False
    return np.ascontiguousarray(image), srgb


class GpuResources:
    """Lazily made GPU objects for scene data, on one device."""

    def __init__(self, device: Device):
        self.device = device
        self._meshes: dict[int, _Entry] = {}
        self._textures: dict[int, _Entry] = {}
        self._vertex_arrays: dict[tuple[int, int], VertexArray] = {}
        self._samplers: dict[TextureSampler, Sampler] = {}
        self._dead: list[int] = []
        self._watched: dict[int, weakref.ref] = {}
        self._warned_mirror = False
        # Mesa's llvmpipe (22.3) blurs magnified textures when anisotropic
        # filtering is on, which real GPUs never do; use it on hardware only.
        caps = device.capabilities
        self.anisotropy = 1.0 if caps.is_software else min(8.0, caps.max_anisotropy or 1.0)
        self.unused_shadow_map = Texture2D(device, (1, 1), "depth24", data=np.ones((1, 1), np.float32),
                                           label="unused-shadow-map")
        self.unused_shadow_map.set_sampling(compare="<=", mipmap=None, wrap="clamp")

    # -- lookup -------------------------------------------------------------------
    def _current(self, table: dict, key: int, obj, drop) -> _Entry | None:
        """The entry for ``obj`` if it is up to date; a stale one is dropped."""
        entry = table.get(key)
        if entry is None:
            return None
        if entry.ref() is obj and entry.version == obj.version:
            return entry
        drop(key)
        return None

    def _store(self, table: dict, obj, value) -> None:
        key = id(obj)
        table[key] = _Entry(obj, obj.version, value)
        watched = self._watched.get(key)
        if watched is None or watched() is not obj:  # one finalizer per object, however often it changes
            self._watched[key] = weakref.ref(obj)
            weakref.finalize(obj, self._dead.append, key)

    def mesh(self, primitive: Primitive) -> MeshBuffers:
        """The primitive's buffers, uploaded on first use or after it changed."""
        entry = self._current(self._meshes, id(primitive), primitive, self._drop_mesh)
        if entry is not None:
            return entry.value
        bindings = []
        for name, array in primitive.attributes.items():
            data, fmt = attribute_format(name, array)
            bindings.append(VertexBinding(Buffer(self.device, data, label=f"{primitive.name}.{name}"),
                                          [(_shader_attribute(name), fmt)]))
        index = primitive.indices
        index_buffer = Buffer(self.device, index) if index is not None and len(index) else None
        buffers = MeshBuffers(bindings, index_buffer, index.dtype.itemsize if index is not None else 4)
        self._store(self._meshes, primitive, buffers)
        return buffers

    def vertex_array(self, program, primitive: Primitive) -> VertexArray:
        """A vertex array binding the primitive's (current) buffers to ``program``."""
        buffers = self.mesh(primitive)  # drops vertex arrays of stale buffers first
        key = (id(program), id(primitive))
        vertex_array = self._vertex_arrays.get(key)
        if vertex_array is None:
            vertex_array = VertexArray(self.device, program, buffers.bindings, buffers.index_buffer,
                                       buffers.index_size)
            self._vertex_arrays[key] = vertex_array
        return vertex_array

    def texture(self, texture: Texture) -> Texture2D:
        """The texture on the GPU with its full mip chain."""
        entry = self._current(self._textures, id(texture), texture, self._drop_texture)
        if entry is not None:
            return entry.value
        pixels, srgb = _texture_pixels(texture)
        gpu = Texture2D.from_array(self.device, pixels, srgb=srgb, mipmaps=True, label=texture.name)
        self._store(self._textures, texture, gpu)
        return gpu

    def sampler(self, settings: TextureSampler) -> Sampler:
        """A sampler object for glTF-style sampler settings (shared by value)."""
        sampler = self._samplers.get(settings)
        if sampler is None:
            wraps = []
            for wrap in (settings.wrap_s, settings.wrap_t):
                if wrap == "mirror":
                    if not self._warned_mirror:
                        warnings.warn("mirrored-repeat wrapping is not available through moderngl; "
                                      "those textures repeat instead", RenderWarning, stacklevel=3)
                        self._warned_mirror = True
                    wrap = "repeat"
                wraps.append(wrap)
            # Anisotropy only where it belongs, with trilinear filtering.
            trilinear = settings.mipmaps and settings.filter == "linear"
            state = SamplerState(filter=settings.filter, mipmap="linear" if settings.mipmaps else None,
                                 wrap=wraps[0], wrap_t=wraps[1], anisotropy=self.anisotropy if trilinear else 1.0)
            sampler = self._samplers[settings] = Sampler(self.device, state)
        return sampler

    # -- lifetime -----------------------------------------------------------------
    def counts(self) -> dict[str, int]:
        """How many meshes, vertex arrays, textures and samplers are on the GPU."""
        return {"meshes": len(self._meshes), "vertex_arrays": len(self._vertex_arrays),
                "textures": len(self._textures), "samplers": len(self._samplers)}

    def collect(self) -> int:
        """Release what belonged to scene objects that no longer exist; return how many."""
        dead, self._dead = self._dead, []
        released = 0
        for key in dead:
            # An id can be reused by a new object before this runs: check the weakref.
            if key in self._watched and self._watched[key]() is None:
                del self._watched[key]
            if key in self._meshes and self._meshes[key].ref() is None:
                self._drop_mesh(key)
                released += 1
            if key in self._textures and self._textures[key].ref() is None:
                self._drop_texture(key)
                released += 1
        return released

    def _drop_mesh(self, key: int) -> None:
        for vertex_array_key in [k for k in self._vertex_arrays if k[1] == key]:
            self._vertex_arrays.pop(vertex_array_key).release()
        self._meshes.pop(key).value.release()

    def _drop_texture(self, key: int) -> None:
        self._textures.pop(key).value.release()

    def release(self) -> None:
        """Free everything."""
        for vertex_array in self._vertex_arrays.values():
            vertex_array.release()
        self._vertex_arrays.clear()
        for table in (self._meshes, self._textures):
            for entry in table.values():
                entry.value.release()
            table.clear()
        for sampler in self._samplers.values():
            sampler.release()
        self._samplers.clear()
        self.unused_shadow_map.release()
