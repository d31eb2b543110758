"""Transforms against analytic values, and procedural meshes' invariants."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.geometry.textures import checkerboard, concrete, earth, letter_tile, stripes, wood_planks


def test_perspective_maps_the_near_and_far_planes_to_ndc_depth_minus_one_and_one():
    proj = transforms.perspective(np.radians(60), 1.5, 0.5, 20.0)
    near_far = transforms.transform_points(proj, [[0, 0, -0.5], [0, 0, -20.0]])
    np.testing.assert_allclose(near_far[:, 2], [-1, 1], atol=1e-6)
    # The top edge of the frustum at distance d is at d * tan(fov / 2).
    d = 3.0
    top = transforms.transform_points(proj, [[0, d * np.tan(np.radians(30)), -d]])
    np.testing.assert_allclose(top[0, 1], 1.0, atol=1e-6)
    right = transforms.transform_points(proj, [[1.5 * d * np.tan(np.radians(30)), 0, -d]])
    np.testing.assert_allclose(right[0, 0], 1.0, atol=1e-6)


def test_orthographic_maps_its_box_to_the_ndc_cube():
    proj = transforms.orthographic(-2, 4, -1, 3, 1, 11)
    corners = transforms.transform_points(proj, [[-2, -1, -1], [4, 3, -11]])
    np.testing.assert_allclose(corners, [[-1, -1, -1], [1, 1, 1]], atol=1e-6)


def test_look_at_puts_the_eye_at_the_origin_and_the_target_down_minus_z():
    eye, target = np.array([3.0, 2.0, 5.0]), np.array([-1.0, 0.5, 0.0])
    view = transforms.look_at(eye, target)
    p = transforms.transform_points(view, [eye, target])
    np.testing.assert_allclose(p[0], 0, atol=1e-5)
    np.testing.assert_allclose(p[1], [0, 0, -np.linalg.norm(target - eye)], atol=1e-5)
    np.testing.assert_allclose(view[:3, :3] @ view[:3, :3].T, np.eye(3), atol=1e-6)
    up = transforms.transform_points(view, [eye + [0, 1, 0]])[0]
    assert up[1] > 0  # world up stays up on screen
    with pytest.raises(ConfigError):
        transforms.look_at(eye, eye)
    with pytest.raises(ConfigError):
        transforms.look_at((0, 0, 0), (0, 5, 0))


def test_rotation_follows_the_right_hand_rule():
    r = transforms.rotation((0, 0, 1), np.pi / 2)
    np.testing.assert_allclose(r[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-6)
    r = transforms.rotation((0, 1, 0), np.pi / 2)
    np.testing.assert_allclose(r[:3, :3] @ [0, 0, 1], [1, 0, 0], atol=1e-6)
    with pytest.raises(ConfigError):
        transforms.rotation((0, 0, 0), 1.0)


def test_normal_matrix_keeps_normals_perpendicular_under_non_uniform_scale():
    model = transforms.scaling((3.0, 1.0, 0.5)) @ transforms.rotation((1, 1, 0), 0.7)
    tangent = np.array([1.0, -1.0, 0.3])
    normal = np.cross(tangent, [0.2, 0.4, 1.0])
    t2 = model[:3, :3] @ tangent
    n2 = transforms.normal_matrix(model) @ normal
    assert abs(np.dot(t2, n2)) < 1e-5


def test_translation_and_scaling():
    m = transforms.translation((1, 2, 3)) @ transforms.scaling(2)
    np.testing.assert_allclose(transforms.transform_points(m, [[1, 1, 1]]), [[3, 4, 5]])


@pytest.mark.parametrize("mesh", [primitives.box((1.0, 2.0, 3.0)), primitives.uv_sphere(0.7, 24, 12),
                                  primitives.plane((2.0, 4.0), segments=3), primitives.cylinder(0.3, 1.2, 12),
                                  primitives.lathe([(0, 0), (0.5, 0.2), (0.2, 1.0), (0, 1.1)], 16),
                                  primitives.loft([primitives.superellipse(1.0 + 0.2 * k, 0.6, 4.0, 24)
                                                   for k in range(4)], [0.0, 0.5, 1.2, 2.0]),
                                  primitives.loft([primitives.superellipse(0.5, 0.4 - 0.05 * k, 3.0, 12, arc=(0, np.pi))
                                                   for k in range(3)], [0.0, 0.3, 0.6], closed=False)],
                         ids=["box", "sphere", "plane", "cylinder", "lathe", "loft", "open loft"])
def test_meshes_wind_counter_clockwise_seen_from_outside(mesh):
    p = mesh.positions.astype(np.float64)
    a, b, c = p[mesh.indices[:, 0]], p[mesh.indices[:, 1]], p[mesh.indices[:, 2]]
    face_normals = np.cross(b - a, c - a)
    vertex_normals = mesh.normals[mesh.indices].mean(axis=1)
    assert np.all(np.sum(face_normals * vertex_normals, axis=1) > 0)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    assert mesh.texcoords.min() >= 0.0 and mesh.texcoords.max() <= 1.0
    assert mesh.indices.max() < mesh.vertex_count


def test_a_loft_passes_through_its_sections_with_normals_outwards():
    """Each station's ring is its section (a superellipse of the asked size: x^4 + y^4 = 1 scaled), the
    side's normals point away from the axis, the caps face along it, and u and v run as documented."""
    widths, stations = [1.0, 1.4, 0.8], np.array([-1.0, 0.2, 1.0])
    sections = [primitives.superellipse(w, 0.6, 4.0, 32, centre=(0.0, 1.0)) for w in widths]
    mesh = primitives.loft(sections, stations)
    ring = 33  # the seam repeated
    side = mesh.positions[:3 * ring].reshape(3, ring, 3)
    for k, width in enumerate(widths):
        np.testing.assert_allclose(side[k, :, 2], stations[k])
        x, y = side[k, :, 0] / (width / 2), (side[k, :, 1] - 1.0) / 0.3
        np.testing.assert_allclose(x ** 4 + y ** 4, 1.0, atol=1e-5)
    normals = mesh.normals[:3 * ring].reshape(3, ring, 3)
    assert np.all(np.sum(normals[..., :2] * (side[..., :2] - (0.0, 1.0)), axis=-1) > 0)
    caps = mesh.normals[3 * ring:]
    assert set(np.round(caps[:, 2]).tolist()) == {-1.0, 1.0} and np.allclose(caps[:, :2], 0.0)
    uv = mesh.texcoords[:3 * ring].reshape(3, ring, 2)
    np.testing.assert_allclose(uv[:, 0, 0], 0.0) and np.testing.assert_allclose(uv[:, -1, 0], 1.0)
    np.testing.assert_allclose(uv[:, 0, 1], [0.0, 0.6, 1.0])
    plain, tapered = primitives.superellipse(1.0, 1.0, 2.0, 8), primitives.superellipse(1.0, 1.0, 2.0, 8, taper=0.5)
    np.testing.assert_allclose(tapered[:, 1], plain[:, 1])  # narrowed towards the top, the bottom half as it was
    np.testing.assert_allclose(tapered[:, 0], plain[:, 0] * (1 - 0.5 * np.maximum(plain[:, 1] / 0.5, 0.0)), atol=1e-12)
    assert abs(tapered[1, 0]) < abs(plain[1, 0]) and tapered[7, 0] == plain[7, 0]
    with pytest.raises(ConfigError):
        primitives.loft(sections, [0.0, 0.0, 1.0])  # stations must increase
    with pytest.raises(ConfigError):
        primitives.superellipse(0.0, 1.0)


