"""Animated characters end to end: the procedural tentacle's rig and
targets against independent checks, posed bounds that hold the pose, and
``render FILE`` choosing an animation, framing the posed model and saying
when a file is beyond the device."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from demoengine import io
from demoengine.cli import main
from demoengine.demos.scene_file import chosen_animations
from demoengine.demos.tentacle import tentacle
from demoengine.errors import ConfigError
from demoengine.scene import Animation, AnimationSampler, Channel, Mesh, Node, Primitive, Scene
from demoengine.scene.pose import influences, pose, posed_box, posed_points_box

from test_deform import rig


def world_positions(node) -> np.ndarray:
    world = node.scene.world_matrix(node).astype(np.float64)
    return pose(node, node.mesh.primitives[0])["POSITION"] @ world[:3, :3].T + world[:3, 3]


@pytest.mark.parametrize("count", [1, 4, 6])
def test_the_tentacles_skin_weights_sum_to_one_over_the_nearest_joints(count):
    scene = tentacle(rings=8, segments=6, joints=5, influences=count, targets=0, active=1)
    primitive = scene.find("tentacle").mesh.primitives[0]
    joints, weights = influences(primitive)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    assert ("JOINTS_1" in primitive.attributes) == (count > 4)
    heights = primitive.attributes["POSITION"][:, 1]
    segment = np.clip((heights / 2.0 * 5).astype(int), 0, 4)  # 2 m over 5 joints
    heaviest = joints[np.arange(len(joints)), weights.argmax(axis=1)]
    np.testing.assert_array_equal(heaviest, segment)


def test_the_tentacles_target_normals_are_the_normals_of_the_swollen_surface():
    scene = tentacle(rings=80, segments=64, joints=4, targets=3, active=1)
    primitive = scene.find("tentacle").mesh.primitives[0]
    positions = primitive.attributes["POSITION"].astype(np.float64)
    triangles = primitive.indices.reshape(-1, 3)
    for target in primitive.targets:
        swollen = positions + target["POSITION"]
        corners = swollen[triangles]
        faces = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])  # area-weighted
        numeric = np.zeros_like(swollen)
        for k in range(3):
            np.add.at(numeric, triangles[:, k], faces)
        moved = np.linalg.norm(target["POSITION"], axis=1) > 1e-3
        seam = np.abs(np.arctan2(positions[:, 0], positions[:, 2])) > 3.0  # one side's faces only there
        inner = moved & ~seam
        numeric = numeric[inner] / np.linalg.norm(numeric[inner], axis=1, keepdims=True)
        analytic = primitive.attributes["NORMAL"][inner] + target["NORMAL"][inner]
        analytic /= np.linalg.norm(analytic, axis=1, keepdims=True)
        assert inner.sum() > 200
        assert np.percentile(np.degrees(np.arccos(np.clip((numeric * analytic).sum(1), -1, 1))), 95) < 3.0


def test_the_swim_loops_and_keeps_a_window_of_targets_active():
    scene = tentacle(rings=6, segments=5, joints=6, targets=20, active=5, seconds=2.0)
    body, swim = scene.find("tentacle"), scene.animations[0]
    active = []
    for t in np.linspace(0.0, 2.0, 23):
        swim.apply(t)
        active.append(int(np.count_nonzero(body.weights > 0.01)))
    assert 4 <= min(active) and max(active) <= 6  # between keys, one fading in as one fades out
    swim.apply(0.0)
    start = world_positions(body)
    swim.apply(0.7)
    assert np.abs(world_positions(body) - start).max() > 0.1  # it moves
    swim.apply(2.0)
    np.testing.assert_allclose(world_positions(body), start, atol=1e-5)  # and comes back
    with pytest.raises(ConfigError, match="not a shape"):
        tentacle(influences=9)


@pytest.mark.parametrize("influences,targets", [(4, 0), (8, 7), (0, 12)])
def test_a_posed_box_holds_every_deformed_vertex(influences, targets):
    node, primitive = rig(np.random.default_rng(influences + targets), influences, targets)
    lo, hi = posed_box(node, primitive)
    points = world_positions(node)
    slack = 1e-5 * np.ptp(points, axis=0).max()
    assert np.all(points >= lo - slack) and np.all(points <= hi + slack)
    scene_lo, scene_hi = node.scene.bounds()
    assert np.all(scene_lo <= lo + 1e-9) and np.all(scene_hi >= hi - 1e-9)
    exact_lo, exact_hi = node.scene.bounds(exact=True)
    np.testing.assert_allclose(posed_points_box(node, primitive)[0], exact_lo)
    np.testing.assert_allclose(exact_lo, points.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(exact_hi, points.max(axis=0), atol=1e-9)


def test_chosen_animations_by_default_name_index_and_all():
    walk, wave = Animation(name="walk"), Animation(name="wave")
    assert chosen_animations([walk, wave], None) == [walk] and chosen_animations([], None) == []
    assert chosen_animations([walk, wave], "wave") == [wave]
    assert chosen_animations([walk, wave], "1") == [wave]
    assert chosen_animations([walk, wave], "all") == [walk, wave]
    with pytest.raises(ConfigError, match="no animation of that name") as missing:
        chosen_animations([walk, wave], "run")
    assert "0: walk, 1: wave" in str(missing.value)
    with pytest.raises(ConfigError, match="has 2 animations"):
        chosen_animations([walk, wave], "2")
    with pytest.raises(ConfigError, match="has no animations"):
        chosen_animations([], "walk")


def covered(path) -> float:
    """The fraction of an image's pixels that are not the black background."""
    with Image.open(path) as image:
        return float(np.mean(np.asarray(image.convert("L")) > 8))


