"""KHR_materials_iridescence against a NumPy evaluation of the thin film's
Fresnel (Belcour and Barla's model as the glTF Sample Viewer writes it,
transcribed here): a black dielectric pane under a film, lit by one
directional light, each sampled pixel the film's Fresnel at its n.v times
the GGX lobe; films of two thicknesses, so the colour is the film's."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from demoengine import io
from demoengine.scene import Light, Material, Texture, TextureRef
from scenes import placed
from test_anisotropy import split_sum_albedo
from test_second_of_a_kind import one_quad
from test_transmission import frame, pixel_rays

SIZE = (40, 40)
ROUGHNESS = 0.4
TOWARDS_LIGHT = np.array([0.2, 0.1, 1.0]) / np.linalg.norm([0.2, 0.1, 1.0])
XYZ_TO_REC709 = np.array([[3.2404542, -1.5371385, -0.4985314], [-0.9692660, 1.8760108, 0.0415560],
                          [0.0556434, -0.2040259, 1.0572252]])


def schlick(f0, cosine):
    return f0 + (1.0 - f0) * (1.0 - cosine) ** 5


def sensitivity(path_difference, shift):
    """The XYZ colour matching functions' Fourier-space response (the Sample Viewer's fit), as Rec. 709."""
    phase = 2.0 * math.pi * path_difference * 1e-9
    value = np.array([5.4856e-13, 4.4201e-13, 5.2481e-13])
    position = np.array([1.6810e+06, 1.7953e+06, 2.2084e+06])
    variance = np.array([4.3278e+09, 9.3046e+09, 6.6121e+09])
    xyz = value * np.sqrt(2 * math.pi * variance) * np.cos(position * phase + shift) * np.exp(-phase ** 2 * variance)
    xyz[0] += 9.7470e-14 * math.sqrt(2 * math.pi * 4.5282e+09) * math.cos(2.2399e+06 * phase + shift[0]) \
        * math.exp(-4.5282e+09 * phase ** 2)
    return XYZ_TO_REC709 @ (xyz / 1.0685e-7)


def film(cos_view: float, thickness: float, film_ior: float = 1.3, base_f0=0.04) -> np.ndarray:
    """The Fresnel of a film in air over a base of F0 base_f0 (per channel; its ior from the F0),
    two orders."""
    ior = film_ior if thickness >= 0.03 else 1.0 + (film_ior - 1.0) * (3 - 2 * thickness / 0.03) * (thickness / 0.03) ** 2
    cos_inside = math.sqrt(1.0 - (1.0 - cos_view ** 2) / ior ** 2)
    r12 = schlick(((ior - 1) / (ior + 1)) ** 2, cos_view)
    root = np.sqrt(np.clip(np.broadcast_to(base_f0, (3,)), 0.0, 0.9999))
    base_ior = (1 + root) / (1 - root)
    r23 = schlick(((base_ior - ior) / (base_ior + ior)) ** 2, cos_inside)
    phi = math.pi + np.where(base_ior < ior, math.pi, 0.0)
    r123 = np.clip(r12 * r23, 1e-5, 0.9999)
    rs = (1 - r12) ** 2 * r23 / (1 - r123)
    reflected, cm = r12 + rs, rs - (1 - r12)
    for m in (1, 2):
        cm = cm * np.sqrt(r123)
        reflected = reflected + cm * 2 * sensitivity(m * 2 * ior * thickness * cos_inside, m * phi)
    return np.maximum(reflected, 0.0)


def filmed_pane(thickness: float, f0: np.ndarray, film_ior: float) -> np.ndarray:
    """Each pixel's radiance: 2 lux n.l x film(n.v) x D V (GGX, alpha 0.16) x 1 + f0 (1/E - 1)."""
    v = -pixel_rays(SIZE)
    h = (v + TOWARDS_LIGHT) / np.linalg.norm(v + TOWARDS_LIGHT, axis=-1, keepdims=True)
    a2 = ROUGHNESS ** 4
    n_dot_h, n_dot_v, n_dot_l = h[..., 2], v[..., 2], TOWARDS_LIGHT[2]
    d = a2 / (math.pi * (n_dot_h ** 2 * (a2 - 1) + 1) ** 2)
    visibility = 0.5 / (n_dot_l * np.sqrt(n_dot_v ** 2 * (1 - a2) + a2) + n_dot_v * np.sqrt(n_dot_l ** 2 * (1 - a2) + a2))
    energy = 1.0 + f0 * (1.0 / split_sum_albedo(n_dot_v, ROUGHNESS) - 1.0)[..., None]
    fresnel = np.stack([film(c, thickness, film_ior, f0) for c in n_dot_v.reshape(-1)]).reshape(*n_dot_v.shape, 3)
    return 2.0 * n_dot_l * (d * visibility)[..., None] * energy * fresnel


