"""KHR_materials_anisotropy against a NumPy evaluation of the glTF Sample
Viewer's anisotropic GGX: a white metal pane with a tangent along +X, lit
by one directional light, each sampled pixel's specular (the lobe times
the multiple-scattering compensation 1 / E) evaluated here from its own
view direction, with the anisotropy along the tangent and turned by its
rotation; and its round trip as the extension."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from demoengine import io
from demoengine.render.environment import BRDF_LUT_SIZE, BRDF_SAMPLES, split_sum_table
from demoengine.scene import Light, Material, Texture, TextureRef
from scenes import placed
from test_second_of_a_kind import one_quad
from test_transmission import frame, pixel_rays

SIZE = (48, 48)
ROUGHNESS, STRENGTH = 0.3, 0.8
TOWARDS_LIGHT = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])


def split_sum_albedo(n_dot_v: np.ndarray, roughness: float) -> np.ndarray:
    """A + B of the split-sum table, bilinear as the shader reads it."""
    table = split_sum_table(BRDF_LUT_SIZE, BRDF_SAMPLES).sum(axis=-1)
    x, y = n_dot_v * (BRDF_LUT_SIZE - 1), roughness * (BRDF_LUT_SIZE - 1)
    x0, y0 = np.minimum(x.astype(int), BRDF_LUT_SIZE - 2), min(int(y), BRDF_LUT_SIZE - 2)
    rows = table[y0] * (1 - (y - y0)) + table[y0 + 1] * (y - y0)
    return rows[x0] * (1 - (x - x0)) + rows[x0 + 1] * (x - x0)


def anisotropic_specular(rotation: float) -> np.ndarray:
    """The pane's radiance at every pixel (rows top first): E_lux n.l D V / E of the Sample Viewer's
    anisotropic GGX at alpha 0.09, stretched to mix(alpha, 1, strength^2) along the tangent turned by
    ``rotation``, seen from the lens camera at the origin (the pane at 2 m)."""
    v = -pixel_rays(SIZE)
    h = (v + TOWARDS_LIGHT) / np.linalg.norm(v + TOWARDS_LIGHT, axis=-1, keepdims=True)
    t = np.array([math.cos(rotation), math.sin(rotation), 0.0])
    b = np.cross([0.0, 0.0, 1.0], t)
    alpha_b = ROUGHNESS ** 2
    alpha_t = alpha_b + (1.0 - alpha_b) * STRENGTH ** 2
    a2 = alpha_t * alpha_b
    f = np.stack([alpha_b * (h @ t), alpha_t * (h @ b), a2 * h[..., 2]], axis=-1)
    d = a2 * (a2 / (f ** 2).sum(axis=-1)) ** 2 / math.pi
    n_dot_l, n_dot_v = TOWARDS_LIGHT[2], v[..., 2]
    along_v = np.stack([alpha_t * (v @ t), alpha_b * (v @ b), n_dot_v], axis=-1)
    along_l = np.array([alpha_t * (TOWARDS_LIGHT @ t), alpha_b * (TOWARDS_LIGHT @ b), n_dot_l])
    visibility = 0.5 / (n_dot_l * np.linalg.norm(along_v, axis=-1) + n_dot_v * np.linalg.norm(along_l))
    return 2.0 * n_dot_l * d * visibility / split_sum_albedo(n_dot_v, ROUGHNESS)


@pytest.mark.parametrize("rotation", [0.0, math.pi / 2])
def test_an_anisotropic_highlight_is_the_sample_viewers_lobe_at_every_pixel(renderer, rotation):
    """A light of 2 lux on white metal (F = 1) of roughness 0.3 and anisotropy 0.8 along the tangent
    (+X) and turned a quarter turn (along +Y): the drawn pane at 49 sampled pixels within 3% of
    NumPy's, and the highlight stretched along the direction (turned, it is another image)."""
    tangents = np.tile(np.float32([1.0, 0.0, 0.0, 1.0]), (4, 1))
    material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 1.0, "roughness": ROUGHNESS,
                                "anisotropy_strength": STRENGTH, "anisotropy_rotation": rotation})
    scene, camera = one_quad(material, TANGENT=tangents)
    scene.add(placed("sun", tuple(np.array([0.0, 0.0, -2.0]) + 5.0 * TOWARDS_LIGHT), (0.0, 0.0, -2.0),
                     light=Light("directional", intensity=2.0)))
    image, _ = frame(renderer, scene, camera, SIZE)
    expected = anisotropic_specular(rotation)
    rows, columns = np.meshgrid(np.arange(3, 46, 7), np.arange(3, 46, 7))
    np.testing.assert_allclose(image[rows, columns, 0], expected[rows, columns], rtol=3e-2,
                               atol=2e-3 * expected.max())
    other = anisotropic_specular(math.pi / 2 - rotation)
    assert np.abs(other - expected).max() > 0.3 * expected.max()  # the direction matters to the image


