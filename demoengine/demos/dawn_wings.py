"""Dawn's wings: two pairs of veined, translucent membranes on her back, each a leaf-shaped sheet
skinned to its side's wing joint, and the membrane's texture (veins fanning from the root, cross-veins
between them). Coordinates as dawn_character's."""

from __future__ import annotations

import numpy as np

from ..colorspace import srgb_encode
from ..geometry import primitives
from .content import smoothstep
from .dawn_character import JOINT, JOINTS, Part, skinned_part

#: Her wings: (length, greatest width, direction from the root seen from the front, her left) of the upper
#: and lower pair, and how far their plane turns back from hers (radians), sweeping them behind her.
WINGS = ((0.36, 0.15, (0.68, 0.73)), (0.22, 0.095, (0.9, -0.43)))
WING_SWEEP = 0.55


def _wing_sheet(length: float, width: float, direction, side: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One wing as a grid over (u along it, v across it): a leaf-shaped outline, pinched at the root and
    the tip, its trailing edge swept back and the sheet a little cupped; positions about its root (her
    left, or mirrored), texture coordinates and triangles."""
    uv, triangles = primitives.grid(28, 12)
    u, v = uv[:, 0], uv[:, 1]
    breadth = width * np.sin(np.pi * u ** 0.7) ** 0.8
    plane_normal = np.array([np.sin(WING_SWEEP), 0.0, np.cos(WING_SWEEP)])
    along = np.array([direction[0] * np.cos(WING_SWEEP), direction[1], -direction[0] * np.sin(WING_SWEEP)])
    along /= np.linalg.norm(along)
    across = np.cross(plane_normal, along)
    across *= -1.0 if across[1] > 0 else 1.0  # the trailing edge below the leading one
    points = (length * u)[:, None] * along + ((v - 0.3) * breadth + 0.18 * length * u ** 2)[:, None] * across \
        - (0.25 * breadth * np.sin(np.pi * v))[:, None] * plane_normal
    if side < 0:
        points = points * [-1.0, 1.0, 1.0]
        triangles = triangles[:, [0, 2, 1]]
    return points, uv.astype(np.float32), triangles


def build_wings() -> Part:
    """The fairy's four wings, an upper and a lower on each side of her back, each skinned to its side's
    wing joint (a flutter is that joint's turn)."""
    pieces = []
    for side, name in ((1.0, "wing_L"), (-1.0, "wing_R")):
        root = np.array(JOINTS[JOINT[name]][2])
        for length, width, direction in WINGS:
            points, texcoords, triangles = _wing_sheet(length, width, direction, side)
            pieces.append((points + root, triangles, texcoords, [(name, np.ones(len(points)))]))
    return skinned_part(pieces)


def wing_texture(size: int = 256, seed: int = 17) -> np.ndarray:
    """A wing's membrane over its (u, v): veins fanning from the root, cross-veins between them (the
    borders of Voronoi cells), a vein round the edge; RGBA8, sRGB colour, the alpha opaque on veins and
    faint on the membrane between."""
    from scipy.spatial import cKDTree
    u, v = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size)
    fan = np.zeros_like(u)
    for k in range(1, 7):
        line = k / 7.0 + 0.025 * np.sin(5.0 * u + 1.7 * k)
        fan = np.maximum(fan, np.exp(-0.5 * ((v - line) / 0.007) ** 2) * smoothstep(0.02, 0.12, u))
    cells = cKDTree(np.random.default_rng(seed).random((70, 2)))
    distance, _ = cells.query(np.stack([u.ravel(), v.ravel()], -1), k=2)
    cross = np.exp(-0.5 * ((distance[:, 1] - distance[:, 0]) / 0.004) ** 2).reshape(size, size)
    edge = np.exp(-0.5 * (np.minimum.reduce([v, 1.0 - v, 1.0 - u]) / 0.012) ** 2)
    vein = np.clip(np.maximum.reduce([fan, 0.7 * cross, edge]), 0.0, 1.0)
    membrane = np.array([0.72, 0.9, 0.92]) + np.array([0.14, -0.12, 0.04]) * u[..., None]  # sea-green to lilac
    colour = membrane * (1.0 - vein[..., None]) + np.array([0.32, 0.27, 0.22]) * vein[..., None]
    rgba = np.concatenate([srgb_encode(colour), (0.16 + 0.74 * vein)[..., None]], -1)
    return np.clip(np.rint(rgba * 255), 0, 255).astype(np.uint8)
