"""Where every patch's sides lie on the control mesh, exactly: the basis of
crack-free tessellation. Two patches that meet along a side must cut it
into the same segments, so whatever decides the cuts (a tessellation factor
from the side's length on screen) has to be one number both read. Each side
of each patch is found, from the patch's domain map, as a dyadic interval
on a line of the control mesh that both neighbours name alike:

* along a control edge: the edge's index and the interval measured from its
  lower-numbered vertex (so the faces on either side, which run the edge in
  opposite directions, agree);
* along a spoke of a polygon (from an edge's midpoint to the face's centre:
  where its quad sub-faces meet): the face, the spoke and the interval from
  the midpoint;
* inside one face or sub-face: the face, the sub-face, which parameter is
  constant, its value and the interval along the other.

Intervals are integers in units of 2^-20 of the line (patches are at most
six levels deep, so every end is exact). On a closed mesh every line is
covered exactly twice, once from each side; a side that covers two of its
neighbour's is a transition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Units of a line's length in which side intervals are counted.
RESOLUTION = 1 << 20
_CORNERS = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])


@dataclass(frozen=True)
class PatchSides:
    """Every patch side (regular patches first, then end caps; four a patch,
    side k from corner k to k + 1): ``line`` indexes ``lines`` (the distinct
    line keys), ``interval`` its (low, high) ends on that line in units of
    1/RESOLUTION, ``reversed`` whether the side runs from high to low."""

    line: np.ndarray
    interval: np.ndarray
    reversed: np.ndarray
    lines: list

    def coverage(self) -> dict[int, list[tuple[int, int, int]]]:
        """Per line, its pieces as (start, end, how many sides cover it): between each two ends of sides
        on it in turn. By one sweep over every line at once: a side adds one from its low end and takes
        it away at its high end, so a piece's count is the sum of what the ends at or before its start add."""
        count = len(self.line)
        lines = np.repeat(self.line, 2)
        ends = self.interval.reshape(-1)
        steps = np.tile([1, -1], count)
        order = np.lexsort((ends, lines))
        lines, ends, steps = lines[order], ends[order], steps[order]
        first = np.r_[True, (lines[1:] != lines[:-1]) | (ends[1:] != ends[:-1])]  # each (line, end) once
        at = np.cumsum(first) - 1
        cut_line, cut_end = lines[first], ends[first]
        added = np.bincount(at, weights=steps, minlength=len(cut_line)).astype(np.int64)
        running = np.cumsum(added)  # a line's sides all end on it, so each line's sum returns to zero
        inner = np.flatnonzero(cut_line[:-1] == cut_line[1:])  # a cut followed by another on its line
        pieces: dict[int, list[tuple[int, int, int]]] = {int(line): [] for line in np.unique(self.line).tolist()}
        for line, start, end, covered in zip(cut_line[inner].tolist(), cut_end[inner].tolist(),
                                             cut_end[inner + 1].tolist(), running[inner].tolist()):
            pieces[line].append((start, end, covered))
        return pieces


def _face_params(domains: np.ndarray) -> np.ndarray:
    """Each patch's four corners in its (sub-)face's parameters, (P, 4, 2), in units of 1/RESOLUTION."""
    points = np.einsum("pij,kj->pki", domains, _CORNERS)
    return np.rint(points * RESOLUTION).astype(np.int64)


def patch_sides(table, level) -> PatchSides:
    """The sides of every patch of ``table`` over the control mesh's base level ``level``
    (``ControlMesh.level(0)``: its faces, corners and edges)."""
    faces = np.concatenate([table.regular_faces, table.irregular_faces]).astype(np.int64)
    subfaces = np.concatenate([table.regular_subfaces, table.irregular_subfaces]).astype(np.int64)
    domains = np.concatenate([table.regular_domains, table.irregular_domains]) if len(table.irregular_faces) \
        else table.regular_domains
    corners = _face_params(domains)
    keys, intervals = [], []
    for patch in range(len(faces)):
        f, sub = int(faces[patch]), int(subfaces[patch])
        n = int(level.face_counts[f])
        first = int(level.face_offsets[f])
        for k in range(4):
            (s0, t0), (s1, t1) = corners[patch, k], corners[patch, (k + 1) % 4]
            key, a, b = _side(level, f, sub, n, first, int(s0), int(t0), int(s1), int(t1))
            keys.append(key)
            intervals.append((a, b))
    lines: dict = {}
    index = np.array([lines.setdefault(key, len(lines)) for key in keys], dtype=np.int64)
    ends = np.array(intervals, dtype=np.int64).reshape(-1, 2)
    return PatchSides(index, np.sort(ends, axis=1), ends[:, 0] > ends[:, 1], list(lines))


def _edge_interval(level, first: int, n: int, corner: int, a: int, b: int) -> tuple[tuple, int, int]:
    """A stretch of the face's edge from corner ``corner`` to the next, at (a, b) measured from that corner:
    the edge's key and the stretch measured from its lower vertex."""
    start = int(level.corner_vertex[first + corner])
    end = int(level.corner_vertex[first + (corner + 1) % n])
    edge = int(level.corner_edge[first + corner])
    if start > end:
        a, b = RESOLUTION - a, RESOLUTION - b
    return ("edge", edge), a, b


def _side(level, f: int, sub: int, n: int, first: int, s0: int, t0: int, s1: int, t1: int):
    """The line and interval of one patch side running (s0, t0) -> (s1, t1) in its (sub-)face's parameters."""
    full = RESOLUTION
    if sub < 0:  # a quad face: its four edges are its sides' lines
        if t0 == t1 == 0:
            return _edge_interval(level, first, n, 0, s0, s1)
        if s0 == s1 == full:
            return _edge_interval(level, first, n, 1, t0, t1)
        if t0 == t1 == full:
            return _edge_interval(level, first, n, 2, full - s0, full - s1)
        if s0 == s1 == 0:
            return _edge_interval(level, first, n, 3, full - t0, full - t1)
    else:  # sub-face k of a polygon: corner k, the midpoint of edge k, the centre, the midpoint of edge k - 1
        if t0 == t1 == 0:
            return _edge_interval(level, first, n, sub, s0 // 2, s1 // 2)
        if s0 == s1 == 0:
            return _edge_interval(level, first, n, (sub - 1) % n, full - t0 // 2, full - t1 // 2)
        if s0 == s1 == full:
            return ("spoke", f, sub), t0, t1
        if t0 == t1 == full:
            return ("spoke", f, (sub - 1) % n), s0, s1
    if s0 == s1:
        return ("inner", f, sub, 0, int(s0)), t0, t1
    return ("inner", f, sub, 1, int(t0)), s0, s1
