"""USD in and out (io/usd_read.py, io/usd_write.py, the usd extra): meshes, subdivision surfaces with
their creases, corners and boundary rule, materials, cameras and lights survive glb -> usda -> glb and
usda -> glb -> usda field by field; a subdivision surface read from USD subdivides as the same control
mesh built directly; the stage's units and up axis become a root transform; what USD cannot give
the engine, and broken or hostile files, are said with the prim path."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("pxr", reason="the usd extra (usd-core) is not installed")

from pxr import Gf, Usd, UsdGeom, UsdLux, Vt  # noqa: E402

from demoengine import io  # noqa: E402
from demoengine.errors import AssetError, ConfigError  # noqa: E402
from demoengine.geometry.subdivision import refine_uniform  # noqa: E402
from demoengine.render.subdivision import control_mesh  # noqa: E402
from demoengine.scene import (Camera, Light, Material, Mesh, Node, Primitive, Scene, SubdivisionSurface,  # noqa: E402
                              Texture, TextureRef, TextureSampler)
from hostile import usd_quad, write_usd_crease_past_the_points  # noqa: E402 (bench/hostile.py's cases)
from test_patches_gpu import open_sheet_arrays  # noqa: E402
from test_subdivision import prism_arrays  # noqa: E402


class prism:
    """A closed n-sided prism's face counts, face indices and positions."""

    def __init__(self, n: int):
        self.face_counts, self.face_indices, self.positions = prism_arrays(n)


class sheet:
    """An open 5 x 5 sheet's face counts, face indices and positions (corners of one face)."""

    def __init__(self):
        self.face_counts, self.face_indices, self.positions = open_sheet_arrays()


def creased_prism() -> Primitive:
    """A hexagonal prism's control mesh with creased and semi-sharp edges, a corner, vertex UVs."""
    shape = prism(6)
    surface = SubdivisionSurface(shape.face_counts, shape.face_indices, [(0, 1), (1, 2), (6, 7)], [2.0, 10.0, 0.5],
                                 [3], [4.0], boundary="edge_and_corner", level=2)
    uv = np.column_stack([np.linspace(0, 1, 12), np.linspace(1, 0, 12)]).astype(np.float32)
    return Primitive({"POSITION": shape.positions.astype(np.float32), "TEXCOORD_0": uv}, surface.triangulate(),
                     subdivision=surface, material=Material("pbr", {"base_color": (0.2, 0.4, 0.6, 1.0),
                                                                    "metallic": 0.3, "roughness": 0.7}, name="blue"))


def content() -> Scene:
    checker = np.zeros((8, 8, 4), np.uint8)
    checker[::2, ::2] = 255
    checker[..., 3] = 255
    tiles = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 0.5},
                     {"base_color_map": TextureRef(Texture(checker))}, name="tiles")
    from demoengine.geometry import primitives
    box = primitives.box((1.0, 2.0, 3.0))
    boxed = Primitive({"POSITION": box.positions, "NORMAL": box.normals, "TEXCOORD_0": box.texcoords}, box.indices,
                      material=tiles, name="box")
    lens = Camera(fov_y=math.radians(40.0), aspect=1.5, near=0.1, far=200.0, f_number=2.0, focus_distance=3.5,
                  name="lens")
    return Scene([Node("box", mesh=Mesh([boxed]), translation=(1.0, 2.0, 3.0)),
                  Node("prism", mesh=Mesh([creased_prism()]), rotation=(0.0, 0.38268343, 0.0, 0.92387953)),
                  Node("camera", camera=lens, translation=(0.0, 1.0, 6.0)),
                  Node("sun", light=Light("directional", intensity=3.0, color=(1.0, 0.9, 0.8), name="sun")),
                  Node("spot", light=Light("spot", intensity=50.0, outer_cone_angle=0.6, inner_cone_angle=0.3,
                                           name="spot"), translation=(0.0, 3.0, 0.0))], name="content")


def found(scene: Scene, name: str) -> Node:
    return next(n for n in scene.nodes if n.name == name)


def assert_same(a: Scene, b: Scene) -> None:
    """What both formats hold, field by field."""
    for name in ("box", "prism", "camera", "sun", "spot"):
        np.testing.assert_allclose(found(a, name).world_matrix, found(b, name).world_matrix, atol=1e-6)
    for name in ("box", "prism"):
        pa, pb = found(a, name).mesh.primitives[0], found(b, name).mesh.primitives[0]
        for attribute in ("POSITION", "TEXCOORD_0"):
            np.testing.assert_allclose(pa.attributes[attribute], pb.attributes[attribute], atol=1e-6)
        np.testing.assert_array_equal(pa.indices, pb.indices)
        assert pa.material.params["base_color"] == pytest.approx(pb.material.params["base_color"])
    sa, sb = found(a, "prism").mesh.primitives[0].subdivision, found(b, "prism").mesh.primitives[0].subdivision
    for field in ("face_counts", "face_indices", "edge_creases", "edge_sharpness", "vertex_creases",
                  "vertex_sharpness"):
        np.testing.assert_array_equal(getattr(sa, field), getattr(sb, field))
    assert (sa.boundary, sa.adaptive, sa.level) == (sb.boundary, sb.adaptive, sb.level)
    ca, cb = found(a, "camera").camera, found(b, "camera").camera
    assert ca.name == cb.name == "lens"  # a camera's, light's and material's own names are kept
    assert pa.material.name == pb.material.name
    for field in ("fov_y", "aspect", "near", "far", "f_number", "focus_distance", "focal_length"):
        assert getattr(ca, field) == pytest.approx(getattr(cb, field), rel=1e-6), field
    for name in ("sun", "spot"):
        la, lb = found(a, name).light, found(b, name).light
        assert (la.kind, la.intensity, la.name) == (lb.kind, pytest.approx(lb.intensity), lb.name)
        assert la.outer_cone_angle == pytest.approx(lb.outer_cone_angle, abs=1e-6)
        assert la.inner_cone_angle == pytest.approx(lb.inner_cone_angle, abs=1e-6)


def test_glb_to_usda_to_glb_keeps_what_both_hold(tmp_path):
    original = content()
    io.save(original, tmp_path / "a.glb")
    io.save(io.load(tmp_path / "a.glb"), tmp_path / "b.usda")
    assert_valid_usd(tmp_path / "b.usda")
    again = io.load(io.save(io.load(tmp_path / "b.usda"), tmp_path / "c.glb"))
    assert_same(io.load(tmp_path / "a.glb"), again)
    assert np.asarray(found(again, "box").mesh.primitives[0].material.textures["base_color_map"].texture.image)[
        0, 0, 0] == 255  # the texture went out as a PNG beside the .usda and came back


def test_usda_to_glb_to_usda_keeps_what_both_hold(tmp_path):
    io.save(content(), tmp_path / "a.usda")
    first = io.load(tmp_path / "a.usda")
    io.save(first, tmp_path / "b.glb")
    io.save(io.load(tmp_path / "b.glb"), tmp_path / "c.usda")
    assert_same(first, io.load(tmp_path / "c.usda"))


@pytest.mark.parametrize("rule", ["edgeOnly", "edgeAndCorner"])
def test_a_subdivision_surface_from_usd_subdivides_as_the_control_mesh_built_directly(tmp_path, rule):
    """The USD API's own mesh (an open sheet with corners, where the boundary rule matters; a crease as
    a chain of three vertices, a sharpness a crease; corners), against the same control mesh built
    directly, and against the sheet without its creases and with the other boundary rule."""
    shape = sheet()
    stage = Usd.Stage.CreateNew(str(tmp_path / "made_with_usd.usda"))
    mesh = UsdGeom.Mesh.Define(stage, "/prism")
    mesh.CreatePointsAttr([Gf.Vec3f(*p) for p in shape.positions])
    mesh.CreateFaceVertexCountsAttr(shape.face_counts.tolist())
    mesh.CreateFaceVertexIndicesAttr(shape.face_indices.tolist())
    mesh.CreateCreaseIndicesAttr([7, 8, 9, 20, 21])
    mesh.CreateCreaseLengthsAttr([3, 2])
    mesh.CreateCreaseSharpnessesAttr([2.5, 10.0])
    mesh.CreateCornerIndicesAttr([14, 28])
    mesh.CreateCornerSharpnessesAttr([1.5, 3.0])
    mesh.CreateInterpolateBoundaryAttr(rule)
    stage.Save()
    primitive = found(io.load(tmp_path / "made_with_usd.usda"), "prism").mesh.primitives[0]
    direct = SubdivisionSurface(shape.face_counts, shape.face_indices, [(7, 8), (8, 9), (20, 21)], [2.5, 2.5, 10.0],
                                [14, 28], [1.5, 3.0], boundary={"edgeOnly": "edge_only",
                                                                "edgeAndCorner": "edge_and_corner"}[rule])
    built = Primitive({"POSITION": shape.positions.astype(np.float32)}, direct.triangulate(), subdivision=direct)
    ours, theirs = (refine_uniform(control_mesh(p), 3).positions for p in (primitive, built))
    assert np.abs(ours - theirs).max() <= 1e-9

    def refined(**surface):
        plain = SubdivisionSurface(shape.face_counts, shape.face_indices, **surface)
        return refine_uniform(control_mesh(Primitive({"POSITION": shape.positions.astype(np.float32)},
                                                     plain.triangulate(), subdivision=plain)), 3).positions
    assert np.abs(ours - refined(boundary=direct.boundary)).max() > 1e-3  # the creases and corners count
    other = "edge_only" if direct.boundary == "edge_and_corner" else "edge_and_corner"
    assert np.abs(ours - refined(edge_creases=direct.edge_creases, edge_sharpness=direct.edge_sharpness,
                                 vertex_creases=direct.vertex_creases, vertex_sharpness=direct.vertex_sharpness,
                                 boundary=other)).max() > 1e-3  # and so does the boundary rule