@pytest.mark.parametrize("thickness,metal,film_ior", [(250.0, None, 1.3), (550.0, None, 1.3),
                                                      (400.0, (0.9, 0.6, 0.2), 1.3), (300.0, None, 2.0)])
def test_a_films_highlight_has_the_films_fresnel_at_every_pixel(renderer, thickness, metal, film_ior):
    """A black dielectric pane (no diffuse), and a gold-coloured metal one (whose strong second
    interface brings in the second order), under a film of ior 1.3 (and of 2.0, denser than the base:
    its second interface shifts the phase by pi), iridescence 1, lit at 2 lux: 36
    sampled pixels' RGB within 3% of NumPy's film Fresnel times the lobe; the colour is the film's
    (coloured, and another at another thickness)."""
    base = (0.0, 0.0, 0.0) if metal is None else metal
    f0 = np.full(3, 0.04) if metal is None else np.array(metal)
    material = Material("pbr", {"base_color": (*base, 1.0), "metallic": 0.0 if metal is None else 1.0,
                                "roughness": ROUGHNESS, "iridescence": 1.0,
                                "iridescence_thickness_maximum": thickness, "iridescence_ior": film_ior})
    scene, camera = one_quad(material)
    scene.add(placed("sun", tuple(np.array([0.0, 0.0, -2.0]) + 5.0 * TOWARDS_LIGHT), (0.0, 0.0, -2.0),
                     light=Light("directional", intensity=2.0)))
    image, _ = frame(renderer, scene, camera, SIZE)
    expected = filmed_pane(thickness, f0, film_ior)
    rows, columns = np.meshgrid(np.arange(2, 40, 7), np.arange(2, 40, 7))
    np.testing.assert_allclose(image[rows, columns], expected[rows, columns], rtol=3e-2,
                               atol=2e-3 * expected.max())
    colour = film(1.0, thickness, film_ior, f0)
    assert np.ptp(colour) > 0.3 * colour.max()  # coloured, not grey
    other = film(1.0, thickness + 150.0, film_ior, f0)
    assert np.abs(colour / colour.sum() - other / other.sum()).max() > 0.05


def test_iridescence_round_trips_as_its_extension(tmp_path):
    """Factor, ior, thickness range and both maps are written as KHR_materials_iridescence, read back as
    they were, and the Khronos validator accepts the file."""
    from khronos import khronos_reports
    from demoengine.demos.content import mesh_node
    from demoengine.geometry import primitives
    from demoengine.scene import Scene
    maps = {name: TextureRef(Texture(np.full((2, 2, 4), 160, np.uint8), colorspace="linear"))
            for name in ("iridescence_map", "iridescence_thickness_map")}
    material = Material("pbr", {"iridescence": 0.8, "iridescence_ior": 1.4, "iridescence_thickness_minimum": 50.0,
                                "iridescence_thickness_maximum": 600.0}, maps)
    path = tmp_path / "bubble.gltf"
    io.save(Scene([mesh_node("bubble", primitives.box(), material)]), path, embed=True)
    written = json.loads(path.read_text())["materials"][0]["extensions"]["KHR_materials_iridescence"]
    assert written["iridescenceFactor"] == pytest.approx(0.8) and written["iridescenceIor"] == pytest.approx(1.4)
    assert written["iridescenceThicknessMinimum"] == pytest.approx(50.0)
    assert {"iridescenceTexture", "iridescenceThicknessTexture"} <= set(written)
    loaded = io.load(path).nodes[0].mesh.primitives[0].material
    assert loaded.params["iridescence_thickness_maximum"] == pytest.approx(600.0)
    assert set(loaded.textures) == set(maps)
    report, = khronos_reports([path])
    assert report["errors"] == 0, report
