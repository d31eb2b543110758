"""Strand hair: roots on the scalp, growth through the combing field,
children after their guides, ribbons that face the eye in every pass, roots
that stay on a skinned scalp, Kajiya-Kay highlights where the strand is
square to the half vector (and Marschner's shifted lobes where the shift
puts them), weighted blended transparency against its formula, and hair's
shadow of a declared density."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import hair, primitives, transforms
from demoengine.gpu import RenderTarget
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.demos.content import looking_at, mesh_node
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene, Skin
from demoengine.scene.light import ShadowSettings
from demoengine.surfaces import UNLIT, register_surface
from scenes import float_frame

HEAD = primitives.uv_sphere(0.1, 32, 16)
SCALP = (HEAD.positions[:, 1] > 0.03).astype(np.float64)  # the cap above y = 3 cm


def test_roots_lie_on_the_masked_triangles_and_repeat_with_their_seed():
    roots = hair.scalp_points(HEAD.positions, HEAD.normals, HEAD.indices, SCALP, 500, seed=3)
    triangles = HEAD.indices.reshape(-1, 3)[roots.triangles]
    assert np.all(SCALP[triangles].max(axis=1) > 0)  # only triangles the mask touches
    np.testing.assert_allclose(roots.barycentric.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(roots.barycentric >= 0)
    np.testing.assert_allclose(roots.positions, np.einsum("nk,nkc->nc", roots.barycentric,
                                                          HEAD.positions[triangles].astype(np.float64)), atol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(roots.normals, axis=1), 1.0, atol=1e-9)
    again = hair.scalp_points(HEAD.positions, HEAD.normals, HEAD.indices, SCALP, 500, seed=3)
    np.testing.assert_array_equal(again.positions, roots.positions)
    with pytest.raises(ConfigError, match="covers no area"):
        hair.scalp_points(HEAD.positions, HEAD.normals, HEAD.indices, np.zeros(len(SCALP)), 10)


def test_guides_keep_their_length_follow_the_comb_and_stay_off_the_head():
    roots = hair.scalp_points(HEAD.positions, HEAD.normals, HEAD.indices, SCALP, 200, seed=1)
    field = hair.CombField(parting=(0.0, 0.1, 0.0), sweep=(0.0, 0.0, -0.5), gravity=1.0)
    strands = hair.grow_strands(roots, field, length=0.12, segments=10, stiffness=0.0, noise=0.0, lift=0.0)
    steps = np.diff(strands, axis=1)
    np.testing.assert_allclose(np.linalg.norm(steps, axis=2), 0.012, rtol=1e-9)
    # With no stiffness, noise or lift each step is the field's direction where it starts.
    for k in range(10):
        expected = field(strands[:, k], roots.normals)
        np.testing.assert_allclose(steps[:, k] / 0.012, expected, atol=1e-9)
    kept = hair.grow_strands(roots, field, length=0.12, segments=10, head=((0.0, 0.0, 0.0), 0.1), seed=2)
    assert np.linalg.norm(kept[:, 1:], axis=2).min() >= 0.1 - 1e-9  # the roots lie on the chords, inside
    noisy = hair.grow_strands(roots, field, length=0.12, segments=10, noise=0.3, seed=2)
    assert np.abs(noisy - hair.grow_strands(roots, field, length=0.12, segments=10, noise=0.0, seed=2)).max() > 1e-3


def test_children_take_their_guides_shapes():
    roots = hair.scalp_points(HEAD.positions, HEAD.normals, HEAD.indices, SCALP, 50, seed=1)
    guides = hair.grow_strands(roots, hair.CombField(), length=0.1, segments=8, seed=5)
    on_guides = hair.ScalpPoints(roots.triangles[:3], roots.barycentric[:3], roots.positions[:3], roots.normals[:3])
    children = hair.child_strands(guides, on_guides, clump=0.0)
    np.testing.assert_allclose(children, guides[:3], atol=1e-9)  # rooted on a guide: that guide
    between = hair.ScalpPoints(roots.triangles[:1], roots.barycentric[:1],
                               0.4 * guides[0:1, 0] + 0.6 * guides[1:2, 0], roots.normals[:1])
    two = hair.child_strands(guides[:2], between, neighbours=2, clump=0.0)
    w0, w1 = 1 / 0.6 ** 2, 1 / 0.4 ** 2  # inverse square distances, as fractions of the gap
    expected = between.positions[:, None] + (w0 * (guides[0] - guides[0, 0]) + w1 * (guides[1] - guides[1, 0])) \
        / (w0 + w1)
    np.testing.assert_allclose(two, expected, atol=1e-9)  # between them: their shapes blended
    clumped = hair.child_strands(guides[:2], between, neighbours=2, clump=1.0)
    nearest = np.argmin(np.linalg.norm(guides[:2, 0] - between.positions, axis=1))
    np.testing.assert_allclose(clumped[0, -1], guides[nearest, -1], atol=1e-9)  # clumped: the tip on the guide's


def test_root_skin_blends_the_triangle_weights_and_keeps_the_strongest():
    joints = np.array([[0, 1, 0, 0], [1, 2, 0, 0], [2, 3, 0, 0]], np.uint16)
    weights = np.array([[0.5, 0.5, 0, 0], [0.5, 0.5, 0, 0], [0.5, 0.5, 0, 0]], np.float32)
    roots = hair.ScalpPoints(np.array([0]), np.array([[0.2, 0.3, 0.5]]), np.zeros((1, 3)), np.array([[0, 1.0, 0]]))
    root_joints, root_weights = hair.root_skin(joints, weights, np.array([0, 1, 2]), roots, influences=2)
    # blended: joint 0: 0.1, 1: 0.25, 2: 0.4, 3: 0.25 -> the two strongest, 2 and then 1 or 3
    assert root_joints[0, 0] == 2 and root_joints[0, 1] in (1, 3)
    np.testing.assert_allclose(root_weights[0], [0.4 / 0.65, 0.25 / 0.65], rtol=1e-6)


def test_ribbons_have_two_vertices_a_point_tapering_to_the_tip():
    strands = np.stack([np.stack([np.zeros(5), np.linspace(0, 1, 5), np.zeros(5)], 1)] * 3)
    attributes, indices = hair.ribbons(strands, root_width=0.02, tip_width=0.01)
    assert attributes["POSITION"].shape == (30, 3) and indices.shape == (3 * 4 * 2, 3)
    np.testing.assert_allclose(attributes["_RIBBON"][:10], np.repeat([0.01, 0.00875, 0.0075, 0.00625, 0.005], 2)
                               * np.tile([-1, 1], 5), rtol=1e-6)
    np.testing.assert_allclose(attributes["TANGENT"][:, :3], np.tile([0, 1, 0], (30, 1)), atol=1e-7)
    assert indices.max() == 29 and set(np.unique(attributes["TEXCOORD_0"][:, 0])) == {0.0, 1.0}
    with pytest.raises(ConfigError, match="strands must be"):
        hair.ribbons(np.zeros((3, 1, 3)), root_width=0.01)


def test_curves_of_different_lengths_make_ribbons_that_never_join():
    """curve_ribbons over a 2-point and a 4-point curve (each its own widths): two vertices a point, each
    curve's segments two triangles over its own points only, its tangents one-sided at its ends and
    central inside, its along coordinate 0 to 1 on each; a curve of one point, or widths of another
    count, refused by name."""
    bent = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)], float)
    attributes, indices = hair.curve_ribbons([np.array([(0, 0, 0), (0, 2, 0)], float), bent],
                                             [[0.2, 0.1], [0.4, 0.4, 0.2, 0.0]])
    assert attributes["POSITION"].shape == (12, 3) and indices.shape == ((1 + 3) * 2, 3)
    np.testing.assert_allclose(attributes["_RIBBON"][1::2], [0.1, 0.05, 0.2, 0.2, 0.1, 0.0], atol=1e-7)
    assert indices[:2].max() == 3 and indices[2:].min() == 4  # the first curve's quad is its own
    np.testing.assert_allclose(attributes["TANGENT"][4, :3], [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(attributes["TANGENT"][6, :3], np.array([1, 1, 0]) / np.sqrt(2), atol=1e-6)
    np.testing.assert_allclose(attributes["TEXCOORD_0"][1::2, 1], [0, 1, 0, 1 / 3, 2 / 3, 1], atol=1e-6)
    with pytest.raises(ConfigError, match="a ribbon's curve"):
        hair.curve_ribbons([np.zeros((1, 3))], [[0.1]])
    with pytest.raises(ConfigError, match="a width a point"):
        hair.curve_ribbons([bent], [[0.1, 0.2]])


def test_a_ribbon_faces_the_eye_from_every_side(device):
    """A vertical strand 2 cm wide seen from four sides covers the same
    columns (an orthographic camera: 2 cm is 4 pixels); a flat strip would
    vanish edge-on."""
    strand = np.stack([np.zeros(9), np.linspace(-0.5, 0.5, 9), np.zeros(9)], 1)[None]
    attributes, indices = hair.ribbons(strand, root_width=0.02)
    mesh = Mesh([Primitive(attributes, indices, material=Material("unlit"))])
    widths = []
    for angle in (0.0, 0.7, 1.6, 2.9):
        eye = (2 * math.sin(angle), 0.0, 2 * math.cos(angle))
        camera = looking_at("camera", eye, (0.0, 0.0, 0.0), camera=Camera(
            projection="orthographic", xmag=0.16, ymag=0.16, near=0.1, far=5.0))
        image = float_frame(device, View(Scene([Node("strand", mesh=mesh), camera]), camera), (64, 64))
        widths.append(int((image[32, :, 0] > 0.5).sum()))
    assert widths == [4, 4, 4, 4]


def skinned_head(angle: float):
    """A head (sphere) on a neck joint: the lower half follows the neck, the
    scalp 70% the head joint and 30% the neck (the same weights on every
    scalp vertex), with hair grown over the scalp as a second primitive."""
    positions = HEAD.positions
    joints = np.zeros((len(positions), 4), np.uint16)
    joints[:, 1] = 1
    weights = np.zeros((len(positions), 4), np.float32)
    upper = np.where(positions[:, 1] > 0.01, 0.7, 0.0)  # every corner of a scalp triangle alike
    weights[:, 0], weights[:, 1] = 1 - upper, upper
    skin_primitive = Primitive({"POSITION": positions, "NORMAL": HEAD.normals, "JOINTS_0": joints,
                                "WEIGHTS_0": weights}, HEAD.indices, material=Material("pbr"))
    roots = hair.scalp_points(positions, HEAD.normals, HEAD.indices, SCALP, 64, seed=1)
    strands = hair.grow_strands(roots, hair.CombField(), length=0.05, segments=4, seed=2)
    attributes, indices = hair.ribbons(strands, root_width=0.002)
    root_joints, root_weights = hair.root_skin(joints, weights, HEAD.indices, roots)
    points = strands.shape[1] * 2
    attributes["JOINTS_0"] = np.repeat(root_joints, points, axis=0)
    attributes["WEIGHTS_0"] = np.repeat(root_weights, points, axis=0)
    strand_primitive = Primitive(attributes, indices, material=Material("hair", alpha_mode="blend"))
    neck = Node("neck", translation=(0.0, -0.1, 0.0))
    head_joint = neck.add(Node("head", translation=(0.0, 0.1, 0.0),
                               rotation=transforms.quaternion_from_axis_angle((1.0, 0.3, 0.0), angle)))
    binds = np.linalg.inv(np.stack([transforms.translation((0.0, -0.1, 0.0)), np.eye(4)])).astype(np.float32)
    body = Node("body", mesh=Mesh([skin_primitive, strand_primitive]), skin=Skin([neck, head_joint], binds),
                translation=(0.2, 0.0, -0.1))
    return Scene([neck, body]), body, roots, points


def test_roots_stay_on_the_skinned_scalp(device):
    """After skinning on the GPU each strand's root is the point of the
    skinned scalp at its barycentric place, within 1e-5 m."""
    scene, body, roots, points = skinned_head(0.6)
    renderer = Renderer(device)
    try:
        scalp = renderer.deformed_vertices(body, 0)["POSITION"]
        strands = renderer.deformed_vertices(body, 1)["POSITION"]
    finally:
        renderer.release()
    triangles = HEAD.indices.reshape(-1, 3)[roots.triangles]
    expected = np.einsum("nk,nkc->nc", roots.barycentric, scalp[triangles])
    root_vertices = strands[::points]
    assert np.abs(root_vertices - expected).max() < 1e-5
    rest = skinned_head(0.0)[2].positions + np.array([0.2, 0.0, -0.1])
    assert np.abs(root_vertices - rest).max() > 0.01  # the head did turn


def arc_view(material: Material, light_direction) -> View:
    """A semicircle of hair of radius 1 in the XY plane (angle 0 to pi from
    +X), seen down -Z by an orthographic camera, lit from light_direction."""
    phi = np.linspace(0.0, np.pi, 181)
    strand = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], 1)[None]
    attributes, indices = hair.ribbons(strand, root_width=0.05)
    node = Node("arc", mesh=Mesh([Primitive(attributes, indices, material=material)]))
    camera = looking_at("camera", (0.0, 0.5, 3.0), (0.0, 0.5, 0.0), camera=Camera(
        projection="orthographic", xmag=1.2, ymag=0.9, near=0.1, far=10.0))
    l = np.asarray(light_direction, dtype=np.float64)
    sun = looking_at("sun", 5 * l / np.linalg.norm(l), (0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0) if abs(l[1]) > 0.9
                     else (0.0, 1.0, 0.0), light=Light("directional", intensity=1.0))
    view = View(Scene([node, camera, sun]), camera, ambient=AmbientOptions((0.0,) * 3, (0.0,) * 3))
    view.shadows.enabled = False
    return view


def highlight_angle(device, material: Material, light_direction) -> float:
    """Where along the arc the highlight peaks: the brightest pixel's angle about the centre (degrees)."""
    size = (160, 120)
    image = float_frame(device, arc_view(material, light_direction), size)[..., 0]
    row, column = np.unravel_index(np.argmax(image), image.shape)
    x = ((column + 0.5) / size[0] * 2 - 1) * 1.2
    y = 0.5 + (1 - (row + 0.5) / size[1] * 2) * 0.9
    return math.degrees(math.atan2(y, x))


