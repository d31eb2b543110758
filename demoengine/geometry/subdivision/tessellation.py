"""Screen-space adaptive tessellation of a patch table, crack-free by
construction (the CPU side; ``render/tessellation.py`` and
``shaders/subdivision/tessellated.glsl`` are the GPU's, reading the same
tables).

The sides of the patches (``sides.patch_sides``) cut each line of the
control mesh into *pieces*: the finest stretches any side ends at. A side
covers one piece, or two where it meets a patch one level finer (a
transition). Every frame each piece gets one tessellation factor from its
length on screen, and the two pieces under a transition side share the
larger of theirs, so that the coarse side, cut into twice that many
segments, puts its vertices where the fine sides put theirs.

Where those vertices land is decided once per piece, not per patch: each
piece has an *owner* (one patch side that runs exactly along it), and every
patch that puts a vertex on the piece evaluates the owner patch at the
owner's parameter, computed from integers; every patch corner is evaluated
by its point's owner (one patch corner). So the vertices along a shared
side are the same arithmetic on the same numbers, bit for bit, whichever
patch asks, and no crack can open: not between patches of one level, not
at transitions, not after displacement along the normal (which the owner
computes too).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import sparse

from ...errors import ConfigError
from .gregory import evaluate_gregory, evaluate_gregory_net
from .patches import END_CAP_POINTS, PatchTable, evaluate_bilinear, evaluate_bspline
from .sides import RESOLUTION, patch_sides

#: The most segments a side may be cut into (GL_MAX_TESS_GEN_LEVEL is at least 64).
MAX_LEVEL = 64
_CORNER_UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])


@dataclass(frozen=True)
class Levels:
    """One frame's tessellation: segments of every piece (Q,), and the fewest
    segments across each patch's inside (P,)."""

    pieces: np.ndarray
    interior: np.ndarray


