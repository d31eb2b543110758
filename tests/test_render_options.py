"""Every option and shading extra against a value computed independently,
so that ignoring one fails a test: exposure, the ambient hemisphere, sRGB
decoding, texture transforms, normalized attributes, emission and
occlusion strength, double-sided lighting, per-instance values, mirrored
nodes, draw-list rebuilds, the framing camera, and the direct sRGB path
against the HDR path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.colorspace import srgb_decode
from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.gpu import RenderTarget
from demoengine.render import AmbientOptions, PostPass, View
from demoengine.render.framing import framing_camera
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene, Texture, TextureRef, TextureSampler

from scenes import hdr_frame, mesh_node, placed, primitive, top_down_camera

DARK = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
NEAREST = TextureSampler(filter="nearest", mipmaps=False)


def hdr(renderer, view, size=(32, 32)):
    """The view's linear, pre-exposed frame (float32, top row first)."""
    return hdr_frame(renderer, view, size)


def floor_view(material, *, ambient=DARK, lights=(), **view):
    """A 2 x 2 m floor under the top-down camera, filling its view."""
    camera = top_down_camera(1.0)
    floor = mesh_node("floor", primitives.plane((2.0, 2.0)), material)
    return View(Scene([floor, *lights, camera]), camera, msaa=0, ambient=ambient, **view)


class Copy(PostPass):
    """An HDR post pass that changes nothing (it moves a view onto the HDR path)."""

    def __init__(self, device):
        from demoengine.gpu import FullscreenPass
        self._pass = FullscreenPass(device, "post/scale.frag.glsl")

    def apply(self, context, source, destination):
        self._pass.draw(destination, textures={"u_color": source}, params={"u_weight": 1.0})

    def release(self):
        self._pass.release()


def test_exposure_scales_what_both_paths_write(renderer, device):
    unlit = Material("unlit", {"color": (0.1, 0.2, 0.05, 1.0)})
    camera = top_down_camera(1.0)
    small = mesh_node("floor", primitives.plane((1.0, 1.0)), unlit)  # half the view: the rest is background
    copy = Copy(device)
    try:
        for post in ([], [copy]):  # the direct sRGB path, and the HDR path with its encode pass
            for exposure in (1.0, 2.5):
                view = View(Scene([small, camera]), camera, msaa=0, ambient=DARK, background=(0.2, 0.1, 0.3),
                            exposure=exposure, post=post)
                image = srgb_decode(renderer.render_image(view, (8, 8)) / 255.0)
                np.testing.assert_allclose(image[4, 4, :3], np.array([0.1, 0.2, 0.05]) * exposure, rtol=0.03)
                np.testing.assert_allclose(image[0, 0, :3], np.array([0.2, 0.1, 0.3]) * exposure, rtol=0.03)
    finally:
        copy.release()


def test_the_direct_path_writes_the_same_bytes_as_the_hdr_path(renderer, device):
    from demoengine.demos.check import check_scene, check_view
    scene, camera = check_scene()
    view = check_view(scene, camera)
    view.msaa = 0
    direct = renderer.render_image(view, (96, 72))
    copy = Copy(device)
    view.post = [copy]
    try:
        through_hdr = renderer.render_image(view, (96, 72))
    finally:
        copy.release()
    # the HDR target keeps 16-bit floats: a value within a hair of a rounding step may round the other way
    difference = np.abs(direct.astype(int) - through_hdr.astype(int))
    assert difference.max() <= 1 and np.mean(difference > 0) < 0.03


def test_the_ambient_hemisphere_lights_up_facing_normals_with_the_sky(renderer):
    white = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)})
    ambient = AmbientOptions(sky_color=(0.8, 0.0, 0.0), ground_color=(0.0, 0.0, 0.4))
    up = hdr(renderer, floor_view(white, ambient=ambient))[16, 16, :3]
    np.testing.assert_allclose(up, [0.8, 0.0, 0.0], atol=1e-3)
    # a ceiling (facing down), seen from below: the ground colour
    ceiling = mesh_node("ceiling", primitives.plane((2.0, 2.0)), white,
                        matrix=transforms.rotation((1, 0, 0), math.pi))
    camera = placed("below", (0.0, -5.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1),
                    camera=Camera("orthographic", xmag=1.0, ymag=1.0, near=0.1, far=20.0))
    down = hdr(renderer, View(Scene([ceiling, camera]), camera, msaa=0, ambient=ambient))[16, 16, :3]
    np.testing.assert_allclose(down, [0.0, 0.0, 0.4], atol=1e-3)


