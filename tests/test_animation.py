"""Animation samplers against values computed by hand from glTF 2.0's
definitions, and channels driving nodes and material parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import transforms
from demoengine.scene import Animation, AnimationSampler, Camera, Channel, Light, Material, Node, Scene
from demoengine.scene.animation import KeyTable
from demoengine.scene.node import assign_transforms


def test_step_holds_each_key_until_the_next():
    s = AnimationSampler([0.0, 1.0, 3.0], [[1.0], [5.0], [-2.0]], "STEP")
    assert [s.evaluate(t)[0] for t in (-1.0, 0.0, 0.99, 1.0, 2.5, 3.0, 9.0)] == [1, 1, 1, 5, 5, -2, -2]


def test_linear_interpolates_and_clamps():
    s = AnimationSampler([1.0, 3.0], [[0.0, 10.0], [4.0, 20.0]], "LINEAR")
    np.testing.assert_allclose(s.evaluate(1.5), [1.0, 12.5])
    np.testing.assert_allclose(s.evaluate(0.0), [0.0, 10.0])
    np.testing.assert_allclose(s.evaluate(5.0), [4.0, 20.0])
    assert s.duration == 3.0


def test_linear_rotation_is_slerp():
    half = math.sqrt(0.5)
    s = AnimationSampler([0.0, 1.0], [[0, 0, 0, 1], [0, 0, half, half]], "LINEAR")  # 0 to 90 degrees about z
    q = s.evaluate(0.5, rotation=True)
    np.testing.assert_allclose(q, [0, 0, math.sin(math.pi / 8), math.cos(math.pi / 8)], atol=1e-9)
    q = s.evaluate(0.25, rotation=True)
    np.testing.assert_allclose(q, [0, 0, math.sin(math.pi / 16), math.cos(math.pi / 16)], atol=1e-9)
    # The shorter arc: a negated end quaternion is the same rotation.
    s2 = AnimationSampler([0.0, 1.0], [[0, 0, 0, 1], [0, 0, -half, -half]], "LINEAR")
    np.testing.assert_allclose(np.abs(s2.evaluate(0.5, rotation=True)), np.abs(q * 0 + s.evaluate(0.5, rotation=True)))


def test_continuous_quaternions_keep_each_key_on_the_side_of_the_last():
    from demoengine.geometry.transforms import continuous_quaternions
    half = math.sqrt(0.5)
    keys = np.array([[0, 0, 0, 1], [0, 0, -half, -half], [0, 0, -1, 0], [0, 0, 0.6, 0.8]], float)
    kept = continuous_quaternions(keys)
    np.testing.assert_allclose(kept, [[0, 0, 0, 1], [0, 0, half, half], [0, 0, 1, 0], [0, 0, 0.6, 0.8]])
    assert np.all(np.sum(kept[1:] * kept[:-1], axis=1) >= 0)
    np.testing.assert_array_equal(keys[1], [0, 0, -half, -half])  # the input is left as it was
    tracks = np.stack([keys, -keys[::-1]], axis=1)  # two joints' tracks (keys, joints, 4) in one step
    together = continuous_quaternions(tracks)
    for j in range(2):
        np.testing.assert_allclose(together[:, j], continuous_quaternions(tracks[:, j]))


def test_cubic_spline_follows_the_hermite_form():
    # keys at t = 0 and 2; per key (in-tangent, value, out-tangent)
    outputs = [[9.0], [1.0], [0.5], [-3.0], [4.0], [7.0]]
    s = AnimationSampler([0.0, 2.0], outputs, "CUBICSPLINE")
    t, td = 0.5, 2.0
    u = t / td
    expected = ((2 * u**3 - 3 * u**2 + 1) * 1.0 + td * (u**3 - 2 * u**2 + u) * 0.5
                + (-2 * u**3 + 3 * u**2) * 4.0 + td * (u**3 - u**2) * -3.0)
    assert s.evaluate(t)[0] == pytest.approx(expected)
    assert s.evaluate(0.0)[0] == 1.0 and s.evaluate(2.0)[0] == 4.0 and s.evaluate(5.0)[0] == 4.0


def test_cubic_spline_rotations_are_normalized():
    outputs = np.array([[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0], [0, 0, 1, 0], [0, 0, 0.7071, 0.7071], [0, 0, 0, 0]])
    q = AnimationSampler([0.0, 1.0], outputs, "CUBICSPLINE").evaluate(0.5, rotation=True)
    assert np.linalg.norm(q) == pytest.approx(1.0)


def test_sampler_input_checks():
    with pytest.raises(ConfigError):
        AnimationSampler([0.0, 1.0], [[1.0]], "LINEAR")
    with pytest.raises(ConfigError):
        AnimationSampler([0.0, 0.0], [[1.0], [2.0]], "LINEAR")
    with pytest.raises(ConfigError):
        AnimationSampler([0.0], [[1.0], [2.0], [3.0]], "SMOOTH")
    with pytest.raises(ConfigError):
        AnimationSampler([0.0, 1.0], [[1.0], [2.0]], "CUBICSPLINE")


def test_channels_drive_nodes_and_material_parameters():
    node = Node("n")
    material = Material("pbr", {"roughness": 0.2})
    animation = Animation([
        Channel(AnimationSampler([0.0, 2.0], [[0, 0, 0], [2, 4, 6]]), node, "translation"),
        Channel(AnimationSampler([0.0, 4.0], [[0.0], [1.0]]), material, "params/roughness"),
        Channel(AnimationSampler([0.0, 1.0], [[0.0, 1.0], [1.0, 0.0]]), node, "weights"),
    ], name="a")
    assert animation.duration == 4.0
    animation.apply(1.0)
    np.testing.assert_allclose(node.translation, [1, 2, 3])
    assert material.params["roughness"] == pytest.approx(0.25)
    np.testing.assert_allclose(node.weights, [1.0, 0.0])
    animation.apply(5.0, loop=True)
    np.testing.assert_allclose(node.translation, [1, 2, 3])
    with pytest.raises(ConfigError):
        Channel(AnimationSampler([0.0], [[1.0]]), node, "colour")
    with pytest.raises(ConfigError):
        Channel(AnimationSampler([0.0], [[1.0]]), material, "not_there")


@pytest.mark.parametrize("target,path,sampler,message", [
    (Material("pbr"), "params/roughness", AnimationSampler([0.0, 1.0], [[0.5], [1.5]]), "roughness = 1.5"),
    (Material("pbr"), "params/roughness", AnimationSampler([0.0, 1.0], [[0, 0, 0], [1, 1, 1]]), "3 values per key"),
    (Material("pbr"), "params/shine", AnimationSampler([0.0], [[1.0]]), "no parameter 'shine'"),
    (Camera(), "focus_distance", AnimationSampler([0.0, 1.0], [[2.0], [-1.0]]), "focus_distance = -1.0"),
    (Camera(), "projection", AnimationSampler([0.0], [[1.0]]), "not animatable"),
    (Camera(), "zoom", AnimationSampler([0.0], [[1.0]]), "declares no animatable 'zoom'"),
    (Light(), "shadow/samples", AnimationSampler([0.0, 1.0], [[2.0], [8.0]]), "STEP sampler"),
    (Light(), "shadow/samples", AnimationSampler([0.0, 1.0], [[2.0], [8.5]], "STEP"), "samples = 8.5"),
])
def test_a_channel_is_refused_when_bound_naming_its_path(target, path, sampler, message):
    with pytest.raises(ConfigError, match=message) as refused:
        Channel(sampler, target, path)
    assert path in str(refused.value)


def test_bound_channels_set_declared_values_and_splines_stay_in_range():
    light = Light()
    Channel(AnimationSampler([0.0, 1.0], [[2.0], [8.0]], "STEP"), light, "shadow/samples").apply(1.0)
    assert light.shadow.samples == 8 and type(light.shadow.samples) is int
    camera = Camera()
    Channel(AnimationSampler([0.0, 1.0], [[0.05], [0.1]]), camera, "focal_length").apply(1.0)
    assert camera.focal_length == pytest.approx(0.1)
    # a spline through 0 and 1 with steep tangents overshoots between the keys: pulled back into 0..1
    material = Material("pbr")
    spline = AnimationSampler([0.0, 1.0], [[0.0], [0.0], [8.0], [0.0], [1.0], [0.0]], "CUBICSPLINE")
    assert spline.evaluate(0.6)[0] > 1.0
    Channel(spline, material, "params/roughness").apply(0.6)
    assert material.params["roughness"] == 1.0


def test_a_key_table_evaluates_samplers_of_different_lengths_as_each_alone():
    rng = np.random.default_rng(3)
    samplers = [AnimationSampler(np.cumsum(rng.uniform(0.1, 1.0, k)), rng.normal(size=(k, 2)), "LINEAR")
                for k in (1, 2, 5, 17)]
    table = KeyTable(samplers)
    for t in np.r_[-1.0, rng.uniform(0.0, 9.0, 40), 20.0, [s.times[-1] for s in samplers]]:
        expected = [[np.interp(t, s.times, s.values[:, c]) for c in range(2)] for s in samplers]
        np.testing.assert_allclose(table.evaluate(t), expected, atol=1e-12)
    steps = [AnimationSampler(s.times, s.values, "STEP") for s in samplers]
    for t in rng.uniform(-1.0, 9.0, 40):
        held = [s.values[max(np.searchsorted(s.times, t, side="right") - 1, 0)] for s in steps]
        np.testing.assert_array_equal(KeyTable(steps).evaluate(t), held)
    with pytest.raises(ConfigError, match="one interpolation and width"):
        KeyTable(samplers + steps)


def test_rows_keyed_on_one_time_line_are_found_by_one_search_as_each_alone():
    """Samplers sharing their times (joints keyed together) take one search: the keys found, at and
    between the keys and beyond both ends, are those of each row's own search."""
    rng = np.random.default_rng(5)
    times = np.cumsum(rng.uniform(0.1, 1.0, 9))
    samplers = [AnimationSampler(times, rng.normal(size=(9, 3)), "LINEAR") for _ in range(6)]
    shared = KeyTable(samplers)
    own = KeyTable(samplers + [AnimationSampler(times[:-1], rng.normal(size=(8, 3)), "LINEAR")])
    assert shared._shared_times is not None and own._shared_times is None
    for t in np.r_[-1.0, times, rng.uniform(0.0, times[-1], 30), 99.0]:
        np.testing.assert_array_equal(shared._keys_up_to(t), own._keys_up_to(t)[:6])
        np.testing.assert_array_equal(shared.evaluate(t), own.evaluate(t)[:6])