@dataclass(frozen=True)
class TessellationTable:
    """The crack-free tessellation's tables over a patch table's patches
    (regular ones first, then end caps; side k of patch g is row 4 g + k).

    ``side_pieces`` (S, 2): the pieces a side covers in its own direction
    (the second -1 for a side of one piece); ``side_reversed`` (S,): the side
    runs against the pieces' direction (increasing along their line).
    ``piece_owner`` (Q,): the side that evaluates the piece;
    ``piece_points`` (Q, 2): the owners (4 g + corner) of its start and end
    points; ``piece_group`` (Q,): pieces that share a factor (those under
    one transition side) have one group. ``point_owner`` (4 P,): each patch
    corner's point owner."""

    table: PatchTable
    side_pieces: np.ndarray
    side_reversed: np.ndarray
    piece_owner: np.ndarray
    piece_points: np.ndarray
    piece_group: np.ndarray
    point_owner: np.ndarray
    piece_length: np.ndarray  # (Q,) each piece's share of its line (a control edge, spoke or face's inner line)
    samples: sparse.csr_matrix  # control values -> every piece at thirds of its owner's side (4 Q, V)


    @property
    def patch_count(self) -> int:
        """Patches in the table, both kinds."""
        return len(self.point_owner) // 4

    @property
    def piece_count(self) -> int:
        """Pieces the patch sides cut the control mesh's lines into."""
        return len(self.piece_owner)

    def levels(self, values: np.ndarray, model: np.ndarray, view_projection: np.ndarray, viewport_height: float,
               pixels_per_segment: float, max_error: float | None = None, points=None) -> "Levels":
        """This frame's levels for control positions ``values`` (V, 3+) drawn
        with ``model`` into ``view_projection`` at ``viewport_height`` pixels
        (``points``: the patch points of ``values``, when already made).

        A piece gets its length on screen (the sum of its thirds' chords,
        each measured at its own distance, so pieces behind the eye count as
        very long) over ``pixels_per_segment``. With ``max_error`` (pixels)
        it gets at least the segments that keep each chord within that of
        the curve: a patch side is a cubic, and n chords of a cubic stray at
        most 3/4 of its Bezier points' largest second difference over n^2.
        A patch's inside gets the grid whose triangles stay within it: linear
        interpolation over a triangle of sides h_u, h_v strays at most
        (h_u^2 |P_uu| + 2 h_u h_v |P_uv| + h_v^2 |P_vv|) / 8, the second
        derivatives bounded by the control net's differences; its sides get
        at least the inside's. 1 to 64 (32 for pieces under a transition
        side, which is cut into twice theirs). Distances turn into pixels at
        the nearest point of a piece or patch hull."""
        if not pixels_per_segment > 0 or (max_error is not None and not max_error > 0):
            raise ConfigError(f"pixels_per_segment {pixels_per_segment} and max_error {max_error} must be positive")
        values = np.asarray(values, dtype=np.float64)[:, :3]
        model = np.asarray(model, dtype=np.float64)
        pieces = (self.samples @ values @ model[:3, :3].T + model[:3, 3]).reshape(4, -1, 3)
        rows = np.asarray(view_projection, dtype=np.float64)
        pixels_per_unit = 0.5 * float(viewport_height) * np.linalg.norm(rows[1, :3])

        def pixel_scale(points):  # pixels a unit at the nearest of points (n, N, 3)
            w = np.min(points @ rows[3, :3] + rows[3, 3], axis=0)
            return pixels_per_unit / np.maximum(w, 1e-6)
        scale = pixel_scale(pieces)
        length = sum(np.linalg.norm(pieces[k + 1] - pieces[k], axis=1) for k in range(3)) * scale
        wanted = np.ceil(length / pixels_per_segment)
        interior = np.ones(self.patch_count, dtype=np.int64)
        if max_error is not None:
            wanted = np.maximum(wanted, _chord_segments(pieces, scale, max_error))
            points = self.table.control_points(values) if points is None else points
            nets, bound = _curvature_bounds(self.table.end_caps, [p[..., :3] for p in points])
            # In the control values' space: depth through the model, lengths grown by its largest stretch.
            to_depth = rows[3] @ model
            nearest = np.concatenate([np.min(net @ to_depth[:3] + to_depth[3], axis=1) for net in nets])
            stretch = np.linalg.norm(model[:3, :3], 2)
            across = np.ceil(np.sqrt(bound * stretch * pixels_per_unit / np.maximum(nearest, 1e-6) / (8 * max_error)))
            interior = np.clip(across, 1, MAX_LEVEL).astype(np.int64)
            # A patch's sides take its inside's level too (a transition side's pieces half each), so no
            # long border triangle bridges a fine inside and a coarse side.
            need = -(-np.repeat(interior, 4) // self.side_counts)
            for slot in (0, 1):
                covered = self.side_pieces[:, slot] >= 0
                np.maximum.at(wanted, self.side_pieces[covered, slot], need[covered])
        wanted = np.clip(wanted, 1, self.most_segments).astype(np.int64)
        shared = np.zeros(self.piece_count, dtype=np.int64)
        np.maximum.at(shared, self.piece_group, wanted)
        return Levels(shared[self.piece_group], interior)

    @cached_property
    def side_counts(self) -> np.ndarray:
        """How many pieces each side covers (S,): 1, or 2 at a transition."""
        return 1 + (self.side_pieces[:, 1] >= 0)

    @cached_property
    def most_segments(self) -> np.ndarray:
        """The most segments each piece may have (Q,): 64, or 32 under a transition side."""
        tied = np.bincount(self.piece_group, minlength=self.piece_count)[self.piece_group] > 1
        return np.where(tied, MAX_LEVEL // 2, MAX_LEVEL)

    def uniform_levels(self, segments: int) -> "Levels":
        """Every piece cut into ``segments`` (transition sides into twice that), insides as their sides."""
        if not 1 <= segments <= MAX_LEVEL // 2:
            raise ConfigError(f"{segments} segments a piece is outside 1..{MAX_LEVEL // 2}")
        return Levels(np.full(self.piece_count, segments, dtype=np.int64), np.ones(self.patch_count, np.int64))

    def fixed_levels(self, level: int) -> "Levels":
        """Every control edge cut into 2^level segments (each piece its share,
        at least one), as uniform refinement to ``level`` would cut it."""
        if not 0 <= level <= 5:
            raise ConfigError(f"fixed tessellation level {level} is outside 0..5")
        pieces = np.clip(np.rint(2.0 ** level * self.piece_length), 1, self.most_segments)
        return Levels(pieces.astype(np.int64), np.ones(self.patch_count, np.int64))

    def side_levels(self, levels: "Levels") -> np.ndarray:
        """Each side's segment count (S,): its pieces' factor times how many it covers."""
        return levels.pieces[self.side_pieces[:, 0]] * self.side_counts

    def grid_levels(self, levels: "Levels") -> np.ndarray:
        """Each patch's (side 0, 1, 2, 3, inside along u, inside along v) segments (P, 6): the
        insides are the larger of the opposite sides' and the patch's own."""
        sides = self.side_levels(levels).reshape(-1, 4)
        along_u = np.maximum(np.maximum(sides[:, 0], sides[:, 2]), levels.interior)
        along_v = np.maximum(np.maximum(sides[:, 1], sides[:, 3]), levels.interior)
        return np.concatenate([sides, along_u[:, None], along_v[:, None]], axis=1)

    def gpu_triangles(self, levels: "Levels") -> np.ndarray:
        """The triangles GL's tessellator makes of each patch (P,) at ``levels``
        (quads, equal spacing, as ``grid_levels`` gives them): an inside of
        (u - 2) x (v - 2) quads and a strip between each side's segments and the
        inside's (o + i - 2 triangles), an inside level of 1 taken as 2, and one
        quad where every level is 1 (OpenGL 4.5, section 11.2.2.1)."""
        grid = self.grid_levels(levels).astype(np.int64)
        outer = grid[:, :4]
        single = (grid == 1).all(axis=1)
        u, v = np.maximum(grid[:, 4], 2), np.maximum(grid[:, 5], 2)
        along = np.stack([u, v, u, v], axis=1)  # sides 0 and 2 run along u, 1 and 3 along v
        strips = (outer + along - 2).sum(axis=1)
        return np.where(single, 2, 2 * (u - 2) * (v - 2) + strips)

    def gpu_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """The tables the tessellation stages read, as int32 rows of four:
        per side (first piece, second piece or -1, reversed, 0); per piece
        (owner side, owner reversed, start point owner, end point owner)."""
        sides = np.zeros((len(self.side_pieces), 4), dtype=np.int32)
        sides[:, :2] = self.side_pieces
        sides[:, 2] = self.side_reversed
        pieces = np.stack([self.piece_owner, self.side_reversed[self.piece_owner],
                           self.piece_points[:, 0], self.piece_points[:, 1]], axis=1).astype(np.int32)
        return sides, pieces


def build_tessellation(table: PatchTable, level) -> TessellationTable:
    """The tables of ``table`` over its control mesh's base level ``level``."""
    sides = patch_sides(table, level)
    count = len(sides.line)
    pieces, side_pieces = _pieces(sides)
    # The owner of a piece: the first side lying exactly along it.
    owner = np.full(len(pieces), -1, dtype=np.int64)
    single = side_pieces[:, 1] < 0
    for s in np.flatnonzero(single)[::-1]:
        owner[side_pieces[s, 0]] = s
    if np.any(owner < 0):
        raise ConfigError("a piece of a patch side is covered only by transition sides",
                          where="the patch table's sides", hint="patches should differ by at most one level")
    point_owner = _point_owners(sides, count)
    # A piece's end points, from its owner side's corners (the side runs corner k to k + 1).
    side_start = np.arange(count)
    side_end = (side_start // 4) * 4 + (side_start % 4 + 1) % 4
    reversed_owner = sides.reversed[owner]
    first = np.where(reversed_owner, side_end[owner], side_start[owner])
    last = np.where(reversed_owner, side_start[owner], side_end[owner])
    piece_points = np.stack([point_owner[first], point_owner[last]], axis=1)
    group = np.arange(len(pieces))
    two = np.flatnonzero(~single)
    group[side_pieces[two, 0]] = group[side_pieces[two, 1]] = np.minimum(side_pieces[two, 0], side_pieces[two, 1])
    length = np.array([(b - a) / RESOLUTION for _, a, b in pieces])
    return TessellationTable(table, side_pieces, sides.reversed.astype(bool), owner, piece_points, group,
                             point_owner, length, _sample_stencils(table, owner))


def _pieces(sides) -> tuple[list, np.ndarray]:
    """The pieces (line, start, end) of every line that sides cover, and each side's pieces in its own
    direction."""
    pieces: list = []
    index: dict = {}
    for line, stretches in sides.coverage().items():
        for a, b, covered_by in stretches:
            if not covered_by:  # a gap between two stretches of a line inside a face: no side lies there
                continue
            index[line, a] = len(pieces)
            pieces.append((line, a, b))
    side_pieces = np.full((len(sides.line), 2), -1, dtype=np.int64)
    for s, (line, (a, b)) in enumerate(zip(sides.line.tolist(), sides.interval.tolist())):
        covered = []
        at = a
        while at < b:
            piece = index[line, at]
            covered.append(piece)
            at = pieces[piece][2]
        if len(covered) > 2:
            raise ConfigError(f"patch side {s} covers {len(covered)} pieces of its neighbours' sides",
                              where="the patch table's sides", hint="patches should differ by at most one level")
        if sides.reversed[s]:
            covered.reverse()
        side_pieces[s, :len(covered)] = covered
    return pieces, side_pieces


def _point_owners(sides, count: int) -> np.ndarray:
    """Each patch corner's point owner: corners are one point when they end sides at one place of one line
    (joined through the places they end sides at: each set of corners so joined owned by its first)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    rows = np.arange(count)
    low, high = sides.interval[:, 0], sides.interval[:, 1]
    start, end = np.where(sides.reversed, high, low), np.where(sides.reversed, low, high)
    corner_end = (rows // 4) * 4 + (rows % 4 + 1) % 4  # corner k of patch g (row 4 g + k) starts side k
    corners = np.r_[rows, corner_end]
    _, place = np.unique(np.stack([np.r_[sides.line, sides.line], np.r_[start, end]], axis=1), axis=0,
                         return_inverse=True)
    nodes = count + int(place.max()) + 1 if count else 0
    links = coo_matrix((np.ones(len(corners)), (corners, count + place.reshape(-1))), shape=(nodes, nodes))
    _, label = connected_components(links, directed=False)
    first = np.full(label.max() + 1 if count else 0, count, dtype=np.int64)
    np.minimum.at(first, label[:count], rows)
    return first[label[:count]]


def owner_parameters(sides: np.ndarray, steps: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """(u, v) (N, 2) of the points ``steps`` of ``levels`` along patch sides ``sides`` (4 g + k), each side
    run from its corner k: what the GPU computes from the same integers."""
    k = sides % 4
    t = steps / levels
    back = (levels - steps) / levels
    u = np.select([k == 0, k == 1, k == 2], [t, np.ones_like(t), back], np.zeros_like(t))
    v = np.select([k == 0, k == 1, k == 2], [np.zeros_like(t), t, np.ones_like(t)], back)
    return np.stack([u, v], axis=1)


def patch_weights(table: PatchTable, patches: np.ndarray, uv: np.ndarray) -> sparse.csr_matrix:
    """The limit surface's position at (u, v) of patches ``patches`` (global
    indices) as stencils over the control vertices, (N, V)."""
    regular = len(table.regular_faces)
    rows, blocks = [], []
    for is_regular in (True, False):
        pick = np.flatnonzero((patches < regular) == is_regular)
        if not len(pick):
            continue
        local = patches[pick] - (0 if is_regular else regular)
        width = 16 if is_regular else END_CAP_POINTS[table.end_caps]
        kind = "bspline" if is_regular else table.end_caps
        weights = evaluate_points(kind, np.broadcast_to(np.eye(width), (len(pick), width, width)),
                                  uv[pick, 0], uv[pick, 1])[0]
        columns = local[:, None] * width + np.arange(width)
        spread = sparse.csr_matrix((weights.ravel(), columns.ravel(), np.arange(0, len(pick) * width + 1, width)),
                                   shape=(len(pick), (table.regular if is_regular else table.irregular).shape[0]))
        rows.append(pick)
        blocks.append(spread @ (table.regular if is_regular else table.irregular))
    order = np.argsort(np.concatenate(rows))
    return sparse.vstack(blocks).tocsr()[order]


def evaluate_points(kind: str, points: np.ndarray, u: np.ndarray, v: np.ndarray):
    """Patches of one ``kind`` ("bspline", "gregory", "bilinear") with their points (N, n, C) at (u, v):
    position, d/du, d/dv."""
    evaluate = {"bspline": evaluate_bspline, "gregory": evaluate_gregory, "bilinear": evaluate_bilinear}[kind]
    return evaluate(points, np.asarray(u, np.float64), np.asarray(v, np.float64))


def _chord_segments(curve: np.ndarray, scale: np.ndarray, max_error: float) -> np.ndarray:
    """Chords a cubic needs to stay within ``max_error`` pixels of it, from its
    points at t = 0, 1/3, 2/3, 1 (4, N, 3) and pixels a unit (N,)."""
    s0, s1, s2, s3 = curve
    p1 = (-5 * s0 + 18 * s1 - 9 * s2 + 2 * s3) / 6  # the Bezier points through the four samples
    p2 = (2 * s0 - 9 * s1 + 18 * s2 - 5 * s3) / 6
    second = np.maximum(np.linalg.norm(s0 - 2 * p1 + p2, axis=1), np.linalg.norm(p1 - 2 * p2 + s3, axis=1))
    return np.ceil(np.sqrt(0.75 * second * scale / max_error))


def _curvature_bounds(end_caps: str, points) -> tuple[list[np.ndarray], np.ndarray]:
    """The nets of every patch (regular ones, then end caps; each kind (P_k, n, 3)) and
    |P_uu| + 2 |P_uv| + |P_vv| bounded from them (P,), for patch points (regular, end caps): a uniform
    B-spline's second derivatives are B-splines over the net's second differences, a cubic Bezier's
    over 6 (9 mixed) times them; Gregory patches are taken at their centre's net, bilinear ones have
    only the twist."""
    regular, irregular = points
    net = evaluate_gregory_net(irregular) if end_caps == "gregory" and len(irregular) else irregular
    bezier = (6.0, 9.0) if end_caps == "gregory" else (1.0, 1.0)

    def largest(differences):  # the largest length among each patch's difference vectors
        return np.sqrt(np.einsum("p...c,p...c->p...", differences, differences).reshape(len(differences), -1)
                       .max(axis=1))
    nets, bounds = [], []
    for points_of_kind, (straight, mixed) in ((regular, (1.0, 1.0)), (net, bezier)):
        if not len(points_of_kind):
            continue
        nets.append(points_of_kind)
        if points_of_kind.shape[1] == 4:  # bilinear: only the twist
            c = points_of_kind
            bounds.append(2 * largest((c[:, 0] - c[:, 1] + c[:, 2] - c[:, 3])[:, None]))
            continue
        grid = points_of_kind.reshape(-1, 4, 4, 3)  # [patch, row (v), column (u)]
        uu = largest(grid[:, :, 2:] - 2 * grid[:, :, 1:-1] + grid[:, :, :-2])
        vv = largest(grid[:, 2:] - 2 * grid[:, 1:-1] + grid[:, :-2])
        uv = largest(grid[:, 1:, 1:] - grid[:, 1:, :-1] - grid[:, :-1, 1:] + grid[:, :-1, :-1])
        bounds.append(straight * (uu + vv) + 2 * mixed * uv)
    return nets, np.concatenate(bounds)


def _sample_stencils(table: PatchTable, owner: np.ndarray) -> sparse.csr_matrix:
    """Stencils (4 Q, V) of every piece at thirds of its owner's side."""
    on_pieces = [owner_parameters(owner, np.full(len(owner), k), np.full(len(owner), 3)) for k in range(4)]
    return patch_weights(table, np.tile(owner // 4, 4), np.concatenate(on_pieces).astype(np.float64))


@dataclass(frozen=True)
class Tessellated:
    """A tessellated surface: per vertex the patch (global index) and (u, v)
    it was evaluated at, its values (position first, then whatever the
    control values carry), unit normal and the position's derivatives along
    u and v there (N, 3 each); triangles (T, 3), counter-clockwise seen from
    the side the normals point to, with the patch each was cut from and its
    corners' (u, v) in that patch (T, 3, 2)."""

    patches: np.ndarray
    uv: np.ndarray
    values: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    triangle_patches: np.ndarray
    triangle_uv: np.ndarray
    d_u: np.ndarray
    d_v: np.ndarray


def edge_vertices(tessellation: TessellationTable, sides: np.ndarray, steps: np.ndarray,
                  levels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where vertex ``steps`` of ``levels`` along patch sides ``sides`` is
    evaluated: (key, patch, (u, v)). Keys name the vertex alike from every
    side it lies on (a point: its owner; inside a piece: the piece and its
    step in the piece's direction, offset past the points)."""
    count = tessellation.side_counts[sides]
    factor = levels // count
    slot = np.minimum(steps // factor, count - 1)
    step = steps - slot * factor
    piece = tessellation.side_pieces[sides, slot]
    reversed_side = tessellation.side_reversed[sides]
    start = np.where(reversed_side, tessellation.piece_points[piece, 1], tessellation.piece_points[piece, 0])
    end = np.where(reversed_side, tessellation.piece_points[piece, 0], tessellation.piece_points[piece, 1])
    along = np.where(reversed_side, factor - step, step)  # in the piece's direction
    owner = tessellation.piece_owner[piece]
    owner_step = np.where(tessellation.side_reversed[owner], factor - along, along)
    uv = owner_parameters(owner, owner_step, factor)
    patch = owner // 4
    key = len(tessellation.point_owner) + piece * (MAX_LEVEL + 1) + along
    for at_point, point in ((step == 0, start), (step == factor, end)):
        key = np.where(at_point, point, key)
        patch = np.where(at_point, point // 4, patch)
        uv = np.where(at_point[:, None], _CORNER_UV[point % 4], uv)
    return key, patch, uv


def tessellate(tessellation: TessellationTable, values: np.ndarray, levels: Levels, points=None) -> Tessellated:
    """The CPU tessellator: every patch cut as ``levels`` say
    (``TessellationTable.grid_levels``), as a triangle mesh over control
    values ``values`` (V, C; position first; ``points``: their patch points,
    when already made). Inside, a patch is a grid of
    its inside levels;
    the grid's border vertices are moved onto their side's own vertices
    (the nearest of its cuts) and the triangles that collapse are dropped,
    so the mesh is closed wherever the control mesh is."""
    grid = tessellation.grid_levels(levels)
    levels, columns, rows = grid[:, :4], grid[:, 4], grid[:, 5]
    counts = (columns + 1) * (rows + 1)
    patch = np.repeat(np.arange(len(levels)), counts)
    first = np.cumsum(counts) - counts
    local = np.arange(counts.sum()) - first[patch]
    width, height = columns[patch], rows[patch]
    i, j = local % (width + 1), local // (width + 1)
    key = tessellation.point_owner.size + tessellation.piece_count * (MAX_LEVEL + 1) + np.arange(len(patch))
    uv = np.stack([i / width, j / height], axis=1)
    drawn = uv.copy()  # where each grid vertex lies in its own patch, border ones at their side's cuts
    owner = patch.copy()
    # Border vertices (corners fall on the side that reaches them first), snapped onto their side's cuts.
    for k, on_side, position, span in ((0, j == 0, i, width), (1, i == width, j, height),
                                       (2, j == height, width - i, width), (3, i == 0, height - j, height)):
        take = np.flatnonzero(on_side & (key >= tessellation.point_owner.size
                                         + tessellation.piece_count * (MAX_LEVEL + 1)))
        n = levels[patch[take], k]
        steps = (2 * position[take] * n + span[take]) // (2 * span[take])
        drawn[take] = owner_parameters(4 * patch[take] + k, steps, n)
        key[take], owner[take], uv[take] = edge_vertices(tessellation, 4 * patch[take] + k, steps, n)
    unique, first_of, inverse = np.unique(key, return_index=True, return_inverse=True)
    cells = columns * rows
    cell_patch = np.repeat(np.arange(len(levels)), cells)
    cell = np.arange(cells.sum()) - (np.cumsum(cells) - cells)[cell_patch]
    ci, cj = cell % columns[cell_patch], cell // columns[cell_patch]
    corner = first[cell_patch] + cj * (columns[cell_patch] + 1) + ci
    v00, v10 = corner, corner + 1
    v01, v11 = corner + columns[cell_patch] + 1, corner + columns[cell_patch] + 2
    corners = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    triangles = inverse[corners]
    keep = (triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2]) & \
        (triangles[:, 0] != triangles[:, 2])
    patches, at = owner[first_of], uv[first_of]
    evaluated, d_u, d_v = evaluate_derivatives(tessellation.table, values, patches, at, points)
    return Tessellated(patches, at, evaluated, unit_normals(d_u, d_v), triangles[keep].astype(np.uint32),
                       np.concatenate([cell_patch, cell_patch])[keep], drawn[corners[keep]], d_u, d_v)


def evaluate_surface(table: PatchTable, values: np.ndarray, patches: np.ndarray, uv: np.ndarray, points=None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The limit surface of control values ``values`` (V, C; position first) at (u, v) of patches
    ``patches`` (global indices): values (N, C) and unit normals (N, 3) (``points``: the patch points
    of ``values``, when already made)."""
    out, d_u, d_v = evaluate_derivatives(table, values, patches, uv, points)
    return out, unit_normals(d_u, d_v)


def evaluate_derivatives(table: PatchTable, values: np.ndarray, patches: np.ndarray, uv: np.ndarray, points=None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``evaluate_surface``'s values (N, C), with the position's derivatives along u and v instead of
    the normal (N, 3 each)."""
    values = np.asarray(values, dtype=np.float64)
    regular = len(table.regular_faces)
    points = table.control_points(values) if points is None else points
    out = np.zeros((len(patches), values.shape[1]))
    d_u, d_v = np.zeros((len(patches), 3)), np.zeros((len(patches), 3))
    for is_regular, kind in ((True, "bspline"), (False, table.end_caps)):
        pick = np.flatnonzero((patches < regular) == is_regular)
        if not len(pick):
            continue
        local = patches[pick] - (0 if is_regular else regular)
        p, along_u, along_v = evaluate_points(kind, points[0 if is_regular else 1][local], uv[pick, 0], uv[pick, 1])
        out[pick], d_u[pick], d_v[pick] = p, along_u[:, :3], along_v[:, :3]
    return out, d_u, d_v


def unit_normals(d_u: np.ndarray, d_v: np.ndarray) -> np.ndarray:
    """The unit normals (N, 3) of a surface with derivatives ``d_u``, ``d_v`` (N, 3): their cross product."""
    n = np.cross(d_u, d_v)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


#: Where a tessellation's distance from the limit surface is measured in each triangle
#: (barycentric weights): its centre and the middles of its edges.
ERROR_SAMPLES = np.array([[1 / 3, 1 / 3, 1 / 3], [0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]])


def screen_error(tessellation: TessellationTable, tessellated: Tessellated, values: np.ndarray, model: np.ndarray,
                 view_projection: np.ndarray, viewport_height: float) -> np.ndarray:
    """Each triangle's largest distance in pixels from the limit surface at
    the same parameters of the patch it was cut from, at its centre and the
    middles of its edges, (T,): how far the flat triangles stray from the
    surface they stand for, as the frame sees it."""
    corners = tessellated.values[tessellated.indices.astype(np.int64), :3]  # (T, 3, 3)
    model = np.asarray(model, dtype=np.float64)
    rows = np.asarray(view_projection, dtype=np.float64)
    pixels_per_unit = 0.5 * float(viewport_height) * np.linalg.norm(rows[1, :3])
    worst = np.zeros(len(corners))
    for weights in ERROR_SAMPLES:
        flat = np.einsum("k,tkc->tc", weights, corners)
        uv = np.einsum("k,tkc->tc", weights, tessellated.triangle_uv)
        limit = evaluate_surface(tessellation.table, values, tessellated.triangle_patches, uv)[0][:, :3]
        world = flat @ model[:3, :3].T + model[:3, 3]
        w = world @ rows[3, :3] + rows[3, 3]
        distance = np.linalg.norm((flat - limit) @ model[:3, :3].T, axis=1) * pixels_per_unit / np.maximum(w, 1e-6)
        worst = np.maximum(worst, distance)
    return worst
