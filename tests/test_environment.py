"""Image-based lighting against independent references: spherical harmonics
against the analytic clamped-cosine convolution, the bakes of constant
environments, the split-sum table against a NumPy Monte-Carlo integration,
and lit spheres against what those predict."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from demoengine.colorspace import srgb_decode
from demoengine.errors import ConfigError, DeviceError
from demoengine.geometry import primitives
from demoengine.geometry.spherical_harmonics import (irradiance_sh9, project_sh9, sh9_basis,
                                                     texel_solid_angles)
from demoengine.gpu import TextureCube
from demoengine.gpu.compute import require_compute
from demoengine.geometry.cubemap import face_directions
from demoengine.render import Renderer, View
from demoengine.render.environment import (BRDF_LUT_SIZE, bake_environment, brdf_lut, normalization_cube,
                                           pack_environment)
from demoengine.demos.content import looking_at, mesh_node
from demoengine.scene import Camera, Environment, Material, Scene


def constant_environment(value=(0.4, 0.4, 0.4), size: int = 16) -> Environment:
    return Environment(np.broadcast_to(np.float32(value), (6, size, size, 3)), "constant")


def test_texel_solid_angles_cover_the_sphere_and_shrink_towards_the_corners():
    angles = texel_solid_angles(16)
    assert np.isclose(6 * angles.sum(), 4 * np.pi, rtol=1e-12)
    assert angles[8, 8] > angles[0, 0] * 2.5  # a corner texel sees the sphere at a slant


def test_sh9_irradiance_of_a_constant_environment_is_pi_times_it():
    coefficients = project_sh9(constant_environment((0.2, 0.5, 1.0)).faces)
    normals = face_directions(5).reshape(-1, 3)
    np.testing.assert_allclose(irradiance_sh9(coefficients, normals), np.pi * np.array([[0.2, 0.5, 1.0]]).repeat(
        len(normals), 0), rtol=1e-6)
    np.testing.assert_allclose(coefficients[1:], 0.0, atol=1e-6)  # nothing but the constant band


def test_sh9_irradiance_of_one_direction_is_the_band_limited_clamped_cosine():
    """Radiance in one texel is light from one direction d of solid angle w:
    the exact irradiance is w L max(n.d, 0); nine coefficients give its
    first three Legendre bands, w L (1/4 + t/2 + 5/16 P2(t)), which is within
    the truncation bound max |max(t, 0) - that| of the exact value."""
    size = 16
    faces = np.zeros((6, size, size, 3))
    faces[4, 5, 9] = 2.0  # a texel of +Z
    d = face_directions(size)[4, 5, 9]
    w = texel_solid_angles(size)[5, 9]
    normals = face_directions(9).reshape(-1, 3)
    t = normals @ d
    band_limited = w * 2.0 * (0.25 + 0.5 * t + 5.0 / 16.0 * (3 * t * t - 1) / 2)
    irradiance = irradiance_sh9(project_sh9(faces), normals)[:, 0]
    np.testing.assert_allclose(irradiance, band_limited, rtol=1e-9, atol=1e-12)
    grid = np.linspace(-1, 1, 20001)
    bound = np.abs(np.maximum(grid, 0) - (0.25 + 0.5 * grid + 5 / 16 * (3 * grid ** 2 - 1) / 2)).max()
    error = np.abs(irradiance - w * 2.0 * np.maximum(t, 0))
    assert error.max() <= w * 2.0 * bound * (1 + 1e-9)
    assert error.max() > 0.5 * w * 2.0 * bound  # the bound is what truncation costs, not slack


def test_the_basis_is_orthonormal_over_the_cube():
    size = 64
    weights = np.broadcast_to(texel_solid_angles(size), (6, size, size))[..., None]
    basis = sh9_basis(face_directions(size))
    gram = np.einsum("fijk,fijl->kl", basis * weights, basis)
    np.testing.assert_allclose(gram, np.eye(9), atol=2e-3)


def test_environments_refuse_what_is_not_radiance():
    with pytest.raises(ConfigError, match="not \\(6, n, n, 3\\)"):
        Environment(np.zeros((5, 8, 8, 3)))
    with pytest.raises(ConfigError, match="finite and not negative"):
        Environment(np.full((6, 8, 8, 3), -1.0))
    with pytest.raises(ConfigError, match="no procedural environment 'moon'"):
        Environment.procedural("moon")
    environment = constant_environment()
    with pytest.raises(ValueError):
        environment.faces[0, 0, 0, 0] = 1.0  # frozen: a baked environment cannot go stale


def test_a_panorama_becomes_faces_of_the_same_radiance():
    rows, columns = np.mgrid[0:32, 0:64]
    panorama = np.stack([np.full((32, 64), 0.5), rows / 32.0, columns / 64.0], -1)
    environment = Environment.from_panorama(panorama)
    assert environment.size == 16
    np.testing.assert_allclose(environment.faces[..., 0], 0.5, atol=1e-6)
    up = environment.faces[2]  # +Y looks at the panorama's top rows
    assert up[..., 1].mean() < 0.2 < environment.faces[3][..., 1].mean()


def test_the_specular_cube_of_a_constant_environment_is_constant_at_every_level(device):
    maps = bake_environment(device, constant_environment((0.25, 0.5, 0.75)))
    try:
        assert maps.specular.levels == 5  # a 16-texel environment: levels 16 to 1
        for level in range(maps.specular.levels):
            for face in (0, 3, 5):
                texels = maps.specular.read(face, level)[..., :3]
                np.testing.assert_allclose(texels, np.broadcast_to([0.25, 0.5, 0.75], texels.shape), rtol=2e-3)
        hilight = maps.hilight.read(1, 0)[..., :3].astype(np.float64)
        np.testing.assert_allclose(hilight, np.broadcast_to([0.25, 0.5, 0.75], hilight.shape), rtol=2e-3)
        irradiance = maps.irradiance.read(4).astype(np.float64)[..., :3]  # irradiance / pi of radiance L is L
        np.testing.assert_allclose(irradiance, np.broadcast_to([0.25, 0.5, 0.75], irradiance.shape), rtol=2e-3)
    finally:
        maps.release()


def test_the_specular_levels_blur_with_roughness(device):
    """A bright cap around +X: level 0 keeps its edge sharp, each rougher
    level spreads it wider (the light's mean angular distance from +X,
    1 - d.x weighted by radiance and solid angle, grows), on the levels of
    at least 4 texels a side (on 2 and 1 the texel centres alone decide the
    measure; the slope test holds those levels)."""
    directions = face_directions(32)
    faces = np.where((directions[..., 0] > 0.95)[..., None], 10.0, 0.0) * np.ones(3)
    maps = bake_environment(device, Environment(faces, "cap"))
    try:
        spread = []
        for level in range(maps.specular.levels):
            size = 32 >> level
            if size < 4:
                continue
            texels = np.stack([maps.specular.read(f, level)[..., 0] for f in range(6)]) * texel_solid_angles(size)
            spread.append(np.sum(texels * (1 - face_directions(size)[..., 0])) / np.sum(texels))
        assert all(b > a for a, b in zip(spread, spread[1:])), spread
        level0 = np.concatenate([maps.specular.read(f, 0)[..., 0].ravel() for f in range(6)])
        np.testing.assert_allclose(level0, faces[..., 0].ravel(), atol=0.01)  # roughness 0 is the source
    finally:
        maps.release()


def ggx_split_sum(n_dot_v: float, roughness: float, samples: int = 200_000, seed: int = 0) -> np.ndarray:
    """(A, B) of the split-sum BRDF by Monte Carlo in NumPy: half vectors drawn
    by GGX's density, the specular integrand with the height-correlated Smith
    visibility, over that density."""
    rng = np.random.default_rng(seed)
    alpha = roughness ** 2
    u1, u2 = rng.random(samples), rng.random(samples)
    cos_h = np.sqrt((1 - u2) / (1 + (alpha ** 2 - 1) * u2))
    sin_h = np.sqrt(1 - cos_h ** 2)
    phi = 2 * np.pi * u1
    h = np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), cos_h], 1)
    v = np.array([np.sqrt(1 - n_dot_v ** 2), 0.0, n_dot_v])
    v_dot_h = h @ v
    l = 2 * v_dot_h[:, None] * h - v
    n_dot_l = l[:, 2]
    keep = (n_dot_l > 0) & (v_dot_h > 0)
    a2 = alpha ** 2
    n_dot_l_k, v_dot_h_k, n_dot_h_k = n_dot_l[keep], v_dot_h[keep], h[keep, 2]
    lambda_v = n_dot_l_k * np.sqrt(n_dot_v ** 2 * (1 - a2) + a2)
    lambda_l = n_dot_v * np.sqrt(n_dot_l_k ** 2 * (1 - a2) + a2)
    visibility = 0.5 / (lambda_v + lambda_l)
    g = 4 * visibility * v_dot_h_k * n_dot_l_k / n_dot_h_k
    fc = (1 - v_dot_h_k) ** 5
    return np.array([np.sum(g * (1 - fc)), np.sum(g * fc)]) / samples


def test_the_split_sum_table_matches_a_monte_carlo_integration(device):
    table = brdf_lut(device)
    try:
        values = table.read().astype(np.float64)  # rows: roughness, columns: n.v
        for row in (0, 3, 16, 32, 50, 63):
            for column in (2, 20, 40, 63):
                n_dot_v, roughness = column / (BRDF_LUT_SIZE - 1), row / (BRDF_LUT_SIZE - 1)  # ends included
                expected = ggx_split_sum(n_dot_v, roughness, samples=1_000_000)
                got = values[row, column, :2]
                assert np.all(np.abs(got - expected) <= 0.01 * max(expected.sum(), 0.1)), \
                    (n_dot_v, roughness, got, expected)
    finally:
        table.release()


def test_the_split_sum_tables_numpy_twin_is_the_gpus(device, monkeypatch):
    """A device without compute shaders gets the table from NumPy: the same integral at the same points.
    At roughness 1 and n.v = 1 the lobe's albedo is 1 - ln 2 exactly (D = 1 / pi, V = 1 / (2 (1 + n.l)))."""
    import dataclasses
    from demoengine.render.environment import BRDF_SAMPLES, split_sum_table
    gpu = brdf_lut(device)
    try:
        made = gpu.read().astype(np.float64)[..., :2]
    finally:
        gpu.release()
    twin = split_sum_table(BRDF_LUT_SIZE, BRDF_SAMPLES)
    np.testing.assert_allclose(twin[:, 1:], made[:, 1:], atol=2e-3)  # rg16f
    np.testing.assert_allclose(twin[:, 0], made[:, 0], atol=0.01)  # n.v = 0.001: float32 on the GPU
    assert twin[-1, -1].sum() == pytest.approx(1 - np.log(2), abs=2e-3)
    monkeypatch.setattr(device, "capabilities", dataclasses.replace(device.capabilities, compute=False))
    table = brdf_lut(device)
    try:
        np.testing.assert_allclose(table.read().astype(np.float64)[..., :2], twin, atol=2e-3)  # half floats
    finally:
        table.release()