def test_stage_units_and_up_axis_become_a_root_transform(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "z_up_cm.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    xform = UsdGeom.Xform.Define(stage, "/marker")
    xform.AddTranslateOp().Set(Gf.Vec3d(0.0, 0.0, 100.0))  # a metre up, in centimetres, +Z up
    stage.Save()
    marker = found(io.load(tmp_path / "z_up_cm.usda"), "marker")
    np.testing.assert_allclose(marker.world_matrix[:3, 3], (0.0, 1.0, 0.0), atol=1e-6)


def test_what_usd_cannot_give_the_engine_is_said_with_the_prim_path(tmp_path):
    stage = Usd.Stage.CreateNew(str(tmp_path / "odd.usda"))
    mesh = UsdGeom.Mesh.Define(stage, "/odd")
    mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0)])
    mesh.CreateFaceVertexCountsAttr([4, 4])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3, 1, 4, 5, 2])
    mesh.CreateHoleIndicesAttr([1])
    mesh.CreateInterpolateBoundaryAttr("none")
    UsdLux.RectLight.Define(stage, "/panel")
    cache = UsdGeom.Mesh.Define(stage, "/cache")  # a vertex cache: points only at two times
    cache.CreateFaceVertexCountsAttr([3])
    cache.CreateFaceVertexIndicesAttr([0, 1, 2])
    for code, lift in ((0, 0.0), (10, 1.0)):
        cache.CreatePointsAttr().Set([(0, lift, 0), (1, lift, 0), (0, lift + 1, 0)], code)
    stage.Save()
    with pytest.warns(io.AssetWarning) as caught:
        scene = io.load(tmp_path / "odd.usda")
    said = " ".join(str(w.message) for w in caught)
    assert "/odd" in said and "hole" in said and "interpolateBoundary none" in said and "/panel" in said
    assert "/cache: its points have 2 time samples" in said
    np.testing.assert_allclose(found(scene, "cache").mesh.primitives[0].attributes["POSITION"][:, 1], [0, 0, 1])
    assert found(scene, "odd").mesh.primitives[0].subdivision.face_counts.tolist() == [4]  # the hole left out


def test_broken_and_hostile_files_are_refused_with_where(tmp_path):
    """Damaged files, faces past their points and composition cycles are AssetErrors with the prim path;
    a reference to an asset USD cannot open (a missing file, a MaterialX document usd-core has no plugin
    for) is said and left out, the rest of the stage read, as Pixar's library draws it."""
    broken = tmp_path / "broken.usda"
    broken.write_text("#usda 1.0\ndef Mesh \"m\" {\n  point3f[] points = [(0, 0\n")
    with pytest.raises(AssetError, match="USD cannot open it"):
        io.load(broken)
    truncated = tmp_path / "truncated.usdc"
    io.save(content(), tmp_path / "whole.usdc")
    truncated.write_bytes((tmp_path / "whole.usdc").read_bytes()[:200])
    with pytest.raises(AssetError):
        io.load(truncated)
    stage = Usd.Stage.CreateNew(str(tmp_path / "bad_faces.usda"))
    mesh = UsdGeom.Mesh.Define(stage, "/bad")
    mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0)])
    mesh.CreateFaceVertexCountsAttr([3])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 7])
    stage.Save()
    with pytest.raises(AssetError, match="do not fit together") as caught:
        io.load(tmp_path / "bad_faces.usda")
    assert "/bad" in str(caught.value)
    stage = Usd.Stage.CreateNew(str(tmp_path / "missing.usda"))
    stage.DefinePrim("/thing").GetReferences().AddReference("./nowhere.usda", "/x")
    UsdGeom.Cube.Define(stage, "/kept")
    stage.Save()
    (tmp_path / "look.mtlx").write_text('<?xml version="1.0"?><materialx version="1.38"></materialx>')
    stage.DefinePrim("/look").GetReferences().AddReference("./look.mtlx", "/MaterialX/Materials/red")
    stage.Save()
    with pytest.warns(io.AssetWarning) as said:  # as Pixar's library, the rest of the stage is drawn
        scene = io.load(tmp_path / "missing.usda")
    left_out = [str(w.message) for w in said if "is left out: Could not open asset" in str(w.message)]
    assert any("/thing" in m and "nowhere.usda" in m for m in left_out) and any("look.mtlx" in m for m in left_out)
    assert found(scene, "kept").mesh is not None
    for a, b in (("cycle_a", "cycle_b"), ("cycle_b", "cycle_a")):
        stage = Usd.Stage.CreateNew(str(tmp_path / f"{a}.usda"))
        stage.DefinePrim(f"/{a}").GetReferences().AddReference(f"./{b}.usda", f"/{b}")
        stage.Save()
    with pytest.raises(AssetError, match="does not compose: Cycle detected") as caught:
        io.load(tmp_path / "cycle_a.usda")
    assert "/cycle_a" in str(caught.value)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (tmp_path / "shared.usda").write_text('#usda 1.0\ndef Xform "thing" {}\n')
    stage = Usd.Stage.CreateNew(str(outside / "refers.usda"))
    stage.DefinePrim("/thing").GetReferences().AddReference("../shared.usda", "/thing")
    stage.Save()
    with pytest.raises(AssetError, match="outside the asset's folder"):
        io.load(outside / "refers.usda")
    assert found(io.read_asset(outside / "refers.usda", io.LoadOptions(allow_outside=True)).scene, "thing")
    with pytest.raises(AssetError, match="more than 100 bytes"):
        io.read_asset(tmp_path / "bad_faces.usda", io.LoadOptions(max_bytes=100))


def test_the_convert_command_goes_both_ways_and_render_draws_a_usd_file(tmp_path):
    from demoengine.cli import main
    io.save(content(), tmp_path / "scene.glb")
    assert main(["convert", str(tmp_path / "scene.glb"), str(tmp_path / "scene.usdz")]) == 0
    assert main(["convert", str(tmp_path / "scene.usdz"), str(tmp_path / "back.glb")]) == 0
    assert_same(io.load(tmp_path / "scene.glb"), io.load(tmp_path / "back.glb"))
    out = tmp_path / "usd.png"
    assert main(["render", str(tmp_path / "scene.usdz"), "--camera", "camera", "--size", "64x48", "--msaa", "0",
                 "-o", str(out)]) == 0
    assert out.stat().st_size > 0


def skinned_column(path, method: str = "classicLinear") -> tuple:
    """A column of 9 rings made with the USD API, skinned (by UsdSkel's ``method``) to a hip and a knee
    (weights blending around the knee, three influences a point, the third weightless), the knee bending
    60 degrees over a second (time codes 0 and 24 at 24 a second); returns the saved stage, its SkelRoot,
    Skeleton and Mesh."""
    from pxr import UsdSkel
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(24)
    root = UsdSkel.Root.Define(stage, "/figure")
    skeleton = UsdSkel.Skeleton.Define(stage, "/figure/skeleton")
    skeleton.CreateJointsAttr(["hip", "hip/knee"])
    hip, knee = Gf.Matrix4d(1.0), Gf.Matrix4d(1.0).SetTranslate(Gf.Vec3d(0.0, 1.0, 0.0))
    skeleton.CreateBindTransformsAttr([hip, knee])
    skeleton.CreateRestTransformsAttr([hip, knee])
    rings = np.linspace(0.0, 2.0, 9)
    angles = np.arange(4) * np.pi / 2
    points = [(0.2 * np.cos(a), y, 0.2 * np.sin(a)) for y in rings for a in angles]
    mesh = UsdGeom.Mesh.Define(stage, "/figure/column")
    mesh.CreatePointsAttr(points)
    faces = [[r * 4 + k, r * 4 + (k + 1) % 4, (r + 1) * 4 + (k + 1) % 4, (r + 1) * 4 + k] for r in range(8)
             for k in range(4)]
    mesh.CreateFaceVertexCountsAttr([4] * len(faces))
    mesh.CreateFaceVertexIndicesAttr([i for f in faces for i in f])
    mesh.CreateSubdivisionSchemeAttr("none")
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    if method != "classicLinear":
        binding.CreateSkinningMethodAttr(method)
    upper = np.clip((np.array([p[1] for p in points]) - 0.75) / 0.5, 0.0, 1.0)
    binding.CreateJointIndicesPrimvar(False, 3).Set([j for u in upper for j in (0, 1, 0)])
    binding.CreateJointWeightsPrimvar(False, 3).Set([w for u in upper for w in (1.0 - u, u, 0.0)])
    animation = UsdSkel.Animation.Define(stage, "/figure/skeleton/bend")
    animation.CreateJointsAttr(["hip", "hip/knee"])
    animation.CreateTranslationsAttr().Set([Gf.Vec3f(0, 0, 0), Gf.Vec3f(0, 1, 0)], 0)
    animation.CreateScalesAttr().Set([Gf.Vec3h(1, 1, 1), Gf.Vec3h(1, 1, 1)], 0)
    for code, degrees in ((0, 0.0), (24, 60.0)):
        bend = Gf.Rotation(Gf.Vec3d(1, 0, 0), degrees).GetQuat()
        animation.CreateRotationsAttr().Set([Gf.Quatf(1, 0, 0, 0), Gf.Quatf(bend)], code)
    UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets([animation.GetPath()])
    bulge = UsdSkel.BlendShape.Define(stage, "/figure/column/bulge")  # the top ring pushed out
    top = np.arange(32, 36)
    bulge.CreateOffsetsAttr([Gf.Vec3f(0.15 * np.cos(a), 0.05, 0.15 * np.sin(a)) for a in angles])
    bulge.CreatePointIndicesAttr(top.tolist())
    binding.CreateBlendShapesAttr(["bulge"])
    binding.CreateBlendShapeTargetsRel().SetTargets([bulge.GetPath()])
    animation.CreateBlendShapesAttr(["bulge"])
    animation.CreateBlendShapeWeightsAttr().Set([0.0], 0)
    animation.CreateBlendShapeWeightsAttr().Set([1.0], 24)
    stage.GetRootLayer().Save()
    return stage, root, skeleton, mesh


