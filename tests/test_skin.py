"""Dawn's skin against NumPy evaluations: the 2003 shader's blood and
specular blends at sampled pixels of a float target, the cube each term
reads, and every declared knob."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.geometry import primitives
from demoengine.gpu import RenderTarget
from demoengine.render import Renderer, View
from demoengine.demos.content import looking_at
from demoengine.scene import Camera, Environment, Material, Mesh, Node, Primitive, Scene, Texture
from demoengine.surfaces import SKIN_2003

SIZE = (64, 48)
EYE = np.array([0.0, 1.2, 2.2])


def constant_environment(value) -> Environment:
    return Environment(np.broadcast_to(np.float32(value), (6, 8, 8, 3)), "constant")


def skin_plane(material: Material, occlusion: bool = True) -> Node:
    """A 4 x 4 plane at y = 0 facing +Y, u along +X, v along +Z, tangent +X;
    _OCCLUSION 0.6 + 0.1 x (linear, so interpolation reproduces it)."""
    mesh = primitives.plane((4.0, 4.0), segments=1)
    attributes = {"POSITION": mesh.positions, "NORMAL": mesh.normals, "TEXCOORD_0": mesh.texcoords,
                  "TANGENT": np.tile(np.float32([1, 0, 0, 1]), (mesh.vertex_count, 1))}
    if occlusion:
        attributes["_OCCLUSION"] = (0.6 + 0.1 * mesh.positions[:, 0]).astype(np.float32)
    return Node("skin", mesh=Mesh([Primitive(attributes, mesh.indices, material=material)]))


def plane_view(material: Material, environment, occlusion: bool = True) -> View:
    camera = looking_at("camera", EYE, (0.0, 0.0, -0.6), camera=Camera(fov_y=1.2, near=0.1, far=20.0))
    return View(Scene([skin_plane(material, occlusion), camera]), camera, environment=environment)


def render_float(device, view: View) -> np.ndarray:
    """The view's linear radiance in an rgba32f target, top row first."""
    renderer = Renderer(device)
    target = RenderTarget(device, SIZE, color=("rgba32f",), depth="depth24")
    try:
        frame = renderer.prepare(view, SIZE)
        renderer.draw_scene(frame, target)
        return target.read()[..., :3].astype(np.float64)
    finally:
        target.release()
        renderer.release()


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

    from demoengine.colorspace import srgb_decode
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
    from demoengine.gpu.cubemap import face_directions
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
    from demoengine.render.options import AmbientOptions
    from demoengine.scene import Light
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


def test_the_declaration_names_every_knob_the_shader_reads():
    """Every declared parameter and slot is read by the shading code (a knob
    the shader ignored would be a declaration that lies)."""
    from importlib.resources import files
    code = (files("demoengine") / "shaders" / SKIN_2003.shader).read_text()
    for name in [p.name for p in SKIN_2003.params] + [t.name for t in SKIN_2003.textures]:
        assert f"u_{name}" in code, name
