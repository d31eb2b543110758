"""Ambient occlusion baked per vertex: the ray method against geometry whose
answer is known (an open floor, a box, a crease), its convergence, the
depth-map method against it, the scene file it writes and the command line,
and the surfaces that read it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.bake import bake_file, bake_mesh
from demoengine.cli import main
from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.geometry.occlusion import bake_occlusion, cosine_directions, hammersley, tangent_frames
from demoengine.io import read_asset, save
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.render.occlusion import bake_occlusion_depth_maps, sphere_directions
from demoengine.demos.content import looking_at
from demoengine.scene import Camera, Material, Mesh, Node, Primitive, Scene


def open_box(size: float = 1.0, segments: int = 8):
    """A box without its top: a floor and four walls, normals inward."""
    floor = primitives.plane((size, size), segments)
    parts = [(floor.positions, floor.normals, floor.indices)]
    for angle in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):  # walls: the floor turned up, facing the middle
        c, s = math.cos(angle), math.sin(angle)
        turn = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        up = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # the floor stood up: its +Y normal to +Z
        wall = (floor.positions @ up.T + [0.0, size / 2, -size / 2]) @ turn.T
        normals = (floor.normals @ up.T) @ turn.T
        parts.append((wall, normals, floor.indices))
    positions, normals, indices, base = [], [], [], 0
    for p, n, i in parts:
        positions.append(p)
        normals.append(n)
        indices.append(i + base)
        base += len(p)
    return np.concatenate(positions), np.concatenate(normals), np.concatenate(indices)


def floor_vertex(positions, normals, x: float, z: float) -> int:
    """The box floor's vertex nearest (x, 0, z) (walls share the floor's edge positions)."""
    on_floor = np.flatnonzero(normals[:, 1] > 0.5)
    return int(on_floor[np.argmin(np.linalg.norm(positions[on_floor] - [x, 0.0, z], axis=1))])


def test_the_sampling_is_cosine_weighted_and_the_frames_orthonormal():
    directions = cosine_directions(hammersley(4096))
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    assert directions[:, 2].mean() == pytest.approx(2.0 / 3.0, abs=2e-3)  # E[cos] under cos/pi is 2/3
    normals = np.random.default_rng(1).normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    t, s = tangent_frames(normals)
    for a, b in ((t, s), (t, normals), (s, normals)):
        np.testing.assert_allclose((a * b).sum(axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-12)


def test_an_open_floor_is_unoccluded_and_a_box_darkens_towards_its_corners():
    floor = primitives.plane((2.0, 2.0), 4)
    baked = bake_occlusion(floor.positions, floor.normals, floor.indices, rays=64)
    np.testing.assert_array_equal(baked.occlusion, 1.0)
    positions, normals, indices = open_box()
    box = bake_occlusion(positions, normals, indices, rays=1024)
    centre = floor_vertex(positions, normals, 0.0, 0.0)
    corner = floor_vertex(positions, normals, 0.375, 0.375)
    # The middle of a unit-deep unit box sees the sky through its opening: the
    # cosine-weighted view factor of the square opening from its centre, 0.5 deep.
    a = 0.5 / 1.0
    view_factor = 2 / math.pi * (a / math.sqrt(1 + a * a) * math.atan(a / math.sqrt(1 + a * a))) * 2
    assert box.occlusion[centre] == pytest.approx(view_factor, abs=0.03)
    assert box.occlusion[corner] < box.occlusion[centre] - 0.04  # beside two walls it is darker still


def test_the_error_falls_as_one_over_the_square_root_of_the_rays():
    positions, normals, indices = open_box(segments=6)
    reference = bake_occlusion(positions, normals, indices, rays=4096, seed=1).occlusion
    counts = (16, 64, 256, 1024)
    errors = [np.sqrt(np.mean((bake_occlusion(positions, normals, indices, rays=n, seed=2).occlusion - reference) ** 2))
              for n in counts]
    slope = np.polyfit(np.log(counts), np.log(errors), 1)[0]
    assert errors[0] > errors[-1] * 3
    assert -1.0 < slope < -0.4  # stratified sampling converges at least as fast as 1/sqrt(n)


def test_max_distance_and_offset_are_honoured():
    positions, normals, indices = open_box()
    centre = floor_vertex(positions, normals, 0.0, 0.0)
    near = bake_occlusion(positions, normals, indices, rays=256, max_distance=0.05).occlusion[centre]
    assert near == pytest.approx(1.0)  # the walls are half a metre away
    far = bake_occlusion(positions, normals, indices, rays=256).occlusion[centre]
    assert far < 0.7
    inside = bake_occlusion(positions, normals, indices, rays=64, offset=-0.01).occlusion
    floor = (normals[:, 1] > 0.5) & (np.abs(positions[:, [0, 2]]).max(axis=1) < 0.3)
    assert inside[floor].max() <= 1 / 64  # started under the floor, every ray hits it (one may slip along an edge)
    with pytest.raises(ConfigError, match="above 0"):
        bake_occlusion(positions, normals, indices, max_distance=0.0)


def test_bent_normals_lean_towards_the_open_side():
    positions, normals, indices = open_box()
    baked = bake_occlusion(positions, normals, indices, rays=512, bent_normals=True)
    bent = baked.bent_normals[floor_vertex(positions, normals, 0.375, 0.375)]
    assert bent[1] > 0.5 and bent[0] < -0.1 and bent[2] < -0.1  # up, away from the two walls
    np.testing.assert_allclose(np.linalg.norm(baked.bent_normals, axis=1), 1.0, atol=1e-5)


def test_depth_maps_agree_with_rays_away_from_contact(device):
    positions, normals, indices = open_box()
    rays = bake_occlusion(positions, normals, indices, rays=1024).occlusion
    maps = bake_occlusion_depth_maps(device, positions, normals, indices, directions=512).occlusion
    inner = (positions[:, 1] == 0) & (np.abs(positions[:, [0, 2]]).max(axis=1) < 0.4)  # the floor, off its edges
    assert np.abs(maps - rays)[inner].mean() < 0.03
    np.testing.assert_allclose(np.linalg.norm(sphere_directions(100), axis=1), 1.0)


def test_a_baked_file_keeps_its_occlusion_and_says_how(tmp_path, capsys):
    positions, normals, indices = open_box()
    mesh = Mesh([Primitive({"POSITION": positions.astype(np.float32), "NORMAL": normals.astype(np.float32)},
                           indices.astype(np.uint32), material=Material("pbr"))], name="box")
    source = tmp_path / "box.glb"
    save(Scene([Node("box", mesh=mesh)]), source)
    assert main(["bake-ao", str(source), str(tmp_path / "baked.glb"), "--rays", "128", "--max-distance", "2",
                 "--bent-normals", "--quiet"]) == 0
    primitive = read_asset(tmp_path / "baked.glb").meshes[0].primitives[0]
    assert primitive.baked_occlusion == {"rays": 128, "maxDistance": 2.0}
    expected = bake_occlusion(positions, normals, indices, rays=128, max_distance=2.0).occlusion
    np.testing.assert_allclose(primitive.attributes["_OCCLUSION"][:, 0], expected, atol=1e-6)
    assert primitive.attributes["_BENT_NORMAL"].shape == (len(positions), 3)
    assert "wrote" in capsys.readouterr().out


def test_the_depth_map_method_bakes_a_file_on_the_gpu(tmp_path, device):
    mesh = Mesh([Primitive({"POSITION": primitives.plane((1.0, 1.0), 2).positions},
                           primitives.plane((1.0, 1.0), 2).indices)], name="plane")
    baked = bake_mesh(mesh, rays=16, method="depth_maps", device=device)
    np.testing.assert_allclose(baked.occlusion, 1.0)  # normals made from the triangles, nothing above
    with pytest.raises(ConfigError, match="needs a GPU device"):
        bake_mesh(mesh, method="depth_maps")
    with pytest.raises(ConfigError, match="no triangle meshes"):
        empty = tmp_path / "empty.gltf"
        save(Scene([Node("lonely")]), empty)
        bake_file(empty, tmp_path / "out.glb")


def floor_and_wall(tmp_path):
    """A 2 m floor (mesh "floor", node "floor") and, as a second mesh, a 2 m wall standing on its
    +x edge (node "wall", turned and moved there), saved to a file: the two only occlude each other."""
    from demoengine.geometry import transforms
    plane = primitives.plane((2.0, 2.0), 8)

    def mesh(name):
        return Mesh([Primitive({"POSITION": plane.positions, "NORMAL": plane.normals}, plane.indices,
                               material=Material("pbr"))], name=name)
    stand = transforms.translation((1.0, 1.0, 0.0)) @ transforms.rotation((0.0, 0.0, 1.0), math.pi / 2)
    scene = Scene([Node("floor", mesh=mesh("floor")), Node("wall", mesh=mesh("wall"), matrix=stand)])
    return scene, save(scene, tmp_path / "room.glb")


def world_geometry(scene):
    """Every node's triangles in world space, joined: what the scene bake casts against."""
    positions, normals, indices, base = [], [], [], 0
    for node in scene.nodes:
        primitive = node.mesh.primitives[0]
        world = scene.world_matrix(node).astype(np.float64)
        positions.append(primitive.attributes["POSITION"] @ world[:3, :3].T + world[:3, 3])
        normals.append(primitive.attributes["NORMAL"] @ np.linalg.inv(world[:3, :3]))
        indices.append(primitive.indices.reshape(-1, 3).astype(np.int64) + base)
        base += len(positions[-1])
    return np.concatenate(positions), np.concatenate(normals), np.concatenate(indices)