@pytest.mark.parametrize("method", ["classicLinear", "dualQuaternion"])
def test_a_skinned_and_blendshaped_usd_character_is_drawn_as_usd_deforms_it(device, tmp_path, method):
    """The GPU's morphed and skinned vertices of the loaded column, at two times, against its blend
    shape applied in NumPy (rest + weight x offsets) and then UsdSkel's own skinning, linear or by dual
    quaternions; the method is written back to USD and kept through a .glb."""
    from pxr import UsdSkel
    from demoengine.render import Renderer
    stage, root, skeleton, mesh = skinned_column(tmp_path / "column.usda", method)
    scene = io.load(tmp_path / "column.usda")
    column = found(scene, "column")
    assert column.skin is not None and [j.name for j in column.skin.joints] == ["hip", "knee"]
    ours = {"classicLinear": "linear", "dualQuaternion": "dual_quaternion"}[method]
    assert column.skin.method == ours
    io.save(scene, tmp_path / "column.glb")
    assert found(io.load(tmp_path / "column.glb"), "column").skin.method == ours
    io.save(scene, tmp_path / "again.usda")
    written = Usd.Stage.Open(str(tmp_path / "again.usda"))
    bound = [UsdSkel.BindingAPI(p) for p in written.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert [b.GetSkinningMethodAttr().Get() for b in bound] == [method]
    assert scene.animations and scene.animations[0].duration == pytest.approx(1.0)
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    skel_query, skinning = cache.GetSkelQuery(skeleton), cache.GetSkinningQuery(mesh.GetPrim())
    renderer = Renderer(device)
    try:
        offsets = np.zeros((36, 3))
        offsets[32:] = np.array(UsdSkel.BlendShape(stage.GetPrimAtPath("/figure/column/bulge")).GetOffsetsAttr().Get())
        assert column.mesh.target_names == ["bulge"] and len(column.mesh.primitives[0].targets) == 1
        for seconds in (0.0, 0.75):
            scene.animations[0].apply(seconds)
            ours = renderer.deformed_vertices(column)["POSITION"]
            morphed = np.array(mesh.GetPointsAttr().Get(), np.float64) + seconds * offsets  # the weight is t / 1 s
            points = Vt.Vec3fArray([Gf.Vec3f(*p) for p in morphed])
            skinning.ComputeSkinnedPoints(skel_query.ComputeSkinningTransforms(seconds * 24), points, seconds * 24)
            np.testing.assert_allclose(ours, np.array(points), atol=1e-4)
        assert np.abs(ours[-1] - np.array(mesh.GetPointsAttr().Get()[-1])).max() > 0.3  # the top did bend
    finally:
        renderer.release()


PIPE_LOAD = """
import sys
from demoengine import io
from demoengine.errors import AssetError
try:
    io.read_asset(sys.argv[1], io.LoadOptions(allow_outside=sys.argv[2] == "trusted"))
except AssetError as exc:
    print(exc)
"""


@pytest.mark.parametrize("where,role,trusted", [("inside", "sublayer", False), ("outside", "sublayer", True),
                                                ("inside", "reference", False), ("inside", "texture", False),
                                                ("outside", "texture", True)])
def test_a_pipe_as_a_layer_or_a_texture_is_refused_before_anything_reads_it(tmp_path, where, role, trusted):
    """Pixar's library reads every layer to its end when it opens a stage, and a texture when asked: a
    FIFO there blocked forever (inside the asset's folder or, trusted, outside it). Each is now refused
    before it is opened (run in a child process, so a regression times out instead of hanging)."""
    import os
    import subprocess
    import sys
    folder = tmp_path / "asset"
    folder.mkdir()
    pipe = (folder if where == "inside" else tmp_path) / "pipe.usda"
    if role == "texture":
        pipe = pipe.with_suffix(".png")
    os.mkfifo(pipe)
    named = os.path.relpath(pipe, folder)
    body = {"sublayer": f'#usda 1.0\n(\n    subLayers = [@{named}@]\n)\n',
            "reference": f'#usda 1.0\ndef Xform "a" (references = @{named}@</r>) {{}}\n',
            "texture": '#usda 1.0\ndef Material "m" {\n  token outputs:surface.connect = </m/pbr.outputs:surface>\n'
                       '  def Shader "pbr" {\n    uniform token info:id = "UsdPreviewSurface"\n'
                       '    color3f inputs:diffuseColor.connect = </m/tex.outputs:rgb>\n    token outputs:surface\n  }\n'
                       f'  def Shader "tex" {{\n    uniform token info:id = "UsdUVTexture"\n    asset inputs:file = @{named}@\n'
                       '    float3 outputs:rgb\n  }\n}\n'
                       'def Mesh "quad" (prepend apiSchemas = ["MaterialBindingAPI"]) {\n'
                       '  int[] faceVertexCounts = [4]\n  int[] faceVertexIndices = [0, 1, 2, 3]\n'
                       '  point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]\n'
                       '  rel material:binding = </m>\n}\n'}[role]
    (folder / "root.usda").write_text(body)
    result = subprocess.run([sys.executable, "-c", PIPE_LOAD, str(folder / "root.usda"),
                             "trusted" if trusted else "plain"], capture_output=True, text=True, timeout=60)
    assert "is not a regular file" in result.stdout, result.stdout + result.stderr


def test_siblings_of_one_name_are_numbered_in_order(tmp_path):
    """The writer numbers siblings that share a name from the last number it gave (it tried every
    number from 1 again for each: 2,000 siblings took 47 s, 8,000 over 300 s)."""
    scene = Scene([Node("root", children=[Node("") for _ in range(300)] + [Node("leg") for _ in range(3)]
                        + [Node("leg_1")])])
    io.save(scene, tmp_path / "siblings.usda")
    stage = Usd.Stage.Open(str(tmp_path / "siblings.usda"))
    names = [p.GetName() for p in stage.GetPrimAtPath("/siblings/root").GetChildren()]
    assert names[:300] == ["node"] + [f"node_{k}" for k in range(1, 300)]
    assert names[300:] == ["leg", "leg_1", "leg_2", "leg_1_1"]


def test_what_usd_holds_wrongly_is_refused_at_load_with_its_prim(tmp_path):
    """A crease naming a point the mesh has not (it was written into a .glb that would not load), a
    point that is NaN (convert raised Python's ValueError), a transform or a light's intensity whose
    sample is NaN (NaN compares as no change, so the whole motion went without a word)."""
    def quad(name):
        return usd_quad(tmp_path / f"{name}.usda")
    write_usd_crease_past_the_points(tmp_path / "crease.usda")
    stage, mesh = quad("nan_points")
    mesh.GetPointsAttr().Set([(0, 0, 0), (math.nan, 0, 0), (1, 1, 0), (0, 1, 0)])
    stage.Save()
    stage, _ = quad("nan_move")
    op = UsdGeom.Xform.Define(stage, "/x").AddTranslateOp()
    for t, x in ((0, 0.0), (12, math.nan), (24, 2.0)):
        op.Set(Gf.Vec3d(x, 0, 0), t)
    stage.Save()
    stage, _ = quad("nan_light")
    intensity = UsdLux.SphereLight.Define(stage, "/lamp").CreateIntensityAttr()
    for t, value in ((0, 1.0), (12, math.nan), (24, 2.0)):
        intensity.Set(value, t)
    stage.Save()
    for name, words, where in (("crease", "creased edges name vertex 99, of 4", "/m"),
                               ("nan_points", "point 1 of 4 is not finite", "/m"),
                               ("nan_move", "its transform at time code 12 is not finite", "/x"),
                               ("nan_light", "keyframe values must be finite", "/lamp")):
        with pytest.raises(AssetError, match=words) as refused:
            io.load(tmp_path / f"{name}.usda")
        assert where in str(refused.value), name


def test_usds_own_diagnostics_are_not_printed_before_the_engines_one_message(tmp_path):
    """Pixar's library printed "Warning: in _ReportErrors at line 3326 of stage.cpp -- ..." to stderr
    before the engine's own error; its diagnostics are trapped, so the error is the one message."""
    import subprocess
    import sys
    (tmp_path / "part.usda").write_text('#usda 1.0\ndef Xform "r" {}\n')  # no defaultPrim to reference
    (tmp_path / "whole.usda").write_text('#usda 1.0\ndef Xform "a" (references = @./part.usda@) {}\n')
    result = subprocess.run([sys.executable, "-m", "demoengine", "info", str(tmp_path / "whole.usda")],
                            capture_output=True, text=True, timeout=120)
    lines = result.stderr.splitlines()
    assert result.returncode == 2 and len(lines) == 2, result.stderr
    assert lines[0].startswith("demoengine: error:") and "Unresolved reference" in lines[0]
    assert lines[1].startswith("  hint:")


def test_a_small_crate_file_declaring_many_faces_is_refused_before_copies_are_made(tmp_path):
    """A .usdc compresses a face list of one repeated value to almost nothing: 500,000 faces in a few
    kilobytes. The budget is charged from the library's array lengths, before NumPy copies them (a
    393 KB file of 50 M triangles took 3.5 GB for `info`): refused, having allocated little."""
    import tracemalloc
    stage = Usd.Stage.CreateNew(str(tmp_path / "many.usdc"))
    mesh = UsdGeom.Mesh.Define(stage, "/m")
    mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray(500_000, 3))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(1_500_000, 0))
    stage.Save()
    assert (tmp_path / "many.usdc").stat().st_size < 100_000
    tracemalloc.start()
    try:
        with pytest.raises(AssetError, match="more than 1000000 bytes"):
            io.read_asset(tmp_path / "many.usdc", io.LoadOptions(max_bytes=1_000_000))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4_000_000  # NumPy's int64 copies alone would be 16 MB


