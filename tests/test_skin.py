"""Dawn's skin against NumPy evaluations: the 2003 shader's blood and
specular blends at sampled pixels of a float target, the cube each term
reads, and every declared knob."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.geometry import primitives
from demoengine.render import View
from demoengine.demos.content import looking_at
from demoengine.scene import Camera, Environment, Material, Mesh, Node, Primitive, Scene, Texture
from demoengine.colorspace import srgb_decode
from demoengine.render.options import AmbientOptions
from demoengine.render.scattering import SCATTERING_TABLE_SIZE, scattering_table
from demoengine.scene import Light
from demoengine.surfaces import SKIN_2003, SKIN_OGRE, SKIN_PREINTEGRATED
from scenes import float_frame

SIZE = (64, 48)
EYE = np.array([0.0, 1.2, 2.2])


def constant_environment(value) -> Environment:
    return Environment(np.broadcast_to(np.float32(value), (6, 8, 8, 3)), "constant")


def skin_plane(material: Material, occlusion: bool = True, curvature: float | None = None) -> Node:
    """A 4 x 4 plane at y = 0 facing +Y, u along +X, v along +Z, tangent +X;
    _OCCLUSION 0.6 + 0.1 x (linear, so interpolation reproduces it); a
    constant _CURVATURE when given."""
    mesh = primitives.plane((4.0, 4.0), segments=1)
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords,
                  "TANGENT": np.tile(np.float32([1, 0, 0, 1]), (mesh.vertex_count, 1))}
    if occlusion:
        attributes["_OCCLUSION"] = (0.6 + 0.1 * mesh.positions[:, 0]).astype(np.float32)
    if curvature is not None:
        attributes["_CURVATURE"] = np.full(mesh.vertex_count, curvature, np.float32)
    return Node("skin", mesh=Mesh([Primitive(attributes, mesh.indices, material=material)]))


def plane_view(material: Material, environment, occlusion: bool = True, curvature: float | None = None) -> View:
    camera = looking_at("camera", EYE, (0.0, 0.0, -0.6), camera=Camera(fov_y=1.2, near=0.1, far=20.0))
    return View(Scene([skin_plane(material, occlusion, curvature), camera]), camera, environment=environment)


def render_float(device, view: View) -> np.ndarray:
    """The view's linear radiance in an rgba32f target at SIZE, top row first."""
    return float_frame(device, view, SIZE)


def plane_points(view: View) -> tuple[np.ndarray, np.ndarray]:
    """Each pixel centre's ray hit on the plane y = 0 (rows top first), and whether it hits within it."""
    camera = view.camera
    projection = camera.camera.projection_matrix(SIZE[0] / SIZE[1]).astype(np.float64)
    inverse = np.linalg.inv(projection @ np.linalg.inv(camera.world_matrix.astype(np.float64)))
    x = (np.arange(SIZE[0]) + 0.5) / SIZE[0] * 2 - 1
    y = 1 - (np.arange(SIZE[1]) + 0.5) / SIZE[1] * 2
    ndc = np.stack(np.broadcast_arrays(x[None, :], y[:, None], 1.0, 1.0), -1)
    far = ndc @ inverse.T
    direction = far[..., :3] / far[..., 3:] - EYE
    t = -EYE[1] / direction[..., 1]
    points = EYE + t[..., None] * direction
    # uv in [1/8, 7/8]: clear of the mips' clamped edges
    inside = (t > 0) & (np.abs(points[..., 0]) < 1.5) & (np.abs(points[..., 2]) < 1.5)
    return points, inside


def blood_terms(v_dot_n: np.ndarray, power: float) -> np.ndarray:
    c = np.clip(v_dot_n, 0, 1)
    return np.stack([c, 1 - c, c ** power, (1 - c) ** power], -1)


