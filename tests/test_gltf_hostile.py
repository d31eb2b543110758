"""Hostile and damaged glTF files: each gives an AssetError naming the
problem and its JSON pointer; random corruption of valid GLB bytes never
gives anything else."""

from __future__ import annotations

import base64
import importlib.util
import json
import re
import struct
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from demoengine import io
from demoengine.errors import AssetError

from gltf_fixtures import glb, morph_and_sparse, textured_box
from hostile import json_paths  # bench/hostile.py's


@pytest.fixture
def box_document(tmp_path):
    """The embedded box fixture as a JSON dict, and a function that writes a
    mutated copy and loads it."""
    document = json.loads(textured_box("embedded", tmp_path).read_text())

    def load(mutated: dict, **options):
        path = tmp_path / "mutated.gltf"
        path.write_text(json.dumps(mutated))
        return io.load(path, io.LoadOptions(**options))
    return document, load


def mutate(document: dict, change) -> dict:
    copy = json.loads(json.dumps(document))
    change(copy)
    return copy


def setter(path: str, value):
    """A change that sets (or, with value DELETE, removes) a JSON pointer's target."""
    def change(document):
        *parents, leaf = path.strip("/").split("/")
        node = document
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        key = int(leaf) if isinstance(node, list) else leaf
        if value is DELETE:
            del node[key]
        else:
            node[key] = value
    return change


DELETE = object()