def test_the_normalization_cube_gives_unit_vectors(device):
    cube = normalization_cube(device)
    try:
        for face in range(6):
            decoded = cube.read(face)[..., :3] / 255.0 * 2 - 1
            np.testing.assert_allclose(decoded, face_directions(cube.size)[face], atol=1.0 / 255 + 1e-6)
    finally:
        cube.release()


def sphere_scene(material: Material, **view_options) -> View:
    sphere = mesh_node("sphere", primitives.uv_sphere(1.0, 64, 32), material)
    camera = looking_at("camera", (0.0, 0.0, 6.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=0.4, near=1.0, far=20.0))
    return View(Scene([sphere, camera]), camera, **view_options)


def linear(image: np.ndarray) -> np.ndarray:
    return srgb_decode(image[..., :3].astype(np.float64) / 255.0)


def test_a_constant_environment_lights_a_lambertian_sphere_evenly(device):
    """Diffuse albedo a under radiance L everywhere reflects a L at every point
    (SH irradiance pi L over pi); the hemisphere ambient it replaces would not."""
    renderer = Renderer(device)
    try:
        material = Material("blinn_phong", {"diffuse": (0.5, 0.5, 0.5), "specular": (0.0, 0.0, 0.0)})
        view = sphere_scene(material, environment=constant_environment((0.4, 0.4, 0.4)))
        image = linear(renderer.render_image(view, (64, 64)))
        disc = image[16:48, 16:48].reshape(-1, 3)
        np.testing.assert_allclose(disc, 0.2, atol=0.006)
        without = linear(renderer.render_image(sphere_scene(material), (64, 64)))
        assert np.abs(without[20, 32] - without[44, 32]).max() > 0.02  # the hemisphere: lighter on top
    finally:
        renderer.release()