def test_box_sphere_and_plane_shapes():
    box = primitives.box((1.0, 2.0, 3.0))
    assert (box.vertex_count, box.triangle_count) == (24, 12)
    lo, hi = box.bounds()
    np.testing.assert_allclose(hi - lo, [1, 2, 3])
    sphere = primitives.uv_sphere(0.7, 24, 12)
    np.testing.assert_allclose(np.linalg.norm(sphere.positions, axis=1), 0.7, atol=1e-6)
    assert sphere.triangle_count == 24 * 12 * 2 - 2 * 24  # the poles' degenerate halves dropped
    plane = primitives.plane((2.0, 4.0), segments=3)
    assert plane.triangle_count == 18
    np.testing.assert_allclose(plane.positions[:, 1], 0.0)
    # The texture's top edge (v = 0) lies at -Z.
    assert plane.positions[plane.texcoords[:, 1] == 0.0, 2].max() == -2.0
    with pytest.raises(ConfigError):
        primitives.uv_sphere(1.0, 2, 2)
    with pytest.raises(ConfigError):
        primitives.plane(segments=0)


def test_checkerboard():
    board = checkerboard(8, 4, (255, 0, 0, 255), (0, 0, 255, 255))
    assert board.shape == (8, 8, 4) and board.dtype == np.uint8
    assert board[0, 0].tolist() == [255, 0, 0, 255]
    assert board[0, 2].tolist() == [0, 0, 255, 255]
    assert board[2, 2].tolist() == [255, 0, 0, 255]
    with pytest.raises(ConfigError):
        checkerboard(10, 4)