def transmission_map() -> np.ndarray:
    """Linear in u and v (so its bilinear samples and mips are the same function), float."""
    u, v = np.meshgrid(np.linspace(0, 1, 32), np.linspace(0, 1, 32))
    return np.stack([0.2 + 0.6 * u, 0.9 - 0.5 * v, 0.3 + 0.4 * v, 0.5 + 0.5 * u], -1).astype(np.float32)


def test_the_2003_skin_equals_a_numpy_evaluation_of_the_seed_formulas(device):
    """Under a constant environment L every cube reads L, so each pixel is
    occlusion * L * (mix(colour, blood, dot(T, terms)) + mix(front, side,
    dot(S, terms)) + pass_through), the terms from V.N: a NumPy evaluation of
    that at every pixel on the plane matches the GPU's float output within 1e-3."""
    light = np.array([0.5, 0.6, 0.7])
    params = {"color": (0.7, 0.5, 0.4), "blood_color": (0.8, 0.1, 0.05), "blood_transmission": (0.5, 1.0, 0.8, 1.5),
              "blood_power": 2.5, "front_specular": 0.3, "side_specular": 0.9, "specular_terms": (0.2, 0.0, 0.7, 0.4),
              "pass_through": 0.25, "occlusion_strength": 0.8, "normalization_cube": False}
    colour_map = np.tile(np.uint8([200, 180, 160, 128]), (4, 4, 1))
    bump_map = np.tile(np.uint8([128, 128, 255, 204]), (4, 4, 1))
    blood_map = np.tile(np.uint8([230, 200, 210, 255]), (4, 4, 1))
    material = Material("skin_2003", params, {
        "color_map": Texture(colour_map), "bump_map": Texture(bump_map, colorspace="linear"),
        "blood_color_map": Texture(blood_map), "blood_transmission_map": Texture(transmission_map(),
                                                                                 colorspace="linear")})
    view = plane_view(material, constant_environment(light))
    image = render_float(device, view)

    points, inside = plane_points(view)
    p = points[inside]
    v = EYE - p
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    terms = blood_terms(v[:, 1], params["blood_power"])
    u_coord, v_coord = p[:, 0] / 4 + 0.5, p[:, 2] / 4 + 0.5
    transmission = np.stack([0.2 + 0.6 * u_coord, 0.9 - 0.5 * v_coord, 0.3 + 0.4 * v_coord, 0.5 + 0.5 * u_coord], -1)
    amount = np.clip((transmission * params["blood_transmission"] * terms).sum(-1), 0, 1)[:, None]
    colour = np.array(params["color"]) * srgb_decode(colour_map[0, 0, :3] / 255)
    blood = np.array(params["blood_color"]) * srgb_decode(blood_map[0, 0, :3] / 255)
    diffuse = colour + (blood - colour) * amount
    front, side = params["front_specular"] * 128 / 255, params["side_specular"] * 204 / 255
    specular = front + (side - front) * np.clip(terms @ np.array(params["specular_terms"]), 0, 1)[:, None]
    occlusion = 1 + params["occlusion_strength"] * (0.6 + 0.1 * p[:, 0] - 1)
    expected = occlusion[:, None] * light * (diffuse + specular + params["pass_through"])
    assert inside.sum() > 1000
    np.testing.assert_allclose(image[inside], expected, atol=1e-3, rtol=0)
    # The blend is not flat: the blood amount spans a range over the plane.
    assert np.ptp(amount) > 0.3


A, B = 0.5, np.array([0.4, 0.2, -0.1])


def linear_environment(size: int = 32) -> Environment:
    """Radiance a + b.d: its irradiance / pi is a + (2/3) b.n exactly (SH-9
    holds bands 0 and 1), its mean over a cos^4 lobe about e is a + (5/6) b.e."""
    from demoengine.geometry.cubemap import face_directions
    radiance = A + face_directions(size) @ B
    return Environment(np.repeat(radiance[..., None], 3, -1).astype(np.float32), "linear")


