"""BasisCurves' bases as USD defines them (UsdGeomBasisCurves): each cubic
basis's weights of a segment's four points, how its segments step over the
control points (around again where periodic, through phantom end points
where pinned), and a curve's drawn samples as weights of its points, through
which usd_read carries positions, widths, colours, skins and blend shapes."""

from __future__ import annotations

import numpy as np

from ..errors import AssetError


#: Samples a cubic curve segment is drawn with, and each basis's step between segments and weights
#: of its four points at parameter t (USD's UsdGeomBasisCurves).
CURVE_STEPS = 8
_CUBIC_STEPS = {"bezier": 3, "bspline": 1, "catmullRom": 1}


def cubic_weights(basis: str, t: np.ndarray) -> np.ndarray:
    """(len(t), 4) weights of a segment's four points."""
    t2, t3 = t * t, t * t * t
    if basis == "bezier":
        return np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t2 * (1 - t), t3], axis=1)
    if basis == "bspline":
        return np.stack([(1 - t) ** 3, 3 * t3 - 6 * t2 + 4, -3 * t3 + 3 * t2 + 3 * t + 1, t3], axis=1) / 6.0
    return 0.5 * np.stack([-t3 + 2 * t2 - t, 3 * t3 - 5 * t2 + 2, -3 * t3 + 4 * t2 + t, t3 - t2], axis=1)


def _wrapped_controls(controls: np.ndarray, basis: str, wrap: str) -> np.ndarray:
    """A cubic curve's control points as its segments run over them: around again where periodic,
    through phantom end points (2 P0 - P1) where pinned (bspline and catmullRom)."""
    if wrap == "periodic":
        return np.r_[controls, controls[:4 - _CUBIC_STEPS.get(basis, 1)]]
    if wrap == "pinned" and basis != "bezier":
        return np.r_[2 * controls[:1] - controls[1:2], controls, 2 * controls[-1:] - controls[-2:-1]]
    return controls


def cubic_segments(count: int, basis: str, wrap: str) -> int:
    """How many segments a cubic curve of ``count`` control points has (its varying data: one a
    segment's end)."""
    return max((len(_wrapped_controls(np.zeros((count, 1)), basis, wrap)) - 4) // _CUBIC_STEPS.get(basis, 1) + 1, 0)


def _cubic_curve(controls: np.ndarray, basis: str, wrap: str, at: str) -> np.ndarray:
    """One cubic curve's points, CURVE_STEPS a segment: its segments by the basis's step over its
    wrapped controls (``_wrapped_controls``)."""
    if basis not in _CUBIC_STEPS:
        raise AssetError(f"the cubic basis {basis!r} is not one of {tuple(_CUBIC_STEPS)}", where=at)
    step = _CUBIC_STEPS[basis]
    controls = _wrapped_controls(controls, basis, wrap)
    if len(controls) < 4 or (len(controls) - 4) % step:
        raise AssetError(f"a {basis} curve of {len(controls)} points has no whole segments", where=at,
                         hint="bezier curves have 3n + 1 points, others 4 or more")
    weights = cubic_weights(basis, np.linspace(0.0, 1.0, CURVE_STEPS + 1))
    segments = [weights @ controls[s:s + 4] for s in range(0, len(controls) - 3, step)]
    return np.concatenate([segments[0]] + [segment[1:] for segment in segments[1:]])


def curve_sampling(count: int, kind: str, basis: str, wrap: str, at: str) -> np.ndarray:
    """(samples, count): each drawn sample of a curve of ``count`` points as weights of its points (a
    linear curve's are its points, around to the first again where periodic; a cubic one's,
    ``_cubic_curve`` of them)."""
    if kind != "linear":
        return _cubic_curve(np.eye(count), basis, wrap, at)
    return np.eye(count)[list(range(count)) + ([0] if wrap == "periodic" else [])]
