"""Environments from files: latitude-longitude panoramas of linear radiance
in Radiance's RGBE format (``.hdr``, read by imagecodecs) or OpenEXR
(``.exr``, read by the OpenEXR project's own bindings): both in the
``hdr`` extra. ``load_environment`` also takes the procedural names."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import AssetError, DemoEngineError
from ..scene import Environment
from ..scene.environment import PROCEDURAL

#: Panorama files the loader reads, by suffix, and the module each needs.
READERS = {".hdr": "imagecodecs", ".exr": "OpenEXR"}


def _module(name: str):
    try:
        return __import__(name)
    except ImportError:
        raise DemoEngineError(f"reading this panorama needs {name}, which is not installed",
                              hint="pip install 'demoengine[hdr]'") from None


def read_panorama(path: str | Path) -> np.ndarray:
    """A panorama file's linear RGB as float32 (rows, columns, 3)."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise AssetError(f"{path.name}: environments are read from {' or '.join(READERS)} panoramas",
                         where=str(path), hint="convert the image to Radiance .hdr or OpenEXR, or use "
                                               + " or ".join(sorted(PROCEDURAL)))
    if not path.is_file():
        raise AssetError(f"environment file {path} does not exist or is not a file", where=str(path))
    module = _module(reader)
    try:
        if reader == "imagecodecs":
            image = module.rgbe_decode(path.read_bytes())
        else:
            with module.File(str(path), separate_channels=True) as exr:
                image = _exr_rgb({name: channel.pixels for name, channel in exr.channels().items()})
    except (KeyError, ValueError, RuntimeError, OSError) as exc:  # the readers' "malformed" (RgbeError: Runtime)
        raise AssetError(f"{path.name} is not a readable {path.suffix} panorama ({exc})", where=str(path)) from None
    image = np.asarray(image, dtype=np.float32)
    if image.ndim != 3 or image.shape[2] < 3 or image.shape[0] < 2 or image.shape[1] < 4:
        raise AssetError(f"{path.name} holds an image of shape {image.shape}, not an RGB panorama", where=str(path))
    if not np.all(np.isfinite(image[..., :3])):
        raise AssetError(f"{path.name} holds values that are not finite", where=str(path))
    return image[..., :3]


def _exr_rgb(channels: dict) -> np.ndarray:
    """An OpenEXR file's colour from its channels read one by one (the bindings' grouping orders a
    layer's by name, B G R): "R", "G", "B" (any "A" dropped), else the first layer's "name.R", ".G",
    ".B", else a grey "Y"."""
    prefixes = [""] + sorted({n[:-1] for n in channels if n.endswith(".R")})
    for prefix in prefixes:
        if all(prefix + c in channels for c in "RGB"):
            return np.stack([channels[prefix + c] for c in "RGB"], -1)
    if "Y" in channels:
        return np.repeat(np.asarray(channels["Y"])[..., None], 3, axis=-1)
    raise KeyError(f"no colour channels: it holds {', '.join(sorted(channels)) or 'none'}")


def load_environment(source: str | Path, *, size: int | None = None) -> Environment:
    """An environment by name (``"studio"``, ``"sky"``) or from a panorama
    file (:func:`read_panorama`; faces of ``size`` texels, by default a
    quarter of the panorama's width up to 512)."""
    text = str(source)
    if text in PROCEDURAL:
        return Environment.procedural(text, size or 128)
    image = read_panorama(source)
    return Environment.from_panorama(np.maximum(image, 0.0), size, name=Path(text).stem)
