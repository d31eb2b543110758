"""Procedural meshes: boxes, spheres, planes, as NumPy arrays.

Texture coordinates follow glTF: (0, 0) is the image's top-left, v grows
downwards. Triangles wind counter-clockwise seen from outside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class MeshData:
    """An indexed triangle mesh: float32 positions, normals (N, 3) and
    texcoords (N, 2); uint32 triangle indices (M, 3)."""

    positions: np.ndarray
    normals: np.ndarray
    texcoords: np.ndarray
    indices: np.ndarray

    @property
    def vertex_count(self) -> int:
        """Vertices in the mesh."""
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        """Triangles in the mesh."""
        return len(self.indices)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) corners of the axis-aligned bounding box."""
        return self.positions.min(axis=0), self.positions.max(axis=0)

    def texcoords_in_metres(self, matrix: np.ndarray | None = None) -> np.ndarray:
        """Its texture coordinates (N, 2) scaled to run in metres along its surface, placed by
        ``matrix``: each connected piece (a loft is one, a box six faces) by its own lengths of one
        unit of u and of v, the medians over its triangles of |dP/du| and |dP/dv| (each triangle's
        positions against its texture coordinates; those whose coordinates span no area left out), so
        that a map tiled over them is one size on every piece."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        positions = self.positions.astype(np.float64)
        if matrix is not None:
            positions = positions @ np.asarray(matrix, np.float64)[:3, :3].T
        tris = self.indices.astype(np.int64)
        links = coo_matrix((np.ones(2 * len(tris)), (np.r_[tris[:, 0], tris[:, 0]], np.r_[tris[:, 1], tris[:, 2]])),
                           shape=(len(positions),) * 2)
        _, piece_of = connected_components(links, directed=False)
        edges = np.stack([positions[tris[:, 1]] - positions[tris[:, 0]], positions[tris[:, 2]] - positions[tris[:, 0]]],
                         -1)  # (M, 3, 2)
        uv = self.texcoords.astype(np.float64)
        spans = np.stack([uv[tris[:, 1]] - uv[tris[:, 0]], uv[tris[:, 2]] - uv[tris[:, 0]]], -1)  # (M, 2, 2)
        usable = np.abs(np.linalg.det(spans)) > 1e-12
        if not usable.any():
            raise ConfigError("the mesh's texture coordinates span no area on any triangle",
                              hint="give it texture coordinates that unfold its surface")
        lengths = np.zeros((len(tris), 2))
        lengths[usable] = np.linalg.norm(edges[usable] @ np.linalg.inv(spans[usable]), axis=1)  # |dP/du|, |dP/dv|
        scaled = uv.copy()
        pieces = piece_of[tris[:, 0]]
        for piece in np.unique(pieces[usable]).tolist():
            chosen = usable & (pieces == piece)
            vertices = piece_of == piece
            scaled[vertices] = uv[vertices] * np.median(lengths[chosen], axis=0)
        return scaled.astype(np.float32)


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Unit normals per vertex: the sum of its triangles' normals weighted by
    their areas (the cross product's length), so a sculpted mesh's normals
    follow its new shape; vertices on no triangle get +Y."""
    positions = np.asarray(positions, dtype=np.float64)
    triangles = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    corners = positions[triangles]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros_like(positions)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0, normals / np.maximum(length, 1e-300), [0.0, 1.0, 0.0]).astype(np.float32)


def _mesh(positions, normals, texcoords, indices) -> MeshData:
    return MeshData(np.ascontiguousarray(positions, dtype=np.float32),
                    np.ascontiguousarray(normals, dtype=np.float32),
                    np.ascontiguousarray(texcoords, dtype=np.float32),
                    np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3))


def join(meshes) -> MeshData:
    """One mesh of several (a branch's tubes, a tree's leaves): their vertices one after another, each
    one's triangles moved past the vertices before it."""
    meshes = list(meshes)
    if not meshes:
        raise ConfigError("join needs one mesh or more")
    starts = np.cumsum([0] + [m.vertex_count for m in meshes[:-1]])
    return _mesh(np.concatenate([m.positions for m in meshes]), np.concatenate([m.normals for m in meshes]),
                 np.concatenate([m.texcoords for m in meshes]),
                 np.concatenate([m.indices.astype(np.int64) + start for m, start in zip(meshes, starts)]))


