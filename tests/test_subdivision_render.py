"""Subdivision surfaces drawn by the renderer (render/subdivision.py): the
GPU's tessellation stages and the CPU tessellator draw the same frame; the
shadow pass draws the tessellated surface, not the cage; deformation poses
the control points; texture coordinates and baked occlusion go through the
surface; the frame's triangles follow the camera."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from demoengine.demos.content import looking_at, subdivision_primitive
from demoengine.demos.dawn_character import cube_sphere_cage
from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.geometry.modelling import QuadMesh
from demoengine.render import View
from demoengine.render.options import TessellationOptions
from demoengine.render.resources import RenderWarning
from demoengine.render.subdivision import control_values, surface_tables
from demoengine.geometry.subdivision.tessellation import tessellate
from demoengine.scene import (Camera, Light, Material, Mesh, Node, Primitive, Scene, Skin, Texture, TextureRef,
                              TextureSampler)
from scenes import primitive as plain_primitive

SIZE = (160, 120)


def blob(material=None, **attributes) -> Primitive:
    """A sculpted cube-sphere cage (extraordinary corners: Gregory end caps) as an adaptive surface."""
    counts, indices, positions = cube_sphere_cage(2)
    mesh = QuadMesh(positions * [0.9, 1.2, 0.8] + [0.0, 1.3, 0.0], np.asarray(indices).reshape(-1, 4), {})
    material = material or Material("pbr", {"base_color": (0.8, 0.6, 0.5, 1.0), "roughness": 0.5})
    return subdivision_primitive(mesh, material, 2, **attributes)


def stage(primitive: Primitive, *, floor: bool = True, skin=None, extra=()) -> tuple[Scene, Node]:
    nodes = [Node("blob", mesh=Mesh([primitive]), skin=skin), *extra]
    if floor:
        plane = primitives.plane((8.0, 8.0))
        nodes.append(Node("floor", mesh=Mesh([plain_primitive(plane, Material("pbr", {"roughness": 0.9}))])))
    sun = looking_at("sun", (2.5, 5.0, 1.5), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0))
    sun.light.cast_shadows = True
    camera = looking_at("camera", (0.0, 2.2, 5.0), (0.0, 1.0, 0.0), camera=Camera(fov_y=np.radians(40)))
    return Scene(nodes + [sun, camera]), camera


def draw(renderer, scene, camera, **options) -> np.ndarray:
    view = View(scene, camera, tessellation=TessellationOptions(**options))
    return renderer.render_image(view, SIZE)[..., :3].astype(np.float64)


def test_the_gpu_and_the_cpu_tessellator_draw_the_same_frame(renderer):
    scene, camera = stage(blob())
    gpu = draw(renderer, scene, camera, method="gpu")
    gpu_triangles = renderer.last_stats.triangles
    cpu = draw(renderer, scene, camera, method="cpu")
    assert np.abs(gpu - cpu).mean() < 0.3
    assert np.mean(np.abs(gpu - cpu).max(axis=2) > 24) < 0.002
    assert abs(renderer.last_stats.triangles - gpu_triangles) < 0.25 * gpu_triangles


def test_compute_shaders_make_the_levels_where_the_gpu_tessellates_whatever_the_count(renderer, monkeypatch):
    """Method ``gpu`` (and ``auto`` on hardware): the compute shaders' patch points and levels, the
    frame the same as at the CPU's levels but for float32 rounding, its triangles counted by the GPU
    and reported a frame late; a fixed level, method ``cpu`` and ``auto`` on a software rasterizer
    (which chooses by the triangles) make them on the CPU."""
    draws = renderer.subdivisions
    assert draws.levels_on_gpu(TessellationOptions(method="gpu"))
    assert not draws.levels_on_gpu(TessellationOptions(method="gpu", level=2))
    assert not draws.levels_on_gpu(TessellationOptions(method="cpu"))
    assert draws.levels_on_gpu(TessellationOptions()) == (not renderer.device.capabilities.is_software)
    scene, camera = stage(blob())
    as_chosen = type(draws).levels_on_gpu

    def frame(gpu_levels: bool):
        monkeypatch.setattr(type(draws), "levels_on_gpu", as_chosen if gpu_levels else lambda self, options: False)
        return draw(renderer, scene, camera, method="gpu"), renderer.last_stats.triangles
    near, near_counted = frame(True)  # the first frame's count is its own
    near_at_cpu_levels, near_triangles = frame(False)
    camera.translation = (0.0, 2.2, 10.0)  # twice as far: fewer triangles, the same passes and draws
    far, far_counted = frame(True)
    far_at_cpu_levels, far_triangles = frame(False)
    _, far_counted_again = frame(True)
    assert near_counted == near_triangles and far_counted == near_triangles and far_counted_again == far_triangles
    assert far_triangles < 0.7 * near_triangles
    for on_gpu, at_cpu_levels in ((near, near_at_cpu_levels), (far, far_at_cpu_levels)):
        assert np.mean(np.abs(on_gpu - at_cpu_levels).max(axis=2) > 2) < 1e-3
    assert not np.array_equal(near, far)


def test_the_gpu_poses_linear_skins_and_the_cpu_the_rest():
    """gpu_control_values: a linear skin without morph targets is a SkinnedCage (its rest values and
    influences made on demand, its key changing with their data); a dual-quaternion skin, morph targets
    or no skin are the CPU's control values, posed for their position alone."""
    from demoengine.render.patch_compute import SkinnedCage
    from demoengine.render.subdivision import gpu_control_values, rest_values
    from demoengine.scene.pose import pose
    rest = blob()
    count = rest.vertex_count
    weights = np.zeros((count, 4), np.float32)
    weights[:, 0] = 1.0
    normals = np.tile(np.float32([0.0, 1.0, 0.0]), (count, 1))
    skinned = Primitive({"POSITION": rest.attributes["POSITION"], "NORMAL": normals,
                         "JOINTS_0": np.zeros((count, 4), np.uint16), "WEIGHTS_0": weights}, rest.indices,
                        material=rest.material, subdivision=rest.subdivision)
    joint = Node("joint", translation=(0.0, 0.5, 0.0))
    node = Node("blob", mesh=Mesh([skinned]), skin=Skin([joint], np.eye(4, dtype=np.float32)[None]))
    Scene([node, joint])
    cage = gpu_control_values(node, skinned)
    assert isinstance(cage, SkinnedCage) and np.allclose(cage.matrices[0][:3, 3], (0.0, 0.5, 0.0))
    values, joints, influence = cage.rest()
    np.testing.assert_array_equal(values, rest_values(skinned))
    assert joints.shape == influence.shape == (count, 4)
    key = cage.key
    skinned.set_attribute("POSITION", skinned.attributes["POSITION"] * 2.0)
    assert gpu_control_values(node, skinned).key != key
    assert set(pose(node, skinned, ("POSITION",))) == {"POSITION"}
    node.skin.method = "dual_quaternion"
    posed = gpu_control_values(node, skinned)
    np.testing.assert_allclose(posed[:, :3], 2.0 * rest.attributes["POSITION"] + (0.0, 0.5, 0.0), atol=1e-5)
    node.skin.method = "linear"
    morphed = Primitive(dict(skinned.attributes), rest.indices, material=rest.material,
                        subdivision=rest.subdivision, targets=[{"POSITION": np.zeros((count, 3), np.float32)}])
    assert isinstance(gpu_control_values(node, morphed), np.ndarray)


