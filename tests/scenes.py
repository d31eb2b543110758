"""Small scenes the renderer tests build."""

from __future__ import annotations

import numpy as np

from demoengine.geometry import primitives, transforms
from demoengine.scene import Camera, Mesh, Node, Primitive


def primitive(mesh: primitives.MeshData, material, *, tangents: bool = False) -> Primitive:
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords}
    if tangents:
        attributes["TANGENT"] = np.tile(np.float32([1, 0, 0, 1]), (mesh.vertex_count, 1))
    return Primitive(attributes, mesh.indices, material=material)


def mesh_node(name: str, mesh: primitives.MeshData, material, **node) -> Node:
    return Node(name, mesh=Mesh([primitive(mesh, material)]), **node)


def placed(name: str, eye, target, up=(0.0, 1.0, 0.0), **node) -> Node:
    """A node at ``eye`` whose -Z looks at ``target``."""
    return Node(name, matrix=np.linalg.inv(transforms.look_at(eye, target, up)), **node)


def top_down_camera(half_extent: float = 3.0, height: float = 5.0) -> Node:
    """An orthographic camera looking straight down at the origin: image x is
    world x, image up is world -z, ``half_extent`` metres from centre to edge."""
    return placed("top", (0.0, height, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                  camera=Camera("orthographic", xmag=half_extent, ymag=half_extent, near=0.1, far=20.0))


def top_down_pixel(x: float, z: float, size: int, half_extent: float = 3.0) -> tuple[int, int]:
    """(row, column) of the floor point (x, 0, z) in a top_down_camera image."""
    column = (x / half_extent + 1) / 2 * size
    row = (1 + z / half_extent) / 2 * size
    return int(row), int(column)
