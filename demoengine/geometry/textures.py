"""Procedural textures from fixed parameters (the demos ship no image files)."""

from __future__ import annotations

import numpy as np

from ..colorspace import srgb_encode
from ..errors import ConfigError


def checkerboard(size: int = 256, squares: int = 8, color_a=(230, 230, 230, 255),
                 color_b=(40, 40, 40, 255)) -> np.ndarray:
    """A (size, size, 4) uint8 checkerboard of ``squares`` x ``squares`` cells,
    the top-left cell in ``color_a``. Colours are 8-bit sRGB RGBA."""
    if size < 1 or squares < 1 or size % squares:
        raise ConfigError(f"checkerboard of {size} texels cannot hold {squares} equal squares",
                          hint="make size a multiple of squares")
    cell = size // squares
    index = (np.arange(size) // cell)
    parity = (index[:, None] + index[None, :]) % 2
    return np.where(parity[..., None] == 0, np.asarray(color_a, np.uint8), np.asarray(color_b, np.uint8))


def _smooth_noise(shape: tuple[int, int], cells: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Value noise in [0, 1]: random values on a coarse grid, bicubically
    resampled to ``shape`` (rows, columns), wrapping at the edges."""
    from scipy.ndimage import zoom
    grid = rng.uniform(0, 1, cells)
    tiled = np.pad(grid, 2, mode="wrap")
    factor = (shape[0] / cells[0], shape[1] / cells[1])
    big = zoom(tiled, factor, order=3, mode="grid-wrap", grid_mode=True)
    r0, c0 = int(round(2 * factor[0])), int(round(2 * factor[1]))
    return np.clip(big[r0:r0 + shape[0], c0:c0 + shape[1]], 0, 1)


def _opaque_rgba8(color: np.ndarray) -> np.ndarray:
    """Colours in [0, 1] (rows, columns, 3) as an opaque uint8 RGBA image."""
    rgba = np.empty(color.shape[:2] + (4,), np.uint8)
    rgba[..., :3] = np.clip(color * 255, 0, 255)
    rgba[..., 3] = 255
    return rgba


def value_noise(shape: tuple[int, int], cells: tuple[int, int], seed: int) -> np.ndarray:
    """Smooth value noise in [0, 1] of ``shape`` (rows, columns) over a grid of ``cells``, tiling."""
    return _smooth_noise(tuple(shape), tuple(cells), np.random.default_rng(seed))


def wood_planks(size: int = 512, planks: int = 4, seed: int = 1) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of floor planks running along u:
    growth rings stretched along the grain and bent by noise, each plank its
    own shade and offset, dark seams between planks. Tiles in both directions."""
    if size < 16 or planks < 1 or size % planks:
        raise ConfigError(f"wood_planks of {size} texels cannot hold {planks} equal planks",
                          hint="make size a multiple of planks, at least 16")
    rng = np.random.default_rng(seed)
    rows, columns = np.mgrid[0:size, 0:size] / size
    plank = np.minimum((rows * planks).astype(int), planks - 1)
    across = rows * planks - plank  # 0..1 across each plank
    bend = _smooth_noise((size, size), (4 * planks, 6), rng)
    offset = rng.uniform(0, 10, planks)[plank]
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (6.0 * across + 3.0 * bend + offset + 0.4 * np.sin(2 * np.pi * columns)))
    fibre = _smooth_noise((size, size), (8 * planks, 64), rng)
    shade = rng.uniform(0.85, 1.1, planks)[plank]
    light, dark = np.array([0.80, 0.58, 0.36]), np.array([0.55, 0.35, 0.18])
    color = (dark + (light - dark) * (0.65 * rings + 0.35 * fibre)[..., None]) * shade[..., None]
    seam = np.minimum(across, 1 - across) * size / planks < 1.0
    color[seam] *= 0.45
    return _opaque_rgba8(color)


def earth(size: int = 512, seed: int = 3) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of bare ground, tiling: packed soil of two tones in broad
    patches, tufts of dry grass where a second noise rises, and small dark stones; for a floor that is
    seen meters away, where one colour reads as a slab."""
    if size < 32:
        raise ConfigError(f"an earth texture of {size} texels is too small", hint="make it 32 or more")
    rng = np.random.default_rng(seed)
    broad = _smooth_noise((size, size), (6, 6), rng)
    fine = _smooth_noise((size, size), (48, 48), rng)
    grass = np.clip((_smooth_noise((size, size), (10, 10), rng) - 0.55) * 4.0, 0.0, 1.0) * \
        np.clip((_smooth_noise((size, size), (96, 96), rng) - 0.3) * 2.0, 0.0, 1.0)
    soil_light, soil_dark = np.array([0.46, 0.38, 0.29]), np.array([0.30, 0.24, 0.18])
    straw = np.array([0.52, 0.5, 0.3])
    color = soil_dark + (soil_light - soil_dark) * (0.7 * broad + 0.3 * fine)[..., None]
    color = color + (straw - color) * (0.8 * grass)[..., None]
    stones = _smooth_noise((size, size), (160, 160), rng) > 0.8
    color[stones] *= 0.6
    return _opaque_rgba8(color)


def hide(size: int = 256, seed: int = 6, *, belt: float = 0.15) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of tanned hide for a creature's cloth, tiling along u:
    brown leather mottled in broad patches with darker creases running down it (along v), and across
    its top ``belt`` share of rows a belt, darker, stitched along both edges."""
    if size < 32 or not 0.0 < belt < 0.5:
        raise ConfigError(f"hide of {size} texels with a belt of {belt} of its height cannot be drawn",
                          hint="give at least 32 texels and a belt between 0 and half the height")
    rng = np.random.default_rng(seed)
    rows, columns = np.mgrid[0:size, 0:size] / size
    mottle = _smooth_noise((size, size), (10, 10), rng)
    creases = _smooth_noise((size, size), (6, 40), rng)
    light, dark = np.array([0.36, 0.24, 0.13]), np.array([0.16, 0.1, 0.05])
    color = dark + (light - dark) * (0.55 * mottle + 0.45 * creases ** 2)[..., None]
    band = rows < belt
    color[band] *= 0.6
    edge = (np.abs(rows - 0.2 * belt) < 1.0 / size) | (np.abs(rows - 0.8 * belt) < 1.0 / size)
    color[edge & ((columns * size / 6.0) % 1.0 < 0.55)] = (0.62, 0.52, 0.36)  # stitches, six texels apart
    return _opaque_rgba8(color)


def leaf(size: int = 64, seed: int = 8) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of one leaf for an alpha-masked quad: its stalk at the
    bottom middle, its tip at the top, the blade widest below its middle (alpha 255 on it, 0 off it),
    green with a paler midrib and side veins and a mottle of its own seed."""
    if size < 16:
        raise ConfigError(f"a leaf of {size} texels cannot be drawn", hint="give at least 16 texels")
    rng = np.random.default_rng(seed)
    rows, columns = np.mgrid[0:size, 0:size] / (size - 1)
    along, across = 1.0 - rows, 2.0 * columns - 1.0  # 0 at the stalk, 1 at the tip; -1..1 across
    half_width = 0.9 * np.clip(along / 0.08, 0, 1) * np.sin(np.pi * np.clip(along, 0, 1) ** 0.8) ** 0.9
    blade = np.abs(across) < half_width
    stalk = (along < 0.1) & (np.abs(across) < 0.06)
    mottle = _smooth_noise((size, size), (6, 6), rng)
    color = np.array([0.2, 0.34, 0.09]) * (0.8 + 0.4 * mottle)[..., None]
    midrib = np.abs(across) < 0.04
    veins = (np.abs(((along - 0.6 * np.abs(across)) * 7.0) % 1.0 - 0.5) < 0.08) & (np.abs(across) < 0.8 * half_width)
    color[midrib | veins] = color[midrib | veins] * 1.25 + 0.05
    rgba = _opaque_rgba8(color)
    rgba[..., 3] = np.where(blade | stalk, 255, 0)
    return rgba


def rust_grain(size: int = 256, seed: int = 5, *, pits: int = 800) -> np.ndarray:
    """A (size, size, 4) float32 map in [0, 1] of rust's fine grain, tiling (aging_paint's
    rust_grain_map): flaky scale as fractal noise, with ``pits`` round pits a few texels wide. r: the
    albedo / 2 (pits and the cracks between flakes dark, the flakes' tops lighter), g: where the rust is
    older or younger than its reveal map says (0.5: as it says), b: the height, 1 on a flake's top, 0 at a
    pit's bottom; a: 1."""
    if size < 16 or pits < 0:
        raise ConfigError(f"a rust grain of {size} texels and {pits} pits cannot be made",
                          hint="give at least 16 texels and pits >= 0")
    from scipy.ndimage import gaussian_filter
    rng = np.random.default_rng(seed)
    octaves = [_smooth_noise((size, size), (cells, cells), rng) for cells in (16, 32, 64, 128) if cells <= size]
    scale = sum(o / 2 ** k for k, o in enumerate(octaves)) / sum(1 / 2 ** k for k in range(len(octaves)))
    age = _smooth_noise((size, size), (24, 24), rng)
    holes = np.zeros((size, size))
    holes[rng.integers(0, size, pits), rng.integers(0, size, pits)] = 1.0
    holes = gaussian_filter(holes, max(size / 256, 0.8), mode="wrap")
    holes = np.clip(holes / max(holes.max(), 1e-9) * 1.5, 0.0, 1.0)
    flakes = np.clip((scale - 0.35) * 2.5, 0.0, 1.0)  # raised flakes over the sunken cracks between them
    height = (flakes + 1.5 * (1.0 - holes)) / 2.5
    albedo = np.clip(0.55 + 0.6 * flakes - 0.35 * holes, 0.2, 1.6)
    return np.stack([albedo / 2.0, age, height, np.ones_like(age)], -1).astype(np.float32)


def concrete(size: int = 512, seed: int = 4) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of worn concrete, tiling: four slabs, each its own shade, of
    fine aggregate speckle over broad trowel-mark tones, a few soft oil stains, and expansion joints
    between them (along the edges and the middle lines, so tiles meet as slabs)."""
    if size < 32:
        raise ConfigError(f"a concrete texture of {size} texels is too small", hint="make it 32 or more")
    rng = np.random.default_rng(seed)
    broad = _smooth_noise((size, size), (8, 8), rng)
    grain = rng.uniform(0.0, 1.0, (size, size))
    stains = np.clip((_smooth_noise((size, size), (5, 5), rng) - 0.7) * 4.0, 0.0, 1.0)
    rows, columns = np.mgrid[0:size, 0:size] * 2 // size
    slab = rng.uniform(0.94, 1.06, (2, 2))[rows, columns]
    tone = (0.47 + 0.07 * broad + 0.05 * (grain - 0.5)) * slab
    color = tone[..., None] * np.array([1.0, 0.98, 0.94])
    color *= (1.0 - 0.25 * stains)[..., None]
    joint = max(1, size // 256)
    for line in (slice(0, joint), slice(size // 2, size // 2 + joint)):
        color[line] *= 0.5
        color[:, line] *= 0.5
    return _opaque_rgba8(color)


def bokeh(size: int = 1024, count: int = 900, seed: int = 7, *, band=(0.3, 0.62), floor: float = 0.16,
          colors=((1.0, 0.78, 0.42), (0.62, 0.85, 0.38), (1.0, 0.6, 0.3), (0.45, 0.7, 0.5))) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB backdrop of out-of-focus light through leaves: soft-edged discs of
    warm and green light, of many sizes and strengths, scattered over the rows of ``band`` (a share of
    the height, top first: about the horizon of a sphere's texture; round on the sphere, so twice as
    narrow in u as in v) on a dim ``floor`` (linear), which a bright material colour lifts (an unlit
    dome's colour of ``1 / floor`` leaves the floor as it was and the discs up to that many times
    brighter). Wraps left to right."""
    if size < 32 or count < 1:
        raise ConfigError(f"a bokeh texture of {size} texels and {count} discs: make it 32 texels and a disc "
                          "at least")
    rng = np.random.default_rng(seed)
    light = np.zeros((size, size, 3))
    palette = np.asarray(colors, np.float64)
    for _ in range(count):
        centre = np.array([rng.uniform(*band), rng.uniform(0.0, 1.0)]) * size  # (row, column) in texels
        radius = rng.uniform(0.003, 0.015) * size
        color = palette[rng.integers(len(palette))] * rng.uniform(0.1, 0.6)
        top, left = int(centre[0] - radius) - 1, int(centre[1] - radius / 2) - 1
        rows, columns = np.mgrid[top:int(centre[0] + radius) + 2, left:int(centre[1] + radius / 2) + 2]
        distance = np.hypot((columns + 0.5 - centre[1]) * 2.0, rows + 0.5 - centre[0])
        disc = np.clip((radius - distance) / (0.25 * radius), 0.0, 1.0)  # flat, with a soft edge
        inside = (rows >= 0) & (rows < size)
        np.add.at(light, (rows[inside], columns[inside] % size), disc[inside][:, None] * color)
    return _opaque_rgba8(srgb_encode(floor + light))  # (clamped to 1)


def letter_tile(letter: str, *, size: int = 128, background=(200, 40, 40), ink=(250, 240, 220),
                border: int = 8) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB face of a letter block: ``letter`` centred
    in ``ink`` on ``background``, inside a border of the ink colour."""
    from PIL import Image, ImageDraw, ImageFont
    if size < 16 or not 0 <= border < size // 4:
        raise ConfigError(f"letter_tile size {size} and border {border} do not fit")
    picture = Image.new("RGBA", (size, size), (*ink, 255))
    draw = ImageDraw.Draw(picture)
    draw.rectangle((border, border, size - 1 - border, size - 1 - border), fill=(*background, 255))
    font = ImageFont.load_default(size=int(size * 0.7))
    draw.text((size / 2, size / 2), letter, font=font, fill=(*ink, 255), anchor="mm")
    return np.asarray(picture, dtype=np.uint8).copy()


def stripes(size: int = 256, colors=((220, 40, 40), (250, 250, 245), (40, 90, 220), (250, 210, 40))) -> np.ndarray:
    """A (size, size, 4) uint8 sRGB texture of equal vertical stripes, one
    per colour in order: on a uv sphere, the segments of a beach ball."""
    if not colors or size < len(colors):
        raise ConfigError(f"stripes needs at least one colour and size >= {len(colors)}")
    index = (np.arange(size) * len(colors) // size)
    row = np.asarray(colors, np.uint8)[index]
    image = np.repeat(row[None], size, axis=0)
    return np.dstack([image, np.full((size, size), 255, np.uint8)])