def test_the_shadow_and_the_silhouette_are_the_limit_surface_not_the_cage(renderer):
    """Against a plain mesh of the CPU tessellation at the frame's levels
    (an independent draw of the limit surface), and against the cage."""
    subdivided = blob()
    scene, camera = stage(subdivided)
    image = draw(renderer, scene, camera)
    frame = renderer.prepare(View(scene, camera), SIZE)
    tables = surface_tables(subdivided)
    node = scene.find("blob")
    levels = tables.tessellation.levels(control_values(node, subdivided), np.eye(4),
                                        frame.projection @ frame.view_matrix, SIZE[1], 8.0, 0.5)
    result = tessellate(tables.tessellation, control_values(node, subdivided), levels)
    mesh = Primitive({"POSITION": result.values[:, :3].astype(np.float32),
                      "NORMAL": result.normals.astype(np.float32)}, result.indices, material=subdivided.material)
    reference_scene, reference_camera = stage(mesh)
    reference = draw(renderer, reference_scene, reference_camera)
    cage = Primitive({"POSITION": subdivided.attributes["POSITION"]}, subdivided.indices, material=subdivided.material)
    cage_scene, cage_camera = stage(cage)
    caged = draw(renderer, cage_scene, cage_camera)
    close = np.mean(np.abs(image - reference).max(axis=2) > 24)
    assert close < 0.003
    assert np.mean(np.abs(caged - reference).max(axis=2) > 24) > 10 * max(close, 1e-3)
    # The shadow itself: floor pixels darker than the lit floor, the same count in both.
    lit = np.median(reference[-10:, :, 0])
    shadow, shadow_reference = ((a[..., 0] < 0.6 * lit) & (a[..., 0] > 0) for a in (image, reference))
    assert shadow_reference.sum() > 100
    assert abs(int(shadow.sum()) - int(shadow_reference.sum())) < 0.03 * shadow_reference.sum()


