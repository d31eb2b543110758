"""glTF extensions as plug-ins (io/gltf_extensions/): the registry holds
every extension the engine understands, each property extension has its
read and write sides in one module, and an extension registered by a user
is accepted when a file requires it, read into the object it sits on, and
written back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demoengine import io
from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.io.gltf_extensions import (GltfExtension, kept_extensions, register_extension,
                                           registered_extensions, supported_extensions)
from demoengine.io.gltf_extensions import registry
from demoengine.scene import Material, Mesh, Scene

from scenes import mesh_node

#: The extensions the engine understood before they became plug-ins (none may be lost), and those added since.
UNDERSTOOD = {"KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_emissive_strength",
              "KHR_animation_pointer", "KHR_node_visibility", "DEMOENGINE_surface", "DEMOENGINE_physical_camera",
              "DEMOENGINE_subdivision", "DEMOENGINE_baked_occlusion", "DEMOENGINE_light_shadows",
              "DEMOENGINE_light_mask", "DEMOENGINE_material_shadows", "DEMOENGINE_texture", "DEMOENGINE_timeline",
              "DEMOENGINE_view", "KHR_materials_unlit", "EXT_texture_webp", "KHR_materials_ior",
              "KHR_materials_specular", "KHR_materials_clearcoat", "KHR_mesh_quantization",
              "KHR_draco_mesh_compression", "EXT_meshopt_compression", "EXT_mesh_gpu_instancing",
              "KHR_materials_variants", "KHR_materials_transmission", "KHR_materials_volume",
              "KHR_materials_dispersion", "KHR_materials_sheen", "KHR_materials_anisotropy",
              "KHR_materials_iridescence", "DEMOENGINE_point_size", "DEMOENGINE_skinning", "DEMOENGINE_node_shadows",
              "DEMOENGINE_node_static"}


def test_the_registry_holds_every_extension_the_engine_understands():
    assert supported_extensions() == UNDERSTOOD
    assert kept_extensions() == {"DEMOENGINE_view"}
    plug_ins = [e for e in registered_extensions() if e.read is not None]
    assert len(plug_ins) == 17 and all(e.write is not None and e.doc for e in plug_ins)
    assert all(e.handled_by for e in registered_extensions() if e.read is None)


def test_a_malformed_extension_is_refused():
    with pytest.raises(ConfigError, match="'wheel' is not one of"):
        GltfExtension("X_wheel", "wheel", handled_by="nowhere")
    with pytest.raises(ConfigError, match="both a read and a write side"):
        GltfExtension("X_half", "node", read=lambda *a: None)
    with pytest.raises(ConfigError, match="names no module"):
        GltfExtension("X_none", "node")
    with pytest.raises(ConfigError, match="already registered"):
        register_extension(GltfExtension("KHR_texture_transform", "textureInfo", handled_by="elsewhere"))


def test_a_registered_extension_is_required_read_and_written(tmp_path, monkeypatch):
    """EXAMPLE_material_grade: a grade a material carries in its extras, as a file's required extension."""
    monkeypatch.setattr(registry, "_EXTENSIONS", dict(registry._EXTENSIONS))

    def read(reader, value, pointer, fields):
        fields["extras"] = {**fields["extras"], "grade": reader.doc.number(value, "grade", pointer)}

    def write(writer, material):
        return {"grade": material.extras["grade"]} if "grade" in material.extras else None

    path = tmp_path / "graded.gltf"
    scene = Scene([mesh_node("box", primitives.box(), Material("pbr", name="graded", extras={"grade": 0.25}))])
    io.save(scene, path, embed=True)
    document = json.loads(path.read_text())
    document["materials"][0]["extensions"] = {"EXAMPLE_material_grade": {"grade": 0.75}}
    del document["materials"][0]["extras"]
    document["extensionsUsed"] = document.get("extensionsUsed", []) + ["EXAMPLE_material_grade"]
    document["extensionsRequired"] = ["EXAMPLE_material_grade"]
    path.write_text(json.dumps(document))
    with pytest.raises(Exception, match="requires extension 'EXAMPLE_material_grade'"):
        io.load(path)

    register_extension(GltfExtension("EXAMPLE_material_grade", "material", read, write, doc="a grade"))
    loaded = io.load(path)
    material = loaded.nodes[0].mesh.primitives[0].material
    assert material.extras["grade"] == 0.75 and "EXAMPLE_material_grade" not in material.extensions
    io.save(loaded, tmp_path / "again.gltf", embed=True)
    written = json.loads((tmp_path / "again.gltf").read_text())
    assert written["materials"][0]["extensions"]["EXAMPLE_material_grade"] == {"grade": 0.75}
    assert "EXAMPLE_material_grade" in written["extensionsUsed"]