def only(**terms) -> dict:
    """Skin parameters that leave one term of the sum lit."""
    params = {"color": (0.0, 0.0, 0.0), "blood_transmission": (0.0, 0.0, 0.0, 0.0), "front_specular": 0.0,
              "side_specular": 0.0, "pass_through": 0.0, "occlusion_strength": 0.0, "normalization_cube": False}
    params.update(terms)
    return params


def plane_directions(view: View, tilt=None):
    """Per plane pixel: the eye ray (eye to point) and the shading normal (the bump's, when given)."""
    points, inside = plane_points(view)
    eye_ray = points[inside] - EYE
    eye_ray /= np.linalg.norm(eye_ray, axis=-1, keepdims=True)
    normal = np.array([0.0, 1.0, 0.0])
    if tilt is not None:  # tangent +X, bitangent cross(n, t) = -Z
        normal = tilt[0] * np.array([1.0, 0, 0]) + tilt[1] * np.array([0, 0, -1.0]) + tilt[2] * normal
        normal /= np.linalg.norm(normal)
    return inside, eye_ray, np.broadcast_to(normal, eye_ray.shape)


def test_each_cube_is_read_by_the_seeds_vector(device):
    """Diffuse light by the bumped normal, specular by the eye ray reflected
    about it, pass-through by the eye ray itself: with radiance linear in the
    direction each is a known function of its vector, and the others' would differ."""
    environment = linear_environment()
    bump = np.uint8([191, 96, 224, 255])  # leans the normal to +X and +Z
    tilt = bump[:3] / 255 * 2 - 1
    textures = {"bump_map": Texture(np.tile(bump, (4, 4, 1)), colorspace="linear")}

    diffuse = Material("skin_2003", only(color=(1.0, 1.0, 1.0)), textures)
    view = plane_view(diffuse, environment, occlusion=False)
    inside, eye_ray, normal = plane_directions(view, tilt)
    image = render_float(device, view)[inside]
    np.testing.assert_allclose(image[:, 0], A + 2 / 3 * normal @ B, rtol=0.01)
    assert abs((A + 2 / 3 * B[1]) - image[:, 0].mean()) > 0.03  # the unbumped normal's would differ
    flat = Material("skin_2003", only(color=(1.0, 1.0, 1.0), bump_scale=0.0), textures)
    image = render_float(device, plane_view(flat, environment, occlusion=False))[inside]
    np.testing.assert_allclose(image[:, 0], A + 2 / 3 * B[1], rtol=0.01)  # bump_scale 0: the plane's normal

    specular = Material("skin_2003", only(front_specular=1.0, side_specular=1.0, specular_roughness=0.0), textures)
    image = render_float(device, plane_view(specular, environment, occlusion=False))[inside]
    reflected = eye_ray - 2 * (eye_ray * normal).sum(-1, keepdims=True) * normal
    np.testing.assert_allclose(image[:, 0], A + reflected @ B, rtol=0.02)
    rough = Material("skin_2003", only(front_specular=1.0, side_specular=1.0, specular_roughness=1.0), textures)
    blurred = render_float(device, plane_view(rough, environment, occlusion=False))[inside]
    assert np.ptp(blurred[:, 0]) < 0.8 * np.ptp(image[:, 0])  # a rougher level of the cube: a flatter lobe

    passing = Material("skin_2003", only(pass_through=1.0), textures)
    image = render_float(device, plane_view(passing, environment, occlusion=False))[inside]
    np.testing.assert_allclose(image[:, 0], A + 5 / 6 * eye_ray @ B, rtol=0.02)
    assert np.abs(image[:, 0] - (A + 5 / 6 * reflected @ B)).max() > 0.05


def test_the_normalization_cube_stands_in_for_normalize(device):
    """The seed normalized the eye vector through a cube map: the result is
    within the cube's 8-bit precision of arithmetic, and not the same image."""
    material = Material("skin_2003", {"normalization_cube": True})
    cubed = render_float(device, plane_view(material, linear_environment()))
    material.params["normalization_cube"] = False
    exact = render_float(device, plane_view(material, linear_environment()))
    difference = np.abs(cubed - exact).max()
    assert 1e-5 < difference < 2e-2