@pytest.mark.parametrize("method,sets", [("auto", 1), ("gpu", 1), ("gpu", 2)])
def test_a_skinned_cage_is_posed_before_the_stencils(renderer, method, sets):
    """A skinned subdivision surface draws as its cage posed and then subdivided: the same frame as a
    rigid surface over the posed cage. Where compute shaders make the levels (``gpu``) the GPU poses
    the cage (one set of four influences, or two: JOINTS_1), equal to the CPU's pose within float32,
    its baked occlusion carried as it is."""
    rest = blob()
    positions = rest.attributes["POSITION"].astype(np.float64)
    count = len(positions)
    joints = np.zeros((count, 4 * sets), np.uint16)
    joints[:, -1] = 1
    lift = np.clip((positions[:, 1] - 1.0) / 0.8, 0.0, 1.0)  # the top follows the second joint
    weights = np.zeros((count, 4 * sets), np.float32)
    weights[:, 0], weights[:, -1] = 1 - lift, lift
    occlusion = (0.6 + 0.4 * lift).astype(np.float32)  # carried through the pose in w
    attributes = {"POSITION": positions.astype(np.float32), "JOINTS_0": joints[:, :4], "WEIGHTS_0": weights[:, :4],
                  "_OCCLUSION": occlusion}
    if sets == 2:
        attributes.update(JOINTS_1=joints[:, 4:], WEIGHTS_1=weights[:, 4:])
    skinned = Primitive(attributes, rest.indices, material=rest.material, subdivision=rest.subdivision)
    root, tip = Node("root"), Node("tip", translation=(0.0, 1.3, 0.0))
    root.add(tip)
    skin = Skin([root, tip], np.stack([np.eye(4), np.linalg.inv(tip.local_matrix())]).astype(np.float32))
    scene, camera = stage(skinned, skin=skin, extra=[root])
    tip.rotation = (0.0, 0.0, np.sin(0.3), np.cos(0.3))
    posed_image = draw(renderer, scene, camera, method=method)
    posed = control_values(scene.find("blob"), skinned)[:, :3]
    assert np.abs(posed - positions).max() > 0.1
    if method == "gpu":
        (_, patches), = renderer.subdivisions._patches.values()
        on_gpu = patches._values.read_array(np.float32, (-1, 4))
        assert np.abs(on_gpu[:, :3] - posed).max() < 1e-5
        np.testing.assert_array_equal(on_gpu[:, 3], occlusion)
    still = Primitive({"POSITION": posed.astype(np.float32), "_OCCLUSION": occlusion}, rest.indices,
                      material=rest.material, subdivision=rest.subdivision)
    still_scene, still_camera = stage(still)
    # The same but where the shadow map sits (fitted to a skinned caster's conservative box) moves an edge.
    assert np.mean(np.abs(posed_image - draw(renderer, still_scene, still_camera, method=method)).max(axis=2) > 2) \
        < 0.003
    rest_scene, rest_camera = stage(rest)
    assert np.abs(posed_image - draw(renderer, rest_scene, rest_camera)).max() > 50


def test_two_skins_pose_one_cage_each_their_own_way_on_the_gpu(renderer):
    """One skinned cage drawn by two nodes, each with a skin of its own joints turned its own way, in one
    frame: the GPU poses each node's cage by its own joints (each equal to the CPU's pose of that node),
    not the first skin's for both."""
    rest = blob()
    positions = rest.attributes["POSITION"].astype(np.float64)
    count = len(positions)
    lift = np.clip((positions[:, 1] - 1.0) / 0.8, 0.0, 1.0)
    joints = np.zeros((count, 4), np.uint16)
    joints[:, 1] = 1
    weights = np.c_[1 - lift, lift, np.zeros((count, 2))].astype(np.float32)
    skinned = Primitive({"POSITION": positions.astype(np.float32), "JOINTS_0": joints, "WEIGHTS_0": weights},
                        rest.indices, material=rest.material, subdivision=rest.subdivision)
    nodes, roots = [], []
    for k, turn in enumerate((0.3, -0.5)):
        root, tip = Node(f"root{k}"), Node(f"tip{k}", translation=(0.0, 1.3, 0.0))
        root.add(tip)
        skin = Skin([root, tip], np.stack([np.eye(4), np.linalg.inv(tip.local_matrix())]).astype(np.float32))
        tip.rotation = (0.0, 0.0, np.sin(turn), np.cos(turn))
        nodes.append(Node(f"blob{k}", mesh=Mesh([skinned]), skin=skin, translation=(2.5 * k - 1.25, 0.0, 0.0)))
        roots.append(root)
    camera = looking_at("camera", (0.0, 2.2, 7.0), (0.0, 1.0, 0.0), camera=Camera(fov_y=np.radians(40)))
    scene = Scene([*nodes, *roots, camera])
    draw(renderer, scene, camera, method="gpu")
    posed = {}
    for (node_ref, _), patches in renderer.subdivisions._patches.values():
        posed[node_ref().name] = patches._values.read_array(np.float32, (-1, 4))[:, :3]
    assert set(posed) == {"blob0", "blob1"}
    for node in nodes:
        np.testing.assert_allclose(posed[node.name], control_values(node, skinned)[:, :3], atol=1e-5)
    assert np.abs(posed["blob0"] - posed["blob1"]).max() > 0.2


