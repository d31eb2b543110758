"""Catmull-Clark subdivision against independent references: the uniform
bicubic B-spline on regular regions, cubic B-spline curves along sharp
creases, values computed by hand from the rules, and topological invariants."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from demoengine.geometry.subdivision import (INFINITE, ControlMesh, TopologyError, build_patch_table,
                                             limit_stencils, refine_uniform, stencil_table)
from demoengine.geometry.subdivision.refine import CORNER, CREASE, descendant_vertices, vertex_rules

CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
CUBE_FACES = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])


def cube(**options) -> ControlMesh:
    return ControlMesh(np.full(6, 4), CUBE_FACES.ravel(), CUBE, **options)


def grid(n: int, heights=None, **options) -> tuple[ControlMesh, np.ndarray]:
    """An open n x n grid of vertices (x = column, y = row, z = height) and the
    (column, row) of every vertex."""
    j, i = np.meshgrid(np.arange(n), np.arange(n))
    params = np.stack([j.ravel(), i.ravel()], 1).astype(float)
    z = np.zeros(n * n) if heights is None else heights.ravel()
    positions = np.column_stack([params, z])
    a = (i[:-1, :-1] * n + j[:-1, :-1]).ravel()
    quads = np.stack([a, a + 1, a + n + 1, a + n], 1)
    return ControlMesh(np.full(len(quads), 4), quads.ravel(), positions, **options), params


def bspline(t):
    """Uniform cubic B-spline weights at t in [0, 1]."""
    return np.array([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3]) / 6


def span(value: float, count: int) -> tuple[int, float]:
    """The first of the four control points a uniform cubic B-spline over
    ``count`` points uses at ``value`` (1 <= value <= count - 2), and the
    local parameter."""
    start = min(int(np.floor(value)), count - 3)
    return start - 1, value - start


def bspline_surface(heights: np.ndarray, s: float, t: float) -> float:
    """The bicubic B-spline surface of a height grid at parameter (s, t):
    control point (row r, column c) sits at parameter (c, r)."""
    c0, u = span(s, heights.shape[1])
    r0, v = span(t, heights.shape[0])
    return float(bspline(v) @ heights[r0:r0 + 4, c0:c0 + 4] @ bspline(u))


def test_a_cubes_first_refinement_matches_the_rules_by_hand():
    refined = refine_uniform(cube(), 1)
    positions = refined.positions
    np.testing.assert_allclose(positions[:6], [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]],
                               atol=1e-7)
    # Edge (1,1,-1)-(1,1,1): (v0 + v1 + f0 + f1) / 4 with face points (1,0,0) and (0,1,0).
    mesh = cube()
    e = mesh.base.find_edges([[6, 7]])[0]
    np.testing.assert_allclose(positions[6 + e], [0.75, 0.75, 0.0], atol=1e-7)
    # Corners: (n-2)/n v + (sum of edge ends + sum of face points)/n^2 = 5/9 of the corner.
    np.testing.assert_allclose(positions[6 + 12:], CUBE * 5 / 9, atol=1e-7)
    assert refined.face_counts.tolist() == [4] * 24 and len(positions) == 6 + 12 + 8


def test_limit_surface_of_a_regular_region_is_the_bicubic_bspline():
    rng = np.random.default_rng(0)
    heights = rng.normal(size=(9, 9))
    mesh, params = grid(9, heights)
    values = np.column_stack([mesh.positions, params])  # the parameter rides along as two more values
    for level in (0, 1, 2):
        limit = limit_stencils(mesh, level).position @ values
        s, t = limit[:, 3], limit[:, 4]
        inside = (s >= 1) & (s <= 7) & (t >= 1) & (t <= 7)
        assert inside.sum() > 20
        expected = [bspline_surface(heights, a, b) for a, b in zip(s[inside], t[inside])]
        # To float32 precision: limit stencils keep float32 weights, as OpenSubdiv's do.
        np.testing.assert_allclose(limit[inside, 2], expected, atol=1e-5)
        np.testing.assert_allclose(limit[inside, :2], limit[inside, 3:5], atol=1e-5)  # x, y follow the parameter


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_regular_patches_are_the_bicubic_bspline_of_their_control_points(compiled, monkeypatch):
    """Either evaluator (numba's compiled loop, or NumPy's batched product without the fast extra)."""
    from demoengine.geometry.subdivision import evaluate
    if compiled:
        assert evaluate.numba is not None, "make test installs the fast extra (numba)"
    if not compiled:
        monkeypatch.setattr(evaluate, "numba", None)
    rng = np.random.default_rng(1)
    heights = rng.normal(size=(8, 8))
    mesh, _ = grid(8, heights)
    table = build_patch_table(mesh, isolation=2)
    level0 = np.flatnonzero(table.regular_levels == 0)
    assert len(level0) == 45  # of 7 x 7 faces: 5 x 5 inside and 4 x 5 boundary patches; corners are isolated
    faces = table.regular_faces[level0]
    column, row = faces % 7, faces // 7
    interior = level0[(column > 0) & (column < 6) & (row > 0) & (row < 6)]
    assert len(interior) == 25
    u, v = rng.random(len(interior)), rng.random(len(interior))
    position, _, _ = table.evaluate(mesh.positions, "regular", interior, u, v)
    for k, patch in enumerate(interior):
        face = table.regular_faces[patch]
        s, t = face % 7 + u[k], face // 7 + v[k]
        assert position[k, 2] == pytest.approx(bspline_surface(heights, s, t), abs=1e-12)
    step = 1e-6  # the derivatives are the position's
    ahead_u = table.evaluate(mesh.positions, "regular", interior, u + step, v)[0]
    ahead_v = table.evaluate(mesh.positions, "regular", interior, u, v + step)[0]
    _, d_u, d_v = table.evaluate(mesh.positions, "regular", interior, u, v)
    np.testing.assert_allclose((ahead_u - position) / step, d_u, atol=1e-4)
    np.testing.assert_allclose((ahead_v - position) / step, d_v, atol=1e-4)


def test_every_stencil_row_sums_to_one():
    meshes = [cube(), cube(edge_creases=([[0, 1], [1, 3]], [2.5, 0.7]), vertex_creases=([5], [1.5])),
              grid(5)[0], grid(5, boundary="edge_and_corner")[0], triangle_and_pentagon()]
    for mesh in meshes:
        for level in (1, 2, 3):
            table = stencil_table(mesh, level)
            np.testing.assert_allclose(np.asarray(table.sum(axis=1)).ravel(), 1.0, atol=1e-5)
        limits = limit_stencils(mesh, 2)
        np.testing.assert_allclose(np.asarray(limits.position.sum(axis=1)).ravel(), 1.0, atol=1e-6)
        np.testing.assert_allclose(np.asarray(limits.tangent_u.sum(axis=1)).ravel(), 0.0, atol=1e-6)


def triangle_and_pentagon() -> ControlMesh:
    positions = np.array([[0, 0, 0], [1, 0, 0], [1.5, 0.8, 0.2], [0.5, 1.4, 0], [-0.5, 0.8, 0.1], [0.4, -1, 0.3]])
    return ControlMesh([5, 3], [0, 1, 2, 3, 4, 0, 5, 1], positions)


def torus(rings: int = 6, sides: int = 5) -> ControlMesh:
    u, v = np.meshgrid(np.arange(rings), np.arange(sides), indexing="ij")
    a, b = 2 * np.pi * u / rings, 2 * np.pi * v / sides
    positions = np.stack([(2 + np.cos(b)) * np.cos(a), (2 + np.cos(b)) * np.sin(a), np.sin(b)], -1).reshape(-1, 3)
    idx = lambda i, j: (i % rings) * sides + (j % sides)
    quads = [[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)] for i in range(rings) for j in range(sides)]
    return ControlMesh(np.full(len(quads), 4), np.array(quads).ravel(), positions)


@pytest.mark.parametrize("mesh,euler", [(cube(), 2), (torus(), 0)], ids=["cube", "torus"])
def test_refining_a_closed_mesh_keeps_it_closed_and_its_euler_characteristic(mesh, euler):
    for level in range(4):
        topology = mesh.level(level)
        assert np.all(topology.edge_face_count == 2)
        assert topology.vertex_count - topology.edge_count + topology.face_count == euler


@pytest.mark.parametrize("options", [{}, {"edge_creases": ([[0, 1]], [INFINITE])},
                                     {"edge_creases": ([[0, 1], [1, 3], [3, 2]], [INFINITE, 2.5, 0.5])}],
                         ids=["smooth", "dart-ended crease", "semi-sharp crease"])
def test_limit_positions_are_the_limit_of_refinement(options):
    mesh = cube(**options)
    limit = limit_stencils(mesh, 1).position @ CUBE
    rows = np.arange(mesh.level(1).vertex_count)
    distances = []
    for level in range(1, 7):
        refined = stencil_table(mesh, level) @ CUBE
        distances.append(np.abs(refined[rows] - limit).max())
        rows = descendant_vertices(mesh.level(level), rows)
    assert all(b < a for a, b in zip(distances, distances[1:]))
    # Refinement closes in on the limit; at a dart only by its subdominant eigenvalue (about 0.46) a level.
    assert distances[-1] < distances[0] * 0.025


def test_infinitely_sharp_creases_follow_cubic_bspline_curves():
    rng = np.random.default_rng(2)
    heights = rng.normal(size=(7, 9))
    n_rows, n_cols = heights.shape
    j, i = np.meshgrid(np.arange(n_cols), np.arange(n_rows))
    positions = np.column_stack([j.ravel(), i.ravel(), heights.ravel()]).astype(float)
    a = (i[:-1, :-1] * n_cols + j[:-1, :-1]).ravel()
    quads = np.stack([a, a + 1, a + n_cols + 1, a + n_cols], 1)
    row = 3
    crease = [[row * n_cols + c, row * n_cols + c + 1] for c in range(n_cols - 1)]
    mesh = ControlMesh(np.full(len(quads), 4), quads.ravel(), positions,
                       edge_creases=(crease, np.full(len(crease), INFINITE)))
    curve = heights[row]
    limit = limit_stencils(mesh, 3).position @ positions
    on_crease = np.abs(limit[:, 1] - row) < 1e-5  # float32 weights
    s = limit[on_crease, 0]
    inside = (s >= 1) & (s <= n_cols - 2)
    expected = []
    for value in s[inside]:
        c0, u = span(value, n_cols)
        expected.append(bspline(u) @ curve[c0:c0 + 4])
    assert inside.sum() > 30
    np.testing.assert_allclose(limit[on_crease][inside, 2], expected, atol=1e-5)


def test_semi_sharp_edges_blend_by_their_sharpness():
    mesh = cube(edge_creases=([[6, 7]], [0.5]))
    refined = refine_uniform(mesh, 1).positions
    e = mesh.base.find_edges([[6, 7]])[0]
    smooth, midpoint = np.array([0.75, 0.75, 0.0]), np.array([1.0, 1.0, 0.0])
    np.testing.assert_allclose(refined[6 + e], 0.5 * smooth + 0.5 * midpoint, atol=1e-6)
    # Sharpness 2: creased at levels 0 and 1, smooth from level 2 on (the uniform decay).
    sharp = cube(edge_creases=([[6, 7]], [2.0]))
    sharpness = [sharp.level(k).edge_sharpness.max() for k in range(3)]
    assert sharpness == [2.0, 1.0, 0.0]


def test_chaikin_decay_averages_along_the_crease():
    mesh, _ = grid(5, edge_creases=([[10, 11], [11, 12]], [1.0, 3.0]), crease_method="chaikin")
    child = mesh.level(1)
    base = mesh.base
    e_left, e_right = base.find_edges([[10, 11], [11, 12]])
    vertex_point = base.face_count + base.edge_count + 11
    left_child = child.find_edges([[base.face_count + e_left, vertex_point]])[0]
    right_child = child.find_edges([[base.face_count + e_right, vertex_point]])[0]
    assert child.edge_sharpness[left_child] == pytest.approx(0.75 * 1.0 + 0.25 * 3.0 - 1.0)
    assert child.edge_sharpness[right_child] == pytest.approx(0.75 * 3.0 + 0.25 * 1.0 - 1.0)
    uniform, _ = grid(5, edge_creases=([[10, 11], [11, 12]], [1.0, 3.0]))
    assert sorted(set(uniform.level(1).edge_sharpness[uniform.level(1).edge_sharpness < INFINITE])) == [0.0, 2.0]


def test_vertex_sharpness_makes_a_corner_and_fractions_blend():
    corner = refine_uniform(cube(vertex_creases=([7], [INFINITE])), 1).positions
    np.testing.assert_allclose(corner[-1], CUBE[7])
    half = refine_uniform(cube(vertex_creases=([7], [0.5])), 1).positions
    np.testing.assert_allclose(half[-1], 0.5 * CUBE[7] + 0.5 * CUBE[7] * 5 / 9, atol=1e-6)


def test_boundary_rules_at_a_single_quad():
    quad = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], float)
    edge_only = refine_uniform(ControlMesh([4], [0, 1, 2, 3], quad), 1).positions
    corner = refine_uniform(ControlMesh([4], [0, 1, 2, 3], quad, boundary="edge_and_corner"), 1).positions
    # edge_only: the crease rule, (1, 6, 1) / 8 of the corner and its two boundary neighbours.
    np.testing.assert_allclose(edge_only[-4], (quad[1] + 6 * quad[0] + quad[3]) / 8, atol=1e-6)
    np.testing.assert_allclose(corner[-4:], quad, atol=1e-6)  # edge_and_corner: corners stay put


def test_primvars_interpolate_through_the_same_stencils():
    mesh = triangle_and_pentagon()
    rng = np.random.default_rng(3)
    colour = rng.random((mesh.vertex_count, 3))
    table = stencil_table(mesh, 2)
    as_positions = refine_uniform(ControlMesh([5, 3], [0, 1, 2, 3, 4, 0, 5, 1], colour), 2).positions
    np.testing.assert_allclose(table @ colour, as_positions, atol=1e-6)
    np.testing.assert_allclose(table @ (2 * colour + 1), 2 * (table @ colour) + 1, atol=1e-5)


def mask_limits(mesh: ControlMesh, level: int):
    """The reference limit stencils (position, tangent u, tangent v) of every
    vertex of ``level``: the uniform mesh refined until no finite sharpness is
    left, the exact limit masks applied to the vertices' descendants there and
    composed with that level's stencil table (independent of the patch table
    ``limit_stencils`` evaluates)."""
    from demoengine.geometry.subdivision.limit import levels_to_exactness, limit_masks
    rows = np.arange(mesh.level(level).vertex_count)
    end = level + levels_to_exactness(mesh.level(level))
    for k in range(level, end):
        rows = descendant_vertices(mesh.level(k), rows)
    # A crease vertex takes the tangent plane of the side of its first corner's face; a vertex point's first
    # corner is the child at its parent's first corner, which lies in the same face.
    top = mesh.level(end)
    first = np.zeros(top.vertex_count, dtype=np.int64)
    first[top.corner_vertex[::-1]] = np.arange(len(top.corner_vertex))[::-1]
    return [(m @ mesh.stencils(end)).tocsr() for m in limit_masks(top, rows, top.corner_face[first[rows]])]


def check_patches_meet_the_limit(mesh: ControlMesh, isolation: int):
    """Patches of an exact table (no OpenSubdiv approximations at the isolation level) meet the limit."""
    table = build_patch_table(mesh, isolation, exact=True)
    corners_u = np.array([0.0, 1.0, 1.0, 0.0])
    corners_v = np.array([0.0, 0.0, 1.0, 1.0])
    for depth in np.unique(table.regular_levels):
        patches = np.flatnonzero(table.regular_levels == depth)
        position, tangent_u, tangent_v = mask_limits(mesh, depth)
        p = position @ mesh.positions
        normals = np.cross(tangent_u @ mesh.positions, tangent_v @ mesh.positions)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        # On an infinitely sharp crease inside the mesh each side has its own tangent plane, and a patch shows
        # its side; the masks above take the side of the vertex's first face (the sides are held to the
        # convention by test_limit_stencils_from_the_patch_table_equal_the_exact_masks).
        level = mesh.level(depth)
        two_sided = (vertex_rules(level, level.edge_sharpness, level.vertex_sharpness) == CREASE) & \
            ~level.is_boundary_vertex & (level.sharp_edge_count(np.where(level.edge_sharpness >= INFINITE, 1.0, 0.0))
                                         == 2)
        for corner in range(4):
            count = len(patches)
            position, du, dv = table.evaluate(mesh.positions, "regular", patches, np.full(count, corners_u[corner]),
                                              np.full(count, corners_v[corner]))
            nearest = np.argmin(np.linalg.norm(position[:, None] - p[None], axis=2), axis=1)
            np.testing.assert_allclose(position, p[nearest], atol=1e-5)
            normal = np.cross(du, dv)
            normal /= np.linalg.norm(normal, axis=1, keepdims=True)
            one_sided = ~two_sided[nearest]
            assert np.all(np.sum(normal * normals[nearest], axis=1)[one_sided] > 0.999)
    return table


def test_patch_corners_are_the_limit_positions():
    cube_table = check_patches_meet_the_limit(cube(), 3)
    assert cube_table.patch_counts == (144, 24)
    check_patches_meet_the_limit(grid(6)[0], 2)
    check_patches_meet_the_limit(grid(6, boundary="edge_and_corner")[0], 2)
    check_patches_meet_the_limit(cube(edge_creases=([[0, 1]], [1.5])), 3)
    check_patches_meet_the_limit(cube(edge_creases=([[0, 1], [1, 3]], [INFINITE, INFINITE])), 3)
    check_patches_meet_the_limit(triangle_and_pentagon(), 2)


def test_patches_cover_every_control_face_once():
    for mesh in (cube(), grid(5)[0], triangle_and_pentagon(), torus()):
        table = build_patch_table(mesh, 2)
        faces = np.concatenate([table.regular_faces, table.irregular_faces])
        subfaces = np.concatenate([table.regular_subfaces, table.irregular_subfaces])
        domains = np.concatenate([table.regular_domains, table.irregular_domains])
        area = np.abs(np.linalg.det(domains[:, :, :2]))
        for face, count in enumerate(mesh.base.face_counts):
            pieces = subfaces[faces == face]
            covered = area[faces == face]
            if count == 4:
                assert covered.sum() == pytest.approx(1.0)
            else:  # one unit square per sub-face
                for k in range(count):
                    assert covered[pieces == k].sum() == pytest.approx(1.0)


@pytest.mark.parametrize("options", [{}, {"edge_creases": ([[0, 1]], [INFINITE])}], ids=["smooth", "darts"])
def test_limit_normals_point_outwards_and_match_the_refined_surface(options):
    mesh = cube(**options)
    positions, _, _, normals = limit_stencils(mesh, 2).evaluate(CUBE)
    assert np.all(np.sum(normals * positions, axis=1) > 0)
    # Far down, a vertex's limit normal is perpendicular to the chords to its neighbours.
    deep = limit_stencils(mesh, 5)
    p, _, _, n = deep.evaluate(CUBE)
    edges = mesh.level(5).edges
    chords = p[edges[:, 1]] - p[edges[:, 0]]
    chords /= np.linalg.norm(chords, axis=1, keepdims=True)
    assert np.abs(np.sum(chords * n[edges[:, 0]], axis=1)).max() < 0.08


def test_bow_ties_and_bad_input_are_refused():
    positions = np.zeros((6, 3))
    with pytest.raises(TopologyError, match="vertex 0 joins 2 separate fans"):
        ControlMesh([3, 3], [0, 1, 2, 0, 3, 4], positions)
    with pytest.raises(TopologyError, match="wind the same way"):
        ControlMesh([3, 3], [0, 1, 2, 0, 1, 3], positions)
    with pytest.raises(TopologyError, match="3 or more"):
        ControlMesh([2], [0, 1], positions)
    with pytest.raises(TopologyError, match="not an edge"):
        ControlMesh([3], [0, 1, 2], positions, edge_creases=([[0, 5]], [1.0]))
    with pytest.raises(TopologyError, match="boundary interpolation"):
        ControlMesh([3], [0, 1, 2], positions, boundary="none")
    with pytest.raises(TopologyError, match="level"):
        stencil_table(cube(), 9)


def test_an_isolation_level_out_of_range_is_a_config_error():
    from demoengine.errors import ConfigError
    with pytest.raises(ConfigError, match="isolation level 7"):
        build_patch_table(cube(), 7)
    with pytest.raises(ConfigError, match="end caps 'nurbs' are not one of"):
        build_patch_table(cube(), 2, end_caps="nurbs")


@pytest.mark.parametrize("make", [lambda: cube(edge_creases=([[0, 1], [1, 3]], [2.5, INFINITE]), vertex_creases=([5], [1.5])),
                                  lambda: triangle_and_pentagon(), lambda: grid(4, boundary="edge_and_corner")[0],
                                  lambda: torus()], ids=["creased cube", "polygons with a boundary", "grid", "torus"])
def test_a_refined_level_is_what_the_general_constructor_makes_of_its_quads(make):
    """Level.refined builds the child from the parent's arrays without sorting;
    the checked constructor, given the same quads and creases, must agree on
    every edge, owner face, sharpness and vertex count (edges may be numbered
    differently)."""
    from demoengine.geometry.subdivision.topology import Level
    mesh = make()
    for depth in range(2):
        child = mesh.level(depth + 1)
        sharp = np.flatnonzero((child.edge_sharpness > 0) & ~child.is_boundary_edge)
        checked = Level(child.face_counts, child.corner_vertex, child.vertex_count, boundary=child.boundary,
                        crease_edges=child.edges[sharp], crease_sharpness=child.edge_sharpness[sharp],
                        vertex_sharpness=child.vertex_sharpness)
        for level in (child, checked):
            assert np.all(level.edges[:, 0] < level.edges[:, 1])

        def described(level):
            keys = level.edges[:, 0] * level.vertex_count + level.edges[:, 1]
            faces = np.sort(level.edge_faces, axis=1)
            order = np.argsort(keys)
            return keys[order], level.edge_face_count[order], level.edge_sharpness[order], faces[order]
        for ours, theirs in zip(described(child), described(checked)):
            np.testing.assert_array_equal(ours, theirs)
        corner_keys = [level.edges[level.corner_edge] @ [level.vertex_count, 1] for level in (child, checked)]
        np.testing.assert_array_equal(*corner_keys)
        owners = [np.sort(level.edge_owner, axis=1) for level in (child, checked)]
        owner_keys = [level.edges @ [level.vertex_count, 1] for level in (child, checked)]
        np.testing.assert_array_equal(owners[0][np.argsort(owner_keys[0])], owners[1][np.argsort(owner_keys[1])])
        for name in ("vertex_used", "vertex_sharpness", "vertex_edge_count", "vertex_face_count",
                     "is_boundary_vertex", "corner_next", "corner_prev", "corner_face"):
            np.testing.assert_array_equal(getattr(child, name), getattr(checked, name), err_msg=name)
        np.testing.assert_array_equal(child.find_edges(child.edges), np.arange(child.edge_count))


KERNELS = ["scipy"] + (["numba"] if __import__("importlib").util.find_spec("numba") else [])


@pytest.mark.parametrize("kernel", KERNELS)
def test_stencil_evaluators_give_the_dense_product(kernel):
    from demoengine.geometry.subdivision import StencilEvaluator
    mesh = cube(edge_creases=([[0, 1]], [1.5]))
    rng = np.random.default_rng(7)
    table = stencil_table(mesh, 2)
    for components in (1, 3, 4):
        values = rng.normal(size=(mesh.vertex_count, components)).astype(np.float32)
        refined = StencilEvaluator(table).apply(values, kernel)
        assert refined.dtype == np.float32
        np.testing.assert_allclose(refined, table.toarray().astype(np.float64) @ values, atol=1e-5)
    limits = limit_stencils(mesh, 2)
    moved = (mesh.positions * rng.uniform(0.9, 1.1, size=(mesh.vertex_count, 1))).astype(np.float32)
    p, tu, tv, n = limits.table.evaluate(moved, kernel)
    dense = [m.toarray() @ moved.astype(np.float64) for m in (limits.position, limits.tangent_u, limits.tangent_v)]
    for ours, reference in zip((p, tu, tv), dense):
        np.testing.assert_allclose(ours, reference, atol=1e-5)
    expected = np.cross(dense[1], dense[2])
    np.testing.assert_allclose(n, expected / np.linalg.norm(expected, axis=1, keepdims=True), atol=1e-5)
    np.testing.assert_allclose(limits.evaluate(moved, kernel)[3], n, atol=1e-6)


def test_stencil_evaluators_refuse_what_does_not_fit(monkeypatch):
    from demoengine.errors import ConfigError
    from demoengine.geometry.subdivision import StencilEvaluator, evaluate
    mesh = cube()
    evaluator = StencilEvaluator(stencil_table(mesh, 1))
    with pytest.raises(ConfigError, match="do not fit a table over 8 vertices"):
        evaluator.apply(np.zeros((7, 3)))
    with pytest.raises(ConfigError, match="do not fit a limit table over 8 vertices"):
        limit_stencils(mesh, 1).evaluate(np.zeros((8, 2)))
    with pytest.raises(ConfigError, match="is not one of"):
        evaluator.apply(mesh.positions, "cuda")
    monkeypatch.setattr(evaluate, "numba", None)
    with pytest.raises(ConfigError, match="needs numba"):
        evaluator.apply(mesh.positions, "numba")
    assert evaluate.kernel_name("auto") == "scipy"
    np.testing.assert_allclose(evaluator.apply(mesh.positions), stencil_table(mesh, 1) @ mesh.positions, atol=1e-6)


LIMIT_MESHES = {
    "cube": lambda: cube(), "creased cube": lambda: cube(edge_creases=([[0, 1], [1, 3]], [2.5, INFINITE])),
    "dart": lambda: cube(edge_creases=([[0, 1]], [INFINITE])), "corner": lambda: cube(vertex_creases=([5], [1.5])),
    "chaikin": lambda: cube(edge_creases=([[0, 1], [1, 3], [3, 2]], [2.0, 1.3, 0.6]), crease_method="chaikin"),
    "grid": lambda: grid(5)[0], "grid with corners": lambda: grid(5, boundary="edge_and_corner")[0],
    "polygons": lambda: triangle_and_pentagon(), "torus": lambda: torus(),
}


@pytest.mark.parametrize("name", sorted(LIMIT_MESHES))
def test_limit_stencils_from_the_patch_table_equal_the_exact_masks(name):
    """The limit at every vertex of levels 0 to 3, evaluated on the B-spline patch
    that holds it (or the masks at end-cap corners), equals the masks applied to
    the uniformly refined mesh: positions to 1e-6, normals to 1e-4 degrees."""
    mesh = LIMIT_MESHES[name]()
    rng = np.random.default_rng(5)
    values = mesh.positions + 0.1 * rng.normal(size=mesh.positions.shape)
    for level in range(4):
        limits = limit_stencils(mesh, level)
        reference = [m @ values for m in mask_limits(mesh, level)]
        np.testing.assert_allclose(limits.position @ values, reference[0], atol=1e-6)
        ours = np.cross(limits.tangent_u @ values, limits.tangent_v @ values)
        theirs = np.cross(reference[1], reference[2])
        cosine = np.sum(ours * theirs, axis=1) / np.linalg.norm(ours, axis=1) / np.linalg.norm(theirs, axis=1)
        assert np.degrees(np.arccos(np.clip(cosine.min(), -1, 1))) < 1e-4, (name, level)
        np.testing.assert_allclose(limits.evaluate(values)[0], reference[0], atol=2e-5)


@pytest.mark.parametrize("name", ["creased cube", "chaikin", "polygons", "grid with corners"])
def test_both_ways_of_assembling_a_refinement_matrix_agree(name, monkeypatch):
    """Face points spelled out over their vertices (small levels) or multiplied
    in as a sparse product (large ones): the same matrix."""
    from demoengine.geometry.subdivision import refine
    mesh = LIMIT_MESHES[name]()
    for depth in range(2):
        level = mesh.level(depth)
        monkeypatch.setattr(refine, "_SPELL_OUT", 0)
        product = refine.refinement_matrix(level, mesh.crease_method)
        monkeypatch.setattr(refine, "_SPELL_OUT", 10 ** 9)
        spelled = refine.refinement_matrix(level, mesh.crease_method)
        assert abs(product - spelled).max() < 1e-15


def reference_shapes():
    """OpenSubdiv 3.5's answers for small creased and boundary shapes (made by
    ``python bench/osd_reference.py``; the shapes' arrays are stored with them)."""
    import json
    from pathlib import Path
    data = json.loads((Path(__file__).with_name("data") / "opensubdiv_reference.json").read_text())
    for name, shape in data["shapes"].items():
        mesh = ControlMesh(shape["counts"], shape["indices"], np.array(shape["positions"], dtype=np.float64),
                           edge_creases=(shape["creases"], shape["sharpness"]) if shape["creases"] else None,
                           boundary="edge_and_corner" if shape.get("boundary") else "edge_only",
                           crease_method="chaikin" if shape.get("chaikin") else "uniform")
        yield name, mesh, shape


