"""KHR_materials_sheen against independent references: the albedo table
against a Monte Carlo integration of the lobe written here from the glTF
Sample Viewer's formulas, a lit pane against those formulas, and the
furnace: a white sheen over a white diffuse under a uniform environment
reflects the environment, neither more nor less."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.render import AmbientOptions
from demoengine.render.sheen import MIN_SHEEN_ROUGHNESS, SHEEN_TABLE_SIZE, sheen_albedo_table
from demoengine.scene import Light, Material
from scenes import placed
from test_environment import constant_environment, sphere_scene
from test_transmission import frame
from test_second_of_a_kind import one_quad


def charlie(n_dot_h, roughness):
    """The Sample Viewer's D_Charlie."""
    alpha = roughness ** 2
    return (2.0 + 1.0 / alpha) * (1.0 - n_dot_h ** 2) ** (0.5 / alpha) / (2.0 * math.pi)


def visibility(n_dot_l, n_dot_v, roughness):
    """The Sample Viewer's V_Sheen (Estevez and Kulla's Lambda fit)."""
    alpha = roughness ** 2
    t = (1.0 - alpha) ** 2

    def fit(x):
        a, b, c = np.interp(t, [0, 1], [21.5473, 25.3245]), np.interp(t, [0, 1], [3.82987, 3.32435]), \
            np.interp(t, [0, 1], [0.19823, 0.16801])
        d, e = np.interp(t, [0, 1], [-1.97760, -1.27393]), np.interp(t, [0, 1], [-4.32054, -4.85967])
        return a / (1.0 + b * x ** c) + d * x + e

    def shadowing(cosine):
        return np.where(cosine < 0.5, np.exp(fit(cosine)), np.exp(2.0 * fit(0.5) - fit(1.0 - cosine)))
    return np.clip(1.0 / ((1.0 + shadowing(n_dot_v) + shadowing(n_dot_l)) * 4.0 * n_dot_v * n_dot_l), 0.0, 1.0)


def monte_carlo_albedo(n_dot_v: float, roughness: float, samples: int = 400_000) -> float:
    """E(n.v): the lobe's D V n.l over the hemisphere, by uniformly distributed random directions."""
    rng = np.random.default_rng(5)
    mu, phi = rng.random(samples), rng.random(samples) * 2.0 * math.pi
    light = np.stack([np.sqrt(1 - mu ** 2) * np.cos(phi), np.sqrt(1 - mu ** 2) * np.sin(phi), mu], axis=1)
    view = np.array([math.sqrt(1.0 - n_dot_v ** 2), 0.0, n_dot_v])
    half = light + view
    n_dot_h = half[:, 2] / np.linalg.norm(half, axis=1)
    return float((charlie(n_dot_h, roughness) * visibility(mu, n_dot_v, roughness) * mu).mean() * 2.0 * math.pi)


def test_the_sheen_albedo_table_is_the_lobes_integral():
    """The table's E at grid points against the Monte Carlo integral (within 1.5% plus 0.004 of
    sampling noise), held at most 1."""
    table = sheen_albedo_table()
    last = SHEEN_TABLE_SIZE - 1
    for row, column in ((last, last), (last, 8), (16, last), (16, 4), (6, 20), (24, 1)):
        roughness, n_dot_v = max(row / last, MIN_SHEEN_ROUGHNESS), max(column / last, 1e-3)
        reference = min(monte_carlo_albedo(n_dot_v, roughness), 1.0)
        assert table[row, column] == pytest.approx(reference, rel=1.5e-2, abs=4e-3), (row, column)
    assert table.max() <= 1.0


@pytest.mark.parametrize("angle,base", [(60.0, 1.0), (80.0, 0.0)])
def test_a_light_on_a_sheen_is_its_lobe_over_the_diffuse_it_dims(renderer, angle, base):
    """A directional light of 2 lux at 60 degrees onto a white diffuse pane (specular 0: no GGX lobe),
    and at 80 onto a black one (the lobe alone), with sheen colour (1, 0.6, 0.3) of roughness 0.5,
    seen head on: the centre is 2 n.l [c D(n.h) V(n.l, 1) + base (1 - max(c) E(1)) / pi], with D, V
    and E computed here."""
    colour, roughness = np.array([1.0, 0.6, 0.3]), 0.5
    material = Material("pbr", {"base_color": (base, base, base, 1.0), "metallic": 0.0, "specular": 0.0,
                                "sheen_color": tuple(colour), "sheen_roughness": roughness})
    scene, camera = one_quad(material)
    towards = np.array([math.sin(math.radians(angle)), 0.0, math.cos(math.radians(angle))])
    scene.add(placed("sun", tuple(np.array([0.0, 0.0, -2.0]) + 5.0 * towards), (0.0, 0.0, -2.0),
                     light=Light("directional", intensity=2.0)))
    image, _ = frame(renderer, scene, camera, (48, 48))
    centre = image[23:25, 23:25].mean(axis=(0, 1))
    n_dot_l = towards[2]
    half = (towards + [0, 0, 1]) / np.linalg.norm(towards + [0, 0, 1])
    lobe = charlie(half[2], roughness) * visibility(n_dot_l, 1.0, roughness)
    diffuse = base * (1.0 - colour.max() * monte_carlo_albedo(1.0, roughness)) / math.pi
    np.testing.assert_allclose(centre, 2.0 * n_dot_l * (colour * lobe + diffuse), rtol=2e-2)


def test_a_white_sheen_over_white_in_a_furnace_reflects_the_furnace(renderer):
    """Under a uniform environment of radiance 0.5, a white diffuse sphere (specular 0) with a sheen
    of colour (1, 0.5, 0) reflects 0.5 in red wherever it is seen (the sheen gives what it takes:
    1 - E of the diffuse plus E of the sheen), and in green 0.5 (1 - E/2), in blue 0.5 (1 - E), E
    the table's at each pixel's n.v."""
    from scenes import hdr_frame
    material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "specular": 0.0,
                                "sheen_color": (1.0, 0.5, 0.0), "sheen_roughness": 0.6})
    size = 64
    view = sphere_scene(material, environment=constant_environment((0.5, 0.5, 0.5)), msaa=0,
                        ambient=AmbientOptions())
    image = hdr_frame(renderer, view, (size, size))[..., :3].astype(np.float64)
    rows, columns = np.mgrid[0:size, 0:size]
    radius = np.hypot(rows + 0.5 - size / 2, columns + 0.5 - size / 2) / (size / 2 * (1 / 6) / np.tan(0.2))
    disc = radius < 0.8
    np.testing.assert_allclose(image[disc][:, 0], 0.5, rtol=2e-2)
    blue = image[disc][:, 2]
    assert 0.2 < blue.min() < blue.max() < 0.5  # the sheen's albedo grows towards the rim
    centre_albedo = monte_carlo_albedo(0.999, 0.6)
    np.testing.assert_allclose(image[31:33, 31:33, 1:].mean(axis=(0, 1)),
                               0.5 * np.array([1.0 - centre_albedo / 2, 1.0 - centre_albedo]), rtol=3e-2)