def test_texture_coordinates_and_occlusion_go_through_the_surface(renderer):
    """A checker mapped by face-varying coordinates and a baked occlusion that
    darkens the top: both methods draw them alike, and each is seen."""
    checker = np.kron((np.indices((8, 8)).sum(axis=0) % 2), np.ones((8, 8)))[..., None] * [255, 255, 255, 255]
    texture = Texture(np.clip(checker + [0, 0, 0, 255], 0, 255).astype(np.uint8))
    material = Material("unlit", {"color": (1.0, 1.0, 1.0, 1.0)}, {"color_map": TextureRef(texture)})
    positions = blob().attributes["POSITION"]
    texcoords = (positions[:, [0, 2]] - positions[:, [0, 2]].min(axis=0)) / np.ptp(positions[:, [0, 2]], axis=0)
    plain = blob(material, TEXCOORD_0=texcoords.astype(np.float32))
    scene, camera = stage(plain, floor=False)
    gpu = draw(renderer, scene, camera, method="gpu")
    cpu = draw(renderer, scene, camera, method="cpu")
    assert np.mean(np.abs(gpu - cpu).max(axis=2) > 48) < 0.01
    rows, columns = np.nonzero(gpu.max(axis=2) > 0)  # the blob's box, and the middle half of it
    quarter_rows, quarter_columns = np.ptp(rows) // 4, np.ptp(columns) // 4
    middle = gpu[rows.min() + quarter_rows:rows.max() - quarter_rows,
                 columns.min() + quarter_columns:columns.max() - quarter_columns, 0]
    assert (middle > 200).mean() > 0.2 and (middle < 50).mean() > 0.2  # both checker colours
    lit = Material("pbr", {"base_color": (0.8, 0.8, 0.8, 1.0), "roughness": 0.9})
    occluded = blob(lit, _OCCLUSION=np.where(positions[:, 1] > 1.3, 0.1, 1.0).astype(np.float32))
    open_ = blob(lit)
    a_scene, a_camera = stage(occluded, floor=False)
    b_scene, b_camera = stage(open_, floor=False)
    a, b = draw(renderer, a_scene, a_camera), draw(renderer, b_scene, b_camera)
    top = slice(0, SIZE[1] // 3)
    assert a[top].sum() < 0.9 * b[top].sum()


def test_texture_tangents_are_gltfs():
    """On a plane facing +Y whose t runs along +Z (primitives.plane: the texture's top edge at -Z) the
    tangent is +X with w = 1, so the bitangent (normal x tangent) w runs to -Z, up the image, where a
    normal map's +Y points; a mirrored t flips w; a singular mapping keeps the u derivative."""
    from demoengine.render.subdivision import texture_tangents
    n = np.array([[0.0, 1.0, 0.0]] * 3)
    d_u, d_v = np.array([[2.0, 0.0, 0.0]] * 3), np.array([[0.0, 0.0, 3.0]] * 3)
    t_u = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    t_v = np.array([[0.0, 1.0], [0.0, -1.0], [0.0, 0.0]])
    np.testing.assert_allclose(texture_tangents(t_u, t_v, d_u, d_v, n), [[1, 0, 0, 1], [1, 0, 0, -1], [1, 0, 0, 1]])


@pytest.mark.parametrize("method", ["gpu", "cpu"])
def test_a_normal_map_leans_a_tessellated_surface_as_it_leans_a_plain_mesh(renderer, method):
    """A tessellated surface's tangent frame (the evaluation stage's, and the CPU tessellation's
    TANGENT, made alike: texture_tangents) is glTF's, the one a plain mesh without tangents gets from
    screen derivatives: a normal map leaning up the image (+Y) lights the middle of the blob (where its
    planar mapping is regular; the two frames part where it stretches) as it lights the same triangles
    drawn as a plain mesh; leaning down the image lights it otherwise, so the check sees a bitangent
    run the wrong way (as the evaluation stage's did: the Ogre's GPU and CPU frames 3.1/255
    apart on average)."""
    from demoengine.geometry.subdivision.tessellation import tessellate
    from demoengine.render.subdivision import _mesh_of

    def leaning(y):
        normal = np.array([0.0, y, np.sqrt(1.0 - y * y)])
        texels = np.tile(np.round((normal + 1.0) * 127.5).astype(np.uint8), (4, 4, 1))
        return Material("pbr", {"base_color": (0.8, 0.8, 0.8, 1.0), "roughness": 0.5, "metallic": 0.0},
                        {"normal_map": TextureRef(Texture(texels, colorspace="linear"))})
    positions = blob().attributes["POSITION"]
    texcoords = ((positions[:, [0, 1]] - positions[:, [0, 1]].min(axis=0)) / np.ptp(positions[:, [0, 1]], axis=0))
    images = {}
    for y in (0.6, -0.6):
        surface = blob(leaning(y), TEXCOORD_0=texcoords.astype(np.float32))
        scene, camera = stage(surface, floor=False)
        tessellated = draw(renderer, scene, camera, method=method, level=3)
        tables = surface_tables(surface)
        result = tessellate(tables.tessellation, control_values(scene.find("blob"), surface),
                            tables.tessellation.fixed_levels(3))
        made = _mesh_of(result, tables, surface)
        plain = Primitive({name: made.attributes[name] for name in ("POSITION", "NORMAL", "TEXCOORD_0")},
                          made.indices, material=surface.material)
        images[y] = tessellated, draw(renderer, *stage(plain, floor=False))
    rows, columns = np.nonzero(images[0.6][0].max(axis=2) > 0)  # the middle half of the blob, whose
    quarter_rows, quarter_columns = np.ptp(rows) // 4, np.ptp(columns) // 4  # planar mapping is regular there
    middle = (slice(rows.min() + quarter_rows, rows.max() - quarter_rows),
              slice(columns.min() + quarter_columns, columns.max() - quarter_columns))
    up, down = ((a[middle], b[middle]) for a, b in (images[0.6], images[-0.6]))
    for (tessellated, plain), other in ((up, down[1]), (down, up[1])):  # (the frames differ in their scale)
        assert np.abs(tessellated - plain).mean() < min(12.0, 0.2 * np.abs(tessellated - other).mean())


def test_triangles_follow_the_camera_and_the_options(renderer):
    scene, camera = stage(blob(), floor=False)
    counts = {}
    for distance in (3.0, 12.0):
        camera.matrix = looking_at("c", (0.0, 1.3, distance), (0.0, 1.3, 0.0)).matrix
        for pixels in (4.0, 16.0):
            draw(renderer, scene, camera, pixels_per_segment=pixels, max_error=None)
            counts[distance, pixels] = renderer.last_stats.triangles
    assert counts[3.0, 4.0] > 2 * counts[12.0, 4.0]
    assert counts[3.0, 4.0] > 2 * counts[3.0, 16.0]
    draw(renderer, scene, camera, pixels_per_segment=1000.0, max_error=0.05)
    assert renderer.last_stats.triangles > counts[12.0, 16.0]
    # A fixed level is uniform refinement's: 2 x 4^level triangles a control quad, wherever the camera is.
    quads = len(blob().subdivision.face_counts)
    for distance in (3.0, 12.0):
        camera.matrix = looking_at("c", (0.0, 1.3, distance), (0.0, 1.3, 0.0)).matrix
        draw(renderer, scene, camera, level=3)
        assert renderer.last_stats.triangles == renderer.last_stats.draws * 2 * quads * 4 ** 3  # shadow + colour


def test_what_the_surface_cannot_carry_is_said_and_captures_are_refused(renderer, monkeypatch):
    second = blob(TEXCOORD_1=np.ones((len(blob().attributes["POSITION"]), 2), np.float32))
    scene, camera = stage(second, floor=False)
    with pytest.warns(RenderWarning, match="TEXCOORD_1"):
        draw(renderer, scene, camera)
    with pytest.raises(ConfigError, match="tessellated"):
        renderer.deformed_vertices(scene.find("blob"))
    monkeypatch.setattr(renderer.subdivisions, "gpu_capable", False)
    with pytest.raises(ConfigError, match="GPU tessellation"):
        draw(renderer, scene, camera, method="gpu")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RenderWarning)
        auto = draw(renderer, scene, camera, method="auto")
        cpu = draw(renderer, scene, camera, method="cpu")
    np.testing.assert_array_equal(auto, cpu)


