"""The Time Machine's pickup truck, a 1950s pickup built from procedural
parts with texture coordinates (a cab, bonnet and fenders lofted from
sections, running boards and the bed's sides in paint; the bed's planks in
wood; bumpers, grille and hubcaps in chrome; glass headlights and windows;
tyres), and
every map its aging materials read, from fixed seeds: reveal maps from
fractal noise weighted toward each panel's edges and its low side, where
water stands, and for the paint's rust an atlas of the whole truck (its
surfaces projected along the axis they face, a tile for each way they face
on each half of the truck), weathered
by where each texel is on the truck: low down, round the wheel arches,
in water runs, broken up by noise in space, so no two panels rust alike;
velocity maps; wood grain and its cracks; bubble heights;
the two environments the chrome reflects; the lamp behind the headlights.
Metres; +Y up, the truck facing +Z."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter, map_coordinates, zoom

from ..geometry import primitives, transforms
from ..geometry.cubemap import face_directions
from ..geometry.environments import barn_radiance
from ..geometry.primitives import MeshData
from ..geometry.textures import rust_grain, value_noise, wood_planks
from ..lookup import LafortuneModel, faux_brdf, rust_table, surround_map
from ..scene import Environment

MAP_SIZE = 128
YEARS = 60.0  # what a reveal map's 0..1 spans (shaders/aging/reveal.glsl's AGE_SPAN)
#: The box the truck fits in (metres, the truck's frame), which the rust atlas's tiles span.
TRUCK_LOW, TRUCK_HIGH = np.array([-1.1, 0.0, -3.6]), np.array([1.1, 2.4, 2.6])
#: Per axis a surface may face (x, y, z): the axes its atlas tile spans (u, v); on the sides v is height.
ATLAS_AXES = ((2, 1), (0, 2), (0, 1))
#: Along each axis, where the truck's two halves meet: surfaces facing one way on either half (a bed side's
#: outer face, the other side's inner one) have tiles of their own.
ATLAS_CENTRE = np.array([0.0, 1.2, -0.5])
#: Where each half's surfaces lie along the axis (below the centre, above): what the noise in space reads.
ATLAS_PLANES = ((-0.85, 0.85), (0.8, 1.8), (-2.5, 1.5))
#: The wheels' axles (z, y) and the fenders' radius: rust rings the arches first.
AXLES, ARCH_RADIUS = ((1.45, 0.45), (-2.3, 0.45)), 0.6


@dataclass(frozen=True)
class Part:
    """One piece of the truck: its mesh, where it sits, and which material it wears."""

    name: str
    mesh: MeshData
    matrix: np.ndarray
    material: str  # paint, wood, chrome, glass, window or rubber

    def texcoords_in_metres(self) -> np.ndarray:
        """Its texture coordinates scaled to run in metres along its surface (placed on the truck), so
        that a map tiled over the paint is one size on every panel (MeshData.texcoords_in_metres)."""
        return self.mesh.texcoords_in_metres(self.matrix)

    def atlas_coordinates(self) -> np.ndarray:
        """Its vertices' coordinates on the rust atlas (:func:`atlas_texcoords`), from where they sit on
        the truck."""
        return atlas_texcoords(transforms.transform_points(self.matrix, self.mesh.positions),
                               self.mesh.normals @ transforms.normal_matrix(self.matrix).T)


def _at(x, y, z, rotation=None) -> np.ndarray:
    matrix = transforms.translation((x, y, z))
    return matrix if rotation is None else matrix @ rotation


def _panel(stations, bottoms, tops, widths, *, exponent: float = 4.0, taper: float = 0.0) -> MeshData:
    """A closed body panel lofted along z: at each station a rounded-rectangle section (a superellipse)
    from ``bottoms`` to ``tops`` (y) and ``widths`` across, centred on x = 0, capped at its ends."""
    sections = [primitives.superellipse(w, t - b, exponent, 40, centre=(0.0, (t + b) / 2), taper=taper)
                for b, t, w in zip(bottoms, tops, widths)]
    return primitives.loft(np.stack(sections), stations)


def _fender(axle_z: float, start: float, end: float, centre_x: float, width: float, depth: float) -> MeshData:
    """A fender: an open shell lofted along z from ``start`` to ``end``, its section the upper half of a
    superellipse ``width`` across centred on x = ``centre_x``, its lower edge arching over the wheel at
    ``axle_z`` (the arch a little wider than the tyre) and ``depth`` tall there, thinning to its ends."""
    stations = np.linspace(start, end, 28)
    along = (stations - start) / (end - start)
    edge = np.sqrt(np.clip(ARCH_RADIUS ** 2 - (stations - axle_z) ** 2, 0.0, None)) + AXLES[0][1]
    edge = np.maximum(edge, 0.62)
    ends = np.sin(np.pi * np.clip(along, 0.0, 1.0)) ** 0.35  # full height mid-way, rounding off at the ends
    sections = [primitives.superellipse(width * (0.55 + 0.45 * e), 2 * depth * max(e, 0.15), 3.0, 24,
                                        centre=(centre_x, b), arc=(0.0, np.pi)) for b, e in zip(edge, ends)]
    return primitives.loft(np.stack(sections), stations, closed=False)


def parts() -> list[Part]:
    """The truck's parts, a 1950s pickup lofted from sections: a cab with a curved roof sloping into its
    windscreen and a slight tumblehome, a tall bonnet rounding into its nose with a chrome grille, big
    front fenders arching over the wheels with the round headlamps in them, stepside rear fenders, running
    boards between them, the bed's sides, tailgate and planks, bumpers, hubcaps and tyres; the cab's
    windows as panes on it."""
    rounded = primitives.rounded_box
    on_side = transforms.rotation((0, 0, 1), np.pi / 2)  # a lathe's axis (+Y) along -X, its +X up
    facing = transforms.rotation((1, 0, 0), np.pi / 2)  # a lathe's axis along +Z
    # The cab: its roof curving down at the back, the windscreen sloping from the roof to the cowl.
    cab_z = np.linspace(-0.95, 0.5, 16)
    roof = 2.2 - 0.18 * np.clip((-0.55 - cab_z) / 0.4, 0, 1) ** 2
    slope = np.clip((cab_z - 0.05) / 0.45, 0.0, 1.0)
    cab_top = roof * (1 - slope) + 1.55 * slope
    cab_width = 1.66 - 0.12 * np.clip((-0.75 - cab_z) / 0.2, 0, 1)
    bonnet_z = np.linspace(0.45, 2.22, 16)
    nose = np.clip((bonnet_z - 1.8) / 0.42, 0.0, 1.0)
    bonnet_top = 1.52 - 0.06 * (bonnet_z - 0.45) / 1.77 - 0.22 * nose ** 2
    found = [Part("cab", _panel(cab_z, np.full(16, 0.82), cab_top, cab_width, exponent=5.0, taper=0.1),
                  np.eye(4), "paint"),
             Part("hood", _panel(bonnet_z, np.full(16, 0.8), bonnet_top, 1.04 - 0.1 * nose, exponent=4.0),
                  np.eye(4), "paint"),
             Part("windshield", rounded((1.3, 0.48, 0.03), 0.012, 2),
                  _at(0.0, 1.875, 0.28, transforms.rotation((1, 0, 0), -np.arctan2(0.45, 0.65))), "window"),
             Part("rear_window", rounded((1.1, 0.32, 0.03), 0.012, 2), _at(0.0, 1.85, -0.965), "window"),
             Part("grille", rounded((0.78, 0.42, 0.05), 0.02, 2), _at(0.0, 1.06, 2.22), "chrome"),
             Part("bed_left", rounded((0.08, 0.55, 2.3), 0.03, 2), _at(0.86, 1.12, -2.15), "paint"),
             Part("bed_right", rounded((0.08, 0.55, 2.3), 0.03, 2), _at(-0.86, 1.12, -2.15), "paint"),
             Part("tailgate", rounded((1.8, 0.55, 0.08), 0.03, 2), _at(0.0, 1.12, -3.3), "paint"),
             Part("front_bumper", rounded((2.1, 0.16, 0.16), 0.06), _at(0.0, 0.66, 2.42), "chrome"),
             Part("rear_bumper", rounded((2.0, 0.16, 0.16), 0.06), _at(0.0, 0.72, -3.4), "chrome")]
    for k, y in enumerate(np.linspace(0.9, 1.22, 5)):
        found.append(Part(f"grille_bar{k}", primitives.cylinder(0.016, 0.74, 12), _at(0.0, float(y), 2.255, on_side),
                          "chrome"))
    for k, x in enumerate(np.linspace(-0.72, 0.72, 5)):
        found.append(Part(f"plank{k}", rounded((0.34, 0.05, 2.3), 0.012, 2), _at(float(x), 0.85, -2.15), "wood"))
    tyre = primitives.lathe([(0.0, -0.14), (0.28, -0.14), (0.42, -0.12), (0.45, 0.0), (0.42, 0.12), (0.28, 0.14),
                             (0.0, 0.14)], 32)
    hubcap = primitives.lathe([(0.0, 0.0), (0.2, 0.0), (0.2, 0.0), (0.16, 0.04), (0.0, 0.06)], 24)
    bezel = primitives.lathe([(0.12, -0.02), (0.16, -0.02), (0.17, 0.0), (0.16, 0.03), (0.13, 0.03)], 24)
    for side in (1.0, -1.0):
        tag = "L" if side > 0 else "R"
        lean = transforms.rotation((0, 0, 1), np.radians(7.0) * side)  # the cab's tumblehome
        found.append(Part(f"side_window_{tag}", rounded((0.03, 0.4, 0.74), 0.012, 2),
                          _at(0.795 * side, 1.84, -0.42, lean), "window"))
        found.append(Part(f"front_fender_{tag}", _fender(1.45, 0.5, 2.35, 0.82 * side, 0.5, 0.3), np.eye(4),
                          "paint"))
        found.append(Part(f"rear_fender_{tag}", _fender(-2.3, -3.05, -1.55, 0.86 * side, 0.44, 0.22), np.eye(4),
                          "paint"))
        found.append(Part(f"running_board_{tag}", rounded((0.3, 0.05, 2.0), 0.02, 2), _at(0.86 * side, 0.64, -0.52),
                          "paint"))
        found.append(Part(f"headlight_{tag}", primitives.uv_sphere(0.12, 24, 12), _at(0.82 * side, 1.16, 2.02),
                          "glass"))
        found.append(Part(f"bezel_{tag}", bezel, _at(0.82 * side, 1.16, 2.06, facing), "chrome"))
        for z in (1.45, -2.3):
            found.append(Part(f"tyre_{side:+.0f}_{z:+.1f}", tyre, _at(0.82 * side, 0.45, z, on_side), "rubber"))
            face = transforms.rotation((0, 0, 1), -np.pi / 2 * side)  # the cap's top outwards
            found.append(Part(f"hubcap_{side:+.0f}_{z:+.1f}", hubcap, _at(0.97 * side, 0.45, z, face), "chrome"))
    panes = [part for part in found if part.material == "window"]
    return found + [seal for pane in panes for seal in _gasket(pane)]


#: A window's rubber seal: how wide its strips are and how far they stand proud of the glass (metres).
GASKET_WIDTH, GASKET_PROUD = 0.028, 0.012


def _gasket(pane: Part) -> list[Part]:
    """A pane's rubber seal: four strips along its edges (in its frame: the pane a rounded box thin along
    one axis), over the glass's border and standing a little proud of it on both faces."""
    low, high = pane.mesh.bounds()
    size, centre = high - low, (high + low) / 2
    thin = int(np.argmin(size))
    across = [axis for axis in range(3) if axis != thin]
    strips = []
    for along, other in (across, across[::-1]):
        extent = size.copy()
        extent[thin] += 2 * GASKET_PROUD
        extent[along] += GASKET_WIDTH
        extent[other] = GASKET_WIDTH
        for end in (-1.0, 1.0):
            middle = centre.copy()
            middle[other] += end * size[other] / 2
            strips.append(Part(f"{pane.name}_seal{len(strips)}",
                               primitives.rounded_box(tuple(extent), 0.008, 2),
                               pane.matrix @ transforms.translation(middle), "rubber"))
    return strips