@pytest.mark.parametrize("name", [name for name, _, _ in reference_shapes()])
def test_patch_counts_and_refined_positions_equal_opensubdivs(name):
    from scipy.spatial import cKDTree
    _, mesh, shape = next(s for s in reference_shapes() if s[0] == name)
    for isolation in (2, 3):
        table = build_patch_table(mesh, isolation)
        assert table.patch_counts == tuple(shape["patches"][str(isolation)]), isolation
        assert int(np.sum(table.regular_transition != 0)) == shape["with_transitions"][str(isolation)], isolation
    refined = stencil_table(mesh, 2) @ mesh.positions
    theirs = np.array(shape["refined_level_2"])
    assert len(refined) == len(theirs)
    assert cKDTree(refined).query(theirs)[0].max() < 2e-6  # OpenSubdiv numbers its vertices otherwise


def test_sharp_crease_patches_follow_the_crease_curve():
    """At the isolation level a face along an infinitely sharp crease is a
    patch that reads the crease as a boundary: its edge on the crease is the
    cubic B-spline of the crease's vertices, and the patch is the limit."""
    _, mesh, _ = next(s for s in reference_shapes() if s[0] == "grid with one sharp line")
    table = build_patch_table(mesh, 2)
    deep = np.flatnonzero((table.regular_levels == 2) & (table.regular_boundary != 0))
    assert len(deep) > 20
    positions = mesh.positions
    n, row = 8, 4
    curve = positions[row * n:(row + 1) * n]
    checked = 0
    for patch in deep:
        for t in np.linspace(0.0, 1.0, 5):
            for bit, (u, v) in enumerate([(t, 0.0), (1.0, t), (1 - t, 1.0), (0.0, 1 - t)]):
                if not table.regular_boundary[patch] >> bit & 1:
                    continue
                point, _, _ = table.evaluate(positions, "regular", [patch], [u], [v])
                x = point[0, 0]
                if abs(point[0, 1] - row) > 1e-9 or not 1 <= x <= n - 2:
                    continue
                c0, s = span(x, n)
                expected = bspline(s) @ curve[c0:c0 + 4]
                np.testing.assert_allclose(point[0], expected, atol=1e-12)
                checked += 1
    assert checked > 40


