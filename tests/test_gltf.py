"""glTF reading and writing: hand-built fixtures load with the expected
values, read-write-read round trips are exact, the engine's extensions
survive, and the Khronos validator accepts what the writer writes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from demoengine import io
from demoengine.errors import AssetError
from demoengine.params import Param, TextureSlot
from demoengine.surfaces import Surface, register_surface
from demoengine.demos.check import check_scene
from demoengine.geometry import primitives
from demoengine.scene import (Animation, AnimationSampler, Camera, Channel, Light, Material, Mesh, Node, Primitive,
                              Scene, SubdivisionSurface, Texture, TextureRef)

from khronos import assert_khronos_clean
from gltf_fixtures import BOX_INDICES, BOX_POSITIONS, BOX_UV, CHECKER, morph_and_sparse, skinned_strip, textured_box

GLTF_PBR_DEFAULTS = {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 1.0, "roughness": 1.0, "emissive": (0.0, 0.0, 0.0)}


@pytest.mark.parametrize("variant", ["embedded", "external", "binary"])
def test_a_textured_box_loads_with_its_values(tmp_path, variant):
    scene = io.load(textured_box(variant, tmp_path))
    assert scene.name == "main"
    assert [n.name for n in scene.nodes] == ["box", "camera", "lamp"]
    box = scene.find("box")
    assert box.extras == {"note": "kept"}
    np.testing.assert_array_equal(box.translation, [0, 0.5, 0])
    primitive = box.mesh.primitives[0]
    attributes = primitive.attributes
    np.testing.assert_array_equal(attributes["POSITION"], BOX_POSITIONS)
    assert attributes["TEXCOORD_0"].dtype == np.uint8          # kept normalized, as stored
    np.testing.assert_array_equal(attributes["TEXCOORD_0"], BOX_UV)
    np.testing.assert_array_equal(primitive.indices, BOX_INDICES)
    material = primitive.material
    assert (material.surface, material.name, material.alpha_mode, material.alpha_cutoff, material.double_sided) == \
        ("pbr", "painted", "mask", 0.3, True)
    assert material.params == {"base_color": (1, 0.5, 0.25, 1), "metallic": 0.0, "roughness": 0.7,
                               "emissive": (0.1, 0.2, 0.3), "emissive_strength": 4.0}
    ref = material.textures["base_color_map"]
    assert (ref.offset, ref.rotation, ref.scale, ref.texcoord) == ((0.5, 0.0), 0.25, (2.0, 2.0), 0)
    assert (ref.sampler.filter, ref.sampler.mipmaps, ref.sampler.wrap_s, ref.sampler.wrap_t) == \
        ("nearest", True, "clamp", "mirror")
    np.testing.assert_array_equal(ref.texture.image, CHECKER)
    assert ref.texture.colorspace == "srgb" and ref.texture.name == "checker"
    camera = scene.find("camera").camera
    assert (camera.fov_y, camera.near, camera.far) == (0.8, 0.05, 50.0)
    light = scene.find("lamp").light
    assert (light.kind, light.color, light.intensity, light.range) == ("spot", (1, 0.9, 0.8), 20, 10)
    assert (light.inner_cone_angle, light.outer_cone_angle) == (0.2, 0.6)


def test_a_skinned_strip_loads_its_skin_and_animation(tmp_path):
    scene = io.load(skinned_strip(tmp_path))
    strip = scene.find("strip")
    assert strip.mesh.primitives[0].mode == "triangle_strip"
    skin = strip.skin
    assert [j.name for j in skin.joints] == ["root", "tip"] and skin.skeleton is scene.find("root")
    assert skin.inverse_bind_matrices[1, 1, 3] == -1.0  # the engine's row-major use of glTF's column storage
    assert strip.mesh.primitives[0].attributes["JOINTS_0"].dtype == np.uint8
    (animation,) = scene.animations
    animation.apply(1.0)
    np.testing.assert_allclose(scene.find("tip").rotation, [0, 0, math.sqrt(0.5), math.sqrt(0.5)], atol=1e-6)
    animation.apply(0.5)
    np.testing.assert_allclose(scene.find("tip").rotation, [0, 0, math.sin(math.pi / 8), math.cos(math.pi / 8)],
                               atol=1e-6)


def test_morph_targets_sparse_accessors_and_weight_animation(tmp_path):
    scene = io.load(morph_and_sparse(tmp_path))
    node = scene.find("morph")
    mesh = node.mesh
    assert mesh.target_names == ["lift", "pinch"] and mesh.extras == {"other": 3}
    np.testing.assert_allclose(mesh.weights, [0.25, 0.5])
    first, second = mesh.primitives[0].targets
    np.testing.assert_array_equal(first["POSITION"], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(second["POSITION"], [[0, 0, 0], [0, 0, 0], [0.5, 0.5, 0]])  # sparse over zeros
    (animation,) = scene.animations
    animation.apply(0.0)
    np.testing.assert_allclose(node.weights, [1.0, 0.5])
    np.testing.assert_allclose(node.rotation, [0, 0, 0, 1], atol=1e-4)  # normalized int16, decoded to floats
    animation.apply(1.0)
    np.testing.assert_allclose(node.weights, [0.0, 1.0])
    np.testing.assert_allclose(node.rotation, [0, 0, 1, 0], atol=1e-4)


# -- round trips ----------------------------------------------------------------------

def describe(scene: Scene) -> dict:
    """Everything the engine holds about a scene, as comparable plain data
    (arrays as dtype plus bytes, so that comparison is exact)."""
    def array(a):
        a = np.asarray(a)
        return (str(a.dtype), a.shape, a.tobytes())

    def texture(ref):
        s = ref.sampler
        return (array(ref.texture.image), ref.texture.colorspace, ref.texture.name, ref.texcoord, ref.offset,
                ref.rotation, ref.scale, (s.filter, s.mipmaps, s.wrap_s, s.wrap_t))

    def material(m):
        if m is None:
            return None
        # glTF's PBR defaults, which a file holds whether or not they were given
        params = {**(GLTF_PBR_DEFAULTS if m.surface == "pbr" else {}), **m.params}
        return (m.surface, m.name, sorted((k, np.asarray(v).tolist()) for k, v in params.items()), m.alpha_mode,
                m.alpha_cutoff, m.double_sided, sorted((k, texture(r)) for k, r in m.textures.items()), m.extras,
                m.extensions)

    def primitive(p):
        surface = p.subdivision
        return (sorted((k, array(v)) for k, v in p.attributes.items()),
                None if p.indices is None else array(p.indices), p.mode, material(p.material),
                [sorted((k, array(v)) for k, v in t.items()) for t in p.targets], p.extras, p.baked_occlusion,
                None if surface is None else (array(surface.face_counts), array(surface.face_indices),
                                              array(surface.edge_creases), array(surface.edge_sharpness),
                                              array(surface.vertex_creases), array(surface.vertex_sharpness),
                                              surface.scheme, surface.boundary, surface.level, surface.adaptive))

    def node(n):
        return {"name": n.name, "matrix": array(n.matrix) if n.matrix is not None else None,
                "trs": (array(n.translation), array(n.rotation), array(n.scale)),
                "mesh": None if n.mesh is None else (n.mesh.name, [primitive(p) for p in n.mesh.primitives],
                                                     None if n.mesh.weights is None else array(n.mesh.weights),
                                                     n.mesh.target_names, n.mesh.extras),
                "camera": None if n.camera is None else sorted(vars(n.camera).items()),
                "light": None if n.light is None else sorted((k, str(v)) for k, v in vars(n.light).items()),
                "skin": None if n.skin is None else ([j.name for j in n.skin.joints],
                                                     array(n.skin.inverse_bind_matrices)),
                "weights": None if n.weights is None else array(n.weights), "visible": n.visible,
                "extras": n.extras, "extensions": n.extensions,
                "children": [c.name for c in n.children]}

    def channel(c):
        target = c.target.name if isinstance(c.target, Node) else type(c.target).__name__
        return (target, c.path, array(c.sampler.times.astype(np.float32)),
                array(c.sampler.values.astype(np.float32)), c.sampler.interpolation)

    return {"name": scene.name, "nodes": [node(n) for n in scene.nodes], "extras": scene.extras,
            "animations": [(a.name, [channel(c) for c in a.channels]) for a in scene.animations]}


def engine_scene() -> Scene:
    """A scene using the engine's extensions and animation pointers."""
    mesh = primitives.box()
    occlusion = np.linspace(0, 1, mesh.vertex_count, dtype=np.float32)
    faces = SubdivisionSurface(np.full(6, 4), np.arange(24), edge_creases=[[0, 1]], edge_sharpness=[2.5],
                               vertex_creases=[3], vertex_sharpness=[10.0], boundary="edge_and_corner",
                               level=3, adaptive=True)
    art = Texture(np.arange(48, dtype=np.uint8).reshape(4, 4, 3), name="art", colorspace="srgb")
    effect = Material("blinn_phong", {"diffuse": (0.5, 0.25, 0.125), "shininess": 40.0},
                      {"diffuse_map": TextureRef(art, texcoord=0)}, name="phong", extras={"artist": "me"})
    pbr = Material("pbr", {"roughness": 0.5, "base_color": (1.0, 1.0, 1.0, 0.5)}, alpha_mode="blend", name="glass")
    prim = Primitive({"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords,
                      "_OCCLUSION": occlusion, "COLOR_0": np.full((24, 4), 200, np.uint8)},
                     np.arange(24).reshape(-1, 4)[:, [0, 1, 2, 0, 2, 3]].reshape(-1), material=effect,
                     subdivision=faces, baked_occlusion={"rays": 256, "maxDistance": 0.75})
    glass = Primitive({"POSITION": mesh.positions}, mesh.indices, material=pbr)
    camera = Camera(fov_y=0.7, near=0.1, far=None, f_number=1.4, focus_distance=2.5, sensor_height=0.036)
    light = Light("directional", intensity=5.0, cast_shadows=True)
    root = Node("root", translation=(1, 2, 3), children=[
        Node("body", mesh=Mesh([prim, glass], name="body"), scale=(2, 2, 2)),
        Node("eye", camera=camera, rotation=(0, 0.6, 0, 0.8), extras={"k": [1, 2]}),
        Node("sun", light=light, visible=False)])
    scene = Scene([root], name="engine")
    times = np.array([0.0, 1.0, 2.0])
    scene.animations = [Animation([
        Channel(AnimationSampler(times, [[0.2], [0.9], [0.4]]), pbr, "params/roughness"),
        Channel(AnimationSampler(times, [[10.0], [80.0], [20.0]], "STEP"), effect, "params/shininess"),
        Channel(AnimationSampler(times, [[1.0], [4.0], [2.0]]), camera, "focus_distance"),
        Channel(AnimationSampler(times, [[1.0], [9.0], [3.0]]), light, "intensity"),
        Channel(AnimationSampler(times, [[0, 0, 0], [0, 1, 0], [0, 0, 0]]), root, "translation"),
    ], name="show")]
    return scene