def test_without_an_environment_the_hemisphere_and_the_lights_light_the_skin(device):
    """No environment: the cubes' light is the ambient hemisphere (sky above,
    ground below, blended by the vector's y); a directional light straight
    down adds colour / pi times its illuminance, unoccluded."""
    sky, ground, illuminance = np.array([0.2, 0.3, 0.4]), np.array([0.05, 0.0, 0.1]), 2.0
    colour = np.array([0.6, 0.5, 0.4])
    material = Material("skin_2003", only(color=tuple(colour), pass_through=0.5, occlusion_strength=1.0))
    view = plane_view(material, None)
    view.ambient = AmbientOptions(tuple(sky), tuple(ground))
    inside, eye_ray, _ = plane_directions(view)
    occlusion = 0.6 + 0.1 * plane_points(view)[0][inside][:, 0]
    hemisphere = ground + (sky - ground) * (eye_ray[:, 1:2] * 0.5 + 0.5)
    unlit = occlusion[:, None] * (sky * colour + 0.5 * hemisphere)
    np.testing.assert_allclose(render_float(device, view)[inside], unlit, atol=1e-3)
    sun = looking_at("sun", (0.0, 5.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                     light=Light("directional", intensity=illuminance))
    view.scene.add(sun)
    np.testing.assert_allclose(render_float(device, view)[inside], unlit + colour * illuminance / np.pi, atol=1e-3)


@pytest.mark.parametrize("surface", [SKIN_2003, SKIN_PREINTEGRATED, SKIN_OGRE], ids=lambda s: s.name)
def test_the_declaration_names_every_knob_the_shader_reads(surface):
    """Every declared parameter and slot is read by the shading code (a knob
    the shader ignored would be a declaration that lies); displacement by the
    tessellated surface's evaluation stage."""
    from importlib.resources import files
    code = (files("demoengine") / "shaders" / surface.shader).read_text()
    code += (files("demoengine") / "shaders" / "render" / "normal_map.glsl").read_text()
    code += (files("demoengine") / "shaders" / "subdivision" / "evaluation.glsl").read_text()
    for name in [p.name for p in surface.params] + [t.name for t in surface.textures]:
        assert f"u_{name}" in code, name


# -- pre-integrated skin ------------------------------------------------------------------------

#: d'Eon and Luebke's six-Gaussian fit of skin (GPU Gems 3, ch. 14): variance (mm^2), RGB weights.
VARIANCES = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
WEIGHTS = np.array([[0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.0],
                    [0.113, 0.007, 0.007], [0.358, 0.004, 0.0], [0.078, 0.0, 0.0]])


def profile(d: np.ndarray) -> np.ndarray:
    """R(d) per colour channel, d in mm: (..., 3)."""
    gaussians = np.exp(-d[..., None] ** 2 / (2 * VARIANCES)) / (2 * np.pi * VARIANCES)
    return gaussians @ WEIGHTS


def ring_scattering(n_dot_l: float, curvature: float, samples: int = 40_001) -> np.ndarray:
    """Penner's integral by the trapezoid rule over the whole ring (or, for
    wide rings, as far as the profile reaches, 8 standard deviations)."""
    radius = 1 / max(curvature, 1e-6)
    reach = np.pi if radius < 8 * 2.7221 / 2 else 2 * np.arcsin(8 * 2.7221 / (2 * radius))
    x = np.linspace(-reach, reach, samples)
    weight = profile(2 * radius * np.sin(np.abs(x) / 2))
    lit = np.maximum(np.cos(np.arccos(n_dot_l) + x), 0)[:, None] * weight
    return np.trapezoid(lit, x, axis=0) / np.trapezoid(weight, x, axis=0)


def test_the_scattering_table_is_the_profile_integrated_over_a_ring(device):
    """Every tenth texel of the GPU's table against the NumPy integration, within 1%
    (and 1e-3 of the table's unit scale where the light is nearly gone)."""
    table = scattering_table(device)
    try:
        values = table.read()[..., :3].astype(np.float64)
    finally:
        table.release()
    width, height = SCATTERING_TABLE_SIZE
    for row in range(0, height, 7):
        curvature = (row / (height - 1)) ** 2  # 1/mm
        for column in range(0, width, 9):
            n_dot_l = column / (width - 1) * 2 - 1
            np.testing.assert_allclose(values[row, column], ring_scattering(n_dot_l, curvature), rtol=0.01,
                                       atol=1e-3, err_msg=f"n.l {n_dot_l:.3f}, curvature {curvature:.3f}/mm")
    # Flat skin is Lambert; at a 1 mm radius red reaches a third of the way round the dark side.
    np.testing.assert_allclose(values[0, :, 0], np.maximum(np.linspace(-1, 1, width), 0), atol=2e-3)
    assert values[-1, width // 3, 0] > 0.01 > values[-1, width // 3, 2]


def sphere_band_factors(curvature: float) -> np.ndarray:
    """k1 per channel: the profile on a sphere of radius 1 / curvature, its
    first Legendre coefficient over its mass (SciPy quadrature in mu)."""
    from scipy.integrate import quad
    radius = 1 / curvature
    factors = []
    for channel in range(3):
        def kernel(mu, power):
            return profile(np.array(radius * np.sqrt(2 * (1 - mu))))[channel] * mu ** power
        mass = quad(kernel, -1, 1, args=(0,), points=[1 - 1e-4, 1 - 1e-2], limit=200)[0]
        first = quad(kernel, -1, 1, args=(1,), points=[1 - 1e-4, 1 - 1e-2], limit=200)[0]
        factors.append(first / mass)
    return np.array(factors)


def test_the_environment_reaches_pre_integrated_skin_through_scattered_bands(device):
    """Radiance a + b.d: a Lambertian plane reflects a + (2/3) b.n; skin of
    curvature k reflects a + (2/3) k1(k) b.n, k1 the profile's first
    Legendre coefficient on a sphere of radius 1/k (SciPy), occlusion scaling it."""
    curvature_mm = 0.25
    material = Material("skin_preintegrated", {"color": (1.0, 1.0, 1.0), "specular": 0.0,
                                               "occlusion_strength": 0.5})
    view = plane_view(material, linear_environment(), curvature=curvature_mm * 1000)  # 1/m
    inside, _, _ = plane_directions(view)
    occlusion = 1 + 0.5 * (0.6 + 0.1 * plane_points(view)[0][inside][:, 0] - 1)
    image = render_float(device, view)[inside]
    k1 = sphere_band_factors(curvature_mm)
    assert k1[0] < k1[1] < k1[2] < 1  # red scatters furthest, and so blurs the light most
    np.testing.assert_allclose(image, occlusion[:, None] * (A + 2 / 3 * B[1] * k1), rtol=0.01)


def lit_sphere(material: Material, radius: float, curvature: float | None) -> View:
    """A sphere lit from +X by 10 lux, seen from +Z, with no ambient light."""
    mesh = primitives.uv_sphere(radius, 192, 96)
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords}
    if curvature is not None:
        attributes["_CURVATURE"] = np.full(mesh.vertex_count, curvature, np.float32)
    sphere = Node("sphere", mesh=Mesh([Primitive(attributes, mesh.indices, material=material)]))
    camera = looking_at("camera", (0.0, 0.0, 40 * radius), (0.0, 0.0, 0.0),
                        camera=Camera(fov_y=0.06, near=radius, far=80 * radius))
    sun = looking_at("sun", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=10.0))
    view = View(Scene([sphere, camera, sun]), camera)
    view.ambient = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    view.shadows.enabled = False
    return view