def grid(u_segments: int, v_segments: int) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) in [0, 1] of a (v_segments+1) x (u_segments+1) vertex grid, and its
    triangles wound counter-clockwise when u runs right and v runs down."""
    u, v = np.meshgrid(np.linspace(0, 1, u_segments + 1), np.linspace(0, 1, v_segments + 1))
    row = u_segments + 1
    i, j = np.meshgrid(np.arange(v_segments), np.arange(u_segments), indexing="ij")
    a = (i * row + j).ravel()
    b, c, d = a + 1, a + row, a + row + 1
    tris = np.stack([np.stack([a, c, b], -1), np.stack([b, c, d], -1)], 1).reshape(-1, 3)
    return np.stack([u.ravel(), v.ravel()], -1), tris


def plane(size=(1.0, 1.0), segments: int = 1) -> MeshData:
    """A plane in XZ at y = 0 facing +Y, centred on the origin; ``size`` is
    (x extent, z extent). The texture's top edge lies at -Z."""
    if segments < 1:
        raise ConfigError(f"plane segments {segments} must be at least 1")
    uv, tris = grid(segments, segments)
    positions = np.stack([(uv[:, 0] - 0.5) * size[0], np.zeros(len(uv)), (uv[:, 1] - 0.5) * size[1]], -1)
    normals = np.tile([0.0, 1.0, 0.0], (len(uv), 1))
    return _mesh(positions, normals, uv, tris)


def box(size=(1.0, 1.0, 1.0)) -> MeshData:
    """An axis-aligned box centred on the origin, 24 vertices so that each
    face has its own normal and a full [0, 1] texture square."""
    half = np.asarray(size, dtype=np.float64) / 2
    # Each face: outward normal, the face's "right" and "down" directions seen from outside.
    faces = [((1, 0, 0), (0, 0, -1), (0, -1, 0)), ((-1, 0, 0), (0, 0, 1), (0, -1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, 1)), ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
             ((0, 0, 1), (1, 0, 0), (0, -1, 0)), ((0, 0, -1), (-1, 0, 0), (0, -1, 0))]
    uv, tris = grid(1, 1)
    positions, normals, texcoords, indices = [], [], [], []
    for k, (n, right, down) in enumerate(faces):
        n, right, down = (np.asarray(x, dtype=np.float64) for x in (n, right, down))
        corners = n + np.outer(uv[:, 0] * 2 - 1, right) + np.outer(uv[:, 1] * 2 - 1, down)
        positions.append(corners * half)
        normals.append(np.tile(n, (4, 1)))
        texcoords.append(uv)
        indices.append(tris + 4 * k)
    return _mesh(np.concatenate(positions), np.concatenate(normals), np.concatenate(texcoords),
                 np.concatenate(indices))


def rounded_box(size=(1.0, 1.0, 1.0), radius: float = 0.1, segments: int = 4) -> MeshData:
    """A box centred on the origin whose edges and corners are rounded to
    ``radius`` (a body panel, a bumper): each face a grid whose outer bands
    bend over the rounding in ``segments`` steps (the inner box's face
    pushed out by the radius along the direction to its nearest point), its
    own [0, 1] texture square spanning it to halfway round each edge, laid
    out as ``box``'s faces are."""
    half = np.asarray(size, dtype=np.float64) / 2
    if half.shape != (3,) or not (half > 0).all() or not 0 < radius <= half.min() or segments < 1:
        raise ConfigError(f"rounded_box of size {tuple(2 * half)}, radius {radius}, {segments} segments: the "
                          "radius must be positive and at most half the smallest side, segments at least 1")
    inner = half - radius
    # Grid coordinates across a face, in units of the rounding: tan of the angles round the edge, so a
    # band's steps are equal angles (each face bends halfway, 45 degrees, round each edge).
    bend = np.tan(np.linspace(0.0, np.pi / 4, segments + 1))
    faces = [((1, 0, 0), (0, 0, -1), (0, -1, 0)), ((-1, 0, 0), (0, 0, 1), (0, -1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, 1)), ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
             ((0, 0, 1), (1, 0, 0), (0, -1, 0)), ((0, 0, -1), (-1, 0, 0), (0, -1, 0))]
    positions, normals, texcoords, indices = [], [], [], []
    for n, right, down in faces:
        n, right, down = (np.asarray(x, dtype=np.float64) for x in (n, right, down))
        along = [np.concatenate([-inner @ np.abs(a) - radius * bend[::-1], inner @ np.abs(a) + radius * bend])
                 for a in (right, down)]
        count = len(along[0]) - 1
        uv, tris = grid(count, count)
        index = np.rint(uv * count).astype(int)
        s, t = along[0][index[:, 0]], along[1][index[:, 1]]
        point = np.outer(np.full(len(s), (inner + radius) @ np.abs(n)), n) + np.outer(s, right) + np.outer(t, down)
        core = np.clip(point, -inner, inner)
        direction = point - core
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        extent = np.array([along[0][-1], along[1][-1]])
        positions.append(core + radius * direction)
        normals.append(direction)
        texcoords.append(np.stack([s, t], -1) / (2 * extent) + 0.5)
        indices.append(tris + sum(len(p) for p in positions[:-1]))
    return _mesh(np.concatenate(positions), np.concatenate(normals), np.concatenate(texcoords),
                 np.concatenate(indices))


