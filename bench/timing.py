"""What the benchmarks time with: the median wall time of a call."""

from __future__ import annotations

import statistics
import time


def median_ms(work, repeats: int, *, warm: int = 1) -> float:
    """The median wall time of ``work()`` over ``repeats`` calls, in
    milliseconds, after ``warm`` untimed calls (caches, compiles, imports)."""
    for _ in range(warm):
        work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)