def test_a_lathed_surface_lies_on_its_profile_with_normals_across_it():
    profile = np.array([(0.0, 0.0), (0.5, 0.2), (0.2, 1.0), (0.0, 1.1)])
    mesh = primitives.lathe(profile, 16)
    p = mesh.positions.astype(np.float64)
    radius, height = np.hypot(p[:, 0], p[:, 2]), p[:, 1]
    # every vertex is a profile point swept round the axis
    distance = np.min(np.hypot(radius[:, None] - profile[None, :, 0], height[:, None] - profile[None, :, 1]), axis=1)
    np.testing.assert_allclose(distance, 0.0, atol=1e-6)
    # at the middle point the normal is perpendicular to the profile's chord through it
    at = np.isclose(height, 0.2) & np.isclose(radius, 0.5)
    chord = np.array([0.2 - 0.0, 1.0 - 0.0])  # from the first point to the third, in (radius, height)
    n = mesh.normals[at].astype(np.float64)
    radial = np.hypot(n[:, 0], n[:, 2])
    across = np.stack([radial, n[:, 1]], -1) @ (np.array([chord[1], -chord[0]]) / np.linalg.norm(chord))
    assert across.min() > 0.9


def test_a_grid_covers_the_unit_square_once_with_triangles_wound_alike():
    uv, triangles = primitives.grid(3, 2)
    assert uv.shape == (12, 2) and triangles.shape == (12, 3)
    np.testing.assert_allclose(uv[[0, 3, 8, 11]], [[0, 0], [1, 0], [0, 1], [1, 1]])
    a, b, c = (uv[triangles[:, k]] for k in range(3))
    signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(signed < 0)  # one winding: counter-clockwise with v running down
    assert np.abs(signed).sum() == pytest.approx(1.0)  # the square, once


def test_a_smoothed_profile_runs_through_its_points_evenly_without_overshoot():
    profile = np.array([(0.0, 0.0), (0.5, 0.1), (0.52, 0.6), (0.2, 0.9), (0.0, 1.0)])
    smooth = primitives.smooth_profile(profile, 200)
    assert smooth.shape == (200, 2)
    np.testing.assert_allclose(smooth[[0, -1]], profile[[0, -1]], atol=1e-12)
    nearest = np.min(np.linalg.norm(smooth[:, None] - profile[None], axis=2), axis=0)
    assert nearest.max() < 0.01  # it passes (within its spacing) through every point
    steps = np.linalg.norm(np.diff(smooth, axis=0), axis=1)
    assert steps.max() / steps.min() < 1.02  # evenly along its length
    assert smooth[:, 0].min() >= 0.0 and smooth[:, 0].max() <= 0.52 + 1e-12  # no radius past the points'
    with pytest.raises(ConfigError):
        primitives.smooth_profile([(0.0, 0.0), (0.0, 0.0), (1.0, 1.0)], 10)


def test_a_partial_sweep_is_an_open_arch():
    profile = [(0.4, -0.1), (0.45, -0.1), (0.45, 0.1), (0.4, 0.1)]
    mesh = primitives.lathe(profile, 12, sweep=np.pi)
    p = mesh.positions.astype(np.float64)
    angle = np.arctan2(p[:, 0], p[:, 2])  # from +Z towards +X
    assert angle.min() > -1e-6 and angle.max() == pytest.approx(np.pi, abs=1e-6)  # half a turn, no more
    assert (p[:, 0] >= -1e-6).all()  # the arch stands on one side of the axis
    with pytest.raises(ConfigError):
        primitives.lathe(profile, 12, sweep=0.0)