def displaced_blob(heights: np.ndarray, scale: float, midlevel: float = 0.0, surface: str = "pbr", **ref):
    """The blob mapped (planar, from the front) to a height map, displaced."""
    params = {"displacement_scale": scale, "displacement_midlevel": midlevel}
    if surface == "pbr":
        params.update(base_color=(0.8, 0.6, 0.5, 1.0), roughness=0.5)
    material = Material(surface, params, {"displacement_map": TextureRef(Texture(heights, colorspace="linear"),
                                                                         **ref)})
    positions = blob().attributes["POSITION"]
    texcoords = (positions[:, :2] - positions[:, :2].min(axis=0)) / np.ptp(positions[:, :2], axis=0)
    return blob(material, TEXCOORD_0=texcoords.astype(np.float32))


def silhouette(image: np.ndarray) -> np.ndarray:
    return image.max(axis=2) > 0


def test_a_displacement_map_moves_the_surface_along_its_limit_normal_in_every_pass(renderer):
    """A flat map of 1 with midlevel 0 and scale 0.15 inflates the surface by
    0.15 along its normals: the frame (and its shadow) equal a plain mesh of
    the CPU tessellation moved so; both methods agree; scale 0 does nothing."""
    flat = np.ones((8, 8), np.float32)
    displaced = displaced_blob(flat, 0.15)
    scene, camera = stage(displaced)
    image = draw(renderer, scene, camera)
    frame = renderer.prepare(View(scene, camera), SIZE)
    tables = surface_tables(displaced)
    values = control_values(scene.find("blob"), displaced)
    levels = tables.tessellation.levels(values, np.eye(4), frame.projection @ frame.view_matrix, SIZE[1], 8.0, 0.5)
    result = tessellate(tables.tessellation, values, levels)
    moved = result.values[:, :3] + 0.15 * result.normals
    reference_mesh = Primitive({"POSITION": moved.astype(np.float32), "NORMAL": result.normals.astype(np.float32)},
                               result.indices, material=Material("pbr", {"base_color": (0.8, 0.6, 0.5, 1.0),
                                                                         "roughness": 0.5}))
    reference = draw(renderer, *stage(reference_mesh))
    assert np.mean(np.abs(image - reference).max(axis=2) > 24) < 0.004
    cpu = draw(renderer, scene, camera, method="cpu")
    assert np.mean(np.abs(image - cpu).max(axis=2) > 24) < 0.004
    still = draw(renderer, *stage(displaced_blob(flat, 0.0)))
    plain = draw(renderer, *stage(blob()))
    np.testing.assert_array_equal(still, plain)
    grown, bare = (silhouette(draw(renderer, *stage(p, floor=False))) for p in (displaced, blob()))
    assert grown.sum() > 1.15 * bare.sum()
    lit = np.median(reference[-10:, :, 0])
    shadows = [((a[..., 0] < 0.6 * lit) & (a[..., 0] > 0)).sum() for a in (image, reference, plain)]
    assert abs(shadows[0] - shadows[1]) < 0.04 * shadows[1] and shadows[0] > 1.1 * shadows[2]


