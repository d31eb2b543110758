"""Order-2 (9-coefficient) real spherical harmonics of environments, and
the irradiance they give (Ramamoorthi and Hanrahan 2001): the clamped
cosine is nearly band-limited, so nine coefficients of the radiance give
the irradiance at every normal within a few percent.

Radiance comes as cube-map faces (GL's order and orientation,
:mod:`demoengine.geometry.cubemap`), each texel weighted by the solid angle it
covers, so projections are exact sums over the texels.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .cubemap import face_directions

#: The clamped cosine's convolution weight per band l = 0, 1, 2 (irradiance = weight x radiance coefficient).
CLAMPED_COSINE_BANDS = (np.pi, 2.0 * np.pi / 3.0, np.pi / 4.0)
#: The band of each of the nine coefficients.
BAND = (0, 1, 1, 1, 2, 2, 2, 2, 2)
#: Each basis function's constant before its polynomial (1, y, z, x, xy, yz, 3z^2 - 1, xz, x^2 - y^2).
BASIS_CONSTANTS = np.array([0.282094791773878, 0.488602511902920, 0.488602511902920, 0.488602511902920,
                            1.092548430592079, 1.092548430592079, 0.315391565252520, 1.092548430592079,
                            0.546274215296040])


def sh9_basis(directions: np.ndarray) -> np.ndarray:
    """The nine real SH basis functions at unit ``directions`` (..., 3):
    shape (..., 9), ordered (l, m) = (0, 0), (1, -1), (1, 0), (1, 1), (2, -2) ... (2, 2)
    with y up's usual Cartesian forms (x, y, z as given)."""
    d = np.asarray(directions, dtype=np.float64)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    polynomials = np.stack([np.ones_like(x), y, z, x, x * y, y * z, 3.0 * z * z - 1.0, x * z, x * x - y * y], -1)
    return polynomials * BASIS_CONSTANTS


def texel_solid_angles(size: int) -> np.ndarray:
    """The solid angle each texel of a cube face of ``size`` texels covers (size, size); the
    same on all six faces, summing to 4 pi over them."""
    edges = np.linspace(-1.0, 1.0, int(size) + 1)
    x, y = np.meshgrid(edges, edges, indexing="ij")
    area = np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))  # the solid angle from the face centre to (x, y)
    return area[1:, 1:] - area[:-1, 1:] - area[1:, :-1] + area[:-1, :-1]


def project_sh9(faces: np.ndarray) -> np.ndarray:
    """The nine SH coefficients (9, C) of radiance given as cube faces (6, n, n, C)."""
    faces = np.asarray(faces, dtype=np.float64)
    if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2]:
        raise ConfigError(f"cube faces of shape {faces.shape} are not (6, n, n, channels)")
    n = faces.shape[1]
    weights = np.broadcast_to(texel_solid_angles(n), (6, n, n))
    basis = sh9_basis(face_directions(n)) * weights[..., None]  # (6, n, n, 9)
    return np.einsum("fijk,fijc->kc", basis, faces)


def irradiance_sh9(coefficients: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Irradiance (..., C) at unit ``normals`` from radiance coefficients (9, C):
    the clamped cosine's band weights times the coefficients, evaluated there."""
    weights = np.asarray(CLAMPED_COSINE_BANDS)[list(BAND)]
    return sh9_basis(normals) @ (weights[:, None] * np.asarray(coefficients, dtype=np.float64))


def irradiance_weights(coefficients: np.ndarray) -> np.ndarray:
    """(9, C) coefficients with the clamped cosine's band weights and the basis
    constants folded in, so a shader evaluates irradiance as one polynomial of
    the normal (render/environment.glsl's order: 1, y, z, x, xy, yz, 3z^2 - 1,
    xz, x^2 - y^2)."""
    weights = np.asarray(CLAMPED_COSINE_BANDS)[list(BAND)] * BASIS_CONSTANTS
    return weights[:, None] * np.asarray(coefficients, dtype=np.float64)
