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
    (``ControlMesh.level(0)``: its faces, corners and edges) on the lines the module names, numbered as
    they first come, patch after patch, side after side; all sides at once. A polygon's sub-face k runs
    from corner k to the midpoint of edge k, the centre and the midpoint of edge k - 1."""
    faces = np.concatenate([table.regular_faces, table.irregular_faces]).astype(np.int64)
    subfaces = np.concatenate([table.regular_subfaces, table.irregular_subfaces]).astype(np.int64)
    domains = np.concatenate([table.regular_domains, table.irregular_domains]) if len(table.irregular_faces) \
        else table.regular_domains
    corners = _face_params(domains)  # (P, 4, 2)
    f, sub = np.repeat(faces, 4), np.repeat(subfaces, 4)
    s0, t0 = corners[:, :, 0].reshape(-1), corners[:, :, 1].reshape(-1)
    s1, t1 = np.roll(corners, -1, axis=1)[:, :, 0].reshape(-1), np.roll(corners, -1, axis=1)[:, :, 1].reshape(-1)
    n = level.face_counts[f].astype(np.int64)
    first = level.face_offsets[f].astype(np.int64)
    full, quad = RESOLUTION, sub < 0
    bottom, right, top, left = (t0 == 0) & (t1 == 0), (s0 == full) & (s1 == full), (t0 == full) & (t1 == full), \
        (s0 == 0) & (s1 == 0)
    # Which kind of line each side lies on: an edge of its face (which corner it runs from), a spoke of a
    # polygon's sub-face, or a line inside the face; the first that holds, in _side's order.
    on_edge = [quad & bottom, quad & right, quad & top, quad & left, ~quad & bottom, ~quad & left]
    edge_corner = np.select(on_edge, [0, 1, 2, 3, sub, (sub - 1) % n], -1)
    edge_a = np.select(on_edge, [s0, t0, full - s0, full - t0, s0 // 2, full - t0 // 2], 0)
    edge_b = np.select(on_edge, [s1, t1, full - s1, full - t1, s1 // 2, full - t1 // 2], 0)
    spoke = ~np.any(on_edge, axis=0) & ~quad & (right | top)
    spoke_of = np.where(right, sub, (sub - 1) % n)
    edge = edge_corner >= 0
    corner_row = first + np.maximum(edge_corner, 0)
    next_row = first + (np.maximum(edge_corner, 0) + 1) % n
    flip = edge & (level.corner_vertex[corner_row] > level.corner_vertex[next_row])
    edge_a, edge_b = np.where(flip, full - edge_a, edge_a), np.where(flip, full - edge_b, edge_b)
    inner = ~edge & ~spoke
    along_t = s0 == s1  # an inner line of constant s runs along t
    kind = np.select([edge, spoke], [0, 1], 2)
    keys = np.stack([kind, np.where(edge, level.corner_edge[corner_row], f),
                     np.select([spoke, inner], [spoke_of, sub], -1),
                     np.where(inner, np.where(along_t, 0, 1), -1), np.where(inner, np.where(along_t, s0, t0), -1)],
                    axis=1)
    a = np.select([edge, spoke & right, spoke], [edge_a, t0, s0], np.where(along_t, t0, s0))
    b = np.select([edge, spoke & right, spoke], [edge_b, t1, s1], np.where(along_t, t1, s1))
    unique, first_seen, index = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first_seen, kind="stable")  # lines numbered in the order they first come
    number = np.empty(len(order), dtype=np.int64)
    number[order] = np.arange(len(order))
    names = ("edge", "spoke", "inner")
    lines = [(names[k], e) if k == 0 else (names[k], e, x) if k == 1 else (names[k], e, x, y, z)
             for k, e, x, y, z in unique[order].tolist()]
    ends = np.stack([a, b], axis=1).astype(np.int64)
    return PatchSides(number[index.reshape(-1)], np.sort(ends, axis=1), ends[:, 0] > ends[:, 1], lines)