def test_a_rough_displacement_stays_closed_and_follows_the_maps_transform(renderer):
    """Noise displaced from a few views: drawn front faces only over black,
    no background inside the silhouette; the map's texture transform moves
    the bumps (and the CPU method moves them alike)."""
    rng = np.random.default_rng(3)
    noise = rng.random((32, 32)).astype(np.float32)
    white = dict(surface="pbr")
    for distance in (3.0, 6.0):
        front = displaced_blob(noise, 0.12, 0.5, **white)
        both = displaced_blob(noise, 0.12, 0.5, **white)
        both.material.double_sided = True
        images = []
        for subdivided in (front, both):
            scene, camera = stage(subdivided, floor=False)
            camera.matrix = looking_at("c", (0.3, 1.6, distance), (0.0, 1.3, 0.0)).matrix
            images.append(silhouette(draw(renderer, scene, camera)))
        covered = np.pad(images[1], 1)
        inside = np.ones_like(images[1])
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                inside &= covered[1 + dy:covered.shape[0] - 1 + dy, 1 + dx:covered.shape[1] - 1 + dx]
        assert inside.sum() > 500 and not (inside & ~images[0]).any()
    gradient = np.tile(np.linspace(0.0, 1.0, 32, dtype=np.float32), (32, 1))
    plain = draw(renderer, *stage(displaced_blob(gradient, 0.3), floor=False))
    shifted_blob = displaced_blob(gradient, 0.3, offset=(0.5, 0.0))
    shifted = draw(renderer, *stage(shifted_blob, floor=False))
    assert np.abs(silhouette(plain).astype(int) - silhouette(shifted)).sum() > 100
    cpu = draw(renderer, *stage(shifted_blob, floor=False), method="cpu")
    assert np.mean(silhouette(cpu) != silhouette(shifted)) < 0.003


def test_a_displaced_subdivision_surface_draws_the_same_from_its_scene_file(renderer, tmp_path):
    """The surface, its creases and level, the material's displacement and its map survive a .glb."""
    from demoengine.io import load, save
    displaced = displaced_blob(np.full((8, 8), 255, np.uint8), 0.15)
    scene, camera = stage(displaced)
    before = draw(renderer, scene, camera)
    save(scene, tmp_path / "blob.glb")
    loaded = load(tmp_path / "blob.glb")
    primitive = loaded.find("blob").mesh.primitives[0]
    assert primitive.subdivision.adaptive and primitive.subdivision.level == 2
    assert primitive.material.params["displacement_scale"] == pytest.approx(0.15)
    np.testing.assert_array_equal(draw(renderer, loaded, loaded.find("camera")), before)