def test_a_rounded_box_is_its_inner_box_grown_by_the_radius():
    """Every vertex lies at the radius from the inner box (the box shrunk by the radius), its normal the
    direction from the nearest inner point; the triangles face outwards; each face spans [0, 1]."""
    size, radius = np.array([1.8, 1.3, 1.5]), 0.12
    mesh = primitives.rounded_box(size, radius, 4)
    p, n = mesh.positions.astype(np.float64), mesh.normals.astype(np.float64)
    inner = size / 2 - radius
    core = np.clip(p, -inner, inner)
    np.testing.assert_allclose(np.linalg.norm(p - core, axis=1), radius, atol=1e-6)
    np.testing.assert_allclose(n, (p - core) / radius, atol=1e-5)
    lo, hi = mesh.bounds()
    np.testing.assert_allclose(hi - lo, size, atol=1e-6)
    i = mesh.indices
    facing = np.einsum("ij,ij->i", np.cross(p[i[:, 1]] - p[i[:, 0]], p[i[:, 2]] - p[i[:, 0]]), n[i].mean(axis=1))
    assert (facing > 0).all()
    assert mesh.texcoords.min() == 0.0 and mesh.texcoords.max() == 1.0
    assert mesh.vertex_count == 6 * (2 * 4 + 2) ** 2
    # A face's texture edge is halfway round its edges: the top face's u = 0 side (towards -X, as box's
    # top face lies) has normals at 45 degrees between +Y and -X.
    top = slice(2 * 100, 3 * 100)  # faces in box's order, 100 vertices each
    edge = mesh.texcoords[top, 0] == 0.0
    np.testing.assert_allclose(n[top][edge, 1], -n[top][edge, 0], atol=1e-6)
    assert edge.sum() == 10 and (n[top][edge, 1] > 0.5).all()
    with pytest.raises(ConfigError):
        primitives.rounded_box(size, 0.7)  # more than half the smallest side


def test_a_cylinder_has_flat_caps_and_straight_sides():
    mesh = primitives.cylinder(0.3, 1.2, 12)
    lo, hi = mesh.bounds()
    np.testing.assert_allclose(hi[1] - lo[1], 1.2, atol=1e-6)
    np.testing.assert_allclose(hi[[0, 2]], 0.3, atol=1e-6)
    n = mesh.normals
    caps = np.abs(mesh.positions[:, 1]) > 0.599
    sides = np.abs(n[:, 1]) < 1e-6
    assert set(np.round(n[caps & ~sides, 1], 6)) == {-1.0, 1.0}
    np.testing.assert_allclose(np.hypot(n[sides, 0], n[sides, 2]), 1.0, atol=1e-6)
    with pytest.raises(ConfigError):
        primitives.cylinder(0.0, 1.0)
    with pytest.raises(ConfigError):
        primitives.lathe([(0.0, 0.0), (0.0, 0.0)])


def test_procedural_textures():
    wood = wood_planks(64, 4, seed=2)
    assert wood.shape == (64, 64, 4) and wood.dtype == np.uint8 and (wood[..., 3] == 255).all()
    assert not np.array_equal(wood, wood_planks(64, 4, seed=3))
    np.testing.assert_array_equal(wood, wood_planks(64, 4, seed=2))  # fixed parameters, fixed texture
    assert wood[16, :, 0].mean() < wood[8, :, 0].mean()  # the seam between the first two planks is dark
    tile = letter_tile("A", size=64, background=(200, 0, 0), ink=(255, 255, 255), border=4)
    assert tile[1, 1].tolist() == [255, 255, 255, 255] and tile[8, 8].tolist() == [200, 0, 0, 255]
    assert (tile[20:44, 20:44, 1] > 128).any()  # some ink of the letter at the centre
    band = stripes(8, ((255, 0, 0), (0, 0, 255)))
    assert band[3, 0].tolist() == [255, 0, 0, 255] and band[3, 7].tolist() == [0, 0, 255, 255]
    with pytest.raises(ConfigError):
        wood_planks(60, 7)



