"""Encoded images (PNG, JPEG, and what else Pillow reads) decoded to pixels: the one place the engine
calls an image library for a texture (scene textures decode their files and bytes through it)."""

from __future__ import annotations

import io

import numpy as np

from ..errors import AssetError


def decode_image(source, where: str) -> np.ndarray:
    """Decode an encoded image (a path or bytes) to (rows, columns[, channels]) uint8."""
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
