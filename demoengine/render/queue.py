"""The render queue's two rules, in NumPy: the order a pass draws its
commands in, and the runs of one group that become instanced batches at
aligned offsets of the pass's instance buffer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .draws import PASS_BLEND


def sort_draws(pass_index: np.ndarray, program_id: np.ndarray, group_id: np.ndarray,
               depth: np.ndarray) -> np.ndarray:
    """The drawing order of draws given by per-draw keys (Filament's packed
    key, as a lexical sort): opaque and masked draws by pass, program and
    group, then front to back; blended draws after them, back to front.
    Ties keep their input order."""
    blended = pass_index == PASS_BLEND
    solid = np.flatnonzero(~blended)
    solid = solid[np.lexsort((depth[solid], group_id[solid], program_id[solid], pass_index[solid]))]
    transparent = np.flatnonzero(blended)
    transparent = transparent[np.argsort(-depth[transparent], kind="stable")]
    return np.concatenate([solid, transparent])


@dataclass
class BatchPlan:
    """Instanced batches over a sorted list of draws, as parallel arrays:
    batch ``i`` draws ``count[i]`` instances of group ``group[i]``, the sorted
    draws ``first[i]`` onwards, whose instance data sits from byte
    ``offset[i]`` of the instance buffer; ``draw_offsets`` gives every
    sorted draw's byte offset and ``end`` the bytes used."""

    group: np.ndarray
    first: np.ndarray
    count: np.ndarray
    offset: np.ndarray
    draw_offsets: np.ndarray
    end: int


def plan_batches(groups: np.ndarray, strides: np.ndarray, capacities: np.ndarray, align: int,
                 start: int = 0) -> BatchPlan:
    """Cut a sorted list of draws (their group ids) into runs of one group,
    no run longer than its group's ``capacities`` instances of ``strides``
    bytes each (per-group arrays), each run starting at a multiple of
    ``align`` bytes, from byte ``start`` on."""
    groups = np.asarray(groups, dtype=np.int64)
    n = len(groups)
    start = -(-start // align) * align
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return BatchPlan(empty, empty, empty, empty, empty, start)
    starts = np.flatnonzero(np.r_[True, groups[1:] != groups[:-1]])
    lengths = np.diff(np.r_[starts, n])
    capacity = np.asarray(capacities, dtype=np.int64)[groups[starts]]
    chunks = -(-lengths // capacity)
    chunk_index = np.arange(chunks.sum()) - np.repeat(np.cumsum(chunks) - chunks, chunks)
    first = np.repeat(starts, chunks) + np.repeat(capacity, chunks) * chunk_index
    count = np.minimum(np.repeat(capacity, chunks), np.repeat(starts + lengths, chunks) - first)
    stride = np.asarray(strides, dtype=np.int64)[groups[first]]
    padded = -(-(count * stride) // align) * align
    offset = start + np.cumsum(padded) - padded
    draw_offsets = np.repeat(offset, count) + (np.arange(n) - np.repeat(first, count)) * np.repeat(stride, count)
    return BatchPlan(groups[first], first, count, offset, draw_offsets, int(offset[-1] + padded[-1]))