def uv_sphere(radius: float = 0.5, segments: int = 32, rings: int = 16) -> MeshData:
    """A sphere of latitude rings and longitude segments. v runs from the north
    pole (0) to the south pole (1); u runs once around from the seam at -Z,
    rightwards as seen from outside (towards -X first)."""
    if segments < 3 or rings < 2:
        raise ConfigError(f"uv_sphere needs segments >= 3 and rings >= 2, got {segments}, {rings}")
    uv, tris = grid(segments, rings)
    theta = uv[:, 1] * np.pi
    phi = uv[:, 0] * 2 * np.pi
    normals = np.stack([-np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    positions = normals * radius
    # Drop the triangles that collapse to a line at the poles.
    i0, i1, i2 = tris[:, 0], tris[:, 1], tris[:, 2]
    area = np.linalg.norm(np.cross(positions[i1] - positions[i0], positions[i2] - positions[i0]), axis=1)
    return _mesh(positions, normals, uv, tris[area > 1e-12 * radius * radius])


def lathe(profile, segments: int = 32, sweep: float = 2 * np.pi) -> MeshData:
    """A surface of revolution about +Y: ``profile`` is (radius, height) points
    from bottom to top, the solid on the axis side. A point repeated makes a
    crease there (each copy takes the normal of its own side only). u runs
    once around from +Z towards +X (over ``sweep`` radians: less than a turn
    leaves an open shell, an arch), v along the profile from bottom (1) to
    top (0)."""
    profile = np.asarray(profile, dtype=np.float64)
    if profile.ndim != 2 or profile.shape[1] != 2 or len(profile) < 2 or (profile[:, 0] < 0).any():
        raise ConfigError("lathe profile must be two or more (radius >= 0, height) points")
    if segments < 3 or not 0 < sweep <= 2 * np.pi:
        raise ConfigError(f"lathe needs segments >= 3 and a sweep in (0, 2 pi], got {segments}, {sweep}")
    step = np.diff(profile, axis=0)
    length = np.linalg.norm(step, axis=1)
    if not length.any():
        raise ConfigError("lathe profile has no extent")
    # Outward normal of each profile segment in the (radius, height) plane;
    # zero for a repeated point, so each copy gets only its own side's normal.
    segment_normal = np.stack([step[:, 1], -step[:, 0]], -1) / np.maximum(length, 1e-300)[:, None]
    point_normal = np.zeros_like(profile)
    point_normal[:-1] += segment_normal
    point_normal[1:] += segment_normal
    point_normal /= np.maximum(np.linalg.norm(point_normal, axis=1, keepdims=True), 1e-300)

    uv, tris = grid(segments, len(profile) - 1)
    row = len(profile) - 1 - np.round(uv[:, 1] * (len(profile) - 1)).astype(int)  # v = 0 is the top
    angle = uv[:, 0] * sweep
    around = np.stack([np.sin(angle), np.zeros_like(angle), np.cos(angle)], -1)
    positions = around * profile[row, 0:1] + np.outer(profile[row, 1], [0.0, 1.0, 0.0])
    normals = around * point_normal[row, 0:1] + np.outer(point_normal[row, 1], [0.0, 1.0, 0.0])
    texcoords = np.stack([uv[:, 0], 1.0 - (len(profile) - 1 - row) / (len(profile) - 1)], -1)
    # Drop the triangles that collapse on the axis or across a repeated point.
    i0, i1, i2 = tris[:, 0], tris[:, 1], tris[:, 2]
    area = np.linalg.norm(np.cross(positions[i1] - positions[i0], positions[i2] - positions[i0]), axis=1)
    scale = max(float(np.abs(profile).max()), 1e-300)
    return _mesh(positions, normals, texcoords, tris[area > 1e-12 * scale * scale])


def smooth_profile(profile, count: int) -> np.ndarray:
    """``count`` points along a smooth curve through a lathe profile's points (radius, height), evenly by
    length along it: a monotone cubic (PCHIP) of each coordinate over the chord length, so the curve
    passes through every point and overshoots none (a radius stays >= 0, a bulge keeps its peak), and a
    few hand-placed points lathe into a surface without the facets of their straight segments."""
    profile = np.asarray(profile, dtype=np.float64)
    if profile.ndim != 2 or profile.shape[1] != 2 or len(profile) < 2 or count < 2:
        raise ConfigError(f"smooth_profile needs two or more (radius, height) points and count >= 2, got "
                          f"{profile.shape} and {count}")
    points = _even_along_curve(profile, count, 2, ConfigError("smooth_profile: a profile point repeats",
                                                              hint="a crease wants lathe's own repeat"))
    points[:, 0] = np.maximum(points[:, 0], 0.0)
    return points


def _even_along_curve(points: np.ndarray, count: int, measured: int, repeated: ConfigError) -> np.ndarray:
    """``count`` samples of a monotone cubic (PCHIP) through ``points`` (N, D) over their chord length,
    evenly by length along the curve (not the chords), lengths measured over the first ``measured``
    coordinates (the rest ride along: a tube's radius); ``repeated`` is raised where a point repeats."""
    from scipy.interpolate import PchipInterpolator
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points[:, :measured], axis=0), axis=1))])
    if not np.all(np.diff(chord) > 0):
        raise repeated
    curve = PchipInterpolator(chord, points)
    fine = np.linspace(0.0, chord[-1], 16 * count)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve(fine)[:, :measured], axis=0), axis=1))])
    return curve(np.interp(np.linspace(0.0, along[-1], count), along, fine))


