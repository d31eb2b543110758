"""Vectorized culling against brute force, box transforms against corners,
and the queue's sort and batching rules."""

from __future__ import annotations

import numpy as np

from demoengine.geometry import primitives, transforms
from demoengine.geometry.bounds import transform_boxes
from demoengine.render.culling import boxes_in_frustum, cull, frustum_planes
from demoengine.render.draws import (PASS_BLEND, PASS_MASK, PASS_OPAQUE, DrawList, array_memory, geometry_key,
                                     normal_matrices)
from demoengine.render.queue import plan_batches, sort_draws
from demoengine.scene import Material, Mesh, Node, Primitive, Scene

CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float64)


def random_frustum(rng):
    eye = rng.uniform(-20, 20, 3)
    target = eye + rng.normal(size=3)
    proj = transforms.perspective(rng.uniform(0.3, 2.0), rng.uniform(0.5, 2.5), rng.uniform(0.05, 1.0),
                                  rng.uniform(5.0, 60.0))
    return proj.astype(np.float64) @ transforms.look_at(eye, target).astype(np.float64)


def test_culling_agrees_with_a_brute_force_corner_test():
    rng = np.random.default_rng(0)
    for _ in range(20):
        view_projection = random_frustum(rng)
        centre = rng.uniform(-30, 30, size=(2000, 3))
        size = rng.uniform(0.01, 6.0, size=(2000, 3))
        lows, highs = centre - size / 2, centre + size / 2
        kept = boxes_in_frustum(frustum_planes(view_projection), lows, highs)
        # Brute force: a box is outside when all 8 corners are outside the same clip plane.
        corners = lows[:, None, :] + (highs - lows)[:, None, :] * CORNERS[None]
        clip = np.concatenate([corners, np.ones((*corners.shape[:2], 1))], -1) @ view_projection.T
        x, y, z, w = np.moveaxis(clip, -1, 0)
        outside = np.zeros(len(lows), dtype=bool)
        for side in (x + w, w - x, y + w, w - y, z + w, w - z):
            outside |= np.all(side < 0, axis=1)
        np.testing.assert_array_equal(kept, ~outside)


def test_no_box_with_a_visible_point_is_culled():
    rng = np.random.default_rng(1)
    total_seen = 0
    for _ in range(10):
        view_projection = random_frustum(rng)
        centre = rng.uniform(-30, 30, size=(3000, 3))
        size = rng.uniform(0.01, 4.0, size=(3000, 3))
        lows, highs = centre - size / 2, centre + size / 2
        kept = boxes_in_frustum(frustum_planes(view_projection), lows, highs)
        points = lows[:, None, :] + (highs - lows)[:, None, :] * rng.random(size=(3000, 64, 3))
        clip = np.concatenate([points, np.ones((3000, 64, 1))], -1) @ view_projection.T
        inside = np.all(np.abs(clip[..., :3]) <= clip[..., 3:4], axis=-1) & (clip[..., 3] > 0)
        seen = inside.any(axis=1)
        assert np.all(kept[seen])
        total_seen += int(seen.sum())
    assert total_seen > 100  # the test looked at real visible boxes


def test_transformed_boxes_are_the_boxes_of_the_transformed_corners():
    rng = np.random.default_rng(2)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = transforms.compose_trs(rng.normal(size=(50, 3)), q, rng.uniform(0.2, 3, size=(50, 3)))
    lows = rng.normal(size=(50, 3))
    highs = lows + rng.uniform(0.1, 2, size=(50, 3))
    lo, hi = transform_boxes(m, lows, highs)
    corners = lows[:, None] + (highs - lows)[:, None] * CORNERS[None]
    world = np.einsum("nij,nkj->nki", m[:, :3, :3], corners) + m[:, None, :3, 3]
    np.testing.assert_allclose(lo, world.min(axis=1), atol=1e-9)
    np.testing.assert_allclose(hi, world.max(axis=1), atol=1e-9)


def test_sort_orders_opaque_by_state_then_front_to_back_and_blended_back_to_front():
    #                 0  1  2  3  4  5  6  7
    pass_index = np.array([PASS_BLEND, PASS_OPAQUE, PASS_OPAQUE, PASS_MASK, PASS_OPAQUE, PASS_BLEND, PASS_OPAQUE, PASS_OPAQUE])
    program = np.array([0, 1, 0, 0, 0, 1, 0, 0])
    group = np.array([0, 0, 1, 0, 0, 0, 0, 1])
    depth = np.array([5.0, 1.0, 2.0, 0.5, 9.0, 8.0, 3.0, 1.0])
    order = sort_draws(pass_index, program, group, depth).tolist()
    # opaque: program 0 (group 0: 6 at 3, 4 at 9; group 1: 7 at 1, 2 at 2), then program 1 (1);
    # then masked (3); then blended back to front (5 at 8, 0 at 5).
    assert order == [6, 4, 7, 2, 1, 3, 5, 0]


def test_batches_are_runs_of_one_group_within_capacity_at_aligned_offsets():
    groups = np.array([3, 3, 1, 1, 1, 1, 1, 3])
    strides = np.array([0, 48, 0, 16])     # bytes per instance, per group
    capacities = np.array([0, 2, 0, 2])
    plan = plan_batches(groups, strides, capacities, align=64, start=5)
    assert plan.group.tolist() == [3, 1, 1, 1, 3]
    assert plan.first.tolist() == [0, 2, 4, 6, 7]
    assert plan.count.tolist() == [2, 2, 2, 1, 1]
    # each batch at a multiple of 64 bytes, after the last one's instances
    assert plan.offset.tolist() == [64, 128, 256, 384, 448]
    assert plan.draw_offsets.tolist() == [64, 80, 128, 176, 256, 304, 384, 448]
    assert plan.end == 512
    assert plan_batches(np.array([], dtype=int), strides, capacities, 16, 3).end == 16
    simple = plan_batches(np.array([0, 0, 0, 2]), np.array([16, 0, 16]), np.array([1024, 0, 1024]), align=16)
    assert (simple.count.tolist(), simple.draw_offsets.tolist(), simple.end) == ([3, 1], [0, 16, 32, 48], 64)