def test_a_displacement_map_on_a_plain_mesh_is_said_to_do_nothing(renderer):
    material = Material("pbr", {"displacement_scale": 0.2},
                        {"displacement_map": TextureRef(Texture(np.ones((4, 4), np.float32), colorspace="linear"))})
    mesh = plain_primitive(primitives.plane((1.0, 1.0)), material)
    with pytest.warns(RenderWarning, match="displacement"):
        draw(renderer, *stage(mesh, floor=False))


CUBE_COLORS = np.array([(0.9, 0.1, 0.1), (0.1, 0.8, 0.2), (0.1, 0.2, 0.9), (0.9, 0.8, 0.1), (0.8, 0.1, 0.8),
                        (0.1, 0.8, 0.8)])
#: A cube cage's faces, +x, -x, +y, -y, +z, -z, counter-clockwise from outside; corner 4x + 2y + z.
CUBE_QUADS = np.array([[4, 6, 7, 5], [0, 1, 3, 2], [2, 3, 7, 6], [0, 4, 5, 1], [1, 5, 7, 3], [0, 2, 6, 4]])


def colored_cube(face_varying: bool) -> tuple[Scene, Node, np.ndarray]:
    """A plain cube as an adaptive cage (every corner extraordinary, valence 3), unlit white: its six
    faces a colour each (face-varying), or its eight corners a colour each (vertex colours); seen from
    (1, 1, 1) through an orthographic camera, the +x, +y and +z faces in view. Returns the scene, the
    camera and its view-projection."""
    from demoengine.geometry.transforms import look_at
    from demoengine.scene import SubdivisionSurface
    corners = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float32)
    colors = {"face_varying": {"COLOR_0": np.repeat(CUBE_COLORS, 4, axis=0)}} if face_varying else {}
    surface = SubdivisionSurface(np.full(6, 4), CUBE_QUADS.reshape(-1), level=2, adaptive=True, **colors)
    attributes = {"POSITION": corners}
    if not face_varying:
        attributes["COLOR_0"] = np.c_[(corners + 1) * 0.4 + 0.1, np.ones(8)].astype(np.float32)
    cube = Primitive(attributes, surface.triangulate(), material=Material("unlit", {"color": (1, 1, 1, 1)}),
                     subdivision=surface)
    camera = looking_at("camera", (3.0, 3.0, 3.0), (0.0, 0.0, 0.0),
                        camera=Camera("orthographic", xmag=1.3, ymag=1.3))
    scene = Scene([Node("cube", mesh=Mesh([cube])), camera])
    return scene, camera, camera.camera.projection_matrix(1.0) @ look_at((3, 3, 3), (0, 0, 0))


def pixel_of(view_projection, point, size: int) -> tuple[int, int]:
    """The (row, column) a point is drawn at."""
    clip = view_projection @ np.r_[point, 1.0]
    x, y = clip[:2] / clip[3]
    return int(np.floor((1 - y) / 2 * size)), int(np.floor((x + 1) / 2 * size))


def srgb(linear) -> np.ndarray:
    from demoengine.colorspace import srgb_encode
    return srgb_encode(np.asarray(linear, np.float64))


@pytest.mark.parametrize("method", ["gpu", "cpu"])
def test_a_colour_a_face_is_drawn_on_its_faces_and_changes_at_their_borders(renderer, method):
    """Face-varying COLOR_0 on a cube cage: around each visible face's middle (on its axis) the face's
    colour exactly (unlit); from the +x face's middle to the +y face's the colour
    steps from one to the other within two pixels (each patch shows its own face's colour, not the
    colour of the patch that owns a shared vertex)."""
    size = 96
    scene, camera, view_projection = colored_cube(True)
    view = View(scene, camera, msaa=0, tessellation=TessellationOptions(method=method))
    image = renderer.render_image(view, (size, size))[..., :3].astype(np.float64) / 255.0
    middles = {0: np.array([1.0, 0, 0]), 2: np.array([0, 1.0, 0]), 4: np.array([0, 0, 1.0])}
    for face, axis in middles.items():
        row, column = pixel_of(view_projection, 0.6 * axis, size)
        np.testing.assert_allclose(image[row - 1:row + 2, column - 1:column + 2].reshape(-1, 3),
                                   np.broadcast_to(srgb(CUBE_COLORS[face]), (9, 3)), atol=1.5 / 255)
    start, end = (np.array(pixel_of(view_projection, 0.6 * middles[f], size)) for f in (0, 2))
    path = np.round(start + np.linspace(0.0, 1.0, 40)[:, None] * (end - start)).astype(int)
    line = image[path[:, 0], path[:, 1]]
    off = [np.abs(line - srgb(CUBE_COLORS[f])).max(axis=1) for f in (0, 2)]
    assert (np.minimum(*off) > 0.03).sum() <= 2
    assert (off[0] < 0.03).sum() > 5 and (off[1] < 0.03).sum() > 5


