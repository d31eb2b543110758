"""The validation pass: every object of a file is checked whether a scene
uses it or not, every problem is listed by ``validate``, float data must be
finite, one byte budget bounds the whole file, and files without scenes
are libraries of meshes. Each file is built here."""

from __future__ import annotations

import json
import struct
import tracemalloc
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from demoengine import io
from demoengine.cli import main
from demoengine.errors import AssetError
from demoengine.io.container import split_glb
from demoengine.io.gltf_read import PASS
from demoengine.io.validation import validate

from gltf_fixtures import Builder, glb, morph_and_sparse, png_bytes, skinned_strip, textured_box

FIXTURES = {"box": lambda folder: textured_box("binary", folder), "strip": skinned_strip, "morph": morph_and_sparse}


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    """Each fixture's (JSON document, BIN chunk)."""
    folder = tmp_path_factory.mktemp("valid")
    out = {}
    for name, make in FIXTURES.items():
        document, binary = split_glb(make(folder).read_bytes(), name)
        out[name] = (document, bytes(binary))
    return out


def changed(documents, name: str, change) -> bytes:
    """The fixture ``name`` as GLB bytes after ``change(document)``."""
    document, binary = documents[name]
    document = json.loads(json.dumps(document))
    change(document)
    return glb(document, binary)


def refused(data: bytes, pointer: str, *words: str, **options) -> AssetError:
    """The AssetError reading ``data`` gives; it names ``pointer`` and says ``words``."""
    with pytest.raises(AssetError) as info:
        io.read_asset(data, io.LoadOptions(**options))
    assert info.value.pointer == pointer, str(info.value)
    for word in words:
        assert word in str(info.value), str(info.value)
    return info.value


def test_the_pass_checks_every_top_level_array_of_gltf():
    # The top-level arrays of glTF 2.0's root schema (glTF.schema.json).
    spec = {"accessors", "animations", "buffers", "bufferViews", "cameras", "images", "materials", "meshes",
            "nodes", "samplers", "scenes", "skins", "textures"}
    assert spec <= {name for name, _ in PASS}


UNUSED_AND_BROKEN = [
    ("accessors", {"bufferView": 0, "componentType": 5126, "count": 100000, "type": "VEC3"}, "/accessors/3",
     "past its buffer view"),
    ("images", {"uri": "data:image/png;base64,AAAA"}, "/images/1", "not a readable PNG"),
    ("textures", {"source": 9}, "/textures/1/source", "out of range"),
    ("samplers", {"wrapS": 5}, "/samplers/1/wrapS", "wrap mode"),
    ("materials", {"alphaMode": "GLOW"}, "/materials/1/alphaMode", "GLOW"),
    ("meshes", {"primitives": []}, "/meshes/1/primitives", "at least one"),
    ("cameras", {"type": "fisheye"}, "/cameras/1/type", "fisheye"),
    ("skins", {"joints": [99]}, "/skins/0/joints/0", "out of range"),
    ("animations", {"samplers": [{"input": 2, "output": 0}], "channels": []}, "/animations/0/samplers/0/input",
     "SCALAR of floats"),
    ("nodes", {"translation": [0, 0]}, "/nodes/3/translation", "3 numbers"),
    ("buffers", {"byteLength": 4, "uri": "missing.bin"}, "/buffers/1/uri", "external URI"),
    ("bufferViews", {"buffer": 0, "byteLength": 4, "byteOffset": 10 ** 6}, "/bufferViews/3", "run past"),
]


@pytest.mark.parametrize("array,item,pointer,words", UNUSED_AND_BROKEN, ids=[c[0] for c in UNUSED_AND_BROKEN])
def test_broken_objects_no_scene_uses_are_refused(documents, array, item, pointer, words):
    data = changed(documents, "box", lambda d: d.setdefault(array, []).append(item))
    refused(data, pointer, words)


def set_at(path: str, value):
    def change(document):
        *parents, leaf = path.strip("/").split("/")
        node = document
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        node[int(leaf) if isinstance(node, list) else leaf] = value
    return change