def test_srgb_textures_are_decoded_and_linear_ones_are_not(renderer):
    texel = np.full((2, 2, 4), (128, 64, 200, 255), np.uint8)
    for colorspace, expected in (("srgb", srgb_decode(np.array([128, 64, 200]) / 255.0)),
                                 ("linear", np.array([128, 64, 200]) / 255.0)):
        material = Material("unlit", textures={"color_map": TextureRef(Texture(texel, colorspace=colorspace), NEAREST)})
        np.testing.assert_allclose(hdr(renderer, floor_view(material))[16, 16, :3], expected, atol=2e-3)


def test_texture_transform_follows_the_specifications_example(renderer):
    """KHR_texture_transform's example: offset (0, 1), rotation pi/2, scale
    0.5 "utilizes only the lower left quadrant of the source image, rotated
    clockwise 90 degrees". Its quadrant here holds four colours a b / c d."""
    a, b, c, d = (255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0)
    image = np.full((4, 4, 4), 128, np.uint8)
    image[2, 0, :3], image[2, 1, :3], image[3, 0, :3], image[3, 1, :3] = a, b, c, d
    ref = TextureRef(Texture(image), NEAREST, offset=(0.0, 1.0), rotation=math.pi / 2, scale=(0.5, 0.5))
    frame = renderer.render_image(floor_view(Material("unlit", textures={"color_map": ref})), (32, 32))
    seen = [tuple(frame[r, col, :3]) for r, col in ((8, 8), (8, 24), (24, 8), (24, 24))]
    assert seen == [c, a, d, b]  # a b / c d turned clockwise: c a / d b


@pytest.mark.parametrize("dtype,stored,expected", [
    (np.uint8, 51, 0.2), (np.uint16, 13107, 0.2), (np.int16, 6553, 6553 / 32767), (np.int8, -127, -1.0)])
def test_normalized_integer_colours_are_read_as_fractions(renderer, dtype, stored, expected):
    plane = primitives.plane((2.0, 2.0))
    colour = np.zeros((plane.vertex_count, 4), dtype)
    colour[:, 0], colour[:, 3] = stored, np.iinfo(dtype).max
    floor = Node("floor", mesh=Mesh([Primitive({"POSITION": plane.positions, "COLOR_0": colour}, plane.indices,
                                               material=Material("unlit"))]))
    camera = top_down_camera(1.0)
    frame = hdr(renderer, View(Scene([floor, camera]), camera, msaa=0))
    assert frame[16, 16, 0] == pytest.approx(expected, abs=2e-3)  # linear HDR keeps a negative colour


def test_emissive_strength_multiplies_the_emission(renderer):
    for strength in (1.0, 3.0):
        glow = Material("pbr", {"base_color": (0.0, 0.0, 0.0, 1.0), "emissive": (0.5, 0.25, 0.0),
                                "emissive_strength": strength})
        np.testing.assert_allclose(hdr(renderer, floor_view(glow))[16, 16, :3], [0.5 * strength, 0.25 * strength, 0.0],
                                   rtol=2e-3)


def test_occlusion_strength_blends_the_occlusion_map_into_the_ambient(renderer):
    dark = Texture(np.zeros((2, 2, 3), np.uint8), colorspace="linear")  # fully occluded
    values = []
    for strength in (0.0, 0.5, 1.0):
        material = Material("pbr", {"metallic": 0.0, "roughness": 1.0, "occlusion_strength": strength},
                            {"occlusion_map": TextureRef(dark, NEAREST)})
        values.append(hdr(renderer, floor_view(material, ambient=AmbientOptions((1.0,) * 3, (1.0,) * 3)))[16, 16, 0])
    assert values[0] > 0.5
    np.testing.assert_allclose(values, [values[0], values[0] / 2, 0.0], atol=2e-3)


def test_double_sided_lit_surfaces_flip_their_normal_on_the_back(renderer):
    away = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}, double_sided=True)
    # the floor turned over: the camera above sees its back, lit by a sun above
    floor = mesh_node("floor", primitives.plane((2.0, 2.0)), away, matrix=transforms.rotation((1, 0, 0), math.pi))
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1), light=Light("directional", intensity=2.0))
    camera = top_down_camera(1.0)
    frame = hdr(renderer, View(Scene([floor, sun, camera]), camera, msaa=0, ambient=DARK))
    assert frame[16, 16, 0] == pytest.approx(2.0 / math.pi, rel=2e-3)


