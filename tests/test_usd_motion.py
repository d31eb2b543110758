"""USD skeletons, blend shapes and animation (io/usd_skeleton.py, io/usd_time.py): a skinned, morphing,
animated character keeps its skin weights, inverse binds, blend shape offsets and motion through
glb -> usda -> glb and usda -> glb -> usda, field by field; USD's own skinning of the written file is
the engine's pose; node, camera, light and material channels become time samples that USD
interpolates as the engine does; what USD cannot hold is said."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pxr", reason="the usd extra (usd-core) is not installed")

from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt  # noqa: E402

from demoengine import io  # noqa: E402
from demoengine.demos.tentacle import tentacle  # noqa: E402
from demoengine.errors import AssetError  # noqa: E402
from demoengine.geometry import primitives  # noqa: E402
from demoengine.scene import (Animation, AnimationSampler, Camera, Channel, Light, Material, Mesh, Node,  # noqa: E402
                              Primitive, Scene, Skin)
from demoengine.scene.pose import influences, morph_weights, pose  # noqa: E402
from test_usd import assert_valid_usd, skinned_column  # noqa: E402

TIMES = (0.0, 0.3, 0.55, 0.8, 1.0)


def character() -> Scene:
    """The tentacle, small: 5 joints, up to 6 influences a vertex (two sets), 3 targets, a 1 s swim."""
    return tentacle(rings=6, segments=5, joints=5, influences=6, targets=3, active=2, seconds=1.0,
                    keys_per_second=8.0)


def skinned(scene: Scene) -> Node:
    return next(n for n in scene.nodes if n.skin is not None)


def per_joint_name(node: Node) -> tuple[np.ndarray, dict]:
    """The skinned node's weights as a dense (vertices, joint names) table, and its inverse binds by name."""
    names = sorted(j.name for j in node.skin.joints)
    indices, weights = influences(node.mesh.primitives[0])
    dense = np.zeros((len(indices), len(names)))
    column = np.array([names.index(j.name) for j in node.skin.joints])
    for k in range(indices.shape[1]):
        np.add.at(dense, (np.arange(len(indices)), column[indices[:, k]]), weights[:, k])
    binds = {j.name: m for j, m in zip(node.skin.joints, node.skin.inverse_bind_matrices)}
    return dense, binds


def motion_at(scene: Scene, t: float) -> dict:
    """Every joint's local translation, rotation and scale and the skinned node's weights at ``t``."""
    scene.animations[0].apply(t)
    node = skinned(scene)
    out = {"weights": morph_weights(node, node.mesh.primitives[0])}
    for joint in node.skin.joints:
        rotation = joint.rotation * np.sign(joint.rotation[3] or 1.0)  # q and -q are one rotation
        out[joint.name] = np.concatenate([joint.translation, rotation, joint.scale])
    return out


def assert_same_character(a: Scene, b: Scene) -> None:
    """What glTF and USD both hold of a character, field by field."""
    na, nb = skinned(a), skinned(b)
    weights_a, binds_a = per_joint_name(na)
    weights_b, binds_b = per_joint_name(nb)
    np.testing.assert_allclose(weights_a, weights_b, atol=1e-6)  # skin weights, by joint name
    assert binds_a.keys() == binds_b.keys()
    for name in binds_a:
        np.testing.assert_allclose(binds_a[name], binds_b[name], atol=1e-6)
    pa, pb = na.mesh.primitives[0], nb.mesh.primitives[0]
    unnamed = [f"target_{k}" for k in range(len(pa.targets))]  # USD names every blend shape
    assert (na.mesh.target_names or unnamed) == nb.mesh.target_names and len(pa.targets) == len(pb.targets) > 0
    for ta, tb in zip(pa.targets, pb.targets):  # blend shape offsets, and normal offsets where there are
        assert ta.keys() == tb.keys() and "POSITION" in ta
        for name in ta:
            np.testing.assert_allclose(ta[name], tb[name], atol=1e-6)
    assert a.animations[0].name == b.animations[0].name
    for t in TIMES:
        ma, mb = motion_at(a, t), motion_at(b, t)
        assert ma.keys() == mb.keys()
        for key in ma:
            np.testing.assert_allclose(ma[key], mb[key], atol=2e-3 if key != "weights" else 1e-6, err_msg=key)
        a.update(), b.update()
        np.testing.assert_allclose(pose(na, pa)["POSITION"], pose(nb, pb)["POSITION"], atol=1e-5)


def test_a_character_keeps_its_skin_targets_and_motion_through_glb_usda_glb(tmp_path):
    io.save(character(), tmp_path / "a.glb")
    first = io.load(tmp_path / "a.glb")
    io.save(first, tmp_path / "b.usda")
    again = io.load(io.save(io.load(tmp_path / "b.usda"), tmp_path / "c.glb"))
    assert_same_character(io.load(tmp_path / "a.glb"), again)
    assert [j.name for j in skinned(again).skin.joints] == [f"joint {k}" for k in range(5)]  # jointNames


def test_a_usd_character_keeps_its_skin_targets_and_motion_through_usda_glb_usda(tmp_path):
    skinned_column(tmp_path / "column.usda")
    first = io.load(tmp_path / "column.usda")
    io.save(first, tmp_path / "b.glb")
    io.save(io.load(tmp_path / "b.glb"), tmp_path / "c.usda")
    last = io.load(tmp_path / "c.usda")
    assert_same_character(first, last)
    io.save(last, tmp_path / "d.usda")  # a third pass adds no holder nodes: the skeleton prim is its holder
    assert [n.name for n in io.load(tmp_path / "d.usda").nodes] == [n.name for n in last.nodes]