def test_each_property_extension_round_trips_what_it_holds(tmp_path):
    """Every field a plug-in reads comes back as written (a value other than its default each)."""
    from demoengine.scene import Light, Node, ShadowSettings
    shadow = ShadowSettings(map_size=512, samples=3, radius=0.25, normal_bias=2.5)
    from demoengine.scene import Mesh, Primitive
    mesh = primitives.box()
    occluded = Primitive({"POSITION": mesh.positions, "NORMAL": mesh.normals,
                          "_OCCLUSION": np.linspace(0.0, 1.0, mesh.vertex_count, dtype=np.float32)}, mesh.indices,
                         material=Material("pbr", cast_shadows=False), baked_occlusion={"method": "rays", "rays": 16})
    box = Node("box", mesh=Mesh([occluded]), cast_shadows=False, static=True, visible=False)
    sun = Node("sun", light=Light("directional", cast_shadows=True, shadow=shadow))
    io.save(Scene([box, sun]), tmp_path / "round.glb")
    loaded = io.load(tmp_path / "round.glb")
    nodes = {n.name: n for n in loaded.nodes}
    assert nodes["sun"].light.cast_shadows and nodes["sun"].light.shadow == shadow
    assert not nodes["box"].cast_shadows and nodes["sun"].cast_shadows
    assert nodes["box"].static and not nodes["sun"].static
    assert not nodes["box"].visible and nodes["sun"].visible
    primitive = nodes["box"].mesh.primitives[0]
    assert primitive.material.cast_shadows is False
    assert primitive.baked_occlusion == {"method": "rays", "rays": 16}


def test_baked_occlusion_without_its_attribute_is_refused(tmp_path):
    from demoengine.errors import AssetError
    path = tmp_path / "box.gltf"
    io.save(Scene([mesh_node("box", primitives.box(), Material("pbr"))]), path, embed=True)
    document = json.loads(path.read_text())
    document["meshes"][0]["primitives"][0]["extensions"] = {"DEMOENGINE_baked_occlusion": {"method": "rays"}}
    document["extensionsUsed"] = ["DEMOENGINE_baked_occlusion"]
    path.write_text(json.dumps(document))
    with pytest.raises(AssetError, match="baked occlusion needs the primitive's _OCCLUSION attribute") as refused:
        io.load(path)
    assert "/meshes/0/primitives/0/extensions/DEMOENGINE_baked_occlusion" in str(refused.value)


