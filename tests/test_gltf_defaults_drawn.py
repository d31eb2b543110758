"""What glTF says a renderer draws where a file leaves things out: a
primitive without a material gets glTF's default material (white, metallic
1, roughness 1), and points and lines without normals are drawn unlit in
their colour (the Khronos PrimitiveModeNormalsTest), where lighting them
gave black."""

from __future__ import annotations

import math

import numpy as np

from demoengine.geometry import primitives
from demoengine.render import AmbientOptions, View
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene

from scenes import float_frame, placed

DARK = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def front_camera() -> Node:
    return placed("camera", (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=math.radians(40)))


def test_a_primitive_without_a_material_is_glTFs_default_material(device):
    """Lit from the camera, the default material is a rough white metal: at the sphere's centre
    (n.l = n.v = 1) it reflects E D V k with D = 1 / pi and V = 1/4 at roughness 1, and k = 1 / (1 - ln 2)
    the multiple-scattering compensation of f0 = 1; it has no diffuse (the engine's old default, a
    dielectric of roughness 0.6, reflected about four times as much)."""
    sphere = primitives.uv_sphere(1.0, 48, 24)
    node = Node("sphere", mesh=Mesh([Primitive({"POSITION": sphere.positions, "NORMAL": sphere.normals},
                                               sphere.indices)]))
    illuminance, camera = 2.0, front_camera()
    sun = placed("sun", (0.0, 0.0, 10.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=illuminance))
    image = float_frame(device, View(Scene([node, sun, camera]), camera, msaa=0, ambient=DARK), (48, 48))
    expected = illuminance * 0.25 / math.pi / (1.0 - math.log(2.0))
    np.testing.assert_allclose(image[23:25, 23:25].reshape(-1, 3), expected, rtol=0.03)


def test_points_and_lines_without_normals_are_drawn_unlit_in_their_colour(device):
    """A red point cloud and a green line strip without normals, lit by a sun from the side and no
    ambient: each pixel they cover is their base colour; the same points with normals are lit."""
    grid = np.stack(np.meshgrid(np.linspace(-1.5, -0.5, 12), np.linspace(-0.5, 0.5, 12)), -1).reshape(-1, 2)
    points = np.c_[grid, np.zeros(len(grid))].astype(np.float32)
    line = np.c_[np.full(40, 0.8), np.linspace(-0.8, 0.8, 40), np.zeros(40)].astype(np.float32)
    red = Material("pbr", {"base_color": (1.0, 0.0, 0.0, 1.0), "metallic": 0.0})
    green = Material("pbr", {"base_color": (0.0, 1.0, 0.0, 1.0), "metallic": 0.0})
    cloud = Node("cloud", mesh=Mesh([Primitive({"POSITION": points}, mode="points", material=red)]))
    strip = Node("strip", mesh=Mesh([Primitive({"POSITION": line}, mode="line_strip", material=green)]))
    sun = placed("sun", (5.0, 0.0, 0.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0))
    camera = front_camera()
    image = float_frame(device, View(Scene([cloud, strip, sun, camera]), camera, msaa=0, ambient=DARK), (96, 96))
    covered_red = image[..., 0] > 0.5
    covered_green = image[..., 1] > 0.5
    assert covered_red.sum() > 50 and covered_green.sum() > 20
    assert np.abs(image[covered_red] - [1.0, 0.0, 0.0]).max() < 1e-4
    assert np.abs(image[covered_green] - [0.0, 1.0, 0.0]).max() < 1e-4

    facing = np.tile(np.float32([0.0, 0.0, 1.0]), (len(points), 1))  # normals facing the camera, square to the sun
    lit = Node("lit", mesh=Mesh([Primitive({"POSITION": points, "NORMAL": facing}, mode="points", material=red)]))
    camera = front_camera()
    shaded = float_frame(device, View(Scene([lit, sun, camera]), camera, msaa=0, ambient=DARK), (96, 96))
    assert shaded[..., 0].max() < 0.05  # lit by a light at 90 degrees: dark, as a surface would be


def test_points_are_drawn_as_wide_as_their_material_says_and_keep_it_in_a_file(device, tmp_path):
    """Three points far apart: at glTF's 1 pixel each covers one pixel; with ``point_size`` 7 each a
    7 x 7 square (49 pixels), the shadow-free colour pass included; the size survives a .glb round trip
    (DEMOENGINE_point_size) and a size outside 1..1024 in a file is an AssetError naming it."""
    import json
    from demoengine import io
    from demoengine.errors import AssetError
    import pytest
    positions = np.float32([[-1.0, -0.6, 0.0], [0.1, 0.3, 0.0], [1.1, -0.2, 0.0]])

    def covered(material) -> int:
        node = Node("dots", mesh=Mesh([Primitive({"POSITION": positions}, mode="points", material=material)]))
        camera = front_camera()
        image = float_frame(device, View(Scene([node, camera]), camera, msaa=0, ambient=DARK), (96, 96))
        return int((image[..., 0] > 0.5).sum())
    white = {"base_color": (1.0, 1.0, 1.0, 1.0)}
    assert covered(Material("pbr", white)) == 3
    wide = Material("pbr", white, point_size=7.0)
    assert covered(wide) == 3 * 49
    path = tmp_path / "dots.glb"
    io.save(Scene([Node("dots", mesh=Mesh([Primitive({"POSITION": positions}, mode="points", material=wide)]))]),
            path)
    assert io.load(path).nodes[0].mesh.primitives[0].material.point_size == 7.0
    document = {"asset": {"version": "2.0"}, "extensionsUsed": ["DEMOENGINE_point_size"],
                "materials": [{"extensions": {"DEMOENGINE_point_size": {"size": 0.0}}}], "scenes": [{"nodes": []}]}
    with pytest.raises(AssetError, match="DEMOENGINE_point_size/size"):
        io.read_asset(json.dumps(document).encode())
