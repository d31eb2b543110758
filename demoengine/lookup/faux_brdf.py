"""The faux BRDF of Time Machine's paint: a BRDF projected onto a 64 x 64
table indexed by (N.L, N.H), with the highlight's intensity factored out
(the shader multiplies the table's colour by floor + (1 - floor) (N.H)^s,
so a sharp lobe survives a small table; the floor keeps the division
finite where the highlight is gone), and the error of that projection
reported against the model it came from. The paint computes the model
itself (shaders/lib/lafortune.glsl) when it runs without the table: the
table's computed twin, for the benchmark and the check of its error.

The stand-in for measured automotive lacquer is a Lafortune model
(generalized cosine lobes, Lafortune et al. 1997) whose lobes differ by
channel, so the colour shifts with angle: a warm diffuse base, a broad
reddish forward lobe and a sharper bluish one. A lobe is
rho (Cxy (l_x v_x + l_y v_y) + Cz l_z v_z)^n in the surface's frame (N = z)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import distance_transform_edt

from ..errors import ConfigError
from .tables import BakedTable, bake_table

#: Lobes the shader's computed twin evaluates (shaders/lib/lafortune.glsl).
SHADER_LOBES = 2


@dataclass(frozen=True)
class LafortuneModel:
    """Diffuse albedo (3,) and lobes, each (rho (3,), Cxy (3,), Cz (3,), n (3,)): per channel."""

    diffuse: tuple
    lobes: tuple

    def evaluate(self, light: np.ndarray, view: np.ndarray) -> np.ndarray:
        """The BRDF for unit directions (N, 3) in the surface's frame (N = +z): (N, 3) per channel."""
        light, view = np.asarray(light, np.float64), np.asarray(view, np.float64)
        value = np.tile(np.asarray(self.diffuse, np.float64) / np.pi, (len(light), 1))
        across = (light[:, 0] * view[:, 0] + light[:, 1] * view[:, 1])[:, None]
        along = (light[:, 2] * view[:, 2])[:, None]
        for rho, cxy, cz, n in self.lobes:
            base = np.maximum(np.asarray(cxy) * across + np.asarray(cz) * along, 0.0)
            value += np.asarray(rho) * base ** np.asarray(n)
        return value

    def params(self) -> dict[str, tuple]:
        """The aging paint's parameters that make its shader compute this model (``brdf_diffuse``,
        ``lobe_<k>_rho``, ``_cxy``, ``_cz``, ``_exponent``; lobes it lacks have no reflectance)."""
        if len(self.lobes) > SHADER_LOBES:
            raise ConfigError(f"a Lafortune model of {len(self.lobes)} lobes: the paint's shader evaluates "
                              f"{SHADER_LOBES}", hint="merge or drop the weakest lobes")
        values = {"brdf_diffuse": _color(self.diffuse)}
        absent = ((0.0,) * 3, (-1.0,) * 3, (1.0,) * 3, (1.0,) * 3)
        for k, lobe in enumerate(tuple(self.lobes) + (absent,) * (SHADER_LOBES - len(self.lobes)), 1):
            for field, value in zip(("rho", "cxy", "cz", "exponent"), lobe):
                values[f"lobe_{k}_{field}"] = _color(value)
        return values


def lacquer() -> LafortuneModel:
    """A colour-shifting lacquer over a deep red-violet paint (the stand-in for a measured one)."""
    return LafortuneModel(diffuse=(0.28, 0.05, 0.1),
                          lobes=(((0.35, 0.12, 0.1), (-0.9, -0.88, -0.86), (0.9, 0.88, 0.86), (8.0, 10.0, 12.0)),
                                 ((0.6, 0.8, 1.6), (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), (40.0, 60.0, 90.0))))


@dataclass(frozen=True)
class FauxBRDF:
    """The baked table (``table``: (N.L, N.H) -> colour, 8-bit), the model
    it came from (``model``) and the intensity it was divided by: the
    reflected colour for a unit light is table(N.L, N.H) x (floor + (1 -
    floor) (N.H)^shininess). ``rms_error`` and
    ``max_error``: the reconstruction against the model (f N.L) over
    ``checked`` random pairs of directions, relative to the model's peak
    there (``peak``, the largest f N.L)."""

    table: BakedTable
    model: LafortuneModel
    shininess: float
    floor: float
    rms_error: float
    max_error: float
    peak: float
    checked: int

    def intensity(self, n_dot_h: np.ndarray) -> np.ndarray:
        """The factored-out intensity the shader computes per pixel."""
        return intensity(n_dot_h, self.shininess, self.floor)

    def reflect(self, light: np.ndarray, view: np.ndarray) -> np.ndarray:
        """What the shader computes for unit directions (N, 3) (N = +z): the table's colour times
        the intensity, (N, 3)."""
        half = _half(light, view)
        n_dot_l, n_dot_h = np.clip(light[:, 2], 0, 1), np.clip(half[:, 2], 0, 1)
        return self.table.lookup(n_dot_l, n_dot_h) * self.intensity(n_dot_h)[:, None]

    def params(self) -> dict[str, tuple | float]:
        """The aging paint's parameters for this BRDF: the table's decode and factored-out intensity
        (read with the table in its ``paint_brdf_map`` slot) and the model's (computed without it)."""
        return {"brdf_range": _color(self.table.value_range[1]), "brdf_shininess": self.shininess,
                "brdf_floor": self.floor, **self.model.params()}