def fixtures(folder: Path) -> dict[str, Scene]:
    scenes = {variant: io.load(textured_box(variant, folder / variant)) for variant in ("embedded", "binary")}
    scenes.update(strip=io.load(skinned_strip(folder)), morph=io.load(morph_and_sparse(folder)),
                  check=check_scene()[0], engine=engine_scene())
    return scenes


@pytest.fixture
def loaded_fixtures(tmp_path):
    for d in ("embedded", "binary"):
        (tmp_path / d).mkdir()
    return fixtures(tmp_path)


@pytest.mark.parametrize("suffix,embed", [(".glb", False), (".gltf", False), (".gltf", True)])
def test_read_write_read_is_exact(tmp_path, loaded_fixtures, suffix, embed):
    for name, scene in loaded_fixtures.items():
        first = io.load(io.save(scene, tmp_path / f"{name}-1{suffix}", embed=embed))
        second = io.load(io.save(first, tmp_path / f"{name}-2{suffix}", embed=embed))
        assert describe(first) == describe(second), name
        if name == "engine":
            assert describe(first) == describe(scene)  # nothing the engine holds was lost
    if suffix == ".gltf" and not embed:
        assert (tmp_path / "check-1.bin").exists()


def test_the_engine_extensions_keep_a_fallback_for_other_viewers(tmp_path):
    path = io.save(engine_scene(), tmp_path / "engine.gltf", embed=True)
    document = json.loads(path.read_text())
    assert set(document["extensionsUsed"]) >= {"DEMOENGINE_surface", "DEMOENGINE_subdivision",
                                               "DEMOENGINE_baked_occlusion", "DEMOENGINE_physical_camera",
                                               "KHR_animation_pointer", "KHR_node_visibility"}
    assert "extensionsRequired" not in document  # every engine extension is optional
    phong = next(m for m in document["materials"] if m["name"] == "phong")
    assert phong["pbrMetallicRoughness"]["baseColorFactor"] == [0.5, 0.25, 0.125, 1.0]
    assert "baseColorTexture" in phong["pbrMetallicRoughness"]
    body = document["meshes"][0]["primitives"][0]
    assert {"faceCounts", "faceIndices", "edgeCreases", "vertexCreases"} <= set(body["extensions"]["DEMOENGINE_subdivision"])
    assert "indices" in body  # the triangulated fallback other viewers draw
    pointers = [c["target"].get("extensions", {}).get("KHR_animation_pointer", {}).get("pointer")
                for c in document["animations"][0]["channels"]]
    assert "/materials/1/pbrMetallicRoughness/roughnessFactor" in pointers
    assert "/materials/0/extensions/DEMOENGINE_surface/parameters/shininess" in pointers
    assert any(p and p.endswith("DEMOENGINE_physical_camera/focusDistance") for p in pointers)
    assert "/extensions/KHR_lights_punctual/lights/0/intensity" in pointers


