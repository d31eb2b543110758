"""Materials as data: a surface name, parameter values and textures.

The surface (declared in ``demoengine.surfaces``) says which parameters and
textures exist; a material only holds values, checked against that
declaration as they are set.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..errors import ConfigError
from ..params import COLOR_SPACES, TEXTURE_KINDS, Param
from ..surfaces import ALPHA_MODES, find_surface
from .versioned import TrackedValues, Versioned

WRAP_MODES = ("repeat", "clamp", "mirror")


class Texture(Versioned):
    """An image for a material: a NumPy array, a file, or encoded PNG or JPEG
    bytes (kept, so that saving writes them unchanged); files and bytes are
    decoded when first needed (``decoded`` gives pixels already decoded).

    ``kind`` is the slot kind it fills: ``"2d"`` (rows, columns[, channels]),
    ``"cube"`` (6, size, size[, channels]: faces +X, -X, +Y, -Y, +Z, -Z),
    ``"array"`` (layers, rows, columns[, channels]) or ``"3d"`` (depth, rows,
    columns[, channels], a lookup table); top row first. An encoded image of
    a layered kind holds its ``layers`` stacked from top to bottom.
    ``colorspace`` is ``"srgb"`` for colour (base colour, emissive) and
    ``"linear"`` for data (normals, roughness, occlusion)."""

    def __init__(self, image: np.ndarray | None = None, *, path: str | Path | None = None,
                 encoded: bytes | None = None, mime_type: str | None = None, colorspace: str = "srgb",
                 kind: str = "2d", layers: int | None = None, decoded: np.ndarray | None = None,
                 name: str = "", extras: dict | None = None):
        if sum(x is not None for x in (image, path, encoded)) != 1:
            raise ConfigError("a texture needs exactly one of an image array, a file path or encoded bytes")
        if colorspace not in COLOR_SPACES:
            raise ConfigError(f"texture colour space {colorspace!r} is not one of {COLOR_SPACES}")
        if kind not in TEXTURE_KINDS:
            raise ConfigError(f"texture kind {kind!r} is not one of {tuple(TEXTURE_KINDS)}", where=f"texture {name!r}")
        self.name = name
        self.colorspace = colorspace
        self.kind = kind
        self.extras = dict(extras or {})
        self.path = Path(path) if path is not None else None
        self.encoded = bytes(encoded) if encoded is not None else None
        self.mime_type = mime_type
        self._layers = 6 if kind == "cube" else layers
        if kind != "2d" and image is None and not self._layers:
            raise ConfigError(f"an encoded {kind} texture needs its layer count", where=f"texture {name!r}")
        self._image = None
        if image is not None or decoded is not None:
            self._image = self._checked(image if image is not None else decoded)

    @property
    def image(self) -> np.ndarray:
        """The pixels, decoding the file or bytes on first use."""
        if self._image is None:
            from ..io.images import decode_image  # io (this layer's neighbour) holds the image library
            source = self.encoded if self.encoded is not None else self.path
            self._image = self._checked(decode_image(source, f"texture {self.name!r}"))
        return self._image

    @image.setter
    def image(self, value: np.ndarray) -> None:
        self.path = self.encoded = self.mime_type = None
        self._image = self._checked(value)
        self.touch()

    @property
    def layers(self) -> int:
        """Layers (cube faces, array layers, volume slices); 1 for a 2D image."""
        return 1 if self.kind == "2d" else (self._layers or len(self.image))

    def stacked(self) -> np.ndarray:
        """The image with its layers stacked top to bottom (what a file stores)."""
        image = self.image
        return image if self.kind == "2d" else image.reshape(-1, *image.shape[2:])

    def _checked(self, image) -> np.ndarray:
        """The pixels as an array of this kind's shape; encoded layered images are unstacked."""
        image = np.asarray(image)
        where = f"texture {self.name!r}"
        if self.kind != "2d" and image.ndim in (2, 3) and self._layers and image.shape[0] % self._layers == 0:
            if self.path is not None or self.encoded is not None:
                image = image.reshape(self._layers, image.shape[0] // self._layers, *image.shape[1:])
        image_dims = 2 if self.kind == "2d" else 3
        if image.ndim not in (image_dims, image_dims + 1) or (image.ndim == image_dims + 1
                                                               and not 1 <= image.shape[-1] <= 4):
            raise ConfigError(f"a {self.kind} texture has shape {image.shape}, not "
                              f"({'layers, ' if image_dims == 3 else ''}rows, columns[, 1 to 4 channels])",
                              where=where)
        if self.kind == "cube" and (image.shape[0] != 6 or image.shape[1] != image.shape[2]):
            raise ConfigError(f"a cube texture needs 6 square faces, got shape {image.shape}", where=where)
        if image.dtype not in (np.uint8, np.float16, np.float32):
            raise ConfigError(f"texture pixels of type {image.dtype} are not uint8, float16 or float32", where=where)
        return image


@dataclass(frozen=True)
class TextureSampler:
    """How a material samples a texture, as glTF describes samplers:
    ``filter`` for magnification and within a level, ``mipmaps`` to
    minify through a mip chain, ``wrap_s`` / ``wrap_t`` from :data:`WRAP_MODES`."""

    filter: str = "linear"
    mipmaps: bool = True
    wrap_s: str = "repeat"
    wrap_t: str = "repeat"

    def __post_init__(self):
        if self.filter not in ("linear", "nearest"):
            raise ConfigError(f"texture filter {self.filter!r} is not linear or nearest")
        for wrap in (self.wrap_s, self.wrap_t):
            if wrap not in WRAP_MODES:
                raise ConfigError(f"texture wrap {wrap!r} is not one of {WRAP_MODES}")
        object.__setattr__(self, "_hash", hash((self.filter, self.mipmaps, self.wrap_s, self.wrap_t)))

    def __hash__(self) -> int:
        """The settings' hash, made once: the renderer looks its sampler objects up by it every draw."""
        return self._hash


@dataclass(frozen=True)
class TextureRef:
    """A texture as one material slot uses it: the sampler, the texture
    coordinate set, and a KHR_texture_transform (offset, rotation in radians,
    scale) applied to the coordinates."""

    texture: Texture
    sampler: TextureSampler = TextureSampler()
    texcoord: int = 0
    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0
    scale: tuple[float, float] = (1.0, 1.0)

    def uv_matrix(self) -> np.ndarray:
        """The 3x3 matrix KHR_texture_transform defines: T * R * S (read-only: made once, as the
        reference is immutable; every frame's parameter blocks read it)."""
        return self._uv_matrix

    @cached_property
    def _uv_matrix(self) -> np.ndarray:
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        translation = np.array([[1, 0, self.offset[0]], [0, 1, self.offset[1]], [0, 0, 1]])
        rotation = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
        scale = np.diag([self.scale[0], self.scale[1], 1.0])
        matrix = (translation @ rotation @ scale).astype(np.float32)
        matrix.flags.writeable = False
        return matrix


#: Declarations of the material's own animatable fields (its surface declares the rest).
MATERIAL_PARAMS = {"alpha_cutoff": Param("alpha_cutoff", "float", 0.5, range=(0.0, 1e6),
                                         doc="MASK: alpha below this is cut out"),
                   "point_size": Param("point_size", "float", 1.0, range=(1.0, 1024.0), unit="px",
                                       doc="how wide points primitives are drawn (glTF: 1 pixel; the device "
                                           "caps it, llvmpipe at 255)")}


class Material(Versioned):
    """A surface name, parameter values, textures by slot name, an alpha mode
    (``"opaque"``, ``"mask"`` with ``alpha_cutoff``, or ``"blend"``) and
    double-sidedness.

    ``params`` checks each value against the surface's declaration as it is
    set (when the surface is registered; otherwise when first drawn) and
    counts it as a change of values (``data_version``), as is
    ``alpha_cutoff``; the surface, textures, alpha mode and sidedness select
    shader permutations, so they count as changes of layout (``version``).
    ``cast_shadows`` None lets opaque and masked surfaces cast shadows and
    blended ones not; True makes a blended surface cast where its alpha
    reaches ``alpha_cutoff``; False casts none. ``point_size`` is the width
    in pixels its points primitives are drawn at.
    """

    def __init__(self, surface: str = "pbr", params: dict | None = None, textures: dict | None = None, *,
                 alpha_mode: str = "opaque", alpha_cutoff: float = 0.5, double_sided: bool = False,
                 cast_shadows: bool | None = None, point_size: float = 1.0, name: str = "",
                 extras: dict | None = None, extensions: dict | None = None):
        self.name = name
        self.extras = dict(extras or {})
        self.extensions = dict(extensions or {})  # ones the engine does not know, kept for saving
        self._surface = surface
        self._textures: dict[str, TextureRef] = {}
        self._params = TrackedValues(params, self, Material._check_param, Material.touch_data)
        self.alpha_cutoff = alpha_cutoff
        self.alpha_mode = alpha_mode
        self.double_sided = double_sided
        self.cast_shadows = cast_shadows
        self.point_size = point_size
        for slot, ref in (textures or {}).items():
            self.set_texture(slot, ref)

    def _check_param(self, name: str, value):
        declaration = find_surface(self._surface)
        if declaration is None:  # checked when first drawn, once the surface is registered
            return value
        return declaration.param(name).check(value, f"material {self.name!r}")

    @property
    def surface(self) -> str:
        """The registered name of the surface shader."""
        return self._surface

    @surface.setter
    def surface(self, name: str) -> None:
        self._surface = name
        self.touch()

    @property
    def params(self) -> TrackedValues:
        """Parameter values by name (the surface's defaults fill in the rest)."""
        return self._params

    @params.setter
    def params(self, values: dict) -> None:
        self._params = TrackedValues(values, self, Material._check_param, Material.touch_data)
        self.touch_data()

    @property
    def alpha_cutoff(self) -> float:
        """In the mask alpha mode, the alpha below which a pixel is cut out."""
        return self._alpha_cutoff

    @alpha_cutoff.setter
    def alpha_cutoff(self, value: float) -> None:
        self._alpha_cutoff = MATERIAL_PARAMS["alpha_cutoff"].check(value, f"material {self.name!r}")
        self.touch_data()

    @property
    def alpha_mode(self) -> str:
        """How alpha is used: opaque, mask (cut out below alpha_cutoff) or blend."""
        return self._alpha_mode

    @alpha_mode.setter
    def alpha_mode(self, mode: str) -> None:
        if mode not in ALPHA_MODES:
            raise ConfigError(f"alpha mode {mode!r} is not one of {ALPHA_MODES}", where=f"material {self.name!r}")
        self._alpha_mode = mode
        self.touch()

    @property
    def double_sided(self) -> bool:
        """Whether back faces are drawn (lit with the normal flipped)."""
        return self._double_sided

    @double_sided.setter
    def double_sided(self, value: bool) -> None:
        self._double_sided = bool(value)
        self.touch()

    @property
    def cast_shadows(self) -> bool | None:
        """Whether the surface casts shadows (None: by its alpha mode)."""
        return self._cast_shadows

    @cast_shadows.setter
    def cast_shadows(self, value: bool | None) -> None:
        self._cast_shadows = None if value is None else bool(value)
        self.touch()

    @property
    def point_size(self) -> float:
        """The width in pixels its points primitives are drawn at (pipeline state: a change of layout)."""
        return self._point_size

    @point_size.setter
    def point_size(self, value: float) -> None:
        self._point_size = MATERIAL_PARAMS["point_size"].check(value, f"material {self.name!r}")
        self.touch()

    @property
    def casts_shadows(self) -> bool:
        """Whether shadow passes draw the surface."""
        return self.alpha_mode != "blend" if self._cast_shadows is None else self._cast_shadows

    @property
    def textures(self) -> Mapping[str, TextureRef]:
        """Textures by slot name (read-only; change them with :meth:`set_texture`)."""
        return MappingProxyType(self._textures)

    def set_texture(self, slot: str, ref: "TextureRef | Texture | None") -> None:
        """Put a texture in a slot (a bare Texture gets the default sampler); None empties it."""
        if ref is None:
            self._textures.pop(slot, None)
        else:
            self._textures[slot] = ref if isinstance(ref, TextureRef) else TextureRef(ref)
        self.touch()