def test_draw_list_groups_draws_that_one_instanced_draw_can_take():
    positions = np.zeros((3, 3), np.float32)
    shared = Primitive({"POSITION": positions}, material=Material("unlit"))
    other = Primitive({"POSITION": positions + 1}, material=shared.material)
    mesh = Mesh([shared])
    # own materials that differ only in a per-instance parameter batch with the shared one
    coloured = [Primitive({"POSITION": positions}, material=Material("unlit", {"color": (i / 4, 0, 0, 1)}))
                for i in range(2)]
    textured = Primitive({"POSITION": positions}, material=Material("unlit", alpha_mode="blend"))
    nodes = [Node(f"n{i}", mesh=mesh) for i in range(5)] + [Node("o", mesh=Mesh([other]), cast_shadows=False)]
    nodes += [Node("mirror", mesh=mesh, scale=(-1, 1, 1)), Node("blend", mesh=Mesh([textured]))]
    scene = Scene(nodes)
    scene.update()
    draw_list = DrawList(scene, Material("pbr"))
    assert draw_list.count == 8
    groups = draw_list.group_of.tolist()
    assert len(set(groups[:5])) == 1 and len(set(groups)) == 4     # shared; other; mirrored; blended
    assert draw_list.groups[groups[6]].mirrored and not draw_list.groups[groups[0]].mirrored
    assert draw_list.casts.tolist() == [True] * 5 + [False, True, False]  # a blended surface casts none
    np.testing.assert_array_equal(draw_list.highs[5], [1, 1, 1])
    same_class = Scene([Node(f"c{i}", mesh=Mesh([p])) for i, p in enumerate(coloured)])
    same_class.update()
    coloured_list = DrawList(same_class, Material("pbr"))
    assert len(coloured_list.groups) == 1
    np.testing.assert_allclose(coloured_list.instance_values[:, 0], [0.0, 0.25])


def test_normal_matrices_are_the_inverse_transpose_up_to_scale():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    scales = rng.uniform(0.2, 3, size=(40, 3)) * rng.choice([-1.0, 1.0], size=(40, 3))
    m = transforms.compose_trs(rng.normal(size=(40, 3)), q, scales)
    normals, mirrored = normal_matrices(m)
    expected = np.linalg.inv(m[:, :3, :3]).transpose(0, 2, 1)
    for got, want in zip(normals, expected):
        ratio = got / want
        np.testing.assert_allclose(ratio, ratio.flat[0], rtol=1e-6)
        assert ratio.flat[0] > 0  # the same direction, mirrored or not
    np.testing.assert_array_equal(mirrored, np.prod(np.sign(scales), axis=1) < 0)


def test_refresh_regroups_only_when_a_batch_class_changes():
    box = primitives.box()
    arrays = {"POSITION": box.positions}
    materials = [Material("pbr", {"base_color": (0.5, 0.5, 0.5, 1.0), "roughness": 0.5}) for _ in range(3)]
    scene = Scene([Node(f"n{i}", mesh=Mesh([Primitive(arrays, box.indices, material=m)]))
                   for i, m in enumerate(materials)])
    scene.update()
    draws = DrawList(scene, Material("pbr"))
    assert len(draws.groups) == 1
    grouping = draws.grouping
    materials[1].params["base_color"] = (1.0, 0.0, 0.0, 1.0)  # per instance: the same batch
    draws.refresh(scene)
    assert draws.grouping == grouping and draws.instance_values[1, :4].tolist() == [1.0, 0.0, 0.0, 1.0]
    materials[2].params["roughness"] = 0.9  # shared by a batch: material 2 leaves it
    draws.refresh(scene)
    assert len(draws.groups) == 2 and draws.group_of.tolist() == [0, 0, 1]
    materials[2].params["roughness"] = 0.5
    draws.refresh(scene)
    assert len(draws.groups) == 1
    scene.find("n0").translation = (3.0, 0.0, 0.0)  # moved rows only: new matrices and boxes
    scene.update()
    draws.refresh(scene)
    np.testing.assert_allclose(draws.world_lows[0], [2.5, -0.5, -0.5])
    np.testing.assert_allclose(draws.base[0, 12:15], [3.0, 0.0, 0.0])  # the model's last column


def test_geometry_keys_see_shared_memory_through_views():
    positions = np.zeros((8, 3), np.float32)
    a = Primitive({"POSITION": positions})
    b = Primitive({"POSITION": positions.reshape(8, 3)})
    c = Primitive({"POSITION": positions.copy()})
    assert geometry_key(a) == geometry_key(b) != geometry_key(c)
    owner, _ = array_memory(positions[2:])
    assert owner is positions


def test_culling_the_candidates_alone_is_the_whole_test_masked():
    rng = np.random.default_rng(3)
    lows = rng.uniform(-20, 20, (500, 3))
    highs = lows + rng.uniform(0.1, 3.0, (500, 3))
    planes = frustum_planes(transforms.perspective(1.0, 1.5, 0.1, 30.0))
    candidates = rng.random(500) < 0.4
    kept = cull(planes, lows, highs, candidates)
    np.testing.assert_array_equal(kept, candidates & boxes_in_frustum(planes, lows, highs))
    assert 0 < kept.sum() < candidates.sum()
    assert not cull(planes, lows, highs, np.zeros(500, dtype=bool)).any()
