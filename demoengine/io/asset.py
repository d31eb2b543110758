"""What reading a glTF file gives: its scenes and every mesh, material,
camera and light it holds, whether a scene uses them or not (a file may be
a library without scenes)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import AssetError
from ..scene import Camera, Light, Material, Mesh, Node, Scene


@dataclass
class Asset:
    """Everything a glTF file holds, as scene objects: its scenes (each with
    its own nodes), the default scene's index, every mesh, material, camera
    and light of the file (whether a scene uses it or not: a file may be a
    library without scenes), and what the file says about itself."""

    scenes: list[Scene]
    default_scene: int | None = None
    generator: str = ""
    copyright: str | None = None
    extensions_used: list[str] = field(default_factory=list)
    extensions: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)
    meshes: list[Mesh] = field(default_factory=list)
    materials: list[Material] = field(default_factory=list)
    cameras: list[Camera] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)
    where: str = ""

    @property
    def scene(self) -> Scene:
        """The default scene, or the first."""
        if not self.scenes:
            raise AssetError(f"the file holds no scene, only a library of {len(self.meshes)} meshes and "
                             f"{len(self.materials)} materials", where=self.where or None,
                             hint="use asset.meshes and asset.materials, or asset.library_scene() for a scene "
                                  "that shows every mesh")
        return self.scenes[self.default_scene or 0]

    def library_scene(self, gap: float = 0.25) -> Scene:
        """A scene showing every mesh of the file on a node of its own, side by
        side along +x with ``gap`` times the largest mesh's size between them
        (the meshes of a library are not meant to overlap)."""
        boxes = [_mesh_bounds(mesh) for mesh in self.meshes]
        sizes = [float(np.max(high - low)) for low, high in boxes if low is not None]
        step = max(sizes, default=1.0) * gap
        nodes, x = [], 0.0
        for mesh, (low, high) in zip(self.meshes, boxes):
            if low is None:
                nodes.append(Node(mesh.name, mesh=mesh))
                continue
            nodes.append(Node(mesh.name, mesh=mesh, translation=(x - float(low[0]), 0.0, 0.0)))
            x += float(high[0] - low[0]) + step
        return Scene(nodes, name="library")


def _mesh_bounds(mesh: Mesh) -> tuple[np.ndarray | None, np.ndarray | None]:
    if not mesh.primitives:
        return None, None
    lows, highs = zip(*(p.bounds for p in mesh.primitives))
    return np.min(lows, axis=0), np.max(highs, axis=0)
