"""Compressed and quantized geometry as the compressing tools write it
(bench/handmade_gltf.py: KHR_mesh_quantization as glTF-Transform quantizes,
Draco through DracoPy's encoder, EXT_meshopt_compression through
meshoptimizer's encoder with its octahedral filter): each variant decodes
to the mesh it was made from within its quantization and draws the float
file's image; quantized attributes stay compact on the CPU and the GPU,
round-trip through the writer with the extension required, and a missing
decoder is a clear error or, where the file has fallback data, said once."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from demoengine import io
from demoengine.errors import AssetError
from demoengine.geometry import primitives, transforms
from demoengine.io.gltf_extensions import ext_meshopt_compression, khr_draco_mesh_compression
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.scene import Camera, Light, Mesh, Node, Primitive, Scene

from handmade_gltf import VARIANTS, compressed_mesh
from khronos import assert_khronos_clean
from scenes import float_frame, placed

SPHERE = primitives.uv_sphere(1.0, 40, 20)
OFFSET = np.float32([0.25, -0.1, 0.0])  # off the origin, so a quantization volume's centre matters


def sphere_file(variant: str, **options) -> bytes:
    return compressed_mesh(SPHERE.positions + OFFSET, SPHERE.normals, SPHERE.texcoords, SPHERE.indices, variant,
                           **options)


def world_values(asset, name: str) -> np.ndarray:
    """Attribute ``name`` of the file's one primitive as the numbers it stands for, positions in world space."""
    scene = asset.scenes[0]
    node = scene.nodes[0]
    values = node.mesh.primitives[0].values(name).astype(np.float64)
    if name == "POSITION":
        world = scene.world_matrix(node)
        values = values @ world[:3, :3].T + world[:3, 3]
    return values


def glb_json(data: bytes) -> dict:
    """The JSON chunk of a .glb."""
    return json.loads(data[20:20 + int.from_bytes(data[12:16], "little")])


def lit_frame(device, asset) -> np.ndarray:
    """The file's scene lit by a sun from the upper left, without ambient light, in linear float."""
    scene = asset.scenes[0]
    camera = placed("camera", (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=math.radians(40)))
    sun = placed("sun", (-3.0, 4.0, 5.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0))
    scene.add(camera)
    scene.add(sun)
    dark = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return float_frame(device, View(scene, camera, msaa=0, ambient=dark), (64, 64))


@pytest.mark.parametrize("variant", VARIANTS[1:])
def test_each_variant_decodes_to_the_mesh_within_its_quantization(variant):
    """Quantized and meshopt files keep the vertex order: every position within half a step of its
    quantization (int16 over the sphere's volume; float for meshopt), every normal within int8's. Draco
    reorders and welds vertices: every decoded position lies within 14 bits' step of an original one, and
    the triangles cover the same sphere (each decoded vertex on it)."""
    original = SPHERE.positions.astype(np.float64) + OFFSET
    asset = io.read_asset(sphere_file(variant))
    positions, normals = world_values(asset, "POSITION"), world_values(asset, "NORMAL")
    if variant == "draco":
        step = 2.0 * 1.25 / (2 ** 14 - 1)  # 14 bits over the largest extent
        nearest = np.min(np.linalg.norm(positions[:, None, :] - original[None, :, :], axis=2), axis=1)
        assert nearest.max() < step
        np.testing.assert_allclose(np.linalg.norm(positions - OFFSET, axis=1), 1.0, atol=step)
        return
    half_extent = 1.0 if variant == "quantized" else 0.0
    assert np.abs(positions - original).max() <= max(half_extent / 32767, 1e-6)
    assert np.abs(normals - SPHERE.normals).max() < 1.0 / 127 + 1e-6 if variant == "quantized" else \
        np.degrees(np.arccos(np.clip(np.sum(normals / np.linalg.norm(normals, axis=1)[:, None] * SPHERE.normals,
                                            axis=1), -1, 1))).max() < 1.5  # octahedral int8: about a degree


