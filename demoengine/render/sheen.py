"""The sheen lobe of KHR_materials_sheen (velvet, felt, the fuzz on
fabric): Estevez and Kulla's "Charlie" distribution with their fitted
visibility ("Production Friendly Microfacet Sheen BRDF", 2017), as the glTF
Sample Viewer evaluates them (``shaders/lib/sheen.glsl`` is the GPU's side),
and the table of the lobe's directional albedo E(n.v, roughness), which
dims the layers under the sheen (by 1 - max(sheen colour) E, the Sample
Viewer's albedo scaling) and weights the environment's light in it. The
table is integrated here, once per device, by quadrature over the
hemisphere (a 32 x 32 table in 0.3 s, within 0.1% of one 16 times finer).
Near grazing at low roughness the clamped visibility makes E exceed 1; the
table holds it at 1, as the Sample Viewer's (an 8-bit image) does."""

from __future__ import annotations

import numpy as np

from ..gpu import Device, SamplerState, Texture2D
from .tables import register_table

#: Columns (n.v) and rows (sheen roughness) of the albedo table, each from 0 to 1 inclusive.
SHEEN_TABLE_SIZE = 32
#: The smallest sheen roughness drawn: below it the distribution's peak at grazing half vectors is
#: narrower than a table or a float resolves (the shader clamps to it too).
MIN_SHEEN_ROUGHNESS = 0.07
#: Midpoint quadrature of the albedo integral: steps in cos(theta) of the light, and in its azimuth
#: over the half circle (the lobe is symmetric about the plane of n and v).
_COSINE_STEPS, _AZIMUTH_STEPS = 128, 64


def charlie_distribution(n_dot_h, roughness):
    """The Charlie distribution D(n.h) at sheen roughness (alpha = roughness^2)."""
    inverse = 1.0 / np.square(np.maximum(roughness, MIN_SHEEN_ROUGHNESS))
    sine_squared = np.maximum(1.0 - np.square(n_dot_h), 0.0)
    return (2.0 + inverse) * sine_squared ** (inverse * 0.5) / (2.0 * np.pi)


def _lambda_fit(x, alpha):
    """Estevez and Kulla's fit of the log of the shadowing's Lambda, interpolated in (1 - alpha)^2."""
    t = np.square(1.0 - alpha)
    a, b, c = 21.5473 + (25.3245 - 21.5473) * t, 3.82987 + (3.32435 - 3.82987) * t, 0.19823 + (0.16801 - 0.19823) * t
    d, e = -1.97760 + (-1.27393 + 1.97760) * t, -4.32054 + (-4.85967 + 4.32054) * t
    return a / (1.0 + b * np.power(x, c)) + d * x + e


def _lambda(cosine, alpha):
    cosine = np.abs(cosine)
    return np.where(cosine < 0.5, np.exp(_lambda_fit(cosine, alpha)),
                    np.exp(2.0 * _lambda_fit(0.5, alpha) - _lambda_fit(1.0 - cosine, alpha)))


def sheen_visibility(n_dot_l, n_dot_v, roughness):
    """The lobe's visibility V = G / (4 n.l n.v), clamped to [0, 1] as the Sample Viewer clamps it."""
    alpha = np.square(np.maximum(roughness, MIN_SHEEN_ROUGHNESS))
    denominator = (1.0 + _lambda(n_dot_v, alpha) + _lambda(n_dot_l, alpha)) * (4.0 * n_dot_v * n_dot_l)
    return np.clip(1.0 / np.maximum(denominator, 1e-12), 0.0, 1.0)


def sheen_albedo(n_dot_v, roughness) -> np.ndarray:
    """E: the share of light from every direction the lobe (of colour 1) reflects towards v, the
    integral of D V n.l over the hemisphere of l; ``n_dot_v`` an array, ``roughness`` a scalar."""
    n_dot_v = np.maximum(np.asarray(n_dot_v, np.float64), 1e-3)[..., None, None]
    mu = (np.arange(_COSINE_STEPS) + 0.5) / _COSINE_STEPS  # cos(theta) of l, midpoints
    phi = (np.arange(_AZIMUTH_STEPS) + 0.5) / _AZIMUTH_STEPS * np.pi
    sine = np.sqrt(1.0 - mu ** 2)[:, None]
    v_x = np.sqrt(1.0 - n_dot_v ** 2)
    # h = (l + v) / |l + v| with l = (sin cos phi, sin sin phi, mu), v = (v_x, 0, n.v)
    sum_x, sum_y, sum_z = sine * np.cos(phi) + v_x, sine * np.sin(phi), mu[:, None] + n_dot_v
    n_dot_h = sum_z / np.sqrt(sum_x ** 2 + sum_y ** 2 + sum_z ** 2)
    lobe = charlie_distribution(n_dot_h, roughness) * sheen_visibility(mu[:, None], n_dot_v, roughness)
    return 2.0 * (lobe * mu[:, None]).sum(axis=(-2, -1)) * (np.pi / _AZIMUTH_STEPS) / _COSINE_STEPS


def sheen_albedo_table(size: int = SHEEN_TABLE_SIZE) -> np.ndarray:
    """E by (n.v, roughness) as the shader samples it, at most 1: (size, size), rows roughness
    y / (size - 1), columns n.v = x / (size - 1)."""
    n_dot_v = np.arange(size) / (size - 1)
    return np.minimum(np.stack([sheen_albedo(n_dot_v, row / (size - 1)) for row in range(size)]), 1.0)


def sheen_table(device: Device) -> Texture2D:
    """The albedo table as a texture (r16f), sampled linearly and clamped."""
    table = Texture2D(device, (SHEEN_TABLE_SIZE, SHEEN_TABLE_SIZE), "r16f", label="sheen-albedo")
    table.set_sampling(SamplerState(mipmap=None, wrap="clamp"))
    table.write(sheen_albedo_table().astype(np.float32))
    return table


register_table("u_sheen_albedo", sheen_table)
