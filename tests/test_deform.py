"""Morph targets and skinning: the NumPy reference against the formulas,
the GPU's deformed vertices against the reference on random rigs, bounds
that follow the pose, limits, and deformed meshes in pictures and shadows."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from demoengine import io
from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.geometry.deform import cofactor, cofactor_and_determinant, morph, skin, skin_matrices
from demoengine.io.extensions import AssetWarning
from demoengine.gpu import FullscreenPass
from demoengine.render import AmbientOptions, View
from demoengine.render.post import PostPass
from demoengine.scene import Light, Material, Mesh, Node, Primitive, Scene, ShadowSettings, Skin
from demoengine.scene.pose import joint_matrices, morph_weights, pose

from scenes import hdr_frame, mesh_node, placed, top_down_camera, top_down_pixel


def random_rotation(rng) -> tuple:
    q = rng.normal(size=4)
    return tuple(q / np.linalg.norm(q))


# -- the CPU reference ---------------------------------------------------------------------------
def test_skinning_blends_the_joints_transforms_by_weight():
    rng = np.random.default_rng(0)
    matrices = np.stack([transforms.compose_trs(rng.normal(size=3), np.asarray(random_rotation(rng)),
                                                rng.uniform(0.5, 2.0, 3)) for _ in range(5)])
    points, normals = rng.normal(size=(40, 3)), rng.normal(size=(40, 3))
    joints = rng.integers(0, 5, size=(40, 3))
    weights = rng.random((40, 3))
    weights /= weights.sum(axis=1, keepdims=True)
    skinned, skinned_normals, _ = skin(points, joints, weights, matrices, normals=normals)
    homogeneous = np.c_[points, np.ones(40)]
    blended = sum(weights[:, k, None] * np.einsum("nij,nj->ni", matrices[joints[:, k]], homogeneous)[:, :3]
                  for k in range(3))
    np.testing.assert_allclose(skinned, blended, atol=1e-12)  # a position blends linearly: both forms agree
    summed = np.einsum("nk,nkij->nij", weights, matrices[joints])[:, :3, :3]
    expected = np.einsum("nji,nj->ni", np.linalg.inv(summed), normals)  # the inverse transpose
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(skinned_normals, expected, atol=1e-10)


def stretched_joints(rng, count: int) -> np.ndarray:
    """Random joint matrices, every other one with a non-uniform scale (UsdSkel blends those apart)."""
    return np.stack([transforms.compose_trs(rng.normal(size=3), np.asarray(random_rotation(rng)),
                                            rng.uniform(0.5, 1.5, 3) if j % 2 else np.ones(3)) for j in range(count)])


@pytest.mark.parametrize("scaled", [False, True])
def test_dual_quaternion_skinning_is_usdskels(scaled):
    """Against Pixar's UsdSkel.SkinPoints(dualQuaternion) on 300 points of four random influences of
    six random joints (rigid, or every other joint with non-uniform scale), and one joint alone moves a
    point as its matrix does; linear skinning of the same pose differs (it is a real test of the method)."""
    pytest.importorskip("pxr")
    from pxr import Gf, UsdSkel, Vt
    rng = np.random.default_rng(7)
    matrices = stretched_joints(rng, 6) if scaled else np.stack(
        [transforms.compose_trs(rng.normal(size=3), np.asarray(random_rotation(rng)), np.ones(3)) for _ in range(6)])
    points = rng.normal(size=(300, 3))
    joints = np.array([rng.choice(6, 4, replace=False) for _ in range(300)])
    weights = rng.random((300, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    ours, _, _ = skin(points, joints, weights, matrices, method="dual_quaternion")
    theirs = Vt.Vec3fArray([Gf.Vec3f(*p) for p in points])
    assert UsdSkel.SkinPoints(UsdSkel.Tokens.dualQuaternion, Gf.Matrix4d(1),
                              Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in matrices]),
                              Vt.IntArray(joints.ravel().tolist()), Vt.FloatArray(weights.ravel().tolist()), 4, theirs)
    np.testing.assert_allclose(ours, np.array(theirs), atol=2e-6 * np.abs(ours).max())
    linear, _, _ = skin(points, joints, weights, matrices)
    assert np.abs(linear - ours).max() > 0.1
    alone, _, _ = skin(points, np.zeros((300, 1), np.int64), np.ones((300, 1)), matrices, method="dual_quaternion")
    np.testing.assert_allclose(alone, points @ matrices[0, :3, :3].T + matrices[0, :3, 3], atol=1e-12)


def test_dual_quaternions_keep_a_twisted_joints_volume():
    """A point halfway between a joint at rest and one turned 180 degrees about the bone: linear skinning
    collapses it onto the bone (the candy wrapper), dual quaternions keep it at its distance, turned 90
    degrees; and its normal turns with it."""
    matrices = np.stack([np.eye(4), transforms.rotation((1, 0, 0), math.pi * 0.999)])
    point, normal = np.array([[0.5, 1.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    halves = (np.array([[0, 1]]), np.array([[0.5, 0.5]]))
    linear, _, _ = skin(point, *halves, matrices)
    dual, turned, _ = skin(point, *halves, matrices, normals=normal, method="dual_quaternion")
    assert np.linalg.norm(linear[0, 1:]) < 0.01
    np.testing.assert_allclose(dual[0], [0.5, 0.0, 1.0], atol=2e-3)
    np.testing.assert_allclose(turned[0], [0.0, 0.0, 1.0], atol=2e-3)
    with pytest.raises(ConfigError, match="skinning method 'spline'"):
        skin(point, *halves, matrices, method="spline")
    with pytest.raises(ConfigError, match="skinning method 'spline'"):
        Skin([Node("j")], method="spline")


def test_the_posed_box_of_a_dual_quaternion_skin_holds_its_points():
    """The box culling uses for a dual-quaternion skin (the joints' boxes widened for the screw's bulge)
    holds every posed vertex: a ring of points half on a joint at rest, half on one turned 150 degrees,
    whose blend swings out of both joints' boxes (a box for linear skinning does not hold them), and
    random poses of the random rig."""
    from demoengine.scene.pose import posed_box, posed_points_box

    def holds(node, primitive):
        node.scene.update()
        (lo, hi), (points_lo, points_hi) = posed_box(node, primitive), posed_points_box(node, primitive)
        return bool((lo <= points_lo + 1e-9).all() and (hi >= points_hi - 1e-9).all())
    angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
    ring = np.c_[np.full(8, 0.5), 0.05 * np.cos(angles), 0.05 * np.sin(angles)].astype(np.float32)
    halves = {"JOINTS_0": np.tile(np.uint16([0, 1, 0, 0]), (8, 1)),
              "WEIGHTS_0": np.tile(np.float32([0.5, 0.5, 0, 0]), (8, 1))}
    primitive = Primitive({"POSITION": ring, **halves}, mode="points")
    rest = Node("rest")
    turned = rest.add(Node("turned", rotation=transforms.quaternion_from_axis_angle((0, 1, 0), math.radians(150))))
    body = Node("body", mesh=Mesh([primitive]), skin=Skin([rest, turned], method="dual_quaternion"))
    Scene([rest, body])
    assert holds(body, primitive)
    points_lo, points_hi = posed_points_box(body, primitive)
    body.skin.method = "linear"
    linear_lo, linear_hi = posed_box(body, primitive)  # the joints' own boxes: the blend left them
    assert (linear_lo > points_lo + 0.1).any() or (linear_hi < points_hi - 0.1).any()
    rng = np.random.default_rng(5)
    node, primitive = rig(rng, 4, 0, method="dual_quaternion")
    for _ in range(8):
        for joint in node.skin.joints:
            joint.rotation = random_rotation(rng)
        assert holds(node, primitive)


def test_morphing_adds_weighted_deltas_and_skin_matrices_cancel_the_node():
    base = np.zeros((3, 3))
    deltas = [np.ones((3, 3)), None, np.full((3, 3), 2.0)]
    np.testing.assert_allclose(morph(base, deltas, [0.5, 9.0, -0.25]), np.zeros((3, 3)))
    with pytest.raises(ConfigError, match="2 morph weights for 3"):
        morph(base, deltas, [1.0, 2.0])
    node = transforms.translation((1.0, 2.0, 3.0))
    joint = transforms.rotation((0, 1, 0), 0.4)
    np.testing.assert_allclose(node @ skin_matrices(joint[None], np.eye(4)[None], node)[0], joint, atol=1e-12)
    flip = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(cofactor(flip) @ [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])  # normals mirror too


def test_cofactor_is_the_inverse_transpose_times_the_absolute_determinant():
    rng = np.random.default_rng(3)
    linear = rng.normal(size=(2, 5, 3, 3))  # any leading shape; about half of them mirrored
    result, det = cofactor_and_determinant(linear)
    np.testing.assert_allclose(det, np.linalg.det(linear), rtol=1e-12, atol=1e-12)
    expected = np.swapaxes(np.linalg.inv(linear), -1, -2) * np.abs(np.linalg.det(linear))[..., None, None]
    np.testing.assert_allclose(result, expected, rtol=1e-9, atol=1e-12)
    singular = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])  # flattened along z
    np.testing.assert_allclose(cofactor(singular) @ [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])  # z's normal kept


def test_pose_uses_the_nodes_weights_over_the_meshs():
    positions = np.zeros((2, 3), np.float32)
    target = {"POSITION": np.ones((2, 3), np.float32)}
    prim = Primitive({"POSITION": positions}, targets=[target])
    node = Node("n", mesh=Mesh([prim], weights=[0.25]))
    assert pose(node, prim)["POSITION"][0].tolist() == [0.25] * 3
    node.weights = [0.5]
    assert morph_weights(node, prim).tolist() == [0.5] and pose(node, prim)["POSITION"][0].tolist() == [0.5] * 3
    node.weights = [0.5, 0.5]
    with pytest.raises(ConfigError, match="2 morph weights for 1 targets"):
        morph_weights(node, prim)


# -- the GPU against the reference ------------------------------------------------------------------
def rig(rng, influences: int, targets: int, segments: int = 24, method: str = "linear"):
    """A sphere skinned (by ``method``) to a random six-joint hierarchy with
    non-uniform scale (``influences`` joints a vertex), with ``targets``
    morph targets of which a random subset is active."""
    sphere = primitives.uv_sphere(1.0, segments, segments // 2)
    n = sphere.vertex_count
    joints = [Node(f"j{i}", translation=rng.normal(size=3) * 0.3, rotation=random_rotation(rng),
                   scale=rng.uniform(0.6, 1.6, 3)) for i in range(6)]
    root = Node("root", children=joints[:3], scale=(1.0, 1.5, 0.8))
    joints[0].add(joints[3])
    joints[1].add(joints[4])
    joints[4].add(joints[5])
    binds = np.linalg.inv(np.stack([transforms.compose_trs(rng.normal(size=3) * 0.2, np.asarray(random_rotation(rng)),
                                                          np.ones(3)) for _ in range(6)])).astype(np.float32)
    tangents = np.c_[np.cross(sphere.normals, [0.0, 1.0, 0.0]) + [1e-3, 0.0, 0.0], np.ones(n)].astype(np.float32)
    attributes = {"POSITION": sphere.positions, "NORMAL": sphere.normals, "TANGENT": tangents}
    if influences:
        chosen = rng.integers(0, 6, size=(n, influences))
        weights = rng.random((n, influences))
        weights /= weights.sum(axis=1, keepdims=True)
        padded_joints = np.zeros((n, 8), np.uint16)
        padded_weights = np.zeros((n, 8), np.float32)
        padded_joints[:, :influences], padded_weights[:, :influences] = chosen, weights
        attributes.update(JOINTS_0=padded_joints[:, :4], WEIGHTS_0=padded_weights[:, :4])
        if influences > 4:
            attributes.update(JOINTS_1=padded_joints[:, 4:], WEIGHTS_1=padded_weights[:, 4:])
    morphs = [{"POSITION": rng.normal(size=(n, 3)).astype(np.float32) * 0.05,
               "NORMAL": rng.normal(size=(n, 3)).astype(np.float32) * 0.05,
               "TANGENT": rng.normal(size=(n, 3)).astype(np.float32) * 0.05} for _ in range(targets)]
    weights = np.where(rng.random(targets) < 0.3, rng.uniform(-1.0, 1.0, targets), 0.0).astype(np.float32)
    primitive = Primitive(attributes, sphere.indices, targets=morphs, material=Material())
    node = Node("body", mesh=Mesh([primitive]), weights=weights if targets else None,
                skin=Skin(joints, binds, method=method) if influences else None, translation=(0.3, -0.2, 0.1),
                scale=(1.0, 1.3, 0.9))
    Scene([root, node])
    return node, primitive


@pytest.mark.parametrize("influences,targets,segments,method", [
    (1, 0, 24, "linear"), (3, 0, 24, "linear"), (4, 1, 24, "linear"), (5, 7, 24, "linear"), (8, 0, 24, "linear"),
    (0, 256, 24, "linear"), (8, 256, 24, "linear"), (4, 3, 64, "linear"),
    (1, 0, 24, "dual_quaternion"), (3, 2, 24, "dual_quaternion"), (8, 0, 24, "dual_quaternion")])
def test_the_gpu_deforms_as_the_numpy_reference_does(renderer, influences, targets, segments, method):
    """(64 segments: 2145 vertices, three rows of the capture target.) The joints carry non-uniform
    scale, so dual quaternions blend stretches too."""
    rng = np.random.default_rng(10 * influences + targets)
    node, primitive = rig(rng, influences, targets, segments, method)
    got = renderer.deformed_vertices(node)
    expected = pose(node, primitive)
    world = node.scene.world_matrix(node).astype(np.float64)
    positions = expected["POSITION"] @ world[:3, :3].T + world[:3, 3]
    size = np.ptp(positions, axis=0).max()
    np.testing.assert_allclose(got["POSITION"], positions, atol=1e-5 * size)
    normals = expected["NORMAL"] @ cofactor(world[:3, :3]).T
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    np.testing.assert_allclose(got["NORMAL"], normals, atol=1e-5)
    tangents = expected["TANGENT"][:, :3] @ world[:3, :3].T
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    np.testing.assert_allclose(got["TANGENT"][:, :3], tangents, atol=1e-5)
    np.testing.assert_array_equal(got["TANGENT"][:, 3], 1.0)


def test_joints_past_the_first_row_of_the_joint_texture_deform_as_the_reference_does(renderer):
    """1,100 joints are 3,300 linear texels: a whole row of 3,072, then 228 of the next, each uploaded
    (the row's unused texels not); vertices bound to joints on both rows land where the NumPy pose
    puts them, frame after frame as the joints move."""
    rng = np.random.default_rng(4)
    sphere = primitives.uv_sphere(1.0, 24, 12)
    n = sphere.vertex_count
    joints = [Node(f"j{i}", translation=rng.normal(size=3) * 0.1) for i in range(1100)]
    chosen = np.stack([rng.integers(0, 1100, n), rng.integers(1024, 1100, n)], axis=1)
    weights = np.c_[np.full((n, 2), 0.5), np.zeros((n, 2))].astype(np.float32)
    primitive = Primitive({"POSITION": sphere.positions, "NORMAL": sphere.normals,
                           "JOINTS_0": np.c_[chosen, np.zeros((n, 2))].astype(np.uint16), "WEIGHTS_0": weights},
                          sphere.indices, material=Material())
    node = Node("body", mesh=Mesh([primitive]), skin=Skin(joints, np.tile(np.eye(4, dtype=np.float32), (1100, 1, 1))))
    Scene([*joints, node])
    for _ in range(2):
        got = renderer.deformed_vertices(node)["POSITION"]
        np.testing.assert_allclose(got, pose(node, primitive)["POSITION"], atol=1e-5)
        for joint in joints[1000:]:
            joint.translation = joint.translation + rng.normal(size=3) * 0.2


def test_more_morph_targets_than_the_device_holds_are_refused_by_name(renderer, device):
    layers = device.capabilities.max_array_layers
    triangle = np.eye(3, dtype=np.float32)
    delta = {"POSITION": np.zeros((3, 3), np.float32)}
    primitive = Primitive({"POSITION": triangle}, targets=[delta] * (layers + 1))
    node = Node("head", mesh=Mesh([Primitive({"POSITION": triangle}), primitive], name="face"))
    Scene([node])
    with pytest.raises(ConfigError, match=f"node 'head', mesh 'face' primitive 1.*{layers} layers"):
        renderer.deformed_vertices(node, 1)


# -- bounds, pictures, shadows ------------------------------------------------------------------------
def arm_scene(angle: float):
    """A 2 m flat arm along +x, 0.5 m over a dark floor, skinned to a
    shoulder at x = -1 and an elbow at x = 0 that turns the forearm by
    ``angle`` about +y (towards -z); a sun from +z at 45 degrees casts its
    shadow 0.5 m towards -z; the camera looks straight down."""
    strip = primitives.plane((2.0, 0.2), segments=16)  # vertices along x to bend
    positions = strip.positions + np.float32([0.0, 0.5, 0.0])
    elbow_weight = np.clip(positions[:, 0] + 0.5, 0.0, 1.0)  # shoulder before x = -0.5, elbow after x = 0.5
    joints0 = np.zeros((len(positions), 4), np.uint16)
    joints0[:, 1] = 1
    weights0 = np.zeros((len(positions), 4), np.float32)
    weights0[:, 0], weights0[:, 1] = 1 - elbow_weight, elbow_weight
    white = Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}, double_sided=True)
    arm = Primitive({"POSITION": positions, "NORMAL": strip.normals, "JOINTS_0": joints0, "WEIGHTS_0": weights0},
                    strip.indices, material=white, name="arm")
    shoulder = Node("shoulder", translation=(-1.0, 0.5, 0.0))
    elbow = shoulder.add(Node("elbow", translation=(1.0, 0.0, 0.0),
                              rotation=transforms.quaternion_from_axis_angle((0, 1, 0), angle)))
    binds = np.linalg.inv(np.stack([transforms.translation((-1.0, 0.5, 0.0)),
                                    transforms.translation((0.0, 0.5, 0.0))])).astype(np.float32)
    body = Node("body", mesh=Mesh([arm]), skin=Skin([shoulder, elbow], binds))
    dark = Material("blinn_phong", {"diffuse": (0.2, 0.2, 0.2), "specular": (0.0, 0.0, 0.0)})
    floor = mesh_node("floor", primitives.plane((6.0, 6.0)), dark)
    sun = placed("sun", (0.0, 10.0, 10.0), (0.0, 0.0, 0.0), light=Light(
        "directional", intensity=3.0, cast_shadows=True, shadow=ShadowSettings(map_size=1024, samples=1, radius=0.0)))
    camera = top_down_camera(2.0)
    return View(Scene([shoulder, body, floor, sun, camera]), camera, msaa=0,
                ambient=AmbientOptions((0.02, 0.02, 0.02), (0.02, 0.02, 0.02)))


def test_a_skinned_arm_is_drawn_bent_and_its_shadow_follows_it(renderer):
    size = 96
    straight = hdr_frame(renderer, arm_scene(0.0), (size, size))
    bent = hdr_frame(renderer, arm_scene(math.pi / 2), (size, size))  # the forearm turns to point along -z

    def at(x, z, frame):
        return frame[top_down_pixel(x, z, size, 2.0)][0]
    assert at(0.6, 0.0, straight) > 0.5 and at(0.6, 0.0, bent) < 0.2      # the forearm, drawn where the pose put it
    assert at(0.0, -0.6, bent) > 0.5 and at(0.0, -0.6, straight) < 0.2
    assert at(-0.6, 0.0, bent) == pytest.approx(at(-0.6, 0.0, straight), abs=1e-3)  # the upper arm did not move
    floor = at(-1.6, 1.6, straight)  # open floor, lit
    assert floor > 0.1
    # the forearm's shadow, 0.5 m towards -z of it: beside the straight forearm, beyond the bent one's tip
    assert at(0.6, -0.5, straight) < 0.3 * floor and at(0.6, -0.5, bent) == pytest.approx(floor, rel=0.02)
    assert at(0.0, -1.3, bent) < 0.3 * floor and at(0.0, -1.3, straight) == pytest.approx(floor, rel=0.02)


def test_a_mesh_moved_far_by_its_skin_is_not_culled(renderer):
    view = arm_scene(0.0)
    shoulder = view.scene.find("shoulder")
    shoulder.translation = (-1.0, 0.5, 40.0)  # the whole arm now far outside its rest box, out of view
    frame = renderer.prepare(view, (32, 32))
    row = frame.draw_list.nodes.index(view.scene.find("body"))
    assert not frame.visible[row]
    assert frame.draw_list.world_lows[row][2] > 39.0  # its box went with it
    shoulder.translation = (-1.0, 0.5, 0.0)
    assert renderer.prepare(view, (32, 32)).visible[row]


def test_a_morphed_mesh_is_drawn_where_its_targets_move_it(renderer):
    plane = primitives.plane((0.4, 0.4))
    lift = {"POSITION": np.tile(np.float32([1.2, 0.0, 0.0]), (plane.vertex_count, 1))}
    quad = Primitive({"POSITION": plane.positions, "NORMAL": plane.normals}, plane.indices, targets=[lift],
                     material=Material("unlit"))
    node = Node("q", mesh=Mesh([quad], weights=[0.0]))
    camera = top_down_camera(2.0)
    view = View(Scene([node, camera]), camera, msaa=0)
    rest = hdr_frame(renderer, view, (64, 64))
    node.weights = [1.0]  # moved 1.2 m along +x
    moved = hdr_frame(renderer, view, (64, 64))
    here, there = top_down_pixel(0.0, 0.0, 64, 2.0), top_down_pixel(1.2, 0.0, 64, 2.0)
    assert rest[here][0] == 1.0 and rest[there][0] == 0.0
    assert moved[here][0] == 0.0 and moved[there][0] == 1.0


class Redraw(PostPass):
    """An HDR pass that draws the frame's scene again (as depth of field's
    layers do), keeps what it drew, and passes its source on."""

    def __init__(self, device):
        self.drawn = None
        self._copy = FullscreenPass(device, "post/scale.frag.glsl")

    def apply(self, context, source, destination) -> None:
        target = context.scene_target("test-redraw", context.size)
        context.draw_scene(target)
        self.drawn = target.read().astype(np.float32)
        self._copy.draw(destination, textures={"u_color": source}, params={"u_weight": 1.0})

    def release(self) -> None:
        self._copy.release()


def test_effect_redraws_deform_as_the_colour_pass_does(renderer, device):
    plane = primitives.plane((0.4, 0.4))
    lift = {"POSITION": np.tile(np.float32([1.2, 0.0, 0.0]), (plane.vertex_count, 1))}
    quad = Primitive({"POSITION": plane.positions, "NORMAL": plane.normals}, plane.indices, targets=[lift],
                     material=Material("unlit"))
    camera = top_down_camera(2.0)
    redraw = Redraw(device)
    try:
        view = View(Scene([Node("q", mesh=Mesh([quad], weights=[1.0])), camera]), camera, msaa=0, post=[redraw])
        renderer.render_image(view, (64, 64))
    finally:
        redraw.release()
    here, there = top_down_pixel(0.0, 0.0, 64, 2.0), top_down_pixel(1.2, 0.0, 64, 2.0)
    assert redraw.drawn[here][0] == 0.0 and redraw.drawn[there][0] == 1.0


def test_skin_weights_that_do_not_sum_to_one_are_normalized_when_read(tmp_path):
    view = arm_scene(0.3)
    body = view.scene.find("body").mesh.primitives[0]
    body.set_attribute("WEIGHTS_0", body.attributes["WEIGHTS_0"] * 2.0)
    path = io.save(view.scene, tmp_path / "arm.glb")
    with pytest.warns(AssetWarning, match="do not sum to 1"):
        loaded = io.load(path)
    weights = loaded.find("body").mesh.primitives[0].attributes["WEIGHTS_0"]
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", AssetWarning)
        io.load(io.save(loaded, tmp_path / "again.glb"))  # normalized once: quiet after


def test_joint_matrices_come_from_the_scenes_world_matrices():
    view = arm_scene(math.pi / 2)
    body = view.scene.find("body")
    matrices = joint_matrices(body)
    elbow = view.scene.world_matrix(view.scene.find("elbow")).astype(np.float64)
    np.testing.assert_allclose(matrices[1], elbow @ np.linalg.inv(transforms.translation((0.0, 0.5, 0.0))),
                               atol=1e-6)
    with pytest.raises(ConfigError, match="no skin"):
        joint_matrices(view.scene.find("floor"))


def test_the_strongest_influences_are_kept_in_order_and_renormalized():
    from demoengine.geometry.deform import strongest_influences
    dense = np.array([[0.1, 0.5, 0.0, 0.3, 0.2, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 2.0]])
    joints, weights = strongest_influences(dense, 4)
    np.testing.assert_array_equal(joints[0], [1, 3, 4, 0])
    np.testing.assert_allclose(weights[0], np.array([0.5, 0.3, 0.2, 0.1]) / 1.1, rtol=1e-6)
    assert joints[1, 0] == 5 and weights[1].tolist() == [1.0, 0.0, 0.0, 0.0]
    joints, weights = strongest_influences(np.array([[0.25, 0.75]]), 4)  # two joints: padded with weight 0
    np.testing.assert_array_equal(joints[0, :2], [1, 0])
    np.testing.assert_allclose(weights[0], [0.75, 0.25, 0.0, 0.0])


def test_a_skins_joint_worlds_are_made_once_a_pose_for_every_node_it_deforms():
    """skin_joint_worlds: world times inverse bind of each joint, shared by the nodes of one skin in a
    pose, made again when a joint moves, the inverse binds are replaced or the skin is in another scene."""
    from demoengine.scene.pose import skin_joint_worlds
    hip = Node("hip", translation=(0.0, 1.0, 0.0))
    knee = Node("knee", translation=(0.0, -0.5, 0.0), rotation=(0.0, 0.0, math.sin(0.2), math.cos(0.2)))
    hip.add(knee)
    skin = Skin([hip, knee], np.stack([np.eye(4), transforms.translation((0.0, -0.5, 0.0))]))
    body, cloth = (Node(name, translation=(0.3 * k, 0.0, 0.0)) for k, name in enumerate(("body", "cloth")))
    body.skin = cloth.skin = skin
    scene = Scene([hip, body, cloth])

    def expected():
        return scene.world[scene.indices_of([hip, knee])].astype(np.float64) @ skin.inverse_bind_matrices

    shared = skin_joint_worlds(body, scene)
    assert skin_joint_worlds(cloth, scene) is shared and not shared.flags.writeable
    np.testing.assert_allclose(shared, expected(), atol=1e-12)
    np.testing.assert_allclose(joint_matrices(cloth), np.linalg.inv(scene.world_matrix(cloth)) @ expected(),
                               atol=1e-6)  # each node's own space
    knee.rotation = (0.0, 0.0, math.sin(0.5), math.cos(0.5))
    moved = skin_joint_worlds(body, scene)
    assert moved is not shared and not np.allclose(moved[1], shared[1])
    np.testing.assert_allclose(moved, expected(), atol=1e-12)
    skin.inverse_bind_matrices = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    np.testing.assert_allclose(skin_joint_worlds(body, scene), expected(), atol=1e-12)
    other = Scene([hip, body])  # the nodes taken into another scene
    np.testing.assert_allclose(skin_joint_worlds(body, other),
                               other.world[other.indices_of([hip, knee])].astype(np.float64), atol=1e-12)
    with pytest.raises(ConfigError, match="one scene"):
        skin_joint_worlds(cloth, scene)  # its joints left with the others
