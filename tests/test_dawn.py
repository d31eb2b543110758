"""The Dawn demo: the sculpted head, its blendshapes (named, local to their
regions, mirrored left and right), the skeleton that carries face, body and
hair, the timeline, the two skins, and the command line."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from scipy.spatial import cKDTree

from demoengine.cli import main
from demoengine.demos import DawnDemo, get_demo
from demoengine.demos import dawn_character as character
from demoengine.demos import dawn_wings
from demoengine.demos.dawn import BLINK, BLINKS, EXPRESSIONS, expression_weights
from demoengine.render import Renderer
from demoengine.scene.pose import pose


@pytest.fixture(scope="module")
def head():
    return character.build_head()


@pytest.fixture(scope="module")
def demo(device):
    built = DawnDemo(device)
    yield built
    built.release()


def test_the_head_is_a_refined_cage_sculpted_into_a_face(head):
    part, depth, marks = head
    positions = part.attributes["POSITION"]
    side = character.CAGE_SPLITS * 2 ** character.SUBDIVISION_LEVEL  # refined quads along a side of the cube
    assert len(positions) == 6 * side ** 2 + 2  # the cube-sphere cage's vertices after its levels
    assert len(part.indices) == 6 * side ** 2 * 2  # every refined quad as two triangles
    front = positions[np.argmax(positions[:, 2])]
    assert abs(front[0]) < 0.004 and -0.035 < front[1] < -0.01  # the nose tip leads the face
    assert np.abs(positions[:, 0]).max() > character.HEAD_RADII[0] + 0.007  # ears stand out
    np.testing.assert_allclose(np.linalg.norm(part.attributes["NORMAL"], axis=1), 1.0, atol=1e-5)
    assert part.attributes["_OCCLUSION"].min() < 0.8 <= part.attributes["_OCCLUSION"].max()


def test_the_cage_is_drawn_towards_the_face_by_a_conformal_map():
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    mapped = character.face_weighted(directions, 2.0)
    np.testing.assert_allclose(np.linalg.norm(mapped, axis=1), 1.0, atol=1e-12)
    angle = np.arccos(np.clip(directions[:, 2], -1, 1))
    np.testing.assert_allclose(np.arccos(np.clip(mapped[:, 2], -1, 1)), 2 * np.arctan(np.tan(angle / 2) / 2.0),
                               atol=1e-7)  # the stereographic plane scaled by a half: angles from the face
    turn = np.arctan2(directions[:, 1], directions[:, 0])
    np.testing.assert_allclose(np.arctan2(mapped[:, 1], mapped[:, 0]), turn, atol=1e-9)  # the meridians kept
    poles = character.face_weighted(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1e-4, 0.0, 1.0]]), 2.0)
    np.testing.assert_allclose(poles[:2], [[0, 0, 1], [0, 0, -1]])
    assert poles[2, 0] == pytest.approx(0.5e-4, rel=1e-3)  # twice as dense at the face


def test_the_lids_wrap_the_eyeballs_open_on_them_and_close_in_a_blink(head):
    """The skin over each eyeball lies on the lid's sphere, LID over the ball, except in the opening,
    where it is tucked behind the ball so that the ball shows; the blink turns the upper lid down until
    the skin covers the ball's front."""
    part, _, marks = head
    positions = part.attributes["POSITION"].astype(np.float64)
    blinks = dict(zip(part.target_names, part.targets))
    for side, name, centre in zip((1.0, -1.0), ("blink_L", "blink_R"), character.eye_centres(marks)):
        distance = np.linalg.norm(positions - centre, axis=1)
        inside, _ = character._opening(positions, centre, side)
        zone = character._lid_zone(positions, centre) == 1.0
        lid, opening = zone & (inside == 0.0), zone & (inside == 1.0)
        assert lid.sum() > 50 and opening.sum() > 20
        np.testing.assert_allclose(distance[lid], character.EYE_RADIUS + character.LID, atol=1e-6)
        assert distance[opening].max() < character.EYE_RADIUS
        front = (np.linalg.norm(positions[:, :2] - centre[:2], axis=1) < 0.0015) & (positions[:, 2] > centre[2])
        assert distance[front].max() < character.EYE_RADIUS  # open: the ball in front of the skin
        closed = np.linalg.norm(positions + blinks[name]["POSITION"] - centre, axis=1)
        moved = positions + blinks[name]["POSITION"]
        front = (np.linalg.norm(moved[:, :2] - centre[:2], axis=1) < 0.0015) & (moved[:, 2] > centre[2])
        assert closed[front].max() > character.EYE_RADIUS + 0.8 * character.LID  # closed: a lid over it