def usdskel_posed(stage, prim):
    """UsdSkel's own deformation of a written mesh or curves prim, as a function of seconds: its blend
    shapes applied in NumPy (rest + weight x offsets at its points) at the animation's weights, then
    UsdSkel's skinning of those points."""
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetDefaultPrim()), Usd.PrimDefaultPredicate)
    skinning = cache.GetSkinningQuery(prim)
    skeleton = cache.GetSkelQuery(UsdSkel.BindingAPI(prim).GetInheritedSkeleton())
    animation = skeleton.GetAnimQuery()
    binding = UsdSkel.BindingAPI(prim)
    shapes = [UsdSkel.BlendShape(stage.GetPrimAtPath(p)) for p in binding.GetBlendShapeTargetsRel().GetTargets()]
    rest = np.array(UsdGeom.PointBased(prim).GetPointsAttr().Get(), np.float64)
    order, tokens = ([str(n) for n in names] for names in (animation.GetBlendShapeOrder(),
                                                             binding.GetBlendShapesAttr().Get()))

    def at(t: float) -> np.ndarray:
        code = t * stage.GetTimeCodesPerSecond()
        weights = dict(zip(order, animation.ComputeBlendShapeWeights(code)))
        morphed = rest.copy()
        for token, shape in zip(tokens, shapes):
            morphed[np.array(shape.GetPointIndicesAttr().Get())] += weights[token] * np.array(
                shape.GetOffsetsAttr().Get())
        points = Vt.Vec3fArray([Gf.Vec3f(*p) for p in morphed])
        assert skinning.ComputeSkinnedPoints(skeleton.ComputeSkinningTransforms(code), points, code)
        return np.array(points)
    return at


def test_usds_own_skinning_of_the_written_file_is_the_engines_pose(tmp_path):
    """The independent check: UsdSkel's blend shapes and skinning of what the writer wrote, at the
    written time codes and between them, against the engine's morph-then-skin of the original."""
    scene = character()
    io.save(scene, tmp_path / "character.usda")
    stage = Usd.Stage.Open(str(tmp_path / "character.usda"))
    assert UsdSkel.Root(stage.GetDefaultPrim()), "skinned content is under a SkelRoot"
    posed = usdskel_posed(stage, next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)))
    node, primitive = skinned(scene), skinned(scene).mesh.primitives[0]
    for t in TIMES + (0.41,):
        points = posed(t)
        scene.animations[0].apply(t)
        scene.update()
        np.testing.assert_allclose(points, pose(node, primitive)["POSITION"], atol=1e-5, err_msg=f"{t}")


def moving_scene() -> tuple[Scene, dict]:
    """Nodes, a camera, a light and two materials driven by LINEAR, STEP and CUBICSPLINE channels; a node
    that morphs without a skin (static weights, then animated ones)."""
    box = primitives.box((1.0, 2.0, 3.0))
    paint = Material("pbr", {"base_color": (1.0, 0.5, 0.25, 1.0), "metallic": 0.2}, name="paint")
    aged = Material("aging_paint", {}, name="aged")
    lift = {"POSITION": np.tile([0.0, 1.0, 0.0], (len(box.positions), 1)).astype(np.float32)}
    spinner = Node("spinner", translation=(1.0, 2.0, 3.0), mesh=Mesh(
        [Primitive({"POSITION": box.positions, "NORMAL": box.normals}, box.indices, targets=[lift],
                   material=paint)], target_names=["lift"], weights=[0.25]))
    panel = Node("panel", mesh=Mesh([Primitive({"POSITION": box.positions}, box.indices, material=aged)]))
    lamp = Light("spot", intensity=3.0, name="lamp")
    stepper = Node("stepper", translation=(0.0, 1.0, 0.0), light=lamp)
    lens = Camera(name="lens")
    dolly = Node("dolly", camera=lens, matrix=np.diag([1.0, 1.0, 1.0, 1.0]))

    def turn(a):
        return (0.0, math.sin(a / 2), 0.0, math.cos(a / 2))
    channels = {
        "turn": Channel(AnimationSampler([0, 1, 2], [turn(0.0), turn(2.0), turn(4.0)]), spinner, "rotation"),
        "lift": Channel(AnimationSampler([0.5, 1.5], [[0.25], [1.0]]), spinner, "weights"),
        "steps": Channel(AnimationSampler([0, 1, 2], [[0, 1, 0], [1, 1, 0], [2, 1, 0]], "STEP"), stepper,
                         "translation"),
        "push": Channel(AnimationSampler([0, 2], [[0, 0, 0], [0, 0, 5], [0, 0, 0], [0, 0, 0], [0, 0, 10], [0, 0, 0]],
                                         "CUBICSPLINE"), dolly, "translation"),
        "metal": Channel(AnimationSampler([0, 1], [[0.1], [0.9]]), paint, "params/metallic"),
        "tint": Channel(AnimationSampler([0, 1], [[1, 0, 0, 1], [0, 1, 0, 0.5]]), paint, "params/base_color"),
        "age": Channel(AnimationSampler([0, 2], [[0.0], [40.0]]), aged, "params/age"),
        "dim": Channel(AnimationSampler([0, 1], [[1.0], [5.0]]), lamp, "intensity"),
        "hue": Channel(AnimationSampler([0, 1], [[1, 1, 1], [1, 0, 0]]), lamp, "color"),
        "focus": Channel(AnimationSampler([0, 1], [[2.0], [8.0]]), lens, "focus_distance"),
        "zoom": Channel(AnimationSampler([0, 1], [[math.radians(30)], [math.radians(60)]]), lens, "fov_y"),
        "stop": Channel(AnimationSampler([0, 1], [[1.4], [8.0]]), lens, "f_number")}
    scene = Scene([spinner, panel, stepper, dolly], name="moves")
    scene.animations.append(Animation(list(channels.values()), name="moving"))
    return scene, channels