def test_the_environment_turns_and_scales_as_declared(device):
    """Light from +X only: the sphere's right side is lit; turned by 90
    degrees (+X comes to -Z, away from the camera at +Z) its front is dark;
    turned by -90 (+X comes to +Z) its front is lit; intensity scales it."""
    directions = face_directions(16)
    faces = np.where((directions[..., 0] > 0)[..., None], 1.0, 0.0) * np.ones(3)
    material = Material("blinn_phong", {"diffuse": (0.8, 0.8, 0.8), "specular": (0.0, 0.0, 0.0)})
    renderer = Renderer(device)
    try:
        def centre_left_right(**options):
            image = linear(renderer.render_image(sphere_scene(material, environment=Environment(faces, **options)),
                                                 (64, 64)))
            return image[32, 32, 0], image[32, 22, 0], image[32, 42, 0]
        centre, left, right = centre_left_right()
        assert right > left + 0.1
        away = centre_left_right(rotation=90.0)[0]
        towards = centre_left_right(rotation=-90.0)[0]
        assert towards > centre > away + 0.05
        dimmer = centre_left_right(intensity=0.5)[2]
        assert np.isclose(dimmer, 0.5 * right, rtol=0.05)
    finally:
        renderer.release()


def compensated_ambient(f0, diffuse, a: float, b: float):
    """The pbr surface's ambient weights under a constant environment (Fdez-Aguera 2019), in NumPy:
    the single-scattered specular f0 A + B, the multiple-scattered specular it implies, and the diffuse
    colour times what both leave; their sum is what a constant radiance of 1 reflects."""
    single = np.asarray(f0) * a + b
    lost = 1.0 - (a + b)
    average = np.asarray(f0) + (1.0 - np.asarray(f0)) / 21.0
    multiple = single * average * lost / (1.0 - lost * average)
    return single + multiple + np.asarray(diffuse) * (1.0 - single - multiple)