def test_occlusion_comes_from_the_whole_scene(tmp_path, capsys):
    """A floor beside a wall, two meshes: baked as a scene, the floor darkens towards the wall (as the
    same triangles baked as one mesh say, vertex for vertex) and the wall towards the floor; alone, each
    is an open plane (1 everywhere); --mesh bakes one and leaves the other as it was."""
    scene, path = floor_and_wall(tmp_path)
    positions, normals, indices = world_geometry(scene)
    expected = bake_occlusion(positions, normals, indices, rays=128).occlusion
    assert main(["bake-ao", str(path), str(tmp_path / "scene.glb"), "--rays", "128", "--quiet"]) == 0
    baked = {m.name: m.primitives[0].attributes["_OCCLUSION"][:, 0] for m in read_asset(tmp_path / "scene.glb").meshes}
    count = len(baked["floor"])
    np.testing.assert_allclose(np.concatenate([baked["floor"], baked["wall"]]), expected, atol=1e-6)
    floor_x = scene.find("floor").mesh.primitives[0].attributes["POSITION"][:, 0]
    assert baked["floor"][floor_x > 0.7].mean() < 0.8 < baked["floor"][floor_x < -0.7].mean()
    assert baked["wall"].min() < 0.8 and count == len(baked["wall"])
    assert main(["bake-ao", str(path), str(tmp_path / "alone.glb"), "--rays", "64", "--alone", "--quiet"]) == 0
    for mesh in read_asset(tmp_path / "alone.glb").meshes:
        np.testing.assert_array_equal(mesh.primitives[0].attributes["_OCCLUSION"], 1.0)
    assert main(["bake-ao", str(path), str(tmp_path / "one.glb"), "--rays", "128", "--mesh", "wall", "--quiet"]) == 0
    one = {m.name: m.primitives[0].attributes for m in read_asset(tmp_path / "one.glb").meshes}
    assert "_OCCLUSION" not in one["floor"]
    np.testing.assert_allclose(one["wall"]["_OCCLUSION"][:, 0], expected[count:], atol=1e-6)
    assert main(["bake-ao", str(path), str(tmp_path / "x.glb"), "--mesh", "door", "--quiet"]) == 2
    assert "'floor', 'wall'" in capsys.readouterr().err