def test_an_unlit_material_is_drawn_in_its_colour_and_written_as_unlit(tmp_path, device):
    """KHR_materials_unlit: a material marked unlit draws its base colour whatever the light, and is
    written back with the extension (and its colour as glTF's base colour)."""
    from demoengine.render import AmbientOptions, View
    from demoengine.scene import Camera, Light, Node
    from scenes import float_frame, placed
    path = tmp_path / "flat.gltf"
    scene = Scene([mesh_node("quad", primitives.plane((2.0, 2.0)),
                             Material("pbr", {"base_color": (0.2, 0.4, 0.8, 1.0), "metallic": 0.0}))])
    io.save(scene, path, embed=True)
    document = json.loads(path.read_text())
    document["materials"][0]["extensions"] = {"KHR_materials_unlit": {}}
    document["extensionsUsed"] = ["KHR_materials_unlit"]
    document["extensionsRequired"] = ["KHR_materials_unlit"]
    path.write_text(json.dumps(document))
    loaded = io.load(path)
    material = loaded.nodes[0].mesh.primitives[0].material
    assert material.surface == "unlit" and material.params["color"] == (0.2, 0.4, 0.8, 1.0)
    camera = placed("camera", (0.0, 3.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), camera=Camera(fov_y=0.5))
    sun = placed("sun", (1.0, 5.0, 2.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=9.0))
    loaded.add(camera)
    loaded.add(sun)
    image = float_frame(device, View(loaded, camera, msaa=0, ambient=AmbientOptions((0.3,) * 3, (0.1,) * 3)),
                        (16, 16))
    np.testing.assert_allclose(image[4:12, 4:12].reshape(-1, 3), np.broadcast_to((0.2, 0.4, 0.8), (64, 3)),
                               atol=1e-3)
    io.save(loaded, tmp_path / "again.gltf", embed=True)
    written = json.loads((tmp_path / "again.gltf").read_text())
    entry = written["materials"][0]
    assert entry["extensions"]["KHR_materials_unlit"] == {} and "KHR_materials_unlit" in written["extensionsUsed"]
    assert entry["pbrMetallicRoughness"]["baseColorFactor"] == [0.2, 0.4, 0.8, 1.0]


