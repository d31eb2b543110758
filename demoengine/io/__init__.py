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
from .extensions import SUPPORTED, AssetWarning
from .asset import Asset
from .environment import load_environment, read_panorama
from .gltf_read import read_asset as read_gltf
from .gltf_write import save as save_gltf
from .options import DEFAULT_MAX_BYTES, LoadOptions
from .usd_read import USD_FORMATS


def _is_usd(source) -> bool:
    return isinstance(source, (str, Path)) and Path(source).suffix.lower() in USD_FORMATS


def read_asset(source: str | Path | bytes, options: LoadOptions = LoadOptions()) -> Asset:
    """Everything a scene file holds: glTF (a path or the bytes of a .glb or .gltf), or USD by its suffix."""
    if _is_usd(source):
        from .usd_read import read_usd
        return read_usd(source, options)
    return read_gltf(source, options)


def save(content: Scene | Asset, path: str | Path, *, embed: bool = False) -> Path:
    """Write a scene (or, for glTF, every scene of an asset) to ``path``; the suffix picks glTF (.glb,
    .gltf; ``embed`` puts a .gltf's buffer inside it) or USD (.usd, .usda, .usdc, .usdz)."""
    if _is_usd(path):
        from .usd_write import write_usd
        return write_usd(content, path)
    return save_gltf(content, path, embed=embed)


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


__all__ = ["Asset", "AssetWarning", "DEFAULT_MAX_BYTES", "LoadOptions", "SUPPORTED", "USD_FORMATS", "load",
           "load_environment", "read_asset", "read_gltf", "read_panorama", "save", "save_gltf"]
