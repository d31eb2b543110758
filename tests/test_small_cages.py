"""Every small cage a user might hand the engine as an adaptive subdivision
surface, closed and open, quads, triangles and polygons, at every isolation
level 1-5: its patch table and tessellation tables build, the CPU
tessellation is closed wherever the cage is (every triangle edge used twice,
once on a boundary, and the tessellation's Euler characteristic is the
cage's), its side vertices have one owner each, and the README's own example
(``subdivision_primitive(QuadMesh.box(), material)``) draws the same on the
GPU's and the CPU's tessellator. The cube at isolation 3 once raised "a piece
of a patch side is covered only by transition sides": a line inside a face
holds two stretches with a gap between them no side covers."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from demoengine.demos.content import subdivision_primitive
from demoengine.geometry.modelling import QuadMesh
from demoengine.geometry.subdivision import INFINITE, ControlMesh, build_patch_table
from demoengine.geometry.subdivision.tessellation import build_tessellation, tessellate
from demoengine.scene import Material
from test_subdivision import CUBE, CUBE_FACES, prism, torus, triangle_and_pentagon
from test_tessellation import assert_side_vertices_owned, edge_uses, random_levels


def _extruded_box() -> ControlMesh:
    box = QuadMesh.box()
    box.extrude([int(box.select(lambda c, n: n[:, 1] > 0.5)[0])], offset=(0.0, 0.6, 0.0), scale=0.5)
    return box.control_mesh()


def _open_box() -> ControlMesh:
    keep = [f for f in CUBE_FACES.tolist() if not all(CUBE[v, 2] > 0 for v in f)]
    return ControlMesh(np.full(len(keep), 4), np.array(keep).ravel(), CUBE)


def _tetrahedron() -> ControlMesh:
    positions = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    return ControlMesh(np.full(4, 3), np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]).ravel(), positions)


def _octahedron() -> ControlMesh:
    positions = np.concatenate([np.eye(3), -np.eye(3)])
    faces = [[0, 1, 2], [1, 3, 2], [3, 4, 2], [4, 0, 2], [1, 0, 5], [3, 1, 5], [4, 3, 5], [0, 4, 5]]
    return ControlMesh(np.full(8, 3), np.array(faces).ravel(), positions)


def _pyramid() -> ControlMesh:
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [0, 0, 1.5]], float)
    faces = [[0, 3, 2, 1], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    return ControlMesh([4, 3, 3, 3, 3], np.concatenate(faces), positions)


def _quads(count: int) -> ControlMesh:
    """A strip of ``count`` quads in a row: open, every vertex on the boundary."""
    positions = np.array([[x, y, 0.1 * x * x] for y in (0, 1) for x in range(count + 1)], float)
    quads = [[i, i + 1, count + 2 + i, count + 1 + i] for i in range(count)]
    return ControlMesh(np.full(count, 4), np.array(quads).ravel(), positions)


#: name: (the cage, the Euler characteristic of its surface, whether it is closed)
CAGES = {
    "cube": (lambda: QuadMesh.box().control_mesh(), 2, True),
    "box split in 2": (lambda: QuadMesh.box(splits=2).control_mesh(), 2, True),
    "box with an extruded face": (_extruded_box, 2, True),
    "cube with a sharp edge": (lambda: ControlMesh(np.full(6, 4), CUBE_FACES.ravel(), CUBE,
                                                   edge_creases=([[0, 1]], [INFINITE])), 2, True),
    "cube with a semi-sharp corner": (lambda: ControlMesh(np.full(6, 4), CUBE_FACES.ravel(), CUBE,
                                                          vertex_creases=([3], [2.0])), 2, True),
    "triangular prism": (lambda: prism(3), 2, True),
    "pentagonal prism": (lambda: prism(5), 2, True),
    "tetrahedron": (_tetrahedron, 2, True),
    "octahedron": (_octahedron, 2, True),
    "pyramid": (_pyramid, 2, True),
    "torus": (lambda: torus(4, 3), 0, True),
    "open box": (_open_box, 1, False),
    "one quad": (lambda: _quads(1), 1, False),
    "two quads": (lambda: _quads(2), 1, False),
    "triangle and pentagon": (triangle_and_pentagon, 1, False),
}


@functools.lru_cache(maxsize=None)
def tables(name: str, isolation: int):
    mesh = CAGES[name][0]()
    return mesh, build_tessellation(build_patch_table(mesh, isolation), mesh.level(0))


@pytest.mark.parametrize("isolation", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("name", sorted(CAGES))
def test_every_small_cage_tessellates_closed_at_every_isolation(name, isolation):
    mesh, tessellation = tables(name, isolation)
    _, euler, closed = CAGES[name]
    for levels in (tessellation.uniform_levels(1), random_levels(tessellation, isolation, top=4)):
        result = tessellate(tessellation, mesh.positions, levels)
        _, uses = edge_uses(result.indices)
        assert set(np.unique(uses)) == ({2} if closed else {1, 2})
        assert len(result.values) - len(uses) + len(result.indices) == euler
        assert np.all(np.isfinite(result.values)) and np.all(np.isfinite(result.normals))


@pytest.mark.parametrize("name", ["cube", "box with an extruded face", "open box", "octahedron"])
def test_side_vertices_of_small_cages_have_one_owner_each(name):
    """The ownership test of test_tessellation, on small cages at the default isolation (3)."""
    assert_side_vertices_owned(*tables(name, 3))


def test_the_readmes_cube_draws_the_same_on_the_gpu_and_the_cpu(renderer):
    """``subdivision_primitive(QuadMesh.box(), material)`` at its default isolation, drawn by both tessellators."""
    from test_subdivision_render import draw, stage
    box = QuadMesh.box()
    box.move(np.arange(len(box.positions)), offset=(0.0, 1.0, 0.0))
    scene, camera = stage(subdivision_primitive(box, Material("pbr", {"base_color": (0.8, 0.5, 0.3, 1.0)})))
    gpu = draw(renderer, scene, camera, method="gpu")
    cpu = draw(renderer, scene, camera, method="cpu")
    orange = (cpu[..., 0] > 1.4 * cpu[..., 2] + 10).mean()
    assert 0.01 < orange < 0.2  # the rounded box is in the frame, over the grey floor
    assert np.abs(gpu - cpu).mean() < 0.3
    assert np.mean(np.abs(gpu - cpu).max(axis=2) > 24) < 0.002