def test_an_animation_sets_every_node_as_its_channels_do_one_by_one():
    rng = np.random.default_rng(4)
    nodes = [Node(f"j{i}") for i in range(12)]
    channels = []
    for i, node in enumerate(nodes):
        keys = 3 + i % 4
        times = np.cumsum(rng.uniform(0.1, 0.5, keys))
        rotations = rng.normal(size=(keys, 4))
        cubic = rng.normal(size=(3 * keys, 3))
        channels += [Channel(AnimationSampler(times, rotations / np.linalg.norm(rotations, axis=1, keepdims=True)),
                             node, "rotation"),
                     Channel(AnimationSampler(times, cubic, "CUBICSPLINE"), node, "translation"),
                     Channel(AnimationSampler(times, rng.uniform(0.5, 2.0, (keys, 3)), "STEP"), node, "scale")]
    animation = Animation(channels)
    twins = [Node(n.name) for n in nodes]
    for t in (0.0, 0.3, 0.77, 1.4, 5.0):
        animation.apply(t)
        for channel in channels:
            twin = twins[nodes.index(channel.target)]
            Channel(channel.sampler, twin, channel.path).apply(t)
        for node, twin in zip(nodes, twins):
            np.testing.assert_allclose(node.local_matrix(), twin.local_matrix(), atol=1e-12)
    animation.channels = channels[:1]  # the batches follow the list
    nodes[5].translation = (9.0, 9.0, 9.0)
    animation.apply(0.3)
    assert nodes[5].translation.tolist() == [9.0, 9.0, 9.0]