def test_a_webp_texture_is_read_drawn_and_written_back_with_its_fallback(tmp_path, device, monkeypatch):
    """EXT_texture_webp: the texture's WebP image (lossless, Pillow's) is what is read, not its PNG
    fallback (which is black here, to tell them apart); written back, the WebP bytes stay in the
    extension and a PNG of the same pixels is the core source; the Khronos validator accepts both files.
    Where Pillow cannot decode WebP, two such textures take their fallbacks, said once."""
    import base64
    import io as bytes_io

    from PIL import Image

    from demoengine.scene import Texture, TextureRef
    from khronos import khronos_reports
    pixels = np.zeros((4, 4, 3), np.uint8)
    pixels[..., 0], pixels[:2, :, 1] = 200, 90
    webp, png = bytes_io.BytesIO(), bytes_io.BytesIO()
    Image.fromarray(pixels).save(webp, "WEBP", lossless=True)
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(png, "PNG")
    textured = Material("pbr", textures={"base_color_map": TextureRef(Texture(encoded=png.getvalue(),
                                                                              mime_type="image/png"))})
    path = tmp_path / "webp.gltf"
    io.save(Scene([mesh_node("quad", primitives.plane((1.0, 1.0)), textured)]), path, embed=True)
    document = json.loads(path.read_text())
    document["images"].append({"uri": "data:image/webp;base64," + base64.b64encode(webp.getvalue()).decode(),
                               "mimeType": "image/webp"})
    document["textures"][0]["extensions"] = {"EXT_texture_webp": {"source": len(document["images"]) - 1}}
    document["extensionsUsed"] = ["EXT_texture_webp"]
    path.write_text(json.dumps(document))
    texture = io.load(path).nodes[0].mesh.primitives[0].material.textures["base_color_map"].texture
    assert texture.mime_type == "image/webp"
    np.testing.assert_array_equal(texture.image[..., :3], pixels)
    io.save(io.load(path), tmp_path / "again.glb")
    written = io.read_asset(tmp_path / "again.glb")
    again = written.meshes[0].primitives[0].material.textures["base_color_map"].texture
    assert again.mime_type == "image/webp" and "EXT_texture_webp" in written.extensions_used
    np.testing.assert_array_equal(again.image[..., :3], pixels)
    reports = khronos_reports([path, tmp_path / "again.glb"])
    assert all(report["errors"] == 0 for report in reports), reports

    from demoengine.io import AssetWarning
    from demoengine.io.gltf_extensions import ext_texture_webp
    monkeypatch.setattr(ext_texture_webp, "webp_decodes", lambda: False)
    document["textures"].append(dict(document["textures"][0]))  # a second WebP texture
    document["materials"].append({"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}})
    path.write_text(json.dumps(document))
    with pytest.warns(AssetWarning) as caught:
        asset = io.read_asset(path)
    assert len([w for w in caught if "cannot decode WebP" in str(w.message)]) == 1
    fallbacks = [m.textures["base_color_map"].texture for m in asset.materials]
    assert all(t.mime_type == "image/png" and not t.image[..., :3].any() for t in fallbacks)


def test_info_says_which_extensions_a_file_uses_and_which_are_drawn(tmp_path, capsys):
    from demoengine.cli import main
    path = tmp_path / "mixed.gltf"
    io.save(Scene([mesh_node("box", primitives.box(), Material("pbr"))]), path, embed=True)
    document = json.loads(path.read_text())
    document["materials"][0]["extensions"] = {"KHR_materials_unlit": {}, "EXAMPLE_glitter": {"amount": 2}}
    document["extensionsUsed"] = ["KHR_materials_unlit", "EXAMPLE_glitter"]
    path.write_text(json.dumps(document))
    assert main(["info", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["extensions_drawn"] == ["KHR_materials_unlit"]
    assert summary["extensions_not_drawn"] == ["EXAMPLE_glitter"]
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "extensions_not_drawn" in text and "EXAMPLE_glitter" in text


def test_ior_and_specular_round_trip_as_their_extensions(tmp_path):
    """The pbr surface's ior, specular and specular colour (and its two specular maps) and clear coat are
    written as KHR_materials_ior, KHR_materials_specular and KHR_materials_clearcoat, marked used, read back as they were, and the
    Khronos validator accepts the file; at their defaults neither extension is written."""
    from demoengine.scene import Texture, TextureRef
    from khronos import khronos_reports
    maps = {name: TextureRef(Texture(np.full((2, 2, 4), value, np.uint8), colorspace=space))
            for name, value, space in (("specular_map", 128, "linear"), ("specular_color_map", 200, "srgb"))}
    material = Material("pbr", {"ior": 1.33, "specular": 0.7, "specular_color": (1.0, 0.8, 0.6), "metallic": 0.0,
                                "clearcoat": 0.6, "clearcoat_roughness": 0.2}, maps)
    plain = Material("pbr", {"ior": 1.5, "specular": 1.0})
    path = tmp_path / "specular.gltf"
    io.save(Scene([mesh_node("a", primitives.box(), material), mesh_node("b", primitives.box(), plain)]), path,
            embed=True)
    document = json.loads(path.read_text())
    first, second = document["materials"]
    assert first["extensions"]["KHR_materials_ior"] == {"ior": pytest.approx(1.33)}
    specular = first["extensions"]["KHR_materials_specular"]
    assert specular["specularFactor"] == pytest.approx(0.7) and "specularTexture" in specular
    assert "specularColorTexture" in specular and "extensions" not in second
    assert first["extensions"]["KHR_materials_clearcoat"] == {"clearcoatFactor": pytest.approx(0.6),
                                                              "clearcoatRoughnessFactor": pytest.approx(0.2)}
    assert {"KHR_materials_ior", "KHR_materials_specular", "KHR_materials_clearcoat"} <= set(document["extensionsUsed"])
    loaded = io.load(path).nodes[0].mesh.primitives[0].material
    assert loaded.params["ior"] == pytest.approx(1.33) and loaded.params["specular_color"] == pytest.approx((1, .8, .6))
    assert set(loaded.textures) == {"specular_map", "specular_color_map"}
    assert loaded.textures["specular_color_map"].texture.colorspace == "srgb"
    report, = khronos_reports([path])
    assert report["errors"] == 0, report


def test_gpu_instances_draw_as_nodes_placed_alike_in_one_batch(device, renderer):
    """EXT_mesh_gpu_instancing on a moved node: three instances of a box (float translations and scales,
    quaternions as normalized int16, KHR_mesh_quantization's form) draw the image of three nodes placed by
    the same T * R * S under the node, in one instanced draw."""
    import math
    from demoengine.geometry import transforms
    from demoengine.gpu import RenderTarget
    from demoengine.render import View
    from demoengine.scene import Camera, Node
    from handmade_gltf import Builder, glb
    from scenes import placed, primitive

    box = primitives.box((0.4, 0.4, 0.4))
    moves = np.array([[-0.8, 0.0, 0.0], [0.0, 0.3, 0.0], [0.8, -0.2, 0.1]], np.float32)
    scales = np.array([[1.0, 1.0, 1.0], [0.5, 1.5, 0.5], [1.2, 0.8, 1.0]], np.float32)
    turns = np.stack([transforms.quaternion_from_axis_angle(axis, angle) for axis, angle in
                      (((0, 1, 0), 0.0), ((0, 0, 1), 0.6), ((1, 1, 0), 1.1))])
    quantized = np.round(turns * 32767).astype(np.int16)
    b = Builder()
    mesh = {"primitives": [{"attributes": {"POSITION": b.accessor(box.positions, "VEC3", 5126,
                                                                  min=[-0.2] * 3, max=[0.2] * 3),
                                           "NORMAL": b.accessor(box.normals, "VEC3", 5126)},
                            "indices": b.accessor(box.indices.astype(np.uint32).reshape(-1), "SCALAR", 5125)}]}
    instancing = {"attributes": {"TRANSLATION": b.accessor(moves, "VEC3", 5126),
                                 "ROTATION": b.accessor(quantized, "VEC4", 5122, normalized=True),
                                 "SCALE": b.accessor(scales, "VEC3", 5126)}}
    used = ["EXT_mesh_gpu_instancing", "KHR_mesh_quantization"]
    document = b.document({"extensionsUsed": used, "extensionsRequired": used, "scene": 0,
                           "scenes": [{"nodes": [0]}], "meshes": [mesh],
                           "nodes": [{"mesh": 0, "translation": [0.0, 0.0, -3.0], "rotation": [0, 0.2588, 0, 0.9659],
                                      "extensions": {"EXT_mesh_gpu_instancing": instancing}}]})
    read = io.load(glb(document, bytes(b.data)))
    parent = Node("parent", translation=(0.0, 0.0, -3.0), rotation=(0, 0.2588, 0, 0.9659))
    material = read.nodes[1].mesh.primitives[0].material
    for t, q, s in zip(moves, quantized / 32767.0, scales):
        parent.add(Node("copy", translation=t, rotation=q / np.linalg.norm(q), scale=s,
                        mesh=Mesh([primitive(box, material)])))
    images, draws = [], []
    for scene in (read, Scene([parent])):
        camera = placed("camera", (0.0, 0.8, -1.0), (0.0, 0.0, -3.0), camera=Camera(fov_y=math.radians(60)))
        scene.add(camera)
        target = RenderTarget(device, (64, 64), color=("rgba16f",))
        stats = renderer.render(View(scene, camera, msaa=0), target)
        images.append(target.read()[..., :3].astype(np.float64))
        draws.append((stats.draws, stats.instances))
        target.release()
    assert len(read.nodes[0].children) == 3 and read.nodes[0].mesh is None
    assert draws[0] == (1, 3) and (images[0].max(axis=2) > 0.01).mean() > 0.05
    np.testing.assert_allclose(images[0], images[1], atol=2e-3)


def variants_file() -> bytes:
    """A quad in a grey material, with three variants: "red" and "blue" map it to materials of their colour,
    "unmapped" to nothing (the quad keeps its own)."""
    from handmade_gltf import Builder, glb
    quad = primitives.plane((1.0, 1.0))
    b = Builder()
    primitive = {"attributes": {"POSITION": b.accessor(quad.positions, "VEC3", 5126, min=[-0.5, 0, -0.5],
                                                       max=[0.5, 0, 0.5]),
                                "NORMAL": b.accessor(quad.normals, "VEC3", 5126)},
                 "indices": b.accessor(quad.indices.astype(np.uint32).reshape(-1), "SCALAR", 5125), "material": 0,
                 "extensions": {"KHR_materials_variants": {"mappings": [{"material": 1, "variants": [0]},
                                                                        {"material": 2, "variants": [1]}]}}}
    unlit = {"KHR_materials_unlit": {}}
    materials = [{"name": n, "pbrMetallicRoughness": {"baseColorFactor": c}, "extensions": unlit}
                 for n, c in (("grey", [0.5, 0.5, 0.5, 1]), ("red", [1, 0, 0, 1]), ("blue", [0, 0, 1, 1]))]
    document = b.document({"extensionsUsed": ["KHR_materials_variants", "KHR_materials_unlit"], "scene": 0,
                           "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}], "meshes": [{"primitives": [primitive]}],
                           "materials": materials, "extensions": {"KHR_materials_variants": {
                               "variants": [{"name": "red"}, {"name": "blue"}, {"name": "unmapped"}]}}})
    return glb(document, bytes(b.data))


def test_material_variants_select_by_name_and_round_trip(device, renderer, tmp_path):
    """Each variant draws its material's colour at the quad's centre (seen from above, unlit), an unmapped
    variant and None the quad's own; an unknown name is a ConfigError listing the variants; written and read
    back, the variants and mappings are the same and the Khronos validator passes the file."""
    import math
    from demoengine.gpu import RenderTarget
    from demoengine.render import View
    from demoengine.scene import Camera
    from khronos import assert_khronos_clean
    from scenes import placed

    scene = io.load(variants_file())
    assert scene.variants == ["red", "blue", "unmapped"]
    camera = placed("camera", (0.0, 2.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                    camera=Camera(fov_y=math.radians(40)))
    scene.add(camera)

    def centre(variant):
        scene.select_variant(variant)
        target = RenderTarget(device, (16, 16), color=("rgba16f",))
        renderer.render(View(scene, camera, msaa=0), target)
        pixel = target.read()[8, 8, :3].astype(np.float64)
        target.release()
        return pixel

    np.testing.assert_allclose(centre("red"), [1, 0, 0], atol=1e-3)
    np.testing.assert_allclose(centre("blue"), [0, 0, 1], atol=1e-3)
    np.testing.assert_allclose(centre("unmapped"), [0.5] * 3, atol=1e-3)
    np.testing.assert_allclose(centre(None), [0.5] * 3, atol=1e-3)
    with pytest.raises(ConfigError, match="'red', 'blue', 'unmapped'"):
        scene.select_variant("green")
    scene.select_variant("blue")  # what is selected does not change what is written
    path = io.save(scene, tmp_path / "variants.glb")
    again = io.load(path)
    primitive = again.nodes[0].mesh.primitives[0]
    assert again.variants == ["red", "blue", "unmapped"] and primitive.material.params["color"][:3] == (0.5,) * 3
    assert {n: m.params["color"][:3] for n, m in primitive.variants.items()} == {"red": (1, 0, 0), "blue": (0, 0, 1)}
    assert_khronos_clean([path])


def test_a_dual_quaternion_skin_round_trips_and_a_bad_method_is_refused(tmp_path):
    """DEMOENGINE_skinning: a skin's method comes back from a .gltf the Khronos validator passes; a linear
    skin writes no extension; an unknown method is an AssetError at its pointer."""
    from demoengine.errors import AssetError
    from demoengine.scene import Node, Primitive, Skin
    from khronos import assert_khronos_clean
    box = primitives.box()
    influences = {"JOINTS_0": np.zeros((box.vertex_count, 4), np.uint16),
                  "WEIGHTS_0": np.tile(np.float32([1, 0, 0, 0]), (box.vertex_count, 1))}
    joint = Node("joint")
    body = Node("body", mesh=Mesh([Primitive({"POSITION": box.positions, **influences}, box.indices)]),
                skin=Skin([joint], method="dual_quaternion"))
    path = tmp_path / "skinned.gltf"
    io.save(Scene([joint, body]), path, embed=True)
    assert_khronos_clean([path])
    assert [n.skin.method for n in io.load(path).nodes if n.skin] == ["dual_quaternion"]
    document = json.loads(path.read_text())
    assert document["skins"][0]["extensions"] == {"DEMOENGINE_skinning": {"method": "dual_quaternion"}}
    document["skins"][0]["extensions"]["DEMOENGINE_skinning"]["method"] = "spline"
    path.write_text(json.dumps(document))
    with pytest.raises(AssetError, match="/skins/0/extensions/DEMOENGINE_skinning/method.*'spline' is not one of"):
        io.load(path)
    body.skin.method = "linear"
    io.save(Scene([joint, body]), path, embed=True)
    assert "extensions" not in json.loads(path.read_text())["skins"][0]
