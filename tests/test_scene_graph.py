"""The scene graph: world matrices against explicit products, incremental
updates, hierarchy edits, visibility, and the data holders' checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import transforms
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene, ShadowSettings, Texture, TextureRef


def random_tree(rng, count=300):
    nodes = []
    for i in range(count):
        q = rng.normal(size=4)
        node = Node(f"n{i}", translation=rng.normal(size=3), rotation=q / np.linalg.norm(q),
                    scale=rng.uniform(0.5, 2.0, size=3))
        if nodes and rng.random() < 0.8:
            nodes[rng.integers(len(nodes))].add(node)
        nodes.append(node)
    scene = Scene([n for n in nodes if n.parent is None])
    return scene, nodes


def explicit_world(node):
    m = node.local_matrix()
    for ancestor in node.ancestors():
        m = ancestor.local_matrix() @ m
    return m


def test_world_matrices_equal_the_explicit_products():
    scene, nodes = random_tree(np.random.default_rng(0))
    world = scene.world
    assert world.shape == (len(nodes), 4, 4) and world.dtype == np.float32
    for node in nodes:
        np.testing.assert_allclose(world[scene.index_of(node)], explicit_world(node), rtol=1e-5, atol=1e-4)
        composed = node.composed_world_matrix()  # double precision, the same product
        assert composed.dtype == np.float64
        np.testing.assert_allclose(composed, explicit_world(node), rtol=1e-12, atol=1e-12)
    # Parents come before children in the arrays.
    for node in nodes:
        if node.parent is not None:
            assert scene.index_of(node.parent) < scene.index_of(node)


def test_moving_one_node_recomputes_only_its_subtree():
    scene, nodes = random_tree(np.random.default_rng(1))
    scene.update()
    assert scene.update() == 0
    moved = max(nodes, key=lambda n: len(list(n.traverse())) if n.parent is not None else 0)
    subtree = list(moved.traverse())
    assert 1 < len(subtree) < len(nodes)
    untouched = {id(n): scene.world[scene.index_of(n)].copy() for n in nodes if n not in subtree}
    moved.translation = moved.translation + 1.0
    assert scene.update() == len(subtree)
    for node in nodes:
        if id(node) in untouched:
            np.testing.assert_array_equal(scene.world[scene.index_of(node)], untouched[id(node)])
        else:
            np.testing.assert_allclose(scene.world[scene.index_of(node)], explicit_world(node), rtol=1e-5, atol=1e-4)


def test_deep_chains_and_random_moves_update_to_the_explicit_products():
    rng = np.random.default_rng(2)
    chain = [Node("c0")]
    for i in range(1, 70):  # a 70-deep chain (a tentacle's joints) with side branches
        q = rng.normal(size=4)
        chain.append(chain[-1].add(Node(f"c{i}", translation=rng.normal(size=3) * 0.1, rotation=q / np.linalg.norm(q),
                                        scale=rng.uniform(0.9, 1.1, 3))))
        if i % 7 == 0:
            chain[-1].add(Node(f"leaf{i}", translation=(0.0, 0.2, 0.0)))
    scene = Scene([chain[0], Node("alone")])
    nodes = list(scene.nodes)
    scene.update()
    for _ in range(6):
        moved = [nodes[i] for i in rng.choice(len(nodes), size=rng.integers(1, 8), replace=False)]
        before = scene.world.copy()
        for node in moved:
            node.translation = node.translation + rng.normal(size=3) * 0.05
        below = {id(n) for m in moved for n in m.traverse()}
        assert scene.update() == len(below)
        for node in nodes:
            if id(node) in below:
                np.testing.assert_allclose(scene.world[scene.index_of(node)], explicit_world(node), rtol=1e-5,
                                           atol=1e-5)
            else:
                np.testing.assert_array_equal(scene.world[scene.index_of(node)], before[scene.index_of(node)])


def test_hierarchy_edits_are_seen():
    a, b, c = Node("a", translation=(1, 0, 0)), Node("b", translation=(0, 1, 0)), Node("c", translation=(0, 0, 1))
    scene = Scene([a, c])
    a.add(b)
    version = scene.structure_version
    np.testing.assert_allclose(b.world_matrix[:3, 3], [1, 1, 0])
    c.add(b)  # reparent
    assert scene.structure_version > version
    np.testing.assert_allclose(b.world_matrix[:3, 3], [0, 1, 1])
    scene.remove(c)
    assert b.scene is None and c.scene is None and len(scene.nodes) == 1
    np.testing.assert_allclose(b.world_matrix[:3, 3], [0, 1, 1])  # outside a scene: walks its parents
    assert scene.find("a") is a and scene.find("b") is None
    with pytest.raises(ConfigError, match="cycle"):
        b.add(c)
    with pytest.raises(ConfigError):
        scene.remove(b)


def test_explicit_matrix_replaces_trs():
    m = transforms.translation((1, 2, 3)) @ transforms.rotation((0, 1, 0), 0.5) @ transforms.scaling(2)
    node = Node("m", matrix=m)
    scene = Scene([node])
    np.testing.assert_allclose(node.world_matrix, m, atol=1e-6)
    node.translation = (0, 0, 0)  # the matrix's other parts stay, as glTF readers take it apart
    assert node.matrix is None
    np.testing.assert_allclose(node.world_matrix, transforms.rotation((0, 1, 0), 0.5) @ transforms.scaling(2),
                               atol=1e-6)
    node.matrix = m
    node.scale = (1, 1, 1)
    np.testing.assert_allclose(node.world_matrix, transforms.translation((1, 2, 3)) @ transforms.rotation((0, 1, 0), 0.5),
                               atol=1e-6)
    with pytest.raises(ConfigError):
        node.matrix = m
        node.rotation = (0, 0, 0, 0)
    np.testing.assert_array_equal(node.matrix, m)  # a refused part changes nothing


def test_visibility_is_inherited():
    parent, child = Node("p"), Node("c")
    parent.add(child)
    scene = Scene([parent])
    assert scene.visible.tolist() == [True, True]
    parent.visible = False
    assert scene.visible.tolist() == [False, False]
    parent.visible, child.visible = True, False
    assert scene.visible.tolist() == [True, False]
    child.layers = 4
    assert scene.layers.tolist() == [1, 4]


def test_compose_trs_matches_the_separate_matrices():
    rng = np.random.default_rng(2)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    t, s = rng.normal(size=3), rng.uniform(0.5, 2, size=3)
    axis = q[:3] / np.linalg.norm(q[:3])
    angle = 2 * math.atan2(np.linalg.norm(q[:3]), q[3])
    expected = transforms.translation(t) @ transforms.rotation(axis, angle) @ transforms.scaling(s)
    np.testing.assert_allclose(transforms.compose_trs(t[None], q[None], s[None])[0], expected, atol=1e-6)
    np.testing.assert_allclose(transforms.quaternion_to_matrix(
        transforms.quaternion_multiply(q, transforms.quaternion_from_axis_angle((1, 0, 0), 0.3))),
        transforms.quaternion_to_matrix(q) @ transforms.rotation((1, 0, 0), 0.3)[:3, :3], atol=1e-6)


def test_node_input_checks():
    with pytest.raises(ConfigError):
        Node(translation=(1, 2))
    with pytest.raises(ConfigError):
        Node(rotation=(0, 0, 0, 0)).rotation = (0, 0, 0, 0)
    with pytest.raises(ConfigError):
        Node(matrix=np.eye(3))
    node = Node(rotation=(0, 0, 2, 0))
    node.rotation = (0, 0, 2, 0)
    np.testing.assert_allclose(node.rotation, [0, 0, 1, 0])


def test_camera_lens_and_projection():
    camera = Camera(fov_y=math.radians(40), sensor_height=0.024, f_number=2.0)
    f = 0.024 / (2 * math.tan(math.radians(20)))
    assert camera.focal_length == pytest.approx(f)
    assert camera.aperture == pytest.approx(f / 2.0)
    camera.focal_length = 0.05
    assert camera.fov_y == pytest.approx(2 * math.atan(0.012 / 0.05))
    infinite = Camera(near=0.5, far=None)
    p = transforms.transform_points(infinite.projection_matrix(1.0), [[0, 0, -0.5], [0, 0, -1e9]])
    np.testing.assert_allclose(p[:, 2], [-1.0, 1.0], atol=1e-6)
    ortho = Camera(projection="orthographic", xmag=2, ymag=1, near=0.1, far=10)
    corner = transforms.transform_points(ortho.projection_matrix(), [[2, 1, -10]])
    np.testing.assert_allclose(corner, [[1, 1, 1]], atol=1e-6)
    for bad in ({"near": 0}, {"near": 2, "far": 1}, {"fov_y": 4.0}, {"projection": "fisheye"}, {"f_number": 0}):
        with pytest.raises(ConfigError):
            Camera(**bad)


def test_light_checks():
    Light("spot", inner_cone_angle=0.1, outer_cone_angle=0.5, cast_shadows=True)
    for bad in ({"kind": "area"}, {"intensity": -1}, {"kind": "spot", "inner_cone_angle": 0.6, "outer_cone_angle": 0.5},
                {"kind": "point", "cast_shadows": True}, {"range": 0}):
        with pytest.raises(ConfigError):
            Light(**bad)
    with pytest.raises(ConfigError):
        ShadowSettings(map_size=8192)
    with pytest.raises(ConfigError):
        ShadowSettings(samples=17)


def test_primitive_elements_unroll_strips_fans_and_loops_as_the_gpu_draws_them(renderer):
    """elements() lists what a draw makes: a strip's triangles wound alike (its odd ones' first two
    swapped, so every one faces the camera as the strip does), a fan's around its first vertex, line
    strips and loops as segments; and drawing the unrolled triangles covers what the strip covers."""
    from demoengine.render import View
    positions = np.array([(x, y, 0.0) for x in (-0.8, -0.2, 0.4, 0.9) for y in (0.6, -0.7)], np.float32)
    strip = Primitive({"POSITION": positions}, mode="triangle_strip")
    triangles = strip.elements()
    assert triangles.tolist() == [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5], [4, 5, 6], [6, 5, 7]]
    corners = positions[triangles]
    facing = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 2]
    assert np.all(facing > 0)  # counter-clockwise: facing the camera down -z, as the strip is drawn
    order = np.array([5, 0, 1, 2, 3])
    assert Primitive({"POSITION": positions}, order, mode="triangle_fan").elements().tolist() == \
        [[5, 0, 1], [5, 1, 2], [5, 2, 3]]
    assert Primitive({"POSITION": positions[:3]}, mode="line_loop").elements().tolist() == [[0, 1], [1, 2], [2, 0]]
    assert Primitive({"POSITION": positions[:3]}, mode="line_strip").elements().tolist() == [[0, 1], [1, 2]]
    assert Primitive({"POSITION": positions}, mode="points").elements().shape == (8, 1)
    camera = Node("camera", translation=(0.0, 0.0, 3.0),
                  camera=Camera("orthographic", xmag=1.0, ymag=1.0, near=0.1, far=10.0))
    unlit = Material("unlit", {"color": (1.0, 1.0, 1.0, 1.0)}, double_sided=False)

    def drawn(primitive):
        primitive.material = unlit
        scene = Scene([Node("strip", mesh=Mesh([primitive])), camera])
        return renderer.render_image(View(scene, camera, msaa=0, background=(0, 0, 0)), (64, 64))[..., :3]
    unrolled = Primitive({"POSITION": positions}, triangles.reshape(-1))
    one, other = drawn(Primitive({"POSITION": positions}, mode="triangle_strip")), drawn(unrolled)
    assert one.max() > 0.5 and np.array_equal(one, other)


def test_primitive_checks_and_counts():
    positions = np.random.default_rng(3).normal(size=(6, 3)).astype(np.float32)
    p = Primitive({"POSITION": positions, "TEXCOORD_0": np.zeros((6, 2))}, np.arange(6))
    assert p.triangle_count == 2 and p.indices.dtype == np.uint32
    np.testing.assert_allclose(p.bounds[0], positions.min(axis=0))
    assert Primitive({"POSITION": positions}, mode="triangle_strip").triangle_count == 4
    assert Primitive({"POSITION": positions}, mode="lines").triangle_count == 0
    version = p.version
    p.set_attribute("COLOR_0", np.ones((6, 4), np.uint8))
    assert p.version > version
    bad = [({"NORMAL": positions}, None), ({"POSITION": positions, "TEXCOORD_0": np.zeros((5, 2))}, None),
           ({"POSITION": positions, "texcoord": np.zeros((6, 2))}, None), ({"POSITION": positions}, [0, 6])]
    for attributes, indices in bad:
        with pytest.raises(ConfigError):
            Primitive(attributes, indices)
    with pytest.raises(ConfigError):
        Primitive({"POSITION": positions}, targets=[{"POSITION": np.zeros((5, 3))}])
    mesh = Mesh([p, Primitive({"POSITION": positions}, targets=[{"POSITION": np.zeros((6, 3))}] * 2)])
    assert mesh.target_count == 2


def test_material_changes_count_as_layout_or_values():
    material = Material("pbr", {"roughness": 0.5})
    version, data = material.version, material.data_version
    material.params["roughness"] = 0.7  # a value: the same program, a new parameter block
    material.alpha_cutoff = 0.25
    assert material.version == version and material.data_version == data + 2
    material.set_texture("base_color_map", Texture(np.zeros((2, 2, 4), np.uint8)))
    assert material.version == version + 1
    material.alpha_mode = "mask"
    assert material.version == version + 2
    del material.params["roughness"]
    material.params = {"metallic": 0.0}
    assert material.data_version == data + 4 and dict(material.params) == {"metallic": 0.0}
    with pytest.raises(ConfigError):
        material.alpha_mode = "additive"
    with pytest.raises(ConfigError, match="base_color"):
        material.params["base_color"] = (1.0, 1.0)
    with pytest.raises(TypeError):
        material.textures["normal_map"] = None  # read-only: set_texture() records the change


def test_blended_materials_cast_no_shadow_unless_asked():
    assert Material().casts_shadows and not Material(alpha_mode="blend").casts_shadows
    assert Material(alpha_mode="blend", cast_shadows=True).casts_shadows
    assert not Material(cast_shadows=False).casts_shadows


def test_primitive_changes_count_as_layout_or_values():
    positions = np.zeros((4, 3), np.float32)
    p = Primitive({"POSITION": positions}, np.array([0, 1, 2]))
    version, data = p.version, p.data_version
    p.set_attribute("POSITION", positions + 1)  # the same shape and type: new values
    p.indices = np.array([2, 1, 0])
    assert (p.version, p.data_version) == (version, data + 2)
    assert p.attribute_version("POSITION") == 2 and p.index_version == 2
    np.testing.assert_array_equal(p.bounds[0], [1, 1, 1])  # bounds follow the new positions
    p.set_attribute("NORMAL", np.zeros((4, 3), np.float32))  # a new attribute: a new layout
    p.indices = np.array([0, 1, 2, 3, 0, 1])
    p.material = Material()
    assert p.version == version + 3
    with pytest.raises(TypeError):
        p.attributes["COLOR_0"] = positions  # read-only: set_attribute() records the change


def test_per_instance_values_of_nodes_are_tracked_by_the_scene():
    a, b = Node("a"), Node("b", instance_params={"base_color": (1, 0, 0, 1)})
    scene = Scene([a, b])
    np.testing.assert_array_equal(scene.indices_of([b, a]), [1, 0])
    stamp = scene.instance_version
    b.instance_params["base_color"] = [0, 1, 0, 1]
    assert b.instance_params["base_color"] == (0.0, 1.0, 0.0, 1.0)
    assert scene.instance_version == stamp + 1 and scene.instance_versions.tolist() == [stamp, stamp + 1]
    with pytest.raises(ConfigError, match="finite"):
        a.instance_params["roughness"] = math.nan
    with pytest.raises(ConfigError, match="not in scene"):
        scene.indices_of([Node("stranger")])


def test_world_versions_say_which_nodes_moved():
    a, b = Node("a"), Node("b")
    scene = Scene([a, b])
    scene.update()
    first = scene.transform_version
    b.translation = (1.0, 0.0, 0.0)
    scene.update()
    assert scene.world_versions.tolist() == [first, first + 1]


def test_textures_of_every_kind_check_their_shapes():
    cube = Texture(np.zeros((6, 4, 4, 3), np.uint8), kind="cube")
    assert cube.layers == 6 and cube.stacked().shape == (24, 4, 3)
    volume = Texture(np.zeros((3, 2, 2), np.float32), kind="3d", colorspace="linear")
    assert volume.layers == 3 and Texture(np.zeros((2, 2), np.uint8)).layers == 1
    encoded = Texture(encoded=b"unused", kind="array", layers=2, decoded=np.arange(32, dtype=np.uint8).reshape(8, 4))
    assert encoded.image.shape == (2, 4, 4)  # a stacked file, unstacked
    for image, kind, message in ((np.zeros((5, 4, 4, 3), np.uint8), "cube", "6 square faces"),
                                 (np.zeros((4, 4, 5), np.uint8), "2d", "shape"),
                                 (np.zeros((2, 2), np.int16), "2d", "int16")):
        with pytest.raises(ConfigError, match=message):
            Texture(image, kind=kind)
    with pytest.raises(ConfigError, match="layer count"):
        Texture(encoded=b"x", kind="array")


def test_texture_transform_follows_khr_texture_transform():
    ref = TextureRef(Texture(np.zeros((1, 1, 4), np.uint8)), offset=(0.25, 0.5), rotation=math.pi / 2, scale=(2, 3))
    uv = np.array([0.1, 0.2, 1.0])
    # The extension's definition: scale, then rotate (by -rotation in its y-down frame), then offset.
    scaled = uv[:2] * [2, 3]
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    rotated = np.array([c * scaled[0] + s * scaled[1], -s * scaled[0] + c * scaled[1]])
    np.testing.assert_allclose((ref.uv_matrix() @ uv)[:2], rotated + [0.25, 0.5], atol=1e-6)
    assert ref.uv_matrix() is ref.uv_matrix() and not ref.uv_matrix().flags.writeable  # made once, shared


def test_sampler_settings_are_keys_by_value():
    """Equal settings hash alike (the hash made once) and find one another; different ones do not."""
    from demoengine.scene import TextureSampler
    held = {TextureSampler(filter="nearest", wrap_s="clamp"): "found"}
    assert held.get(TextureSampler(filter="nearest", wrap_s="clamp")) == "found"
    assert TextureSampler(filter="nearest") not in held and TextureSampler() == TextureSampler()


def test_texture_from_a_missing_file_is_an_asset_error(tmp_path):
    from demoengine.errors import AssetError
    with pytest.raises(AssetError, match="does not exist"):
        Texture(path=tmp_path / "missing.png").image
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(AssetError, match="not readable"):
        Texture(path=tmp_path / "bad.png").image


def test_the_changelog_names_what_changed_since_a_moment():
    from demoengine.scene import versioned
    a, b, c = Material(), Material(), Material()
    stamp = versioned.last_change()
    b.params["roughness"] = 0.5
    a.alpha_mode = "mask"
    b.params["metallic"] = 0.25
    assert versioned.changed_since(stamp) == [b, a]  # newest first, each once
    assert versioned.changed_since(versioned.last_change()) == []
    many = [Material() for _ in range(versioned.LOG_SIZE + 1)]  # made after the stamp: the log overflows
    assert versioned.changed_since(stamp) is None and c is not None and many