def test_vertex_colours_go_through_the_surface_alike_on_the_gpu_and_the_cpu(renderer):
    """COLOR_0 at the cage's vertices is carried (linearly over each face) by both tessellators: the
    two frames agree, and the colour varies over the surface (it is drawn, not white)."""
    scene, camera, _ = colored_cube(False)
    frames = [renderer.render_image(View(scene, camera, msaa=0, tessellation=TessellationOptions(method=m)),
                                    (64, 64))[..., :3].astype(np.float64) for m in ("gpu", "cpu")]
    covered = frames[0].sum(axis=2) > 0
    assert covered.mean() > 0.3 and np.ptp(frames[0][covered], axis=0).min() > 60
    assert np.abs(frames[0] - frames[1])[covered].mean() < 1.0


@pytest.mark.parametrize("method", ["gpu", "cpu"])
def test_seamed_texture_coordinates_map_each_face_its_own_square(renderer, method):
    """Face-varying TEXCOORD_0 on a cube cage, each face the whole of a texture of four quadrants (which
    one value a vertex cannot say: every corner is three faces' different corners): every visible face
    shows all four colours, on the GPU as on the CPU."""
    from demoengine.geometry.transforms import look_at
    from demoengine.scene import SubdivisionSurface
    quadrants = np.zeros((2, 2, 4), np.uint8)
    quadrants[..., 3] = 255
    quadrants[0, 0, :3], quadrants[0, 1, :3], quadrants[1, 0, :3], quadrants[1, 1, :3] = \
        (255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0)
    texture = TextureRef(Texture(quadrants), sampler=TextureSampler(filter="nearest", mipmaps=False))
    square = np.array([(0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)], np.float32)
    surface = SubdivisionSurface(np.full(6, 4), CUBE_QUADS.reshape(-1), level=2, adaptive=True,
                                 face_varying={"TEXCOORD_0": np.tile(square, (6, 1))})
    corners = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float32)
    cube = Primitive({"POSITION": corners}, surface.triangulate(),
                     material=Material("unlit", {"color": (1, 1, 1, 1)}, {"color_map": texture}), subdivision=surface)
    camera = looking_at("camera", (3.0, 3.0, 3.0), (0.0, 0.0, 0.0), camera=Camera("orthographic", xmag=1.3, ymag=1.3))
    scene = Scene([Node("cube", mesh=Mesh([cube])), camera])
    image = renderer.render_image(View(scene, camera, msaa=0, tessellation=TessellationOptions(method=method)),
                                  (96, 96))[..., :3].astype(np.int64)
    view_projection = camera.camera.projection_matrix(1.0) @ look_at((3.0, 3.0, 3.0), (0.0, 0.0, 0.0))
    for axis in range(3):  # the +x, +y and +z faces: around each face's centre, four quadrants
        centre = np.zeros(3)
        centre[axis] = 1.0
        clip = view_projection @ np.r_[centre, 1.0]
        x, y = ((clip[:2] / clip[3]) * [0.5, -0.5] + 0.5) * 96
        patch = image[int(y) - 6:int(y) + 7, int(x) - 6:int(x) + 7].reshape(-1, 3)
        seen = {tuple(c) for c in patch.tolist()}
        assert {(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0)} <= seen, (axis, seen)


def test_face_varying_data_is_checked_when_the_surface_is_made():
    from demoengine.scene import SubdivisionSurface
    with pytest.raises(ConfigError, match="face-varying TEXCOORD_3 is not one of"):
        SubdivisionSurface([4], [0, 1, 2, 3], face_varying={"TEXCOORD_3": np.zeros((4, 2))})
    with pytest.raises(ConfigError, match="of 2 values"):
        SubdivisionSurface([4], [0, 1, 2, 3], face_varying={"TEXCOORD_0": np.zeros((4, 3))})
    with pytest.raises(ConfigError, match=r"holds \(3, 3\); it takes one row a face corner \(4\) of 3 or 4"):
        SubdivisionSurface([4], [0, 1, 2, 3], face_varying={"COLOR_0": np.zeros((3, 3))})
    with pytest.raises(ConfigError, match="not finite"):
        SubdivisionSurface([4], [0, 1, 2, 3], face_varying={"COLOR_0": np.full((4, 3), np.nan)})
    kept = SubdivisionSurface([4], [0, 1, 2, 3], face_varying={"COLOR_0": np.ones((4, 4))}).face_varying["COLOR_0"]
    assert kept.dtype == np.float32 and not kept.flags.writeable
