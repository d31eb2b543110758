"""Textures (2D, depth, 2D arrays, cube maps) and samplers.

Arrays go in and come out with the image's top row first, and a texture
coordinate's origin (0, 0) is the first texel uploaded, the top-left of the
image, as in glTF. Rendered images are the exception GL imposes: their row 0
is the bottom of the picture, so a render target's textures flip on read
(``RenderTarget.read`` and ``Texture2D.read`` both return top row first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .device import Device
from .formats import TextureFormat, convert_for_format, format_for_array, split_channels, texture_format

_FILTERS = ("linear", "nearest")
_MIPMAP_FILTERS = (None, "linear", "nearest")
_WRAPS = ("repeat", "clamp", "border")
_COMPARE = (None, "<=", "<", ">=", ">", "==", "!=", "0", "1")


@dataclass(frozen=True)
class SamplerState:
    """How a texture is filtered and addressed.

    ``filter`` applies within a level, ``mipmap`` between levels (None: level 0
    only); ``wrap`` is ``"repeat"``, ``"clamp"`` (to edge) or ``"border"``
    (``border_color`` outside [0, 1]), and ``wrap_t``, when given, overrides
    it along t (repeat or clamp); ``anisotropy`` from 1 (off) to the
    device's maximum; ``compare`` turns a depth texture into a shadow sampler
    (``texture(sampler2DShadow, vec3(uv, ref))`` returns ``ref <compare> depth``).
    """

    filter: str = "linear"
    mipmap: str | None = "linear"
    wrap: str = "repeat"
    wrap_t: str | None = None
    anisotropy: float = 1.0
    compare: str | None = None
    border_color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        for field, value, allowed in (("filter", self.filter, _FILTERS),
                                      ("mipmap", self.mipmap, _MIPMAP_FILTERS),
                                      ("wrap", self.wrap, _WRAPS),
                                      ("compare", self.compare, _COMPARE)):
            if value not in allowed:
                raise ConfigError(f"sampler {field} {value!r} is not one of {allowed}")
        if self.wrap_t not in (None, "repeat", "clamp") or (self.wrap_t and self.wrap == "border"):
            raise ConfigError(f"sampler wrap_t {self.wrap_t!r} must be repeat or clamp, with wrap repeat or clamp")
        if not 1.0 <= self.anisotropy <= 16.0:
            raise ConfigError(f"sampler anisotropy {self.anisotropy} is outside 1..16")

    def repeats(self) -> tuple[bool, bool]:
        """Whether s and t repeat (otherwise they clamp)."""
        return self.wrap == "repeat", (self.wrap_t or self.wrap) == "repeat"

    def gl_filter(self) -> tuple[int, int]:
        """(minification, magnification) GL filter enums."""
        linear = self.filter == "linear"
        mag = 0x2601 if linear else 0x2600  # GL_LINEAR, GL_NEAREST
        if self.mipmap is None:
            return mag, mag
        minify = {("linear", "linear"): 0x2703, ("linear", "nearest"): 0x2701,
                  ("nearest", "linear"): 0x2702, ("nearest", "nearest"): 0x2700}
        return minify[(self.filter, self.mipmap)], mag


class Sampler:
    """A GPU sampler object: one :class:`SamplerState` that any texture can be
    sampled with, overriding the texture's own parameters on its unit."""

    def __init__(self, device: Device, state: SamplerState | None = None, **fields):
        self.state = state if state is not None else SamplerState(**fields)
        s = self.state
        repeat_s, repeat_t = s.repeats()
        self._sampler = device.gl.sampler(
            repeat_x=repeat_s, repeat_y=repeat_t, repeat_z=repeat_s, filter=s.gl_filter(),
            anisotropy=min(s.anisotropy, device.capabilities.max_anisotropy or 1.0),
            compare_func=s.compare or "",
            border_color=s.border_color if s.wrap == "border" else None)

    def use(self, unit: int) -> None:
        """Bind to a texture unit."""
        self._sampler.use(unit)

    def release(self) -> None:
        """Free the GPU object."""
        self._sampler.release()


