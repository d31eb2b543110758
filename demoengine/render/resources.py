"""The GPU mirror of scene data, kept by the renderer beside the scene (as
three.js's WebGLProperties): vertex and index buffers keyed by the arrays
they hold, vertex arrays per (program, buffer set), textures of every slot
kind, samplers by value.

Buffers are keyed by the memory of their array, so primitives that share
arrays share one buffer (10,000 cubes of one box upload it once). A
primitive's new values of the same layout are written into its buffers in
place; a buffer and the vertex arrays using it are released once nothing
holds its array any more (a weakref finalizer queues it; :meth:`collect`
frees it on the GL thread at the start of the next frame).
"""

from __future__ import annotations

import warnings
import weakref
from dataclasses import dataclass, field

import numpy as np

from ..colorspace import srgb_decode
from ..errors import ConfigError
from ..gpu import (Buffer, Device, Sampler, SamplerState, Texture2D, Texture3D, TextureArray, TextureCube,
                   VertexArray, VertexBinding, vertex_data)
from ..scene import Primitive, Texture, TextureSampler
from .draws import array_memory


class RenderWarning(UserWarning):
    """Something in the scene cannot be drawn as asked; the warning says what is drawn instead."""


#: Vertices a row of the morph target texture holds.
MORPH_ROW = 4096
#: The most bytes one primitive's morph target texture may take (its NumPy staging copy as much again).
MORPH_TEXTURE_BYTES = 1 << 30


def morph_attributes(primitive: Primitive) -> tuple[str, ...]:
    """What a primitive's morph targets move, in the texture's layer order."""
    return tuple(name for name in ("POSITION", "NORMAL", "TANGENT") if any(name in t for t in primitive.targets))


def shader_attribute(name: str) -> str:
    """The vertex shader input that reads a glTF attribute (``TEXCOORD_0`` -> ``in_texcoord_0``)."""
    return "in_" + name.lower().lstrip("_")


@dataclass(eq=False)
class _BufferEntry:
    """One GPU buffer holding one array's data, and the primitives using it."""

    key: tuple
    buffer: Buffer
    owner: weakref.ref
    nbytes: int
    users: int = 0


@dataclass(eq=False)
class _PrimitiveState:
    """What the renderer uploaded for a primitive: its entries per attribute
    (with the attribute versions seen) and its index entry."""

    ref: weakref.ref
    layout_version: int
    data_version: int
    attributes: dict = field(default_factory=dict)  # name -> (entry, VertexFormat, attribute version)
    index: tuple | None = None  # (entry, index version)


