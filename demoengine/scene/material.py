"""Materials as data: an effect name, parameter values and textures.

The effect (declared in ``demoengine.render.effects``) says which parameters
and textures exist; a material only holds values. Parameters can be changed
at any time (they are read every draw, so animation just sets them);
changing the effect, the textures or the alpha mode bumps ``version``,
because that can select another shader permutation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import AssetError, ConfigError
from .versioned import Versioned

ALPHA_MODES = ("opaque", "mask", "blend")
COLOR_SPACES = ("srgb", "linear")
WRAP_MODES = ("repeat", "clamp", "mirror")


def decode_image(source, where: str) -> np.ndarray:
    """Decode an encoded image (a path or bytes) to (rows, columns[, channels]) uint8."""
    import io
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(io.BytesIO(source) if isinstance(source, (bytes, bytearray)) else source) as picture:
            if picture.mode not in ("L", "LA", "RGB", "RGBA"):
                picture = picture.convert("RGBA")
            return np.asarray(picture)
    except FileNotFoundError:
        raise AssetError(f"texture file {source} does not exist", where=where,
                         hint="check the path, relative to the scene file") from None
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError) as exc:
        raise AssetError(f"the image is not readable ({exc})", where=where) from None


class Texture(Versioned):
    """An image for a material: a NumPy array (rows, columns[, channels]),
    top row first; a file; or encoded PNG or JPEG bytes (kept, so that saving
    writes them unchanged). Files and bytes are decoded when first needed.
    ``colorspace`` is ``"srgb"`` for colour (base colour, emissive) and
    ``"linear"`` for data (normals, roughness, occlusion)."""

    def __init__(self, image: np.ndarray | None = None, *, path: str | Path | None = None,
                 encoded: bytes | None = None, mime_type: str | None = None, colorspace: str = "srgb",
                 name: str = "", extras: dict | None = None):
        if sum(x is not None for x in (image, path, encoded)) != 1:
            raise ConfigError("a texture needs exactly one of an image array, a file path or encoded bytes")
        if colorspace not in COLOR_SPACES:
            raise ConfigError(f"texture colour space {colorspace!r} is not one of {COLOR_SPACES}")
        self.name = name
        self.colorspace = colorspace
        self.extras = dict(extras or {})
        self.path = Path(path) if path is not None else None
        self.encoded = bytes(encoded) if encoded is not None else None
        self.mime_type = mime_type
        self._image = None if image is None else np.asarray(image)

    @property
    def image(self) -> np.ndarray:
        """The pixels, decoding the file or bytes on first use."""
        if self._image is None:
            source = self.encoded if self.encoded is not None else self.path
            self._image = decode_image(source, f"texture {self.name!r}")
        return self._image

    @image.setter
    def image(self, value: np.ndarray) -> None:
        self._image = np.asarray(value)
        self.path = self.encoded = self.mime_type = None
        self.touch()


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
        """The 3x3 matrix KHR_texture_transform defines: T * R * S."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        translation = np.array([[1, 0, self.offset[0]], [0, 1, self.offset[1]], [0, 0, 1]])
        rotation = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])
        scale = np.diag([self.scale[0], self.scale[1], 1.0])
        return (translation @ rotation @ scale).astype(np.float32)


class Material(Versioned):
    """An effect name, parameter values, textures by slot name, an alpha mode
    (``"opaque"``, ``"mask"`` with ``alpha_cutoff``, or ``"blend"``) and
    double-sidedness."""

    def __init__(self, effect: str = "pbr", params: dict | None = None, textures: dict | None = None, *,
                 alpha_mode: str = "opaque", alpha_cutoff: float = 0.5, double_sided: bool = False,
                 name: str = "", extras: dict | None = None, extensions: dict | None = None):
        self.name = name
        self.params = dict(params or {})
        self.extras = dict(extras or {})
        self.extensions = dict(extensions or {})  # ones the engine does not know, kept for saving
        self._textures: dict[str, TextureRef] = {}
        self._effect = effect
        self.alpha_cutoff = float(alpha_cutoff)
        self.alpha_mode = alpha_mode
        self.double_sided = double_sided
        for slot, ref in (textures or {}).items():
            self.set_texture(slot, ref)

    @property
    def effect(self) -> str:
        """The effect's registered name."""
        return self._effect

    @effect.setter
    def effect(self, name: str) -> None:
        self._effect = name
        self.touch()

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
    def textures(self) -> dict[str, TextureRef]:
        """Textures by slot name (a copy of the mapping)."""
        return dict(self._textures)

    def set_texture(self, slot: str, ref: "TextureRef | Texture | None") -> None:
        """Put a texture in a slot (a bare Texture gets the default sampler); None empties it."""
        if ref is None:
            self._textures.pop(slot, None)
        else:
            self._textures[slot] = ref if isinstance(ref, TextureRef) else TextureRef(ref)
        self.touch()