def state(scene: Scene, t: float) -> dict:
    """What the moving scene's channels drive, at ``t``."""
    scene.animations[0].apply(t)
    scene.update()
    spinner, panel, stepper, dolly = (scene.find(n) for n in ("spinner", "panel", "stepper", "dolly"))
    paint, aged = spinner.mesh.primitives[0].material, panel.mesh.primitives[0].material
    return {"spinner": spinner.world_matrix, "stepper": stepper.world_matrix, "dolly": dolly.world_matrix,
            "lift": morph_weights(spinner, spinner.mesh.primitives[0]), "metal": paint.params["metallic"],
            "tint": paint.params["base_color"], "age": aged.params["age"], "dim": stepper.light.intensity,
            "hue": stepper.light.color, "focus": dolly.camera.focus_distance, "zoom": dolly.camera.fov_y,
            "stop": dolly.camera.f_number}


def test_channels_become_time_samples_that_play_back_as_the_engine_plays_them(tmp_path):
    """LINEAR channels (slerped rotations, weights, material, light and camera properties) equal at any
    time; STEP at its keys and 0.2 ms either side of them; CUBICSPLINE at its keys and within the error
    of sampling the curve 24 times a second between them; the field of view (written as a focal length,
    which is not linear in it) sampled as densely."""
    original, _ = moving_scene()
    io.save(original, tmp_path / "moves.usda")
    back = io.load(tmp_path / "moves.usda")
    assert back.animations[0].name == "moving"
    assert sorted((c.target.name, c.path) for c in back.animations[0].channels if isinstance(c.target, Node)) == \
        [("dolly", "translation"), ("spinner", "rotation"), ("spinner", "weights"), ("stepper", "translation")]
    io.save(back, tmp_path / "moves.glb")
    again = io.load(tmp_path / "moves.glb")
    for t in (0.0, 0.37, 0.5, 0.999, 1.0002, 1.3, 2.0, 2.5):
        want = state(original, t)
        for other in (back, again):
            got = state(other, t)
            for key in want:
                tolerance = {"dolly": 0.02, "zoom": 2e-4}.get(key, 1e-5)
                np.testing.assert_allclose(got[key], want[key], atol=tolerance, err_msg=f"{key} at {t}")
    for t in np.arange(0.0, 2.01, 1 / 24):  # the sampled curve is exact where it was sampled
        np.testing.assert_allclose(state(back, t)["dolly"], state(original, t)["dolly"], atol=1e-5)


def test_usd_interpolates_the_written_transforms_as_the_engine_does(tmp_path):
    """USD's own reading of the written ops (translate, orient, scale) between samples, against the engine."""
    original, channels = moving_scene()
    io.save(original, tmp_path / "moves.usda")
    stage = Usd.Stage.Open(str(tmp_path / "moves.usda"))
    spinner = UsdGeom.Xformable(stage.GetPrimAtPath("/moves/spinner"))
    assert [op.GetOpName() for op in spinner.GetOrderedXformOps()] == \
        ["xformOp:translate", "xformOp:orient", "xformOp:scale"]
    for t in (0.2, 0.77, 1.5):
        original.animations[0].apply(t)
        usd = np.array(spinner.GetLocalTransformation(t * stage.GetTimeCodesPerSecond())).T
        np.testing.assert_allclose(usd, original.find("spinner").local_matrix(), atol=1e-6)
    aged = stage.GetPrimAtPath("/moves/Materials/aged").GetAttribute("demoengine:age")
    assert aged.Get(0.5 * stage.GetTimeCodesPerSecond()) == pytest.approx(10.0)


def test_what_usd_cannot_hold_is_said(tmp_path):
    scene, channels = moving_scene()
    lamp = channels["dim"].target
    scene.animations[0].channels.append(Channel(AnimationSampler([0, 1], [[0.5], [0.7]]), lamp, "outer_cone_angle"))
    scene.animations.append(Animation([Channel(AnimationSampler([0, 1], [[0.0], [1.0]]), channels["lift"].target,
                                               "weights")], name="other"))
    with pytest.warns(io.AssetWarning) as caught:
        io.save(scene, tmp_path / "lossy.usda")
    said = " ".join(str(w.message) for w in caught)
    assert "'outer_cone_angle'" in said and "'other' left out" in said


def test_a_node_under_a_joint_is_written_where_it_is_with_a_warning(tmp_path):
    scene = character()
    hand = next(j for j in skinned(scene).skin.joints if j.name == "joint 4")
    hand.add(Node("ring", translation=(0.0, 0.1, 0.0), light=Light("point", name="glow")))
    scene.update()
    where = scene.find("ring").world_matrix.copy()
    with pytest.warns(io.AssetWarning, match="ring hang\\(s\\) under joint 'joint 4'"):
        io.save(scene, tmp_path / "ringed.usda")
    back = io.load(tmp_path / "ringed.usda")
    np.testing.assert_allclose(back.find("ring").world_matrix, where, atol=1e-6)