def add_bin_accessor(document, array: np.ndarray, kind: str, component: int, binary_holder: list) -> int:
    """Append ``array`` to the BIN chunk (held in ``binary_holder[0]``) as a new view and accessor."""
    data = binary_holder[0]
    offset = len(data) + (-len(data) % 4)
    payload = array.tobytes()
    binary_holder[0] = data + b"\0" * (offset - len(data)) + payload
    document["buffers"][0]["byteLength"] = len(binary_holder[0]) + (-len(binary_holder[0]) % 4)
    document["bufferViews"].append({"buffer": 0, "byteOffset": offset, "byteLength": len(payload)})
    document["accessors"].append({"bufferView": len(document["bufferViews"]) - 1, "componentType": component,
                                  "count": len(array), "type": kind})
    return len(document["accessors"]) - 1


def with_data(documents, name: str, change) -> bytes:
    """Like ``changed``, for a change that also appends to the BIN chunk: ``change(document, holder)``."""
    document, binary = documents[name]
    document = json.loads(json.dumps(document))
    holder = [binary]
    change(document, holder)
    return glb(document, holder[0])


def test_float_accessors_must_be_finite(documents):
    def nan_position(document, holder):
        positions = np.zeros((8, 3), np.float32)
        positions[5, 1] = np.nan
        positions[6, 0] = np.inf
        document["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = add_bin_accessor(
            document, positions, "VEC3", 5126, holder)
    refused(with_data(documents, "box", nan_position), "/accessors/3", "element 5 (and 1 more) is NaN or infinite")


@pytest.mark.parametrize("path,value,pointer,words", [
    ("/nodes/0/translation", [1e300, 0, 0], "/nodes/0/translation/0", "float32's range"),
    ("/nodes/0/translation", [10 ** 400, 0, 0], "/nodes/0/translation/0", "float32's range"),
    ("/nodes/0/rotation", [1e200, 1e200, 0, 1], "/nodes/0/rotation/0", "float32's range"),
    ("/cameras/0/perspective/znear", 1e39, "/cameras/0/perspective/znear", "float32's range"),
    ("/materials/0/pbrMetallicRoughness/baseColorFactor", [1, 1, 1e39, 1],
     "/materials/0/pbrMetallicRoughness/baseColorFactor/2", "float32's range"),
    ("/extensions/KHR_lights_punctual/lights/0/intensity", -1e39,
     "/extensions/KHR_lights_punctual/lights/0/intensity", "float32's range"),
])
def test_json_numbers_must_be_finite_in_float32(documents, path, value, pointer, words):
    refused(changed(documents, "box", set_at(path, value)), pointer, words)


def test_nan_and_infinity_literals_are_not_json(documents):
    document, binary = documents["box"]
    text = json.dumps(document).replace('"roughnessFactor": 0.7', '"roughnessFactor": NaN')
    data = glb(json.loads(text.replace("NaN", "0.5")), binary).replace(b'"roughnessFactor": 0.5', b'"roughnessFactor": NaN')
    with pytest.raises(AssetError, match="holds NaN, which is not a JSON number"):
        io.read_asset(data)


def test_a_world_transform_that_overflows_names_its_node(documents):
    def deep_scale(document):
        document["nodes"][0]["scale"] = [1e15, 1e15, 1e15]  # each within bounds, their product past them
        document["nodes"].append({"name": "child", "scale": [1e15, 1e15, 1e15]})
        document["nodes"][0]["children"] = [3]
    refused(changed(documents, "box", deep_scale), "/nodes/3", "overflows float32")