def test_animation_pointers_drive_the_same_properties_after_loading(tmp_path):
    scene = io.load(io.save(engine_scene(), tmp_path / "engine.glb"))
    (animation,) = scene.animations
    animation.apply(1.0)
    body = scene.find("body").mesh
    phong, glass = body.primitives[0].material, body.primitives[1].material
    assert glass.params["roughness"] == pytest.approx(0.9)
    assert phong.params["shininess"] == 80.0
    assert scene.find("eye").camera.focus_distance == pytest.approx(4.0)
    assert scene.find("sun").light.intensity == pytest.approx(9.0)
    np.testing.assert_allclose(scene.find("root").translation, [0, 1, 0])


def test_unknown_optional_extensions_warn_and_are_kept(tmp_path):
    path = textured_box("embedded", tmp_path)
    document = json.loads(path.read_text())
    document["extensionsUsed"].append("VENDOR_sparkle")
    document["nodes"][0]["extensions"] = {"VENDOR_sparkle": {"amount": 3}}
    document["materials"][0]["extensions"]["VENDOR_sparkle"] = {"colour": [1, 2, 3]}
    path.write_text(json.dumps(document))
    with pytest.warns(io.AssetWarning, match="VENDOR_sparkle"):
        scene = io.load(path)
    assert scene.find("box").extensions == {"VENDOR_sparkle": {"amount": 3}}
    saved = json.loads(io.save(scene, tmp_path / "again.gltf", embed=True).read_text())
    assert "VENDOR_sparkle" in saved["extensionsUsed"]
    assert saved["nodes"][0]["extensions"]["VENDOR_sparkle"] == {"amount": 3}
    assert saved["materials"][0]["extensions"]["VENDOR_sparkle"] == {"colour": [1, 2, 3]}


