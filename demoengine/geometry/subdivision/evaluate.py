"""Evaluating stencil tables every frame: refined values (``table @
values``) and limit positions with tangents and unit normals, with the
fastest kernel available.

With numba (the ``fast`` extra) the products are compiled loops over the
sparse rows, on one core or all (``ThreadChoice``: whichever is faster for
the table, timed on its first calls), and the limit evaluation reads the sparse
structure once for the position and both tangents (as OpenSubdiv's limit
stencil tables do), then makes the normal in the same pass. Without it,
SciPy's sparse products in double precision (faster than SciPy's single
precision ones) do the same work in three passes. ``kernel`` chooses:
``"auto"`` (numba when installed), ``"numba"`` or ``"scipy"``.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from ...errors import ConfigError

try:
    import numba
except ImportError:  # the fast extra is not installed: SciPy does the products
    numba = None

KERNELS = ("auto", "numba", "scipy")
#: Nonzeros below which a compiled kernel runs on one thread: starting the others costs more than they save.
MIN_PARALLEL_WORK = 200_000
#: Calls over which a larger kernel times one thread against all of them, in turn, before keeping the faster.
THREAD_TRIALS = 6


class ThreadChoice:
    """How many threads one kernel's calls run on: one for small work; for
    larger work one and all of numba's, each timed over the first
    THREAD_TRIALS calls in turn, then the faster kept, so the kernel is
    never slower than one thread, busy cores included (two threads on a
    loaded two-core machine were up to several times slower than one)."""

    def __init__(self, work: int, clock=None):
        import time
        self.clock = clock or time.perf_counter
        most = numba.config.NUMBA_NUM_THREADS if numba is not None else 1
        self.candidates = (1,) if work < MIN_PARALLEL_WORK or most == 1 else (1, most)
        self.times: dict[int, list[float]] = {n: [] for n in self.candidates}
        self.chosen = self.candidates[0] if len(self.candidates) == 1 else None
        self.calls = 0

    def run(self, call) -> None:
        """``call()`` on the chosen number of threads (while still choosing, the next one to time)."""
        threads = self.chosen if self.chosen is not None else self.candidates[self.calls % len(self.candidates)]
        self.calls += 1
        before = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            start = self.clock()
            call()
            elapsed = self.clock() - start
        finally:
            numba.set_num_threads(before)
        if self.chosen is None:
            self.times[threads].append(elapsed)
            if self.calls >= THREAD_TRIALS:
                self.chosen = min(self.candidates, key=lambda n: sorted(self.times[n])[len(self.times[n]) // 2])


def kernel_name(kernel: str = "auto") -> str:
    """The kernel ``kernel`` resolves to: "numba" or "scipy"."""
    if kernel not in KERNELS:
        raise ConfigError(f"stencil kernel {kernel!r} is not one of {KERNELS}")
    if kernel == "numba" and numba is None:
        raise ConfigError("the numba stencil kernel needs numba", hint='pip install "demoengine[fast]"')
    return "numba" if kernel == "numba" or (kernel == "auto" and numba is not None) else "scipy"


class StencilEvaluator:
    """A (rows, V) stencil table made ready to apply every frame:
    ``evaluator.apply(values)`` is ``table @ values`` in float32 for
    per-vertex data (V, C)."""

    def __init__(self, table: sparse.csr_matrix):
        table = sparse.csr_matrix(table)
        table.sum_duplicates()
        self.shape = table.shape
        self.indptr = table.indptr.astype(np.int32)
        self.indices = table.indices.astype(np.int32)
        self.weights = table.data.astype(np.float32)
        self._double = None  # SciPy's path, made on first use
        self.threads = ThreadChoice(len(self.weights)) if numba is not None else None

    def apply(self, values: np.ndarray, kernel: str = "auto") -> np.ndarray:
        """The table's rows applied to ``values`` (V, C)."""
        values = np.asarray(values)
        if values.ndim != 2 or values.shape[0] != self.shape[1]:
            raise ConfigError(f"values of shape {values.shape} do not fit a table over {self.shape[1]} vertices")
        if kernel_name(kernel) == "scipy":
            if self._double is None:
                self._double = sparse.csr_matrix((self.weights.astype(np.float64), self.indices, self.indptr),
                                                 shape=self.shape)
            return (self._double @ values.astype(np.float64, copy=False)).astype(np.float32)
        source = np.ascontiguousarray(values, dtype=np.float32)
        out = np.empty((self.shape[0], source.shape[1]), dtype=np.float32)
        kernel = _rows3 if source.shape[1] == 3 else _rows
        self.threads.run(lambda: kernel(self.indptr, self.indices, self.weights, source, out))
        return out


