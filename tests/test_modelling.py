"""Box modelling: boxes, extrusions and creases keep a closed, consistently
wound quad mesh; a modelling subdivision carries creases down; the Ogre's
cage is such a mesh, symmetric, and a valid subdivision surface."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from demoengine.demos.ogre_character import EYES, box_steps, ogre_cage
from demoengine.errors import ConfigError
from demoengine.geometry.modelling import QuadMesh
from demoengine.geometry.subdivision import build_patch_table, refine_uniform


def assert_closed_and_wound(mesh: QuadMesh) -> None:
    """Every directed edge once, and its reverse once: closed, two faces an edge, one winding."""
    uses = Counter(map(tuple, mesh.edges().tolist()))
    assert max(uses.values()) == 1
    assert all(uses[(b, a)] == 1 for a, b in uses)


def test_a_box_is_closed_and_faces_outwards():
    box = QuadMesh.box((2.0, 1.0, 0.5), (1.0, 0.0, 0.0), splits=3)
    assert box.face_count == 54 and len(box.positions) == 56
    assert_closed_and_wound(box)
    assert np.all(np.einsum("ij,ij->i", box.normals(), box.centroids() - [1.0, 0.0, 0.0]) > 0)
    np.testing.assert_allclose(box.positions.min(axis=0), [0.0, -0.5, -0.25])
    with pytest.raises(ConfigError, match="at least one split"):
        QuadMesh.box(splits=0)


def test_extruding_a_region_adds_a_ring_and_moves_it():
    box = QuadMesh.box(splits=2)
    top = box.select(lambda c, n: n[:, 1] > 0.9)
    before = box.positions.copy()
    moved = box.extrude(top, (0.0, 0.5, 0.0), 0.5)
    assert box.face_count == 24 + 8  # the 2 x 2 region's outline is eight edges
    assert_closed_and_wound(box)
    np.testing.assert_allclose(box.positions[moved, 1], 1.0)  # the top moved up by half
    assert np.ptp(box.positions[moved, 0]) == pytest.approx(0.5)  # and shrank to half its width
    np.testing.assert_array_equal(box.positions[:len(before)], before)  # nothing else moved
    each = box.extrude_each(box.select(lambda c, n: n[:, 2] > 0.9), 0.2, 0.8)
    assert len(each) == 4 and box.face_count == 32 + 4 * 4
    assert_closed_and_wound(box)
    with pytest.raises(ConfigError, match="faces of the mesh"):
        box.extrude([999])


def test_creases_and_the_modelling_subdivision_carry_them():
    box = QuadMesh.box(splits=1)
    box.crease(box.select(lambda c, n: n[:, 1] > 0.9), 3.0)
    assert len(box.creases) == 4 and set(box.creases.values()) == {3.0}
    finer = box.subdivided(1)
    assert finer.face_count == 24
    np.testing.assert_allclose(finer.positions, refine_uniform(box.control_mesh(), 1).positions)
    assert len(finer.creases) == 8 and set(finer.creases.values()) == {2.0}
    # The creased rim's children lie on the rim's old plane: the crease held the top edge sharp.
    rim = np.unique(np.array(list(finer.creases)))
    assert np.ptp(finer.positions[rim, 1]) < 1e-12
    assert len(box.subdivided(3).creases) == 0  # sharpness 3 lasts three levels


def test_the_ogre_cage_is_a_closed_symmetric_creased_control_mesh():
    low = box_steps()
    cage = ogre_cage()
    assert_closed_and_wound(low)
    assert_closed_and_wound(cage)
    # The modelling subdivision quadruples the box steps; the nose adds its two rings of a few faces, the brow one.
    assert 4 * low.face_count < cage.face_count <= 4 * low.face_count + 40 and 2000 <= cage.face_count <= 6000
    def snout(mesh):  # the farthest forward the face reaches between the upper lip and the eyes
        p = mesh.positions
        return p[(np.abs(p[:, 0]) < 0.05) & (p[:, 1] > 2.0) & (p[:, 1] < 2.15), 2].max()
    assert snout(cage) > snout(low.subdivided(1)) + 0.05  # the nose stands out of it

    def brow(mesh):  # the farthest forward the head reaches above his left eye
        p = mesh.positions
        return p[(np.abs(p[:, 0] - EYES[0][0]) < 0.06) & (p[:, 1] > EYES[0][1]) & (p[:, 1] < 2.25), 2].max()
    assert brow(low.subdivided(1)) < EYES[0][2] + 0.05 < brow(cage)  # the brow stands out over the eye's front
    size = np.ptp(cage.positions, axis=0)
    assert 2.0 < size[1] < 2.5 and size[0] > size[1]  # about 2.2 m tall, arms spread wider
    assert cage.mirror_check() < 1e-6 * size.max()
    assert len(cage.creases) > 0
    tips = low.select(lambda c, n: np.abs(c[:, 0]) > 1.5)  # the fingers reach past 1.5 m
    assert len(tips) >= 8
    table = build_patch_table(cage.control_mesh(), 2)
    regular, end_caps = table.patch_counts
    assert regular > end_caps > 0