def _check_size(device: Device, size: tuple[int, ...], limit: int, what: str) -> None:
    if any(int(n) < 1 for n in size) or any(int(n) > limit for n in size):
        raise ConfigError(f"{what} size {tuple(size)} is outside 1..{limit} on this device",
                          hint="use a smaller image; the device's limit is in `demoengine info`")


class Texture:
    """What every texture kind shares: a format, a size, a label, sampling
    parameters of its own, binding and release.

    The label names the texture in errors and reprs; it is not given to GL
    (moderngl's label setter reports any earlier pending GL error as its own).
    """

    _tex = None
    _extent: tuple[int, ...] = (1,)  # the axes a mip chain halves

    def __init__(self, device: Device, fmt: TextureFormat, label: str | None):
        self.device = device
        self.format = fmt
        self.label = label or ""
        self.levels = 1

    def _uploaded(self, array: np.ndarray) -> bytes:
        """A checked array's bytes on their way to the GPU, counted in ``Device.uploaded_bytes``."""
        data = array.tobytes()
        self.device.uploaded_bytes += len(data)
        return data

    def set_sampling(self, state: SamplerState | None = None, **fields) -> None:
        """Set the texture's own filtering and wrapping (used when no sampler
        object is bound on its unit). Border colours need a :class:`Sampler`."""
        state = state if state is not None else SamplerState(**fields)
        if state.wrap == "border":
            raise ConfigError("a texture's own parameters have no border colour",
                              hint="use a Sampler for wrap='border'")
        if state.mipmap is not None and self.levels == 1:
            state = SamplerState(**{**state.__dict__, "mipmap": None})
        tex = self._tex
        tex.filter = state.gl_filter()
        if hasattr(tex, "repeat_x"):
            tex.repeat_x, tex.repeat_y = state.repeats()
        tex.anisotropy = min(state.anisotropy, self.device.capabilities.max_anisotropy or 1.0)
        if state.compare is not None or self.format.depth:
            tex.compare_func = state.compare or ""

    def build_mipmaps(self, levels: int | None = None) -> None:
        """Make the mip chain from level 0 (each level a 2x2 box filter of the
        one above, in linear space for sRGB formats): all of it, or its first
        ``levels`` levels (which a compute stage may then overwrite, as the
        prefiltered environment's roughness levels are)."""
        full = 1 + int(np.log2(max(self._extent)))
        count = full if levels is None else int(levels)
        if not 1 <= count <= full:
            raise ConfigError(f"{count} mip levels for a texture of {max(self._extent)} texels a side",
                              hint=f"give 1 to {full}")
        self._tex.build_mipmaps(0, count - 1)
        self.levels = count

    def bind_image(self, unit: int, level: int = 0, *, read: bool = False, write: bool = True) -> None:
        """Bind mip ``level`` (every face or layer of it) to image unit ``unit`` for a compute stage."""
        if not 0 <= level < self.levels:
            raise ConfigError(f"texture {self.label!r} has {self.levels} mip levels, not {level + 1}")
        self._tex.bind_to_image(unit, read=read, write=write, level=level)

    def use(self, unit: int) -> None:
        """Bind to a texture unit."""
        self._tex.use(unit)

    def release(self) -> None:
        """Free the GPU memory."""
        self.device.state.forget_texture(self)
        self._tex.release()