LOADS_BUT_SHOULD_NOT = [
    ("morph", set_at("/meshes/0/weights", [0.5]), "/meshes/0/weights", "1 weights for 2 morph targets"),
    ("morph", set_at("/nodes/0/weights", [0.5, 0.5, 0.5]), "/nodes/0/weights", "3 weights for 2 morph targets"),
    ("morph", lambda d: d["meshes"][0]["primitives"].append({"attributes": {"POSITION": 0}}),
     "/meshes/0/primitives", "different numbers of morph targets (2, 0)"),
    ("strip", lambda d: d["meshes"][0]["primitives"][0]["attributes"].pop("WEIGHTS_0"),
     "/meshes/0/primitives/0/attributes/JOINTS_0", "needs WEIGHTS_0"),
    ("strip", set_at("/skins/0/inverseBindMatrices", 0), "/skins/0/inverseBindMatrices",
     "must be at least 2 float MAT4s (one per joint), not 6 of VEC3"),
    ("strip", set_at("/skins/0/joints", [1, 1]), "/skins/0/joints", "listed twice"),
    ("strip", lambda d: d["nodes"][0].pop("mesh"), "/nodes/0/skin", "needs a mesh"),
    ("morph", set_at("/animations/0/samplers/1/output", 2), "/animations/0/samplers/1/output",
     "3 outputs do not divide among 2 STEP keys"),
    ("strip", set_at("/animations/0/samplers/0/output", 0), "/animations/0/samplers/0/output",
     "LINEAR with 3 keys needs 3 outputs, not 6"),
    ("morph", lambda d: d["animations"][0]["channels"].append({"sampler": 1, "target": {"node": 0, "path": "scale"}}),
     "/animations/0/samplers/1/output", "scale needs 3 components per key, the output has 4"),
    ("strip", lambda d: d["animations"][0]["channels"].append({"sampler": 0, "target": {"node": 2,
                                                                                        "path": "weights"}}),
     "/animations/0/channels/1/target", "mesh has no morph targets"),
    ("box", set_at("/bufferViews/0/byteStride", 252), "/bufferViews/0/byteStride", "longer than the view's 128"),
    ("box", set_at("/bufferViews/0/target", 34960), "/bufferViews/0/target", "34960 is not ARRAY_BUFFER"),
    ("box", set_at("/bufferViews/1/target", 34962), "/meshes/0/primitives/0/indices",
     "used for indices, but buffer view 1 has target 34962"),
    ("box", lambda d: d["bufferViews"][1].update(byteStride=4) or d["accessors"][2].update(count=9),
     "/meshes/0/primitives/0/indices",
     "used for indices, but buffer view 1 has a byte stride"),
    ("box", lambda d: d["bufferViews"][1].update(byteStride=4, target=34963), "/bufferViews/1/byteStride",
     "a view of indices (target 34963) has no byte stride"),
    ("box", lambda d: d["bufferViews"][0].update(target=34963) or d["bufferViews"][0].pop("byteStride"),
     "/meshes/0/primitives/0/attributes/POSITION", "used for vertex attributes, but buffer view 0 has target 34963"),
    ("morph", lambda d: d["accessors"][0].update(byteOffset=4), "/accessors/0/byteOffset",
     "without a buffer view has no offset"),
    # Each of these loaded and failed at render with a ConfigError naming no file:
    ("strip", set_at("/skins/0/joints", [1]), "/meshes/0/primitives/0/attributes/JOINTS_0",
     "joint index 1, but skin 0 has 1 joints (0..0)"),
    ("strip", lambda d: d.setdefault("materials", []).append({"extensions": {"DEMOENGINE_surface": {
        "surface": "no_such_surface"}}}) or d["meshes"][0]["primitives"][0].update(material=0),
     "/materials/0/extensions/DEMOENGINE_surface/surface", "surface 'no_such_surface' is not registered"),
    ("strip", set_at("/nodes/1/translation", [3e30, 0, 0]), "/nodes/1", "or past 1e+18"),
]


@pytest.mark.filterwarnings("ignore:.*matrices for 1 joints")  # the joints case has more matrices than joints
@pytest.mark.parametrize("name,change,pointer,words", LOADS_BUT_SHOULD_NOT,
                         ids=[f"{c[0]}-{c[2]}-{c[3][:24]}" for c in LOADS_BUT_SHOULD_NOT])