class LimitTable:
    """Limit position and tangent stencils on one sparse structure: per
    nonzero, three weights (position, tangent u, tangent v), float32, kept
    as three arrays (``weights[k]``). Table
    row ``i`` gives output row ``order[i]``, so that a table can be built in
    whatever order is cheapest. ``evaluate`` gives positions, both tangents
    and unit normals (``cross(tangent_u, tangent_v)``) in output order."""

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, order: np.ndarray,
                 columns: int):
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.indices = np.asarray(indices, dtype=np.int32)
        self.weights = np.ascontiguousarray(weights, dtype=np.float32)  # (3, nonzeros)
        self.order = np.asarray(order, dtype=np.int64)
        rows = len(self.indptr) - 1
        if self.weights.shape != (3, len(self.indices)) or self.indptr[-1] != len(self.indices) or \
                len(self.order) != rows:
            raise ConfigError("a limit table needs one row order entry per row and three weights per nonzero")
        self.shape = (rows, int(columns))
        self._scipy = None
        self.threads = ThreadChoice(3 * len(self.indices)) if numba is not None else None

    def matrix(self, which: int) -> sparse.csr_matrix:
        """Position (0), tangent u (1) or tangent v (2) stencils as a CSR matrix in output row order."""
        inverse = np.empty_like(self.order)
        inverse[self.order] = np.arange(len(self.order))
        table = sparse.csr_matrix((self.weights[which], self.indices, self.indptr), shape=self.shape)
        return table[inverse]

    def evaluate(self, values: np.ndarray, kernel: str = "auto") -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                          np.ndarray]:
        """(positions, tangent u, tangent v, unit normals), float32, for control positions (V, 3)."""
        values = np.asarray(values)
        if values.shape != (self.shape[1], 3):
            raise ConfigError(f"positions of shape {values.shape} do not fit a limit table over {self.shape[1]} "
                              "vertices")
        if kernel_name(kernel) == "scipy":
            if self._scipy is None:
                self._scipy = [sparse.csr_matrix((self.weights[k], self.indices, self.indptr), shape=self.shape)
                               for k in range(3)]
            x = values.astype(np.float64, copy=False)
            p, tu, tv = (m @ x for m in self._scipy)
            n = np.cross(tu, tv)
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
            out = [np.empty((self.shape[0], 3), dtype=np.float32) for _ in range(4)]
            for target, result in zip(out, (p, tu, tv, n)):
                target[self.order] = result
            return tuple(out)
        source = np.ascontiguousarray(values, dtype=np.float32)
        out = [np.empty((self.shape[0], 3), dtype=np.float32) for _ in range(4)]
        self.threads.run(lambda: _limit_rows(self.indptr, self.indices, self.weights, self.order, source, *out))
        return tuple(out)


