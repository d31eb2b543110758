"""A patch table tessellated on the GPU, crack-free
(``shaders/subdivision/tessellated.glsl``; the rule and its CPU twin are
``geometry/subdivision/tessellation.py``): the tables as storage buffers
made once, the patch points and this frame's side levels written each
frame, and the whole table drawn as one draw of single-vertex patches.
``capture_sides`` reads back every vertex the GPU puts on a patch side,
which is how "the same vertex from both patches, bit for bit" is checked."""

from __future__ import annotations

import numpy as np

from ..errors import DeviceError
from ..geometry.subdivision.patches import END_CAP_POINTS
from ..geometry.subdivision.tessellation import MAX_LEVEL, Levels, TessellationTable
from ..gpu import Buffer, Device, VertexArray
from .capture import capture, capture_size
from .pass_kinds import CAPTURE_FRAGMENT
from .uniforms import pack_frame

TESSELLATED_STAGES = {"vertex": "subdivision/surface.vert.glsl", "tess_control": "subdivision/surface.tesc.glsl",
                      "tess_evaluation": "subdivision/surface.tese.glsl"}

#: Storage-buffer binding points of tessellated.glsl, in order: points, sides, pieces, side levels, texcoords,
#: colours.
BINDINGS = range(6)


def require_tessellation(device: Device) -> None:
    """A DeviceError unless the device has tessellation shaders and storage buffers (OpenGL 4.3)."""
    if not (device.capabilities.tessellation and device.capabilities.compute):
        raise DeviceError("tessellating patches on the GPU needs tessellation shaders and storage buffers "
                          "(OpenGL 4.3)", where=device.capabilities.renderer,
                          hint="tessellate on the CPU: geometry.subdivision.tessellation.tessellate")


def tessellation_defines(tessellation: TessellationTable) -> dict[str, object]:
    """The defines the tessellated stages need for this table."""
    return {"END_CAP_POINTS": END_CAP_POINTS[tessellation.table.end_caps], "MAX_TESS_LEVEL": MAX_LEVEL}


def draw_runs(grid: np.ndarray, budget: int | None) -> list[tuple[int, int]]:
    """(first patch, patch count) of the draws that tessellate patches of
    levels ``grid`` (``TessellationTable.grid_levels``), each making at most
    ``budget`` vertices (None: one draw). A patch's vertices are bounded by
    its inner grid's and its sides'."""
    total = len(grid)
    if budget is None or total == 0:
        return [(0, total)]
    made = np.cumsum((grid[:, 4] + 1) * (grid[:, 5] + 1) + grid[:, :4].sum(axis=1))
    runs, first = [], 0
    while first < total:
        reach = int(np.searchsorted(made, (made[first - 1] if first else 0) + budget, side="right"))
        end = max(reach, first + 1)
        runs.append((first, end - first))
        first = end
    return runs