def test_files_that_used_to_load_are_refused(documents, name, change, pointer, words):
    refused(changed(documents, name, change), pointer, words)


def test_a_cubic_spline_needs_two_keyframes(documents):
    def one_key(document, holder):
        sampler = document["animations"][0]["samplers"][0]
        sampler["input"] = add_bin_accessor(document, np.array([0], np.float32), "SCALAR", 5126, holder)
        sampler["output"] = add_bin_accessor(document, np.zeros((3, 4), np.float32), "VEC4", 5126, holder)
        sampler["interpolation"] = "CUBICSPLINE"
    refused(with_data(documents, "strip", one_key), "/animations/0/samplers/0/input", "at least 2 keyframes")


def test_an_image_data_uri_with_another_mime_type_is_refused(tmp_path):
    document = json.loads(textured_box("embedded", tmp_path).read_text())
    payload = document["images"][0]["uri"].split(",", 1)[1]
    document["images"][0]["uri"] = "data:text/plain;base64," + payload
    with pytest.raises(AssetError) as info:
        io.read_asset(json.dumps(document).encode())
    assert info.value.pointer == "/images/0/uri" and "MIME type 'text/plain'" in str(info.value)
    document["images"][0]["mimeType"] = "image/png"  # a declared type wins over the URI's
    io.read_asset(json.dumps(document).encode())


def chunk(kind: int, payload: bytes) -> bytes:
    return struct.pack("<II", len(payload), kind) + payload


def test_the_bin_chunk_must_follow_the_json_chunk(documents):
    document, binary = documents["box"]
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    body = chunk(0x4E4F534A, text) + chunk(0x12345678, b"abcd") + chunk(0x004E4942, binary)
    data = struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body
    with pytest.raises(AssetError, match="the BIN chunk at byte .* is chunk 2; it must follow the JSON chunk"):
        io.read_asset(data)
    body = chunk(0x4E4F534A, text) + chunk(0x004E4942, binary) + chunk(0x12345678, b"abcd")
    io.read_asset(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)  # unknown chunks after it are fine


def test_trailing_bytes_after_a_glb_load_with_a_warning(documents):
    data = changed(documents, "box", lambda d: None) + b"\0" * 8
    with pytest.warns(io.AssetWarning, match="8 bytes after the GLB's declared length"):
        asset = io.read_asset(data)
    assert asset.scene.find("box") is not None
    report = validate(data)
    assert report.valid and any("8 bytes after" in w.what for w in report.warnings)


def test_a_primitive_without_position_is_skipped_with_a_warning(documents):
    def second(document):
        document["meshes"][0]["primitives"].append({"attributes": {"TEXCOORD_0": 1}})
    with pytest.warns(io.AssetWarning, match="no POSITION attribute; it is not drawn") as caught:
        asset = io.read_asset(changed(documents, "box", second))
    assert [w.message.pointer for w in caught if "POSITION" in str(w.message)] == ["/meshes/0/primitives/1/attributes"]
    assert len(asset.scene.find("box").mesh.primitives) == 1


# -- validate ------------------------------------------------------------------------------
def broken_three_ways(document):
    document["accessors"].append({"componentType": 5126, "count": 3, "type": "VEC9"})
    document["materials"].append({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1e39]}})
    document["skins"] = [{"joints": [99]}]
    document["meshes"].append({"primitives": [{"attributes": {"NORMAL": 0}}]})


def test_validate_lists_every_problem_not_just_the_first(documents):
    report = validate(changed(documents, "box", broken_three_ways))
    assert not report.valid
    assert [p.pointer for p in report.errors] == ["/accessors/3/type",
                                                   "/materials/1/pbrMetallicRoughness/baseColorFactor/3",
                                                   "/skins/0/joints/0"]
    warned = {p.pointer: p.what for p in report.warnings}
    assert warned["/accessors"] == "1 of 4 accessors are not used by anything (3)"
    assert "no POSITION" in warned["/meshes/1/primitives/0/attributes"]
    assert warned["/meshes"] == "1 of 2 meshes are not used by anything (1)"


