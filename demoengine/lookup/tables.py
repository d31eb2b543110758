"""A function of one to three variables baked into a texture's worth of
values: sampled on a grid whose end points are texel centres (so the GPU's
linear filter interpolates between samples all the way to the domain's
ends, never clamps), stored at a precision (8-bit normalized over the
values' range, half or single float), and checked against the function on a
grid four times denser, through the same interpolation the GPU does, so the
reported maximum error is the one a shader sees (to the sampling of the
check)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

#: Storage precisions: NumPy type, and whether values are normalized over their range (8-bit).
PRECISIONS = {"unorm8": (np.uint8, True), "half": (np.float16, False), "float": (np.float32, False)}
#: Samples of the check grid per table sample, along each variable.
CHECK_DENSITY = 4


@dataclass(frozen=True)
class BakedTable:
    """A baked function. ``stored``: the values as kept, shape (n_{k-1}, ...,
    n_0, channels): variable 0 along a row (texture x), 1 down the rows (y),
    2 across slices (z); ``domain``: each variable's (low, high), sampled at
    low + i (high - low) / (n - 1); 8-bit values decode as ``low_value +
    stored / 255 x (high_value - low_value)`` per channel (``value_range``);
    ``max_error``: the largest |function - lookup| over the check grid, per
    channel."""

    stored: np.ndarray
    domain: tuple
    precision: str
    value_range: np.ndarray  # (2, channels): decode range of 8-bit values (0..1 for float ones)
    max_error: np.ndarray

    @property
    def resolution(self) -> tuple[int, ...]:
        """Samples along each variable, variable 0 first."""
        return tuple(self.stored.shape[:-1][::-1])

    @property
    def values(self) -> np.ndarray:
        """The stored values decoded, float64, as a shader reads them."""
        data = self.stored.astype(np.float64)
        if PRECISIONS[self.precision][1]:
            low, high = self.value_range
            data = low + data / 255.0 * (high - low)
        return data

    def coordinates(self) -> np.ndarray:
        """Per variable the (scale, bias) that turns it into a texture coordinate: u = x scale + bias
        puts the domain's ends on the first and last texel centres. (k, 2)."""
        rows = []
        for (low, high), n in zip(self.domain, self.resolution):
            scale = (n - 1) / (n * (high - low))
            rows.append((scale, 0.5 / n - low * scale))
        return np.array(rows)

    def lookup(self, *variables) -> np.ndarray:
        """The table at points (one array a variable), interpolated linearly
        between samples as the GPU's filter does (clamped at the ends): (N, channels)."""
        return interpolate(self.values, self.domain, [np.asarray(v, np.float64).reshape(-1) for v in variables])


def bake_table(function, resolution, domain, precision: str = "unorm8") -> BakedTable:
    """Bake ``function`` (taking one array per variable, broadcast against
    each other, returning values or (..., channels)) at ``resolution``
    (samples per variable, 2 to 4096) over ``domain`` ((low, high) per
    variable), stored at ``precision`` (PRECISIONS), its maximum error
    measured against a grid CHECK_DENSITY times denser."""
    resolution = tuple(int(n) for n in np.atleast_1d(resolution))
    domain = tuple((float(a), float(b)) for a, b in domain)
    if not 1 <= len(resolution) <= 3 or len(domain) != len(resolution):
        raise ConfigError(f"a table has 1 to 3 variables, each with a resolution and a domain; got "
                          f"{len(resolution)} resolutions and {len(domain)} domains")
    if any(not 2 <= n <= 4096 for n in resolution) or any(not b > a for a, b in domain):
        raise ConfigError(f"resolutions {resolution} must be 2 to 4096 and domains {domain} increasing")
    if precision not in PRECISIONS:
        raise ConfigError(f"table precision {precision!r} is not one of {tuple(PRECISIONS)}")
    samples = _evaluate(function, [np.linspace(a, b, n) for (a, b), n in zip(domain, resolution)])
    dtype, normalized = PRECISIONS[precision]
    if normalized:
        flat = samples.reshape(-1, samples.shape[-1])
        low, high = flat.min(axis=0), flat.max(axis=0)
        high = np.where(high > low, high, low + 1.0)
        stored = np.rint((samples - low) / (high - low) * 255.0).astype(dtype)
        value_range = np.stack([low, high])
    else:
        stored = samples.astype(dtype)
        value_range = np.stack([np.zeros(samples.shape[-1]), np.ones(samples.shape[-1])])
    table = BakedTable(stored, domain, precision, value_range, np.zeros(samples.shape[-1]))
    check = [np.linspace(a, b, (n - 1) * CHECK_DENSITY + 1) for (a, b), n in zip(domain, resolution)]
    exact = _evaluate(function, check)
    found = table.lookup(*[g.reshape(-1) for g in _grid(check)]).reshape(exact.shape)
    error = np.abs(found - exact)
    return BakedTable(stored, domain, precision, value_range, error.reshape(-1, error.shape[-1]).max(axis=0))


def _grid(axes) -> list[np.ndarray]:
    """Each variable's values on the grid of ``axes``, shaped (n_{k-1}, ..., n_0): variable 0 fastest."""
    return np.meshgrid(*axes[::-1], indexing="ij")[::-1]


def _evaluate(function, axes) -> np.ndarray:
    """The function on the grid of ``axes`` (variable 0 fastest), as (n_{k-1}, ..., n_0, channels)."""
    values = np.asarray(function(*_grid(axes)), dtype=np.float64)
    shape = tuple(len(a) for a in axes[::-1])
    if values.shape == shape:
        values = values[..., None]
    if values.shape[:-1] != shape:
        raise ConfigError(f"the function gave values of shape {values.shape} on a grid of {shape}",
                          hint="return one value (or one row of channels) per point")
    return values


def interpolate(values: np.ndarray, domain, points) -> np.ndarray:
    """Linear interpolation of ``values`` ((n_{k-1}, ..., n_0, channels), end points
    at the domain's ends) at ``points`` (one array per variable), clamped."""
    k = len(points)
    shape = values.shape[:-1][::-1]  # n_0, n_1, ...
    lows, fractions = [], []
    for (a, b), n, x in zip(domain, shape, points):
        position = np.clip((x - a) / (b - a) * (n - 1), 0.0, n - 1)
        low = np.minimum(np.floor(position).astype(np.int64), n - 2)
        lows.append(low)
        fractions.append(position - low)
    result = np.zeros((len(points[0]), values.shape[-1]))
    for corner in range(1 << k):
        weight = np.ones(len(points[0]))
        index = []
        for axis in range(k):
            upper = (corner >> axis) & 1
            weight = weight * (fractions[axis] if upper else 1.0 - fractions[axis])
            index.append(lows[axis] + upper)
        result += weight[:, None] * values[tuple(index[::-1])]
    return result
