"""The aging materials' arithmetic that Time Machine moved into textures,
as functions of their variables (what the shaders compute without the
tables) and baked (what they read with them): the rust interpolation, "the
normalized difference of reveal maps" against the current time, which
blends the light rust colour into the deep one where a texel's light rust
has come and its deep rust is coming."""

from __future__ import annotations

import numpy as np

from .tables import BakedTable, bake_table

#: Years a reveal map spans, and so the rust table's domain.
AGE_SPAN = 60.0
#: The fewest years between a texel's light and deep rust the table holds (below, smoothstep over a
#: window shorter than its samples' spacing would not survive the table: the shaders clamp to it).
RUST_YEARS = 5.0


def rust_depth(since_light: np.ndarray, until_deep: np.ndarray) -> np.ndarray:
    """How far a texel's rust has deepened, 0 (light rust) to 1 (deep): the
    years since its light rust came over the years from then to its deep
    rust, eased (smoothstep) so it sets in and settles. ``since_light``: age
    - light reveal time; ``until_deep``: deep reveal - light reveal (>= 0)."""
    since_light, until_deep = np.asarray(since_light, np.float64), np.asarray(until_deep, np.float64)
    fraction = np.clip(since_light / np.maximum(until_deep, 1e-3), 0.0, 1.0)
    return fraction * fraction * (3.0 - 2.0 * fraction)


def rust_table(size: int = 128, precision: str = "unorm8") -> BakedTable:
    """``rust_depth`` baked over (since_light in [-2, AGE_SPAN] years: before, it is 0 all the same;
    until_deep in [RUST_YEARS, AGE_SPAN])."""
    return bake_table(rust_depth, (size, size), ((-2.0, AGE_SPAN), (RUST_YEARS, AGE_SPAN)), precision)


def rust_table_params(table: BakedTable) -> dict[str, tuple]:
    """The aging paint's parameters that read ``table`` in its ``rust_table`` slot: the texture
    coordinates' scale and bias of each variable, and the 8-bit decode range."""
    (scale_u, bias_u), (scale_v, bias_v) = table.coordinates()
    return {"rust_coordinates": (float(scale_u), float(bias_u), float(scale_v), float(bias_v)),
            "rust_range": tuple(float(x) for x in table.value_range[:, 0])}