def test_per_instance_values_of_nodes_batch_into_one_draw(renderer, device):
    box = primitives.box((0.4, 0.4, 0.4))
    cube = primitive(box, Material("unlit", {"color": (1.0, 1.0, 1.0, 1.0)}))
    greens = [0.0, 0.25, 0.5, 1.0]
    nodes = [Node(f"c{i}", translation=(0.5 * i - 0.75, 0.0, -2.0), mesh=Mesh([cube]),
                  instance_params={"color": (0.0, g, 0.0, 1.0)}) for i, g in enumerate(greens)]
    camera = Node("camera", camera=Camera(fov_y=math.radians(90), near=0.1, far=10.0))
    view = View(Scene([*nodes, camera]), camera, msaa=0)
    frame = hdr(renderer, view, (64, 64))
    columns = [int(((0.5 * i - 0.75) / 2.0 + 1) * 32) for i in range(4)]
    np.testing.assert_allclose(frame[32, columns, 1], greens, atol=2e-3)
    target = RenderTarget(device, (64, 64), color=("srgba8",))
    assert renderer.render(view, target).draws == 1
    nodes[1].instance_params["color"] = (0.0, 0.0, 1.0, 1.0)  # only that row is packed again
    np.testing.assert_allclose(hdr(renderer, view, (64, 64))[32, columns[1], 1:3], [0.0, 1.0], atol=2e-3)
    nodes[2].instance_params = {"colour": (1.0, 0.0, 0.0, 1.0)}
    with pytest.raises(ConfigError, match="colour"):
        renderer.render(view, target)
    target.release()


def test_mirrored_nodes_keep_their_front_faces(renderer):
    """A negative scale flips the winding; glTF draws such nodes' front faces still."""
    for scale in ((1.0, 1.0, 1.0), (-1.0, 1.0, 1.0), (-1.0, -1.0, -1.0)):
        # a single-sided floor seen from above: mirrored in x it still faces up, and must still be drawn
        camera = top_down_camera(1.0)
        floor = mesh_node("floor", primitives.plane((2.0, 2.0)), Material("unlit"), scale=scale)
        frame = hdr(renderer, View(Scene([floor, camera]), camera, msaa=0), (16, 16))
        assert frame[8, 8, 0] == pytest.approx(1.0 if scale[1] > 0 else 0.0), scale


def test_a_node_given_another_mesh_is_drawn_with_it(renderer):
    camera = Node("camera", camera=Camera(fov_y=math.radians(60), near=0.1, far=10.0))
    small = mesh_node("thing", primitives.box((0.2, 0.2, 0.2)), Material("unlit"), translation=(0.0, 0.0, -3.0))
    view = View(Scene([small, camera]), camera, msaa=0)
    before = int((hdr(renderer, view)[..., 0] > 0.5).sum())
    small.mesh = Mesh([primitive(primitives.box((1.5, 1.5, 1.5)), Material("unlit"))])
    after = int((hdr(renderer, view)[..., 0] > 0.5).sum())
    assert before > 0 and after > 20 * before


def test_the_framing_camera_fills_the_view_with_the_scenes_bounds():
    scene = Scene([mesh_node("ball", primitives.uv_sphere(2.0, 16, 8), Material(), translation=(3.0, 1.0, -2.0))])
    node = framing_camera(scene)
    lo, hi = scene.bounds()
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    eye = node.matrix[:3, 3]
    half_angle = math.asin(radius / np.linalg.norm(eye - centre))
    fov = node.camera.fov_y
    assert 0.8 * fov / 2 < half_angle < fov / 2  # the bounding sphere fits, with a margin of at most a fifth
    forward = -node.matrix[:3, 2]
    assert np.dot(forward, (centre - eye) / np.linalg.norm(centre - eye)) == pytest.approx(1.0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    depths = (corners - eye) @ forward
    assert node.camera.near < depths.min() and depths.max() < node.camera.far  # neither plane cuts the model


def test_a_primitive_given_another_material_is_drawn_with_it(renderer):
    camera = top_down_camera(1.0)
    floor = mesh_node("floor", primitives.plane((2.0, 2.0)), Material("unlit", {"color": (1.0, 0.0, 0.0, 1.0)}))
    view = View(Scene([floor, camera]), camera, msaa=0)
    np.testing.assert_allclose(hdr(renderer, view)[16, 16, :3], [1.0, 0.0, 0.0])
    floor.mesh.primitives[0].material = Material("unlit", {"color": (0.0, 0.0, 1.0, 1.0)})
    np.testing.assert_allclose(hdr(renderer, view)[16, 16, :3], [0.0, 0.0, 1.0])
    floor.mesh.primitives[0].material = None  # the renderer's default pbr material, lit by the ambient
    assert hdr(renderer, view)[16, 16, :3].min() > 0.05