@pytest.mark.parametrize("name", ["grid with crossing sharp lines", "cube with a sharp ring around a face",
                                  "grid with one sharp line", "grid with corners"])
def test_crease_and_corner_normals_take_the_side_opensubdiv_takes(name):
    """On an infinitely sharp crease a vertex has a tangent plane on each side, at a corner one a face:
    the control vertices' limit normals take OpenSubdiv's (Sdc's masks through PrimvarRefiner::Limit):
    a crease's side is the span from its first sharp edge counted from the boundary or the
    lowest-numbered face, a corner's the first face. They took the side of each vertex's
    lowest-numbered face and were another side's at 21 of 109 such vertices."""
    from demoengine.geometry.subdivision.refine import vertex_rules
    _, mesh, shape = next(s for s in reference_shapes() if s[0] == name)
    level = mesh.level(0)
    rules = vertex_rules(level, level.edge_sharpness, level.vertex_sharpness)
    creased = np.flatnonzero((rules == CREASE) | (rules == CORNER))
    assert len(creased) >= 4
    normals = limit_stencils(mesh, 0).evaluate(mesh.positions)[3][creased]
    theirs = np.array(shape["vertex_limit_normals"])[creased]
    angles = [degrees_between(a, b) for a, b in zip(normals, theirs)]
    assert max(angles) < 1e-3, dict(zip(creased.tolist(), np.round(angles, 2).tolist()))