def tube(points, radii, count: int = 32, segments: int = 12) -> MeshData:
    """A tube along a smooth curve through ``points`` (N, 3; a branch, a vine, a cable): ``count`` rings
    evenly by length along a monotone cubic (PCHIP) of the points over their chord length, each of
    ``segments`` points round it at the radius interpolated from ``radii`` (one, or one a point), turned
    from ring to ring by parallel transport (no twist but the curve's own). Open at both ends; u runs
    round the tube, v along it from the first point (0) to the last (1)."""
    points = np.asarray(points, dtype=np.float64)
    radii = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(points),))
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2 or count < 2 or segments < 3 or \
            np.any(radii <= 0):
        raise ConfigError(f"tube needs two or more (x, y, z) points, positive radii, count >= 2 and three or more "
                          f"segments, got {points.shape}, count {count}, {segments} segments")
    samples = _even_along_curve(np.column_stack([points, radii]), count, 3,
                                ConfigError("tube: a point repeats", hint="give each point of the path once"))
    centres, radius = samples[:, :3], samples[:, 3]
    tangents = np.gradient(centres, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normal = np.cross(tangents[0], [0.0, 1.0, 0.0] if abs(tangents[0][1]) < 0.9 else [1.0, 0.0, 0.0])
    frames = []
    for tangent in tangents:  # parallel transport: each frame's normal the last one's, made square to the tangent
        normal = normal - tangent * (normal @ tangent)
        normal /= np.linalg.norm(normal)
        frames.append((normal, np.cross(tangent, normal)))
    angle = np.linspace(0.0, 2 * np.pi, segments + 1)
    outward = np.stack([np.cos(angle)[:, None] * n + np.sin(angle)[:, None] * b for n, b in frames])
    positions = centres[:, None] + radius[:, None, None] * outward
    texcoords, triangles = grid(segments, count - 1)
    return _mesh(positions.reshape(-1, 3), outward.reshape(-1, 3), texcoords, triangles[:, [0, 2, 1]])


def cylinder(radius: float = 0.5, height: float = 1.0, segments: int = 32) -> MeshData:
    """A closed cylinder about +Y centred on the origin, with hard edges at the caps."""
    if radius <= 0 or height <= 0:
        raise ConfigError(f"cylinder radius {radius} and height {height} must be positive")
    h = height / 2
    return lathe([(0, -h), (radius, -h), (radius, -h), (radius, h), (radius, h), (0, h)], segments)


def superellipse(width: float, height: float, exponent: float = 4.0, count: int = 32, *, centre=(0.0, 0.0),
                 taper: float = 0.0, arc=(0.0, 2 * np.pi)) -> np.ndarray:
    """A cross-section for :func:`loft`: (count, 2) points of |x / a|^n + |y / b|^n = 1 (a car panel's
    rounded rectangle at n = 4; an ellipse at 2), counter-clockwise from +x over ``arc`` (radians; the full
    turn without repeating its start), each point's width narrowed towards the top by ``taper`` (0.1: the
    top a tenth narrower than the middle, a cab's tumblehome)."""
    if width <= 0 or height <= 0 or exponent <= 0 or count < 2:
        raise ConfigError(f"superellipse {width} x {height}, exponent {exponent}, {count} points: sizes and the "
                          "exponent must be positive, two points at least")
    closed = np.isclose(arc[1] - arc[0], 2 * np.pi)
    t = np.linspace(arc[0], arc[1], count, endpoint=not closed)
    c, s = np.cos(t), np.sin(t)
    y = np.sign(s) * np.abs(s) ** (2 / exponent)
    x = np.sign(c) * np.abs(c) ** (2 / exponent) * (1.0 - taper * np.maximum(y, 0.0))
    return np.stack([x * width / 2 + centre[0], y * height / 2 + centre[1]], -1)


def loft(sections, stations, *, closed: bool = True, caps: bool = True) -> MeshData:
    """A surface through cross-sections (a car body's lofting): ``sections`` (S, K, 2) points in the
    (x, y) plane, each at z = ``stations`` (S, increasing), joined in order; the K points run counter-
    clockwise seen from +Z, round a loop (``closed``) or along an open shell (its ends the shell's edges).
    Smooth normals across the surface (outwards, for counter-clockwise loops); ``caps`` closes a closed
    loft's ends with flat faces. u runs along the sections by arc length, v along the stations from
    the first (0) to the last (1)."""
    sections = np.asarray(sections, dtype=np.float64)
    stations = np.asarray(stations, dtype=np.float64)
    if sections.ndim != 3 or sections.shape[2] != 2 or len(sections) < 2 or sections.shape[1] < 2 or \
            stations.shape != (len(sections),) or np.any(np.diff(stations) <= 0):
        raise ConfigError("loft needs two or more (K, 2) sections of one size at increasing stations")
    ring = np.concatenate([sections, sections[:, :1]], axis=1) if closed else sections
    count, around = ring.shape[:2]
    points = np.concatenate([ring, np.broadcast_to(stations[:, None, None], (count, around, 1))], axis=2)
    # Tangents along each section and along the stations, wrapping round a closed loop's seam.
    if closed:
        along = np.roll(sections, -1, axis=1) - np.roll(sections, 1, axis=1)
        along = np.concatenate([along, along[:, :1]], axis=1)
    else:
        along = np.gradient(ring, axis=1)
    along = np.concatenate([along, np.zeros((count, around, 1))], axis=2)
    forward = np.gradient(points, stations, axis=0)
    normals = np.cross(along, forward)
    normals /= np.maximum(np.linalg.norm(normals, axis=2, keepdims=True), 1e-300)
    step = np.linalg.norm(np.diff(ring, axis=1), axis=2).mean(axis=0)
    u = np.r_[0.0, np.cumsum(step)] / max(step.sum(), 1e-300)
    v = (stations - stations[0]) / (stations[-1] - stations[0])
    uv = np.stack(np.broadcast_arrays(u[None, :], v[:, None]), -1)
    _, tris = grid(around - 1, count - 1)
    positions, normal_list, texcoords, triangles = [points.reshape(-1, 3)], [normals.reshape(-1, 3)], \
        [uv.reshape(-1, 2)], [tris[:, [0, 2, 1]]]
    if closed and caps:
        for end, facing in ((0, -1.0), (count - 1, 1.0)):
            cap = points[end, :-1]
            first = sum(len(p) for p in positions)
            fan = np.stack([np.zeros(len(cap) - 2, int), np.arange(1, len(cap) - 1), np.arange(2, len(cap))], -1)
            positions.append(cap)
            normal_list.append(np.tile([0.0, 0.0, facing], (len(cap), 1)))
            low, high = cap[:, :2].min(axis=0), cap[:, :2].max(axis=0)
            texcoords.append((cap[:, :2] - low) / np.maximum(high - low, 1e-300))
            triangles.append(first + (fan if facing > 0 else fan[:, ::-1]))
    return _mesh(np.concatenate(positions), np.concatenate(normal_list), np.concatenate(texcoords),
                 np.concatenate(triangles))