def test_skins_that_share_joints_are_one_skeleton_and_must_agree_on_the_bind(tmp_path):
    """A second skin on the same joints bound with its mesh moved (its inverse binds the first's times a
    matrix) shares the skeleton through a geometry bind transform and deforms as before, its blend shapes
    named apart from the body's; inverse binds that no one matrix relates are refused."""
    scene = character()
    body = skinned(scene)
    moved = np.eye(4)
    moved[:3, 3] = (0.5, 0.0, 0.0)
    twin = Node("twin", mesh=Mesh([body.mesh.primitives[0]]),
                skin=Skin(body.skin.joints[::-1], body.skin.inverse_bind_matrices[::-1] @ moved, name="twin"))
    primitive = twin.mesh.primitives[0]
    scene.add(twin)
    io.save(scene, tmp_path / "twins.usda")
    stage = Usd.Stage.Open(str(tmp_path / "twins.usda"))
    assert len([p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]) == 1
    back = io.load(tmp_path / "twins.usda")
    twin_mesh = stage.GetPrimAtPath("/tentacle/twin/tentacle")
    assert len(UsdSkel.BindingAPI(twin_mesh).GetJointsAttr().Get()) == 5  # its own joint order, named
    assert back.find("twin").mesh.target_names == ["twin_target_0", "twin_target_1", "twin_target_2"]
    for t in (0.0, 0.55):  # the twin's weights stay its own (none), the body's its own
        for s in (scene, back):
            s.animations[0].apply(t)
            s.update()
        for name in ("twin", "tentacle"):
            ours, theirs = scene.find(name), back.find(name)
            np.testing.assert_allclose(pose(theirs, theirs.mesh.primitives[0])["POSITION"],
                                       pose(ours, ours.mesh.primitives[0])["POSITION"], atol=1e-5)
    skewed = body.skin.inverse_bind_matrices.copy()
    skewed[0] = skewed[0] @ moved
    scene.add(Node("skewed", mesh=Mesh([primitive]), skin=Skin(body.skin.joints, skewed, name="skewed")))
    with pytest.raises(AssetError, match="bind them differently"):
        io.save(scene, tmp_path / "skewed.usda")
    assert not (tmp_path / "skewed.usda").exists()


def test_sample_times_are_each_interpolations_own():
    """LINEAR: its keys; STEP: its keys and an instant before each later one; CUBICSPLINE (or dense):
    its keys and every 1/24 s between; several samplers: the union."""
    from demoengine.io.usd_time import STEP_LEAD, sample_times, time_code
    assert time_code(0.5) == 12.0  # at 24 time codes a second from 0
    linear = AnimationSampler([0.0, 0.5, 2.0], [[0.0], [1.0], [0.0]])
    step = AnimationSampler([0.0, 1.0], [[0.0], [1.0]], "STEP")
    cubic = AnimationSampler([0.0, 0.25], [[0.0], [0.0], [0.0], [0.0], [1.0], [0.0]], "CUBICSPLINE")
    np.testing.assert_allclose(sample_times([linear]), [0.0, 0.5, 2.0])
    np.testing.assert_allclose(sample_times([step]), [0.0, 1.0 - STEP_LEAD, 1.0])
    np.testing.assert_allclose(sample_times([cubic]), [0.0, 1 / 24, 2 / 24, 3 / 24, 4 / 24, 5 / 24, 0.25])
    np.testing.assert_allclose(sample_times([linear], dense=True)[:3], [0.0, 1 / 24, 2 / 24])
    assert len(sample_times([linear], dense=True)) == 49
    np.testing.assert_allclose(sample_times([linear, step]), [0.0, 0.5, 1.0 - STEP_LEAD, 1.0, 2.0])


def test_time_samples_the_engine_cannot_take_are_refused_with_where(tmp_path):
    """A skeleton animation's non-finite translation and a light's negative intensity: AssetErrors naming
    the prim or attribute, as every other malformed value is."""
    stage, _, _, _ = skinned_column(tmp_path / "column.usda")
    bend = UsdSkel.Animation(stage.GetPrimAtPath("/figure/skeleton/bend"))
    bend.GetTranslationsAttr().Set([Gf.Vec3f(0, 0, 0), Gf.Vec3f(0, float("nan"), 0)], 12)
    stage.GetRootLayer().Save()
    with pytest.raises(AssetError, match="cannot drive translation") as caught:
        io.load(tmp_path / "column.usda")
    assert "/figure/skeleton/bend" in str(caught.value)
    scene, channels = moving_scene()
    io.save(scene, tmp_path / "moves.usda")
    stage = Usd.Stage.Open(str(tmp_path / "moves.usda"))
    stage.GetPrimAtPath("/moves/stepper/light").GetAttribute("inputs:intensity").Set(-2.0, 12)
    stage.GetRootLayer().Save()
    with pytest.raises(AssetError, match="cannot drive intensity") as caught:
        io.load(tmp_path / "moves.usda")
    assert "/moves/stepper/light.inputs:intensity" in str(caught.value)