def test_a_stage_starting_late_in_centimetres_with_an_exposed_animated_light(tmp_path):
    """Time code 10 is the stage's start (0 s at 24 codes a second); in centimetres a 50-tenths focal
    length is 50 mm and a 24-tenths aperture 24 mm; a light's intensity samples scale by 2^exposure
    (the mistakes: seconds counted from code 0, the lens in scene units, the exposure dropped)."""
    stage = Usd.Stage.CreateNew(str(tmp_path / "late.usda"))
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(10)
    stage.SetEndTimeCode(34)
    camera = UsdGeom.Camera.Define(stage, "/lens")
    camera.CreateFocalLengthAttr(50.0)
    camera.CreateVerticalApertureAttr(24.0)
    camera.CreateHorizontalApertureAttr(36.0)
    lamp = UsdLux.SphereLight.Define(stage, "/lamp")
    lamp.CreateExposureAttr(1.0)
    intensity = lamp.CreateIntensityAttr()
    intensity.Set(2.0, 10)
    intensity.Set(6.0, 34)
    stage.Save()
    scene = io.load(tmp_path / "late.usda")
    lens = next(n for n in scene.nodes if n.camera is not None).camera
    assert lens.focal_length == pytest.approx(0.050, rel=1e-6)
    assert lens.fov_y == pytest.approx(2 * math.atan(12.0 / 50.0), rel=1e-6)
    light = next(n for n in scene.nodes if n.light is not None).light
    (animation,) = scene.animations
    for seconds, expected in ((0.0, 4.0), (0.5, 8.0), (1.0, 12.0)):
        animation.apply(seconds)
        assert light.intensity == pytest.approx(expected), seconds


def test_info_names_the_format_and_the_tool_that_wrote_the_layer(tmp_path, capsys):
    """``demoengine info`` on a .usda says USD and what the layer's documentation names (the engine's
    writer: demoengine); a layer that names nothing is from an unknown tool (the mistake: "from usd")."""
    from demoengine.cli import main
    path = io.save(content(), tmp_path / "written.usda")
    assert main(["info", str(path)]) == 0
    assert capsys.readouterr().out.splitlines()[0] == f"{path}: USD from demoengine"
    stage = Usd.Stage.CreateNew(str(tmp_path / "bare.usda"))
    UsdGeom.Xform.Define(stage, "/empty")
    stage.GetRootLayer().Save()
    assert main(["info", str(tmp_path / "bare.usda")]) == 0
    assert capsys.readouterr().out.splitlines()[0].endswith("bare.usda: USD from an unknown tool")


def test_geom_subsets_draw_their_faces_in_their_materials(tmp_path):
    """A strip of three quads, the mesh bound to green, a materialBind subset of face 0 bound to red and one
    of face 2 to blue (as a vehicles kit binds its parts): three primitives over the same vertices, each
    the triangles of its faces in its material, face 1 left in the mesh's green (the mistake: every face
    drawn in the mesh's material, or none)."""
    from pxr import Sdf, UsdShade
    path = str(tmp_path / "kit.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)

    def material(name, colour):
        made = UsdShade.Material.Define(stage, f"/looks/{name}")
        shader = UsdShade.Shader.Define(stage, f"/looks/{name}/surface")
        shader.CreateIdAttr("UsdPreviewSurface")
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*colour))
        made.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        return made
    mesh = UsdGeom.Mesh.Define(stage, "/strip")
    mesh.GetPointsAttr().Set([(x, y, 0) for x in range(4) for y in (0, 1)])
    mesh.GetFaceVertexCountsAttr().Set([4, 4, 4])
    mesh.GetFaceVertexIndicesAttr().Set([0, 2, 3, 1, 2, 4, 5, 3, 4, 6, 7, 5])
    mesh.GetSubdivisionSchemeAttr().Set("none")
    binding = UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim())
    binding.Bind(material("green", (0, 1, 0)))
    for name, face, colour in (("bumper", 0, (1, 0, 0)), ("door", 2, (0, 0, 1))):
        subset = binding.CreateMaterialBindSubset(name, Vt.IntArray([face]), UsdGeom.Tokens.face)
        UsdShade.MaterialBindingAPI.Apply(subset.GetPrim()).Bind(material(name, colour))
    stage.GetRootLayer().Save()
    primitives = next(n for n in io.load(path).nodes if n.mesh is not None).mesh.primitives
    by_colour = {tuple(np.round(p.material.params["base_color"][:3], 3)): p for p in primitives}
    assert set(by_colour) == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)}
    for colour, (low, high) in (((1.0, 0.0, 0.0), (0, 1)), ((0.0, 1.0, 0.0), (1, 2)), ((0.0, 0.0, 1.0), (2, 3))):
        primitive = by_colour[colour]
        corners = primitive.values("POSITION")[primitive.indices.reshape(-1)]
        assert primitive.triangle_count == 2 and corners[:, 0].min() == low and corners[:, 0].max() == high
    assert np.shares_memory(primitives[0].attributes["POSITION"], primitives[1].attributes["POSITION"])