def predicted_angle(light_direction, shift: float = 0.0) -> float:
    """T(phi) = (-sin phi, cos phi, 0), N = +Z (towards the eye), H = the half vector:
    the lobe peaks where normalize(T + shift N) is square to H, cos phi H.y - sin phi H.x = -shift H.z."""
    l = np.asarray(light_direction, dtype=np.float64)
    h = l / np.linalg.norm(l) + np.array([0.0, 0.0, 1.0])
    h /= np.linalg.norm(h)
    phi = np.linspace(0.0, np.pi, 200001)
    residual = np.cos(phi) * h[1] - np.sin(phi) * h[0] + shift * h[2]
    return math.degrees(phi[np.argmin(np.abs(residual))])


@pytest.mark.parametrize("light", [(0.0, 1.0, 1.0), (0.5, 1.0, 1.0), (-0.8, 0.6, 1.0), (1.0, 0.3, 1.0)])
def test_the_kajiya_kay_highlight_sits_where_the_strand_is_square_to_the_half_vector(device, light):
    """As the light turns, the highlight moves along the arc to where the
    tangent is square to the half vector (measured within 2 degrees)."""
    material = Material("hair", {"root_color": (0.0,) * 3, "tip_color": (0.0,) * 3, "specular_exponent": 400.0},
                        double_sided=True)
    assert highlight_angle(device, material, light) == pytest.approx(predicted_angle(light), abs=2.0)


