"""A patch table's per-frame work in compute shaders, so that a posed
subdivision surface costs the CPU one upload of its control values:
the patch points (the table's stencils applied to them, as OpenSubdiv's
GLComputeEvaluator does, ``shaders/subdivision/stencils.comp.glsl``) and
the camera's tessellation levels (``shaders/subdivision/levels.comp.glsl``,
the same rules, ties and owners as ``TessellationTable.levels``, its CPU
twin and reference). The levels land in the buffer the tessellation
stages read; the triangles they make are counted on the GPU and read a
frame later, so the CPU never waits for them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import sparse

from ..geometry.subdivision.patches import END_CAP_POINTS
from ..geometry.subdivision.tessellation import TessellationTable
from ..gpu import Buffer, Device

#: Invocations a work group of both compute files (their local_size_x).
GROUP_SIZE = 64


class StencilBuffers:
    """A stencil table (N, V) as the compute stage reads it: each row's first
    tap (N + 1,), the taps as (column, weight) pairs, and each row's origin:
    the first control vertex of row ``origin_rows[row]``, which the rows of a
    group share. Applied, it writes the N points, then the N points less
    their origins (an output of 2 N vec4s)."""

    def __init__(self, device: Device, stencils: sparse.csr_matrix, origin_rows: np.ndarray, label: str):
        stencils = sparse.csr_matrix(stencils)
        taps = np.zeros(max(stencils.nnz, 1), dtype=[("column", np.int32), ("weight", np.float32)])
        taps["column"][:stencils.nnz] = stencils.indices
        taps["weight"][:stencils.nnz] = stencils.data
        origin_rows = np.asarray(origin_rows, dtype=np.int64)
        start, end = stencils.indptr[origin_rows], stencils.indptr[origin_rows + 1]
        first_tap = np.minimum(start, max(stencils.nnz - 1, 0))  # (an empty row's origin: vertex 0)
        origins = np.zeros(max(stencils.shape[0], 1), dtype=np.int32)
        origins[:stencils.shape[0]] = np.where(end > start, stencils.indices[first_tap], 0) if stencils.nnz else 0
        self.rows = stencils.shape[0]
        self._offsets = Buffer(device, stencils.indptr.astype(np.int32), label=f"{label}-rows")
        self._taps = Buffer(device, taps, label=f"{label}-taps")
        self._origins = Buffer(device, origins, label=f"{label}-origins")

    def apply(self, program, values: Buffer, output: Buffer) -> None:
        """Write every row's weighted sum of ``values`` (vec4s) into ``output``, then each less its
        origin."""
        if not self.rows:
            return
        for binding, buffer in enumerate((output, values, self._offsets, self._taps, self._origins)):
            buffer.bind_to_storage_block(binding)
        program.set("u_rows", self.rows)
        program.run(-(-self.rows // GROUP_SIZE))

    def release(self) -> None:
        """Free the buffers."""
        for buffer in (self._offsets, self._taps, self._origins):
            buffer.release()


@dataclass(frozen=True)
class SkinnedCage:
    """Control values the GPU poses (``shaders/subdivision/pose.comp.glsl``):
    linear blend skinning of the rest values by this frame's joint matrices
    (J, 4, 4). ``rest`` makes (rest values (V, 4), joints (V, K), weights
    (V, K)), called only when ``key`` (what they are made from) changes."""

    key: tuple
    rest: Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]
    matrices: np.ndarray


class CagePose:
    """A skinned cage's rest values and influences on the GPU (four joints a
    set), made again when the cage's key changes, and its joints' top three
    rows written each frame."""

    def __init__(self, device: Device, cage: SkinnedCage):
        self.device, self.key = device, cage.key
        rest, joints, weights = cage.rest()
        self.vertices, count = len(rest), joints.shape[1]
        sets = -(-count // 4)
        influences = np.zeros((self.vertices, sets), dtype=[("joints", np.int32, 4), ("weights", np.float32, 4)])
        for field, values in (("joints", joints), ("weights", weights)):  # padded to whole sets with weight 0
            padded = np.zeros((self.vertices, 4 * sets), dtype=influences.dtype[field].base)
            padded[:, :count] = values
            influences[field] = padded.reshape(self.vertices, sets, 4)
        self._rest = Buffer(device, np.ascontiguousarray(rest, dtype=np.float32), label="cage-rest")
        self._influences = Buffer(device, influences, label="cage-influences")
        self._rows: Buffer | None = None
        self._program = device.programs.compute("subdivision/pose.comp.glsl", {"INFLUENCE_SETS": sets})

    def run(self, matrices: np.ndarray, values: Buffer) -> None:
        """Write the cage posed by ``matrices`` (J, 4, 4) into ``values`` (V vec4s)."""
        rows = np.ascontiguousarray(np.asarray(matrices)[:, :3, :], dtype=np.float32)
        if self._rows is None or self._rows.size != rows.nbytes:
            if self._rows is not None:
                self._rows.release()
            self._rows = Buffer(self.device, rows, dynamic=True, label="cage-joints")
        else:
            self._rows.orphan()
            self._rows.write(rows)
        for binding, buffer in enumerate((values, self._rest, self._influences, self._rows)):
            buffer.bind_to_storage_block(binding)
        self._program.set("u_vertices", self.vertices)
        self._program.run(-(-self.vertices // GROUP_SIZE))

    def release(self) -> None:
        """Free the buffers."""
        for buffer in (self._rest, self._influences, self._rows):
            if buffer is not None:
                buffer.release()


class PatchCompute:
    """One tessellation table's compute work on one device: its stencils and
    samples' stencils, its pieces' ties, and this frame's pieces' levels."""

    def __init__(self, device: Device, tessellation: TessellationTable):
        self.device = device
        self.tessellation = tessellation
        table = tessellation.table
        width = END_CAP_POINTS[table.end_caps]
        regular_rows = table.regular.shape[0]
        point_rows = np.arange(regular_rows + table.irregular.shape[0])
        origins = np.where(point_rows < regular_rows, point_rows - point_rows % 16,
                           point_rows - (point_rows - regular_rows) % width)  # a patch's first point's
        self.points = StencilBuffers(device, sparse.vstack([table.regular, table.irregular]).tocsr(), origins,
                                     "patch-stencils")
        self.samples = StencilBuffers(device, tessellation.samples,  # a piece's first sample's
                                      np.arange(tessellation.samples.shape[0]) % max(tessellation.piece_count, 1),
                                      "piece-stencils")
        pieces = max(tessellation.piece_count, 1)
        ties = np.zeros((pieces, 2), dtype=np.int32)
        ties[:tessellation.piece_count] = np.stack([tessellation.piece_group, tessellation.most_segments], axis=1)
        self._ties = Buffer(device, ties, label="piece-ties")
        self._samples = Buffer(device, size=32 * max(self.samples.rows, 1), label="piece-samples")
        self._pieces = Buffer(device, size=8 * pieces, label="piece-levels")
        self._counts = [Buffer(device, size=4, label="patch-triangles") for _ in range(2)]
        self._frames = 0
        defines = {"END_CAP_POINTS": width}
        self._stencils = device.programs.compute("subdivision/stencils.comp.glsl")
        self._steps = [device.programs.compute("subdivision/levels.comp.glsl", {**defines, "LEVELS_STEP": step})
                       for step in (1, 2, 3, 4)]

    def patch_points(self, values: Buffer, points: Buffer) -> None:
        """The patch points (regular patches' 16 each, then the end caps') of control values ``values``
        (V vec4s) into ``points``."""
        self.points.apply(self._stencils, values, points)

    def levels(self, values: Buffer, points: Buffer, sides: Buffer, levels: Buffer, model: np.ndarray,
               view_projection: np.ndarray, viewport_height: float, pixels_per_segment: float,
               max_error: float | None) -> None:
        """This frame's six levels a patch into ``levels`` (as ``TessellationTable.grid_levels`` of
        ``TessellationTable.levels`` makes them) for control values ``values`` and their patch points
        ``points`` drawn with ``model`` into ``view_projection``; ``sides``: the tables' per-side rows."""
        tessellation = self.tessellation
        self.samples.apply(self._stencils, values, self._samples)
        model = np.asarray(model, dtype=np.float64)
        rows = np.asarray(view_projection, dtype=np.float64)
        uniforms = {"u_pieces": tessellation.piece_count, "u_patches": tessellation.patch_count,
                    "u_regular_patches": len(tessellation.table.regular_faces), "u_point_rows": self.points.rows,
                    "u_model": model.astype(np.float32),
                    "u_model_depth_row": (rows[3] @ model).astype(np.float32),
                    "u_pixels_per_unit": 0.5 * float(viewport_height) * float(np.linalg.norm(rows[1, :3])),
                    "u_pixels_per_segment": float(pixels_per_segment),
                    "u_max_error": 0.0 if max_error is None else float(max_error),
                    "u_stretch": float(np.linalg.norm(model[:3, :3], 2))}
        for binding, buffer in enumerate((points, sides, self._samples, self._pieces, self._ties, levels,
                                          self._counts[self._frames % 2])):
            buffer.bind_to_storage_block(binding)
        for step, program in zip((1, 2, 3, 4), self._steps):
            for name, value in uniforms.items():
                if program.has(name):
                    program.set(name, value)
            count = tessellation.piece_count if step in (1, 3) else tessellation.patch_count
            program.run(-(-count // GROUP_SIZE))
        self._frames += 1

    def piece_levels(self) -> np.ndarray:
        """The last frame's segments of every piece (Q,), read back (a wait for the GPU: for checks)."""
        held = self._pieces.read_array(np.int32, (-1, 2))[:self.tessellation.piece_count]
        return held[self.tessellation.piece_group, 1].astype(np.int64)

    def triangles(self) -> int:
        """The triangles the levels of the frame before the last make (the last, after the first
        frame): counted by the GPU a frame ago, so reading it does not wait for this frame's work."""
        return int(self._counts[(self._frames - (2 if self._frames > 1 else 1)) % 2].read_array(np.uint32)[0])

    def release(self) -> None:
        """Free the buffers (the programs belong to the device's cache)."""
        self.points.release()
        self.samples.release()
        for buffer in (self._ties, self._samples, self._pieces, *self._counts):
            buffer.release()