def test_a_usd_catmull_clark_cube_is_drawn_as_its_limit_surface(device, tmp_path):
    """USD's default scheme on a plain cube cage (8 points, 6 quads), as Pixar's tutorials author it:
    read as an adaptive subdivision surface and drawn as the same cage built adaptive in the engine draws
    it, not as the faceted cage (whose silhouette reaches the cube's corners)."""
    from demoengine.geometry import primitives
    from demoengine.render import AmbientOptions, View
    from scenes import float_frame, placed
    corners = np.array([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], np.float64)
    quads = [0, 1, 3, 2, 4, 6, 7, 5, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3]
    stage = Usd.Stage.CreateNew(str(tmp_path / "cube.usda"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    mesh = UsdGeom.Mesh.Define(stage, "/cube")  # subdivisionScheme left at its fallback: catmullClark
    mesh.CreatePointsAttr([Gf.Vec3f(*p) for p in corners])
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr(quads)
    stage.Save()
    read = found(io.load(tmp_path / "cube.usda"), "cube").mesh.primitives[0]
    assert read.subdivision is not None and read.subdivision.adaptive

    def drawn(primitive) -> np.ndarray:
        camera = placed("camera", (1.6, 1.2, 2.2), (0.0, 0.0, 0.0), camera=Camera(fov_y=0.7))
        sun = placed("sun", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=2.0))
        scene = Scene([Node("cube", mesh=Mesh([primitive])), camera, sun])
        return float_frame(device, View(scene, camera, msaa=0, ambient=AmbientOptions((0.1,) * 3, (0.1,) * 3)),
                           (64, 64))

    def built(adaptive: bool) -> Primitive:
        surface = SubdivisionSurface([4] * 6, quads, boundary=read.subdivision.boundary, adaptive=adaptive)
        return Primitive({"POSITION": corners.astype(np.float32)}, surface.triangulate(), subdivision=surface,
                         material=read.material)
    image = drawn(read)
    np.testing.assert_allclose(image, drawn(built(True)), atol=1e-4)
    cage = drawn(built(False))
    assert ((cage.max(axis=2) > 0) & ~(image.max(axis=2) > 0)).sum() > 40  # the corners the cage reaches


def test_gprims_are_meshes_of_their_size_about_their_axis(tmp_path):
    """A Cube of size 3, a Sphere of radius 0.7, a Cylinder along X, a Cone along Y and a Capsule along its
    default Z (each at its attributes, the capsule's height between its hemispheres): each read as a
    mesh whose bounds are the box Pixar's library computes for the prim (ComputeExtentFromPlugins), in its
    bound material and constant displayColor (the mistake: dropped without a word)."""
    from pxr import Sdf, UsdShade
    path = str(tmp_path / "gprims.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.Cube.Define(stage, "/cube").CreateSizeAttr(3.0)
    UsdGeom.Sphere.Define(stage, "/ball").CreateRadiusAttr(0.7)
    cylinder = UsdGeom.Cylinder.Define(stage, "/rod")
    cylinder.CreateRadiusAttr(0.4), cylinder.CreateHeightAttr(2.0), cylinder.CreateAxisAttr("X")
    cone = UsdGeom.Cone.Define(stage, "/cone")
    cone.CreateRadiusAttr(0.5), cone.CreateHeightAttr(1.0), cone.CreateAxisAttr("Y")
    capsule = UsdGeom.Capsule.Define(stage, "/pill")
    capsule.CreateRadiusAttr(0.3), capsule.CreateHeightAttr(1.0)
    capsule.CreateDisplayColorAttr([(0.2, 0.4, 0.8)])
    look = UsdShade.Material.Define(stage, "/looks/red")
    shader = UsdShade.Shader.Define(stage, "/looks/red/surface")
    shader.CreateIdAttr("UsdPreviewSurface")
    shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(1, 0, 0))
    look.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
    UsdShade.MaterialBindingAPI.Apply(stage.GetPrimAtPath("/cube")).Bind(look)
    stage.GetRootLayer().Save()
    scene = io.load(path)
    pixar = Usd.Stage.Open(path)
    for name in ("cube", "ball", "rod", "cone", "pill"):
        primitive = found(scene, name).mesh.primitives[0]
        extent = np.array(UsdGeom.Boundable.ComputeExtentFromPlugins(
            UsdGeom.Boundable(pixar.GetPrimAtPath(f"/{name}")), Usd.TimeCode.Default()), np.float64)
        positions = primitive.values("POSITION")
        np.testing.assert_allclose([positions.min(axis=0), positions.max(axis=0)], extent, atol=1e-5, err_msg=name)
    assert found(scene, "cube").mesh.primitives[0].material.params["base_color"][:3] == pytest.approx((1, 0, 0))
    colours = found(scene, "pill").mesh.primitives[0].attributes["COLOR_0"]
    np.testing.assert_allclose(colours, np.broadcast_to([0.2, 0.4, 0.8], colours.shape), rtol=1e-6)


def test_purpose_sidedness_and_handedness_are_drawn_as_usd_means_them(tmp_path):
    """A stage with a render mesh and its proxy, a guide, a doubleSided quad and a leftHanded one: the
    render mesh is read (LoadOptions(purpose="proxy") reads the proxy instead), the guide never; the
    doubleSided quad's material is double-sided (and its copy is the quad's alone); the leftHanded quad's
    triangles wind so that its front faces where Pixar's computed normal points."""
    from demoengine.io import LoadOptions
    path = str(tmp_path / "purposes.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)

    def quad(at: str, x: float):
        mesh = UsdGeom.Mesh.Define(stage, at)
        mesh.CreatePointsAttr([(x, 0, 0), (x + 1, 0, 0), (x + 1, 1, 0), (x, 1, 0)])
        mesh.CreateFaceVertexCountsAttr([4])
        mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
        mesh.CreateSubdivisionSchemeAttr("none")
        return mesh
    quad("/render_body", 0).CreatePurposeAttr("render")
    quad("/proxy_body", 2).CreatePurposeAttr("proxy")
    quad("/guide", 4).CreatePurposeAttr("guide")
    quad("/card", 6).CreateDoubleSidedAttr(True)
    quad("/mirror", 8).CreateOrientationAttr("leftHanded")
    stage.GetRootLayer().Save()
    names = {n.name for n in io.load(path).nodes if n.mesh is not None}
    assert names == {"render_body", "card", "mirror"}
    assert {n.name for n in io.load(path, LoadOptions(purpose="proxy")).nodes if n.mesh is not None} == \
        {"proxy_body", "card", "mirror"}
    scene = io.load(path)
    assert found(scene, "card").mesh.primitives[0].material.double_sided
    assert found(scene, "render_body").mesh.primitives[0].material is None
    mirror = found(scene, "mirror").mesh.primitives[0]
    corners = mirror.values("POSITION")[mirror.indices.reshape(-1, 3)]
    facing = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    assert (facing[:, 2] < 0).all()  # leftHanded: counter-clockwise in its points' order is its back
    with pytest.raises(ConfigError):
        LoadOptions(purpose="guide")


def test_a_point_instancer_places_its_prototypes_as_usd_does(tmp_path):
    """A PointInstancer of a cube and a sphere prototype (the cube with a transform of its own), four
    instances with positions, orientations and scales, one hidden by invisibleIds: three instance nodes
    whose prototype geometry sits where Pixar's ComputeInstanceTransformsAtTime puts it (prototype
    transform included), instances of one prototype sharing its mesh; the prototypes not drawn by
    themselves (the mistake: the instancer dropped, or its prototypes drawn once at the origin)."""
    path = str(tmp_path / "scatter.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    instancer = UsdGeom.PointInstancer.Define(stage, "/scatter")
    instancer.AddTranslateOp().Set(Gf.Vec3d(0.0, 1.0, 0.0))
    cube = UsdGeom.Cube.Define(stage, "/scatter/protos/box")
    cube.CreateSizeAttr(0.2)
    cube.AddTranslateOp().Set(Gf.Vec3d(0.0, 0.1, 0.0))
    UsdGeom.Sphere.Define(stage, "/scatter/protos/ball").CreateRadiusAttr(0.1)
    instancer.CreatePrototypesRel().SetTargets(["/scatter/protos/box", "/scatter/protos/ball"])
    instancer.CreateProtoIndicesAttr([0, 1, 0, 1])
    instancer.CreatePositionsAttr([(0, 0, 0), (1, 0, 0), (2, 0, 0), (3, 0, 1)])
    turn = Gf.Rotation(Gf.Vec3d(0, 1, 0), 40.0).GetQuat()
    instancer.CreateOrientationsAttr([Gf.Quath(turn.GetReal(), Gf.Vec3h(turn.GetImaginary()))] * 4)
    instancer.CreateScalesAttr([(1, 1, 1), (2, 2, 2), (1, 3, 1), (1, 1, 1)])
    instancer.CreateInvisibleIdsAttr([2])
    stage.GetRootLayer().Save()
    scene = io.load(path)
    holder = found(scene, "scatter")
    instances = [n for n in holder.children if "instance" in n.name]
    assert [n.name for n in instances] == ["scatter instance 0", "scatter instance 1", "scatter instance 3"]
    drawn_alone = [n for n in scene.nodes if n.mesh is not None and not any("instance" in a.name for a in n.ancestors())]
    assert drawn_alone == []
    opened = Usd.Stage.Open(path)
    pixar = UsdGeom.PointInstancer(opened.GetPrimAtPath("/scatter"))
    expected = pixar.ComputeInstanceTransformsAtTime(Usd.TimeCode.Default(), Usd.TimeCode.Default(),
                                                     UsdGeom.PointInstancer.IncludeProtoXform,
                                                     UsdGeom.PointInstancer.IgnoreMask)
    world = np.array(pixar.ComputeLocalToWorldTransform(Usd.TimeCode.Default()), np.float64).T
    for node in instances:
        index = int(node.name.split()[-1])
        geometry = next(n for n in node.traverse() if n.mesh is not None)
        np.testing.assert_allclose(scene.world_matrix(geometry), world @ np.array(expected[index], np.float64).T,
                                   atol=1e-6)
    meshes = [next(n for n in node.traverse() if n.mesh is not None).mesh for node in instances]
    assert meshes[0] is not meshes[1] and meshes[1] is meshes[2]


def test_basis_curves_are_lines_along_their_basis(tmp_path):
    """BasisCurves as the hair and wire of real assets author them: a linear curve through its points; a
    two-segment bezier sampled on de Casteljau's curve (computed here); a pinned catmullRom through every
    one of its points, ends included; a periodic bspline square closed on itself about its centre: each a
    lines primitive (the mistake: dropped without a word)."""
    path = str(tmp_path / "curves.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)

    def curve(name, points, kind, basis="bezier", wrap="nonperiodic"):
        made = UsdGeom.BasisCurves.Define(stage, f"/{name}")
        made.CreatePointsAttr([Gf.Vec3f(*p) for p in points])
        made.CreateCurveVertexCountsAttr([len(points)])
        made.CreateTypeAttr(kind)
        made.CreateBasisAttr(basis)
        made.CreateWrapAttr(wrap)
        return np.array(points, np.float64)
    linear = curve("wire", [(0, 0, 0), (1, 0, 0), (1, 1, 0)], "linear")
    bezier = curve("arc", [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 2, 0), (2, 2, 0), (2, 3, 1), (3, 3, 1)], "cubic")
    pinned = curve("strand", [(0, 0, 0), (1, 0.5, 0), (2, 0, 0.5)], "cubic", "catmullRom", "pinned")
    square = curve("loop", [(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0)], "cubic", "bspline", "periodic")
    stage.GetRootLayer().Save()
    scene = io.load(path)

    def drawn(name):
        primitive = found(scene, name).mesh.primitives[0]
        assert primitive.mode == "lines"
        return primitive.values("POSITION").astype(np.float64), primitive.indices.reshape(-1, 2)
    points, pairs = drawn("wire")
    np.testing.assert_allclose(points, linear, atol=1e-6)
    assert pairs.tolist() == [[0, 1], [1, 2]]
    points, _ = drawn("arc")
    t = np.linspace(0, 1, 9)[:, None]

    def casteljau(p):
        while len(p) > 1:
            p = [(1 - t) * a + t * b for a, b in zip(p, p[1:])]
        return p[0]
    expected = np.r_[casteljau(list(bezier[:4])), casteljau(list(bezier[3:]))[1:]]
    np.testing.assert_allclose(points, expected, atol=1e-6)
    points, _ = drawn("strand")
    for control in pinned:
        assert np.linalg.norm(points - control, axis=1).min() < 1e-6
    points, _ = drawn("loop")
    np.testing.assert_allclose(points[0], points[-1], atol=1e-6)
    np.testing.assert_allclose(points[:-1].mean(axis=0), square.mean(axis=0), atol=1e-6)


def test_basis_curves_with_widths_are_ribbons_of_them(tmp_path, renderer):
    """Widths make camera-facing ribbons (geometry/hair.py's curve_ribbons, the hair's): a linear curve's
    vertex widths are its ribbon's at its points; a B-spline's go through its basis with the points (the
    basis written out here); varying ones run linearly from one segment's end to the next's; constant
    and uniform ones hold; widths of no count the curves have are said, and the curves drawn as lines;
    a .glb keeps the ribbons. Drawn face-on through an orthographic camera, a ribbon 0.5 wide covers that much of the frame."""
    from demoengine.render import View
    from demoengine.scene import Camera, Node
    path = str(tmp_path / "hair.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)

    def curve(name, points, counts, kind, basis, widths, interpolation):
        made = UsdGeom.BasisCurves.Define(stage, f"/{name}")
        made.CreatePointsAttr([Gf.Vec3f(*p) for p in points])
        made.CreateCurveVertexCountsAttr(counts)
        made.CreateTypeAttr(kind)
        made.CreateBasisAttr(basis)
        made.CreateWidthsAttr(widths)
        made.SetWidthsInterpolation(interpolation)
    curve("wire", [(0, 0, 0), (1, 0, 0), (2, 0, 0)], [3], "linear", "bezier", [0.1, 0.2, 0.4], "vertex")
    curve("strand", [(0, 0, 0), (1, 1, 0), (2, 0, 0), (3, 1, 0)], [4], "cubic", "bspline", [0.1, 0.2, 0.3, 0.4],
          "vertex")
    curve("arc", [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 2, 0), (2, 2, 0), (2, 3, 0), (3, 3, 0)], [7], "cubic",
          "bezier", [0.1, 0.3, 0.2], "varying")
    curve("tufts", [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0), (1, 2, 0)], [2, 3], "linear", "bezier", [0.1, 0.2],
          "uniform")
    curve("band", [(-0.5, 0, 0), (0.5, 0, 0)], [2], "linear", "bezier", [0.5], "constant")
    curve("frayed", [(0, 0, 0), (1, 0, 0)], [2], "linear", "bezier", [0.1, 0.2, 0.3], "vertex")
    stage.GetRootLayer().Save()
    with pytest.warns(io.AssetWarning, match="3 vertex widths fit none"):
        scene = io.load(path)

    def half_widths(name):  # one a point: the ribbon's two vertices there
        primitive = found(scene, name).mesh.primitives[0]
        assert primitive.mode == "triangles" and {"TANGENT", "_RIBBON", "TEXCOORD_0"} <= set(primitive.attributes)
        ribbon = primitive.values("_RIBBON").reshape(-1, 2)
        np.testing.assert_array_equal(ribbon[:, 0], -ribbon[:, 1])
        return ribbon[:, 1].astype(np.float64)
    np.testing.assert_allclose(half_widths("wire"), [0.05, 0.1, 0.2], atol=1e-7)
    t = np.linspace(0.0, 1.0, 9)
    basis = np.stack([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3], 1) / 6
    np.testing.assert_allclose(half_widths("strand"), 0.5 * basis @ [0.1, 0.2, 0.3, 0.4], atol=1e-7)
    np.testing.assert_allclose(half_widths("arc"), 0.5 * np.r_[np.linspace(0.1, 0.3, 9), np.linspace(0.3, 0.2, 9)[1:]],
                               atol=1e-7)
    np.testing.assert_allclose(half_widths("tufts"), [0.05, 0.05, 0.1, 0.1, 0.1], atol=1e-7)
    assert found(scene, "frayed").mesh.primitives[0].mode == "lines"
    io.save(scene, tmp_path / "hair.glb")  # a .glb keeps the ribbons as they are
    kept = found(io.load(tmp_path / "hair.glb"), "strand").mesh.primitives[0]
    np.testing.assert_array_equal(kept.values("_RIBBON"), found(scene, "strand").mesh.primitives[0].values("_RIBBON"))
    assert {"TANGENT", "TEXCOORD_0"} <= set(kept.attributes) and kept.mode == "triangles"
    band = found(scene, "band")
    camera = Node("camera", translation=(0.0, 0.0, 5.0),
                  camera=Camera("orthographic", xmag=1.0, ymag=1.0, near=0.1, far=20.0))
    alone = type(scene)([Node("band", mesh=band.mesh), camera])
    image = renderer.render_image(View(alone, camera, msaa=0, background=(0.0, 0.0, 0.0)), (64, 64))
    rows = np.flatnonzero(image[:, 32, :3].max(axis=1) > 0)
    assert abs(len(rows) - 16) <= 1  # 0.5 of the frame's 2 units across 64 pixels


def test_one_malformed_prim_does_not_refuse_the_stage(tmp_path):
    """Where Pixar's library draws the stage: normals authored as ints on one mesh are said and dropped
    (that mesh and the others read; the mistake: the whole file refused), and a blend shape of normal
    offsets alone is a target that moves the normals (the mistake: refused for having no offsets)."""
    from pxr import UsdSkel
    path = str(tmp_path / "mixed.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    for name in ("good", "odd"):
        mesh = UsdGeom.Mesh.Define(stage, f"/{name}")
        mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
        mesh.CreateFaceVertexCountsAttr([4])
        mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
        mesh.CreateSubdivisionSchemeAttr("none")
    root = UsdSkel.Root.Define(stage, "/rig")
    face = UsdGeom.Mesh.Define(stage, "/rig/face")
    face.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0)])
    face.CreateFaceVertexCountsAttr([3])
    face.CreateFaceVertexIndicesAttr([0, 1, 2])
    face.CreateNormalsAttr([(0, 0, 1)] * 3)
    face.CreateSubdivisionSchemeAttr("none")
    shape = UsdSkel.BlendShape.Define(stage, "/rig/face/bend")
    shape.CreateNormalOffsetsAttr([(0.1, 0, 0), (0.2, 0, 0), (0.3, 0, 0)])
    driver = UsdSkel.Skeleton.Define(stage, "/rig/driver")  # of no joints: it drives the blend shapes
    binding = UsdSkel.BindingAPI.Apply(face.GetPrim())
    binding.CreateSkeletonRel().AddTarget(driver.GetPath())
    binding.CreateBlendShapesAttr(["bend"])
    binding.CreateBlendShapeTargetsRel().AddTarget("/rig/face/bend")
    assert root
    stage.GetRootLayer().Save()
    text = (tmp_path / "mixed.usda").read_text()  # as a file from elsewhere has it: ints where the schema says normals
    (tmp_path / "mixed.usda").write_text(text.replace('def Mesh "odd"\n{', 'def Mesh "odd"\n{\n    int[] normals = [0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]', 1))
    assert "int[] normals" in (tmp_path / "mixed.usda").read_text()
    stage.GetRootLayer().Reload()  # the layer registry would give the edited file's old layer
    with pytest.warns(io.AssetWarning, match="/odd.*not 3-vectors; they are dropped"):
        scene = io.load(path)
    assert "NORMAL" not in found(scene, "odd").mesh.primitives[0].attributes
    assert found(scene, "good").mesh is not None
    target, = found(scene, "face").mesh.primitives[0].targets
    assert set(target) == {"NORMAL"}
    np.testing.assert_allclose(np.sort(target["NORMAL"][:, 0]), [0.1, 0.2, 0.3], rtol=1e-6)