def test_marschners_primary_lobe_sits_where_its_shift_puts_it(device):
    light = (0.3, 1.0, 1.0)
    material = Material("hair", {"root_color": (0.0,) * 3, "tip_color": (0.0,) * 3, "shading": "marschner",
                                 "specular_exponent": 400.0, "primary_shift": -0.3, "secondary_strength": 0.0},
                        double_sided=True)
    measured = highlight_angle(device, material, light)
    assert measured == pytest.approx(predicted_angle(light, -0.3), abs=2.0)
    assert abs(measured - predicted_angle(light)) > 10.0  # the shift moved it


LAYERED_UNLIT = register_surface(dataclasses.replace(UNLIT, name="test_unlit_layered", order_independent=True))


def test_weighted_blended_layers_match_their_formula_in_either_order(device):
    """Two blended layers at depths z1, z2 over a background b: McGuire and
    Bavoil's resolve, sum(w a c) / sum(w a) * (1 - prod(1 - a)) + b prod(1 - a),
    with w their weight function of depth; and the same in either draw order."""
    colours, alphas, depths = [(1.0, 0.2, 0.1), (0.1, 0.3, 1.0)], [0.6, 0.5], [2.0, 3.0]

    def view(order):
        nodes = []
        for i in order:
            material = Material("test_unlit_layered", {"color": (*colours[i], alphas[i])}, alpha_mode="blend")
            nodes.append(mesh_node(f"layer{i}", primitives.plane((4.0, 4.0)), material,
                                   translation=(0.0, 0.0, -depths[i]),
                                   rotation=transforms.quaternion_from_axis_angle((1, 0, 0), math.pi / 2)))
        camera = Node("camera", camera=Camera(fov_y=0.5, near=0.5, far=10.0))
        return View(Scene([*nodes, camera]), camera, background=(0.2, 0.2, 0.2))

    first = float_frame(device, view([0, 1]), (16, 16))
    second = float_frame(device, view([1, 0]), (16, 16))
    np.testing.assert_allclose(first, second, atol=1e-6)

    def weight(z, a):
        return a * np.clip(10.0 / (1e-5 + (z / 5.0) ** 2 + (z / 200.0) ** 6), 1e-2, 3e3)
    centre_ray = np.array([0.0, 0.0, 1.0])
    w = [weight(depths[i] * np.linalg.norm(centre_ray), alphas[i]) for i in range(2)]
    mean = (w[0] * np.array(colours[0]) + w[1] * np.array(colours[1])) / (w[0] + w[1])
    revealage = (1 - alphas[0]) * (1 - alphas[1])
    expected = mean * (1 - revealage) + 0.2 * revealage
    np.testing.assert_allclose(first[8, 8], expected, rtol=3e-3)  # the pixel beside the centre ray: depth ~ z
    sorted_over = np.array(colours[0]) * alphas[0] + (1 - alphas[0]) * (
        np.array(colours[1]) * alphas[1] + (1 - alphas[1]) * 0.2)
    assert np.abs(first[8, 8] - sorted_over).max() > 0.01  # an approximation of over, not over itself