class Texture2D(Texture):
    """A 2D texture: colour in 8-bit, sRGB 8-bit, 16- and 32-bit float, or depth.

    ``samples > 0`` makes a multisampled texture, a render target's attachment
    that can be resolved but not sampled or read directly.
    """

    def __init__(self, device: Device, size: tuple[int, int], format: str = "rgba8", *,
                 data: np.ndarray | None = None, samples: int = 0, label: str | None = None,
                 sampling: SamplerState | None = None, flip_on_read: bool = False):
        fmt = texture_format(format)
        super().__init__(device, fmt, label)
        width, height = int(size[0]), int(size[1])
        _check_size(device, (width, height), device.capabilities.max_texture_size, "texture")
        if samples and samples != device.capabilities.usable_samples(samples):
            raise ConfigError(f"{samples} samples asked for: the device draws with a power of two up to "
                              f"{device.capabilities.max_samples}",
                              hint=f"use {device.capabilities.usable_samples(samples)}")
        self.size = self._extent = (width, height)
        self.samples = int(samples)
        self._flip_on_read = flip_on_read
        payload = None
        if data is not None:
            payload = self._uploaded(self._checked(data, 0))
        ctx = device.gl
        if fmt.depth:
            self._tex = ctx.depth_texture(self.size, payload, samples=self.samples)
        else:
            self._tex = ctx.texture(self.size, fmt.components, payload, samples=self.samples,
                                    dtype=fmt.dtype, internal_format=fmt.internal_format)
        if not self.samples:
            self.set_sampling(sampling or SamplerState(mipmap=None))

    @classmethod
    def from_array(cls, device: Device, array: np.ndarray, *, format: str | None = None,
                   srgb: bool = False, mipmaps: bool = False, label: str | None = None,
                   sampling: SamplerState | None = None) -> "Texture2D":
        """Upload an image array (rows, columns[, channels]), top row first.

        The format follows the dtype unless given: uint8 to 8-bit (``srgb=True``
        for colour textures that the GPU decodes to linear), float16 and
        float32 to float formats.
        """
        array = np.asarray(array)
        fmt = texture_format(format) if format else format_for_array(array, 2, srgb=srgb)
        (height, width), _ = split_channels(array, 2)
        texture = cls(device, (width, height), fmt.name, data=array, label=label)
        if mipmaps:
            texture.build_mipmaps()
        texture.set_sampling(sampling or SamplerState())
        return texture

    @property
    def width(self) -> int:
        """Columns of level 0."""
        return self.size[0]

    @property
    def height(self) -> int:
        """Rows of level 0."""
        return self.size[1]

    def level_size(self, level: int) -> tuple[int, int]:
        """(width, height) of a mip level."""
        return max(1, self.size[0] >> level), max(1, self.size[1] >> level)

    def write(self, array: np.ndarray) -> None:
        """Replace level 0 with an array of the texture's size and format."""
        self._tex.write(self._uploaded(self._checked(array, 0)))

    def write_region(self, array: np.ndarray, x: int = 0, y: int = 0) -> None:
        """Replace the block of level 0 from texel (``x``, ``y``) (rows numbered as ``write`` numbers
        them) with an array of the texture's format; it must fit. What a frame changes of a large
        texture, uploaded alone."""
        array = np.asarray(array)
        (height, width), _ = split_channels(array, 2)
        if x < 0 or y < 0 or x + width > self.size[0] or y + height > self.size[1]:
            raise ConfigError(f"a block of {width}x{height} texels at ({x}, {y}) overruns a "
                              f"{self.size[0]}x{self.size[1]} texture", hint="write a block inside the texture")
        self._tex.write(self._uploaded(self._checked(array, 0, (width, height))), viewport=(x, y, width, height))

    def read(self, level: int = 0) -> np.ndarray:
        """Level ``level`` as a writable array, top row first: shape (rows,
        columns) for one channel, (rows, columns, channels) otherwise. A
        rendered texture's rows come back as a reversed view, not a copy."""
        if self.samples:
            raise ConfigError("a multisampled texture cannot be read", hint="resolve it first")
        if not 0 <= level < self.levels:
            raise ConfigError(f"mip level {level} is outside 0..{self.levels - 1}")
        width, height = self.level_size(level)
        raw = np.empty((height, width, self.format.components), dtype=self.format.numpy)
        self._tex.read_into(raw, level=level)
        image = raw
        if self._flip_on_read:
            image = image[::-1]  # a view: the rows reversed without copying them
        return image[..., 0] if self.format.components == 1 else image

    def _checked(self, array: np.ndarray, level: int, expected: tuple[int, int] | None = None) -> np.ndarray:
        array = np.asarray(array)
        (height, width), _ = split_channels(array, 2)
        expected = expected or self.level_size(level)
        if (width, height) != expected:
            raise ConfigError(f"array of {width}x{height} texels for a {expected[0]}x{expected[1]} "
                              f"texture level {level}")
        return convert_for_format(array, self.format, 2)


