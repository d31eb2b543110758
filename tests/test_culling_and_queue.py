"""Vectorized culling against brute force, box transforms against corners,
and the queue's sort and batching rules."""

from __future__ import annotations

import numpy as np

from demoengine.geometry import transforms
from demoengine.geometry.bounds import transform_boxes
from demoengine.render.culling import boxes_in_frustum, frustum_planes
from demoengine.render.queue import PASS_BLEND, PASS_MASK, PASS_OPAQUE, build_draw_list, plan_batches, sort_draws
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
    material = np.array([0, 0, 1, 0, 0, 0, 0, 1])
    primitive = np.array([0, 0, 0, 0, 0, 0, 0, 0])
    depth = np.array([5.0, 1.0, 2.0, 0.5, 9.0, 8.0, 3.0, 1.0])
    order = sort_draws(pass_index, program, material, primitive, depth).tolist()
    # opaque: program 0 (material 0: 6 at 3, 4 at 9; material 1: 7 at 1, 2 at 2), then program 1 (1);
    # then masked (3); then blended back to front (5 at 8, 0 at 5).
    assert order == [6, 4, 7, 2, 1, 3, 5, 0]


def test_batches_are_runs_of_one_group_within_capacity_at_aligned_slots():
    groups = np.array([3, 3, 1, 1, 1, 1, 1, 3])
    plan = plan_batches(groups, capacity=2, align=4, first_slot=5)
    assert plan.group.tolist() == [3, 1, 1, 1, 3]
    assert plan.first.tolist() == [0, 2, 4, 6, 7]
    assert plan.count.tolist() == [2, 2, 2, 1, 1]
    assert plan.slot.tolist() == [8, 12, 16, 20, 24]
    assert plan.draw_slots.tolist() == [8, 9, 12, 13, 16, 17, 20, 24]
    assert plan.end_slot == 28
    assert plan_batches(np.array([], dtype=int), 4, 1, 3).end_slot == 3
    simple = plan_batches(np.array([0, 0, 0, 2]), capacity=1024, align=1)
    assert (simple.count.tolist(), simple.draw_slots.tolist(), simple.end_slot) == ([3, 1], [0, 1, 2, 3], 4)


def test_draw_list_groups_identical_primitive_material_pairs():
    positions = np.zeros((3, 3), np.float32)
    shared = Primitive({"POSITION": positions}, material=Material("unlit"))
    other = Primitive({"POSITION": positions + 1}, material=shared.material)
    mesh = Mesh([shared])
    scene = Scene([Node(f"n{i}", mesh=mesh) for i in range(5)] + [Node("o", mesh=Mesh([other]), cast_shadows=False)])
    draw_list = build_draw_list(scene, Material("pbr"))
    assert draw_list.count == 6
    assert len(draw_list.groups) == 2
    assert draw_list.group_index.tolist() == [0, 0, 0, 0, 0, 1]
    assert draw_list.casts_shadows.tolist() == [True] * 5 + [False]
    np.testing.assert_array_equal(draw_list.highs[5], [1, 1, 1])
