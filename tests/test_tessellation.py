"""Screen-space adaptive tessellation on the CPU (geometry/subdivision/
tessellation.py): every vertex on a patch side has one name and one owner
whose evaluation is the same point as the drawing patch's own; the CPU
tessellator's mesh is closed wherever the control mesh is; the levels follow
the screen (length, distance, the asked error) and keep transitions tied;
the tessellated surface stays within the asked error of the limit surface."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.spatial import cKDTree

from demoengine.demos.ogre_character import ogre_cage
from demoengine.errors import ConfigError
from demoengine.geometry.subdivision import build_patch_table
from demoengine.geometry.subdivision.tessellation import (MAX_LEVEL, Levels, build_tessellation, edge_vertices,
                                                          evaluate_surface, owner_parameters, screen_error,
                                                          tessellate)
from demoengine.geometry.transforms import look_at, perspective
from test_patches_gpu import open_sheet
from test_subdivision import prism


@functools.lru_cache(maxsize=None)
def case(name: str, end_caps: str = "gregory"):
    mesh = {"ogre": lambda: ogre_cage().control_mesh(), "prism": lambda: prism(5), "sheet": open_sheet}[name]()
    table = build_patch_table(mesh, 3 if name == "ogre" else 2, end_caps=end_caps)
    return mesh, build_tessellation(table, mesh.level(0))


def random_levels(tessellation, seed: int, top: int = 9) -> Levels:
    """Levels as a frame could make them: random, tied where the table ties pieces."""
    rng = np.random.default_rng(seed)
    pieces = rng.integers(1, top, tessellation.piece_count)
    return Levels(pieces[tessellation.piece_group], rng.integers(1, top, tessellation.patch_count))


def edge_uses(indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each distinct triangle edge and how many triangles use it."""
    tri = indices.astype(np.int64)
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0, return_counts=True)


def every_side_vertex(tessellation, levels: Levels):
    sides = tessellation.side_levels(levels)
    side = np.repeat(np.arange(len(sides)), sides + 1)
    step = np.arange(len(side)) - np.repeat(np.cumsum(sides + 1) - (sides + 1), sides + 1)
    return side, step, sides[side]


@pytest.mark.parametrize("name,end_caps", [("ogre", "gregory"), ("prism", "gregory"), ("prism", "bilinear"),
                                           ("sheet", "gregory")])
def test_every_side_vertex_has_one_name_and_its_owner_evaluates_the_same_point(name, end_caps):
    """Owner mapping: the owner's (patch, u, v) is the point the drawing
    patch means at its own (u, v) (to rounding; bilinear end caps do not
    meet their neighbours, so there only between regular patches, and the
    shared vertices are what keeps them closed); one point, one key (so no
    two patches can evaluate it apart); different keys, different points."""
    assert_side_vertices_owned(*case(name, end_caps), end_caps)