class GpuResources:
    """Lazily made GPU objects for scene data, on one device."""

    def __init__(self, device: Device):
        self.device = device
        self._buffers: dict[tuple, _BufferEntry] = {}
        self._primitives: dict[int, _PrimitiveState] = {}
        self._vertex_arrays: dict[tuple, VertexArray] = {}
        self._textures: dict[int, tuple] = {}  # id -> (weakref, version, gpu texture)
        self._samplers: dict[TextureSampler, Sampler] = {}
        self._dead_owners: list[tuple] = []
        self._dead_primitives: list[int] = []
        self._dead_textures: list[int] = []
        self._morphs: dict[int, tuple] = {}  # id -> (weakref, version, texture array)
        self._dead_morphs: list[int] = []
        self._warned_mirror = False
        #: Counts the releases of buffers (and the vertex arrays that bound them).
        self.generation = 0
        # Mesa's llvmpipe (22.3) blurs magnified textures when anisotropic
        # filtering is on, which real GPUs never do; use it on hardware only.
        caps = device.capabilities
        self.anisotropy = 1.0 if caps.is_software else min(8.0, caps.max_anisotropy or 1.0)

    # -- geometry -------------------------------------------------------------------------
    def vertex_array(self, program, primitive: Primitive, *, indexed: bool = True) -> VertexArray:
        """A vertex array binding the primitive's (current) buffers to
        ``program``; ``indexed=False`` leaves out the indices, to draw every
        vertex once in order."""
        state = self._primitive_state(primitive)
        bindings = [VertexBinding(entry.buffer, [(shader_attribute(name), fmt)])
                    for name, (entry, fmt, _) in sorted(state.attributes.items())]
        index = state.index[0] if state.index is not None and indexed else None
        key = (id(program), tuple(id(b.buffer) for b in bindings), id(index.buffer) if index else None)
        vertex_array = self._vertex_arrays.get(key)
        if vertex_array is None:
            size = primitive.indices.dtype.itemsize if index is not None else 4
            vertex_array = VertexArray(self.device, program, bindings, index.buffer if index else None, size)
            self._vertex_arrays[key] = vertex_array
        return vertex_array

    def _primitive_state(self, primitive: Primitive) -> _PrimitiveState:
        """The primitive's uploaded buffers, brought up to date: a new layout
        binds new entries; new values of the same layout are written in place."""
        state = self._primitives.get(id(primitive))
        if state is not None and state.ref() is not primitive:
            self._drop_primitive(id(primitive))
            state = None
        if state is not None and state.layout_version != primitive.version:
            self._drop_primitive(id(primitive))
            state = None
        if state is None:
            state = _PrimitiveState(weakref.ref(primitive), primitive.version, primitive.data_version)
            for name, array in primitive.attributes.items():
                data, fmt = vertex_data(array, normalized=primitive.normalized(name))
                state.attributes[name] = (self._acquire(array, data), fmt, primitive.attribute_version(name))
            if primitive.indices is not None and len(primitive.indices):
                state.index = (self._acquire(primitive.indices, primitive.indices), primitive.index_version)
            self._primitives[id(primitive)] = state
            weakref.finalize(primitive, self._dead_primitives.append, id(primitive))
        elif state.data_version != primitive.data_version:
            state.data_version = primitive.data_version
            for name, array in primitive.attributes.items():
                entry, fmt, seen = state.attributes[name]
                if seen != primitive.attribute_version(name):
                    data, fmt = vertex_data(array, normalized=primitive.normalized(name))
                    state.attributes[name] = (self._update(entry, array, data), fmt, primitive.attribute_version(name))
            if state.index is not None and state.index[1] != primitive.index_version:
                state.index = (self._update(state.index[0], primitive.indices, primitive.indices),
                               primitive.index_version)
        return state

    def _acquire(self, array: np.ndarray, data: np.ndarray) -> _BufferEntry:
        """The entry for an array's memory, uploading ``data`` (its GPU form) on first use."""
        owner, key = array_memory(array)
        entry = self._buffers.get(key)
        if entry is None or entry.owner() is not owner:
            if entry is not None:  # the memory of a dead array, reused by a new one
                self._buffers.pop(key)
                if not entry.users:
                    self._release_entry(entry)
            entry = _BufferEntry(key, Buffer(self.device, data), weakref.ref(owner), data.nbytes)
            self._buffers[key] = entry
            weakref.finalize(owner, self._dead_owners.append, key)
        entry.users += 1
        return entry

    def _update(self, entry: _BufferEntry, array: np.ndarray, data: np.ndarray) -> _BufferEntry:
        """New values for a primitive's attribute: the same array edited in
        place, or a new array of the same layout. A buffer no other primitive
        uses is written in place; a shared one is left to its other users."""
        owner, key = array_memory(array)
        if key == entry.key and entry.owner() is owner:
            entry.buffer.write(data)  # edited in place: every user sees the same array
            return entry
        if key not in self._buffers and entry.users == 1 and entry.nbytes == data.nbytes:
            if self._buffers.get(entry.key) is entry:
                del self._buffers[entry.key]
            entry.key, entry.owner = key, weakref.ref(owner)
            self._buffers[key] = entry
            weakref.finalize(owner, self._dead_owners.append, key)
            entry.buffer.write(data)
            return entry
        self._unuse(entry)
        return self._acquire(array, data)

    def _unuse(self, entry: _BufferEntry) -> None:
        """A primitive let go of an entry: free it when nothing holds its array any more."""
        entry.users -= 1
        if entry.users == 0 and entry.owner() is None:
            self._release_entry(entry)

    # -- deformation ----------------------------------------------------------------------------
    def morph_targets(self, primitive: Primitive, node=None):
        """The primitive's morph target deltas as one float texture array:
        layer ``target * L + attribute`` holds one attribute's deltas
        (``morph_attributes``, L of them), a texel a vertex in rows of up to
        MORPH_ROW vertices. Refused beyond what the device holds, naming the
        ``node`` and mesh that draw it (or the primitive alone)."""
        cached = self._morphs.get(id(primitive))
        if cached is not None and cached[0]() is primitive and cached[1] == primitive.version:
            return cached[2]
        if cached is not None:
            self._morphs.pop(id(primitive))[2].release()
        attributes = morph_attributes(primitive)
        count, layers = primitive.vertex_count, len(primitive.targets) * len(attributes)
        width = min(count, MORPH_ROW)
        height = -(-count // width)
        caps = self.device.capabilities
        if layers * height * width * 12 > MORPH_TEXTURE_BYTES:
            raise ConfigError(f"{len(primitive.targets)} morph targets of {count} vertices need "
                              f"{layers * height * width * 12 / 2 ** 30:.1f} GiB of texture, more than the "
                              f"{MORPH_TEXTURE_BYTES / 2 ** 30:g} GiB the renderer gives one primitive's targets",
                              where=_drawn_at(primitive, node), hint="fewer targets, or split the mesh")
        if layers > caps.max_array_layers or height > caps.max_texture_size:
            raise ConfigError(f"{len(primitive.targets)} morph targets of {count} vertices need {layers} layers "
                              f"of {width}x{height} texels; the device holds {caps.max_array_layers} layers of "
                              f"{caps.max_texture_size} rows", where=_drawn_at(primitive, node),
                              hint=f"at most {caps.max_array_layers // max(1, len(attributes))} targets here")
        data = np.zeros((layers, height * width, 3), dtype=np.float32)
        for t, target in enumerate(primitive.targets):
            for a, name in enumerate(attributes):
                if name in target:
                    data[t * len(attributes) + a, :count] = target[name]
        texture = TextureArray.from_array(self.device, data.reshape(layers, height, width, 3),
                                          label=f"{primitive.name}.targets")
        self._morphs[id(primitive)] = (weakref.ref(primitive), primitive.version, texture)
        weakref.finalize(primitive, self._dead_morphs.append, id(primitive))
        return texture

    # -- textures and samplers ------------------------------------------------------------------
    def texture(self, texture: Texture):
        """The texture on the GPU in its slot kind (2D, cube, array, 3D), with mip chains
        for 2D and cube images."""
        cached = self._textures.get(id(texture))
        if cached is not None and cached[0]() is texture and cached[1] == texture.version:
            return cached[2]
        if cached is not None:
            self._drop_texture(id(texture))
        gpu = self._upload(texture)
        self._textures[id(texture)] = (weakref.ref(texture), texture.version, gpu)
        weakref.finalize(texture, self._dead_textures.append, id(texture))
        return gpu

    def _upload(self, texture: Texture):
        pixels = np.asarray(texture.image)
        srgb = texture.colorspace == "srgb"
        if srgb and pixels.dtype != np.uint8:
            warnings.warn(f"texture {texture.name!r} holds {pixels.dtype} data marked sRGB; only 8-bit images "
                          "are decoded from sRGB, so it is used as linear", RenderWarning, stacklevel=4)
            srgb = False
        if texture.kind in ("2d", "cube"):
            pixels = _widen_for_srgb(pixels, 2 if texture.kind == "2d" else 3)
            if texture.kind == "2d":
                return Texture2D.from_array(self.device, pixels, srgb=srgb, mipmaps=True, label=texture.name)
            return TextureCube.from_faces(self.device, pixels, srgb=srgb, mipmaps=True, label=texture.name)
        if srgb:  # arrays and volumes have no sRGB formats here: decode on the CPU
            linear = srgb_decode(pixels / 255.0)
            if linear.ndim == 4 and linear.shape[-1] in (2, 4):
                linear[..., -1] = pixels[..., -1] / 255.0  # alpha is linear
            pixels = linear.astype(np.float16)
        if texture.kind == "array":
            return TextureArray.from_array(self.device, pixels, label=texture.name)
        return Texture3D.from_array(self.device, pixels, label=texture.name)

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

    # -- lifetime -------------------------------------------------------------------------------
    def counts(self) -> dict[str, int]:
        """How many buffers, vertex arrays, textures and samplers are on the GPU, and the bytes of the
        vertex and index buffers (``buffer_bytes``)."""
        return {"buffers": len(self._buffers), "buffer_bytes": sum(e.nbytes for e in self._buffers.values()),
                "vertex_arrays": len(self._vertex_arrays),
                "textures": len(self._textures), "morph_targets": len(self._morphs), "samplers": len(self._samplers)}

    def collect(self) -> int:
        """Release what belonged to scene data that no longer exists; return how many."""
        released = 0
        primitives, self._dead_primitives = self._dead_primitives, []
        for key in primitives:
            state = self._primitives.get(key)
            if state is not None and state.ref() is None:
                self._drop_primitive(key)
        owners, self._dead_owners = self._dead_owners, []
        for key in owners:
            entry = self._buffers.get(key)
            # An entry still in use belongs to a primitive that moved to new values; its next
            # upload reuses the buffer, or lets go of it.
            if entry is not None and entry.owner() is None and entry.users == 0:
                self._release_entry(entry)
                released += 1
        textures, self._dead_textures = self._dead_textures, []
        for key in textures:
            cached = self._textures.get(key)
            if cached is not None and cached[0]() is None:
                self._drop_texture(key)
                released += 1
        morphs, self._dead_morphs = self._dead_morphs, []
        for key in morphs:
            cached = self._morphs.get(key)
            if cached is not None and cached[0]() is None:
                self._morphs.pop(key)[2].release()
                released += 1
        return released

    def _drop_primitive(self, key: int) -> None:
        state = self._primitives.pop(key)
        entries = [entry for entry, _, _ in state.attributes.values()]
        if state.index is not None:
            entries.append(state.index[0])
        for entry in entries:
            self._unuse(entry)

    def _release_entry(self, entry: _BufferEntry) -> None:
        """Free a buffer and every vertex array that binds it."""
        if self._buffers.get(entry.key) is entry:
            del self._buffers[entry.key]
        self.generation += 1
        buffer_id = id(entry.buffer)
        for key in [k for k in self._vertex_arrays if buffer_id in k[1] or k[2] == buffer_id]:
            self._vertex_arrays.pop(key).release()
        entry.buffer.release()

    def _drop_texture(self, key: int) -> None:
        self._textures.pop(key)[2].release()

    def release(self) -> None:
        """Free everything."""
        for vertex_array in self._vertex_arrays.values():
            vertex_array.release()
        self._vertex_arrays.clear()
        for entry in self._buffers.values():
            entry.buffer.release()
        self._buffers.clear()
        self._primitives.clear()
        for table in (self._textures, self._morphs):
            for _, _, texture in table.values():
                texture.release()
            table.clear()
        for sampler in self._samplers.values():
            sampler.release()
        self._samplers.clear()


def _widen_for_srgb(image: np.ndarray, image_dims: int) -> np.ndarray:
    """Grey images widened to RGB(A), since sRGB formats have three or four channels."""
    if image.ndim == image_dims:
        image = image[..., None]
    channels = image.shape[-1]
    if channels == 1:
        image = np.repeat(image, 3, axis=-1)
    elif channels == 2:
        image = np.concatenate([np.repeat(image[..., :1], 3, axis=-1), image[..., 1:]], axis=-1)
    return np.ascontiguousarray(image)


def _drawn_at(primitive: Primitive, node) -> str:
    """Where a primitive is drawn, for a message: its node, mesh and index there, or its name."""
    if node is None or node.mesh is None or primitive not in node.mesh.primitives:
        return f"primitive {primitive.name!r}"
    return f"node {node.name!r}, mesh {node.mesh.name!r} primitive {node.mesh.primitives.index(primitive)}"