def test_attributes_authored_only_as_time_samples_are_read_at_the_stages_start(tmp_path):
    """As Pixar's animatedTop tutorial writes them: a mesh whose points, face counts, indices and normals
    are time samples only (no default value), on a stage starting at time code 1001; and a camera whose
    focal length is a sample only. The mesh is read with its topology and points at 1001, and the lens's
    field of view is what Pixar's GfCamera gives at 1001 (the schema's fallback focal length gave another);
    the camera's samples are its animation, from the stage's start."""
    path = str(tmp_path / "sampled.usda")
    stage = Usd.Stage.CreateNew(path)
    stage.SetStartTimeCode(1001)
    stage.SetEndTimeCode(1010)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    mesh = UsdGeom.Mesh.Define(stage, "/top")
    quad = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    for time, lift in ((1001, 0.0), (1010, 0.5)):
        mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(x, y, z + lift) for x, y, z in quad]), time)
        mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray([4]), time)
        mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray([0, 1, 2, 3]), time)
        mesh.GetNormalsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 0, 1)] * 4), time)
    mesh.GetSubdivisionSchemeAttr().Set("none")
    camera = UsdGeom.Camera.Define(stage, "/lens")
    camera.GetFocalLengthAttr().Set(24.0, 1001)
    camera.GetFocalLengthAttr().Set(35.0, 1010)
    stage.GetRootLayer().Save()
    with pytest.warns(io.AssetWarning, match="time samples"):
        scene = io.load(path)
    top = next(n for n in scene.nodes if n.mesh is not None).mesh.primitives[0]
    np.testing.assert_allclose(np.sort(top.values("POSITION")[:, 2]), 0.0)
    assert top.triangle_count == 2 and "NORMAL" in top.attributes
    lens = next(n for n in scene.nodes if n.camera is not None).camera
    pixar = Usd.Stage.Open(path)
    expected = UsdGeom.Camera(pixar.GetPrimAtPath("/lens")).GetCamera(Usd.TimeCode(1001)).GetFieldOfView(
        Gf.Camera.FOVVertical)
    assert math.degrees(lens.fov_y) == pytest.approx(expected, rel=1e-6)
    channel = next(c for a in scene.animations for c in a.channels if c.target is lens)
    assert channel.sampler.times[0] == pytest.approx(0.0)


