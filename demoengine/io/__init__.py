"""Scene files: glTF 2.0 read and written (.gltf and .glb) with the engine's
DEMOENGINE_ extensions, safe against hostile files; converters from other
formats in :mod:`demoengine.io.convert` (the ``convert`` extra).

    scene = load("model.glb")          # the default scene
    save(scene, "copy.gltf")           # JSON + copy.bin beside it
"""

from __future__ import annotations

from pathlib import Path

from ..scene import Scene
from .extensions import SUPPORTED, AssetWarning
from .asset import Asset
from .environment import load_environment, read_panorama
from .gltf_read import read_asset
from .gltf_write import save
from .options import DEFAULT_MAX_BYTES, LoadOptions


def load(path: str | Path, options: LoadOptions = LoadOptions(), *, scene: int | None = None) -> Scene:
    """Read a .gltf or .glb file and return its default scene (or scene ``scene``)."""
    asset = read_asset(path, options)
    if scene is None:
        return asset.scene
    if not 0 <= scene < len(asset.scenes):
        from ..errors import AssetError
        raise AssetError(f"scene {scene} does not exist; the file has {len(asset.scenes)}", where=str(path))
    return asset.scenes[scene]


__all__ = ["Asset", "AssetWarning", "DEFAULT_MAX_BYTES", "LoadOptions", "SUPPORTED", "load", "load_environment",
           "read_asset", "read_panorama", "save"]