def equator_normals_dot_light(view: View, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The middle row's pixels on the sphere, and n.l there (n from the ray's hit on the exact sphere)."""
    camera = view.camera
    projection = camera.camera.projection_matrix(SIZE[0] / SIZE[1]).astype(np.float64)
    inverse = np.linalg.inv(projection @ np.linalg.inv(camera.world_matrix.astype(np.float64)))
    eye = camera.world_matrix[:3, 3].astype(np.float64)
    row = SIZE[1] // 2
    y = 1 - (row + 0.5) / SIZE[1] * 2
    x = (np.arange(SIZE[0]) + 0.5) / SIZE[0] * 2 - 1
    far = np.stack(np.broadcast_arrays(x, y, 1.0, 1.0), -1) @ inverse.T
    direction = far[:, :3] / far[:, 3:] - eye
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    b = direction @ eye
    disc = b * b - (eye @ eye - radius ** 2)
    hit = disc > 0.02 * radius ** 2  # clear of the silhouette
    t = -b[hit] - np.sqrt(disc[hit])
    normals = (eye + t[:, None] * direction[hit]) / radius
    return np.flatnonzero(hit), normals[:, 0]


def test_a_lit_sphere_bleeds_red_into_the_terminator_as_the_table_predicts(device):
    """Skin of radius 3 mm (an ear's rim) lit from the side: across the terminator each
    pixel is albedo / pi * E * D(n.l, 1/r), D the NumPy ring integral, so
    red minus green follows the table's prediction, and red reaches past
    n.l = 0 where Lambert is black. At curvature_scale 0 it is Lambert."""
    radius = 0.003
    albedo = np.array([0.8, 0.8, 0.8])
    material = Material("skin_preintegrated", {"color": tuple(albedo), "specular": 0.0})
    view = lit_sphere(material, radius, 1 / radius)
    columns, n_dot_l = equator_normals_dot_light(view, radius)
    row = render_float(device, view)[SIZE[1] // 2, columns]
    predicted = np.array([ring_scattering(c, 1 / (radius * 1000)) for c in n_dot_l]) * albedo / np.pi * 10.0
    band = np.abs(n_dot_l) < 0.35
    assert band.sum() >= 6
    red_minus_green = row[band, 0] - row[band, 1]
    np.testing.assert_allclose(red_minus_green, predicted[band, 0] - predicted[band, 1], atol=5e-4)
    np.testing.assert_allclose(row[band], predicted[band], rtol=0.01, atol=5e-4)
    assert red_minus_green.max() > 0.02
    dark = n_dot_l < -0.05
    assert row[dark & (n_dot_l > -0.2), 0].min() > 0.01  # light past the terminator, red first

    estimated = render_float(device, lit_sphere(material, radius, None))[SIZE[1] // 2, columns]
    np.testing.assert_allclose(estimated[band], row[band], atol=1e-3)  # curvature from the pixel's derivatives

    material.params["curvature_scale"] = 0.0
    lambert = render_float(device, view)[SIZE[1] // 2, columns]
    np.testing.assert_allclose(lambert, np.maximum(n_dot_l, 0)[:, None] * albedo / np.pi * 10.0, atol=2e-3)


def test_a_scene_in_millimetres_scatters_like_one_in_metres(device):
    material = Material("skin_preintegrated", {"specular": 0.0})
    metres = render_float(device, lit_sphere(material, 0.008, 1 / 0.008))
    in_mm = Material("skin_preintegrated", {"specular": 0.0, "millimetres_per_unit": 1.0})
    millimetres = render_float(device, lit_sphere(in_mm, 8.0, 1 / 8.0))
    np.testing.assert_allclose(millimetres, metres, atol=2e-3)
    assert np.abs(render_float(device, lit_sphere(in_mm, 8.0, 1 / 0.008)) - metres).max() > 0.02


def ggx_reflection(n, l, v, roughness: float, f0: float) -> np.ndarray:
    """The GGX lobe with height-correlated Smith visibility and Schlick's
    Fresnel (grazing reflectance min(50 f0, 1)), times n.l: per row of n, v."""
    alpha = roughness ** 2
    h = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
    n_h, n_v, n_l = (n * h).sum(-1), np.maximum((n * v).sum(-1), 1e-4), (n * l).sum(-1)
    distribution = alpha ** 2 / (np.pi * (n_h ** 2 * (alpha ** 2 - 1) + 1) ** 2)
    visibility = 0.5 / (n_l * np.sqrt(n_v ** 2 * (1 - alpha ** 2) + alpha ** 2)
                        + n_v * np.sqrt(n_l ** 2 * (1 - alpha ** 2) + alpha ** 2))
    fresnel = f0 + (min(50 * f0, 1) - f0) * (1 - (l * h).sum(-1)) ** 5
    return np.where(n_l > 0, fresnel * distribution * visibility * n_l, 0.0)


def test_each_channel_sees_the_normal_map_blurred_by_its_own_amount_and_the_lobe_the_sharp_one(device):
    """A tilted normal map under a light, curvature 0 (the table's Lambert
    row): channel c is colour_c / pi * E * n_c.l with n_c = normalize(mix(mapped,
    geometric, blur_c)); the specular lobe (NumPy GGX) reads the mapped normal."""
    illuminance, towards_light = 4.0, np.array([-0.45, 0.8, 0.4]) / np.linalg.norm([-0.45, 0.8, 0.4])
    sun = looking_at("sun", 5 * towards_light, (0.0, 0.0, 0.0), light=Light("directional", intensity=illuminance))
    texel = np.uint8([64, 150, 220, 255])
    textures = {"normal_map": Texture(np.tile(texel, (4, 4, 1)), colorspace="linear"),
                "color_map": Texture(np.tile(np.uint8([250, 230, 210, 255]), (4, 4, 1)))}
    blur, scale = np.array([1.0, 0.5, 0.0]), 0.7
    tangent_normal = texel[:3] / 255 * 2 - 1
    tangent_normal[:2] *= scale
    mapped = tangent_normal[0] * np.array([1.0, 0, 0]) + tangent_normal[1] * np.array([0, 0, -1.0]) \
        + tangent_normal[2] * np.array([0, 1.0, 0])
    mapped /= np.linalg.norm(mapped)
    colour = np.array([0.9, 0.8, 0.7]) * srgb_decode(np.array([250, 230, 210]) / 255)

    def render(params):
        material = Material("skin_preintegrated", {"curvature_scale": 0.0, "normal_blur": tuple(blur),
                                                   "normal_scale": scale, **params}, textures)
        view = plane_view(material, None, occlusion=False, curvature=0.0)
        view.ambient = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        view.scene.add(sun)
        view.shadows.enabled = False
        inside, eye_ray, _ = plane_directions(view)
        return render_float(device, view)[inside], -eye_ray

    image, _ = render({"color": (0.9, 0.8, 0.7), "specular": 0.0})
    for c in range(3):
        n_c = mapped + (np.array([0, 1.0, 0]) - mapped) * blur[c]
        n_c /= np.linalg.norm(n_c)
        np.testing.assert_allclose(image[:, c], colour[c] / np.pi * illuminance * max(n_c @ towards_light, 0),
                                   rtol=0.01)
    for roughness in (0.3, 0.7):
        image, v = render({"color": (0.0, 0.0, 0.0), "specular": 0.04, "roughness": roughness})
        lobe = ggx_reflection(mapped[None], towards_light[None], v, roughness, 0.04) * illuminance
        np.testing.assert_allclose(image[:, 0], lobe, rtol=0.01, atol=2e-4)
        assert lobe.max() > 10 * 2e-4


def test_vertex_curvature_is_one_over_the_radius_on_a_sphere_and_zero_on_a_plane():
    from demoengine.geometry.curvature import vertex_curvature
    sphere = primitives.uv_sphere(0.25, 48, 24)
    curvature = vertex_curvature(sphere.positions, sphere.normals, sphere.indices)
    used = np.zeros(sphere.vertex_count, bool)
    used[sphere.indices.ravel()] = True
    np.testing.assert_allclose(curvature[used], 4.0, rtol=1e-4)
    assert np.all(curvature[~used] == 0)  # on no edge
    plane = primitives.plane((2.0, 2.0), segments=4)
    np.testing.assert_allclose(vertex_curvature(plane.positions, plane.normals, plane.indices), 0.0, atol=1e-7)
    cylinder = primitives.cylinder(0.5, 1.0, 64)  # bends one way only: between 0 and 1/r
    side = np.abs(cylinder.normals[:, 1]) < 0.5
    values = vertex_curvature(cylinder.positions, cylinder.normals, cylinder.indices)[side]
    assert np.all((values > 0.1) & (values < 2.0))


# -- the Ogre's skin ----------------------------------------------------------------------------

def test_the_ogre_skin_bumps_as_blinn_did_and_its_maps_count(device):
    """A plane (tangent +X, so binormal -Z) under a directional light: with
    a bump map of constant (bx, by), each pixel is colour / pi * E * max(n'.l, 0)
    plus the normalized Blinn-Phong lobe about n' = normalize(n + s (bx t + by b)),
    evaluated in NumPy; the specular map scales the lobe and _OCCLUSION the
    ambient light."""
    illuminance, towards_light = 3.0, np.array([0.5, 0.8, -0.3]) / np.linalg.norm([0.5, 0.8, -0.3])
    sun = looking_at("sun", 5 * towards_light, (0.0, 0.0, 0.0), light=Light("directional", intensity=illuminance))
    texel = np.uint8([190, 96, 0, 255])
    bump = texel[:2] / 255 * 2 - 1
    colour, specular, shininess, scale = np.array([0.5, 0.4, 0.3]), np.array([0.2, 0.2, 0.2]), 16.0, 0.8
    spec_texel = np.uint8([128, 255, 64, 255])

    def render(params, textures, ambient=(0.0, 0.0, 0.0), occlusion=False):
        material = Material("skin_ogre", params, textures)
        view = plane_view(material, None, occlusion=occlusion)
        view.ambient = AmbientOptions(ambient, ambient)
        view.scene.add(sun)
        view.shadows.enabled = False
        inside, eye_ray, _ = plane_directions(view)
        return render_float(device, view)[inside], -eye_ray, inside, view

    maps = {"bump_map": Texture(np.tile(texel, (4, 4, 1)), colorspace="linear"),
            "specular_map": Texture(np.tile(spec_texel, (4, 4, 1)), colorspace="linear")}
    params = {"color": tuple(colour), "specular": tuple(specular), "shininess": shininess, "bump_scale": scale}
    image, v, _, _ = render(params, maps)
    n = np.array([0.0, 1.0, 0.0]) + scale * (bump[0] * np.array([1.0, 0, 0]) + bump[1] * np.array([0, 0, -1.0]))
    n /= np.linalg.norm(n)
    h = towards_light + v
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    lobe = (shininess + 8) / (8 * np.pi) * np.maximum(h @ n, 0) ** shininess
    spec = specular * spec_texel[:3] / 255
    expected = (colour / np.pi + spec * lobe[:, None]) * illuminance * max(n @ towards_light, 0)
    np.testing.assert_allclose(image, expected, rtol=0.01, atol=1e-4)
    flat, _, _, _ = render(dict(params, bump_scale=0.0), maps)
    assert np.abs(flat - image).max() > 0.05  # the bump moved the light

    ambient, _, inside, view = render(dict(params, specular=(0.0, 0.0, 0.0)), {}, ambient=(0.4, 0.4, 0.4),
                                      occlusion=True)
    occlusion = 0.6 + 0.1 * plane_points(view)[0][inside][:, 0]
    direct = colour / np.pi * illuminance * towards_light[1]
    np.testing.assert_allclose(ambient, occlusion[:, None] * 0.4 * colour + direct, rtol=0.01)