def test_render_and_convert_take_a_trusted_files_outside_references(tmp_path, capsys):
    """A shot that references its set from a sibling folder (as asset libraries lay out): refused by
    default by ``convert``, ``info`` and ``render`` (the reading is outside the asset's folder), read
    with ``--allow-outside``; ``--purpose proxy`` draws the proxy instead of the render geometry."""
    from demoengine.cli import main
    (tmp_path / "sets").mkdir()
    (tmp_path / "shots").mkdir()
    library = Usd.Stage.CreateNew(str(tmp_path / "sets" / "room.usda"))
    UsdGeom.SetStageUpAxis(library, UsdGeom.Tokens.y)
    room = UsdGeom.Xform.Define(library, "/room")
    UsdGeom.Cube.Define(library, "/room/wall").CreatePurposeAttr("render")
    UsdGeom.Sphere.Define(library, "/room/stand_in").CreatePurposeAttr("proxy")
    library.SetDefaultPrim(room.GetPrim())
    library.Save()
    shot = Usd.Stage.CreateNew(str(tmp_path / "shots" / "shot.usda"))
    UsdGeom.SetStageUpAxis(shot, UsdGeom.Tokens.y)
    shot.DefinePrim("/set").GetReferences().AddReference("../sets/room.usda")
    shot.Save()
    source, out = str(tmp_path / "shots" / "shot.usda"), str(tmp_path / "out.glb")
    assert main(["convert", source, out]) == 2
    assert "outside the asset's folder" in capsys.readouterr().err
    assert main(["convert", source, out, "--allow-outside"]) == 0
    assert {n.mesh.name for n in io.load(out).nodes if n.mesh is not None} == {"wall"}
    assert main(["convert", source, out, "--allow-outside", "--purpose", "proxy"]) == 0
    assert {n.mesh.name for n in io.load(out).nodes if n.mesh is not None} == {"stand_in"}
    assert main(["info", source, "--allow-outside", "--json"]) == 0
    image = str(tmp_path / "shot.png")
    assert main(["render", source, "-o", image, "--size", "32x32", "--msaa", "0"]) == 2
    assert main(["render", source, "-o", image, "--size", "32x32", "--msaa", "0", "--allow-outside"]) == 0


def test_every_pbr_texture_slot_round_trips_through_usd_with_its_set_transform_and_factors(tmp_path):
    """The five glTF maps (base colour, metallic-roughness, normal, occlusion, emissive) go out as
    UsdUVTextures feeding their UsdPreviewSurface inputs, their factors in the textures' scale and bias,
    a KHR_texture_transform as a UsdTransform2d, TEXCOORD_1 as ``st1``, wrap modes kept; the extensions'
    maps and numbers no preview input holds (clearcoat, sheen, transmission, the emissive strength, the
    normal scale) go as textures named after their slots and ``demoengine:`` attributes, ior and
    clearcoat as the preview's own inputs; they read back as they were (the mistake: all but the base
    colour dropped without a word). The written transform maps USD's st (v up) where glTF's maps uv,
    and UsdValidation finds nothing (the primvar readers' varname a string, the normal map's scale the
    standard -1..1)."""
    from pxr import UsdShade
    rng = np.random.default_rng(3)
    slots = ("base_color_map", "metallic_roughness_map", "normal_map", "occlusion_map", "emissive_map")
    slots += ("clearcoat_map", "sheen_color_map")  # no preview input reads them: named after their slots
    textures = {slot: TextureRef(Texture(rng.integers(0, 255, (4, 4, 4), dtype=np.uint8), colorspace="srgb" if slot in
                                         ("base_color_map", "emissive_map", "sheen_color_map") else "linear"))
                for slot in slots}
    textures["base_color_map"] = TextureRef(textures["base_color_map"].texture, offset=(0.1, 0.2), rotation=0.3,
                                            scale=(2.0, 3.0))
    textures["occlusion_map"] = TextureRef(textures["occlusion_map"].texture, texcoord=1,
                                           sampler=TextureSampler(wrap_s="clamp", wrap_t="mirror"))
    textures["sheen_color_map"] = TextureRef(textures["sheen_color_map"].texture, texcoord=1, offset=(0.05, 0.3),
                                             rotation=0.2, scale=(1.5, 1.0))  # a named slot, the second set, moved
    params = {"base_color": (0.8, 0.6, 0.4, 1.0), "metallic": 0.3, "roughness": 0.7, "normal_scale": 0.5,
              "occlusion_strength": 0.8, "emissive": (0.2, 0.1, 0.0), "emissive_strength": 3.0, "ior": 1.4,
              "clearcoat": 0.6, "clearcoat_roughness": 0.2, "sheen_color": (0.3, 0.2, 0.1), "transmission": 0.4}
    material = Material("pbr", params, textures, name="painted")
    plane = primitives_plane()
    quad = Primitive({"POSITION": plane.positions, "NORMAL": plane.normals, "TEXCOORD_0": plane.texcoords,
                      "TEXCOORD_1": plane.texcoords[:, ::-1].copy()}, plane.indices, material=material)
    path = io.save(Scene([Node("quad", mesh=Mesh([quad]))]), tmp_path / "painted.usda")
    back = found(io.load(path), "quad").mesh.primitives[0]
    assert back.attributes["TEXCOORD_1"] == pytest.approx(quad.attributes["TEXCOORD_1"])
    read = back.material
    assert set(read.textures) == set(slots)
    for name, value in params.items():
        assert read.params[name] == pytest.approx(value, abs=1e-6), name
    for slot in slots:
        ours, theirs = read.textures[slot], textures[slot]
        assert (ours.texcoord, ours.sampler.wrap_s, ours.sampler.wrap_t) == \
            (theirs.texcoord, theirs.sampler.wrap_s, theirs.sampler.wrap_t), slot
        assert ours.offset == pytest.approx(theirs.offset) and ours.rotation == pytest.approx(theirs.rotation)
        assert ours.scale == pytest.approx(theirs.scale)
        assert ours.texture.colorspace == theirs.texture.colorspace
        np.testing.assert_array_equal(np.asarray(ours.texture.image), np.asarray(theirs.texture.image))
    stage = Usd.Stage.Open(str(path))
    looks = [p for p in stage.Traverse() if p.IsA(UsdShade.Shader)]
    moved = next(UsdShade.Shader(p) for p in looks if UsdShade.Shader(p).GetIdAttr().Get() == "UsdTransform2d")
    readers = [UsdShade.Shader(p) for p in looks if UsdShade.Shader(p).GetIdAttr().Get() == "UsdPrimvarReader_float2"]
    assert readers and all(str(r.GetInput("varname").GetTypeName()) == "string" for r in readers)
    theta = math.radians(moved.GetInput("rotation").Get())
    scale, translation = np.array(moved.GetInput("scale").Get()), np.array(moved.GetInput("translation").Get())
    for u, v in rng.random((5, 2)):
        glTF = textures["base_color_map"].uv_matrix() @ [u, v, 1.0]
        st = scale * [u, 1.0 - v]
        turned = np.array([math.cos(theta) * st[0] - math.sin(theta) * st[1],
                           math.sin(theta) * st[0] + math.cos(theta) * st[1]]) + translation
        np.testing.assert_allclose(turned, [glTF[0], 1.0 - glTF[1]], atol=1e-5)
    assert_valid_usd(path)


