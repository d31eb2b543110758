"""The Blinn-Phong highlight (N.H)^b as a table, so a layered material's one
lighting reads its highlight rather than calling pow(): the aging surfaces'
``specular_table`` (shaders/aging/layers.glsl's ``highlight``).

(N.H)^b is too sharp to tabulate over N.H for large exponents (b = 800 is
a lobe a thousandth wide), so the table is indexed by the highlight's
spread x = b (1 - N.H) and the exponent's octave log2 b: the function
(1 - x / b)^b is smooth there, tending to e^-x as b grows, and below
e^-SPREAD (1e-7) nothing is left to read. Half floats keep its tail, which
8 bits would cut at 1/255."""

from __future__ import annotations

import numpy as np

from .tables import BakedTable, bake_table

#: The spread x = b (1 - N.H) the table spans; past it the highlight is below e^-16.
SPREAD = 16.0
#: The exponents it holds: 2^0 to 2^12 (1 to 4096, the aging surfaces' shininess range).
LOG2_SHININESS = 12.0


def highlight(spread: np.ndarray, log2_shininess: np.ndarray) -> np.ndarray:
    """(N.H)^b written in the table's variables: (1 - x / b)^b, 0 where x > b (N.H < 0)."""
    shininess = np.exp2(np.asarray(log2_shininess, np.float64))
    return np.maximum(1.0 - np.asarray(spread, np.float64) / shininess, 0.0) ** shininess


def specular_table(resolution=(256, 64), precision: str = "half") -> BakedTable:
    """``highlight`` baked over (x in [0, SPREAD], log2 b in [0, LOG2_SHININESS])."""
    return bake_table(highlight, resolution, ((0.0, SPREAD), (0.0, LOG2_SHININESS)), precision)
