"""Static batching (render/merging.py): what does not move is merged into
few draws, and nothing changes in the image. The reference for every frame
is the same scene drawn by a renderer that merges nothing
(``merge_budget=0``); a node that moves, hides, changes layers or values
after merging must draw as that renderer draws it."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.geometry.textures import checkerboard
from demoengine.output import write_image
from demoengine.render import Renderer, View
from demoengine.render.draws import normal_matrices
from demoengine.render.merging import (SETTLE_FRAMES, SORT_DIRECTIONS, chunk_runs, layout_signature,
                                       merged_geometry, sort_section, sorted_sections, spatial_order)
from demoengine.scene import Camera, Light, Material, Mesh, Node, Primitive, Scene, Texture, TextureRef

from scenes import placed, primitive

SIZE = (128, 96)
#: Pre-transformed positions round differently from the GPU's model * position: a few edge pixels
#: may differ by a step or two; the mean stays far below one step.
EDGE_STEPS, EDGE_SHARE, MEAN_STEPS = 3, 0.002, 0.02


def cubes_scene(count: int = 30, *, static: bool = False, seed: int = 4) -> Scene:
    """Cubes with random rotations, a colour each (a Material each), every fifth mirrored, and a checker
    textured slab; a shadowed sun, a camera looking at them."""
    rng = np.random.default_rng(seed)
    box = primitives.box((0.4, 0.4, 0.4))
    scene = Scene()
    for i in range(count):
        material = Material("blinn_phong", {"diffuse": tuple(map(float, rng.uniform(0.1, 1.0, 3))),
                                            "specular": (0.04, 0.04, 0.04), "shininess": 32.0})
        rotation = rng.normal(size=4)
        scene.add(Node(f"cube {i}", translation=tuple(rng.uniform(-2.0, 2.0, 3)),
                       rotation=tuple(rotation / np.linalg.norm(rotation)),
                       scale=(1.0, 1.0, -1.0) if i % 5 == 0 else (1.0, 1.0, 1.0),
                       mesh=Mesh([primitive(box, material, tangents=True)]), static=static))
    checker = Material("pbr", {"roughness": 0.6, "metallic": 0.0},
                       textures={"base_color_map": TextureRef(Texture(checkerboard(64, 8), name="checker"))})
    for i in range(2):
        scene.add(Node(f"slab {i}", translation=(2.0 * i - 1.0, -2.6, 0.0), static=static,
                       mesh=Mesh([primitive(primitives.box((1.9, 0.2, 4.0)), checker)])))
    scene.add(placed("sun", (3.0, 6.0, 2.0), (0.0, 0.0, 0.0),
                     light=Light("directional", intensity=3.0, cast_shadows=True)))
    scene.add(placed("camera", (0.0, 1.5, 7.5), (0.0, -0.3, 0.0), camera=Camera(fov_y=0.9)))
    return scene


def view_of(scene: Scene) -> View:
    return View(scene, next(n for n in scene.nodes if n.camera is not None))


def merged_scene(renderer, **options) -> tuple[Scene, View]:
    """A scene of static cubes and its view, drawn once by ``renderer`` (which merged it)."""
    scene = cubes_scene(static=True, **options)
    view = view_of(scene)
    renderer.render_image(view, SIZE)
    return scene, view


@pytest.fixture
def renderers(device):
    merging, apart = Renderer(device), Renderer(device, merge_budget=0)
    yield merging, apart
    merging.release()
    apart.release()


def assert_same_frame(got: np.ndarray, expected: np.ndarray, artifacts, name: str) -> None:
    difference = np.abs(got.astype(int) - expected.astype(int)).max(axis=2)
    share = float((difference > EDGE_STEPS).mean())
    if share > EDGE_SHARE or difference.mean() > MEAN_STEPS:
        write_image(artifacts / f"{name}-merged.png", got)
        write_image(artifacts / f"{name}-apart.png", expected)
        write_image(artifacts / f"{name}-diff.png", np.repeat(np.minimum(difference * 32, 255)[..., None], 3,
                                                             axis=2).astype(np.uint8))
    assert share <= EDGE_SHARE and difference.mean() <= MEAN_STEPS, (share, difference.mean())


def frames(renderer, view, count: int) -> np.ndarray:
    for _ in range(count):
        image = renderer.render_image(view, SIZE)
    return image


def test_static_nodes_merge_from_the_first_frame_and_draw_the_same_image(renderers, artifacts):
    merging, apart = renderers
    view = view_of(cubes_scene(static=True))
    got = merging.render_image(view, SIZE)
    stats = merging.last_stats
    assert stats.merged == 32 and stats.objects == 32
    expected = apart.render_image(view, SIZE)
    assert apart.last_stats.merged == 0
    # Two merge classes (the cubes, the slabs), each one chunk: one draw each in the shadow map and the frame.
    assert stats.draws == 4 and apart.last_stats.draws > stats.draws
    assert_same_frame(got, expected, artifacts, "static")
    assert expected.std() > 10  # a scene, not a clear colour


def test_nodes_that_stay_still_merge_after_settling(renderers, artifacts):
    merging, apart = renderers
    view = view_of(cubes_scene())
    merged = []
    for _ in range(SETTLE_FRAMES + 1):
        got = merging.render_image(view, SIZE)
        merged.append(merging.last_stats.merged)
    assert merged[:SETTLE_FRAMES - 1] == [0] * (SETTLE_FRAMES - 1) and merged[-1] == 32
    assert_same_frame(got, apart.render_image(view, SIZE), artifacts, "settled")


def test_a_node_moved_after_merging_draws_at_its_new_place(renderers, artifacts):
    merging, apart = renderers
    scene, view = merged_scene(merging)
    cube = scene.find("cube 3")
    before = apart.render_image(view, SIZE)
    cube.translation = (0.0, 0.2, 1.0)
    got = merging.render_image(view, SIZE)
    assert merging.last_stats.merged == 31
    expected = apart.render_image(view, SIZE)
    assert np.abs(expected.astype(int) - before.astype(int)).max() > 100  # the move shows
    assert_same_frame(got, expected, artifacts, "moved")
    # Posed where it is again (an animation at rest): it has not moved; settled, it is a class of one
    # unmerged drawable, which stays apart (one draw either way).
    for _ in range(SETTLE_FRAMES + 1):
        cube.translation = (0.0, 0.2, 1.0)
        got = merging.render_image(view, SIZE)
    assert merging.last_stats.merged == 31
    assert_same_frame(got, apart.render_image(view, SIZE), artifacts, "resettled")


def test_hidden_relayered_and_revalued_nodes_leave_their_chunk(renderers, artifacts):
    merging, apart = renderers
    scene, view = merged_scene(merging)
    nodes = {n.name: n for n in scene.nodes}
    nodes["cube 1"].visible = False
    nodes["cube 2"].layers = 2
    nodes["cube 4"].instance_params = {"diffuse": (1.0, 0.0, 1.0)}
    nodes["cube 6"].mesh.primitives[0].material.params["diffuse"] = (0.0, 1.0, 0.0)
    got = merging.render_image(view, SIZE)
    assert merging.last_stats.merged == 28
    expected = apart.render_image(view, SIZE)
    assert_same_frame(got, expected, artifacts, "left")
    magenta = np.all(np.abs(expected.astype(int)[..., :3] - (255, 0, 255)) < 90, axis=2)
    assert magenta.sum() > 20  # the revalued cube is in view, in its own colour
    shown = View(scene, view.camera, layers=2)
    assert_same_frame(merging.render_image(shown, SIZE), apart.render_image(shown, SIZE), artifacts, "layer")


def test_a_chunk_left_by_most_of_its_members_is_merged_again(renderers, artifacts):
    merging, apart = renderers
    scene, view = merged_scene(merging)
    cubes = [n for n in scene.nodes if n.name.startswith("cube")]
    for cube in cubes[:20]:
        cube.translation = tuple(np.asarray(cube.translation) + (0.0, 0.1, 0.0))
    merging.render_image(view, SIZE)
    # The cubes' chunk was dissolved; the ten that stayed are merged again at once, the twenty drawn apart.
    assert merging.last_stats.merged == 12 and len(scene.mirrors[merging][0].merges.chunks) == 2
    got = frames(merging, view, SETTLE_FRAMES)
    assert merging.last_stats.merged == 32
    assert_same_frame(got, apart.render_image(view, SIZE), artifacts, "again")


def test_the_budget_bounds_merged_vertices_and_the_rest_is_instanced(device, artifacts):
    scene = cubes_scene(static=True)
    view = view_of(scene)
    bounded, apart = Renderer(device, merge_budget=24 * 10), Renderer(device, merge_budget=0)
    try:
        got = bounded.render_image(view, SIZE)
        held = sum(c.primitive.vertex_count for c in scene.mirrors[bounded][0].merges.chunks)
        assert held <= 24 * 10 and bounded.last_stats.merged == held // 24 >= 8  # boxes of 24 vertices
        assert_same_frame(got, apart.render_image(view, SIZE), artifacts, "budget")
    finally:
        bounded.release()
        apart.release()
    with pytest.raises(ConfigError, match="merge_budget"):
        Renderer(device, merge_budget=-1)


def test_blended_skinned_and_lone_drawables_stay_apart(renderers):
    merging, _ = renderers
    scene = cubes_scene(count=4, static=True)
    glass = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 0.5)}, alpha_mode="blend")
    for i in range(3):
        scene.add(Node(f"glass {i}", translation=(i - 1.0, 1.0, 1.0), static=True,
                       mesh=Mesh([primitive(primitives.box((0.3, 0.3, 0.3)), glass)])))
    merging.render_image(view_of(scene), SIZE)
    chunks = scene.mirrors[merging][0].merges.chunks
    assert merging.last_stats.merged == 6 and len(chunks) == 2  # the four cubes, the two slabs
    assert all(c.primitive.material.alpha_mode == "opaque" for c in chunks)
    ribbon = Primitive({"POSITION": np.zeros((4, 3), np.float32), "_RIBBON": np.ones(4, np.float32)},
                       mode="lines")
    assert layout_signature(ribbon) is None
    assert layout_signature(primitive(primitives.box(), None)) == (("NORMAL", 3), ("POSITION", 3),
                                                                  ("TEXCOORD_0", 2))


def test_two_scenes_keep_their_own_chunks(renderers, artifacts):
    merging, apart = renderers
    first, second = cubes_scene(static=True, seed=1), cubes_scene(count=12, static=True, seed=2)
    for _ in range(2):
        for scene in (first, second):
            view = view_of(scene)
            assert_same_frame(merging.render_image(view, SIZE), apart.render_image(view, SIZE), artifacts,
                              f"scene-{len(scene.nodes)}")
    assert scene.mirrors[merging][0].merges.merged == 14


def test_merged_geometry_is_numpys_transform_of_each_drawable():
    """Positions by the model, normals by the normal matrix, tangents by the model with their sign, the
    per-instance values on every vertex, and a mirrored drawable's triangles wound the other way so that
    each face's winding normal still agrees with its transformed normal."""
    box = primitives.box((1.0, 2.0, 3.0))
    prim = primitive(box, None, tangents=True)
    models = np.stack([transforms.translation((1.0, 2.0, 3.0)) @ transforms.rotation((0.0, 1.0, 0.0), 1.2),
                       transforms.scaling((2.0, 1.0, -1.0))])
    normals, mirrored = normal_matrices(models)
    values = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 0.5, 1.0, 1.0]])
    attributes, indices, counts, index_counts = merged_geometry([(prim, models, normals, mirrored, values)])
    v = box.vertex_count
    assert counts.tolist() == [v, v] and index_counts.tolist() == [box.indices.size] * 2 == [len(indices) // 2] * 2
    for k in range(2):
        expected = box.positions @ models[k, :3, :3].T + models[k, :3, 3]
        np.testing.assert_allclose(attributes["POSITION"][k * v:(k + 1) * v], expected, atol=1e-5)
        np.testing.assert_allclose(attributes["NORMAL"][k * v:(k + 1) * v], box.normals @ normals[k].T, atol=1e-6)
        np.testing.assert_allclose(attributes["TANGENT"][k * v:(k + 1) * v, 3], 1.0)
        np.testing.assert_allclose(attributes["_INSTANCE_0"][k * v:(k + 1) * v], np.tile(values[k], (v, 1)))
    triangles = indices.reshape(-1, 3)
    p, n = attributes["POSITION"], attributes["NORMAL"]
    winding = np.cross(p[triangles[:, 1]] - p[triangles[:, 0]], p[triangles[:, 2]] - p[triangles[:, 0]])
    assert np.all(np.einsum("ij,ij->i", winding, n[triangles[:, 0]]) > 0)


def test_chunks_are_compact_runs_within_the_vertex_limit():
    counts = np.array([10, 10, 30, 5, 50, 1])
    runs = chunk_runs(counts, limit=30)
    assert [r.tolist() for r in runs] == [[0, 1], [2], [3], [4], [5]]
    assert all(counts[r].sum() <= 30 or len(r) == 1 for r in runs)
    rng = np.random.default_rng(0)
    centres = rng.uniform(0, 100, (4096, 3))
    ordered = centres[spatial_order(centres)]

    def volumes(points):
        return [np.prod(np.ptp(points[i:i + 64], axis=0)) for i in range(0, 4096, 64)]
    # Runs of 64 along the curve box a small part of the room (1/64 of it at best; 5% measured), where
    # runs in the input's random order box nearly all of it (91%).
    assert np.mean(volumes(ordered)) < 0.1 * 100.0 ** 3 < 0.2 * np.mean(volumes(centres))
    assert sorted(spatial_order(centres).tolist()) == list(range(4096))


def test_each_section_holds_every_triangle_once_its_drawables_along_its_direction():
    index_counts = np.array([3, 6, 3, 9])
    centres = np.array([[0.0, 0.0, 5.0], [0.0, 0.0, -1.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    sections, firsts = sorted_sections(index_counts, centres)
    sections = sections.reshape(len(SORT_DIRECTIONS), -1)
    owner = np.repeat(np.arange(4), index_counts)  # the drawable each index position belongs to
    for direction, section in zip(SORT_DIRECTIONS, sections):
        assert sorted(section.tolist()) == list(range(21))
        along = centres[owner[section]] @ direction
        assert np.all(np.diff(along) >= 0)
    # A camera looking down -z (the identity view) draws the section along -z: nearest first.
    assert np.allclose(SORT_DIRECTIONS[sort_section(np.eye(4))], (0.0, 0.0, -1.0))
    looking = transforms.look_at((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    assert np.allclose(SORT_DIRECTIONS[sort_section(looking)], np.full(3, 1 / np.sqrt(3)))


def test_a_chunks_draw_leaves_out_the_members_the_camera_does_not_see(device, artifacts):
    """Two rows of cubes far apart, one chunk: looking at one row, the chunk draws that row's triangles
    alone (one indirect multi-draw); looking into the empty middle of its box, none; either way the frame
    is the one drawn unmerged, and the same with every member drawn (what a GPU does)."""
    box = primitives.box((0.4, 0.4, 0.4))
    material = Material("blinn_phong", {"diffuse": (0.8, 0.3, 0.2), "specular": (0.04,) * 3, "shininess": 32.0})
    scene = Scene([Node(f"cube {i}", translation=(x, 0.0, 0.6 * i - 3.0), static=True,
                        mesh=Mesh([primitive(box, material)])) for i in range(11) for x in (-8.0, 8.0)])
    scene.add(placed("sun", (3.0, 6.0, 2.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=3.0)))
    camera = scene.add(placed("camera", (8.0, 2.0, 7.0), (8.0, 0.0, 0.0), camera=Camera(fov_y=0.8)))
    view = View(scene, camera)
    culling, whole, apart = (Renderer(device, cull_members=True), Renderer(device, cull_members=False),
                             Renderer(device, merge_budget=0))
    try:
        for name, target in (("row", (8.0, 0.0, 0.0)), ("middle", (0.0, 0.0, -20.0))):
            camera.matrix = np.linalg.inv(transforms.look_at((8.0 if name == "row" else 0.0, 2.0, 7.0), target))
            frames = [r.render_image(view, SIZE) for r in (culling, whole, apart)]
            drawn = [r.last_stats.triangles for r in (culling, whole, apart)]
            assert culling.last_stats.merged == 22 and len(scene.mirrors[culling][0].merges.chunks) == 1
            for got, label in ((frames[0], "culled"), (frames[1], "whole")):
                assert_same_frame(got, frames[2], artifacts, f"{name}-{label}")
            if name == "row":
                assert drawn[0] == drawn[2] == 11 * 12 < drawn[1] == 22 * 12  # the row's cubes; all of them
                assert frames[2].std() > 5
            else:
                assert drawn[0] == drawn[2] == 0 and drawn[1] == 22 * 12  # the box in view, no member
    finally:
        for renderer in (culling, whole, apart):
            renderer.release()


def test_commands_join_members_side_by_side_in_the_section():
    chunk = merged_scene_chunk()
    section = 2
    members = np.arange(len(chunk.rows))
    every = chunk.commands(section, members)
    assert len(every) == 1 and every[0, 0] == chunk.index_counts.sum() and every[0, 2] == section * \
        chunk.index_counts.sum()  # the whole section, one command
    some = np.array([0, 1, 5])
    commands = chunk.commands(section, some)
    assert commands[:, 0].sum() == chunk.index_counts[some].sum() and np.all(commands[:, 1] == 1)
    covered = np.concatenate([np.arange(f, f + c) for c, _, f, _, _ in commands.tolist()])
    wanted = np.concatenate([np.arange(f, f + c) for f, c in zip(chunk.firsts[section, some].tolist(),
                                                                   chunk.index_counts[some].tolist())])
    assert sorted(covered.tolist()) == sorted(wanted.tolist()) and np.all(np.diff(commands[:, 2]) > 0)
    assert len(chunk.commands(section, np.zeros(0, dtype=np.int64))) == 0


def merged_scene_chunk():
    """The chunk of a static scene's cubes, merged by a draw list outside any renderer."""
    from demoengine.render.draws import DrawList
    scene = cubes_scene(static=True)
    draw_list = DrawList(scene, Material("pbr"))
    return max(draw_list.merges.chunks, key=lambda c: len(c.rows))