CASES = [
    # (pointer changed, new value, pointer the error must name, words in the message)
    ("/accessors/0/count", DELETE, "/accessors/0/count", "required"),
    ("/accessors/0/count", 100000, "/accessors/0", "past its buffer view"),
    ("/accessors/0/count", 10 ** 12, "/accessors/0/count", "limit"),
    ("/accessors/0/count", -1, "/accessors/0/count", "out of range"),
    ("/accessors/0/componentType", 5124, "/accessors/0/componentType", "component type"),
    ("/accessors/0/type", "VEC7", "/accessors/0/type", "VEC7"),
    ("/accessors/0/byteOffset", 1, "/accessors/0/byteOffset", "multiple"),
    ("/bufferViews/0/byteStride", 3, "/bufferViews/0/byteStride", "out of range"),
    ("/bufferViews/0/byteStride", 6, "/bufferViews/0/byteStride", "multiple of 4"),
    ("/bufferViews/0/byteStride", 8, "/bufferViews/0/byteStride", "less than"),
    ("/bufferViews/0/byteLength", DELETE, "/bufferViews/0/byteLength", "required"),
    ("/bufferViews/0/byteOffset", 10 ** 6, "/bufferViews/0", "run past buffer"),
    ("/bufferViews/0/buffer", 3, "/bufferViews/0/buffer", "out of range"),
    ("/buffers/0/byteLength", 10 ** 6, "/buffers/0/byteLength", "data has"),
    ("/buffers/0/byteLength", 2 ** 40, "/buffers/0/byteLength", "limit"),
    ("/buffers/0/uri", "../secret.bin", "/buffers/0/uri", "leaves the asset's folder"),
    ("/buffers/0/uri", "/etc/passwd", "/buffers/0/uri", "leaves the asset's folder"),
    ("/buffers/0/uri", "file:///etc/passwd", "/buffers/0/uri", "leaves the asset's folder"),
    ("/buffers/0/uri", "https://example.com/x.bin", "/buffers/0/uri", "scheme"),
    ("/buffers/0/uri", "data:application/octet-stream;base64,@@@@", "/buffers/0/uri", "base64"),
    ("/buffers/0/uri", "missing.bin", "/buffers/0/uri", "cannot read"),
    ("/buffers/0/uri", "a\x00b.bin", "/buffers/0/uri", "holds a NUL character"),
    ("/images/0/uri", "x%00.png", "/images/0/uri", "holds a NUL character"),
    ("/meshes/0/primitives", DELETE, "/meshes/0/primitives", "required"),
    ("/meshes/0/primitives/0/attributes/POSITION", 99, "/meshes/0/primitives/0/attributes/POSITION", "out of range"),
    ("/meshes/0/primitives/0/attributes/POSITION", "zero", "/meshes/0/primitives/0/attributes/POSITION", "index"),
    ("/meshes/0/primitives/0/attributes/TEXCOORD_0", 2, "/meshes/0/primitives/0", "TEXCOORD_0"),
    ("/meshes/0/primitives/0/mode", 9, "/meshes/0/primitives/0/mode", "out of range"),
    ("/meshes/0/primitives/0/indices", 1, "/meshes/0/primitives/0/indices", "used for indices, but buffer view 0 "
     "has target 34962"),
    ("/nodes/0/mesh", 5, "/nodes/0/mesh", "out of range"),
    ("/nodes/0/children", [0], "/nodes/0/children/0", "own child"),
    ("/nodes/0/children", [1], "/scenes/0/nodes/1", "not a root"),
    ("/nodes/1/children", [0], "/scenes/0/nodes/0", "not a root"),
    ("/nodes/0/rotation", [0, 0, 0, 0], "/nodes/0/rotation", "zero length"),
    ("/nodes/0/translation", [1, 2], "/nodes/0/translation", "3 numbers"),
    ("/nodes/2/extensions/KHR_lights_punctual/light", 4, "/nodes/2/extensions/KHR_lights_punctual/light",
     "out of range"),
    ("/scene", 7, "/scene", "out of range"),
    ("/materials/0/alphaMode", "GLOW", "/materials/0/alphaMode", "GLOW"),
    ("/materials/0/pbrMetallicRoughness/baseColorFactor", [1, 2], "/materials/0/pbrMetallicRoughness/baseColorFactor",
     "4 numbers"),
    ("/textures/0/source", 3, "/textures/0/source", "out of range"),
    ("/samplers/0/wrapS", 1, "/samplers/0/wrapS", "wrap mode"),
    ("/images/0/uri", "data:image/png;base64,AAAA", "/images/0", "its bytes begin b'\\x00\\x00\\x00'"),
    ("/images/0/uri", "data:image/png,base64", "/images/0", "not a readable PNG"),
    ("/buffers/0/uri", "data:application/octet-stream;base64", "/buffers/0/uri", "the data URI is malformed"),
    ("/buffers/0/uri", "data:text/plain;base64,AAAA", "/buffers/0/uri", "MIME type 'text/plain'"),
    ("/cameras/0/perspective/znear", DELETE, "/cameras/0/perspective/znear", "required"),
    ("/cameras/0/perspective/zfar", 0.01, "/cameras/0", "near"),
    ("/extensions/KHR_lights_punctual/lights/0/type", "area", "/extensions/KHR_lights_punctual/lights/0", "area"),
    ("/asset/version", "1.0", "/asset/version", "not supported"),
    ("/asset", DELETE, "/asset", "required"),
    ("/extensionsRequired", ["KHR_texture_basisu"], "/extensionsRequired/0", "KHR_texture_basisu"),
    ("/accessors", "many", "/accessors", "must be an array"),
    ("/nodes/0", 5, "/nodes/0", "must be an object"),
]


@pytest.mark.parametrize("path,value,pointer,words", CASES, ids=[f"{c[0]}={str(c[1])[:20]}" for c in CASES])
def test_each_hostile_change_names_its_pointer(box_document, path, value, pointer, words):
    document, load = box_document
    with pytest.raises(AssetError) as info:
        load(mutate(document, setter(path, value)))
    message = str(info.value)
    assert f" {pointer}:" in message, message
    assert words in message, message


def test_outside_uris_are_read_when_the_caller_allows(box_document, tmp_path):
    import base64
    import numpy as np
    from gltf_fixtures import BOX_POSITIONS
    document, load = box_document
    payload = base64.b64decode(document["buffers"][0]["uri"].split(",", 1)[1])
    (tmp_path.parent / f"{tmp_path.name}-outside.bin").write_bytes(payload)
    outside = mutate(document, setter("/buffers/0/uri", f"../{tmp_path.name}-outside.bin"))
    with pytest.raises(AssetError, match="leaves"):
        load(outside)
    scene = load(outside, allow_outside=True)
    np.testing.assert_array_equal(scene.find("box").mesh.primitives[0].attributes["POSITION"], BOX_POSITIONS)


