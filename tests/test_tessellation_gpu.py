"""Screen-space adaptive tessellation on the GPU (render/tessellation.py,
shaders/subdivision/tessellated.glsl): every vertex the GPU puts on a patch
side is the CPU's owner evaluation (within 1e-5 of the model's size) and the
same bits from every patch that shares it; the drawn surface is closed from
every view (drawn front faces only over a contrasting background, no
background pixel shows inside the silhouette), and patches outside the
frustum are dropped without changing a pixel."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import DeviceError
from demoengine.geometry.subdivision.tessellation import Levels, edge_vertices, evaluate_surface
from demoengine.geometry.transforms import look_at, perspective
from demoengine.gpu import Buffer, PipelineState, RenderTarget
from demoengine.render.tessellation import (TESSELLATED_STAGES, TessellatedPatches, capture_sides, draw_runs,
                                            tessellation_defines)
from demoengine.render.uniforms import pack_frame
from test_tessellation import case, random_levels

FACING = """#version 430 core
// Front faces white, back faces red, over black.
layout(location = 0) out vec4 frag_color;
void main() {
    frag_color = gl_FrontFacing ? vec4(1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
"""


@pytest.mark.parametrize("name,end_caps", [("ogre", "gregory"), ("prism", "bilinear"), ("sheet", "gregory")])
def test_side_vertices_are_the_cpu_owners_and_the_same_bits_from_every_patch(device, name, end_caps):
    mesh, tessellation = case(name, end_caps)
    levels = random_levels(tessellation, 5)
    sides, steps, positions = capture_sides(device, tessellation, mesh.positions, levels)
    grid = tessellation.grid_levels(levels)
    assert len(sides) == grid[:, :4].sum()  # every side vertex, each corner once
    key, patch, uv = edge_vertices(tessellation, sides, steps, tessellation.side_levels(levels)[sides])
    expected = evaluate_surface(tessellation.table, mesh.positions, patch, uv)[0]
    size = np.ptp(mesh.positions, axis=0).max()
    assert np.abs(positions - expected).max() < 1e-5 * size
    order = np.argsort(key, kind="stable")
    same = key[order][1:] == key[order][:-1]
    assert same.sum() > len(key) // 3
    bits = positions[order].astype(np.float32).view(np.uint32)
    np.testing.assert_array_equal(bits[1:][same], bits[:-1][same])


def around(positions):
    """The centre of ``positions`` and the radius that holds them all about it: where random views look."""
    centre = positions.mean(axis=0)
    return centre, np.linalg.norm(positions - centre, axis=1).max()


def random_view(rng, centre, radius):
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    distance = radius * rng.uniform(1.6, 6.0)
    up = [0.0, 1.0, 0.0] if abs(direction[1]) < 0.95 else [1.0, 0.0, 0.0]
    aim = centre + rng.uniform(-0.3, 0.3, 3) * radius
    return perspective(np.radians(45.0), 1.0, 0.05 * radius, 20.0 * radius) @ look_at(centre + direction * distance,
                                                                                   aim, up)


class FacingDraw:
    """The tessellated surface drawn white (front) and red (back) over black, with its levels for each view."""

    def __init__(self, device, tessellation, size=96):
        device.shaders.add_source("tests/facing.frag.glsl", FACING)
        self.device, self.tessellation, self.size = device, tessellation, size
        defines = {**tessellation_defines(tessellation), "SINGLE_INSTANCE": True}
        # One-sided (patches facing away dropped by the control stage) and two-sided programs.
        self.programs = {two: device.programs.get(**TESSELLATED_STAGES, fragment="tests/facing.frag.glsl",
                                                  defines={**defines, "DOUBLE_SIDED": two}) for two in (False, True)}
        instance = np.zeros(28, np.float32)
        instance[:16] = np.eye(4).T.ravel()
        instance[16:19], instance[20:23], instance[24:27] = (1, 0, 0), (0, 1, 0), (0, 0, 1)
        self.instance = Buffer(device, instance)
        self.patches = TessellatedPatches(device, tessellation)
        self.target = RenderTarget(device, (size, size), color=("rgba8",), depth="depth24")

    def draw(self, positions, view_projection, levels, displacement_bound: float = 0.0, cull="none",
             double_sided: bool | None = None):
        """One frame; the two-sided program unless culling back faces (``double_sided`` chooses). ``levels``:
        Levels, or (pixels a segment, maximum error) for levels the GPU makes."""
        program = self.programs[cull == "none" if double_sided is None else double_sided]
        frame = Buffer(self.device, pack_frame(np.eye(4), view_projection, (0, 0, 0), 1.0, (0, 0, 0), (0, 0, 0),
                                               0.0, (self.size, self.size)))
        try:
            if isinstance(levels, Levels):
                self.patches.update(positions, levels)
            else:
                self.patches.update_on_gpu(positions, np.eye(4), view_projection, self.size, *levels)
            self.target.clear((0.0, 0.0, 0.0, 1.0))
            self.target.use()
            self.device.state.apply(PipelineState(cull=cull))
            program.bind_block("Frame", frame)
            program.bind_block("Instances", self.instance)
            program.set("u_displacement_bound", float(displacement_bound))
            query = self.device.gl.query(primitives=True)
            with query:
                self.patches.draw(program)
            return self.target.read(), query.primitives
        finally:
            frame.release()

    def release(self):
        for resource in (self.target, self.patches, self.instance):
            resource.release()


def cracks(drawer, positions, view_projection, levels) -> int:
    """Background pixels inside the silhouette of the front faces alone: the
    silhouette is where the surface drawn with both faces covers a pixel and
    its eight neighbours (a pixel on the outline may be covered by a back
    face only); through a crack in a closed surface the culled inside shows
    the background."""
    both, _ = drawer.draw(positions, view_projection, levels)
    front, _ = drawer.draw(positions, view_projection, levels, cull="back")
    covered = np.pad(both[..., 0] > 128, 1)
    inside = np.ones_like(covered[1:-1, 1:-1])
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inside &= covered[1 + dy:covered.shape[0] - 1 + dy, 1 + dx:covered.shape[1] - 1 + dx]
    return int((inside & (front[..., 0] < 128)).sum()), int(inside.sum())


def test_the_drawn_surface_is_closed_from_fifty_random_views(device):
    """At the levels each view asks for; the same draw with one piece of
    each transition untied opens cracks, so the check can see one."""
    mesh, tessellation = case("ogre")
    centre, radius = around(mesh.positions)
    rng = np.random.default_rng(7)
    drawer = FacingDraw(device, tessellation)
    try:
        covered = 0
        for _ in range(50):
            view_projection = random_view(rng, centre, radius)
            levels = tessellation.levels(mesh.positions, np.eye(4), view_projection, drawer.size, 2.0, 0.5)
            holes, inside = cracks(drawer, mesh.positions, view_projection, levels)
            assert holes == 0
            covered += inside
        assert covered > 50 * 200
        broken = tessellation.uniform_levels(1)  # chords across from curves: gaps wider than a pixel's spacing
        pieces = broken.pieces.copy()
        tied = np.flatnonzero(np.bincount(tessellation.piece_group)[tessellation.piece_group] > 1)
        pieces[tied[::2]] = 6
        opened = sum(cracks(drawer, mesh.positions, random_view(rng, centre, radius / 3),
                            Levels(pieces, broken.interior))[0] for _ in range(6))
        assert opened > 0
    finally:
        drawer.release()


def level_bounds(tessellation, positions, model, view_projection, height, per_segment, max_error,
                 slack=(1e-5, 1e-5)):
    """The CPU's levels (pieces, grid) with its budgets (pixels a segment, maximum error) made looser
    and tighter by ``slack``: where a level's float64 value lies that near an integer (a tie float32
    may break either way) the two differ; elsewhere they are the level. The error's slack is wider: it
    bounds second differences of patch points, which float32 sums of stencils cancel in."""
    def at(sign):
        levels = tessellation.levels(positions, model, view_projection, height, per_segment * (1 + sign * slack[0]),
                                     None if max_error is None else max_error * (1 + sign * slack[1]))
        return levels.pieces, tessellation.grid_levels(levels)
    return at(1), at(-1)


@pytest.mark.parametrize("end_caps", ["gregory", "bilinear", "bspline"])
def test_gpu_levels_are_the_cpu_levels_from_fifty_random_views(device, end_caps):
    """The compute shaders' levels (render/patch_compute.py) are TessellationTable.levels' integers,
    every piece and every patch's six, with and without a maximum error, through a moved and scaled
    model, from 96 to 2160 pixels high (the caps reached): exactly, but where the CPU's float64
    value lies within 1e-5 of an integer (float32 may round such a tie either way: about one level in
    10,000), where the GPU's is one of the two. Their patch points are the CPU's within float32 rounding; the
    triangles counted on the GPU, read a frame late, are the frame before's gpu_triangles."""
    mesh, tessellation = case("ogre", end_caps)
    centre, radius = around(mesh.positions)
    rng = np.random.default_rng(11)
    patches = TessellatedPatches(device, tessellation)
    counted, ties, compared = [], 0, 0
    try:
        for view in range(50):
            model = np.eye(4)
            model[:3, :3] = np.diag(rng.uniform(0.5, 2.0, 3))
            model[:3, 3] = rng.normal(size=3) * radius
            view_projection = random_view(rng, model[:3, :3] @ centre + model[:3, 3], 0.6 * radius)
            height = float(rng.choice([96, 720, 2160]))
            per_segment = float(np.exp(rng.uniform(np.log(0.5), np.log(32.0))))
            max_error = None if view % 5 == 0 else float(np.exp(rng.uniform(np.log(0.01), 0.0)))
            arguments = (mesh.positions, model, view_projection, height, per_segment, max_error)
            expected = tessellation.levels(*arguments)
            (fewest, fewest_grid), (most, most_grid) = level_bounds(tessellation, *arguments)
            patches.update_on_gpu(*arguments)
            for made, exact, low, high in ((patches.piece_levels(), expected.pieces, fewest, most),
                                           (patches.grid_levels(), tessellation.grid_levels(expected),
                                            fewest_grid, most_grid)):
                sure = low == high
                np.testing.assert_array_equal(made[sure], exact[sure])
                assert np.all((low <= made) & (made <= high))
                ties += int((~sure).sum())
                compared += sure.size
            counted.append((patches.triangles(), int(tessellation.gpu_triangles(expected).sum())))
        regular, irregular = tessellation.table.control_points(np.c_[mesh.positions, np.ones(len(mesh.positions))])
        reference = np.concatenate([regular.reshape(-1, 4), irregular.reshape(-1, 4)])
        points = patches._points.read_array(np.float32, (-1, 4))[:len(reference)]  # (then less their origins)
        assert np.abs(points - reference).max() < 1e-6 * np.abs(reference).max()
    finally:
        patches.release()
    assert ties < 5e-4 * compared and max(made for _, made in counted) > 20 * tessellation.patch_count
    assert counted[0][0] == counted[0][1]
    assert all(abs(now - before[1]) <= 1e-3 * before[1] for (now, _), before in zip(counted[1:], counted))


def test_the_surface_at_gpu_levels_is_closed_and_draws_as_at_the_cpu_levels(device):
    """Drawn at the levels the compute shaders make from ten random views, the Ogre's cage has no
    crack, and its pixels are those drawn at the CPU's levels (the patch points are summed on the GPU
    in float32, so a pixel on an outline may flip: under 0.2% of them)."""
    mesh, tessellation = case("ogre")
    centre, radius = around(mesh.positions)
    rng = np.random.default_rng(5)
    drawer = FacingDraw(device, tessellation)
    try:
        for _ in range(10):
            view_projection = random_view(rng, centre, radius)
            holes, inside = cracks(drawer, mesh.positions, view_projection, (2.0, 0.5))
            assert holes == 0 and inside > 200
            on_gpu, _ = drawer.draw(mesh.positions, view_projection, (2.0, 0.5))
            on_cpu, _ = drawer.draw(mesh.positions, view_projection, tessellation.levels(
                mesh.positions, np.eye(4), view_projection, drawer.size, 2.0, 0.5))
            assert (on_gpu != on_cpu).any(axis=2).mean() < 2e-3
    finally:
        drawer.release()


def test_patches_outside_the_frustum_are_dropped_and_nothing_visible_is(device):
    mesh, tessellation = case("ogre")
    centre = mesh.positions.mean(axis=0)
    view = look_at(centre + [0.0, 0.5, 1.2], centre + [0.4, 0.5, 0.0])  # a close look at one shoulder
    view_projection = perspective(np.radians(30.0), 1.0, 0.05, 20.0) @ view
    drawer = FacingDraw(device, tessellation)
    try:
        levels = tessellation.uniform_levels(3)
        culled, culled_count = drawer.draw(mesh.positions, view_projection, levels)
        kept, kept_count = drawer.draw(mesh.positions, view_projection, levels, displacement_bound=1e30)
    finally:
        drawer.release()
    assert culled_count < 0.5 * kept_count
    np.testing.assert_array_equal(culled, kept)
    assert (kept[..., 1] > 128).sum() > 1000


def test_patches_facing_away_are_dropped_and_nothing_seen_is(device):
    """One-sided surfaces drop patches whose control hull's normal cone faces
    away from the eye: fewer primitives, the same pixels as the two-sided
    program drawn with the rasterizer culling back faces; a displaced surface
    keeps them (its normals tilt)."""
    mesh, tessellation = case("ogre")
    centre = mesh.positions.mean(axis=0)
    view_projection = perspective(np.radians(40.0), 1.0, 0.05, 20.0) @ look_at(centre + [0.4, 0.3, 4.0], centre)
    drawer = FacingDraw(device, tessellation)
    try:
        levels = tessellation.uniform_levels(2)
        one, one_count = drawer.draw(mesh.positions, view_projection, levels, cull="back", double_sided=False)
        two, two_count = drawer.draw(mesh.positions, view_projection, levels, cull="back", double_sided=True)
        _, displaced_count = drawer.draw(mesh.positions, view_projection, levels, 1e-3, cull="back",
                                         double_sided=False)
    finally:
        drawer.release()
    assert one_count < 0.8 * two_count and displaced_count >= two_count  # (the grown hulls keep a few more)
    np.testing.assert_array_equal(one, two)
    assert (one[..., 1] > 128).sum() > 1000


def test_draws_are_cut_to_what_the_driver_keeps():
    grid = np.tile([4, 4, 4, 4, 4, 4], (100, 1))  # 25 + 16 vertices a patch
    assert draw_runs(grid, None) == [(0, 100)]
    runs = draw_runs(grid, 41 * 10)
    assert runs[0] == (0, 10) and sum(count for _, count in runs) == 100
    assert all(first == sum(c for _, c in runs[:i]) for i, (first, _) in enumerate(runs))
    assert draw_runs(np.tile([64] * 6, (3, 1)), 10) == [(0, 1), (1, 1), (2, 1)]  # one patch at least


def test_drawing_before_an_update_is_an_error(device):
    _, tessellation = case("prism")
    patches = TessellatedPatches(device, tessellation)
    try:
        with pytest.raises(DeviceError):
            patches.draw(None)
    finally:
        patches.release()


def test_the_triangles_counted_are_the_ones_gl_tessellates(device):
    """GL's primitives-generated query over the two-sided surface seen whole (no patch dropped) equals
    TessellationTable.gpu_triangles at random levels, transitions and levels of 1 included (the count
    was twice the insides alone: 12% under and over)."""
    mesh, tessellation = case("prism")
    drawer = FacingDraw(device, tessellation)
    try:
        positions = mesh.positions
        centre = positions.mean(axis=0)
        radius = float(np.linalg.norm(positions - centre, axis=1).max())
        view_projection = perspective(np.radians(45.0), 1.0, 0.1, 100.0) @ look_at(centre + [0.0, 0.0, 5 * radius],
                                                                                  centre, (0.0, 1.0, 0.0))
        for seed, top in ((1, 2), (2, 9), (3, 30)):
            levels = random_levels(tessellation, seed, top)
            _, generated = drawer.draw(positions, view_projection, levels)
            assert generated == int(tessellation.gpu_triangles(levels).sum()), (seed, top)
    finally:
        drawer.release()
