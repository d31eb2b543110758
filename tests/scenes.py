"""Small scenes the renderer tests build."""

from __future__ import annotations

import math

import numpy as np

from demoengine.geometry import primitives, transforms
from demoengine.demos.content import looking_at as placed
from demoengine.demos.content import mesh_node
from demoengine.scene import Camera, Material, Node, Primitive, TextureRef


def primitive(mesh: primitives.MeshData, material, *, tangents: bool = False) -> Primitive:
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords}
    if tangents:
        attributes["TANGENT"] = np.tile(np.float32([1, 0, 0, 1]), (mesh.vertex_count, 1))
    return Primitive(attributes, mesh.indices, material=material)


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


LENS_FOV_Y = math.radians(40.0)


def lens_camera(*, focus: float = 0.5, f_number: float = 1.4, near: float = 0.05, far: float = 20.0) -> Node:
    """A camera at the origin looking down -Z with a fast lens focused at
    ``focus`` metres (toy scale, so the circles of confusion are large)."""
    return Node("lens", camera=Camera(fov_y=LENS_FOV_Y, near=near, far=far, f_number=f_number,
                                      focus_distance=focus))


def facing_quad(name: str, distance: float, size, *, centre=(0.0, 0.0), color=(1.0, 1.0, 1.0, 1.0),
                texture=None) -> Node:
    """An unlit quad facing the lens camera, ``distance`` metres away, ``size``
    (width, height) metres, centred at ``centre`` (x, y)."""
    mesh = primitives.plane((size[0], size[1]))
    textures = {"color_map": TextureRef(texture)} if texture is not None else {}
    material = Material("unlit", {"color": color}, textures)
    matrix = transforms.translation((centre[0], centre[1], -distance)) @ transforms.rotation((1, 0, 0), math.pi / 2)
    return mesh_node(name, mesh, material, matrix=matrix)


def visible_half_height(distance: float) -> float:
    """Half the height the lens camera sees at ``distance`` metres."""
    return distance * math.tan(LENS_FOV_Y / 2.0)


def float_frame(device, view, size) -> np.ndarray:
    """The view's linear radiance drawn by a fresh renderer into an rgba32f
    target (no half-float rounding), RGB as float64, top row first."""
    from demoengine.gpu import RenderTarget
    from demoengine.render import Renderer
    renderer = Renderer(device)
    target = RenderTarget(device, size, color=("rgba32f",), depth="depth24")
    try:
        renderer.draw_scene(renderer.prepare(view, size), target)
        return target.read()[..., :3].astype(np.float64)
    finally:
        target.release()
        renderer.release()


def hdr_frame(renderer, view, size) -> np.ndarray:
    """The view's linear, pre-exposed frame as the post chain sees it
    (float32, top row first), drawn at the view's samples per pixel."""
    target = renderer.hdr_target_like(size, renderer.samples_of(view))
    try:
        renderer.draw_scene(renderer.prepare(view, size), target)
        return target.read().astype(np.float32)
    finally:
        target.release()