@pytest.mark.parametrize("variant", VARIANTS[1:])
def test_each_variant_draws_the_float_files_image(device, variant):
    """Lit by one sun, each compressed file's frame equals the float file's: mean difference under 0.4% of
    the brightest pixel, 99th percentile under 3% (normals quantized to 8-10 bits shade a little apart)."""
    reference = lit_frame(device, io.read_asset(sphere_file("float")))
    image = lit_frame(device, io.read_asset(sphere_file(variant)))
    difference = np.abs(image - reference).max(axis=2)
    peak = reference.max()
    assert peak > 0.3 and (reference.max(axis=2) > 0.01).mean() > 0.2  # the sphere fills a good part, lit
    assert difference.mean() < 0.004 * peak and np.percentile(difference, 99) < 0.03 * peak


def test_quantized_attributes_stay_compact_and_round_trip(tmp_path):
    """The quantized file's primitive keeps int16, int8 and uint16 arrays and their normalized flags; saved
    and read back they are the same arrays, the file requires KHR_mesh_quantization and the Khronos validator
    passes it; a float file is written without the extension."""
    asset = io.read_asset(sphere_file("quantized"))
    primitive = asset.scenes[0].nodes[0].mesh.primitives[0]
    stored = {name: (array.dtype, primitive.normalized(name)) for name, array in primitive.attributes.items()}
    assert stored == {"POSITION": (np.int16, True), "NORMAL": (np.int8, True), "TEXCOORD_0": (np.uint16, True)}
    path = io.save(asset, tmp_path / "quantized.glb")
    again = io.read_asset(path)
    back = again.scenes[0].nodes[0].mesh.primitives[0]
    for name, array in primitive.attributes.items():
        np.testing.assert_array_equal(back.attributes[name], array)
        assert back.normalized(name) == primitive.normalized(name)
    assert "KHR_mesh_quantization" in glb_json(path.read_bytes())["extensionsRequired"]
    plain = io.save(io.read_asset(sphere_file("float")), tmp_path / "float.glb")
    assert "KHR_mesh_quantization" not in glb_json(plain.read_bytes()).get("extensionsUsed", [])
    assert_khronos_clean([path, plain])


def test_integer_positions_standing_for_values_reach_the_gpu_as_stored(device):
    """gltfpack's layout: uint16 positions that are not normalized, scaled back by the node. The renderer's
    vertex and index buffers hold the array's 6 bytes a vertex (not a float copy: 6 bytes less a vertex than
    the float mesh's), and the frame equals the float mesh's."""
    scale = 2.0 / 65535
    grid = np.round((SPHERE.positions + 1.0) / scale).astype(np.uint16)
    dequantize = transforms.translation((-1.0, -1.0, -1.0)) @ transforms.scaling((scale, scale, scale))
    frames, uploaded = [], []
    for positions, matrix in ((grid, dequantize), (grid.astype(np.float32) * np.float32(scale) - 1, np.eye(4))):
        node = Node("sphere", mesh=Mesh([Primitive({"POSITION": positions, "NORMAL": SPHERE.normals},
                                                   SPHERE.indices)]), matrix=matrix)
        camera = placed("camera", (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=math.radians(40)))
        sun = placed("sun", (-3.0, 4.0, 5.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0))
        view = View(Scene([node, sun, camera]), camera, msaa=0, ambient=AmbientOptions((0, 0, 0), (0, 0, 0)))
        renderer = Renderer(device)
        try:
            target = renderer.hdr_target_like((64, 64), 1)
            renderer.draw_scene(renderer.prepare(view, (64, 64)), target)
            frames.append(target.read()[..., :3].astype(np.float64))
            uploaded.append(renderer.resources.counts()["buffer_bytes"])
            target.release()
        finally:
            renderer.release()
    assert uploaded[1] - uploaded[0] == 6 * len(grid)
    np.testing.assert_allclose(frames[0], frames[1], atol=4e-3)