def test_an_animated_node_with_a_matrix_is_found_and_loads_as_its_parts(documents):
    """glTF forbids animating a node that has a matrix (the Khronos validator's error
    ANIMATION_CHANNEL_TARGET_NODE_MATRIX): validate finds it, at the channel, and the loader, as three.js
    does, takes the matrix apart, so the rotation channel leaves its translation and scale where they were."""
    def matrix_tip(document):
        tip = document["nodes"][2]
        del tip["translation"]
        tip["matrix"] = [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 1, 0, 1]  # scale 2, then up 1 (column-major)
    data = changed(documents, "strip", matrix_tip)
    report = validate(data)
    (found,) = [p for p in report.problems if "ANIMATION_CHANNEL_TARGET_NODE_MATRIX" in p.what]
    assert found.pointer == "/animations/0/channels/0/target" and found.severity == "warning"
    with pytest.warns(io.AssetWarning, match="has a matrix"):
        scene = io.load(data)
    tip = scene.find("tip")
    scene.animations[0].apply(1.0)
    assert tip.matrix is None
    np.testing.assert_allclose(tip.translation, [0, 1, 0])
    np.testing.assert_allclose(tip.scale, [2, 2, 2])
    np.testing.assert_allclose(tip.rotation, [0, 0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-6)


def test_a_bad_hierarchy_in_a_file_without_scenes_is_reported_not_raised(tmp_path):
    """Without scenes the reader shows the root nodes: validate (collecting) went on to list them from a
    hierarchy it had found invalid, and raised a TypeError."""
    report = validate(json.dumps({"asset": {"version": "2.0"},
                                  "nodes": [{"children": [1]}, {"children": [0]}]}).encode())
    assert [(p.pointer, p.what) for p in report.errors] == [("/nodes/0", "the node hierarchy has a cycle")]


def test_a_skin_with_more_inverse_binds_than_joints_loads(tmp_path):
    """glTF asks for at least one inverse bind matrix a joint (the Khronos validator accepts more): the
    joints take the first ones, the extra are said to be dropped, and the strip skins as with two."""
    from gltf_fixtures import skinned_strip
    with pytest.warns(io.AssetWarning, match="4 matrices for 2 joints: the last 2"):
        more = io.load(skinned_strip(tmp_path, extra_matrices=2))
    plain = io.load(skinned_strip(tmp_path))
    skins = [next(n for n in s.nodes if n.skin is not None).skin for s in (more, plain)]
    np.testing.assert_array_equal(skins[0].inverse_bind_matrices, skins[1].inverse_bind_matrices)


def test_a_valid_file_validates_clean(documents):
    for name in FIXTURES:
        report = validate(changed(documents, name, lambda d: None))
        assert report.valid and report.errors == [], (name, report.lines())


def test_validate_on_the_command_line_text_json_and_status(tmp_path, documents, capsys):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(changed(documents, "box", broken_three_ways))
    good = tmp_path / "good.glb"
    good.write_bytes(changed(documents, "box", lambda d: None))
    assert main(["validate", str(bad)]) == 2
    text = capsys.readouterr().out
    assert f"{bad}: 3 errors, " in text and "error    /skins/0/joints/0: index 99 is out of range" in text
    assert main(["info", str(bad), "--validate", "--json"]) == 2
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed["valid"] is False and len(printed["errors"]) == 3
    assert printed["errors"][0] == {"severity": "error", "pointer": "/accessors/3/type", "hint": None,
                                    "message": "'VEC9' is not one of ['MAT2', 'MAT3', 'MAT4', 'SCALAR', 'VEC2', "
                                               "'VEC3', 'VEC4']"}
    assert main(["validate", str(good), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["valid"] is True
    assert main(["validate", str(tmp_path / "none.glb")]) == 2
    assert "cannot read the file" in capsys.readouterr().out
    assert main(["info", "--validate"]) == 2
    assert "give its path" in capsys.readouterr().err


# -- files without scenes --------------------------------------------------------------------
def library(folder) -> bytes:
    """Two triangles (a 1 m one and a 2 m one) and a material, no nodes, no scenes."""
    b = Builder()
    small = b.accessor(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), "VEC3", 5126)
    large = b.accessor(np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0]], np.float32), "VEC3", 5126)
    document = b.document({"meshes": [{"name": "small", "primitives": [{"attributes": {"POSITION": small},
                                                                        "material": 0}]},
                                      {"name": "large", "primitives": [{"attributes": {"POSITION": large}}]}],
                           "materials": [{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}}]})
    return glb(document, bytes(b.data))