@pytest.mark.parametrize("make, joint", [(earth, 0), (concrete, 1)])
def test_ground_textures_tile_vary_and_are_seeded(make, joint):
    """Bare ground and a concrete slab: seamless where they wrap (the step across the seam, past a slab's
    joint, no bigger than steps inside), their tones apart (soil, straw and stones; aggregate and stains),
    one image a seed; a slab's joint darker than the slab."""
    ground = make(128, seed=5).astype(np.float64)
    assert ground.shape == (128, 128, 4) and np.all(ground[..., 3] == 255)
    inside = np.abs(np.diff(ground[joint:, joint:, :3], axis=1)).mean()
    seam = np.abs(ground[joint:, joint, :3] - ground[joint:, -1, :3]).mean()
    assert seam < 2.0 * inside
    brightness = ground[..., :3].mean(-1)
    assert np.percentile(brightness, 95) - np.percentile(brightness, 5) > 20
    assert np.array_equal(make(64, seed=5), make(64, seed=5)) and not np.array_equal(make(64, seed=5), make(64, seed=6))
    if joint:
        assert brightness[0].mean() < 0.7 * brightness[joint:].mean()
    with pytest.raises(ConfigError):
        make(16)

def test_bokeh_discs_lie_in_their_band_over_the_floor_round_on_the_sphere_and_wrap():
    from demoengine.colorspace import srgb_decode
    from demoengine.geometry.textures import bokeh
    image = bokeh(256, 60, 3, band=(0.4, 0.6), floor=0.2)
    linear = srgb_decode(image[..., :3].astype(np.float64) / 255)
    assert image.shape == (256, 256, 4) and np.all(image[..., 3] == 255)
    lit = linear.max(-1) > 0.2 * 1.05
    rows = np.flatnonzero(lit.any(axis=1))
    assert rows.min() >= 0.4 * 256 - 256 * 0.015 - 2 and rows.max() <= 0.6 * 256 + 256 * 0.015 + 2  # the band
    np.testing.assert_allclose(linear[:int(0.3 * 256)], 0.2, atol=0.01)  # the floor, where no disc is
    assert linear.max() > 0.4 and lit.mean() > 0.005  # 60 small discs
    one = bokeh(256, 1, 11).astype(np.float64)
    spot = one[..., :3].max(-1) > one[..., :3].max(-1).min() + 10
    height, width = np.ptp(np.nonzero(spot)[0]), np.ptp(np.nonzero(spot)[1])
    assert width < 256 / 2 and abs(height - 2 * width) <= 3 or width >= 256 / 2  # round on the sphere (or wrapped)
    assert np.array_equal(bokeh(64, 5, 1), bokeh(64, 5, 1)) and not np.array_equal(bokeh(64, 5, 1), bokeh(64, 5, 2))
    with pytest.raises(ConfigError):
        bokeh(16)


def test_normalized_integers_become_the_fractions_gltf_defines():
    from demoengine.normalized import to_fractions
    np.testing.assert_array_equal(to_fractions(np.array([0, 51, 255], np.uint8)), np.float32([0.0, 0.2, 1.0]))
    np.testing.assert_array_equal(to_fractions(np.array([-128, -127, 0, 127], np.int8)),
                                  np.float32([-1.0, -1.0, 0.0, 1.0]))  # -128 clamps to -1
    assert to_fractions(np.array([65535], np.uint16), np.float64).dtype == np.float64


def test_vertex_normals_of_a_sphere_point_outwards_and_follow_a_sculpt():
    from demoengine.geometry.primitives import uv_sphere, vertex_normals
    sphere = uv_sphere(1.0, 48, 24)
    normals = vertex_normals(sphere.positions, sphere.indices)
    u, v = sphere.texcoords[:, 0], sphere.texcoords[:, 1]
    used = (u > 0) & (u < 1) & (v > 0.05) & (v < 0.95)  # the seam's and poles' copies see one side only
    np.testing.assert_allclose(normals[used], sphere.normals[used], atol=0.015)  # a grid of split quads
    squashed = vertex_normals(sphere.positions * [1.0, 0.25, 1.0], sphere.indices)  # flattened: normals lean up
    assert np.abs(squashed[used, 1]).mean() > np.abs(normals[used, 1]).mean() + 0.2