def assert_side_vertices_owned(mesh, tessellation, end_caps: str = "gregory") -> None:
    """Every side vertex at random levels: its owner evaluates the point the drawing patch means, one key a point."""
    levels = random_levels(tessellation, 3)
    side, step, level = every_side_vertex(tessellation, levels)
    key, patch, uv = edge_vertices(tessellation, side, step, level)
    owned = evaluate_surface(tessellation.table, mesh.positions, patch, uv)[0]
    drawn = evaluate_surface(tessellation.table, mesh.positions, side // 4, owner_parameters(side, step, level))[0]
    size = np.ptp(mesh.positions, axis=0).max()
    regular = len(tessellation.table.regular_faces)
    meets = np.full(len(key), True) if end_caps == "gregory" else (patch < regular) & (side // 4 < regular)
    assert meets.sum() > len(key) // 2
    assert np.abs(owned - drawn)[meets].max() < 1e-9 * size
    unique_keys, first = np.unique(key, return_index=True)
    assert len(unique_keys) < len(key)  # points are shared between patches
    points = owned[first]
    close = cKDTree(points).query_pairs(1e-7 * size)
    assert not close, f"{len(close)} points under two names"


@pytest.mark.parametrize("name", ["ogre", "prism", "sheet"])
@pytest.mark.parametrize("seed", [0, 1])
def test_the_cpu_tessellation_is_closed_wherever_the_control_mesh_is(name, seed):
    mesh, tessellation = case(name)
    levels = random_levels(tessellation, seed) if seed else tessellation.uniform_levels(3)
    result = tessellate(tessellation, mesh.positions, levels)
    _, uses = edge_uses(result.indices)
    if name == "sheet":  # one boundary: edges used once lie on it, nowhere else has a hole
        assert set(np.unique(uses)) == {1, 2}
        vertices = len(result.values)
        assert vertices - len(uses) + len(result.indices) == 1  # Euler characteristic of a disc
    else:
        assert set(np.unique(uses)) == {2}
        assert len(result.values) - len(uses) + len(result.indices) == 2
    # Triangles face the way their normals do: counter-clockwise about them.
    tri = result.values[result.indices.astype(np.int64), :3]
    faces = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.mean(np.einsum("ij,ij->i", faces, result.normals[result.indices[:, 0]]) > 0) > 0.99


def test_untied_transition_levels_would_open_the_mesh():
    """The tie is what holds transitions shut: the same tessellator fed one
    piece of a transition side with a different factor leaves edges used once."""
    mesh, tessellation = case("ogre")
    levels = tessellation.uniform_levels(2)
    pieces = levels.pieces.copy()
    tied = np.flatnonzero(np.bincount(tessellation.piece_group)[tessellation.piece_group] > 1)
    pieces[tied[::2]] = 3
    result = tessellate(tessellation, mesh.positions, Levels(pieces, levels.interior))
    assert 1 in edge_uses(result.indices)[1]


def camera(distance: float, aspect: float = 16 / 9):
    mesh, _ = case("ogre")
    centre = mesh.positions.mean(axis=0)
    view = look_at(centre + [0.0, 0.3, distance], centre, [0.0, 1.0, 0.0])
    return perspective(np.radians(40.0), aspect, 0.1, 100.0) @ view


def piece_lengths(mesh, tessellation, view_projection, height):
    """Each piece's length in pixels, measured independently: its owner side evaluated at thirds,
    chords summed, at the nearest third's distance."""
    owner = tessellation.piece_owner
    points = [evaluate_surface(tessellation.table, mesh.positions, owner // 4,
                               owner_parameters(owner, np.full(len(owner), k), np.full(len(owner), 3)))[0]
              for k in range(4)]
    clip = [np.c_[p, np.ones(len(p))] @ np.asarray(view_projection, np.float64).T for p in points]
    w = np.min([c[:, 3] for c in clip], axis=0)
    scale = 0.5 * height * np.linalg.norm(np.asarray(view_projection, np.float64)[1, :3]) / w
    return sum(np.linalg.norm(points[k + 1] - points[k], axis=1) for k in range(3)) * scale


def test_levels_follow_the_length_on_screen():
    mesh, tessellation = case("ogre")
    tied = np.bincount(tessellation.piece_group)[tessellation.piece_group] > 1
    for distance, height, pixels in ((4.0, 720, 4.0), (8.0, 720, 4.0), (4.0, 1440, 8.0), (2.0, 720, 2.0)):
        levels = tessellation.levels(mesh.positions, np.eye(4), camera(distance), height, pixels)
        wanted = np.clip(np.ceil(piece_lengths(mesh, tessellation, camera(distance), height) / pixels), 1,
                         np.where(tied, MAX_LEVEL // 2, MAX_LEVEL))
        expected = np.zeros(tessellation.piece_count)
        np.maximum.at(expected, tessellation.piece_group, wanted)
        assert np.mean(levels.pieces == expected[tessellation.piece_group]) > 0.999
        assert levels.pieces.max() > 2
    near = tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 4.0)
    far = tessellation.levels(mesh.positions, np.eye(4), camera(8.0), 720, 4.0)
    long = near.pieces >= 6
    assert long.sum() > 100 and np.all(np.abs(far.pieces[long] - near.pieces[long] / 2) <= 1.5)
    # A scaled model is the same as a nearer camera.
    scaled = tessellation.levels(mesh.positions, np.diag([2.0, 2.0, 2.0, 1.0]), camera(8.0) @ np.diag(
        [0.5, 0.5, 0.5, 1.0]), 720, 4.0)
    np.testing.assert_array_equal(scaled.pieces, far.pieces)
    # Pieces under one transition side always share their factor, and sides are factor x pieces.
    for levels in (near, far):
        assert np.all(levels.pieces == levels.pieces[tessellation.piece_group])
        count = 1 + (tessellation.side_pieces[:, 1] >= 0)
        np.testing.assert_array_equal(tessellation.side_levels(levels),
                                      levels.pieces[tessellation.side_pieces[:, 0]] * count)
    # Behind the eye counts as very long: the most segments.
    behind = tessellation.levels(mesh.positions, np.eye(4), camera(-0.2), 720, 4.0)
    assert behind.pieces.max() == MAX_LEVEL


def test_the_error_rule_raises_levels_where_the_surface_bends():
    mesh, tessellation = case("ogre")
    plain = tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 1000.0)
    tight = tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 1000.0, max_error=0.25)
    loose = tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 1000.0, max_error=1.0)
    assert plain.pieces.max() == 1 and plain.interior.max() == 1
    assert tight.pieces.sum() > loose.pieces.sum() > plain.pieces.sum()
    assert tight.interior.sum() > loose.interior.sum()
    # Every side carries at least its patch's inside (a transition side's pieces half of it each, rounded
    # up: rounded down, an odd inside would meet a side one segment short).
    assert np.all(tessellation.side_levels(tight) >= np.repeat(tight.interior, 4))
    at_transitions = (tessellation.side_pieces[:, 1] >= 0).reshape(-1, 4).any(axis=1)
    assert np.any(tight.interior[at_transitions] % 2 == 1)  # odd insides meet transition sides here
    with pytest.raises(ConfigError):
        tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 0.0)
    with pytest.raises(ConfigError):
        tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 4.0, max_error=-1.0)