def test_chaikin_matches_opensubdiv_where_an_edge_point_becomes_a_dart_and_clamped_stays_in_the_hull():
    """An edge of sharpness 1.16 whose children decay unevenly under Chaikin
    (one half sharp, one smooth: its point is a dart) blends by 1.16, as
    OpenSubdiv does (a negative weight); "chaikin_clamped" blends by 1."""
    from demoengine.geometry.subdivision.refine import refinement_matrix
    _, mesh, _ = next(s for s in reference_shapes() if s[0] == "cube with a Chaikin edge point that becomes a dart")
    opensubdiv = refinement_matrix(mesh.level(1), "chaikin")
    clamped = ControlMesh(mesh.base.face_counts, mesh.base.corner_vertex, mesh.positions,
                          edge_creases=(mesh.base.edges[mesh.base.edge_sharpness > 0],
                                        mesh.base.edge_sharpness[mesh.base.edge_sharpness > 0]),
                          crease_method="chaikin_clamped")
    assert opensubdiv.min() < -0.005
    assert refinement_matrix(clamped.level(1), "chaikin_clamped").min() >= 0
    assert np.abs(stencil_table(clamped, 2) @ mesh.positions - stencil_table(mesh, 2) @ mesh.positions).max() > 1e-3


def boundary_fan(k: int, seed: int = 0) -> ControlMesh:
    """k quads around boundary vertex 0 (edge ends 1..k+1, diagonals after), gently bent."""
    rng = np.random.default_rng(seed)
    angles = np.pi * np.arange(k + 1) / k
    ring = np.stack([np.cos(angles), np.sin(angles), 0.2 * np.cos(2 * angles)], 1)
    mid = (angles[:-1] + angles[1:]) / 2
    diagonals = np.stack([1.6 * np.cos(mid), 1.6 * np.sin(mid), 0.3 * np.sin(mid)], 1)
    positions = np.concatenate([[[0, 0, 0.1]], ring, diagonals]) + 0.05 * rng.normal(size=(2 * k + 2, 3))
    quads = [[0, 1 + i, k + 2 + i, 2 + i] for i in range(k)]
    return ControlMesh(np.full(k, 4), np.array(quads).ravel(), positions)