def test_a_mesh_shown_twice_takes_the_mean_of_its_instances(device, tmp_path):
    """One floor mesh under two nodes, one of them beside a wall: its vertices hold the mean of the two
    instances' occlusion, by rays and by depth maps alike, and the bent normals come back into the
    mesh's space (up, for a floor turned about its normal)."""
    from demoengine.bake import bake_scene
    from demoengine.geometry import transforms
    scene, _ = floor_and_wall(tmp_path)
    floor = scene.find("floor").mesh
    scene.add(Node("far floor", mesh=floor, matrix=transforms.translation((10.0, 0.0, 0.0))
                   @ transforms.rotation((0.0, 1.0, 0.0), 0.7)))
    positions, normals, indices = world_geometry(scene)
    alone = bake_occlusion(positions, normals, indices, rays=128).occlusion
    count = floor.primitives[0].vertex_count
    mean = (alone[:count] + alone[2 * count:]) / 2
    values = bake_scene(scene, [floor], rays=128, bent_normals=True)[floor]
    np.testing.assert_allclose(values.occlusion, mean, atol=1e-6)
    np.testing.assert_allclose(floor.primitives[0].attributes["_OCCLUSION"][:, 0], mean, atol=1e-6)
    bent = floor.primitives[0].attributes["_BENT_NORMAL"]
    assert np.all(bent[:, 1] > 0.3)
    maps = bake_scene(scene, [floor], rays=256, method="depth_maps", device=device)[floor].occlusion
    assert np.abs(maps - mean).mean() < 0.05