def test_a_loaded_scene_renders_like_the_original(tmp_path, device):
    from demoengine.demos.check import check_view
    from demoengine.render import Renderer
    renderer = Renderer(device)
    scene, camera = check_scene()
    original = renderer.render_image(check_view(scene, camera), (96, 72))
    loaded = io.load(io.save(scene, tmp_path / "check.glb"))
    again = renderer.render_image(check_view(loaded, loaded.find("camera")), (96, 72))
    renderer.release()
    np.testing.assert_array_equal(original, again)


def test_several_scenes_and_the_default(tmp_path):
    path = textured_box("embedded", tmp_path)
    document = json.loads(path.read_text())
    document["scenes"].append({"name": "second", "nodes": [1]})
    document["scene"] = 1
    path.write_text(json.dumps(document))
    asset = io.read_asset(path)
    assert [s.name for s in asset.scenes] == ["main", "second"] and asset.default_scene == 1
    assert io.load(path).name == "second" and io.load(path, scene=0).name == "main"
    again = io.read_asset(io.save(asset, tmp_path / "both.glb"))
    assert [s.name for s in again.scenes] == ["main", "second"] and again.default_scene == 1


def test_the_khronos_validator_accepts_what_the_writer_writes(tmp_path, loaded_fixtures):
    files = []
    from test_saved_demo import timed_scene
    for name, scene in {**loaded_fixtures, "kinds": kinds_scene(), "timeline": timed_scene()}.items():
        files.append(io.save(scene, tmp_path / f"{name}.glb"))
        files.append(io.save(scene, tmp_path / f"{name}.gltf"))
    assert_khronos_clean(files)


KINDS_SURFACE = register_surface(Surface(
    "every_kind", "surfaces/unlit.glsl", lit=False,
    params=(Param("f", "float", 0.5, range=(0.0, 10.0)), Param("i", "int", 2, range=(0, 100)),
            Param("b", "bool", False), Param("v2", "vec2", (0.0, 0.0)), Param("v3", "vec3", (0.0, 0.0, 0.0)),
            Param("v4", "vec4", (0.0, 0.0, 0.0, 0.0)), Param("c3", "color3", (1.0, 1.0, 1.0), range=(0.0, 1.0)),
            Param("c4", "color4", (1.0, 1.0, 1.0, 1.0), range=(0.0, 1.0), per_instance=True),
            Param("e", "enum", "one", choices=("one", "two", "three"))),
    textures=(TextureSlot("flat", "2d"), TextureSlot("cube", "cube", "linear"), TextureSlot("layers", "array"),
              TextureSlot("volume", "3d", "linear"))))