@pytest.mark.parametrize("turn", [360.0, 270.0, -450.0])
def test_an_euler_rotate_op_turns_as_usd_turns_it(tmp_path, turn):
    """A rotateY op keyed at 0 and at ``turn`` degrees one second apart: the engine's node turns through
    the whole angle as USD interpolates it (a full turn turned; 270 the long way; past a turn), its world
    transform within 1e-6 of USD's at every 1/10 s (the mistake: sampling only at the keys, which a
    full turn does not move and a slerp turns the short way)."""
    path = str(tmp_path / "spin.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    top = UsdGeom.Xform.Define(stage, "/top")
    spin = top.AddRotateYOp()
    spin.Set(0.0, 0.0)
    spin.Set(turn, 24.0)
    UsdGeom.Mesh.Define(stage, "/top/body").GetPointsAttr().Set([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    UsdGeom.Mesh(stage.GetPrimAtPath("/top/body")).GetFaceVertexCountsAttr().Set([3])
    UsdGeom.Mesh(stage.GetPrimAtPath("/top/body")).GetFaceVertexIndicesAttr().Set([0, 1, 2])
    stage.GetRootLayer().Save()
    scene = io.load(path)
    node = scene.find("top")
    animation = scene.animations[0]
    for seconds in np.linspace(0.0, 1.0, 11):
        animation.apply(float(seconds))
        expected = np.array(top.GetLocalTransformation(Usd.TimeCode(seconds * 24.0)), np.float64).T
        np.testing.assert_allclose(scene.world_matrix(node), expected, atol=1e-6, err_msg=f"at {seconds:.1f} s")


def test_a_skel_animation_of_untimed_values_poses_the_joints(tmp_path):
    """The column's SkelAnimation authored as default values, not time samples (a held pose, as many
    exported rigs carry): its knee is bent 60 degrees about X on the joint node, its translations kept,
    and no channel is made (the mistake: the pose ignored, the skeleton at its rest)."""
    stage, _, _, _ = skinned_column(tmp_path / "held.usda")
    animation = UsdSkel.Animation(stage.GetPrimAtPath("/figure/skeleton/bend"))
    bend = Gf.Rotation(Gf.Vec3d(1, 0, 0), 60.0).GetQuat()
    for attribute, value in ((animation.GetTranslationsAttr(), [Gf.Vec3f(0, 0, 0), Gf.Vec3f(0, 1, 0)]),
                             (animation.GetRotationsAttr(), [Gf.Quatf(1, 0, 0, 0), Gf.Quatf(bend)]),
                             (animation.GetScalesAttr(), [Gf.Vec3h(1, 1, 1), Gf.Vec3h(1, 1, 1)])):
        attribute.Clear()
        attribute.Set(value)
    stage.GetRootLayer().Save()
    scene = io.load(tmp_path / "held.usda")
    knee = scene.find("knee")
    np.testing.assert_allclose(knee.rotation, [math.sin(math.radians(30)), 0, 0, math.cos(math.radians(30))],
                               atol=1e-6)
    np.testing.assert_allclose(knee.translation, [0, 1, 0], atol=1e-6)
    assert not any(c.target is knee for a in scene.animations for c in a.channels)


def inbetween_stage(path):
    """Lips of 12 points (a blend-shape-only skeleton) with a smile of three inbetweens, at -0.5, 0.25
    and 0.6, its weight keyed -0.9, 0.4, 1.5 at time codes 0, 12, 24 (24 a second): it passes below the
    lowest subshape, crosses every one between keys, and ends beyond the full shape."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(24)
    UsdSkel.Root.Define(stage, "/face")
    skeleton = UsdSkel.Skeleton.Define(stage, "/face/skeleton")
    mesh = UsdGeom.Mesh.Define(stage, "/face/lips")
    mesh.CreatePointsAttr([(x, y, 0.0) for y in (0.0, 0.1) for x in np.linspace(-0.5, 0.5, 6)])
    mesh.CreateFaceVertexCountsAttr([4] * 5)
    mesh.CreateFaceVertexIndicesAttr([i for k in range(5) for i in (k, k + 1, k + 7, k + 6)])
    mesh.CreateSubdivisionSchemeAttr("none")
    rng = np.random.default_rng(2)
    smile = UsdSkel.BlendShape.Define(stage, "/face/lips/smile")
    smile.CreatePointIndicesAttr([1, 2, 3, 4, 8, 9])
    smile.CreateOffsetsAttr([Gf.Vec3f(*v) for v in rng.normal(size=(6, 3)) * 0.1])
    for name, level in (("pucker", -0.5), ("quarter", 0.25), ("most", 0.6)):
        inbetween = smile.CreateInbetween(name)
        inbetween.SetWeight(level)
        inbetween.SetOffsets(Vt.Vec3fArray([Gf.Vec3f(*v) for v in rng.normal(size=(6, 3)) * 0.1]))
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    binding.CreateBlendShapesAttr(["smile"])
    binding.CreateBlendShapeTargetsRel().SetTargets([smile.GetPath()])
    animation = UsdSkel.Animation.Define(stage, "/face/skeleton/talk")
    animation.CreateBlendShapesAttr(["smile"])
    for code, weight in ((0, -0.9), (12, 0.4), (24, 1.5)):
        animation.CreateBlendShapeWeightsAttr().Set([weight], code)
    UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets([animation.GetPath()])
    stage.GetRootLayer().Save()
    return stage, mesh, animation


def test_inbetween_blend_shapes_are_reached_piecewise_as_usdskel_reaches_them(tmp_path):
    """At 9 times, keys and between them (below the lowest subshape, across each, beyond the full
    shape), the loaded lips posed as the engine poses them against UsdSkel's BlendShapeQuery
    (ComputeSubShapeWeights, ComputeDeformedPoints); the shape reached linearly is far off (a real
    test); written back to USD and read again, the pose is kept."""
    stage, mesh, animation = inbetween_stage(tmp_path / "lips.usda")
    query = UsdSkel.BlendShapeQuery(UsdSkel.BindingAPI(mesh.GetPrim()))
    offsets, indices = query.ComputeSubShapePointOffsets(), query.ComputeBlendShapePointIndices()

    def usd_points(seconds):
        weights = animation.GetBlendShapeWeightsAttr().Get(seconds * 24)
        points = Vt.Vec3fArray(mesh.GetPointsAttr().Get())
        assert query.ComputeDeformedPoints(*query.ComputeSubShapeWeights(weights), indices, offsets, points)
        return np.array(points)
    scene = io.load(tmp_path / "lips.usda")
    lips = next(n for n in scene.nodes if n.mesh is not None)
    assert sorted(lips.mesh.target_names) == ["smile", "smile:most", "smile:pucker", "smile:quarter"]
    rest = np.array(mesh.GetPointsAttr().Get())
    full = rest[[1, 2, 3, 4, 8, 9]] + np.array(UsdSkel.BlendShape(stage.GetPrimAtPath("/face/lips/smile"))
                                               .GetOffsetsAttr().Get())
    far = 0.0
    for seconds in np.linspace(0.0, 1.0, 9):
        scene.animations[0].apply(seconds)
        ours = pose(lips, lips.mesh.primitives[0])["POSITION"]
        np.testing.assert_allclose(ours, usd_points(seconds), atol=1e-6)
        weight = animation.GetBlendShapeWeightsAttr().Get(seconds * 24)[0]
        far = max(far, np.abs(rest[[1, 2, 3, 4, 8, 9]] + weight * (full - rest[[1, 2, 3, 4, 8, 9]])
                              - ours[[1, 2, 3, 4, 8, 9]]).max())
    assert far > 0.05
    io.save(scene, tmp_path / "again.usda")
    again = io.load(tmp_path / "again.usda")
    lips_again = next(n for n in again.nodes if n.mesh is not None)
    again.animations[0].apply(0.7)
    np.testing.assert_allclose(pose(lips_again, lips_again.mesh.primitives[0])["POSITION"], usd_points(0.7),
                               atol=1e-6)


def test_subshape_weights_mix_the_bounding_pair_and_keys_are_added_at_crossings():
    """Analytic: between two subshapes, on one, beyond both ends; a weight from -1 to 0.5 over a second
    crosses -0.5, 0 and 0.25 at 1/3, 2/3 and 5/6 s, and a held key adds none."""
    from demoengine.io.usd_inbetweens import crossing_times, subshape_weights
    levels = np.array([-0.5, 0.0, 0.25, 1.0])
    np.testing.assert_allclose(subshape_weights(levels, [0.1, 0.25, 2.0, -1.0]),
                               [[0, 0.6, 0.4, 0], [0, 0, 1, 0], [0, 0, -4 / 3, 7 / 3], [2, -1, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(crossing_times([0.0, 1.0, 2.0], [-1.0, 0.5, 0.5], levels),
                               [0.0, 1 / 3, 2 / 3, 5 / 6, 1.0, 2.0])


def test_the_usd_load_bench_splits_the_characters_load_into_reading_and_checking(tmp_path):
    """bench/usd_load.py's split: its timers see the channel checks (a 10-joint character's 30 channels
    are made through them) and put the constructors back as they were."""
    from usd_load import check_split, timed_checks, write_character  # bench/, on pytest's pythonpath
    from demoengine.scene.animation import AnimationSampler, Channel
    write_character(tmp_path / "character.usdc", 10)
    before = (AnimationSampler.__dict__["many"], Channel.__init__)
    spent = [0.0]
    with timed_checks(spent):
        assert len(io.load(tmp_path / "character.usdc").animations[0].channels) == 30
    assert spent[0] > 0.0 and (AnimationSampler.__dict__["many"], Channel.__init__) == before
    split = check_split(tmp_path / "character.usdc", 2)
    assert split["checking_ms"] > 0.0 and split["reading_ms"] > 0.0


def hairy_character() -> tuple[Scene, Node]:
    """The small tentacle with a second primitive of hair: three strands of 3, 5 and 4 points as ribbons
    (hair.curve_ribbons) tapering along them, each its own shade, skinned a point at a time as the
    tentacle's vertex nearest it is, and moved by the tentacle's three targets (an offset a point)."""
    from demoengine.geometry.hair import curve_ribbons
    from demoengine.scene import Primitive
    scene = character()
    node = skinned(scene)
    body = node.mesh.primitives[0]
    rng = np.random.default_rng(3)
    strands = [np.c_[np.full(n, 0.1 * k), np.linspace(0.0, 0.8, n), np.full(n, 0.3)] for k, n in enumerate((3, 5, 4))]
    attributes, indices = curve_ribbons(strands, [np.linspace(0.02, 0.005, len(s)) for s in strands])
    points = np.repeat(np.concatenate(strands), 2, axis=0)
    nearest = np.argmin(np.linalg.norm(body.values("POSITION")[None] - points[:, None], axis=2), axis=1)
    attributes["JOINTS_0"] = body.attributes["JOINTS_0"][nearest]
    weights = body.values("WEIGHTS_0")[nearest]  # the first four of its six, made whole
    attributes["WEIGHTS_0"] = (weights / weights.sum(axis=1, keepdims=True)).astype(np.float32)
    shades = np.repeat(rng.uniform(0.2, 0.9, (3, 4)).astype(np.float32), [2 * len(s) for s in strands], axis=0)
    attributes["COLOR_0"] = np.c_[shades[:, :3], np.ones(len(shades), np.float32)]
    targets = [{"POSITION": np.repeat(rng.normal(0.0, 0.02, (len(points) // 2, 3)), 2, axis=0).astype(np.float32)}
               for _ in body.targets]
    hair = Primitive(attributes, indices, targets=targets, name="hair")
    node.mesh.primitives.append(hair)
    return scene, node


def test_skinned_hair_is_written_as_basis_curves_that_usdskel_poses_as_the_engine_does(tmp_path):
    """Ribbons are written as linear BasisCurves through their centrelines with their widths, colours,
    skin and blend shapes a point (not as zero-width faces): UsdSkel's own blend shapes and skinning of
    the written curves' points are the engine's pose of the ribbons' vertices, and reading the file
    back gives the ribbons again (positions, half widths, colours, weights by joint name, targets)."""
    scene, node = hairy_character()
    hair = node.mesh.primitives[1]
    io.save(scene, tmp_path / "hairy.usda")
    stage = Usd.Stage.Open(str(tmp_path / "hairy.usda"))
    curves = [p for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)]
    assert len(curves) == 1 and not any(p.GetName() == "hair" for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    written = UsdGeom.BasisCurves(curves[0])
    assert list(written.GetCurveVertexCountsAttr().Get()) == [3, 5, 4] and written.GetTypeAttr().Get() == "linear"
    np.testing.assert_allclose(written.GetWidthsAttr().Get(), 2 * np.abs(hair.values("_RIBBON")[0::2, 0]), atol=1e-7)
    posed = usdskel_posed(stage, curves[0])
    for t in (0.0, 0.41, 1.0):
        points = posed(t)
        scene.animations[0].apply(t)
        scene.update()
        np.testing.assert_allclose(points, pose(node, hair)["POSITION"][0::2], atol=1e-5, err_msg=f"{t}")
    assert_valid_usd(tmp_path / "hairy.usda")
    again = io.load(tmp_path / "hairy.usda")
    read = next(p for n in again.nodes if n.mesh is not None for p in n.mesh.primitives if p.name == "hair")
    assert read.mode == "triangles" and read.indices.tolist() == hair.indices.tolist()
    for name in ("POSITION", "_RIBBON", "COLOR_0"):
        np.testing.assert_allclose(read.values(name), hair.values(name), atol=1e-6, err_msg=name)
    np.testing.assert_allclose(read.targets[0]["POSITION"], hair.targets[0]["POSITION"], atol=1e-7)
    holder = skinned(again)
    by_name = {j.name: k for k, j in enumerate(holder.skin.joints)}
    for given, kept in ((node, hair), (holder, read)):
        joints, weights = influences(kept)
        names = np.array([j.name for j in given.skin.joints])[joints]
        dense = {(v, n): 0.0 for v in range(len(joints)) for n in by_name}
        for (v, k), w in np.ndenumerate(weights):
            dense[v, names[v, k]] += float(w)
        if kept is hair:
            expected = dense
    assert max(abs(expected[key] - dense[key]) for key in dense) < 1e-6


def test_lines_are_written_as_linear_curves_and_points_are_refused(tmp_path):
    """Lines, line strips and loops are linear BasisCurves through their vertices (segments joined where
    one starts at the vertex the one before ends), read back as the same segments; points, which the
    engine sizes in pixels, are refused with a hint."""
    from demoengine.scene import Primitive
    square = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], np.float32)
    pieces = Primitive({"POSITION": np.r_[square, square + 2]}, np.array([0, 1, 1, 2, 4, 5, 5, 6, 6, 7], np.uint32),
                       mode="lines", name="pieces")
    loop = Primitive({"POSITION": square}, mode="line_loop", name="loop")
    scene = Scene([Node("wires", mesh=Mesh([pieces, loop]))])
    io.save(scene, tmp_path / "wires.usda")
    stage = Usd.Stage.Open(str(tmp_path / "wires.usda"))
    counts = {p.GetName(): list(UsdGeom.BasisCurves(p).GetCurveVertexCountsAttr().Get())
              for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)}
    assert counts == {"pieces": [3, 4], "loop": [5]}
    assert_valid_usd(tmp_path / "wires.usda")
    read = {p.name: p for p in io.load(tmp_path / "wires.usda").nodes[0].mesh.primitives}

    def segments(primitive):
        ends = primitive.values("POSITION")[primitive.elements()]
        return sorted(map(tuple, np.round(ends.reshape(-1, 6), 6).tolist()))
    for name, given in (("pieces", pieces), ("loop", loop)):
        assert read[name].mode == "lines" and segments(read[name]) == segments(given)
    dots = Scene([Node("dots", mesh=Mesh([Primitive({"POSITION": square}, mode="points")]))])
    with pytest.raises(AssetError, match="points"):
        io.save(dots, tmp_path / "dots.usda")


def test_curves_bound_to_a_skeleton_are_skinned_through_their_basis(tmp_path):
    """UsdSkel binds curves as it binds meshes: a linear curve's drawn points are UsdSkel's skinned
    points exactly; a B-spline's samples blend their control points' weights through the basis (the
    strongest kept), which is the basis over UsdSkel's skinned control points exactly where the weights
    agree along the curve (hair bound to a head), and within 2.5% of its length where the knee bends 60
    degrees across a blend two points wide (linear skinning of blended weights departs as the bend grows)."""
    from demoengine.io.usd_curves import cubic_weights
    stage, root, skeleton, _ = skinned_column(tmp_path / "column.usda")
    made = {}
    for name, kind, x in (("wire", "linear", 0.5), ("strand", "cubic", -0.5)):
        curve = UsdGeom.BasisCurves.Define(stage, f"/figure/{name}")
        heights = np.linspace(0.0, 2.0, 9)
        controls = np.c_[np.full(9, x), heights, 0.1 * np.sin(heights)]
        curve.CreatePointsAttr([Gf.Vec3f(*p) for p in controls])
        curve.CreateCurveVertexCountsAttr([9])
        curve.CreateTypeAttr(kind)
        curve.CreateBasisAttr("bspline")
        binding = UsdSkel.BindingAPI.Apply(curve.GetPrim())
        binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
        upper = np.clip((heights - 0.75) / 0.5, 0.0, 1.0)
        binding.CreateJointIndicesPrimvar(False, 2).Set([j for _ in upper for j in (0, 1)])
        binding.CreateJointWeightsPrimvar(False, 2).Set([w for u in upper for w in (1.0 - u, u)])
        made[name] = curve
    stage.GetRootLayer().Save()
    scene = io.load(tmp_path / "column.usda")
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    query = cache.GetSkelQuery(skeleton)
    t = np.linspace(0.0, 1.0, 9)
    basis = cubic_weights("bspline", t)
    for code in (0.0, 12.0, 24.0):
        scene.animations[0].apply(code / 24.0)
        scene.update()
        for name, curve in made.items():
            points = curve.GetPointsAttr().Get()
            assert cache.GetSkinningQuery(curve.GetPrim()).ComputeSkinnedPoints(
                query.ComputeSkinningTransforms(code), points, code)
            points = np.array(points, np.float64)
            node = next(n for n in scene.nodes if n.mesh is not None and n.mesh.primitives[0].name == name)
            drawn = pose(node, node.mesh.primitives[0])["POSITION"]
            if name == "wire":
                np.testing.assert_allclose(drawn, points, atol=1e-5)
                continue
            expected = np.concatenate([basis @ points[s:s + 4] if s == 0 else (basis @ points[s:s + 4])[1:]
                                       for s in range(6)])
            error = np.linalg.norm(drawn - expected, axis=1)
            differ = [len(set(upper[s:s + 4])) > 1 for s in range(6)]  # a segment's control points' weights
            blended = np.r_[differ[0], np.repeat(differ, 8)]
            assert error[~blended].max() < 1e-5 and error.max() < 0.025 * 2.0, (code, error.max())