def assert_valid_usd(path) -> None:
    """usd-core's own validators (UsdValidation, every one registered) find nothing in the file."""
    from pxr import UsdValidation
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(Usd.Stage.Open(str(path)))
    assert not errors, [f"{e.GetName()}: {e.GetMessage()}" for e in errors]


def test_an_engine_surfaces_textures_and_every_materials_draw_state_round_trip_through_usd(tmp_path):
    """An engine surface's 2D textures (Dawn's skin: colour, bump, blood maps) go out as UsdUVTextures
    named after their slots, in their colour spaces, the base colour map feeding the preview's diffuse
    colour so other USD viewers show it; a cube map, which a UsdUVTexture cannot hold, is said and left
    out. Alpha mode and cutoff, shadow casting and sidedness come back as they were (the mistake: a
    textured skin read back white, blended hair read back opaque and one-sided); a foreign preview
    surface's opacityThreshold is a mask at it, an opacity below 1 a blend."""
    from pxr import Sdf, UsdShade
    rng = np.random.default_rng(5)
    image = {space: Texture(rng.integers(0, 255, (4, 4, 4), dtype=np.uint8), colorspace=space)
             for space in ("srgb", "linear")}
    skin = Material("skin_2003", {"pass_through": 0.2}, {
        "color_map": TextureRef(image["srgb"]), "bump_map": TextureRef(image["linear"]),
        "blood_color_map": TextureRef(image["srgb"], offset=(0.25, 0.0))}, name="skin")
    cube = Texture(rng.integers(0, 255, (6, 4, 4, 4), dtype=np.uint8), kind="cube", name="sky")
    chrome = Material("aging_chrome", {}, {"new_environment": TextureRef(cube)}, name="chrome")
    states = [Material("pbr", {"base_color": (1.0, 1.0, 1.0, 0.5)}, {"base_color_map": TextureRef(image["srgb"])},
                       alpha_mode="blend", double_sided=True, name="glass"),
              Material("pbr", {}, alpha_mode="mask", alpha_cutoff=0.3, cast_shadows=False, name="leaf"),
              Material("hair", {"opacity": 0.75}, alpha_mode="blend", double_sided=True, cast_shadows=True,
                       name="hair")]
    plane = primitives_plane()
    nodes = [Node(m.name, mesh=Mesh([Primitive({"POSITION": plane.positions, "NORMAL": plane.normals,
                                                "TEXCOORD_0": plane.texcoords}, plane.indices, material=m)]))
             for m in [skin, chrome, *states]]
    with pytest.warns(io.AssetWarning, match="new_environment .cube.*left out"):
        path = io.save(Scene(nodes), tmp_path / "looks.usda")
    back = io.load(path)
    read = found(back, "skin").mesh.primitives[0].material
    assert read.surface == "skin_2003" and set(read.textures) == set(skin.textures)
    for slot, ref in skin.textures.items():
        assert read.textures[slot].texture.colorspace == ref.texture.colorspace, slot
        assert read.textures[slot].offset == pytest.approx(ref.offset), slot
        np.testing.assert_array_equal(np.asarray(read.textures[slot].texture.image), np.asarray(ref.texture.image))
    assert found(back, "chrome").mesh.primitives[0].material.textures == {}
    for given in states:
        got = found(back, given.name).mesh.primitives[0].material
        assert (got.alpha_mode, got.double_sided, got.cast_shadows) == \
            (given.alpha_mode, given.double_sided, given.cast_shadows), given.name
        assert given.alpha_mode != "mask" or got.alpha_cutoff == pytest.approx(given.alpha_cutoff)
    stage = Usd.Stage.Open(str(path))
    looks = f"/{stage.GetDefaultPrim().GetName()}/Materials"
    preview = UsdShade.Shader(stage.GetPrimAtPath(f"{looks}/skin/surface"))
    source = preview.GetInput("diffuseColor").GetConnectedSources()[0][0].source
    assert source.GetPrim().GetName() == "color_map"
    glass = UsdShade.Shader(stage.GetPrimAtPath(f"{looks}/glass/surface"))
    assert glass.GetInput("opacity").GetConnectedSources()[0][0].sourceName == "a"
    foreign = tmp_path / "foreign.usda"
    stage = Usd.Stage.CreateNew(str(foreign))
    for name, inputs in (("cutout", {"opacityThreshold": 0.4}), ("veil", {"opacity": 0.3}), ("solid", {})):
        mesh = UsdGeom.Mesh.Define(stage, f"/{name}")
        mesh.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
        mesh.CreateFaceVertexCountsAttr([4])
        mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
        look = UsdShade.Material.Define(stage, f"/{name}_look")
        shader = UsdShade.Shader.Define(stage, f"/{name}_look/surface")
        shader.CreateIdAttr("UsdPreviewSurface")
        for input_name, value in inputs.items():
            shader.CreateInput(input_name, Sdf.ValueTypeNames.Float).Set(value)
        look.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(look)
    stage.GetRootLayer().Save()
    assert_valid_usd(path)
    drawn = {n.name: n.mesh.primitives[0].material for n in io.load(foreign).nodes if n.mesh is not None}
    assert (drawn["cutout"].alpha_mode, drawn["cutout"].alpha_cutoff) == ("mask", pytest.approx(0.4))
    assert drawn["veil"].alpha_mode == "blend" and drawn["solid"].alpha_mode == "opaque"


def test_lights_cameras_and_baked_attributes_keep_what_the_engine_draws_them_with(tmp_path):
    """What UsdLux and UsdGeomCamera have no attribute for goes as ``demoengine:`` attributes and comes
    back: a light's shadow casting (UsdLux's ShadowAPI, which a foreign file's light is read by too), its
    shadow map settings, range and projected mask (colour space and wrap); a camera whose aspect follows
    the view; a mesh's baked occlusion (a ``vertex`` primvar) and how it was baked; a node kept out of
    shadow maps (the mistake: the
    Ogre's occlusion, the lights' shadows and the Toys' framing lost through USD)."""
    from pxr import UsdLux
    from demoengine.scene import ShadowSettings
    rng = np.random.default_rng(9)
    mask = TextureRef(Texture(rng.integers(0, 255, (8, 8, 4), dtype=np.uint8), colorspace="linear"),
                      sampler=TextureSampler(wrap_s="clamp", wrap_t="mirror"))
    spot = Light("spot", intensity=40.0, range=12.0, outer_cone_angle=0.5, inner_cone_angle=0.2, cast_shadows=True,
                 shadow=ShadowSettings(map_size=512, samples=12, radius=2.5, normal_bias=0.5), mask=mask, name="spot")
    sun = Light("directional", intensity=2.0, name="sun")
    plane = primitives_plane()
    occlusion = rng.random(len(plane.positions)).astype(np.float32)
    floor = Primitive({"POSITION": plane.positions, "NORMAL": plane.normals, "_OCCLUSION": occlusion}, plane.indices,
                      baked_occlusion={"rays": 64, "maxDistance": 0.5})
    scene = Scene([Node("spot", light=spot), Node("sun", light=sun), Node("floor", mesh=Mesh([floor]), static=True),
                   Node("camera", camera=Camera(fov_y=0.7, aspect=None, name="lens")),
                   Node("sky", mesh=Mesh([Primitive({"POSITION": plane.positions}, plane.indices)]),
                        cast_shadows=False)])
    path = io.save(scene, tmp_path / "lit.usda")
    assert_valid_usd(path)
    back = io.load(path)
    read = found(back, "spot").light
    assert (read.cast_shadows, read.shadow, read.range) == (True, spot.shadow, pytest.approx(12.0))
    assert (read.mask.texture.colorspace, read.mask.sampler.wrap_s, read.mask.sampler.wrap_t) == \
        ("linear", "clamp", "mirror")
    np.testing.assert_array_equal(np.asarray(read.mask.texture.image), np.asarray(mask.texture.image))
    assert found(back, "sun").light.cast_shadows is False and found(back, "camera").camera.aspect is None
    kept = found(back, "floor").mesh.primitives[0]
    np.testing.assert_allclose(kept.values("_OCCLUSION").reshape(-1), occlusion, atol=1e-7)
    assert kept.baked_occlusion == {"rays": 64, "maxDistance": 0.5}
    assert not found(back, "sky").cast_shadows and found(back, "floor").cast_shadows  # a node kept out of maps
    assert found(back, "floor").static and not found(back, "sky").static  # a node declared not to move
    foreign = tmp_path / "foreign.usda"
    stage = Usd.Stage.CreateNew(str(foreign))
    for name, enabled in (("shadowed", True), ("plain", None)):
        light = UsdLux.DistantLight.Define(stage, f"/{name}")
        if enabled is not None:
            UsdLux.ShadowAPI.Apply(light.GetPrim()).CreateShadowEnableAttr(enabled)
    stage.GetRootLayer().Save()
    lights = {n.name: n.light for n in io.load(foreign).nodes if n.light is not None}
    assert lights["shadowed"].cast_shadows and not lights["plain"].cast_shadows