def test_pbr_under_a_constant_environment_is_the_compensated_split_sum(device):
    """At the centre of a sphere (n.v = 1) a surface of base colour c and roughness r under radiance L
    reflects L times the compensated split sum, with (A, B) from the NumPy integration."""
    environment = constant_environment((0.5, 0.5, 0.5))
    renderer = Renderer(device)
    try:
        for metallic, roughness in ((0.0, 0.5), (1.0, 0.3), (1.0, 0.8)):
            colour = np.array([0.6, 0.4, 0.2])
            material = Material("pbr", {"base_color": (*colour, 1.0), "metallic": metallic,
                                        "roughness": roughness})
            image = linear(renderer.render_image(sphere_scene(material, environment=environment), (64, 64)))
            a, b = ggx_split_sum(0.999, roughness)
            f0 = colour if metallic else np.full(3, 0.04)
            expected = compensated_ambient(f0, (1 - metallic) * colour, a, b) * 0.5
            np.testing.assert_allclose(image[32, 32], expected, rtol=0.03, atol=0.004)
    finally:
        renderer.release()


@pytest.mark.parametrize("metallic", [0.0, 1.0])
def test_a_white_sphere_in_a_furnace_reflects_the_furnace(device, metallic):
    """The furnace test: a white sphere, metal or dielectric, under a uniform environment of radiance
    L reflects L wherever it is seen, at roughness 0, 0.5 and 1 (within 2%; single scattering alone
    lost up to 40% of it on rough metal)."""
    from scenes import hdr_frame
    radiance = 0.5
    environment = constant_environment((radiance,) * 3)
    renderer = Renderer(device)
    try:
        size = 64
        rows, columns = np.mgrid[0:size, 0:size]
        # the sphere's disc (radius 6 tan(0.2) / sin(asin(1/6))...): pixels well inside its silhouette
        disc = np.hypot(rows + 0.5 - size / 2, columns + 0.5 - size / 2) < 0.8 * size / 2 * (1 / 6) / np.tan(0.2)
        for roughness in (0.0, 0.5, 1.0):
            material = Material("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": metallic,
                                        "roughness": roughness})
            frame = hdr_frame(renderer, sphere_scene(material, environment=environment, msaa=0), (size, size))
            seen = frame[..., :3][disc]
            assert len(seen) > 400
            np.testing.assert_allclose(seen, radiance, rtol=0.02, err_msg=f"roughness {roughness}")
    finally:
        renderer.release()


def test_an_environment_is_baked_once_and_its_block_packs_the_declared_knobs(device):
    renderer = Renderer(device)
    try:
        environment = constant_environment((0.3, 0.3, 0.3))
        environment.rotation, environment.intensity = 30.0, 2.0
        view = sphere_scene(Material("pbr"), environment=environment)
        renderer.render_image(view, (32, 32))
        renderer.render_image(view, (32, 32))
        assert renderer.environments.bakes == 1
        maps = renderer.environments.maps(environment)
        block = pack_environment(environment, maps).reshape(10, 4)
        np.testing.assert_allclose(block[0, :3], 0.3 * 2.0 * np.sqrt(4 * np.pi) * 0.282094791773878, rtol=1e-5)
        np.testing.assert_allclose(block[9], (2.0, maps.specular.levels - 1, np.cos(np.radians(30)),
                                              np.sin(np.radians(30))), rtol=1e-6)
    finally:
        renderer.release()


def test_a_device_without_compute_shaders_is_told_what_needs_them(device, monkeypatch):
    monkeypatch.setattr(device, "capabilities", dataclasses.replace(device.capabilities, compute=False))
    with pytest.raises(DeviceError, match="image-based lighting needs compute shaders \\(OpenGL 4.3\\)"):
        require_compute(device, "image-based lighting")