@pytest.mark.parametrize("surface,params", [("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0,
                                                     "roughness": 1.0}),
                                            ("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)})])
def test_surfaces_darken_their_ambient_light_by_the_baked_occlusion(device, surface, params):
    """A plane under a white sky with _OCCLUSION 0.25 on one half and 1 on the
    other: its ambient light is a quarter there."""
    plane = primitives.plane((2.0, 2.0), 8)
    occlusion = np.where(plane.positions[:, 0] < 0, 0.25, 1.0).astype(np.float32)
    primitive = Primitive({"POSITION": plane.positions, "NORMAL": plane.normals, "_OCCLUSION": occlusion},
                          plane.indices, material=Material(surface, params))
    camera = looking_at("camera", (0.0, 3.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                        camera=Camera(fov_y=0.5, near=0.5, far=10.0))
    view = View(Scene([Node("plane", mesh=Mesh([primitive])), camera]), camera,
                ambient=AmbientOptions((0.5, 0.5, 0.5), (0.5, 0.5, 0.5)), msaa=0)
    from scenes import hdr_frame
    renderer = Renderer(device)
    try:
        image = hdr_frame(renderer, view, (32, 32))[..., 0]
    finally:
        renderer.release()
    left, right = image[16, 4], image[16, 27]  # x < 0 is the image's left, seen from above with -Z up
    assert right > 0.1
    assert left == pytest.approx(0.25 * right, rel=0.05)


def test_a_baked_bent_normal_gathers_the_ambient_light_from_where_it_leans(device):
    """Under an environment lit from +X only, a floor facing up receives half
    of it; with a bent normal leaning to +X it gathers more, leaning to -X
    less, and without one it is as before (the bent normal is the open
    direction the diffuse light is looked up along)."""
    from scenes import hdr_frame
    from demoengine.geometry.cubemap import face_directions
    from demoengine.scene import Environment
    directions = face_directions(16)
    environment = Environment(np.where((directions[..., 0] > 0)[..., None], 1.0, 0.0) * np.ones(3), "east")
    plane = primitives.plane((2.0, 2.0), 2)

    def centre(bent):
        attributes = {"POSITION": plane.positions, "NORMAL": plane.normals}
        if bent is not None:
            attributes["_BENT_NORMAL"] = np.tile(np.float32(bent) / np.linalg.norm(bent), (plane.vertex_count, 1))
        primitive = Primitive(attributes, plane.indices, material=Material(
            "blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}))
        camera = looking_at("camera", (0.0, 3.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                            camera=Camera(fov_y=0.3, near=0.5, far=10.0))
        view = View(Scene([Node("plane", mesh=Mesh([primitive])), camera]), camera, environment=environment, msaa=0)
        renderer = Renderer(device)
        try:
            return float(hdr_frame(renderer, view, (16, 16))[8, 8, 0])
        finally:
            renderer.release()
    up, east, west = centre(None), centre((0.7, 1.0, 0.0)), centre((-0.7, 1.0, 0.0))
    assert up == pytest.approx(0.5, abs=0.03)
    assert east > up + 0.1 > west + 0.2
    assert centre((0.0, 1.0, 0.0)) == pytest.approx(up, abs=1e-4)


def test_the_command_line_bakes_with_the_bakes_own_default(tmp_path, capsys, monkeypatch):
    """Without --rays, bake-ao uses (and its help states) geometry/occlusion.py's DEFAULT_RAYS, not a
    number of its own."""
    from demoengine.cli import build_parser
    from demoengine.geometry import occlusion
    monkeypatch.setattr(occlusion, "DEFAULT_RAYS", 24)
    positions, normals, indices = open_box()
    mesh = Mesh([Primitive({"POSITION": positions.astype(np.float32), "NORMAL": normals.astype(np.float32)},
                           indices.astype(np.uint32), material=Material("pbr"))], name="box")
    source = tmp_path / "box.glb"
    save(Scene([Node("box", mesh=mesh)]), source)
    assert main(["bake-ao", str(source), str(tmp_path / "baked.glb"), "--method", "rays", "--quiet"]) == 0
    assert "from 24 rays a vertex" in capsys.readouterr().out
    assert read_asset(tmp_path / "baked.glb").meshes[0].primitives[0].baked_occlusion["rays"] == 24
    bake = build_parser()._subparsers._group_actions[0].choices["bake-ao"]
    assert "(default 24)" in bake.format_help()