def test_the_environment_is_read_along_the_reflection_of_the_bent_normal(renderer):
    """Under an environment of radiance 1 + 0.8 x (the pane's normal is +Z, so its irradiance is that
    of radiance 1: only the specular's lookup direction r tells them apart), the pane's light less
    its light under radiance 1 is 0.8 s (A + B) r_x, s the prefiltered level's slope: so anisotropic
    over isotropic it is r_x of the reflection about the Sample Viewer's bent normal over r_x of the
    reflection about n, at each pixel of the middle row away from its centre (NumPy's, within 0.08);
    along the tangent the lookup turns about (the ratio near -1), across it hardly (near 1)."""
    from demoengine.geometry.cubemap import face_directions
    from demoengine.render import View
    from demoengine.scene import Environment
    from test_environment import constant_environment
    directions = face_directions(32)
    gradient = Environment(np.repeat(1.0 + 0.8 * directions[..., :1], 3, axis=-1).astype(np.float32), "gradient")
    tangents = np.tile(np.float32([1.0, 0.0, 0.0, 1.0]), (4, 1))
    row = SIZE[1] // 2

    def middle_row(environment, **anisotropy):
        material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 1.0, "roughness": ROUGHNESS,
                                    **anisotropy})
        scene, camera = one_quad(material, TANGENT=tangents)
        from demoengine.gpu import RenderTarget
        target = RenderTarget(renderer.device, SIZE, color=("rgba32f",), depth="depth24")
        try:
            renderer.render(View(scene, camera, msaa=0, environment=environment), target)
            return target.read()[row, :, 0].astype(np.float64)
        finally:
            target.release()
    flat = middle_row(constant_environment((1.0, 1.0, 1.0), size=32))
    isotropic = middle_row(gradient) - flat
    v = -pixel_rays(SIZE)[row]
    off_centre = np.abs(v[:, 0] / v[:, 2]) > 0.15
    for rotation, near in ((0.0, -1.0), (math.pi / 2, 1.0)):
        drawn = middle_row(gradient, anisotropy_strength=STRENGTH, anisotropy_rotation=rotation) - flat
        b = np.cross([0.0, 0.0, 1.0], [math.cos(rotation), math.sin(rotation), 0.0])
        bent = np.cross(np.cross(b, v), b)
        bend = (1.0 - STRENGTH * (1.0 - ROUGHNESS)) ** 4
        bent = bent * (1 - bend) + np.array([0.0, 0.0, 1.0]) * bend
        bent /= np.linalg.norm(bent, axis=1, keepdims=True)
        reflected_x = (2.0 * (bent * v).sum(axis=1, keepdims=True) * bent - v)[:, 0]
        expected = reflected_x / -v[:, 0]  # over the plain reflection's x, -v_x
        np.testing.assert_allclose((drawn / isotropic)[off_centre], expected[off_centre], atol=0.08)
        assert abs(float(np.median(expected[off_centre])) - near) < 0.3


def test_anisotropy_round_trips_as_its_extension(tmp_path):
    """Strength, rotation and the direction map (on a primitive with tangents: the validator asks
    anisotropic materials for a tangent space) are written as KHR_materials_anisotropy, read back as
    they were, and the Khronos validator accepts the file."""
    from khronos import khronos_reports
    from demoengine.geometry import primitives
    from demoengine.scene import Mesh, Node, Scene
    from scenes import primitive
    direction = TextureRef(Texture(np.full((2, 2, 4), (255, 128, 200, 255), np.uint8), colorspace="linear"))
    material = Material("pbr", {"anisotropy_strength": 0.6, "anisotropy_rotation": 1.2},
                        {"anisotropy_map": direction})
    path = tmp_path / "brushed.gltf"
    pane = primitive(primitives.plane(), material, tangents=True)  # the extension asks for a tangent space
    io.save(Scene([Node("pane", mesh=Mesh([pane]))]), path, embed=True)
    written = json.loads(path.read_text())["materials"][0]["extensions"]["KHR_materials_anisotropy"]
    assert written["anisotropyStrength"] == pytest.approx(0.6) and written["anisotropyRotation"] == pytest.approx(1.2)
    assert "anisotropyTexture" in written
    loaded = io.load(path).nodes[0].mesh.primitives[0].material
    assert loaded.params["anisotropy_rotation"] == pytest.approx(1.2) and set(loaded.textures) == {"anisotropy_map"}
    report, = khronos_reports([path])
    assert report["errors"] == 0, report