def test_transforms_assigned_in_a_batch_are_checked_and_move_the_nodes():
    parent, child = Node("p"), Node("c")
    parent.add(child)
    scene = Scene([parent])
    scene.update()
    assign_transforms([parent, child], "rotation", [[0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(parent.rotation, [0.0, 0.0, 1.0, 0.0])
    assert scene.update() == 2
    np.testing.assert_allclose(scene.world_matrix(child)[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-6)
    with pytest.raises(ConfigError, match="'c' rotation quaternion has zero length"):
        assign_transforms([parent, child], "rotation", [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(ConfigError, match="2 rows of 3 finite numbers"):
        assign_transforms([parent, child], "scale", [[1.0, 1.0, np.nan], [1.0, 1.0, 1.0]])
    with pytest.raises(ConfigError, match="not a transform component"):
        assign_transforms([parent], "weights", [[1.0]])


def test_batched_transforms_keep_every_node_true_across_scenes_matrices_and_moves():
    """A scene holds its nodes' TRS as rows they write in place (one write for a batch): what each node
    reads, its local matrix and its world agree with a twin posed one property at a time, after a batch
    over a node placed by a matrix (its parts taken first), a batch over nodes of two scenes and of none,
    a node set by hand between batches, a subtree moved to another scene, and a scene rebuilt around
    its nodes (rows renumbered)."""
    rng = np.random.default_rng(4)

    def chain(name, count):
        nodes = [Node(f"{name}{k}", translation=rng.normal(size=3)) for k in range(count)]
        for parent, child in zip(nodes, nodes[1:]):
            parent.add(child)
        return nodes
    first, second, loose = chain("a", 6), chain("b", 3), chain("c", 2)
    scenes = [Scene([first[0]]), Scene([second[0]])]
    first[2].matrix = transforms.compose_trs([1.0, 2.0, 3.0], [0.0, 0.6, 0.0, 0.8], [2.0, 2.0, 2.0])
    for scene in scenes:
        scene.update()
    nodes = first + second + loose

    def expected(node):  # the twin: the node's parts composed down its own chain, one at a time
        local = transforms.compose_trs(node.translation, node.rotation, node.scale) if node.matrix is None \
            else node.matrix
        return local if node.parent is None else expected(node.parent) @ local

    def check():
        for scene in scenes:
            scene.update()
        for node in nodes:
            if node.scene is not None:
                np.testing.assert_allclose(node.scene.world_matrix(node), expected(node), atol=1e-5,
                                           err_msg=node.name)
    for step in range(4):
        quaternions = rng.normal(size=(len(first), 4))
        assign_transforms(first, "rotation", quaternions)  # one scene's, a matrix node among them
        np.testing.assert_allclose(first[3].rotation, quaternions[3] / np.linalg.norm(quaternions[3]))
        assert first[2].matrix is None
        assign_transforms(second + loose, "translation", rng.normal(size=(5, 3)))  # two places, one per node
        first[4].scale = (0.5, 1.5, 1.0)  # by hand, between batches
        check()
    scenes[1].add(first[3])  # a subtree moved: its rows now the other scene's
    assign_transforms(first[3:], "scale", np.full((3, 3), 1.25))
    check()
    scenes[0].add(Node("new root"))  # rebuilt: rows renumbered, values kept
    assign_transforms(first[:3], "translation", np.zeros((3, 3)))
    check()
    assert [n.translation.tolist() for n in first[:3]] == [[0.0, 0.0, 0.0]] * 3


def test_samplers_and_channels_made_many_at_once_are_checked_as_one_at_a_time():
    """AnimationSampler.many / Channel.many (a skeleton's joints in one step) give what one at a time
    gives, and refuse what it refuses: a value outside a declaration, a non-finite key, times out of order."""
    from demoengine.errors import ConfigError
    from demoengine.scene import Node
    times = [0.0, 0.5, 1.0]
    tracks = np.random.default_rng(1).normal(size=(3, 4, 3))
    joints = [Node(f"j{k}") for k in range(4)]
    channels = Channel.many(AnimationSampler.many(times, tracks), joints, "translation")
    for k, channel in enumerate(channels):
        alone = Channel(AnimationSampler(times, tracks[:, k]), joints[k], "translation")
        np.testing.assert_array_equal(channel.sampler.values, alone.sampler.values)
        assert channel.target is joints[k]
        assert channel.sampler.evaluate(0.75).tolist() == alone.sampler.evaluate(0.75).tolist()
    paints = [Material("pbr") for _ in range(4)]
    rough = np.full((3, 4), 0.5)
    assert len(Channel.many(AnimationSampler.many(times, rough), paints, "params/roughness")) == 4
    rough[2, 3] = 1.5  # beyond the last material's roughness range
    with pytest.raises(ConfigError, match="roughness = 1.5 is not"):
        Channel.many(AnimationSampler.many(times, rough), paints, "params/roughness")
    broken = tracks.copy()
    broken[1, 2, 0] = np.nan
    with pytest.raises(ConfigError, match="must be finite"):
        AnimationSampler.many(times, broken)
    with pytest.raises(ConfigError, match="strictly increasing"):
        AnimationSampler.many([0.0, 1.0, 0.5], tracks)