def test_a_file_without_scenes_is_a_library(tmp_path):
    path = tmp_path / "library.glb"
    path.write_bytes(library(tmp_path))
    asset = io.read_asset(path)
    assert asset.scenes == [] and [m.name for m in asset.meshes] == ["small", "large"]
    assert [m.name for m in asset.materials] == ["red"] and asset.meshes[0].primitives[0].material is asset.materials[0]
    with pytest.raises(AssetError) as info:
        asset.scene
    assert str(path) in str(info.value) and "library of 2 meshes and 1 materials" in str(info.value)
    assert "library_scene()" in info.value.hint
    shown = asset.library_scene()
    assert [n.mesh for n in shown.nodes] == asset.meshes
    boxes = [shown.world_matrix(n)[:3, 3][0] + np.array(n.mesh.primitives[0].bounds)[:, 0] for n in shown.nodes]
    assert boxes[0][1] < boxes[1][0]  # side by side, not overlapping
    from demoengine.io.summary import summarize
    counts = summarize(asset)
    assert (counts["scenes"], counts["meshes"], counts["triangles"], counts["materials"]) == (0, 2, 2, 1)
    np.testing.assert_allclose(boxes[1][0] - boxes[0][1], 0.25 * 2.0)  # the gap: a quarter of the largest mesh
    loaded = io.load(path)  # io.load takes a library as render does, not as an error
    assert loaded.name == "library" and [n.mesh.name for n in loaded.nodes] == ["small", "large"]
    with pytest.raises(AssetError, match="scene 0 does not exist"):
        io.load(path, scene=0)


def test_render_draws_every_mesh_of_a_library(tmp_path):
    from PIL import Image
    path = tmp_path / "library.glb"
    path.write_bytes(library(tmp_path))
    out = tmp_path / "library.png"
    assert main(["render", str(path), "-o", str(out), "--size", "96x48", "--msaa", "0"]) == 0
    image = np.asarray(Image.open(out))[..., :3].astype(int)
    lit = image.sum(axis=2) > 30
    columns = np.flatnonzero(lit.any(axis=0))
    assert len(columns) and (np.diff(columns) > 1).any(), "two shapes with a gap between them"
    assert (image[lit][:, 0] > image[lit][:, 1] + 20).any()  # the red material is drawn


# -- one budget for the file ---------------------------------------------------------------
def test_images_of_one_source_are_decoded_once(tmp_path):
    """16 images naming one 512x512 PNG fit a budget that holds one decode (1 MiB)."""
    big = np.zeros((512, 512, 4), np.uint8)
    big[::7, ::5] = 255
    (tmp_path / "shared.png").write_bytes(png_bytes(big))
    b = Builder()
    position = b.accessor(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), "VEC3", 5126)
    uv = b.accessor(np.array([[0, 0], [1, 0], [0, 1]], np.float32), "VEC2", 5126)
    document = b.document({
        "scene": 0, "scenes": [{"nodes": list(range(16))}],
        "nodes": [{"mesh": 0} for _ in range(16)],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position, "TEXCOORD_0": uv}, "material": i}]
                    for i in range(16)}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": i}}} for i in range(16)],
        "textures": [{"source": i} for i in range(16)],
        "images": [{"uri": "shared.png"} for _ in range(16)]})
    path = tmp_path / "shared.glb"
    path.write_bytes(glb(document, bytes(b.data)))
    asset = io.read_asset(path, io.LoadOptions(max_bytes=2 * 1024 ** 2))
    textures = {id(p.material.textures["base_color_map"].texture) for p in asset.meshes[0].primitives}
    assert len(textures) == 1