def test_brows_and_lashes_grow_where_they_belong_and_ride_on_their_roots(head):
    part, _, marks = head
    strands = character.build_face_hair(part, marks, brows=300, lashes=40, seed=2)
    points = strands.attributes["POSITION"].astype(np.float64)
    assert strands.target_names == part.target_names and len(strands.targets) == len(part.targets)
    brow = points[:, 1] > 0.02  # the brows' vertices; the lashes' are about the eyes, below
    assert brow.sum() > 0 and (~brow).sum() > 0
    assert np.all(np.abs(points[brow, 0]) > 0.008) and np.all(np.abs(points[brow, 0]) < 0.058)
    centres = character.eye_centres(marks)
    to_eye = np.minimum(*(np.linalg.norm(points[~brow] - c, axis=1) for c in centres))
    assert to_eye.min() >= character.EYE_RADIUS + character.LID - 1e-6 and to_eye.max() < 0.025
    lashes = points[~brow]
    assert cKDTree(lashes).query(lashes * [-1.0, 1.0, 1.0])[0].max() < 1e-7  # the two eyes' mirror images
    targets = dict(zip(strands.target_names, (t["POSITION"].astype(np.float64) for t in strands.targets)))
    assert np.all(targets["brow_up_L"][brow & (points[:, 0] > 0.02), 1] > 0.0)  # a raised brow lifts its hair
    assert np.all(targets["blink_L"][~brow & (points[:, 0] > 0), 1] <= 1e-9)  # lashes go down with the lid
    assert np.abs(targets["blink_L"][~brow & (points[:, 0] > 0)]).max() > 0.004
    roots = np.flatnonzero(strands.attributes["TEXCOORD_0"][:, 1] == 0.0)
    starts = np.append(roots[::2], len(points))
    for name, delta in targets.items():  # each strand's vertices move as its root does
        for first, end in zip(starts[:-1:37], starts[1::37]):
            np.testing.assert_array_equal(delta[first:end], np.broadcast_to(delta[first], (end - first, 3)), name)


def test_the_chest_shows_its_collarbones_and_the_notch_between_them():
    """The torso's front carries the collarbones' ridges over hollows, the notch at the neck's base and the
    neck's muscles; its back is untouched."""
    body = character.build_body()
    positions = body.attributes["POSITION"].astype(np.float64)
    normals = body.attributes["NORMAL"].astype(np.float64)
    lifted = character._chest_and_neck(positions, normals) - positions
    height = np.einsum("nc,nc->n", lifted, normals)
    on_bone = character._near_curve(positions, character.CLAVICLE, 0.002) > 0.9
    notch = np.linalg.norm(positions[:, :2] - [0.0, -0.163], axis=1) < 0.004
    assert on_bone.sum() > 0 and notch.sum() > 0
    assert height[on_bone & (positions[:, 2] > 0.03)].min() > 0.001  # a ridge over each collarbone
    assert height[notch & (positions[:, 2] > 0.03)].max() < -0.002  # the notch
    assert np.all(lifted[positions[:, 2] < 0.0] == 0.0)  # nothing at her back


def test_four_veined_wings_mirror_each_other_behind_her_and_flutter(demo):
    wings = dawn_wings.build_wings()
    positions = wings.attributes["POSITION"].astype(np.float64)
    joints, weights = wings.attributes["JOINTS_0"], wings.attributes["WEIGHTS_0"]
    wing_joints = {character.JOINT["wing_L"], character.JOINT["wing_R"]}
    assert set(np.unique(joints[:, 0])) == wing_joints and np.all(weights[:, 0] == 1.0)  # each on its joint alone
    left = joints[:, 0] == character.JOINT["wing_L"]
    assert np.all(positions[left, 0] > 0) and np.all(positions[~left, 0] < 0)
    assert cKDTree(positions[left]).query(positions[~left] * [-1.0, 1.0, 1.0])[0].max() < 1e-7  # mirrored
    assert positions[:, 2].max() < -0.1  # behind her back
    assert positions[:, 1].max() > -0.05  # the upper pair rises above her shoulders (-0.19) past her chin
    texture = dawn_wings.wing_texture(64)
    alpha = texture[..., 3] / 255.0
    assert np.median(alpha) < 0.35 and alpha.max() > 0.85  # a clear membrane between opaque veins
    node = demo.scene.find("wings")
    posed = []
    for time in (2.0, 2.15, 2.3):
        demo.view_at(time).scene.update()
        posed.append(pose(node, node.mesh.primitives[0])["POSITION"].astype(np.float64))
    assert np.abs(posed[1] - posed[0]).max() > 0.01 and np.abs(posed[2] - posed[1]).max() > 0.01  # they beat
    assert max(p[:, 2].max() for p in posed) < -0.06  # and stay behind her