def test_cube_levels_out_of_range_are_refused(device):
    cube = TextureCube(device, 8, "rgba16f")
    try:
        with pytest.raises(ConfigError, match="has 1 levels, not 2"):
            cube.read(0, 1)
        with pytest.raises(ConfigError, match="mip levels for a texture of 8"):
            cube.build_mipmaps(5)
    finally:
        cube.release()


def write_hdr(path, image: np.ndarray) -> None:
    import imagecodecs
    path.write_bytes(imagecodecs.rgbe_encode(np.ascontiguousarray(image, dtype=np.float32)))


def test_panoramas_load_from_radiance_and_openexr_files(tmp_path):
    import OpenEXR
    from demoengine.io import load_environment, read_panorama
    rows, columns = np.mgrid[0:16, 0:32]
    image = np.stack([np.full((16, 32), 2.0), rows / 16.0, columns / 32.0], -1).astype(np.float32)
    write_hdr(tmp_path / "sky.hdr", image)
    with OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, {"RGB": image}) as f:
        f.write(str(tmp_path / "sky.exr"))
    np.testing.assert_allclose(read_panorama(tmp_path / "sky.hdr"), image, rtol=1e-2, atol=4e-3)  # RGBE: 8-bit mantissas
    np.testing.assert_array_equal(read_panorama(tmp_path / "sky.exr"), image)
    environment = load_environment(tmp_path / "sky.exr", size=8)
    assert environment.size == 8 and environment.name == "sky"
    np.testing.assert_allclose(environment.faces[..., 0], 2.0, rtol=1e-6)
    assert load_environment("studio").name == "studio"
    # OpenEXR groups a file's channels: with alpha they come as "RGBA", in a layer as "name.RGB", a grey
    # one as "Y"; every one is the panorama's colour (alpha dropped).
    alpha = np.concatenate([image, np.full((16, 32, 1), 0.5, np.float32)], -1)
    plane = [np.ascontiguousarray(image[..., k]) for k in range(3)]  # the bindings read a slice's memory as it lies
    for name, channels, colour in (("rgba", {"RGBA": alpha}, image),
                                   ("layer", {"beauty.R": plane[0], "beauty.G": plane[1], "beauty.B": plane[2]}, image),
                                   ("half", {"RGB": image.astype(np.float16)}, image.astype(np.float16)),
                                   ("grey", {"Y": plane[1]}, np.repeat(image[..., 1:2], 3, -1))):
        with OpenEXR.File({"type": OpenEXR.scanlineimage}, channels) as f:
            f.write(str(tmp_path / f"{name}.exr"))
        np.testing.assert_array_equal(read_panorama(tmp_path / f"{name}.exr"), colour, err_msg=name)


def test_bad_panorama_files_are_refused_with_the_file_named(tmp_path):
    from demoengine.errors import AssetError
    from demoengine.io import read_panorama
    (tmp_path / "broken.hdr").write_bytes(b"#?RADIANCE\nnot an image")
    (tmp_path / "flat.png").write_bytes(b"")
    for name, words in (("broken.hdr", "broken.hdr is not a readable .hdr panorama"),
                        ("flat.png", "environments are read from .hdr or .exr panoramas"),
                        ("missing.exr", "does not exist")):
        with pytest.raises(AssetError, match=words):
            read_panorama(tmp_path / name)


def test_render_lights_a_file_by_the_environment_it_is_given(tmp_path, capsys):
    """A grey Lambertian quad facing the camera under a constant panorama of
    radiance L reflects albedo x L; the studio and sky render; a demo refuses
    the option; a missing panorama is one line and exit status 2."""
    from demoengine import io
    from demoengine.cli import main
    from demoengine.geometry import transforms
    from PIL import Image
    material = Material("blinn_phong", {"diffuse": (0.5, 0.5, 0.5), "specular": (0.0, 0.0, 0.0)})
    quad = mesh_node("quad", primitives.plane((2.0, 2.0)), material, matrix=transforms.rotation((1, 0, 0), np.pi / 2))
    camera = looking_at("camera", (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=0.3, near=1.0, far=10.0))
    path = io.save(Scene([quad, camera]), tmp_path / "quad.glb")
    write_hdr(tmp_path / "grey.hdr", np.full((16, 32, 3), 0.5, np.float32))
    assert main(["render", str(path), "-o", str(tmp_path / "lit.png"), "--size", "32x32",
                 "--environment", str(tmp_path / "grey.hdr")]) == 0
    lit = linear(np.asarray(Image.open(tmp_path / "lit.png")))
    np.testing.assert_allclose(lit[16, 16], 0.25, atol=0.01)
    for name in ("studio", "sky"):
        assert main(["render", str(path), "-o", str(tmp_path / f"{name}.png"), "--size", "32x32",
                     "--environment", name]) == 0
    assert main(["render", "check", "-o", str(tmp_path / "x.png"), "--environment", "studio"]) == 2
    assert "--environment is for scene files" in capsys.readouterr().err
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--environment",
                 str(tmp_path / "none.hdr")]) == 2
    assert "none.hdr does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("size", [64, 128])