def test_a_missing_decoder_is_an_error_where_the_file_requires_it(monkeypatch):
    monkeypatch.setattr(khr_draco_mesh_compression, "decoder", lambda: None)
    monkeypatch.setattr(ext_meshopt_compression, "codec", lambda: None)
    with pytest.raises(AssetError, match="(?s)DracoPy is not installed.*compression"):
        io.read_asset(sphere_file("draco"))
    with pytest.raises(AssetError, match="(?s)meshoptimizer.*not installed.*compression"):
        io.read_asset(sphere_file("meshopt"))


def test_a_missing_decoder_reads_the_fallback_and_says_so_once(monkeypatch):
    """A Draco file that only uses the extension, with the decoded data in its accessors: without DracoPy
    the fallback is read (the same mesh), with one warning; with DracoPy the bitstream is decoded."""
    data = sphere_file("draco", fallback=True)
    decoded = world_values(io.read_asset(data), "POSITION")
    monkeypatch.setattr(khr_draco_mesh_compression, "decoder", lambda: None)
    with pytest.warns(UserWarning, match="DracoPy is not installed") as caught:
        fallback = world_values(io.read_asset(data), "POSITION")
    assert sum("DracoPy" in str(w.message) for w in caught) == 1
    np.testing.assert_array_equal(fallback, decoded)


@pytest.mark.parametrize("variant", ["draco", "meshopt"])
def test_a_corrupt_stream_is_a_clear_error(variant):
    """The compressed bytes overwritten with noise: an AssetError naming the extension, no crash."""
    data = bytearray(sphere_file(variant))
    json_length = int.from_bytes(data[12:16], "little")
    binary = 20 + json_length + 8
    rng = np.random.default_rng(3)
    data[binary + 16:binary + 400] = rng.integers(0, 256, 384, dtype=np.uint8).tobytes()
    with pytest.raises(AssetError, match="KHR_draco_mesh_compression|EXT_meshopt_compression"):
        io.read_asset(bytes(data))


def test_a_draco_primitive_is_written_back_draco_compressed_in_its_vertex_order(tmp_path):
    """A primitive read from a Draco stream saves as one (required: no fallback is written), and reads
    back within the stream's 14-bit step of what was saved, vertex for vertex; a morphed primitive marked
    ``compression="draco"`` keeps its targets and tangents (plain accessors beside the stream) on their
    vertices, and the Khronos validator passes both files."""
    asset = io.read_asset(sphere_file("draco"))
    read = asset.scenes[0].nodes[0].mesh.primitives[0]
    assert read.compression == "draco"
    path = io.save(asset, tmp_path / "draco.glb")
    document = glb_json(path.read_bytes())
    primitive_json = document["meshes"][0]["primitives"][0]
    assert "KHR_draco_mesh_compression" in primitive_json["extensions"]
    assert "KHR_draco_mesh_compression" in document["extensionsRequired"]
    assert all("bufferView" not in document["accessors"][i] for i in primitive_json["attributes"].values())
    back = io.read_asset(path).scenes[0].nodes[0].mesh.primitives[0]
    extent = np.ptp(read.values("POSITION"), axis=0).max()
    assert np.abs(back.values("POSITION") - read.values("POSITION")).max() <= extent / (2 ** 14 - 1)
    np.testing.assert_array_equal(back.indices, read.indices)

    box = primitives.box()
    count = len(box.positions)
    across = np.cross(box.normals, [0.3, 0.9, 0.1])
    tangents = np.c_[across / np.linalg.norm(across, axis=1, keepdims=True), np.ones(count)].astype(np.float32)
    morphed = Primitive({"POSITION": box.positions, "NORMAL": box.normals, "TANGENT": tangents}, box.indices,
                        targets=[{"POSITION": (box.normals * 0.1).astype(np.float32)}], compression="draco")
    path = io.save(Scene([Node("box", mesh=Mesh([morphed], weights=[0.5]))]), tmp_path / "morphed.glb")
    again = io.read_asset(path).scenes[0].nodes[0].mesh.primitives[0]
    assert again.compression == "draco"
    normals = again.values("NORMAL")
    np.testing.assert_allclose(again.targets[0]["POSITION"], normals * 0.1, atol=2e-3)  # still on its vertex
    np.testing.assert_allclose(again.attributes["TANGENT"], tangents, atol=1e-6)
    assert_khronos_clean([tmp_path / "draco.glb", path])