def test_hair_shadows_as_dark_as_its_declared_density(device):
    """A carpet of straight hair over a white floor, lit from straight
    above: the floor under it keeps 1 - coverage of its light, coverage
    rising with shadow_density (none at 0)."""
    rows = np.linspace(-0.5, 0.5, 41)
    strands = np.stack([np.stack([np.full(2, x), np.full(2, 0.3), np.array([-0.6, 0.6])], 1) for x in rows])
    attributes, indices = hair.ribbons(strands, root_width=0.02)
    floor_material = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)})

    def floor_light(density):
        material = Material("hair", {"shadow_density": density, "opacity": 0.0}, alpha_mode="blend",
                            double_sided=True, cast_shadows=True)
        carpet = Node("hair", mesh=Mesh([Primitive(attributes, indices, material=material)]))
        floor = mesh_node("floor", primitives.plane((3.0, 3.0)), floor_material)
        sun = looking_at("sun", (0.0, 5.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), light=Light(
            "directional", intensity=3.0, cast_shadows=True, shadow=ShadowSettings(map_size=1024, samples=16,
                                                                                      radius=2.0)))
        # 0.25 m across, ten periods of the strands, at five pixels a period
        camera = looking_at("camera", (0.0, 4.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                            camera=Camera(fov_y=2 * math.atan(0.125 / 4.0), near=1.0, far=10.0))
        view = View(Scene([carpet, floor, sun, camera]), camera, ambient=AmbientOptions((0.0,) * 3, (0.0,) * 3))
        return float_frame(device, view, (50, 50))[..., 0].mean()  # opacity 0 leaves only the shadow

    lit = 3.0 / np.pi
    none, half, full = floor_light(0.0), floor_light(0.5), floor_light(1.0)
    assert none == pytest.approx(lit, rel=0.01)
    coverage = 0.02 / 0.025  # strands 2 cm wide every 2.5 cm
    assert full == pytest.approx(lit * (1 - coverage), abs=0.03 * lit)
    assert half == pytest.approx(lit * (1 - 0.5 * coverage), abs=0.03 * lit)


def test_an_ellipsoid_head_keeps_strands_out():
    roots = hair.scalp_points(HEAD.positions * [0.7, 1.0, 0.9], HEAD.normals, HEAD.indices, SCALP, 100, seed=1)
    strands = hair.grow_strands(roots, hair.CombField(), length=0.15, segments=10, seed=2,
                                head=((0.0, 0.0, 0.0), (0.07, 0.1, 0.09)))
    assert np.linalg.norm(strands[:, 1:] / [0.07, 0.1, 0.09], axis=2).min() >= 1 - 1e-9


def test_the_transparent_pass_is_timed_on_its_own(device):
    strand = np.stack([np.zeros(5), np.linspace(-0.5, 0.5, 5), np.zeros(5)], 1)[None]
    attributes, indices = hair.ribbons(strand, root_width=0.2)
    node = Node("strand", mesh=Mesh([Primitive(attributes, indices, material=Material("hair", alpha_mode="blend"))]))
    camera = looking_at("camera", (0.0, 0.0, 2.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=1.0, near=0.1, far=5.0))
    renderer = Renderer(device, timing=True)
    target = RenderTarget(device, (32, 32), color=("srgba8",), depth="depth24")
    try:
        stats = renderer.render(View(Scene([node, camera]), camera, msaa=0), target)
    finally:
        target.release()
        renderer.release()
    assert {"scene", "transparency"} <= set(stats.gpu_ms) and stats.gpu_ms["transparency"] > 0


def test_a_strand_thinner_than_a_pixel_is_a_faint_pixel_wide_line(device):
    """Strands 0.2 and 4 pixels wide, blended over black and seen square on:
    the thin one still covers a column all along, and its light summed
    across the row is the wide one's times their widths' ratio (its coverage
    is the share of the widened ribbon that is strand)."""
    def row_light(width_px: float) -> tuple[float, int]:
        strand = np.stack([np.full(9, 0.013), np.linspace(-0.5, 0.5, 9), np.zeros(9)], 1)[None]
        attributes, indices = hair.ribbons(strand, root_width=width_px * 0.02)  # 64 px over 1.28 m
        material = Material("hair", {"root_color": (1.0, 1.0, 1.0), "tip_color": (1.0, 1.0, 1.0), "tip_fade": 0.0,
                                     "opacity": 0.5, "specular_color": (0.0, 0.0, 0.0)}, alpha_mode="blend")
        node = Node("strand", mesh=Mesh([Primitive(attributes, indices, material=material)]))
        camera = looking_at("camera", (0.0, 0.0, 2.0), (0.0, 0.0, 0.0), camera=Camera(
            projection="orthographic", xmag=0.64, ymag=0.64, near=0.1, far=5.0))
        view = View(Scene([node, camera]), camera, ambient=AmbientOptions((1.0,) * 3, (1.0,) * 3), msaa=0)
        image = float_frame(device, view, (64, 64))[..., 0]
        return float(image[20:44].sum(axis=1).mean()), int((image[32] > 0).sum())
    thin, thin_columns = row_light(0.2)
    wide, _ = row_light(4.0)
    assert thin_columns >= 1
    assert thin / wide == pytest.approx(0.2 / 4.0, rel=0.2)


def test_coverage_beyond_one_is_clamped_in_the_weighted_pass(device):
    """An unlit layer of alpha 1.5 (its declaration allows emissive values)
    covers as alpha 1 does: the revealage product never grows past one."""
    def centre(alpha):
        material = Material("test_unlit_layered", {"color": (0.8, 0.4, 0.2, alpha)}, alpha_mode="blend")
        layer = mesh_node("layer", primitives.plane((4.0, 4.0)), material, translation=(0.0, 0.0, -2.0),
                          rotation=transforms.quaternion_from_axis_angle((1, 0, 0), math.pi / 2))
        camera = Node("camera", camera=Camera(fov_y=0.5, near=0.5, far=10.0))
        return float_frame(device, View(Scene([layer, camera]), camera, background=(0.2, 0.2, 0.2)), (8, 8))[4, 4]
    np.testing.assert_allclose(centre(1.5), centre(1.0), atol=1e-6)
    np.testing.assert_allclose(centre(1.0), (0.8, 0.4, 0.2), atol=1e-5)


def test_the_highlight_fades_where_the_half_vector_leans_back_along_the_strand(device):
    """Kajiya-Kay's lobe is pow(sin(t, h), e) times smoothstep(-1, 0, t.h), which dims it where the half
    vector leans back against the strand's direction: at two points of the arc placed symmetrically
    about its top, t.h = +0.549 and -0.549, the sines are equal and the far one is 0.427 times as
    bright (the mistake: that factor dropped, which made them equal)."""
    material = Material("hair", {"root_color": (0.0,) * 3, "tip_color": (0.0,) * 3, "specular_exponent": 8.0},
                        double_sided=True)
    size = (160, 120)
    image = float_frame(device, arc_view(material, (0.0, 1.0, 0.2)), size)[..., 0]

    def brightest_near(phi):
        x, y = math.cos(phi), math.sin(phi)
        column = int((x / 1.2 + 1) / 2 * size[0])
        row = int((1 - (y - 0.5) / 0.9) / 2 * size[1])
        return image[row - 3:row + 4, column - 3:column + 4].max()
    forward, backward = brightest_near(math.radians(30)), brightest_near(math.radians(150))
    h = np.array([0.0, 1.0, 0.2]) / np.linalg.norm([0.0, 1.0, 0.2]) + [0.0, 0.0, 1.0]
    h /= np.linalg.norm(h)
    t_h = math.cos(math.radians(30)) * h[1]
    s = (1.0 - t_h)  # smoothstep(-1, 0, -t_h) = 3 s^2 - 2 s^3 with s = 1 - t_h
    expected = 3 * s * s - 2 * s * s * s
    assert forward > 0.01
    assert backward / forward == pytest.approx(expected, abs=0.03)