def test_the_built_in_skys_sunlight_is_its_definitions(size):
    """The irradiance the sky's faces give a surface facing its sun (sum of radiance x texel solid
    angle x cosine) equals its radiance function integrated over the hemisphere in rings about the
    sun (fine rings over the one-degree disc and its glow, coarse beyond) within 1%: its texels are
    averages, so the disc is neither missed nor caught whole by a texel centre (64 texels: 22% low;
    128: 6.5% high)."""
    from demoengine.geometry.environments import sky_radiance
    from demoengine.geometry.spherical_harmonics import texel_solid_angles
    from demoengine.geometry.cubemap import face_directions
    from demoengine.scene import Environment
    elevation, azimuth = np.radians(35.0), np.radians(30.0)
    sun = np.array([np.cos(elevation) * np.sin(azimuth), np.sin(elevation), -np.cos(elevation) * np.cos(azimuth)])
    sky = Environment.procedural("sky", size)
    directions = face_directions(size)
    weights = texel_solid_angles(size)[None, ..., None] * np.clip(directions @ sun, 0.0, None)[..., None]
    from_faces = (sky.faces * weights).sum(axis=(0, 1, 2))
    # Rings about the sun: theta from it, phi round it (a frame with the sun as its pole).
    a = np.cross(sun, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(sun, a)
    theta = np.concatenate([np.linspace(0, np.radians(4), 1201)[:-1], np.linspace(np.radians(4), np.pi / 2, 600)])
    middle, width = (theta[1:] + theta[:-1]) / 2, np.diff(theta)
    phi = (np.arange(360) + 0.5) / 360 * 2 * np.pi
    t, p = np.meshgrid(middle, phi, indexing="ij")
    d = (np.cos(t)[..., None] * sun + np.sin(t)[..., None] * (np.cos(p)[..., None] * a + np.sin(p)[..., None] * b))
    ring = (np.cos(t) * np.sin(t) * width[:, None] * (2 * np.pi / 360))[..., None]
    defined = (sky_radiance(d) * ring).sum(axis=(0, 1))
    np.testing.assert_allclose(from_faces, defined, rtol=0.01)


def test_the_barn_is_dark_planks_round_a_bright_door_where_it_is_said_to_be():
    """The barn: through its door (80 degrees from +Z towards +X, 90 across, up to 28 degrees) the sky
    and yard are tens of times brighter than its walls; the door's edges are halfway there exactly on
    them; the roof is darker than the walls, the floor between; seams between planks darker; the yard
    rutted, in the barn's shadow near it, trees on its horizon; the built-in cube made of it by name."""
    from demoengine.geometry.environments import barn_radiance
    from demoengine.scene import Environment

    def toward(azimuth, elevation):
        a, e = np.radians(azimuth), np.radians(elevation)
        return np.array([np.cos(e) * np.sin(a), np.sin(e), np.cos(e) * np.cos(a)])

    def luminance(azimuth, elevation):
        return float(barn_radiance(toward(azimuth, elevation)) @ [0.2126, 0.7152, 0.0722])
    wall, door = luminance(-100.0, 10.0), luminance(80.0, 10.0)
    assert door > 20 * wall and luminance(80.0, -5.0) > 5 * luminance(-100.0, -5.0)  # the sky; the yard
    for edge in (luminance(35.0, 10.0), luminance(125.0, 10.0), luminance(80.0, 28.0)):
        np.testing.assert_allclose(edge, (door + wall) / 2, rtol=0.35)
    assert luminance(-100.0, 60.0) < wall and wall < luminance(-100.0, -30.0) < door
    across = [luminance(a, 10.0) for a in np.linspace(-150.0, -140.0, 41)]
    assert max(across) > 1.2 * min(across)  # a plank and its seam
    yard = [luminance(a, -8.0) for a in np.linspace(60.0, 100.0, 81)]
    assert max(yard) > 1.3 * min(yard) and luminance(80.0, -18.0) < 0.7 * luminance(80.0, -5.0)  # ruts; shade
    assert luminance(80.0, 1.0) < 0.2 * luminance(80.0, 12.0)  # trees on the horizon under the sky
    cube = Environment.procedural("barn", 16)
    assert cube.faces.shape == (6, 16, 16, 3) and cube.faces.min() >= 0.0


def ggx_lobe_slope(roughness: float) -> float:
    """How much of a linear environment's slope the split-sum GGX prefilter keeps: the lobe's mean
    n.l weighted as the prefilter weights its samples (n = v, so n.l = cos 2 theta_h), by quadrature."""
    from scipy.integrate import quad
    a2 = max(roughness, 1e-2) ** 4

    def d(t):
        return a2 / (np.pi * (np.cos(t) ** 2 * (a2 - 1.0) + 1.0) ** 2)
    weighted = [quad(lambda t: d(t) * np.cos(t) * np.sin(t) * np.cos(2.0 * t) ** k, 0.0, np.pi / 4.0,
                     limit=400)[0] for k in (1, 2)]
    return weighted[1] / weighted[0]


def brute_force_prefilter(faces: np.ndarray, directions: np.ndarray, roughness: float) -> np.ndarray:
    """The split-sum GGX prefilter of a cube (6, n, n, 3) along each of ``directions`` (k, 3), summed over
    every source texel: sum L D(h) (n.l) dw / sum D(h) (n.l) dw, with v = n."""
    from demoengine.geometry.spherical_harmonics import texel_solid_angles
    size = faces.shape[1]
    texels = face_directions(size).reshape(-1, 3)
    weights_of_texel = np.broadcast_to(texel_solid_angles(size), (6, size, size)).reshape(-1)
    radiance = faces.reshape(-1, 3).astype(np.float64)
    a2 = roughness ** 4
    out = []
    for n in directions:
        n_dot_l = texels @ n
        h = texels + n
        n_dot_h = (h @ n) / np.maximum(np.linalg.norm(h, axis=1), 1e-12)
        d = a2 / (np.pi * (n_dot_h ** 2 * (a2 - 1.0) + 1.0) ** 2)
        w = np.where(n_dot_l > 0.0, d * n_dot_l * weights_of_texel, 0.0)
        out.append(w @ radiance / w.sum())
    return np.array(out)


def test_the_prefiltered_levels_keep_a_linear_environments_exact_slope(device):
    """L = 1 + 0.8 z: each prefiltered texel holds 1 + 0.8 s(roughness) (d . z), s the GGX lobe's
    slope (by quadrature), within 2% of the slope at every level (the +1 mip bias and 64 samples a
    level made the rough levels 10-25% flatter)."""
    size = 128
    faces = ((1.0 + 0.8 * face_directions(size)[..., 2:3]) * np.ones(3)).astype(np.float32)
    maps = bake_environment(device, Environment(faces, "linear"))
    try:
        levels = maps.specular.levels
        for level in range(1, levels):
            roughness = level / (levels - 1)
            texels = np.stack([maps.specular.read(f, level)[..., 0] for f in range(6)]).astype(np.float64)
            z = face_directions(texels.shape[1])[..., 2]
            steep = np.abs(z) > 0.5  # where the slope is measurable
            slope = (texels[steep] - 1.0) / (0.8 * z[steep])
            np.testing.assert_allclose(np.median(slope), ggx_lobe_slope(roughness), rtol=0.02,
                                       err_msg=f"level {level}")
    finally:
        maps.release()


def test_the_prefiltered_levels_of_a_studio_match_a_brute_force_prefilter(device):
    """The built-in studio environment's prefiltered levels against the same integral summed over every
    source texel in NumPy, at texels spread over the sphere: within 2% (median) at roughness 0.4 and up,
    where the lobe spans many source texels."""
    from demoengine.io import load_environment
    environment = load_environment("studio")
    maps = bake_environment(device, environment)
    rng = np.random.default_rng(4)
    try:
        levels = maps.specular.levels
        for level in range(2, levels):
            roughness = level / (levels - 1)
            face_size = maps.specular.size >> level
            faces = np.stack([maps.specular.read(f, level)[..., :3] for f in range(6)]).astype(np.float64)
            picks = [(int(f), int(i), int(j)) for f, i, j in zip(rng.integers(0, 6, 24), rng.integers(0, face_size, 24),
                                                                  rng.integers(0, face_size, 24))]
            directions = np.array([face_directions(face_size)[f, i, j] for f, i, j in picks])
            expected = brute_force_prefilter(environment.faces, directions, roughness)
            got = np.array([faces[f, i, j] for f, i, j in picks])
            relative = np.abs(got - expected).sum(axis=1) / expected.sum(axis=1)
            assert np.median(relative) < 0.02 and relative.max() < 0.06, (level, np.median(relative), relative.max())
    finally:
        maps.release()


def brute_force_irradiance(faces: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Irradiance / pi of a cube (6, n, n, 3) at each of ``directions``: sum L max(n.l, 0) dw / pi."""
    from demoengine.geometry.spherical_harmonics import texel_solid_angles
    size = faces.shape[1]
    texels = face_directions(size).reshape(-1, 3)
    solid = np.broadcast_to(texel_solid_angles(size), (6, size, size)).reshape(-1)
    weights = np.maximum(directions @ texels.T, 0.0) * solid
    return weights @ faces.reshape(-1, 3).astype(np.float64) / np.pi


@pytest.mark.parametrize("name", ["sky", "studio"])
def test_the_diffuse_light_is_the_cosine_convolution_not_nine_coefficients(device, name):
    """The irradiance cube every surface's diffuse light reads is the source convolved with the cosine:
    within 2% of NumPy's sum over every source texel at full resolution, at 800 texels of the cube;
    the nine SH coefficients it replaced ring on the bright sky (over 10% off at some directions)."""
    from demoengine.io import load_environment
    environment = load_environment(name)
    maps = bake_environment(device, environment)
    try:
        size = maps.irradiance.size
        got = np.stack([maps.irradiance.read(f)[..., :3] for f in range(6)]).astype(np.float64).reshape(-1, 3)
    finally:
        maps.release()
    chosen = np.random.default_rng(2).choice(6 * size * size, 800, replace=False)
    directions, got = face_directions(size).reshape(-1, 3)[chosen], got[chosen]
    expected = brute_force_irradiance(environment.faces, directions)
    relative = np.abs(got - expected).sum(axis=1) / expected.sum(axis=1)
    assert relative.max() < 0.02, (relative.max(), np.median(relative))
    if name == "sky":
        sh = irradiance_sh9(project_sh9(environment.faces), directions) / np.pi
        assert (np.abs(sh - expected).sum(axis=1) / expected.sum(axis=1)).max() > 0.10


def test_averaging_a_cube_down_keeps_its_light_and_a_constant_convolves_to_itself():
    from demoengine.geometry.irradiance import cosine_convolution, downsample_cube
    from demoengine.geometry.spherical_harmonics import texel_solid_angles
    faces = np.random.default_rng(1).random((6, 16, 16, 3))
    small, solid = downsample_cube(faces, 4)
    light = lambda cube, n: (cube * np.broadcast_to(texel_solid_angles(n), (6, n, n))[..., None]).sum(axis=(0, 1, 2))
    np.testing.assert_allclose(light(small, 4), light(faces, 16), rtol=1e-12)
    np.testing.assert_allclose(solid.sum(), 4 * np.pi, rtol=1e-12)
    np.testing.assert_allclose(cosine_convolution(np.full((6, 16, 16, 3), 0.7), 8), 0.7, rtol=1e-12)
    with pytest.raises(ConfigError, match="does not average down to 5"):
        downsample_cube(faces, 5)


def test_a_panoramas_centre_faces_minus_z_and_minus_90_shows_it_as_threejs_does(device):
    """A panorama bright only around its centre column: unturned, the light comes from -Z (behind a
    sphere the camera at +Z sees: its two sides alike); at rotation -90 from +X, where three.js and the
    glTF Sample Viewer put a panorama's centre (u = 0.5 + atan2(z, x) / 2 pi is 0.5 at +X)."""
    columns = np.arange(256) / 256 + 0.5 / 256
    image = np.where((np.abs(columns - 0.5) < 0.06)[None, :, None], 8.0, 0.02) * np.ones((128, 1, 3))
    assert 0.5 + np.arctan2(0.0, 1.0) / (2 * np.pi) == 0.5  # three.js's column for +X
    material = Material("blinn_phong", {"diffuse": (0.8, 0.8, 0.8), "specular": (0.0, 0.0, 0.0)})
    renderer = Renderer(device)
    try:
        def left_centre_right(rotation):
            environment = Environment.from_panorama(image.astype(np.float32), 32, rotation=rotation)
            shown = linear(renderer.render_image(sphere_scene(material, environment=environment), (64, 64)))
            return shown[32, 14, 0], shown[32, 32, 0], shown[32, 50, 0]
        unturned = left_centre_right(0.0)
        assert max(unturned) < 0.03 and abs(unturned[0] - unturned[2]) < 1e-3  # the light is behind: dim, even
        left, centre, right = left_centre_right(-90.0)
        assert right > 5 * left and right > centre and right > 0.2  # lit from +X
    finally:
        renderer.release()
