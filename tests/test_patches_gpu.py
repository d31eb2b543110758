"""Catmull-Clark patches evaluated by the GPU's tessellation stages against
the CPU patch evaluator at the same (patch, u, v): B-spline patches
(boundaries and creases included) and every kind of end cap."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from demoengine.demos.dawn_character import cube_sphere_cage
from demoengine.errors import ConfigError, DeviceError
from demoengine.geometry.subdivision import INFINITE, ControlMesh, build_patch_table
from demoengine.render.patches import capture_patches

LEVEL = 5


def sculpted_sphere(**options) -> ControlMesh:
    counts, indices, positions = cube_sphere_cage(2)
    return ControlMesh(counts, indices, positions * [1.0, 1.4, 0.8] + [0.2, 0.0, -0.1], **options)


def open_sheet_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 5 x 5 bumpy sheet with an open boundary and corners, as (face counts, face indices, positions)."""
    j, i = np.meshgrid(np.arange(6), np.arange(6))
    positions = np.column_stack([j.ravel(), i.ravel(), 0.3 * np.sin(j.ravel()) * np.cos(i.ravel())]).astype(float)
    a = (i[:-1, :-1] * 6 + j[:-1, :-1]).ravel()
    return np.full(len(a), 4), np.stack([a, a + 1, a + 7, a + 6], 1).ravel(), positions


def open_sheet() -> ControlMesh:
    """The sheet of ``open_sheet_arrays`` as a control mesh."""
    return ControlMesh(*open_sheet_arrays())


def assert_matches_cpu(device, mesh: ControlMesh, table) -> None:
    gpu = capture_patches(device, table, mesh.positions, LEVEL)
    size = np.ptp(mesh.positions, axis=0).max()
    grid = np.linspace(0.0, 1.0, LEVEL + 1)
    u, v = np.meshgrid(grid, grid)  # [j, i]: u along i
    compared = 0
    for kind, (positions, normals) in gpu.items():
        count = len(positions)
        if not count:
            continue
        patches = np.repeat(np.arange(count), u.size)
        p, d_u, d_v = table.evaluate(mesh.positions, kind, patches, np.tile(u.ravel(), count), np.tile(v.ravel(), count))
        n = np.cross(d_u, d_v)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        np.testing.assert_allclose(positions.reshape(-1, 3), p, atol=1e-5 * size, err_msg=kind)
        np.testing.assert_allclose(normals.reshape(-1, 3), n, atol=1e-4, err_msg=kind)
        compared += count
    assert compared == sum(table.patch_counts)


@pytest.mark.parametrize("end_caps", ["gregory", "bspline", "bilinear"])
def test_the_gpu_evaluates_every_patch_as_the_cpu_does(device, end_caps):
    mesh = sculpted_sphere(edge_creases=([[0, 1], [1, 2]], [INFINITE, 1.5]))
    table = build_patch_table(mesh, 2, end_caps=end_caps)
    assert all(table.patch_counts)  # both kinds drawn
    assert_matches_cpu(device, mesh, table)


def test_boundary_patches_are_evaluated_as_the_cpu_does(device):
    mesh = open_sheet()
    table = build_patch_table(mesh, 2)
    assert table.regular_boundary.any()
    assert_matches_cpu(device, mesh, table)


def test_without_tessellation_or_beyond_its_levels_the_capture_says_why(device, monkeypatch):
    mesh = sculpted_sphere()
    table = build_patch_table(mesh, 1)
    with pytest.raises(ConfigError, match="outside 1..64"):
        capture_patches(device, table, mesh.positions, 65)
    monkeypatch.setattr(device, "capabilities", dataclasses.replace(device.capabilities, tessellation=False))
    with pytest.raises(DeviceError, match="tessellation shaders"):
        capture_patches(device, table, mesh.positions, 4)
