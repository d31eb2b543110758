"""UsdSkel's inbetween blend shapes as morph targets. USD reaches a blend
shape with inbetweens piecewise: its subshapes (the rest shape at weight 0,
each inbetween at its own weight, the full shape at 1) sorted by weight, a
weight w lands between the two that bound it and mixes them linearly,
extrapolating from the outer two beyond them (UsdSkelBlendShapeQuery::
ComputeSubShapeWeights). A morph target is reached linearly, so each
subshape becomes a target of its own and the blend shape's weight is turned
into the subshapes' weights; keyed weights are keyed again where they cross
a subshape's weight too, so the LINEAR channel between keys stays exact."""

from __future__ import annotations

import numpy as np

#: Subshape weights this close to 0 or 1 are not inbetweens (UsdSkel skips them, with a warning).
INBETWEEN_EPSILON = 1e-6


def subshape_weights(levels: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """The weights (T, S) of the subshapes at ``levels`` (S,) (sorted, the rest shape's 0 among them)
    for the blend shape weights ``weight`` (T,): the two subshapes that bound each weight mixed
    linearly, the lowest two or highest two beyond the ends."""
    levels = np.asarray(levels, np.float64)
    weight = np.asarray(weight, np.float64).reshape(-1)
    upper = np.clip(np.searchsorted(levels, weight, side="right"), 1, len(levels) - 1)
    lower = upper - 1
    alpha = (weight - levels[lower]) / (levels[upper] - levels[lower])
    result = np.zeros((len(weight), len(levels)))
    rows = np.arange(len(weight))
    result[rows, lower] += 1.0 - alpha
    result[rows, upper] += alpha
    return result


def crossing_times(seconds: np.ndarray, weights: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """``seconds`` (T,) with the times added where the linearly interpolated ``weights`` (T,) pass one
    of ``levels`` between two keys (where the subshapes' weights bend), sorted."""
    seconds, weights = np.asarray(seconds, np.float64), np.asarray(weights, np.float64)
    extra = []
    for (t0, t1), (w0, w1) in zip(zip(seconds[:-1], seconds[1:]), zip(weights[:-1], weights[1:])):
        for level in levels:
            if min(w0, w1) < level < max(w0, w1):
                extra.append(t0 + (t1 - t0) * (level - w0) / (w1 - w0))
    return np.unique(np.concatenate([seconds, extra]))