def test_invalid_json_reports_line_and_column(tmp_path):
    path = tmp_path / "bad.gltf"
    path.write_text('{\n  "asset": {"version": "2.0"},\n  "nodes": [,]\n}')
    with pytest.raises(AssetError, match=r"line 3, column 13"):
        io.load(path)


@pytest.mark.parametrize("damage,words", [
    (lambda b: b"glTX" + b[4:], "magic"),
    (lambda b: b[:4] + struct.pack("<I", 1) + b[8:], "version 1"),
    (lambda b: b[:8] + struct.pack("<I", len(b) + 4) + b[12:], "header says"),
    (lambda b: b[:-4], "header says"),
    (lambda b: b[:8] + struct.pack("<I", 14) + b[12:14], "truncated chunk header"),
    (lambda b: b[:12] + struct.pack("<I", struct.unpack_from("<I", b, 12)[0] + 2) + b[16:], "multiple of 4"),
    (lambda b: b[:12] + struct.pack("<I", 2 ** 30) + b[16:], "past the end"),
    (lambda b: b[:16] + struct.pack("<I", 0x004E4942) + b[20:], "first GLB chunk must be JSON"),
    (lambda b: b[:8], "12-byte header"),
])
def test_damaged_glb_containers(tmp_path, damage, words):
    data = (textured_box("binary", tmp_path)).read_bytes()
    path = tmp_path / "damaged.glb"
    path.write_bytes(damage(data))
    with pytest.raises(AssetError, match=words):
        io.load(path)


def test_a_buffer_without_uri_needs_the_bin_chunk(tmp_path):
    document = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4}], "bufferViews": [{"buffer": 0, "byteLength": 4}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 1, "type": "SCALAR"}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}]}
    path = tmp_path / "nobin.glb"
    path.write_bytes(glb(document, b"")[:-8])  # no BIN chunk at all
    fixed = bytearray(path.read_bytes())
    struct.pack_into("<I", fixed, 8, len(fixed))
    path.write_bytes(bytes(fixed))
    with pytest.raises(AssetError, match="BIN chunk"):
        io.load(path)


SEEDS = {}


def valid_glbs(tmp_path_factory):
    if not SEEDS:
        folder = tmp_path_factory.mktemp("seeds")
        SEEDS["box"] = textured_box("binary", folder).read_bytes()
        SEEDS["morph"] = morph_and_sparse(folder).read_bytes()
    return SEEDS


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["box", "morph"]), st.lists(st.tuples(st.integers(0, 10 ** 6), st.integers(0, 255)),
                                                  min_size=1, max_size=8),
       st.sampled_from(["flip", "truncate", "insert"]))
def test_random_corruption_gives_only_asset_errors(tmp_path_factory, seed, edits, how):
    data = bytearray(valid_glbs(tmp_path_factory)[seed])
    for position, value in edits:
        position %= len(data)
        if how == "flip":
            data[position] = value
        elif how == "truncate":
            del data[position:]
            if not data:
                data = bytearray(b"g")
        else:
            data[position:position] = bytes([value])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", io.AssetWarning)  # corrupted extension names are reported, not errors
        try:
            io.read_asset(bytes(data), io.LoadOptions(max_bytes=64 * 1024 ** 2))
        except AssetError:
            pass


JSON_VALUES = st.one_of(st.integers(-2, 2 ** 33), st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=4),
                        st.booleans(), st.none(), st.lists(st.integers(-1, 40), max_size=4),
                        st.dictionaries(st.text(max_size=3), st.integers(0, 9), max_size=2),
                        st.sampled_from(["VEC3", "SCALAR", "MAT4", 5126, 5121, 34962, "../x", "data:,x"]))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["box", "morph"]), st.lists(st.tuples(st.integers(0, 10 ** 6), JSON_VALUES), min_size=1,
                                                  max_size=3))