def bomb(targets: int, count: int) -> bytes:
    """A small GLB whose accessors (no buffer view: zeros) claim ``count``
    vertices each, and a mesh using one as POSITION and the others as
    ``targets`` morph targets: about 1.9 KB for gigabytes of claims."""
    document = {"asset": {"version": "2.0"},
                "accessors": [{"componentType": 5126, "count": count, "type": "VEC3"} for _ in range(targets + 1)],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0},
                                            "targets": [{"POSITION": i + 1} for i in range(targets)]}]}],
                "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]}
    return glb(document, b"")


def test_a_small_file_cannot_claim_more_than_the_budget():
    data = bomb(24, 10 ** 7)  # 25 accessors of 120 MB each: 3 GB of claims
    assert len(data) < 2200
    budget = 256 * 1024 ** 2
    tracemalloc.start()
    try:
        with pytest.raises(AssetError) as info:
            io.read_asset(data, io.LoadOptions(max_bytes=budget))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info.value.pointer == "/accessors/2/count" and "limit of 268435456 bytes" in str(info.value)
    assert peak < budget, f"the loader reached {peak / 2 ** 20:.0f} MiB"  # what it holds is what it charged


def test_targets_sharing_an_accessor_share_its_array():
    document = json.loads(bomb(1, 4)[20:-8].decode().rstrip())
    document["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": 1}] * 40
    # 40 copies would not fit beside the renderer's texture of the 40 targets (3,840 bytes, charged too)
    asset = io.read_asset(glb(document, b""), io.LoadOptions(max_bytes=4096 + 3840))
    targets = asset.meshes[0].primitives[0].targets
    assert len(targets) == 40 and all(np.shares_memory(t["POSITION"], targets[0]["POSITION"]) for t in targets)


# -- any single change: loads, or an AssetError; validate agrees ------------------------------------
HOSTILE = st.one_of(st.integers(-3, 3), st.sampled_from([2 ** 31, 2 ** 64, 10 ** 40, 10 ** 400, -10 ** 400]),
                    st.floats(allow_nan=False, allow_infinity=False), st.sampled_from([1e38, 3.5e38, 1e308, -1e308]),
                    st.text(max_size=3), st.booleans(), st.none(), st.lists(st.integers(-1, 9), max_size=5),
                    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), min_size=1, max_size=16),
                    st.dictionaries(st.sampled_from(["index", "bufferView", "count", "uri", "x"]), st.integers(-1, 9),
                                    max_size=2),
                    st.sampled_from(["VEC3", "MAT4", "CUBICSPLINE", "weights", 5126, 5123, 34963, "data:,x", "../x"]))


def paths_of(node, prefix=()):
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        yield from paths_of(value, prefix + (key,))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(sorted(FIXTURES)), st.integers(0, 10 ** 6), HOSTILE, st.booleans())
def test_any_single_field_change_loads_or_is_an_asset_error(documents, name, position, value, delete):
    document, binary = documents[name]
    document = json.loads(json.dumps(document))
    paths = list(paths_of(document))[1:]
    path = paths[position % len(paths)]
    holder = document
    for key in path[:-1]:
        holder = holder[key]
    if delete:
        del holder[path[-1]]
    else:
        holder[path[-1]] = value
    data = glb(document, binary)
    options = io.LoadOptions(max_bytes=64 * 1024 ** 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", io.AssetWarning)
        try:
            io.read_asset(data, options)
            loads = True
        except AssetError:
            loads = False
        report = validate(data, options)
    assert report.valid == loads, report.lines()