def _fractal(seed: int, size: int = MAP_SIZE) -> np.ndarray:
    """Fractal value noise in [0, 1]: four octaves."""
    total = sum(value_noise((size, size), (2 ** (k + 2), 2 ** (k + 2)), seed + k) / 2 ** k for k in range(4))
    return (total - total.min()) / np.ptp(total)


def _weathering(seed: int, size: int = MAP_SIZE) -> np.ndarray:
    """Where weather comes first, 0..1 (1 first): each panel's edges and its low side (a box face's
    texture runs down its height, so the low side is the bottom rows), broken up by noise."""
    v, u = np.mgrid[0:size, 0:size] / (size - 1)
    edges = 1.0 - np.minimum(np.minimum(u, 1 - u), np.minimum(v, 1 - v)) * 2
    low = v
    return np.clip(0.45 * edges ** 2 + 0.3 * low + 0.55 * _fractal(seed, size) - 0.15, 0.0, 1.0)


def atlas_texcoords(positions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Rust-atlas texture coordinates (TEXCOORD_1) of surface points in the truck's frame: each point
    projected along the axis its normal is nearest onto a tile's square over TRUCK_LOW..TRUCK_HIGH, half a
    texel in from the tile's border; a tile for each axis and half of the truck along it (columns) and
    each way along the axis (rows: + then -)."""
    rows = np.arange(len(positions))
    axis = np.argmax(np.abs(normals), axis=1)
    negative = normals[rows, axis] < 0
    upper = positions[rows, axis] > ATLAS_CENTRE[axis]
    fraction = np.clip((positions - TRUCK_LOW) / (TRUCK_HIGH - TRUCK_LOW), 0.0, 1.0)
    u_axis, v_axis = np.array(ATLAS_AXES)[axis].T
    inset = 1.0 / MAP_SIZE
    local = np.stack([fraction[rows, u_axis], fraction[rows, v_axis]], -1) * (1 - 2 * inset) + inset
    return ((np.stack([2 * axis + upper, negative], -1) + local) / (6.0, 2.0)).astype(np.float32)


def _atlas_points() -> tuple[np.ndarray, np.ndarray]:
    """The point on the truck (its frame) each rust-atlas texel stands for, and the way its tile faces
    (0..5: +X, -X, +Y, -Y, +Z, -Z): images of (2 MAP_SIZE, 6 MAP_SIZE)."""
    inset = 1.0 / MAP_SIZE
    local = (np.arange(MAP_SIZE) + 0.5) / MAP_SIZE
    local = np.clip((local - inset) / (1 - 2 * inset), 0.0, 1.0)  # atlas_texcoords' inverse
    v, u = np.meshgrid(local, local, indexing="ij")
    points = np.zeros((2 * MAP_SIZE, 6 * MAP_SIZE, 3))
    facing = np.zeros((2 * MAP_SIZE, 6 * MAP_SIZE), dtype=np.int64)
    for axis, (u_axis, v_axis) in enumerate(ATLAS_AXES):
        for half in range(2):
            for sign in range(2):
                rows = slice(sign * MAP_SIZE, (sign + 1) * MAP_SIZE)
                columns = slice((2 * axis + half) * MAP_SIZE, (2 * axis + half + 1) * MAP_SIZE)
                tile = points[rows, columns]
                tile[..., u_axis] = TRUCK_LOW[u_axis] + u * (TRUCK_HIGH - TRUCK_LOW)[u_axis]
                tile[..., v_axis] = TRUCK_LOW[v_axis] + v * (TRUCK_HIGH - TRUCK_LOW)[v_axis]
                tile[..., axis] = ATLAS_PLANES[axis][half]
                facing[rows, columns] = 2 * axis + sign
    return points, facing


def _noise_in_space(points: np.ndarray, seed: int, cell: float, stretch=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Fractal value noise over points in the truck's frame (four octaves, the coarsest ``cell`` metres,
    each axis's cells ``stretch`` times longer), in [0, 1]."""
    rng = np.random.default_rng(seed)
    total = np.zeros(points.shape[:-1])
    for octave in range(4):
        size = cell / 2 ** octave * np.asarray(stretch)
        lattice = (points - TRUCK_LOW) / size
        shape = np.ceil((TRUCK_HIGH - TRUCK_LOW) / size).astype(int) + 4
        values = rng.random(tuple(shape))
        total += map_coordinates(values, np.moveaxis(lattice, -1, 0) + 1, order=1, mode="nearest") / 2 ** octave
    return (total - total.min()) / np.ptp(total)


def rust_weathering(seed: int = 11) -> np.ndarray:
    """Where the paint rusts first over the rust atlas, 0..1 (1 first): low on the sides (water stands,
    road spray), rings round the wheel arches, water runs down the sides, the undersides before the roof,
    all broken up by noise in space."""
    points, facing = _atlas_points()
    x, y, z = np.moveaxis(points, -1, 0)
    sides = (facing // 2) != 1
    low = np.where(sides, np.clip(1.0 - (y - 0.3) / 1.3, 0.0, 1.0), np.where(facing == 3, 0.9, 0.05))
    noise = _noise_in_space(points, seed, 0.9)
    arch = np.zeros_like(y)
    for axle_z, axle_y in AXLES:  # a ring as wide as the noise says
        ring = np.exp(-((np.hypot(z - axle_z, y - axle_y) - ARCH_RADIUS) / (0.04 + 0.16 * noise)) ** 2)
        arch = np.maximum(arch, np.where((facing // 2 == 0) & (y > axle_y - 0.1), ring, 0.0))
    runs = np.where(sides, np.clip((_noise_in_space(points, seed + 1, 0.35, (0.25, 4.0, 0.25)) - 0.6) / 0.4, 0, 1),
                    0.0) ** 2  # few, thin and long
    return np.clip(0.5 * low + 0.5 * arch + 0.6 * runs + 0.8 * noise - 0.12, 0.0, 1.0)


def _reveal(first: np.ndarray, years_late: float = 0.0) -> np.ndarray:
    """Reveal times over YEARS: the first places at about 8 years, the last never within 60."""
    return np.clip((8.0 + (1.0 - first) * 70.0 + years_late) / YEARS, 0.0, 1.0)


def truck_lacquer() -> LafortuneModel:
    """The truck's paint: a 1950s mid blue under a clear lacquer (a broad sheen shifting a little
    towards cyan at grazing angles, and a sharp, slightly cool highlight), so it is the colour it is named."""
    return LafortuneModel(diffuse=(0.05, 0.15, 0.42),
                          lobes=(((0.06, 0.12, 0.2), (-0.9, -0.88, -0.86), (0.9, 0.88, 0.86), (8.0, 10.0, 12.0)),
                                 ((0.8, 0.9, 1.1), (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), (60.0, 70.0, 80.0))))


def paint_maps() -> dict:
    """The paint's maps: the faux BRDF, the rust table, and oxidation, bubbles (and their surround map) as
    textures' arrays over each panel's texture square; rust (reveal times of light and deep rust) over
    the rust atlas (:func:`atlas_texcoords`), and its fine grain (tiled over the panels' texture
    coordinates in metres: :meth:`Part.texcoords_in_metres`)."""
    weather = _weathering(11)
    light = _reveal(rust_weathering(11))
    deep = np.minimum(light + (6.0 + 14.0 * _noise_in_space(_atlas_points()[0], 17, 0.6)) / YEARS, 1.0)
    rng = np.random.default_rng(23)
    bubbles = np.zeros((MAP_SIZE, MAP_SIZE))
    bubbles[rng.integers(0, MAP_SIZE, 300), rng.integers(0, MAP_SIZE, 300)] = 1.0
    bubbles = gaussian_filter(bubbles, 1.6, mode="wrap")
    bubbles /= bubbles.max()
    growth = np.clip(0.2 + weather, 0, 1)
    return {"brdf": faux_brdf(truck_lacquer()), "rust_table": rust_table(),
            "oxidation": _fractal(29) * 0.7 + 0.3 * weather,
            "bubbles": np.stack([bubbles, bubbles, bubbles, growth], -1),
            "bubble_surround": surround_map(bubbles * growth),
            "rust": np.stack([light, deep, np.zeros_like(light), np.ones_like(light)], -1),
            "rust_grain": rust_grain()}


def wood_maps() -> dict:
    """The bed's maps: grain (sRGB), fading velocity, and cracks (reveal time, depth) along the grain."""
    grain = wood_planks(MAP_SIZE * 2, 4, seed=3)
    rng = np.random.default_rng(31)
    cracks = np.zeros((MAP_SIZE, MAP_SIZE))
    for _ in range(40):  # thin lines along the grain (u), each of its own length
        row, start = rng.integers(0, MAP_SIZE), rng.integers(0, MAP_SIZE)
        cracks[row, start:start + rng.integers(10, 60)] = 1.0
    depth = np.clip(gaussian_filter(cracks, 0.7) * 3.0, 0, 1)
    reveal = _reveal(_fractal(37) * 0.6 + 0.4 * depth, 6.0)
    return {"grain": grain, "fade": 0.5 + 0.5 * _fractal(41),
            "cracks": np.stack([reveal, depth, np.zeros_like(depth), np.ones_like(depth)], -1)}


def chrome_maps() -> dict:
    """The chrome's maps: the new and the old (blurred, dimmer, yellowed) studio it reflects, dust, and
    rust over the rust atlas: pitting, spots that rust through where the plating fails (more of them low
    down and round the arches), the plating between them still bright at sixty years."""
    studio = Environment.procedural("studio", size=64).faces.astype(np.float32)
    old = np.stack([zoom(zoom(face, (1 / 8, 1 / 8, 1), order=1), (8, 8, 1), order=1) for face in studio])
    old = old * np.array([0.75, 0.68, 0.55], np.float32)
    damage = np.clip((_noise_in_space(_atlas_points()[0], 47, 0.1) - 0.55) / 0.2, 0.0, 1.0)
    reveal = _reveal(np.clip(0.95 * damage + 0.5 * rust_weathering(43) - 0.03, 0.0, 1.0), 10.0)  # 35% at 60
    return {"new": _with_alpha(studio), "old": _with_alpha(old), "dust": 0.4 + 0.6 * _fractal(53),
            "rust": np.stack([reveal, damage, np.zeros_like(damage), np.ones_like(damage)], -1)}


def glass_maps() -> dict:
    """The glass's maps: the lamp behind a headlight's lens (a warm reflector, brightest in its middle), the
    dim cab seen through the windows (:func:`cab_interior`), the barn the flat windows mirror (dark
    planks round its open door), and fogging."""
    size = 32
    v, u = np.mgrid[0:size, 0:size] / (size - 1) * 2 - 1
    glow = np.exp(-(u * u + v * v) * 3.0)[..., None] * np.array([6.0, 5.4, 4.2]) + 0.15
    lamp = np.repeat(glow[None].astype(np.float32), 6, axis=0)
    cab = cab_interior(face_directions(32)).astype(np.float32)
    barn = Environment.procedural("barn", size=64).faces.astype(np.float32)
    return {"interior": _with_alpha(lamp), "cab": _with_alpha(cab), "barn": _with_alpha(barn),
            "fog": 0.5 + 0.5 * _fractal(59)}


#: Where the cab's windows are seen from inside (degrees of elevation: the sills, the roof's edge) and its
#: pillars (degrees of azimuth from +Z, the truck's front), each about 14 degrees wide.
SILL, HEADLINER, PILLARS = -8.0, 24.0, (40.0, 140.0, -40.0, -140.0)


def cab_interior(directions: np.ndarray) -> np.ndarray:
    """What a window of the cab shows behind its glass along each direction (radiance (..., 3)): the dark
    seats and dash below the sills, the headliner above, and between them the barn seen through the
    windows across the cab (through dusty glass: half its radiance), cut by the pillars."""
    d = np.asarray(directions, dtype=np.float64)
    elevation = np.degrees(np.arcsin(np.clip(d[..., 1], -1.0, 1.0)))
    azimuth = np.degrees(np.arctan2(d[..., 0], d[..., 2]))
    pillar = np.zeros(d.shape[:-1], dtype=bool)
    for centre in PILLARS:
        pillar |= np.abs((azimuth - centre + 180.0) % 360.0 - 180.0) < 7.0
    window = (elevation > SILL) & (elevation < HEADLINER) & ~pillar
    inside = np.where((elevation <= SILL)[..., None], np.array([0.014, 0.01, 0.007]), np.array([0.03, 0.028, 0.025]))
    return np.where(window[..., None], 0.5 * barn_radiance(d), inside)


def _with_alpha(faces: np.ndarray) -> np.ndarray:
    return np.concatenate([faces, np.ones(faces.shape[:-1] + (1,), np.float32)], axis=-1).astype(np.float32)