def test_random_json_values_give_only_asset_errors(tmp_path_factory, seed, edits):
    from demoengine.io.container import split_glb
    document, binary = split_glb(valid_glbs(tmp_path_factory)[seed], "seed")
    paths = list(json_paths(document))
    for position, value in edits:
        path = paths[position % len(paths)]
        holder = document
        for key in path[:-1]:
            holder = holder[key]
        holder[path[-1]] = value
        paths = list(json_paths(document)) or [("asset",)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", io.AssetWarning)
        try:
            io.read_asset(glb(document, binary or b""), io.LoadOptions(max_bytes=64 * 1024 ** 2))
        except AssetError:
            pass


def minimal(nodes: list, roots: list) -> dict:
    return {"asset": {"version": "2.0"}, "nodes": nodes, "scenes": [{"nodes": roots}], "scene": 0}


def test_a_cycle_that_no_root_reaches_is_named(tmp_path):
    path = tmp_path / "cycle.gltf"
    path.write_text(json.dumps(minimal([{}, {"children": [2]}, {"children": [1]}], [0])))
    with pytest.raises(AssetError, match=r" /nodes/1: the node hierarchy has a cycle"):
        io.read_asset(path)


def test_deep_and_wide_node_trees_load_without_recursion(tmp_path):
    depth = 5000  # far past Python's recursion limit
    chain = [{"name": f"n{i}", "children": [i + 1]} for i in range(depth - 1)] + [{"name": f"n{depth - 1}"}]
    path = tmp_path / "chain.gltf"
    path.write_text(json.dumps(minimal(chain + [{"name": "side"}], [0, depth])))
    scene = io.load(path)
    assert len(scene.nodes) == depth + 1
    deepest = scene.find(f"n{depth - 1}")
    assert sum(1 for _ in deepest.ancestors()) == depth - 1
    scene.find("n10").visible = False
    assert not scene.visible[scene.index_of(deepest)] and scene.visible[scene.index_of(scene.find("side"))]


def test_info_and_convert_walk_a_deep_chain_without_recursion(tmp_path, capsys):
    """info's node tree and the glTF writer walked the hierarchy recursively: RecursionError at a
    3,000-deep chain. Written to .glb (and, with the usd extra, to .usda) and read back, it is whole."""
    from demoengine.cli import main
    depth = 3000
    chain = [{"name": f"n{i}", "children": [i + 1]} for i in range(depth - 1)] + [{"name": f"n{depth - 1}"}]
    path = tmp_path / "chain.gltf"
    path.write_text(json.dumps(minimal(chain, [0])))
    assert main(["info", str(path)]) == 0
    tree = [line for line in capsys.readouterr().out.splitlines() if re.fullmatch(r" +n\d+", line)]
    assert len(tree) == depth and tree[-1] == "  " + "  " * (depth - 1) + f"n{depth - 1}"
    targets = ["chain.glb"] + (["chain.usda"] if importlib.util.find_spec("pxr") else [])
    for name in targets:
        assert main(["convert", str(path), str(tmp_path / name)]) == 0
        deepest = io.load(tmp_path / name).find(f"n{depth - 1}")
        assert sum(1 for _ in deepest.ancestors()) >= depth - 1


def test_a_scene_without_data_writes_a_glb_without_a_buffer(tmp_path):
    """pygltflib always adds a buffer and a BIN chunk: a scene of empty nodes was written with a
    0-byte buffer, which glTF forbids (and the reader refused)."""
    from khronos import assert_khronos_clean
    from demoengine.scene import Node, Scene
    path = io.save(Scene([Node("empty", children=[Node("child")])]), tmp_path / "empty.glb")
    assert [n.name for n in io.load(path).nodes] == ["empty", "child"]
    assert_khronos_clean([path])


def test_scenes_that_each_copy_one_big_hierarchy_are_charged_for_their_nodes(tmp_path):
    """Every scene gets its own nodes: 2,000 scene entries over one 2,000-node tree are 4 M nodes from a
    file of some 100 KB (it took 99 s and 850 MB for less); the budget refuses it at the first scene past
    its limit, and a file of two such scenes loads."""
    import time
    tree = [{"children": list(range(1, 2000))}] + [{} for _ in range(1999)]
    document = minimal(tree, [0])
    document["scenes"] = [{"nodes": [0]}] * 2000
    path = tmp_path / "scenes.gltf"
    path.write_text(json.dumps(document))
    started = time.perf_counter()
    with pytest.raises(AssetError, match=r"/scenes/\d+: the scene's 2000 nodes and 0 animation channels needs"):
        io.read_asset(path)
    assert time.perf_counter() - started < 60  # refused, not built (a loose bound: no timing is measured here)
    document["scenes"] = [{"nodes": [0]}] * 2
    path.write_text(json.dumps(document))
    assert [len(s.nodes) for s in io.read_asset(path).scenes] == [2000, 2000]


def test_links_out_of_the_folder_devices_and_pipes_are_refused(box_document, tmp_path):
    import base64
    import os
    document, load = box_document
    payload = base64.b64decode(document["buffers"][0]["uri"].split(",", 1)[1])
    secret = tmp_path.parent / f"{tmp_path.name}-secret.bin"
    secret.write_bytes(payload)
    (tmp_path / "link.bin").symlink_to(secret)
    (tmp_path / "zero.bin").symlink_to("/dev/zero")
    os.mkfifo(tmp_path / "pipe.bin")
    (tmp_path / "inside.bin").write_bytes(payload)
    (tmp_path / "near.bin").symlink_to(tmp_path / "inside.bin")
    cases = {"link.bin": "leaves the asset's folder through a link", "zero.bin": "leaves the asset's folder",
             "pipe.bin": "is not a regular file"}
    for name, words in cases.items():
        with pytest.raises(AssetError) as refused:
            load(mutate(document, setter("/buffers/0/uri", name)))
        assert " /buffers/0/uri:" in str(refused.value) and words in str(refused.value)
    with pytest.raises(AssetError, match="is not a regular file"):  # trusted, yet never read a device
        load(mutate(document, setter("/buffers/0/uri", "zero.bin")), allow_outside=True)
    load(mutate(document, setter("/buffers/0/uri", "link.bin")), allow_outside=True)
    load(mutate(document, setter("/buffers/0/uri", "near.bin")))  # a link that stays inside is fine


def test_a_morph_target_bomb_is_charged_for_what_the_renderer_makes_of_it(tmp_path, monkeypatch, renderer):
    """Targets sharing one accessor cost the loader one array, but the renderer makes a texture of
    every target's deltas: a 3.7 MB file of 1,000 targets over 100,000 vertices loaded in 0.06 s and took
    3.9 GB at its first frame. The load budget is charged for that texture (at the targets' pointer),
    and the renderer refuses a primitive's targets past its own bound, naming the primitive."""
    from demoengine.errors import ConfigError
    from demoengine.render import View, resources
    from demoengine.render.framing import framing_camera
    triangle = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    data = base64.b64encode(triangle * 2).decode()
    document = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}] * 400}],
                            "name": "bomb"}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0],
                               "max": [1, 1, 0]},
                              {"bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [1, 1, 0]}],
                "bufferViews": [{"buffer": 0, "byteLength": 72}],
                "buffers": [{"byteLength": 72, "uri": f"data:application/octet-stream;base64,{data}"}]}
    path = tmp_path / "bomb.gltf"
    path.write_text(json.dumps(document))
    charged = 2 * 12 * 400 * 3  # two copies of 400 targets of 3 vertices, 3 floats each
    with pytest.raises(AssetError, match=r"/meshes/0/primitives/0/targets: 400 morph targets of 3 vertices as the "
                                         r"renderer draws them needs 28800 bytes"):
        io.read_asset(path, io.LoadOptions(max_bytes=charged + 100))
    scene = io.load(path, io.LoadOptions(max_bytes=charged + 100_000))  # the buffer and its accessors too
    monkeypatch.setattr(resources, "MORPH_TEXTURE_BYTES", 1000)
    with pytest.raises(ConfigError, match="400 morph targets of 3 vertices need 0.0 GiB of texture") as refused:
        renderer.render_image(View(scene, framing_camera(scene), msaa=0), (16, 16))
    assert "bomb" in str(refused.value)