def evaluate_bspline_compiled(points: np.ndarray, u: np.ndarray, v: np.ndarray):
    """Bicubic B-spline patches (N, 16, C) at (u, v) as a compiled loop (numba; None without it): position,
    d/du, d/dv in float64, the same arithmetic as ``patches.evaluate_bspline``'s NumPy, one pass per point
    (NumPy's three products over gathered copies were 10-16 times OpenSubdiv's time per point)."""
    if numba is None:
        return None
    points = np.ascontiguousarray(points, dtype=np.float64).reshape(len(points), 16, -1)
    out = [np.empty((len(points), points.shape[2])) for _ in range(3)]
    _bspline_points(points, np.ascontiguousarray(u, dtype=np.float64), np.ascontiguousarray(v, dtype=np.float64),
                    *out)
    return tuple(out)


if numba is not None:
    @numba.njit(cache=True)
    def _bspline_weights(t, weights, derivatives):  # pragma: no cover - compiled
        s = 1.0 - t
        weights[0] = s * s * s / 6.0
        weights[1] = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0
        weights[2] = (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0
        weights[3] = t * t * t / 6.0
        derivatives[0] = -3.0 * s * s / 6.0
        derivatives[1] = (9.0 * t * t - 12.0 * t) / 6.0
        derivatives[2] = (-9.0 * t * t + 6.0 * t + 3.0) / 6.0
        derivatives[3] = 3.0 * t * t / 6.0

    @numba.njit(cache=True)
    def _bspline_points(points, u, v, position, d_u, d_v):  # pragma: no cover - compiled
        bu, du, bv, dv = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
        components = points.shape[2]
        for n in range(len(u)):
            _bspline_weights(u[n], bu, du)
            _bspline_weights(v[n], bv, dv)
            for c in range(components):
                p = a = b = 0.0
                for j in range(4):
                    for i in range(4):
                        x = points[n, 4 * j + i, c]
                        p += bv[j] * bu[i] * x
                        a += bv[j] * du[i] * x
                        b += dv[j] * bu[i] * x
                position[n, c], d_u[n, c], d_v[n, c] = p, a, b

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def _rows3(indptr, indices, weights, source, out):  # pragma: no cover - compiled
        for row in numba.prange(len(indptr) - 1):
            x = y = z = np.float32(0.0)
            for k in range(indptr[row], indptr[row + 1]):
                w = weights[k]
                j = indices[k]
                x += w * source[j, 0]
                y += w * source[j, 1]
                z += w * source[j, 2]
            out[row, 0], out[row, 1], out[row, 2] = x, y, z

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def _rows(indptr, indices, weights, source, out):  # pragma: no cover - compiled
        components = source.shape[1]
        for row in numba.prange(len(indptr) - 1):
            for c in range(components):
                out[row, c] = 0.0
            for k in range(indptr[row], indptr[row + 1]):
                w = weights[k]
                j = indices[k]
                for c in range(components):
                    out[row, c] += w * source[j, c]

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def _limit_rows(indptr, indices, weights, order, source, position, tangent_u, tangent_v, normal):  # pragma: no cover
        for i in numba.prange(len(indptr) - 1):
            row = order[i]
            px = py = pz = ux = uy = uz = vx = vy = vz = np.float32(0.0)
            for k in range(indptr[i], indptr[i + 1]):
                j = indices[k]
                x, y, z = source[j, 0], source[j, 1], source[j, 2]
                a, b, c = weights[0, k], weights[1, k], weights[2, k]
                px += a * x
                py += a * y
                pz += a * z
                ux += b * x
                uy += b * y
                uz += b * z
                vx += c * x
                vy += c * y
                vz += c * z
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            length = np.sqrt(nx * nx + ny * ny + nz * nz)
            scale = np.float32(1.0) / length if length > 0 else np.float32(0.0)
            position[row, 0], position[row, 1], position[row, 2] = px, py, pz
            tangent_u[row, 0], tangent_u[row, 1], tangent_u[row, 2] = ux, uy, uz
            tangent_v[row, 0], tangent_v[row, 1], tangent_v[row, 2] = vx, vy, vz
            normal[row, 0], normal[row, 1], normal[row, 2] = nx * scale, ny * scale, nz * scale