class TextureArray(Texture):
    """A 2D texture array: ``layers`` images of one size and format, sampled
    with ``sampler2DArray`` at (u, v, layer). Morph targets live in these."""

    def __init__(self, device: Device, size: tuple[int, int], layers: int, format: str = "rgba32f", *,
                 data: np.ndarray | None = None, label: str | None = None):
        fmt = texture_format(format)
        if fmt.depth or fmt.srgb:
            raise ConfigError(f"format {fmt.name} is not available for texture arrays through moderngl",
                              hint="use a linear 8-bit or float format and decode in the shader")
        super().__init__(device, fmt, label)
        width, height = int(size[0]), int(size[1])
        _check_size(device, (width, height), device.capabilities.max_texture_size, "texture array")
        _check_size(device, (int(layers),), device.capabilities.max_array_layers, "texture array layer")
        self.size = self._extent = (width, height)
        self.layers = int(layers)
        payload = self._uploaded(self._checked(data)) if data is not None else None
        self._tex = device.gl.texture_array((width, height, self.layers), fmt.components, payload,
                                              dtype=fmt.dtype)
        self.set_sampling(SamplerState(mipmap=None))

    @classmethod
    def from_array(cls, device: Device, array: np.ndarray, *, format: str | None = None,
                   srgb: bool = False, mipmaps: bool = False, label: str | None = None) -> "TextureArray":
        """Upload (layers, rows, columns[, channels]) data, each layer top row first."""
        array = np.asarray(array)
        fmt = texture_format(format) if format else format_for_array(array, 3, srgb=srgb)
        (layers, height, width), _ = split_channels(array, 3)
        texture = cls(device, (width, height), layers, fmt.name, data=array, label=label)
        if mipmaps:
            texture.build_mipmaps()
            texture.set_sampling(SamplerState())
        return texture

    def write(self, array: np.ndarray) -> None:
        """Replace every layer with (layers, rows, columns[, channels]) data."""
        self._tex.write(self._uploaded(self._checked(array)))

    def read(self) -> np.ndarray:
        """All layers: (layers, rows, columns[, channels])."""
        raw = np.frombuffer(self._tex.read(), dtype=self.format.numpy)
        data = raw.reshape(self.layers, self.size[1], self.size[0], self.format.components)
        return np.ascontiguousarray(data[..., 0] if self.format.components == 1 else data)

    def _checked(self, array: np.ndarray) -> np.ndarray:
        array = np.asarray(array)
        (layers, height, width), _ = split_channels(array, 3)
        if (width, height, layers) != (*self.size, self.layers):
            raise ConfigError(f"array of {layers} layers of {width}x{height} for a texture array of "
                              f"{self.layers} layers of {self.size[0]}x{self.size[1]}")
        return convert_for_format(array, self.format, 3)


class Texture3D(Texture):
    """A volume texture (width, height, depth), sampled with ``sampler3D`` at
    (u, v, w): lookup tables of three variables live in these."""

    def __init__(self, device: Device, size: tuple[int, int, int], format: str = "rgba8", *,
                 data: np.ndarray | None = None, label: str | None = None):
        fmt = texture_format(format)
        if fmt.depth or fmt.srgb:
            raise ConfigError(f"format {fmt.name} is not available for 3D textures through moderngl",
                              hint="use a linear 8-bit or float format (decode sRGB data before upload)")
        super().__init__(device, fmt, label)
        width, height, depth = (int(n) for n in size)
        _check_size(device, (width, height, depth), device.capabilities.max_3d_texture_size, "3D texture")
        self.size = self._extent = (width, height, depth)
        payload = self._uploaded(self._checked(data)) if data is not None else None
        self._tex = device.gl.texture3d(self.size, fmt.components, payload, dtype=fmt.dtype)
        self.set_sampling(SamplerState(mipmap=None, wrap="clamp"))

    @classmethod
    def from_array(cls, device: Device, array: np.ndarray, *, format: str | None = None,
                   label: str | None = None) -> "Texture3D":
        """Upload (depth, rows, columns[, channels]) data, each slice top row first."""
        array = np.asarray(array)
        fmt = texture_format(format) if format else format_for_array(array, 3)
        (depth, height, width), _ = split_channels(array, 3)
        return cls(device, (width, height, depth), fmt.name, data=array, label=label)

    def read(self) -> np.ndarray:
        """All slices: (depth, rows, columns[, channels])."""
        raw = np.frombuffer(self._tex.read(), dtype=self.format.numpy)
        width, height, depth = self.size
        data = raw.reshape(depth, height, width, self.format.components)
        return np.ascontiguousarray(data[..., 0] if self.format.components == 1 else data)

    def _checked(self, array: np.ndarray) -> np.ndarray:
        array = np.asarray(array)
        (depth, height, width), _ = split_channels(array, 3)
        if (width, height, depth) != self.size:
            raise ConfigError(f"array of {width}x{height}x{depth} texels for a 3D texture of "
                              f"{self.size[0]}x{self.size[1]}x{self.size[2]}")
        return convert_for_format(array, self.format, 3)