def degrees_between(a, b):
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))))


@pytest.mark.parametrize("faces", [3, 4, 5, 6])
def test_boundary_vertex_normals_are_exact_at_every_level(faces):
    """The limit normal at a boundary vertex of 3 to 6 faces is the same
    whatever level the masks are applied at (the eigenvector of the side's own
    subdivision matrix; Biermann et al.'s weights drift by up to 0.6 degrees
    here), and the plane of nearby limit points closes in on it."""
    mesh = boundary_fan(faces)
    normals, estimates = [], []
    for level in range(1, 7):
        position, tangent_u, tangent_v = mask_limits(mesh, level)
        row = 0
        for k in range(level):
            row = descendant_vertices(mesh.level(k), row)
        normals.append(np.cross(tangent_u @ mesh.positions, tangent_v @ mesh.positions)[row])
        limits = position @ mesh.positions
        ring = mesh.level(level).rings()
        ends = limits[ring.other[row][ring.other[row] >= 0]] - limits[row]
        across = ends[len(ends) // 2] if len(ends) % 2 else (ends[len(ends) // 2 - 1] + ends[len(ends) // 2]) / 2
        estimates.append(np.cross(ends[0] - ends[-1], across))
    assert max(degrees_between(normals[0], n) for n in normals[1:]) < 1e-9
    errors = [degrees_between(normals[0], e) for e in estimates]
    assert errors[-1] < errors[0] and errors[-1] < 0.6, errors  # slowly: the surface is only C1 there


def dart_fan(k: int, seed: int = 0) -> ControlMesh:
    """k quads closed around vertex 0 (edge ends 1..k, diagonals after), gently bent, the edge 0-1
    infinitely sharp: vertex 0 is a dart of valence k."""
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(k) / k
    ring = np.stack([np.cos(angles), np.sin(angles), 0.2 * np.cos(2 * angles)], 1)
    mid = angles + np.pi / k
    diagonals = np.stack([1.6 * np.cos(mid), 1.6 * np.sin(mid), 0.3 * np.sin(mid)], 1)
    positions = np.concatenate([[[0, 0, 0.1]], ring, diagonals]) + 0.05 * rng.normal(size=(2 * k + 1, 3))
    quads = [[0, 1 + i, k + 1 + i, 1 + (i + 1) % k] for i in range(k)]
    return ControlMesh(np.full(k, 4), np.array(quads).ravel(), positions, edge_creases=([[0, 1]], [INFINITE]))


@pytest.mark.parametrize("valence", [3, 4, 5, 6])
def test_dart_normals_are_one_direction_at_every_level_and_the_surfaces(valence):
    """At a dart of valence 3 to 6 the limit normal is the same whatever level
    its masks are applied at, and nearby limit points lie in its plane. At
    valence 4 the dart's subdominant eigenvalue 1/2 is double: NumPy's ``eig``
    gave it as a conjugate pair whose real parts were one tangent twice, and
    the normal came out 35-142 degrees off."""
    from demoengine.geometry.subdivision.limit import dart_masks
    position, t1, t2 = dart_masks(valence)
    assert abs(t1 @ t2) < 1e-9 * np.linalg.norm(t1) * np.linalg.norm(t2) or valence != 4
    mesh = dart_fan(valence)
    normals = []
    for level in range(0, 5):
        limits = limit_stencils(mesh, level)
        row = 0
        for k in range(level):
            row = descendant_vertices(mesh.level(k), row)
        normals.append(limits.evaluate(mesh.positions)[3][row])
    assert max(degrees_between(normals[0], n) for n in normals[1:]) < 1e-4
    deep = limit_stencils(mesh, 6)
    points = deep.position @ mesh.positions
    row = 0
    for k in range(6):
        row = descendant_vertices(mesh.level(k), row)
    ring = mesh.level(6).rings()
    ends = points[ring.other[row][ring.other[row] >= 0]] - points[row]
    ends /= np.linalg.norm(ends, axis=1, keepdims=True)
    assert np.abs(ends @ normals[0]).max() < 0.1 * np.linalg.norm(normals[0])


@pytest.mark.parametrize("make", [torus, lambda: grid(6)[0], lambda: grid(6, boundary="edge_and_corner")[0]],
                         ids=["inside", "with boundaries", "with corners"])
def test_gregory_points_of_a_regular_face_are_its_bspline_patch(make):
    """OpenSubdiv's Gregory construction reproduces a regular face's bicubic
    B-spline exactly (inside, along boundaries, at corners)."""
    from demoengine.geometry.subdivision.gregory import evaluate_gregory, gregory_points
    from demoengine.geometry.subdivision.patches import evaluate_bspline
    mesh = make()
    table = build_patch_table(mesh, 2, exact=True)
    chosen = np.flatnonzero(table.regular_levels == 0)
    points = (gregory_points(mesh.level(0), table.regular_faces[chosen]) @ mesh.positions).reshape(-1, 20, 3)
    grid_points = (table.regular @ mesh.positions).reshape(-1, 16, 3)[chosen]
    rng = np.random.default_rng(4)
    u, v = rng.random(len(chosen)), rng.random(len(chosen))
    domains = table.regular_domains[chosen]
    face_u = domains[:, 0, 0] * u + domains[:, 0, 1] * v + domains[:, 0, 2]
    face_v = domains[:, 1, 0] * u + domains[:, 1, 1] * v + domains[:, 1, 2]
    np.testing.assert_allclose(evaluate_gregory(points, face_u, face_v)[0], evaluate_bspline(grid_points, u, v)[0],
                               atol=1e-12)
    # OpenSubdiv's B-spline end caps, made from the Gregory points, give back the face's own control points.
    from demoengine.geometry.subdivision.gregory import bspline_end_caps
    refitted = (bspline_end_caps(gregory_points(mesh.level(0), table.regular_faces[chosen])) @ mesh.positions)
    plain = table.regular_boundary[chosen] == 0  # (extrapolated points across a boundary are not refitted)
    np.testing.assert_allclose(refitted.reshape(-1, 16, 3)[plain], grid_points[plain], atol=1e-12)


def test_gregory_end_caps_are_opensubdivs():
    """The cube's Gregory end caps at isolation 3, evaluated inside, equal
    OpenSubdiv's surface there (stored by bench/osd_reference.py)."""
    import json
    from pathlib import Path
    from demoengine.geometry.subdivision.patches import find_cells, local_parameters
    data = json.loads((Path(__file__).with_name("data") / "opensubdiv_reference.json").read_text())["gregory"]
    mesh = cube()
    table = build_patch_table(mesh, data["isolation"])
    faces, uv = np.array(data["faces"]), np.array(data["uv"])
    subs = np.full(len(faces), -1)
    found = find_cells(table.irregular_domains, table.irregular_faces, table.irregular_subfaces, faces, subs, uv)
    assert np.all(found >= 0)
    local = local_parameters(table.irregular_domains[found], uv)
    position, du, dv = table.evaluate(np.array(data["positions"]), "irregular", found, local[:, 0], local[:, 1])
    np.testing.assert_allclose(position, data["limit"], atol=2e-6)
    normal = np.cross(du, dv)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    np.testing.assert_allclose(normal, data["normals"], atol=2e-5)


def prism_arrays(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed n-sided prism as (face counts, face indices, positions): two n-gon caps, whose centres
    become vertices of valence n."""
    angles = 2 * np.pi * np.arange(n) / n
    top = np.stack([np.cos(angles), np.sin(angles), np.ones(n)], 1)
    faces = [list(range(n))[::-1], list(range(n, 2 * n))] + [[i, (i + 1) % n, n + (i + 1) % n, n + i]
                                                               for i in range(n)]
    return np.array([len(f) for f in faces]), np.concatenate(faces), np.concatenate([top, top * [1, 1, -1]])


def prism(n: int) -> ControlMesh:
    """The prism of ``prism_arrays`` as a control mesh."""
    return ControlMesh(*prism_arrays(n))


def end_cap_errors(mesh: ControlMesh, isolation: int, end_caps: str) -> dict:
    """How far a table's end caps are from the exact limit, over the model's
    size, at the level-(isolation + 3) vertices inside them: ``same_uv``,
    the largest distance between the cap and the limit at the same (u, v);
    ``surface``, the largest distance from those limit points to the cap's
    surface (the closest point, by Gauss-Newton in the cap's (u, v)), and
    ``degrees``, the largest angle between the limit normal and the cap's
    normal there."""
    from demoengine.geometry.subdivision.patches import find_cells, local_parameters
    from demoengine.geometry.subdivision.vertex_limits import _corner_locations
    table = build_patch_table(mesh, isolation, end_caps=end_caps)
    level = isolation + 3
    position, tangent_u, tangent_v = mask_limits(mesh, level)
    exact = position @ mesh.positions
    exact_normal = np.cross(tangent_u @ mesh.positions, tangent_v @ mesh.positions)
    faces, subs, uv, centre = _corner_locations(mesh, level)
    found = find_cells(table.irregular_domains, table.irregular_faces, table.irregular_subfaces, faces, subs, centre)
    inside = np.flatnonzero(found >= 0)
    patches, target = found[inside], exact[inside]
    local = local_parameters(table.irregular_domains[patches], uv[inside])
    size = np.ptp(mesh.positions, axis=0).max()
    point, _, _ = table.evaluate(mesh.positions, "irregular", patches, local[:, 0], local[:, 1])
    same_uv = np.linalg.norm(point - target, axis=1).max() / size
    u, v = local[:, 0].copy(), local[:, 1].copy()
    for _ in range(12):
        point, du, dv = table.evaluate(mesh.positions, "irregular", patches, u, v)
        r = target - point
        a, b, c = (du * du).sum(1), (du * dv).sum(1), (dv * dv).sum(1)
        ru, rv = (du * r).sum(1), (dv * r).sum(1)
        determinant = a * c - b * b
        u = np.clip(u + (c * ru - b * rv) / determinant, 0, 1)
        v = np.clip(v + (a * rv - b * ru) / determinant, 0, 1)
    point, du, dv = table.evaluate(mesh.positions, "irregular", patches, u, v)
    surface = np.linalg.norm(point - target, axis=1).max() / size  # clipped at a cap's edge: an upper bound
    normal = np.cross(du, dv)
    degrees = max(degrees_between(a, b) for a, b in zip(normal, exact_normal[inside]))
    return {"same_uv": same_uv, "surface": surface, "degrees": degrees}


@pytest.mark.parametrize("make,isolation", [(cube, 3), (triangle_and_pentagon, 3), (lambda: prism(6), 4)],
                         ids=["valence 3", "valences 3 and 5", "valence 6"])
def test_gregory_end_caps_follow_the_limit_surface_near_extraordinary_vertices(make, isolation):
    """Gregory end caps lie within 1e-4 of the model's size of the exact limit
    surface, normals within a degree (at isolation 3 around these valence-3
    and -5 vertices, at isolation 4 around valence 6; docs/subdivision.md
    has the table by valence and level). Their parameterization
    is not the limit's: at the same (u, v) they are up to 0.6% apart, as
    OpenSubdiv's construction, which they equal, is. OpenSubdiv's B-spline
    fit is as close; bilinear end caps miss by 1e-3 and by degrees."""
    gregory = end_cap_errors(make(), isolation, "gregory")
    bspline = end_cap_errors(make(), isolation, "bspline")
    bilinear = end_cap_errors(make(), isolation, "bilinear")
    assert gregory["surface"] < 1e-4 and gregory["degrees"] < 1.0, gregory
    assert bspline["surface"] < 1e-4 and bspline["degrees"] < 1.0, bspline
    assert gregory["same_uv"] < 6e-3, gregory
    assert bilinear["surface"] > 1e-3 and bilinear["degrees"] > 1.0, bilinear


def test_locate_finds_the_patch_holding_every_point():
    """OpenSubdiv's PatchMap: every point of every control face is in one
    patch (regular or end cap), at local parameters that map back to it."""
    for mesh in (cube(), triangle_and_pentagon(), grid(5)[0]):
        table = build_patch_table(mesh, 3)
        rng = np.random.default_rng(8)
        counts = mesh.base.face_counts
        faces = rng.integers(0, len(counts), 400)
        subfaces = np.where(counts[faces] == 4, -1, rng.integers(0, 5, 400) % counts[faces])
        u, v = rng.random(400), rng.random(400)
        u[:20], v[:20] = 1.0, 0.0  # on edges and corners too
        kind, patch, local = table.locate(faces, u, v, subfaces)
        assert np.all(kind >= 0)
        for which, domains in ((0, table.regular_domains), (1, table.irregular_domains)):
            rows = np.flatnonzero(kind == which)
            back = np.einsum("nij,nj->ni", domains[patch[rows], :, :2], local[rows]) + domains[patch[rows], :, 2]
            np.testing.assert_allclose(back, np.stack([u[rows], v[rows]], 1), atol=1e-12)
            faces_of = table.regular_faces if which == 0 else table.irregular_faces
            assert np.all(faces_of[patch[rows]] == faces[rows])


def test_face_varying_data_goes_through_the_same_table():
    """Texture coordinates per face corner reach each patch's corners by
    linear interpolation over their face: a face's own parameters come back
    as the patches' domains, and a polygon's sub-faces meet at its centre."""
    from demoengine.errors import ConfigError
    mesh = triangle_and_pentagon()
    table = build_patch_table(mesh, 2)
    rng = np.random.default_rng(2)
    values = rng.random((mesh.base.face_counts.sum(), 2))
    regular, caps = table.face_varying(values)
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for data, faces, subs, domains in ((regular, table.regular_faces, table.regular_subfaces, table.regular_domains),
                                       (caps, table.irregular_faces, table.irregular_subfaces,
                                        table.irregular_domains)):
        at = np.einsum("nij,kj->nki", domains[:, :, :2], corners) + domains[:, None, :, 2]
        for patch in range(len(faces)):
            face, k = faces[patch], subs[patch]
            n, start = mesh.base.face_counts[face], mesh.base.face_offsets[face]
            mine = values[start:start + n]
            centre = mine.mean(axis=0)
            for corner in range(4):
                s, t = at[patch, corner]
                expected = ((1 - s) * (1 - t) * mine[k] + s * (1 - t) * (mine[k] + mine[(k + 1) % n]) / 2
                            + s * t * centre + (1 - s) * t * (mine[k] + mine[(k - 1) % n]) / 2)
                np.testing.assert_allclose(data[patch, corner], expected, atol=1e-12)
    quads = build_patch_table(cube(), 2)
    own = np.tile(corners, (6, 1))  # each face's corners at its own parameters
    regular, caps = quads.face_varying(own)
    np.testing.assert_allclose(regular, np.einsum("nij,kj->nki", quads.regular_domains[:, :, :2], corners)
                               + quads.regular_domains[:, None, :, 2], atol=1e-12)
    with pytest.raises(ConfigError, match="23 corner values for a control mesh of 24 face corners"):
        quads.face_varying(own[:23])


def test_a_non_manifold_fan_subdivides_as_opensubdiv_does():
    """Three quads on one edge: the edge is subdivided as an infinitely sharp
    crease (with a warning), and the refined positions equal OpenSubdiv's at
    levels 1 to 3 (stored by bench/osd_reference.py); patches and limits build
    (faces at the vertices where the sheets meet become end caps here, where
    OpenSubdiv makes them corner patches)."""
    import json
    from pathlib import Path
    from scipy.spatial import cKDTree
    from demoengine.geometry.subdivision.topology import TopologyWarning
    fan = json.loads((Path(__file__).with_name("data") / "opensubdiv_reference.json").read_text())["non_manifold"]
    with pytest.warns(TopologyWarning, match=r"1 edges are shared by three or more faces \(the first, \(0, 1\), by 3\)"):
        mesh = ControlMesh(fan["counts"], fan["indices"], np.array(fan["positions"], dtype=np.float64))
    assert mesh.base.edge_sharpness[mesh.base.find_edges([[0, 1]])[0]] == INFINITE
    for level, theirs in fan["refined"].items():
        ours = stencil_table(mesh, int(level)) @ mesh.positions
        assert len(ours) == len(theirs)
        assert cKDTree(ours).query(np.array(theirs))[0].max() < 1e-6
    table = build_patch_table(mesh, 2)
    assert sum(table.patch_counts) == 48
    assert np.isfinite(limit_stencils(mesh, 2).evaluate(mesh.positions)[3]).all()


# -- where patch sides lie (the basis of crack-free tessellation) ---------------------------------

def _prism() -> ControlMesh:
    """A closed pentagonal prism: two pentagons (sub-faces and spokes) and five quads."""
    angles = np.linspace(0, 2 * np.pi, 6)[:-1]
    ring = np.c_[np.cos(angles), np.sin(angles)]
    positions = np.r_[np.c_[ring, -np.ones(5)], np.c_[ring, np.ones(5)]]
    faces = [list(range(4, -1, -1)), list(range(5, 10))] + [[i, (i + 1) % 5, 5 + (i + 1) % 5, 5 + i] for i in range(5)]
    return ControlMesh(np.array([len(f) for f in faces]), np.concatenate(faces), positions)


@pytest.mark.parametrize("name", ["cube", "creased cube", "prism", "ogre"])
def test_on_a_closed_mesh_every_line_is_covered_by_patch_sides_exactly_twice(name):
    """Each patch side found as an exact interval on a control edge, a
    polygon's spoke or a line inside a face: on a closed mesh every piece of
    every line has one side from each neighbour, transitions included (a
    line inside a face may have stretches no side lies on: those are covered
    by none)."""
    from demoengine.demos.ogre_character import ogre_cage
    from demoengine.geometry.subdivision.sides import patch_sides
    mesh = {"cube": lambda: cube(), "creased cube": lambda: cube(edge_creases=([[0, 1]], [INFINITE])),
            "prism": _prism, "ogre": lambda: ogre_cage().control_mesh()}[name]()
    table = build_patch_table(mesh, 3)
    sides = patch_sides(table, mesh.level(0))
    assert len(sides.line) == 4 * sum(table.patch_counts)
    pieces = [piece for line in sides.coverage().values() for piece in line]
    assert {count for _, _, count in pieces} <= {0, 2} and any(count == 2 for _, _, count in pieces)
    # The names are right, not only the counts: a point of a line named by two
    # patches is the same point of the surface evaluated in either.
    corner_uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    counts = table.patch_counts
    starts, ends = [], []
    for kind, count in zip(("regular", "irregular"), counts):  # every side's two ends, evaluated in one go a kind
        patches = np.repeat(np.arange(count), 4)
        side = np.tile(np.arange(4), count)
        for corner, out in ((side, starts), ((side + 1) % 4, ends)):
            out.append(table.evaluate(mesh.positions, kind, patches, corner_uv[corner, 0], corner_uv[corner, 1])[0])
    starts, ends = np.concatenate(starts), np.concatenate(ends)
    points = {}
    for line, (lo, hi), backwards, start, end in zip(sides.line.tolist(), sides.interval.tolist(),
                                                     sides.reversed.tolist(), starts, ends):
        for param, point in zip((hi, lo) if backwards else (lo, hi), (start, end)):
            points.setdefault((line, param), []).append(point)
    size = np.ptp(mesh.positions, axis=0).max()
    assert max(np.ptp(np.array(found), axis=0).max() for found in points.values()) < 1e-9 * size
    if name == "ogre":  # adaptive isolation: coarse sides facing two finer ones
        spans = [(line, lo, hi) for line, (lo, hi) in zip(sides.line.tolist(), sides.interval.tolist())]
        cuts = {}
        for line, lo, hi in spans:
            cuts.setdefault(line, set()).update((lo, hi))
        transitions = sum(any(lo < c < hi for c in cuts[line]) for line, lo, hi in spans)
        assert transitions > 0


def test_an_open_sheet_has_its_boundary_covered_once():
    from demoengine.geometry.subdivision.sides import patch_sides
    mesh, _ = grid(5)
    table = build_patch_table(mesh, 2)
    sides = patch_sides(table, mesh.level(0))
    level = mesh.level(0)
    for line, pieces in sides.coverage().items():
        key = sides.lines[line]
        once = key[0] == "edge" and level.is_boundary_edge[key[1]]
        counts = {count for _, _, count in pieces}
        assert counts == {1} if once else counts <= {0, 2}, key


def test_polygons_become_triangle_fans_and_triangles_stay_as_they_are():
    from demoengine.scene.subdivision import fan_triangles
    assert fan_triangles([4, 3, 5], [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]).tolist() == [
        [0, 1, 2], [0, 2, 3], [4, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]
    corners = np.random.default_rng(3).integers(0, 50, 30)
    triangles = fan_triangles(np.full(10, 3), corners)
    assert triangles.dtype == np.uint32 and triangles.tolist() == corners.reshape(-1, 3).tolist()


class FakeThreads:
    """numba's thread controls on a machine of ``most`` threads (the choice is tested on any machine)."""

    def __init__(self, most: int):
        self.config = SimpleNamespace(NUMBA_NUM_THREADS=most)
        self.threads = most

    def get_num_threads(self) -> int:
        return self.threads

    def set_num_threads(self, threads: int) -> None:
        assert 1 <= threads <= self.config.NUMBA_NUM_THREADS
        self.threads = threads


def test_kernels_run_on_one_thread_or_all_whichever_their_first_calls_found_faster(monkeypatch):
    """Small tables always run on one thread, as everything does on a one-thread machine; a large one
    times one thread and all in turn over its first calls and keeps the faster (here a fake clock says
    one thread is faster, as on busy cores, then that all are), so a kernel is never slower than one
    thread. The products are the same."""
    from demoengine.geometry.subdivision import evaluate
    monkeypatch.setattr(evaluate, "numba", FakeThreads(1))
    assert evaluate.ThreadChoice(evaluate.MIN_PARALLEL_WORK).candidates == (1,)
    most = 4
    numba = FakeThreads(most)
    monkeypatch.setattr(evaluate, "numba", numba)
    assert evaluate.ThreadChoice(evaluate.MIN_PARALLEL_WORK - 1).candidates == (1,)
    for fast, slow in ((1, most), (most, 1)):
        ticks = iter(range(10 ** 6))
        seen = []

        def clock():  # each call takes 1 tick on the fast count of threads and 5 on the slow
            return next(ticks) * (1 if numba.get_num_threads() == fast else 5)
        choice = evaluate.ThreadChoice(evaluate.MIN_PARALLEL_WORK, clock=clock)
        for _ in range(evaluate.THREAD_TRIALS + 3):
            choice.run(lambda: seen.append(numba.get_num_threads()))
        assert choice.chosen == fast and seen[-3:] == [fast] * 3 and set(seen[:2]) == {1, most}
        assert numba.threads == most  # put back after every call
    monkeypatch.undo()
    pytest.importorskip("numba")  # the products on the real threads: the fast extra
    from demoengine.geometry.subdivision import StencilEvaluator
    mesh, _ = grid(40)
    evaluator = StencilEvaluator(stencil_table(mesh, 2))
    for _ in range(evaluate.THREAD_TRIALS + 1):
        np.testing.assert_allclose(evaluator.apply(mesh.positions), stencil_table(mesh, 2) @ mesh.positions,
                                   atol=1e-5)