def test_the_tree_stands_behind_her_its_leaves_on_their_twigs_and_in_her_frames(device, demo):
    """The bough and twigs pass behind her (behind her wings); every leaf's stalk lies on its twig, its
    quad flat and square (normal across the midrib); leaves and bark show in her frames as they turn
    (drawn alone in a colour nothing else has: some of the frame, not most of it)."""
    from dataclasses import replace

    from demoengine.demos import dawn_setting as setting
    bark, leaves = setting.build_bark(), setting.build_leaves()
    assert bark.positions[:, 2].max() < -0.2 and leaves.positions[:, 2].max() < -0.2
    quads = leaves.positions.reshape(-1, 4, 3).astype(np.float64)
    stalks = (quads[:, 0] + quads[:, 1]) / 2
    on = np.zeros(len(stalks), bool)
    for path in setting.TWIGS:
        path = np.asarray(path)
        for a, b in zip(path[:-1], path[1:]):
            t = np.clip((stalks - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            on |= np.linalg.norm(stalks - (a + t[:, None] * (b - a)), axis=1) < 1e-6
    assert on.all() and len(quads) == setting.LEAVES_PER_TWIG * len(setting.TWIGS)
    midrib = (quads[:, 2] + quads[:, 3]) / 2 - stalks
    normals = leaves.normals.reshape(-1, 4, 3)[:, 0]
    assert np.abs(np.einsum("nc,nc->n", normals, midrib)).max() < 1e-6
    tree = demo.scene.find("tree")
    assert [p.material.alpha_mode for p in tree.mesh.primitives] == ["opaque", "mask"]
    renderer = Renderer(device)
    hidden = [node for node in demo.scene.traverse() if node.mesh is not None and node is not tree]
    try:
        for time in (1.0, 9.0):
            view = demo.view_at(time)
            for node in hidden:
                node.visible = False
            image = renderer.render_image(replace(view, background=(1.0, 0.0, 1.0), post=[], msaa=0),
                                          (128, 72))[..., :3].astype(int)
            for node in hidden:
                node.visible = True
            share = 1.0 - ((image[..., 0] > 200) & (image[..., 1] < 30) & (image[..., 2] > 200)).mean()
            assert 0.03 < share < 0.5, (time, share)
    finally:
        for node in hidden:
            node.visible = True
        renderer.release()


def test_freckles_dust_the_nose_and_cheeks_only():
    points = character.texel_points(128)
    marks = character.landmarks()
    spots = character.freckles(points, marks, (128, 128), count=500).reshape(-1)
    assert 0.0 <= spots.min() and spots.max() <= 1.0
    nose = np.linalg.norm(points - character.front(0.0, -0.006), axis=1) < 0.012
    far = (points[:, 2] < -0.02) | (np.abs(points[:, 1] + 0.01) > 0.06)  # the back and sides, brow up, chin down
    assert spots[nose].mean() > 0.05 and spots[far].max() < 0.02


def test_two_dozen_named_blendshapes_each_keep_to_their_region(head):
    part, _, marks = head
    names = part.target_names
    assert len(names) >= 24 and len(set(names)) == len(names)
    for wanted in ("smile", "frown", "surprise", "anger", "blink_L", "blink_R", "brow_up_L", "brow_up_R",
                   "jaw_open", "smirk_L", "smirk_R"):
        assert wanted in names
    positions = part.attributes["POSITION"].astype(np.float64)
    for name, target in zip(names, part.targets):
        moved = np.linalg.norm(target["POSITION"], axis=1)
        assert moved.max() > 0.002, name  # it does something
        assert np.all(moved[positions[:, 1] > 0.075] == 0.0), name  # the scalp stays put
        assert np.all(moved[positions[:, 2] < -0.03] == 0.0), name  # so does the back of the head
        if name.endswith("_L"):
            assert np.all(moved[positions[:, 0] < -0.03] == 0.0), name  # her left side only
        if name.endswith("_R"):
            assert np.all(moved[positions[:, 0] > 0.03] == 0.0), name


def test_left_and_right_blendshapes_mirror_each_other(head):
    part, _, _ = head
    positions = part.attributes["POSITION"].astype(np.float64)
    distance, mirror = cKDTree(positions).query(positions * [-1.0, 1.0, 1.0])
    assert distance.max() < 1e-6  # the head is symmetric, vertex for vertex
    deltas = dict(zip(part.target_names, (t["POSITION"].astype(np.float64) for t in part.targets)))
    pairs = [name[:-2] for name in deltas if name.endswith("_L")]
    assert len(pairs) >= 7
    for base in pairs:
        np.testing.assert_allclose(deltas[f"{base}_R"], deltas[f"{base}_L"][mirror] * [-1.0, 1.0, 1.0], atol=1e-7)
    np.testing.assert_allclose(deltas["mouth_right"], deltas["mouth_left"][mirror] * [-1.0, 1.0, 1.0], atol=1e-7)


def test_the_timeline_blends_expressions_and_blinks():
    names = ["smile", "surprise", "anger", "sadness", "smirk_L", "brow_up_R", "blink_L", "blink_R", "jaw_open",
             "squint_L", "frown"]
    for name, peak, start, full, hold, gone in EXPRESSIONS:
        weights = dict(zip(names, expression_weights(0.5 * (full + hold), names)))
        assert weights[name] == pytest.approx(peak)
        assert dict(zip(names, expression_weights(start - 0.01, names)))[name] == 0.0 or name in ("smirk_L",)
    blink = dict(zip(names, expression_weights(BLINKS[1] + BLINK / 2, names)))
    assert blink["blink_L"] == pytest.approx(1.0) and blink["blink_R"] == pytest.approx(1.0)
    assert dict(zip(names, expression_weights(BLINKS[1] + 2 * BLINK, names)))["blink_L"] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(expression_weights(0.1, names), 0.0, atol=1e-6)  # she starts at rest
    assert expression_weights(6.3, names)[names.index("jaw_open")] > 0.0  # talking while angry


def test_the_skeleton_carries_face_body_and_hair_as_the_cpu_poses_them(device, demo):
    """At t = 2 (a smile, the head turned, the arms raised) the GPU's
    deformed face and body equal the CPU's pose, and every strand's root
    sits on the skinned scalp within 1e-5 m."""
    view = demo.view_at(2.0)
    view.scene.update()
    face, body, strands = (view.scene.find(n) for n in ("face", "body", "hair"))
    renderer = Renderer(device)
    try:
        for node in (face, body):
            gpu = renderer.deformed_vertices(node)["POSITION"]
            np.testing.assert_allclose(gpu, pose(node, node.mesh.primitives[0])["POSITION"], atol=2e-6)
        scalp = renderer.deformed_vertices(face)["POSITION"]
        hair_points = renderer.deformed_vertices(strands)["POSITION"]
    finally:
        renderer.release()
    head = face.mesh.primitives[0]
    assert np.abs(scalp - head.attributes["POSITION"]).max() > 0.01  # the head did turn
    roots = demo.hair_roots
    expected = np.einsum("nk,nkc->nc", roots.barycentric, scalp[head.indices.reshape(-1, 3)[roots.triangles]])
    vertices_per_strand = len(hair_points) // len(roots)
    assert np.abs(hair_points[::vertices_per_strand] - expected).max() < 1e-5


def test_frames_are_a_pure_function_of_time(device, demo):
    renderer = Renderer(device)
    try:
        first = demo.render(renderer, 3.0, (64, 36), msaa=0)
        demo.render(renderer, 7.0, (64, 36), msaa=0)
        again = demo.render(renderer, 3.0, (64, 36), msaa=0)
    finally:
        renderer.release()
    np.testing.assert_array_equal(first, again)
    assert demo.active_blendshapes(1.8) >= 2 and demo.active_blendshapes(0.1) == 0


def test_the_two_skins_render_differently_and_the_command_line_picks_one(device, tmp_path):
    modern = get_demo("dawn", device, {"skin": "modern"})
    try:
        assert modern.face.mesh.primitives[0].material.surface == "skin_preintegrated"
    finally:
        modern.release()
    images = []
    for skin in ("2003", "modern"):
        out = tmp_path / f"dawn-{skin}.png"
        assert main(["render", "dawn", "--time", "1.8", "-o", str(out), "--size", "96x54", "--msaa", "0",
                     "--option", f"skin={skin}"]) == 0
        with Image.open(out) as image:
            images.append(np.asarray(image.convert("RGB"), dtype=np.float64))
    assert np.abs(images[0] - images[1]).mean() > 1.0


@pytest.mark.parametrize("time", [1.0, 6.0, 11.0])
def test_she_stands_before_a_backdrop_that_fills_every_frame(device, demo, time):
    """A soft dusk behind her, not a void: drawn with a clear colour nothing else has (pure red) and no
    post pass, no pixel of a frame along the camera's path is that colour (a dome beyond the lens's far
    plane showed it about her head)."""
    from dataclasses import replace
    renderer = Renderer(device)
    try:
        image = renderer.render_image(replace(demo.view_at(time), background=(1.0, 0.0, 0.0), post=[], msaa=0),
                                      (128, 72))[..., :3].astype(int)
    finally:
        renderer.release()
    clear = (image[..., 0] > 200) & (image[..., 1] < 30) & (image[..., 2] < 30)
    assert not clear.any(), f"{int(clear.sum())} pixels of the clear colour"
