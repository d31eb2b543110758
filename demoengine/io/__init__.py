"""Scene files: glTF 2.0 read and written (.gltf and .glb) with the engine's
DEMOENGINE_ extensions, safe against hostile files; USD (.usd, .usda, .usdc,
.usdz) through Pixar's library (the ``usd`` extra); converters from other
formats in :mod:`demoengine.io.convert` (the ``convert`` extra).

    scene = load("model.glb")          # the default scene
    save(scene, "copy.gltf")           # JSON + copy.bin beside it
    save(scene, "copy.usda")           # USD
"""

from __future__ import annotations

from pathlib import Path

from ..scene import Scene
from .extensions import AssetWarning
from .asset import Asset
from .environment import load_environment, read_panorama
from .formats import FileFormat, file_formats, format_of, register_format
from .gltf_read import read_asset as read_gltf
from .gltf_write import save as save_gltf
from .options import DEFAULT_MAX_BYTES, LoadOptions
from .usd_read import USD_FORMATS


def read_asset(source: str | Path | bytes, options: LoadOptions = LoadOptions()) -> Asset:
    """Everything a scene file holds: the bytes of a .glb or .gltf, or a file of a format its suffix
    names (io/formats.py's registry: glTF, USD)."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        return read_gltf(source, options)
    return format_of(source).read(source, options)


def save(content: Scene | Asset, path: str | Path, *, embed: bool = False) -> Path:
    """Write a scene (or, for glTF, every scene of an asset) to ``path``; the suffix picks the format
    (io/formats.py: glTF's .glb, .gltf, where ``embed`` puts a .gltf's buffer inside it; USD's .usd,
    .usda, .usdc, .usdz)."""
    return format_of(path, writing=True).write(content, path, embed)


def load(path: str | Path, options: LoadOptions = LoadOptions(), *, scene: int | None = None) -> Scene:
    """Read a .gltf, .glb or USD file and return its default scene (or scene ``scene``); a file that
    holds no scene (a library of meshes) gives one that shows every mesh, side by side, as ``render``
    draws it (``Asset.library_scene``)."""
    asset = read_asset(path, options)
    if scene is None:
        return asset.scene if asset.scenes else asset.library_scene()
    if not 0 <= scene < len(asset.scenes):
        from ..errors import AssetError
        raise AssetError(f"scene {scene} does not exist; the file has {len(asset.scenes)}", where=str(path))
    return asset.scenes[scene]


__all__ = ["Asset", "AssetWarning", "DEFAULT_MAX_BYTES", "FileFormat", "LoadOptions", "USD_FORMATS",
           "file_formats", "format_of", "load", "load_environment", "read_asset", "read_gltf", "read_panorama",
           "register_format", "save", "save_gltf"]