def test_a_rotation_matrix_gives_back_its_quaternion():
    rng = np.random.default_rng(5)
    quaternions = rng.normal(size=(500, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    quaternions[quaternions[:, 3] < 0] *= -1  # the w >= 0 one of each pair
    for q in quaternions:
        np.testing.assert_allclose(transforms.quaternion_from_matrix(transforms.quaternion_to_matrix(q)), q,
                                   atol=1e-9)
    for axis in np.eye(3):  # half turns, where the trace is -1 and w = 0
        half = transforms.quaternion_to_matrix(transforms.quaternion_from_axis_angle(axis, np.pi))
        np.testing.assert_allclose(transforms.quaternion_to_matrix(transforms.quaternion_from_matrix(half)), half,
                                   atol=1e-9)
    look = transforms.look_at((1.0, 2.0, 3.0), (0.0, 0.5, -1.0))  # a 4x4 with a translation
    rotation = transforms.quaternion_to_matrix(transforms.quaternion_from_matrix(look))
    np.testing.assert_allclose(rotation, look[:3, :3], atol=1e-6)  # look_at is single precision



def test_a_matrix_comes_apart_into_the_translation_rotation_and_scale_it_was_made_of():
    q = transforms.quaternion_from_axis_angle((1.0, 2.0, 0.5), 0.8)
    made = transforms.compose_trs(np.array([[1.0, -2.0, 3.0]]), q[None], np.array([[2.0, 0.5, 1.5]]))[0]
    t, r, s = transforms.decompose(made)
    np.testing.assert_allclose(t, (1.0, -2.0, 3.0), atol=1e-12)
    np.testing.assert_allclose(r, q if q[3] >= 0 else -q, atol=1e-12)
    np.testing.assert_allclose(s, (2.0, 0.5, 1.5), atol=1e-12)


def test_hide_tiles_along_u_has_a_darker_stitched_belt_and_is_seeded():
    """A hide for cloth: seamless where u wraps; its top rows (the belt) darker than the hide, with
    light stitches on the belt; one image a seed; sizes it cannot draw refused."""
    from demoengine.geometry.textures import hide
    image = hide(128, seed=2, belt=0.2).astype(np.float64)
    assert image.shape == (128, 128, 4) and np.all(image[..., 3] == 255)
    below = image[40:, :, :3]
    inside = np.abs(np.diff(below, axis=1)).mean()
    assert np.abs(below[:, 0] - below[:, -1]).mean() < 2.0 * inside
    brightness = image[..., :3].mean(-1)
    belt = brightness[:25]
    assert np.median(belt) < 0.8 * np.median(brightness[40:])
    assert belt.max() > brightness[40:].max()  # the stitches, lighter than any hide
    assert np.array_equal(hide(64, seed=1), hide(64, seed=1)) and not np.array_equal(hide(64, seed=1), hide(64, seed=2))
    for size, share in ((16, 0.15), (64, 0.0), (64, 0.6)):
        with pytest.raises(ConfigError):
            hide(size, belt=share)


def test_a_tube_rings_its_curve_at_its_radius_facing_out_and_joins_keep_their_triangles():
    """Every ring of a tube lies at its radius from a point of the smooth curve through the path's
    points, square to the curve, its normals unit and outwards, triangles wound outwards; the radius runs
    from the first point's to the last's, v from 0 to 1. Joined meshes keep their vertices and triangles."""
    path = [(0.0, 0.0, 0.0), (0.3, 0.1, 0.0), (0.6, 0.3, 0.2), (0.7, 0.6, 0.3)]
    tube = primitives.tube(path, (0.05, 0.04, 0.03, 0.01), count=24, segments=10)
    rings = tube.positions.reshape(24, 11, 3).astype(np.float64)
    normals = tube.normals.reshape(24, 11, 3).astype(np.float64)
    centres = rings[:, :-1].mean(axis=1)
    radius = np.linalg.norm(rings - centres[:, None], axis=2)
    np.testing.assert_allclose(radius, radius[:, :1] * np.ones((1, 11)), rtol=1e-4)
    np.testing.assert_allclose(radius[[0, -1], 0], [0.05, 0.01], rtol=1e-4)
    np.testing.assert_allclose(centres[[0, -1]], np.array(path)[[0, -1]], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-5)
    np.testing.assert_allclose(np.einsum("rkc,rkc->rk", normals, rings - centres[:, None]), radius, rtol=1e-3)
    tangent = np.gradient(centres, axis=0)
    assert np.abs(np.einsum("rkc,rc->rk", normals, tangent / np.linalg.norm(tangent, axis=1, keepdims=True))).max() \
        < 0.02
    corners = tube.positions[tube.indices].astype(np.float64)
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert np.all(np.einsum("tc,tc->t", face, tube.normals[tube.indices].sum(axis=1)) > 0)
    assert tube.texcoords[:, 1].min() == 0.0 and tube.texcoords[:, 1].max() == 1.0
    even = primitives.tube(path, 0.02, count=12, segments=8).positions.reshape(12, 9, 3).astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(even - even[:, :-1].mean(axis=1, keepdims=True), axis=2), 0.02,
                               rtol=1e-4)  # one radius for the whole tube
    with pytest.raises(ConfigError):
        primitives.tube([(0, 0, 0), (0, 0, 0)], 0.1)
    with pytest.raises(ConfigError):
        primitives.tube(path, -0.1)
    box = primitives.box()
    both = primitives.join([tube, box])
    assert both.vertex_count == tube.vertex_count + box.vertex_count
    np.testing.assert_array_equal(both.indices[len(tube.indices):], box.indices + tube.vertex_count)
    np.testing.assert_array_equal(both.positions[tube.vertex_count:], box.positions)
    with pytest.raises(ConfigError):
        primitives.join([])


def test_a_leaf_is_opaque_on_its_blade_and_stalk_and_clear_round_it():
    """The leaf's alpha: its stalk at the bottom middle and the middle of its blade opaque, the corners and
    the sides by its tip clear; the blade widest below its middle; green; one image a seed."""
    from demoengine.geometry.textures import leaf
    image = leaf(64, seed=3)
    alpha = image[..., 3] > 0
    assert image.shape == (64, 64, 4) and alpha[-1, 32] and alpha[32, 32] and alpha[1, 31:33].any()
    assert not alpha[0, 0] and not alpha[-1, 0] and not alpha[0, -1] and not alpha[4, 8]
    widths = alpha.sum(axis=1)
    assert 32 < np.flatnonzero(widths == widths.max()).mean() < 56  # rows run down from the tip: widest below
    blade = image[alpha][:, :3].astype(int)
    assert np.all(blade[:, 1] > blade[:, 0]) and np.all(blade[:, 1] > blade[:, 2])
    assert np.array_equal(leaf(32, seed=1), leaf(32, seed=1)) and not np.array_equal(leaf(32, seed=1), leaf(32, seed=2))
    with pytest.raises(ConfigError):
        leaf(8)


def test_rust_grain_tiles_and_its_pits_are_dark_and_low():
    from demoengine.geometry.textures import rust_grain
    grain = rust_grain(64, pits=40)
    assert grain.shape == (64, 64, 4) and grain.dtype == np.float32 and 0.0 <= grain.min() and grain.max() <= 1.0
    assert np.all(grain[..., 3] == 1.0)
    inner = np.abs(np.diff(grain[..., :3], axis=0)).mean()
    seam = np.abs(grain[0, :, :3] - grain[-1, :, :3]).mean()  # the last row runs on into the first
    assert seam < 2.5 * inner
    albedo, height = grain[..., 0], grain[..., 2]
    pits = height < np.percentile(height, 3)
    assert albedo[pits].mean() < 0.8 * albedo[~pits].mean()  # pits are the darkest and the lowest
    assert np.ptp(grain[..., 1]) > 0.5  # the reveal shift spans most of its range
    with pytest.raises(ConfigError, match="rust grain"):
        rust_grain(8)


def test_texcoords_in_metres_scale_each_piece_by_its_own_lengths():
    plane = primitives.plane((2.0, 3.0), segments=4)
    np.testing.assert_allclose(plane.texcoords_in_metres(), plane.texcoords * (2.0, 3.0), rtol=1e-6)
    stretched = transforms.scaling((0.5, 1.0, 4.0))  # the plane lies in x, z
    np.testing.assert_allclose(plane.texcoords_in_metres(stretched), plane.texcoords * (1.0, 12.0), rtol=1e-6)
    box = primitives.box((1.0, 2.0, 4.0))  # six faces, each its own [0, 1] square
    metres = box.texcoords_in_metres()
    for face in range(6):
        rows = slice(4 * face, 4 * face + 4)
        extent = np.ptp(box.positions[rows], axis=0)
        assert sorted(np.ptp(metres[rows], axis=0).round(6).tolist()) == sorted(extent[extent > 0].tolist())
    flat = primitives.MeshData(plane.positions, plane.normals, np.zeros_like(plane.texcoords), plane.indices)
    with pytest.raises(ConfigError, match="span no area"):
        flat.texcoords_in_metres()