def test_a_draco_primitive_without_dracopy_is_written_plain_and_said(tmp_path, monkeypatch):
    """Without DracoPy the writer keeps the geometry, uncompressed, and warns naming the primitive; so it
    does for a mode Draco cannot hold (a line strip)."""
    from demoengine.io import AssetWarning
    from demoengine.io import gltf_write
    monkeypatch.setattr(gltf_write, "draco_decoder", lambda: None)
    box = primitives.box()
    marked = Primitive({"POSITION": box.positions}, box.indices, name="lid", compression="draco")
    with pytest.warns(AssetWarning, match="'lid'.*DracoPy is not installed"):
        path = io.save(Scene([Node("box", mesh=Mesh([marked]))]), tmp_path / "plain.glb")
    assert "extensionsUsed" not in glb_json(path.read_bytes())
    np.testing.assert_array_equal(io.load(path).nodes[0].mesh.primitives[0].attributes["POSITION"], box.positions)
    monkeypatch.undo()
    strip = Primitive({"POSITION": box.positions}, mode="line_strip", name="wire", compression="draco")
    with pytest.warns(AssetWarning, match="'wire' \\(line_strip\\)"):
        io.save(Scene([Node("wire", mesh=Mesh([strip]))]), tmp_path / "strip.glb")


def test_a_meshopt_primitive_is_written_back_in_compressed_views(tmp_path):
    """A primitive read from meshopt-compressed views saves with every view compressed by the codec into
    the file's buffer, pointing into a data-less fallback buffer (the extension required), and reads back
    exactly as it was read (the codec is lossless; its filters were undone on reading); the Khronos
    validator passes the file. A primitive with a morph target and 8-bit indices does too (the indices
    widened to 16 bits, the codec's narrowest)."""
    asset = io.read_asset(sphere_file("meshopt"))
    read = asset.scenes[0].nodes[0].mesh.primitives[0]
    assert read.compression == "meshopt"
    path = io.save(asset, tmp_path / "meshopt.glb")
    document = glb_json(path.read_bytes())
    assert "EXT_meshopt_compression" in document["extensionsRequired"]
    assert document["buffers"][1] == {"byteLength": document["buffers"][1]["byteLength"],
                                      "extensions": {"EXT_meshopt_compression": {"fallback": True}}}
    assert all("EXT_meshopt_compression" in view.get("extensions", {}) for view in document["bufferViews"])
    back = io.read_asset(path).scenes[0].nodes[0].mesh.primitives[0]
    for name, array in read.attributes.items():
        np.testing.assert_array_equal(back.attributes[name], array)
    np.testing.assert_array_equal(back.indices, read.indices)

    box = primitives.box()
    morphed = Primitive({"POSITION": box.positions, "NORMAL": box.normals}, box.indices.astype(np.uint8),
                        targets=[{"POSITION": (box.normals * 0.1).astype(np.float32)}], compression="meshopt")
    small = io.save(Scene([Node("box", mesh=Mesh([morphed], weights=[0.5]))]), tmp_path / "box.glb")
    again = io.read_asset(small).scenes[0].nodes[0].mesh.primitives[0]
    np.testing.assert_array_equal(again.indices, box.indices.reshape(-1))
    np.testing.assert_array_equal(again.targets[0]["POSITION"], morphed.targets[0]["POSITION"])
    assert_khronos_clean([path, small])