def test_render_file_plays_the_chosen_animation_and_frames_the_posed_model(tmp_path, capsys):
    scene = tentacle(rings=12, segments=10, joints=4, targets=2, active=1, seconds=1.0)
    root = scene.find("joint 0")
    far = Animation([Channel(AnimationSampler([0.0, 1.0], [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]]), root,
                             "translation")], name="away")
    scene.animations.append(far)
    path = io.save(scene, tmp_path / "tentacle.glb")
    shots = {}
    for name, args in {"first": [], "away": ["--animation", "away"], "both": ["--animation", "all"],
                       "index": ["--animation", "1"]}.items():
        out = tmp_path / f"{name}.png"
        assert main(["render", str(path), "-o", str(out), "--size", "64x64", "--msaa", "0", "--time", "1",
                     *args]) == 0
        shots[name] = out
    for out in shots.values():
        assert covered(out) > 0.005  # the model is in the picture wherever its animation took it (framed
        # over all of the animation: carried 3 m, it is seen where it got to, not followed)
    first, away, index = (np.asarray(Image.open(shots[a])) for a in ("first", "away", "index"))
    np.testing.assert_array_equal(away, index)
    assert np.abs(first.astype(int) - away).max() > 100  # curled by the swim, straight while carried away
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--animation", "run"]) == 2
    assert "0: swim, 1: away" in capsys.readouterr().err
    assert main(["render", "check", "-o", str(tmp_path / "x.png"), "--animation", "0"]) == 2
    assert "for scene files" in capsys.readouterr().err


def test_render_file_says_when_its_targets_are_beyond_the_device(tmp_path, capsys, device):
    layers = device.capabilities.max_array_layers
    triangle = np.eye(3, dtype=np.float32)
    targets = [{"POSITION": np.zeros((3, 3), np.float32)}] * (layers + 1)
    face = Primitive({"POSITION": triangle}, targets=targets)
    path = io.save(Scene([Node("head", mesh=Mesh([face], weights=np.zeros(layers + 1), name="face"))]),
                   tmp_path / "face.glb")
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--size", "16x16"]) == 2
    error = capsys.readouterr().err
    assert "node 'head', mesh 'face' primitive 0" in error and f"{layers} layers" in error
    assert not (tmp_path / "x.png").exists()


def test_the_tentacle_module_writes_a_file_that_loads_skinned_and_animated(tmp_path, capsys):
    from demoengine.demos.tentacle import main as write_tentacle
    path = tmp_path / "tentacle.glb"
    assert write_tentacle([str(path)]) == 0
    scene = io.load(path)
    body = scene.find("tentacle")
    assert len(body.skin.joints) == 12 and len(body.mesh.primitives[0].targets) == 8
    assert [a.name for a in scene.animations] == ["swim"] and len(scene.animations[0].channels) == 13
    assert write_tentacle([]) == 2 and "usage" in capsys.readouterr().err


def test_scenes_a_renderer_has_drawn_are_freed_with_their_gpu_data(tmp_path, device):
    import gc
    import weakref

    from demoengine.gpu import RenderTarget
    from demoengine.render import Renderer, View
    from demoengine.render.framing import framing_camera
    path = io.save(tentacle(rings=10, segments=8, joints=4, targets=3, active=1), tmp_path / "t.glb")
    renderer = Renderer(device)
    target = RenderTarget(device, (32, 32), color=("srgba8",), depth="depth24")
    alive, counts = [], []
    try:
        for i in range(50):  # the same file loaded and drawn again and again, as a long-running viewer does
            scene = io.load(path)
            scene.animations[0].apply(0.1 * i)
            renderer.render(View(scene, framing_camera(scene), msaa=0), target)
            alive.append(weakref.ref(scene))
            del scene
            gc.collect()
            counts.append(renderer.resources.counts())
        assert sum(ref() is not None for ref in alive) <= 1  # the one drawn last may stay until the next frame
        assert counts[-1] == counts[5]  # GPU copies of dead scenes are released, not piled up
    finally:
        target.release()
        renderer.release()
