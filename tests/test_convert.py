"""Converters from content tools' formats: names, UVs, normals and material
names survive, and an all-quad OBJ or PLY becomes a subdivision control mesh
rather than triangles. Fixtures are written here (OBJ, PLY, STL, OFF,
3DS) or kept as small hand-written text files in tests/data (DAE, FBX)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from demoengine import io
from demoengine.errors import AssetError
from demoengine.io.convert import convert, import_scene

DATA = Path(__file__).with_name("data")

QUAD_OBJ = """# two quads
mtllib quads.mtl
o Grid
v 0 0 0
v 1 0 0
v 2 0 0
v 0 1 0
v 1 1 0
v 2 1 0
vt 0 0
vt 0.5 0
vt 1 0
vt 0 1
vt 0.5 1
vt 1 1
vn 0 0 1
usemtl Red
f 1/1/1 2/2/1 5/5/1 4/4/1
f 2/2/1 3/3/1 6/6/1 5/5/1
"""


def write(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def test_an_obj_of_quads_becomes_a_subdivision_control_mesh(tmp_path):
    write(tmp_path, "quads.mtl", "newmtl Red\nKd 0.8 0.1 0.1\n")
    scene = import_scene(write(tmp_path, "quads.obj", QUAD_OBJ))
    (node,) = scene.nodes
    assert node.name == "Grid"
    primitive = node.mesh.primitives[0]
    surface = primitive.subdivision
    assert surface.face_counts.tolist() == [4, 4]
    faces = primitive.attributes["POSITION"][surface.face_indices.reshape(2, 4)]
    np.testing.assert_array_equal(faces[0], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert primitive.triangle_count == 4  # the fallback
    uv, position = primitive.attributes["TEXCOORD_0"], primitive.attributes["POSITION"]
    np.testing.assert_allclose(uv[:, 0], position[:, 0] / 2)
    np.testing.assert_allclose(uv[:, 1], 1 - position[:, 1])  # glTF's v runs down
    np.testing.assert_allclose(primitive.attributes["NORMAL"], [[0, 0, 1]] * len(position))
    material = primitive.material
    assert material.name == "Red"
    np.testing.assert_allclose(material.params["base_color"][:3], [0.8, 0.1, 0.1], atol=0.01)


def test_a_triangle_obj_stays_triangles_and_converts_to_gltf(tmp_path):
    obj = write(tmp_path, "tri.obj", "o Tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = convert(obj, tmp_path / "tri.glb")
    primitive = io.load(out).find("Tri").mesh.primitives[0]
    assert primitive.subdivision is None and primitive.triangle_count == 1


def test_ply_quads_survive_off_and_stl_arrive_as_triangles(tmp_path):
    ply = write(tmp_path, "q.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    off = write(tmp_path, "q.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    primitive = import_scene(ply).nodes[0].mesh.primitives[0]
    assert primitive.subdivision.face_counts.tolist() == [4]
    assert primitive.triangle_count == 2
    primitive = import_scene(off).nodes[0].mesh.primitives[0]  # trimesh's OFF reader triangulates
    assert primitive.subdivision is None and primitive.triangle_count == 2
    stl = write(tmp_path, "t.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n")
    primitive = import_scene(stl).nodes[0].mesh.primitives[0]
    assert primitive.triangle_count == 1 and primitive.subdivision is None


def test_3ds_dae_and_fbx_through_assimp(tmp_path):
    def chunk(kind, payload):
        return struct.pack("<HI", kind, 6 + len(payload)) + payload
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    faces = b"".join(struct.pack("<HHHH", *f, 0) for f in ((0, 1, 2), (0, 2, 3)))
    mesh = chunk(0x4100, chunk(0x4110, struct.pack("<H", 4) + vertices.tobytes()) +
                 chunk(0x4120, struct.pack("<H", 2) + faces))
    square = write(tmp_path, "square.3ds", chunk(0x4D4D, chunk(0x0002, struct.pack("<I", 3)) +
                                                 chunk(0x3D3D, chunk(0x4000, b"Square\0" + mesh))))
    meshes = [n for n in import_scene(square).nodes if n.mesh is not None]
    assert sum(p.triangle_count for n in meshes for p in n.mesh.primitives) == 2

    dae = import_scene(DATA / "triangle.dae")
    (tri,) = [n for n in dae.nodes if n.mesh is not None]
    np.testing.assert_allclose(tri.world_matrix[:3, 3], [0, 0, -2])
    assert tri.mesh.primitives[0].material.name == "Blue"
    np.testing.assert_allclose(tri.mesh.primitives[0].material.params["base_color"], [0.1, 0.2, 0.9, 1.0], atol=1e-6)

    fbx = import_scene(DATA / "quad.fbx")
    (quad,) = [n for n in fbx.nodes if n.mesh is not None]
    assert quad.name == "Quad" and quad.mesh.primitives[0].triangle_count == 2
    out = convert(DATA / "quad.fbx", tmp_path / "quad.gltf")
    assert io.load(out).find("Quad") is not None


def test_unknown_and_damaged_inputs_are_asset_errors(tmp_path):
    with pytest.raises(AssetError, match="cannot convert .xyz"):
        import_scene(write(tmp_path, "model.xyz", "1 2 3"))
    with pytest.raises(AssetError, match="does not exist"):
        import_scene(tmp_path / "missing.obj")
    with pytest.raises(AssetError, match="assimp could not read"):
        import_scene(write(tmp_path, "broken.fbx", b"\x00\x01garbage"))


COLOR_PLY = """ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
property uchar red
property uchar green
property uchar blue
element face 1
property list uchar int vertex_indices
end_header
0 0 0 255 0 0
1 0 0 0 255 0
0 1 0 0 0 51
3 0 1 2
"""


@pytest.mark.parametrize("name,text", [
    ("colors.ply", COLOR_PLY),
    ("colors.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.2\nf 1 2 3\n"),
])
def test_vertex_colours_survive_the_conversion(tmp_path, name, text):
    out = convert(write(tmp_path, name, text), tmp_path / "colors.glb")
    (node,) = [n for n in io.load(out).nodes if n.mesh is not None]
    primitive = node.mesh.primitives[0]
    order = np.argsort(primitive.attributes["POSITION"] @ np.array([1.0, 2.0, 0.0]))  # (0,0), (1,0), (0,1)
    blue = ((0.2 + 0.055) / 1.055) ** 2.4  # files store sRGB; glTF's COLOR_0 is linear (Blender, three.js decode)
    np.testing.assert_allclose(primitive.attributes["COLOR_0"][order][:, :3], [[1, 0, 0], [0, 1, 0], [0, 0, blue]],
                               atol=1 / 255 * blue)


def test_a_mid_grey_vertex_colour_renders_mid_grey(tmp_path, renderer):
    """128 in the file is sRGB 128 on screen (it rendered 156 when taken as linear): an unlit triangle
    of vertex colour 128 drawn into an sRGB target comes back as 128."""
    from demoengine.demos.content import looking_at
    from demoengine.render import View
    from demoengine.scene import Camera, Material
    ply = COLOR_PLY.replace("255 0 0", "128 128 128").replace("0 255 0", "128 128 128").replace("0 0 51", "128 128 128")
    scene = import_scene(write(tmp_path, "grey.ply", ply))
    (node,) = [n for n in scene.nodes if n.mesh is not None]
    node.mesh.primitives[0].material = Material("unlit", {"color": (1.0, 1.0, 1.0, 1.0)})
    camera = scene.add(looking_at("camera", (0.3, 0.3, 2.0), (0.3, 0.3, 0.0), camera=Camera(fov_y=0.3)))
    image = renderer.render_image(View(scene, camera, msaa=0), (32, 32))
    assert abs(int(image[16, 16, 0]) - 128) <= 1 and image[16, 16, :3].std() < 1


def test_uvs_without_a_material_get_no_placeholder_material(tmp_path):
    obj = write(tmp_path, "uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    (node,) = import_scene(obj).nodes
    primitive = node.mesh.primitives[0]
    assert "TEXCOORD_0" in primitive.attributes and primitive.material is None
    write(tmp_path, "grey.mtl", "newmtl grey\nKd 0.4 0.4 0.4\n")
    named = write(tmp_path, "named.obj", "mtllib grey.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                       "usemtl grey\nf 1/1 2/2 3/3\n")
    (node,) = import_scene(named).nodes
    assert node.mesh.primitives[0].material.name == "grey"  # a material the file has is kept


def test_vertices_alone_become_points_and_files_without_vertices_are_refused(tmp_path, capsys):
    from demoengine.cli import main
    (node,) = import_scene(write(tmp_path, "cloud.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")).nodes
    points = node.mesh.primitives[0]
    assert points.mode == "points" and points.vertex_count == 3 and points.indices is None
    for name, data in (("junk.obj", b"not a model \x00\x01\x02\n"), ("empty.obj", b""), ("empty.stl", b""),
                       ("empty.ply", b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n")):
        source = write(tmp_path, name, data)
        with pytest.raises(AssetError, match="holds no vertices"):
            import_scene(source)
        assert main(["convert", str(source), str(tmp_path / "out.glb")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("demoengine: error:") and "Traceback" not in err
    assert not (tmp_path / "out.glb").exists()


def test_a_texture_the_mtl_names_but_that_is_missing_is_warned_about(tmp_path, capsys):
    from demoengine.cli import main
    from demoengine.io.extensions import AssetWarning
    write(tmp_path, "red.mtl", "newmtl red\nKd 1 0 0\nmap_Kd bricks.png\n")
    obj = write(tmp_path, "wall.obj", "mtllib red.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                      "usemtl red\nf 1/1 2/2 3/3\n")
    with pytest.warns(AssetWarning, match="bricks.png"):
        (node,) = import_scene(obj).nodes
    assert node.mesh.primitives[0].material.textures == {}
    assert main(["convert", str(obj), str(tmp_path / "wall.glb")]) == 0
    (line,) = [x for x in capsys.readouterr().err.splitlines() if x]
    assert line.startswith("demoengine: warning:") and "bricks.png" in line


def test_meshes_without_normals_get_smooth_ones(tmp_path):
    """A tent of two triangles sharing an edge and no normals in the file: the shared vertices take the
    area-weighted mean of the two faces' normals, the others their face's."""
    obj = write(tmp_path, "tent.obj", "v 0 0 0\nv 0 0 1\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 2 1 4\n")
    (node,) = import_scene(obj).nodes
    normals = node.mesh.primitives[0].attributes["NORMAL"]
    positions = node.mesh.primitives[0].attributes["POSITION"]
    ridge = np.flatnonzero(positions[:, 0] == 0)
    np.testing.assert_allclose(normals[ridge], [[0, 1, 0]] * 2, atol=1e-6)
    side = np.flatnonzero(positions[:, 0] == 1)
    np.testing.assert_allclose(np.abs(normals[side]), [[np.sqrt(0.5), np.sqrt(0.5), 0]], atol=1e-6)


def test_scale_and_up_axis_place_the_converted_model(tmp_path, capsys):
    """A Z-up file in centimetres: its +Z tip 100 cm up ends 1 m up along glTF's +Y."""
    from demoengine.cli import main
    obj = write(tmp_path, "spire.obj", "v 0 0 0\nv 10 0 0\nv 0 0 100\nf 1 2 3\n")
    out = tmp_path / "spire.glb"
    assert main(["convert", str(obj), str(out), "--scale", "0.01", "--up", "z"]) == 0
    scene = io.load(out)
    (node,) = [n for n in scene.nodes if n.mesh is not None]
    world = scene.world_matrix(node)
    points = node.mesh.primitives[0].attributes["POSITION"] @ world[:3, :3].T + world[:3, 3]
    np.testing.assert_allclose(np.sort(points, axis=0)[-1], [0.1, 1.0, 0.0], atol=1e-6)
    assert points[:, 2].min() == pytest.approx(0.0, abs=1e-6)
    for bad in (["--scale", "0"], ["--scale", "-1"], ["--up", "x"]):
        with pytest.raises(SystemExit) as stopped:
            main(["convert", str(obj), str(out), *bad])
        assert stopped.value.code == 2