#: Cube faces in GL's order (GL_TEXTURE_CUBE_MAP_POSITIVE_X + i).
CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


class TextureCube(Texture):
    """A cube map: six square faces in GL's order +X, -X, +Y, -Y, +Z, -Z, each
    an image with its top row first as GL's cube-map convention expects."""

    def __init__(self, device: Device, size: int, format: str = "rgba16f", *,
                 faces: np.ndarray | None = None, label: str | None = None):
        fmt = texture_format(format)
        if fmt.depth:
            raise ConfigError("depth cube maps are not supported yet; use a 2D depth texture")
        super().__init__(device, fmt, label)
        size = int(size)
        _check_size(device, (size,), device.capabilities.max_cube_map_size, "cube map face")
        self.size = size
        self._extent = (size,)
        payload = self._uploaded(self._checked(faces)) if faces is not None else None
        self._tex = device.gl.texture_cube((size, size), fmt.components, payload,
                                             dtype=fmt.dtype, internal_format=fmt.internal_format)
        self.set_sampling(SamplerState(mipmap=None, wrap="clamp"))

    @classmethod
    def from_faces(cls, device: Device, faces, *, format: str | None = None, srgb: bool = False,
                   mipmaps: bool = False, label: str | None = None) -> "TextureCube":
        """Make a cube map from six face images in the order +X, -X, +Y, -Y, +Z, -Z
        (a sequence, a (6, n, n[, c]) array, or a dict keyed by ``"+x"``...)."""
        if isinstance(faces, dict):
            missing = [f for f in CUBE_FACES if f not in faces]
            if missing:
                raise ConfigError(f"cube map faces {missing} are missing", hint=f"give all of {CUBE_FACES}")
            faces = [faces[f] for f in CUBE_FACES]
        stack = np.stack([np.asarray(f) for f in faces]) if not isinstance(faces, np.ndarray) else faces
        if stack.shape[0] != 6:
            raise ConfigError(f"a cube map needs 6 faces, got {stack.shape[0]}")
        fmt = texture_format(format) if format else format_for_array(stack, 3, srgb=srgb)
        (_, height, width), _ = split_channels(stack, 3)
        if width != height:
            raise ConfigError(f"cube map faces must be square, got {width}x{height}")
        texture = cls(device, width, fmt.name, faces=stack, label=label)
        if mipmaps:
            texture.build_mipmaps()
            texture.set_sampling(SamplerState(wrap="clamp"))
        return texture

    def read(self, face: int | str, level: int = 0) -> np.ndarray:
        """One face of mip ``level``, top row first; ``face`` is an index or
        ``"+x"``... Levels below the first come back as float32 RGBA, through
        a compute stage (:func:`~demoengine.gpu.compute.read_cube_level`)."""
        index = CUBE_FACES.index(face) if isinstance(face, str) else int(face)
        if level:
            from .compute import read_cube_level
            return read_cube_level(self, index, level)
        raw = np.frombuffer(self._tex.read(index), dtype=self.format.numpy)
        data = raw.reshape(self.size, self.size, self.format.components)
        return np.ascontiguousarray(data[..., 0] if self.format.components == 1 else data)

    def _checked(self, faces: np.ndarray) -> np.ndarray:
        faces = np.asarray(faces)
        (count, height, width), _ = split_channels(faces, 3)
        if (count, height, width) != (6, self.size, self.size):
            raise ConfigError(f"{count} faces of {width}x{height} for a cube map of 6 faces of "
                              f"{self.size}x{self.size}")
        return convert_for_format(faces, self.format, 3)