def test_levels_forced_to_the_most_stay_within_gl_and_keep_transitions_tied():
    """At a tiny pixels_per_segment and error every level is the most it may be: a piece 64 segments,
    one under a transition side 32 (the side, cut into twice that, 64: GL's least maximum), every inside
    64, and every patch's grid at least its own inside level (the mistakes: the 32 cap, the inside's own
    level in grid_levels)."""
    mesh, tessellation = case("ogre")
    levels = tessellation.levels(mesh.positions, np.eye(4), camera(4.0), 720, 1e-3, max_error=1e-3)
    tied = np.bincount(tessellation.piece_group)[tessellation.piece_group] > 1
    assert tied.any() and (~tied).any()
    np.testing.assert_array_equal(levels.pieces, np.where(tied, MAX_LEVEL // 2, MAX_LEVEL))
    sides = tessellation.side_levels(levels)
    transition = tessellation.side_pieces[:, 1] >= 0
    assert np.all(sides[transition] == MAX_LEVEL) and sides.max() == MAX_LEVEL  # twice 32: within GL's 64
    np.testing.assert_array_equal(sides[~transition], levels.pieces[tessellation.side_pieces[~transition, 0]])
    assert levels.interior.max() == MAX_LEVEL
    grid = tessellation.grid_levels(levels)
    assert grid.max() <= MAX_LEVEL
    # Levels whose insides are finer than their sides (a caller's own, or a frame's fixed level): the grid
    # takes the inside's level.
    free = random_levels(tessellation, 4, top=12)
    inside, sides = tessellation.grid_levels(free)[:, 4:], tessellation.side_levels(free).reshape(-1, 4)
    assert np.all(inside >= free.interior[:, None])
    assert np.any(free.interior > np.maximum(sides[:, 0], sides[:, 2]))  # where the inside's own level decides


@pytest.mark.parametrize("distance", [2.0, 6.0, 24.0])
@pytest.mark.parametrize("max_error", [0.25, 0.5])
def test_the_tessellation_stays_within_the_asked_error_of_the_limit_surface(distance, max_error):
    """Measured against the limit surface itself at every triangle's centre
    and edge middles, in pixels of a 1280 x 720 frame; the length rule alone
    (no max_error) does not hold it."""
    mesh, tessellation = case("ogre")
    view_projection = camera(distance)
    levels = tessellation.levels(mesh.positions, np.eye(4), view_projection, 720, 1000.0, max_error)
    result = tessellate(tessellation, mesh.positions, levels)
    error = screen_error(tessellation, result, mesh.positions, np.eye(4), view_projection, 720)
    assert error.max() < max_error
    assert error.max() > 0.2 * max_error  # it is not tessellating far beyond what was asked
    if distance == 2.0:
        blind = tessellation.levels(mesh.positions, np.eye(4), view_projection, 720, 1000.0)
        blind_result = tessellate(tessellation, mesh.positions, blind)
        assert screen_error(tessellation, blind_result, mesh.positions, np.eye(4), view_projection,
                            720).max() > max_error


def test_uniform_levels_refuse_what_a_transition_cannot_double():
    _, tessellation = case("prism")
    assert tessellation.uniform_levels(MAX_LEVEL // 2).pieces.max() == MAX_LEVEL // 2
    with pytest.raises(ConfigError):
        tessellation.uniform_levels(MAX_LEVEL // 2 + 1)
    with pytest.raises(ConfigError):
        tessellation.uniform_levels(0)


def test_a_fixed_level_cuts_every_control_edge_as_uniform_refinement_does():
    mesh, tessellation = case("ogre")
    quads = len(tessellation.table.face_counts)
    result = tessellate(tessellation, mesh.positions, tessellation.fixed_levels(3))
    assert len(result.indices) == 2 * quads * 4 ** 3  # isolation 3: every patch fits the uniform grid
    assert set(np.unique(edge_uses(result.indices)[1])) == {2}
    coarse = tessellation.fixed_levels(1)
    assert coarse.pieces.min() == 1 and coarse.pieces.max() == 2  # a piece is never cut into nothing
    with pytest.raises(ConfigError):
        tessellation.fixed_levels(6)


def test_side_coverage_counts_the_sides_over_each_piece_of_each_line():
    """PatchSides.coverage: each line cut at every end of a side on it, each piece counted by the sides
    that span it (a brute-force count over random overlapping sides on a few lines)."""
    from demoengine.geometry.subdivision.sides import PatchSides
    rng = np.random.default_rng(4)
    line = rng.integers(0, 5, 60)
    interval = np.sort(rng.integers(0, 12, (60, 2)) * 100, axis=1)
    interval[:, 1] += 100  # no side of no length
    pieces = PatchSides(line, interval, np.zeros(60, dtype=bool), list(range(5))).coverage()
    assert sorted(pieces) == sorted(set(line.tolist()))
    for key, found in pieces.items():
        mine = interval[line == key]
        cuts = np.unique(mine)
        expected = [(int(a), int(b), int(((mine[:, 0] <= a) & (mine[:, 1] >= b)).sum()))
                    for a, b in zip(cuts[:-1], cuts[1:])]
        assert found == expected, key
