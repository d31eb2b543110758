"""A patch table tessellated on the GPU, crack-free
(``shaders/subdivision/tessellated.glsl``; the rule and its CPU twin are
``geometry/subdivision/tessellation.py``): the tables as storage buffers
made once, the patch points and this frame's side levels written each
frame (from the CPU's, or made on the GPU from the control values alone:
``update_on_gpu``, render/patch_compute.py), and the whole table drawn as
one draw of single-vertex patches.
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
from .patch_compute import CagePose, PatchCompute, SkinnedCage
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
        self._values: Buffer | None = None
        self._compute: PatchCompute | None = None
        self._pose: CagePose | None = None
        self._levels = Buffer(device, size=6 * 4 * tessellation.patch_count, dynamic=True, label="patch-levels")
        self._arrays: dict[int, VertexArray] = {}  # by id(program): the passes' programs alternate every frame
        self._runs: list[tuple[int, int]] = []

    def update(self, values: np.ndarray, levels: Levels, points=None) -> None:
        """This frame's control values (V, 3; or V, 4 with a value such as
        occlusion carried in w) and levels (``TessellationTable.levels``);
        ``points``: the patch points of ``values``, when already made."""
        values = _with_w(values)
        regular, irregular = self.tessellation.table.control_points(values) if points is None else points
        points = np.ascontiguousarray(np.concatenate([regular.reshape(-1, 4), irregular.reshape(-1, 4)]),
                                      dtype=np.float32)
        self._points = _fresh(self.device, self._points, points.nbytes, "patch-points")
        self._points.write(points)
        grid = self.tessellation.grid_levels(levels)
        self._levels.orphan()
        self._levels.write(grid.astype(np.int32))
        self._runs = draw_runs(grid, self.device.capabilities.tessellation_vertex_budget)

    def update_on_gpu(self, values, model: np.ndarray, view_projection: np.ndarray,
                      viewport_height: float, pixels_per_segment: float, max_error: float | None = None) -> None:
        """This frame's control values (V, 3 or 4), or a SkinnedCage the GPU poses into them, alone
        from the CPU: compute shaders make their patch points and the camera's levels
        (``TessellationTable.levels``' arguments; render/patch_compute.py). Where the device caps a
        draw's tessellated vertices, the levels are read back to split the draw."""
        if self._compute is None:
            self._compute = PatchCompute(self.device, self.tessellation)
        if isinstance(values, SkinnedCage):
            if self._pose is None or self._pose.key != values.key:
                if self._pose is not None:
                    self._pose.release()
                self._pose = CagePose(self.device, values)
            self._values = _fresh(self.device, self._values, 16 * self._pose.vertices, "control-values")
            self._pose.run(values.matrices, self._values)
        else:
            values = np.ascontiguousarray(_with_w(values), dtype=np.float32)
            self._values = _fresh(self.device, self._values, values.nbytes, "control-values")
            self._values.write(values)
        self._points = _fresh(self.device, self._points, 32 * max(self._compute.points.rows, 1), "patch-points")
        self._compute.patch_points(self._values, self._points)
        self._compute.levels(self._values, self._points, self._static[0], self._levels, model, view_projection,
                             viewport_height, pixels_per_segment, max_error)
        budget = self.device.capabilities.tessellation_vertex_budget
        self._runs = [(0, self.tessellation.patch_count)] if budget is None else \
            draw_runs(self.grid_levels(), budget)

    def grid_levels(self) -> np.ndarray:
        """The levels the patches are drawn at (P, 6), read back (a wait for the GPU)."""
        return self._levels.read_array(np.int32, (-1, 6)).astype(np.int64)

    def piece_levels(self) -> np.ndarray:
        """The segments of every piece (Q,) the GPU made at the last ``update_on_gpu``, read back."""
        return self._compute.piece_levels()

    def triangles(self) -> int:
        """The triangles the GPU's levels made, counted by the GPU a frame ago (``PatchCompute.triangles``)."""
        return self._compute.triangles()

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
        for resource in (*self._static, self._levels, self._points, self._values, self._compute, self._pose,
                         *self._arrays.values()):
            if resource is not None:
                resource.release()
        self._arrays.clear()


def _with_w(values: np.ndarray) -> np.ndarray:
    """Control values as (V, 4): a w of 1 added to bare positions."""
    values = np.asarray(values, dtype=np.float64)
    return np.concatenate([values, np.ones((len(values), 1))], axis=1) if values.shape[1] == 3 else values[:, :4]


def _fresh(device: Device, buffer: Buffer | None, nbytes: int, label: str) -> Buffer:
    """A dynamic buffer of ``nbytes`` for this frame's contents: ``buffer`` orphaned where its size is
    right, else a new one (``buffer`` released)."""
    if buffer is not None and buffer.size == nbytes:
        buffer.orphan()
        return buffer
    if buffer is not None:
        buffer.release()
    return Buffer(device, size=nbytes, dynamic=True, label=label)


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