class TessellatedPatches:
    """One patch table's tessellation on one device. ``texcoords`` and
    ``colors``: each patch's four corners' texture coordinates (P, 4, 2) and
    colours (P, 4, 4), as ``PatchTable.face_varying`` gives them, or None."""

    def __init__(self, device: Device, tessellation: TessellationTable, texcoords: np.ndarray | None = None,
                 colors: np.ndarray | None = None):
        require_tessellation(device)
        self.device = device
        self.tessellation = tessellation
        sides, pieces = tessellation.gpu_tables()
        corners = np.zeros((tessellation.patch_count, 4, 2)) if texcoords is None else texcoords
        colors = np.ones((1, 4, 4)) if colors is None else colors  # read only by programs with HAS_COLOR_0
        self._static = [Buffer(device, sides, label="patch-sides"), Buffer(device, pieces, label="patch-pieces"),
                        Buffer(device, corners.astype(np.float32), label="patch-texcoords"),
                        Buffer(device, colors.astype(np.float32), label="patch-colors")]
        self._points: Buffer | None = None
        self._levels = Buffer(device, size=6 * 4 * tessellation.patch_count, dynamic=True, label="patch-levels")
        self._arrays: dict[int, VertexArray] = {}  # by id(program): the passes' programs alternate every frame
        self._runs: list[tuple[int, int]] = []

    def update(self, values: np.ndarray, levels: Levels, points=None) -> None:
        """This frame's control values (V, 3; or V, 4 with a value such as
        occlusion carried in w) and levels (``TessellationTable.levels``);
        ``points``: the patch points of ``values``, when already made."""
        values = np.asarray(values, dtype=np.float64)
        if values.shape[1] == 3:
            values = np.concatenate([values, np.ones((len(values), 1))], axis=1)
        regular, irregular = self.tessellation.table.control_points(values[:, :4]) if points is None else points
        points = np.ascontiguousarray(np.concatenate([regular.reshape(-1, 4), irregular.reshape(-1, 4)]),
                                      dtype=np.float32)
        if self._points is None or self._points.size != points.nbytes:
            if self._points is not None:
                self._points.release()
            self._points = Buffer(self.device, points, dynamic=True, label="patch-points")
        else:
            self._points.orphan()
            self._points.write(points)
        grid = self.tessellation.grid_levels(levels)
        self._levels.orphan()
        self._levels.write(grid.astype(np.int32))
        self._runs = draw_runs(grid, self.device.capabilities.tessellation_vertex_budget)

    def draw(self, program) -> None:
        """Draw every patch with ``program`` (made of TESSELLATED_STAGES and
        these tables' defines) after ``update``."""
        if self._points is None:
            raise DeviceError("tessellated patches drawn before their first update()",
                              hint="call update(values, levels) each frame before draw()")
        buffers = [self._points, self._static[0], self._static[1], self._levels, self._static[2], self._static[3]]
        for binding, buffer in zip(BINDINGS, buffers):
            buffer.bind_to_storage_block(binding)
        program.set("u_regular_patches", len(self.tessellation.table.regular_faces))
        array = self._arrays.get(id(program))
        if array is None or array.program is not program:
            if array is not None:
                array.release()
            array = self._arrays[id(program)] = VertexArray(self.device, program, [])
        for first, count in self._runs:
            array.draw("patches", count=count, first=first, patch_vertices=1)

    def release(self) -> None:
        """Free the buffers."""
        for resource in (*self._static, self._levels, self._points, *self._arrays.values()):
            if resource is not None:
                resource.release()
        self._arrays.clear()


def capture_sides(device: Device, tessellation: TessellationTable, values: np.ndarray,
                  levels: Levels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every vertex the GPU puts on a patch side, as each patch computes it:
    (sides (N,) as 4 g + k, steps (N,) from the side's corner k, positions
    (N, 3) in the control values' space). A corner is captured once, on the
    first side of its patch that reaches it."""
    program = device.programs.get(**TESSELLATED_STAGES, fragment=CAPTURE_FRAGMENT,
                                  defines={**tessellation_defines(tessellation), "PASS_CAPTURE": True,
                                           "HAS_NORMAL": True, "SINGLE_INSTANCE": True})
    count = tessellation.patch_count * 4 * (MAX_LEVEL + 1)
    patches = TessellatedPatches(device, tessellation)
    frame = Buffer(device, pack_frame(np.eye(4), np.eye(4), (0, 0, 0), 1.0, (0, 0, 0), (0, 0, 0), 0.0,
                                      capture_size(count)))

    def draw(size):
        program.bind_block("Frame", frame)
        patches.draw(program)

    try:
        patches.update(values, levels)
        texels = capture(device, count, 1, draw, label="side-capture")[0]
    finally:
        frame.release()
        patches.release()
    written = np.flatnonzero(texels[:, 3] == 1.0)
    return written // (MAX_LEVEL + 1), written % (MAX_LEVEL + 1), texels[written, :3].astype(np.float64)