def intensity(n_dot_h, shininess: float, floor: float):
    """floor + (1 - floor) (N.H)^shininess: the highlight's shape, computed per pixel."""
    return floor + (1.0 - floor) * np.asarray(n_dot_h, np.float64) ** shininess


def faux_brdf(model: LafortuneModel, size: int = 64, shininess: float = 60.0, floor: float = 0.05, *,
              azimuths: int = 32, checked: int = 50000, seed: int = 0) -> FauxBRDF:
    """Project ``model`` onto a ``size`` x ``size`` (N.L, N.H) table: each
    cell the mean over the light azimuths about the normal (isotropy) of
    f(l, v) (N.L) / intensity(N.H), v the mirror of l about the half vector
    (configurations where v falls below the surface are left out; cells no
    configuration reaches take their nearest neighbour's); then the
    reconstruction's error against the model at random directions."""
    if not 2 <= size <= 1024 or not shininess >= 0 or not 0 < floor <= 1:
        raise ConfigError(f"faux BRDF table of size {size}, shininess {shininess}, floor {floor}: "
                          "size 2-1024, shininess >= 0, floor in (0, 1]")

    def projected(n_dot_l, n_dot_h):
        shape = n_dot_l.shape
        a, b = n_dot_l.reshape(-1), n_dot_h.reshape(-1)
        total, count = np.zeros((len(a), 3)), np.zeros(len(a))
        half = np.stack([np.sqrt(np.maximum(1 - b * b, 0)), np.zeros_like(b), b], 1)
        for phi in (np.arange(azimuths) + 0.5) / azimuths * 2 * np.pi:
            light = np.stack([np.sqrt(np.maximum(1 - a * a, 0)) * np.cos(phi),
                              np.sqrt(np.maximum(1 - a * a, 0)) * np.sin(phi), a], 1)
            cosine = np.einsum("ij,ij->i", light, half)
            view = 2 * cosine[:, None] * half - light
            valid = (view[:, 2] > 0) & (cosine > 0)
            value = model.evaluate(light, view) * a[:, None] / intensity(b, shininess, floor)[:, None]
            total += np.where(valid[:, None], value, 0.0)
            count += valid
        mean = (total / np.maximum(count, 1)[:, None]).reshape(*shape, 3)
        # (N.L, N.H) pairs no directions make: the nearest pair that some do, so the filter
        # never blends a real cell with an empty one along the border.
        empty = (count == 0).reshape(shape)
        if empty.any() and not empty.all():
            _, nearest = distance_transform_edt(empty, return_indices=True)
            mean = mean[tuple(nearest)]
        return mean
    table = bake_table(projected, (size, size), ((0.0, 1.0), (0.0, 1.0)), "unorm8")
    rng = np.random.default_rng(seed)
    light, view = _hemisphere(rng, checked), _hemisphere(rng, checked)
    exact = model.evaluate(light, view) * light[:, 2:3]
    peak = float(exact.max())
    faux = FauxBRDF(table, model, float(shininess), float(floor), 0.0, 0.0, peak, checked)
    difference = faux.reflect(light, view) - exact
    return replace(faux, rms_error=float(np.sqrt(np.mean(difference ** 2)) / peak),
                   max_error=float(np.abs(difference).max() / peak))


def _color(value) -> tuple[float, float, float]:
    """A per-channel value as a colour parameter (a scalar for all three channels)."""
    return tuple(float(x) for x in np.broadcast_to(np.asarray(value, np.float64), (3,)))


def _half(light: np.ndarray, view: np.ndarray) -> np.ndarray:
    half = light + view
    return half / np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-12)


def _hemisphere(rng, count: int) -> np.ndarray:
    """Uniform directions over the upper hemisphere (N = +z)."""
    z = rng.random(count)
    phi = rng.random(count) * 2 * np.pi
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)