KINDS_VALUES = {"f": 2.25, "i": 7, "b": True, "v2": (1.5, -2.0), "v3": (0.125, 3.0, -4.5), "v4": (1.0, 2.0, 3.0, 4.0),
                "c3": (0.25, 0.5, 0.75), "c4": (0.1, 0.2, 0.3, 0.4), "e": "three"}


def kinds_scene() -> Scene:
    """A material of a surface declaring every parameter type and texture kind, none at its default."""
    rng = np.random.default_rng(5)
    shapes = {"flat": ((4, 8, 4), "srgb"), "cube": ((6, 4, 4, 3), "linear"), "layers": ((3, 4, 2, 4), "srgb"),
              "volume": ((2, 4, 4), "linear")}
    textures = {slot.name: Texture(rng.integers(0, 256, shapes[slot.name][0]).astype(np.uint8), kind=slot.kind,
                                   colorspace=shapes[slot.name][1], name=slot.name) for slot in KINDS_SURFACE.textures}
    box = primitives.box()
    material = Material("every_kind", KINDS_VALUES, textures, name="kinds")
    return Scene([Node("thing", mesh=Mesh([Primitive({"POSITION": box.positions, "TEXCOORD_0": box.texcoords},
                                                     box.indices, material=material)]))])


@pytest.mark.parametrize("suffix", [".gltf", ".glb"])
def test_every_declared_parameter_type_and_texture_kind_round_trips_exactly(tmp_path, suffix):
    scene = kinds_scene()
    original = scene.find("thing").mesh.primitives[0].material
    loaded = io.load(io.save(scene, tmp_path / f"kinds{suffix}")).find("thing").mesh.primitives[0].material
    assert loaded.surface == "every_kind"
    assert {k: (type(v), v) for k, v in loaded.params.items()} == \
        {k: (type(v), v) for k, v in KINDS_VALUES.items()}
    for slot in KINDS_SURFACE.textures:
        texture, before = loaded.textures[slot.name].texture, original.textures[slot.name].texture
        assert (texture.kind, texture.layers, texture.colorspace) == (slot.kind, before.layers, before.colorspace)
        np.testing.assert_array_equal(texture.image, before.image)


def test_a_parameter_of_the_wrong_json_type_is_refused_with_its_pointer(tmp_path):
    box = primitives.box()
    scene = Scene([Node("thing", mesh=Mesh([Primitive({"POSITION": box.positions}, box.indices,
                                                       material=Material("every_kind", {"i": 3}))]))])
    path = io.save(scene, tmp_path / "kinds.gltf", embed=True)
    document = json.loads(path.read_text())
    assert document["materials"][0]["extensions"]["DEMOENGINE_surface"]["parameters"]["i"] == 3  # an integer
    for wrong in (3.5, True, "3", [3]):
        document["materials"][0]["extensions"]["DEMOENGINE_surface"]["parameters"]["i"] = wrong
        path.write_text(json.dumps(document))
        with pytest.raises(AssetError, match="/materials/0/extensions/DEMOENGINE_surface/parameters/i"):
            io.load(path)


def test_matrices_of_small_integers_are_refused_when_written():
    from demoengine.errors import ConfigError
    from demoengine.io.accessors import BufferWriter
    with pytest.raises(ConfigError, match="8- and 16-bit"):
        BufferWriter().add(np.zeros((2, 4, 4), np.uint8), matrices=True)


def test_a_channel_whose_keys_its_target_cannot_take_is_refused_naming_it(tmp_path):
    path = io.save(engine_scene(), tmp_path / "engine.gltf", embed=True)
    document = json.loads(path.read_text())
    channels = document["animations"][0]["channels"]
    focus = next(i for i, c in enumerate(channels) if c["target"].get("extensions", {}).get(
        "KHR_animation_pointer", {}).get("pointer", "").endswith("focusDistance"))
    # the focus distance's keys (1, 4, 2 metres) driving a roughness, which stays in 0..1
    channels[focus]["target"]["extensions"]["KHR_animation_pointer"]["pointer"] = \
        "/materials/1/pbrMetallicRoughness/roughnessFactor"
    path.write_text(json.dumps(document))
    with pytest.raises(AssetError, match=f"/animations/0/channels/{focus}.*roughness = 4.0"):
        io.load(path)
