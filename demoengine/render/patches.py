"""The GPU side of Catmull-Clark patches (geometry/subdivision/patches.py):
patch points drawn as GL patches through tessellation stages that evaluate
each patch where the tessellator puts its vertices
(``shaders/subdivision/patch.glsl``). ``capture_patches`` reads the
evaluated grid of every patch back, one vertex a texel of a float target,
which is how the GPU's surface is checked against the CPU evaluator."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, DeviceError
from ..geometry.subdivision import PatchTable
from ..geometry.subdivision.patches import END_CAP_POINTS
from ..gpu import Buffer, Device, VertexArray, VertexBinding, VertexFormat
from .capture import capture

CAPTURE_STAGES = {"vertex": "subdivision/capture.vert.glsl", "tess_control": "subdivision/capture.tesc.glsl",
                  "tess_evaluation": "subdivision/capture.tese.glsl", "fragment": "subdivision/capture.frag.glsl"}
#: The tessellation level every OpenGL 4 device reaches (GL_MAX_TESS_GEN_LEVEL is at least 64).
MAX_TESS_LEVEL = 64


def patch_defines(kind: str, end_caps: str) -> dict[str, object]:
    """The defines of patch.glsl for regular patches or a table's end caps."""
    if kind == "regular":
        return {"PATCH_POINTS": 16}
    return {"PATCH_POINTS": END_CAP_POINTS[end_caps], "GREGORY": end_caps == "gregory"}


def capture_patches(device: Device, table: PatchTable, values: np.ndarray, level: int = 4
                    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every patch of ``table`` over control values (V, 3) tessellated
    ``level`` times a side and evaluated on the GPU: per kind ("regular",
    "irregular"), positions and unit normals (P, level + 1, level + 1, 3),
    indexed [patch, j (v), i (u)] at (u, v) = (i, j) / level."""
    if not device.capabilities.tessellation:
        raise DeviceError("evaluating patches on the GPU needs tessellation shaders (OpenGL 4.0)",
                          where=device.capabilities.renderer, hint="evaluate on the CPU: PatchTable.evaluate")
    if not 1 <= level <= MAX_TESS_LEVEL:
        raise ConfigError(f"tessellation level {level} is outside 1..{MAX_TESS_LEVEL}")
    values = np.asarray(values, dtype=np.float64)
    side = level + 1
    results = {}
    for kind, points in zip(("regular", "irregular"), table.control_points(values)):
        if not len(points):
            results[kind] = (np.zeros((0, side, side, 3)), np.zeros((0, side, side, 3)))
            continue
        per_patch = points.shape[1]
        program = device.programs.get(**CAPTURE_STAGES, defines=patch_defines(kind, table.end_caps))
        count = len(points) * side * side
        buffer = Buffer(device, np.ascontiguousarray(points.reshape(-1, 3), dtype=np.float32))
        array = VertexArray(device, program, [VertexBinding(buffer, [("in_position", VertexFormat(3))])])

        def draw(size, program=program, array=array, per_patch=per_patch):
            program.set("u_level", float(level))
            program.set("u_size", size)
            array.draw("patches", patch_vertices=per_patch)

        try:
            positions, normals = (texels[:, :3].astype(np.float64) for texels in
                                  capture(device, count, 2, draw, label="patch-capture"))
        finally:
            array.release()
            buffer.release()
        results[kind] = (positions.reshape(len(points), side, side, 3), normals.reshape(len(points), side, side, 3))
    return results