def primitives_plane():
    from demoengine.geometry import primitives
    return primitives.plane((1.0, 1.0))


def test_a_per_face_colour_colours_its_faces(tmp_path):
    """displayColor one value a face (uniform), as CAD exports and Pixar's kitchen set colour their parts:
    each polygon's corners take its face's colour (the mesh split per corner), a hole left out with its
    colour (the mistake: the colours dropped, with a warning)."""
    path = str(tmp_path / "faces.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    mesh = UsdGeom.Mesh.Define(stage, "/strip")
    mesh.CreatePointsAttr([(x, y, 0) for x in range(4) for y in (0, 1)])
    mesh.CreateFaceVertexCountsAttr([4, 4, 4])
    mesh.CreateFaceVertexIndicesAttr([0, 2, 3, 1, 2, 4, 5, 3, 4, 6, 7, 5])
    mesh.CreateSubdivisionSchemeAttr("none")
    mesh.CreateHoleIndicesAttr([1])
    colours = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
    mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.uniform).Set(colours)
    stage.GetRootLayer().Save()
    with pytest.warns(io.AssetWarning, match="hole faces"):
        primitive = found(io.load(path), "strip").mesh.primitives[0]
    corners = primitive.indices.reshape(-1, 3)
    for triangle in corners:
        x = primitive.values("POSITION")[triangle][:, 0].mean()
        colour = primitive.attributes["COLOR_0"][triangle][:, :3]
        np.testing.assert_allclose(colour, np.broadcast_to(colours[0] if x < 1 else colours[2], (3, 3)))
    assert len(corners) == 4  # the hole's two triangles left out


#: A cube's faces over its corners (x, y, z from -0.5 to 0.5, corner 4x + 2y + z), counter-clockwise from outside.
CUBE_QUADS = np.array([0, 1, 3, 2, 4, 6, 7, 5, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3])


def cube_stage(path: str, handed: str = "rightHanded"):
    """A stage at ``path`` holding a catmullClark cube /cube (y up): the stage and the mesh, unsaved."""
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    mesh = UsdGeom.Mesh.Define(stage, "/cube")
    mesh.CreatePointsAttr([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr(CUBE_QUADS.tolist())
    mesh.CreateOrientationAttr(handed)
    return stage, mesh


@pytest.mark.parametrize("interpolation,handed", [("uniform", "rightHanded"), ("faceVarying", "leftHanded")])
def test_a_subdivision_surfaces_colour_a_face_is_carried_and_written_back(tmp_path, interpolation, handed):
    """displayColor one a face (uniform), or one a face corner varying around a vertex (faceVarying), on a
    catmullClark cube: the surface carries it one value a face corner (its face-varying COLOR_0, in the
    faces' order, a left-handed mesh's corners reversed with its faces), a .glb keeps it (the Khronos
    validator passes), and USD gets it back as it was authored (the mistake: dropped, with a warning)."""
    from khronos import assert_khronos_clean
    path = str(tmp_path / "cube.usda")
    stage, mesh = cube_stage(path, handed)
    faces = np.random.default_rng(4).random((6, 3))
    authored = faces if interpolation == "uniform" else np.random.default_rng(5).random((24, 3))
    mesh.CreateDisplayColorPrimvar(interpolation).Set(authored.tolist())
    stage.GetRootLayer().Save()
    with warnings.catch_warnings():
        warnings.simplefilter("error", io.AssetWarning)
        primitive = found(io.load(path), "cube").mesh.primitives[0]
    surface = primitive.subdivision
    per_corner = np.repeat(faces, 4, axis=0) if interpolation == "uniform" else authored
    if handed == "leftHanded":  # each face's corners the other way round, as its vertices are
        order = np.concatenate([[4 * f] + [4 * f + k for k in (3, 2, 1)] for f in range(6)])
        np.testing.assert_array_equal(surface.face_indices, CUBE_QUADS[order])
        per_corner = per_corner[order]
    np.testing.assert_allclose(surface.face_varying["COLOR_0"][:, :3], per_corner, atol=1e-6)
    assert "COLOR_0" not in primitive.attributes
    scene = io.load(path)
    io.save(scene, tmp_path / "cube.glb")
    assert_khronos_clean([tmp_path / "cube.glb"])
    kept = found(io.load(tmp_path / "cube.glb"), "cube").mesh.primitives[0].subdivision.face_varying["COLOR_0"]
    np.testing.assert_array_equal(kept, surface.face_varying["COLOR_0"])
    io.save(scene, tmp_path / "again.usda")
    written = Usd.Stage.Open(str(tmp_path / "again.usda"))
    primvar = UsdGeom.PrimvarsAPI(next(p for p in written.Traverse() if p.IsA(UsdGeom.Mesh))).GetPrimvar("displayColor")
    assert primvar.GetInterpolation() == interpolation
    again = found(io.load(tmp_path / "again.usda"), "cube").mesh.primitives[0].subdivision
    np.testing.assert_allclose(again.face_varying["COLOR_0"], surface.face_varying["COLOR_0"], atol=1e-6)


def test_a_subdivision_surfaces_seamed_texture_coordinates_are_carried_and_written_back(tmp_path):
    """faceVarying st that differ around a vertex (each face of a catmullClark cube its own square of
    the texture, as an unwrap with seams has them) on a subdivision surface: carried one value a face
    corner (its face-varying TEXCOORD_0, v down as glTF has it; not dropped with a warning, as before;
    test_subdivision_render draws them), a .glb keeps them (the Khronos validator passes), and USD
    gets them back faceVarying."""
    from pxr import Sdf
    from khronos import assert_khronos_clean
    path = str(tmp_path / "cube.usda")
    stage, mesh = cube_stage(path)
    square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    st = np.tile(square, (6, 1)) * 0.5 + np.repeat(np.random.default_rng(2).random((6, 2)) * 0.5, 4, axis=0)
    UsdGeom.PrimvarsAPI(mesh.GetPrim()).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray,
                                                      UsdGeom.Tokens.faceVarying).Set(st.tolist())
    stage.GetRootLayer().Save()
    with warnings.catch_warnings():
        warnings.simplefilter("error", io.AssetWarning)
        primitive = found(io.load(path), "cube").mesh.primitives[0]
    flipped = st * [1.0, -1.0] + [0.0, 1.0]
    np.testing.assert_allclose(primitive.subdivision.face_varying["TEXCOORD_0"], flipped, atol=1e-6)
    assert "TEXCOORD_0" not in primitive.attributes
    scene = io.load(path)
    io.save(scene, tmp_path / "cube.glb")
    assert_khronos_clean([tmp_path / "cube.glb"])
    kept = found(io.load(tmp_path / "cube.glb"), "cube").mesh.primitives[0].subdivision.face_varying["TEXCOORD_0"]
    np.testing.assert_array_equal(kept, primitive.subdivision.face_varying["TEXCOORD_0"])
    io.save(scene, tmp_path / "again.usda")
    written = Usd.Stage.Open(str(tmp_path / "again.usda"))
    primvar = UsdGeom.PrimvarsAPI(next(p for p in written.Traverse() if p.IsA(UsdGeom.Mesh))).GetPrimvar("st")
    assert primvar.GetInterpolation() == UsdGeom.Tokens.faceVarying
    np.testing.assert_allclose(np.array(primvar.Get()), st, atol=1e-6)


def test_a_mesh_several_nodes_draw_is_written_once_and_shared_again(tmp_path):
    """Three nodes drawing one mesh (and one material with one texture): the .usda holds one Mesh prim
    under an abstract prototypes class, the nodes instanceable references to it; read back, the three
    nodes share one Mesh at their own places, and the texture is one Texture (the mistake: 9 meshes
    became 12; every instance its own copy)."""
    from demoengine.geometry import primitives
    checker = np.zeros((4, 4, 4), np.uint8)
    checker[..., 3] = 255
    look = Material("pbr", {"metallic": 0.0}, {"base_color_map": TextureRef(Texture(checker))}, name="tiles")
    box = primitives.box()
    shared = Mesh([Primitive({"POSITION": box.positions, "NORMAL": box.normals, "TEXCOORD_0": box.texcoords},
                             box.indices, material=look)], name="crate")
    nodes = [Node(f"crate_{k}", mesh=shared, translation=(2.0 * k, 0.0, 0.0)) for k in range(3)]
    other = Node("lid", mesh=Mesh([Primitive({"POSITION": box.positions}, box.indices, material=look)], name="lid"))
    path = io.save(Scene([*nodes, other]), tmp_path / "crates.usda")
    stage = Usd.Stage.Open(str(path))
    written = [p for p in Usd.PrimRange.Stage(stage, Usd.PrimAllPrimsPredicate) if p.IsA(UsdGeom.Mesh)]
    assert len(written) == 2  # the crate once, the lid
    assert all(stage.GetPrimAtPath(f"/{stage.GetDefaultPrim().GetName()}/crate_{k}").IsInstanceable()
               for k in range(3))
    scene = io.load(path)
    crates = [found(scene, f"crate_{k}") for k in range(3)]
    assert crates[0].mesh is crates[1].mesh is crates[2].mesh is not None
    for k, node in enumerate(crates):
        np.testing.assert_allclose(scene.world_matrix(node)[:3, 3], (2.0 * k, 0.0, 0.0), atol=1e-6)
    textures = {id(p.material.textures["base_color_map"].texture) for n in scene.nodes if n.mesh
                for p in n.mesh.primitives if "base_color_map" in p.material.textures}
    assert len(textures) == 1
