"""Dawn's setting: the tree she is in, a bough behind her shoulders with twigs in leaf, out of focus at
f/2 some half a metre behind her, so her frame is a tree at dusk and not a void. Metres in her frame:
+Y up, she faces +Z, her left is +X."""

from __future__ import annotations

import numpy as np

from ..geometry import primitives

#: The bough's path behind her shoulders, low on her right rising past her left, and its radius there.
BOUGH = ((-0.8, -0.44, -0.36), (-0.4, -0.32, -0.42), (0.0, -0.22, -0.5), (0.42, -0.07, -0.5), (0.8, 0.1, -0.44))
BOUGH_RADII = (0.045, 0.04, 0.034, 0.027, 0.018)
#: Twigs from the bough, each a path from where it leaves it; they carry the leaves.
TWIGS = (((0.42, -0.07, -0.5), (0.5, 0.08, -0.44), (0.56, 0.22, -0.36), (0.6, 0.3, -0.3)),
         ((-0.4, -0.32, -0.42), (-0.5, -0.17, -0.37), (-0.58, -0.04, -0.3), (-0.62, 0.05, -0.26)),
         ((0.0, -0.22, -0.5), (0.12, -0.08, -0.56), (0.2, 0.06, -0.6)),
         ((0.8, 0.1, -0.44), (0.88, 0.16, -0.38), (0.95, 0.24, -0.3)),
         ((-0.4, -0.32, -0.42), (-0.3, -0.1, -0.5), (-0.35, 0.15, -0.55), (-0.45, 0.28, -0.5)),
         ((0.25, -0.14, -0.5), (0.4, -0.25, -0.42), (0.55, -0.3, -0.32)))
TWIG_RADII = (0.008, 0.003)
#: Leaves a twig carries, and a leaf's length (its width about two thirds of it).
LEAVES_PER_TWIG, LEAF_LENGTH = 60, 0.055


def build_bark() -> primitives.MeshData:
    """The bough and its twigs as tubes."""
    twigs = [primitives.tube(path, np.linspace(*TWIG_RADII, len(path)), 16, 6) for path in TWIGS]
    return primitives.join([primitives.tube(BOUGH, BOUGH_RADII, 48, 14), *twigs])


def build_leaves(seed: int = 21) -> primitives.MeshData:
    """The twigs' leaves, each a quad for an alpha-masked leaf texture (textures.leaf: the stalk at the
    bottom of the image, v = 1): its stalk on the twig at a random point of its outer three quarters,
    pointing out from it, up a little and every way round, tilted about its own midrib."""
    rng = np.random.default_rng(seed)
    leaves = []
    for path in TWIGS:
        path = np.asarray(path, dtype=np.float64)
        lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
        along = np.concatenate([[0.0], np.cumsum(lengths)])
        for t in rng.uniform(0.25, 1.0, LEAVES_PER_TWIG) * along[-1]:
            stalk = np.array([np.interp(t, along, path[:, k]) for k in range(3)])
            direction = path[min(np.searchsorted(along, t), len(path) - 1)] - path[0]
            way = rng.normal(size=3) + 0.3 * direction / np.linalg.norm(direction) + (0.0, 0.4, 0.0)
            way /= np.linalg.norm(way)
            side = np.cross(way, rng.normal(size=3))
            side /= np.linalg.norm(side)
            size = LEAF_LENGTH * rng.uniform(0.7, 1.2)
            half = 0.33 * size * side
            corners = np.array([stalk - half, stalk + half, stalk + half + size * way, stalk - half + size * way])
            normal = np.cross(side, way)
            leaves.append(primitives.MeshData(corners.astype(np.float32), np.tile(normal, (4, 1)).astype(np.float32),
                                              np.array([(0, 1), (1, 1), (1, 0), (0, 0)], np.float32),
                                              np.array([(0, 1, 2), (0, 2, 3)], np.uint32)))
    return primitives.join(leaves)
