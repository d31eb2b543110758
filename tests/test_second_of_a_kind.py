"""The second of a kind, where the first alone let mistakes through (each
test names the mistake it was made to catch, and was checked against it):
a texture read through TEXCOORD_1, metallic and roughness from their own
channels, every glTF-mapped parameter's default against the glTF schema's,
lights of different kinds in one frame, two skins in one frame, a sampler
that cannot interpolate what it drives, timeline events out of order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.render import AmbientOptions, View
from demoengine.scene import (Animation, AnimationSampler, Channel, Light, Material, Mesh, Node, Primitive, Scene,
                              Texture, TextureRef)
from scenes import facing_quad, lens_camera, placed

SIZE = (48, 48)


def quad_primitive(material, **attributes) -> Primitive:
    """A 2 m quad facing +Z (the lens camera looks at it down -Z), TEXCOORD_0 across it unless given."""
    plane = primitives.plane((2.0, 2.0))
    turn = transforms.rotation((1, 0, 0), math.pi / 2)[:3, :3]
    data = {"POSITION": (plane.positions @ turn.T).astype(np.float32), "NORMAL": (plane.normals @ turn.T).astype(
        np.float32), "TEXCOORD_0": plane.texcoords.astype(np.float32), **attributes}
    return Primitive(data, plane.indices, material=material)


def one_quad(material, distance: float = 2.0, **attributes):
    camera = lens_camera(focus=distance)
    node = Node("quad", mesh=Mesh([quad_primitive(material, **attributes)]), translation=(0.0, 0.0, -distance))
    return Scene([node, camera]), camera


def draw(renderer, scene, camera, **view) -> np.ndarray:
    return renderer.render_image(View(scene, camera, msaa=0, **view), SIZE)[..., :3].astype(np.float64)


def halves(left, right, size: int = 16) -> np.ndarray:
    """An RGBA image whose left half (u < 0.5) is ``left``, its right half ``right`` (uint8)."""
    image = np.zeros((size, size, 4), np.uint8)
    image[:, :size // 2] = left
    image[:, size // 2:] = right
    return image


def float_frame(renderer, scene, camera, size=SIZE, **view) -> np.ndarray:
    """The view's linear radiance (a float target gets the frame's linear values), RGB, top row first."""
    from demoengine.gpu import RenderTarget
    target = RenderTarget(renderer.device, size, color=("rgba32f",), depth="depth24")
    try:
        renderer.render(View(scene, camera, msaa=0, **view), target)
        return target.read()[..., :3].astype(np.float64)
    finally:
        target.release()


def test_a_texture_is_read_through_the_coordinate_set_its_slot_names(renderer):
    """A colour map of red and green halves read through TEXCOORD_1, while TEXCOORD_0 points every
    vertex at the red half: the quad is red on the left and green on the right (the mistake it
    catches: ``Variant.defines``'s ``<SLOT>_UV`` forced to 0, which drew it all red)."""
    texture = Texture(halves((255, 0, 0, 255), (0, 255, 0, 255)), name="halves")
    material = Material("unlit", {"color": (1.0, 1.0, 1.0, 1.0)}, {"color_map": TextureRef(texture, texcoord=1)})
    plane = primitives.plane((2.0, 2.0))
    scene, camera = one_quad(material, TEXCOORD_0=np.tile(np.float32([0.1, 0.5]), (plane.vertex_count, 1)),
                             TEXCOORD_1=plane.texcoords.astype(np.float32))
    image = draw(renderer, scene, camera)
    left, right = image[20:28, 6:14].mean(axis=(0, 1)), image[20:28, 34:42].mean(axis=(0, 1))
    assert left[0] > 200 > 40 > left[1] and right[1] > 200 > 40 > right[0], (left, right)


def test_metallic_and_roughness_come_from_their_own_channels(renderer):
    """glTF keeps roughness in the metallic-roughness map's green channel and metallic in its blue: a
    map rough and dielectric on the left (G 255, B 0), smooth and metal on the right (G 51, B 255)
    draws each half as the plain factors of those values do (the mistake: the channels swapped)."""
    image = np.zeros((16, 16, 4), np.uint8)
    image[:, :8] = (0, 255, 0, 255)
    image[:, 8:] = (0, 51, 255, 255)
    mapped = Material("pbr", {"base_color": (0.8, 0.5, 0.3, 1.0)},
                      {"metallic_roughness_map": TextureRef(Texture(image, colorspace="linear", name="mr"))})

    def lit(material):
        scene, camera = one_quad(material)
        scene.add(placed("key", (1.5, 2.0, 1.0), (0.0, 0.0, -2.0), light=Light("point", intensity=8.0)))
        return float_frame(renderer, scene, camera)
    textured = lit(mapped)
    rough = lit(Material("pbr", {"base_color": (0.8, 0.5, 0.3, 1.0), "metallic": 0.0, "roughness": 1.0}))
    polished = lit(Material("pbr", {"base_color": (0.8, 0.5, 0.3, 1.0), "metallic": 1.0, "roughness": 51 / 255}))
    np.testing.assert_allclose(textured[:, :18], rough[:, :18], rtol=2e-2, atol=1e-3)
    np.testing.assert_allclose(textured[:, 30:], polished[:, 30:], rtol=2e-2, atol=1e-3)
    assert np.abs(rough[:, 30:] - polished[:, 30:]).max() > 0.05  # the halves differ: the test can tell


#: The glTF 2.0 schema's defaults of what the PBR surface maps (material.schema.json and the others).
GLTF_SCHEMA_DEFAULTS = {
    "pbrMetallicRoughness/baseColorFactor": (1.0, 1.0, 1.0, 1.0),
    "pbrMetallicRoughness/metallicFactor": 1.0,
    "pbrMetallicRoughness/roughnessFactor": 1.0,
    "emissiveFactor": (0.0, 0.0, 0.0),
    "normalTexture/scale": 1.0,
    "occlusionTexture/strength": 1.0,
    "extensions/KHR_materials_emissive_strength/emissiveStrength": 1.0,
    "extensions/KHR_materials_ior/ior": 1.5,  # the extensions' schemas (KhronosGroup/glTF, extensions/2.0)
    "extensions/KHR_materials_specular/specularFactor": 1.0,
    "extensions/KHR_materials_specular/specularColorFactor": (1.0, 1.0, 1.0),
    "extensions/KHR_materials_clearcoat/clearcoatFactor": 0.0,
    "extensions/KHR_materials_clearcoat/clearcoatRoughnessFactor": 0.0,
    "extensions/KHR_materials_clearcoat/clearcoatNormalTexture/scale": 1.0,
    "extensions/KHR_materials_transmission/transmissionFactor": 0.0,
    "extensions/KHR_materials_volume/thicknessFactor": 0.0,
    "extensions/KHR_materials_volume/attenuationDistance": math.inf,
    "extensions/KHR_materials_volume/attenuationColor": (1.0, 1.0, 1.0),
    "extensions/KHR_materials_dispersion/dispersion": 0.0,
    "extensions/KHR_materials_sheen/sheenColorFactor": (0.0, 0.0, 0.0),
    "extensions/KHR_materials_sheen/sheenRoughnessFactor": 0.0,
    "extensions/KHR_materials_anisotropy/anisotropyStrength": 0.0,
    "extensions/KHR_materials_iridescence/iridescenceFactor": 0.0,
    "extensions/KHR_materials_iridescence/iridescenceIor": 1.3,
    "extensions/KHR_materials_iridescence/iridescenceThicknessMinimum": 100.0,
    "extensions/KHR_materials_iridescence/iridescenceThicknessMaximum": 400.0,
    "extensions/KHR_materials_anisotropy/anisotropyRotation": 0.0,
}


def test_every_gltf_mapped_default_is_the_schemas():
    """Every parameter a surface maps to a glTF field defaults to what the glTF schema says a file
    without the field means, and a material of none of them loads as those (the mistake: the
    declaration's occlusion_strength default changed from 1). So do alphaCutoff and a texture's
    coordinate set and transform."""
    from demoengine import io
    from demoengine.scene.material import MATERIAL_PARAMS
    from demoengine.surfaces import PBR
    from demoengine.surfaces.registry import find_surface, surface_names
    mapped = [(surface, p) for surface in map(find_surface, surface_names()) for p in surface.params if p.gltf]
    assert {p.gltf for _, p in mapped} == set(GLTF_SCHEMA_DEFAULTS)
    for surface, param in mapped:
        assert param.default == pytest.approx(GLTF_SCHEMA_DEFAULTS[param.gltf]), (surface.name, param.name)
    assert MATERIAL_PARAMS["alpha_cutoff"].default == 0.5
    reference = TextureRef(Texture(np.zeros((2, 2, 4), np.uint8)))
    assert (reference.texcoord, reference.offset, reference.rotation, reference.scale) == (0, (0.0, 0.0), 0.0,
                                                                                         (1.0, 1.0))
    document = {"asset": {"version": "2.0"}, "materials": [{}], "scenes": [{"nodes": []}], "scene": 0}
    import json
    material = io.read_asset(json.dumps(document).encode()).materials[0]
    assert material.surface == "pbr" and material.alpha_cutoff == 0.5 and material.alpha_mode == "opaque"
    for param in PBR.params:  # a parameter a material leaves unset takes its declaration's default
        if param.gltf:
            value = material.params[param.name] if param.name in dict(material.params.items()) else param.default
            assert value == pytest.approx(GLTF_SCHEMA_DEFAULTS[param.gltf]), param.name


def test_lights_of_every_kind_in_one_frame_add_up(renderer):
    """A directional, a point and a spot light on one quad: the frame is the sum of the frames each
    light draws alone, in linear light (the mistake: ``Variant.defines``' light kinds reversed, which
    reads each light's block as another kind's)."""
    lights = [placed("sun", (0.0, 1.0, 1.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=1.5)),
              placed("bulb", (-0.8, 0.5, -1.2), (0.0, 0.0, -2.0), light=Light("point", intensity=2.0,
                                                                               color=(1.0, 0.6, 0.3))),
              placed("spot", (0.9, -0.4, -0.8), (0.3, -0.2, -2.0), light=Light("spot", intensity=6.0,
                                                                                outer_cone_angle=0.6,
                                                                                color=(0.3, 0.6, 1.0)))]
    material = Material("blinn_phong", {"diffuse": (0.7, 0.7, 0.7), "specular": (0.2, 0.2, 0.2)})

    def frame(chosen):
        scene, camera = one_quad(material)
        for light in chosen:
            scene.add(light)
        drawn = float_frame(renderer, scene, camera, ambient=AmbientOptions(sky_color=(0.0, 0.0, 0.0),
                                                                           ground_color=(0.0, 0.0, 0.0)))
        for light in chosen:
            scene.remove(light)
        return drawn
    alone = [frame([light]) for light in lights]
    together = frame(lights)
    assert min(np.abs(a).max() for a in alone) > 0.02  # each light reaches the quad
    np.testing.assert_allclose(together, sum(alone), rtol=1e-3, atol=1e-4)


def two_skins():
    """Two rigs (random six-joint hierarchies, 4 and 8 influences a vertex) in one scene."""
    from test_deform import rig
    nodes = []
    scene = Scene()
    for seed, influences in ((21, 4), (22, 8)):
        node, primitive = rig(np.random.default_rng(seed), influences, 0)
        for root in list(node.scene.roots):
            node.scene.remove(root)
            scene.add(root)
        nodes.append((node, primitive))
    return scene, nodes


def test_two_skins_in_one_frame_each_read_their_own_joints(renderer):
    """Both skinned meshes of one frame deform as NumPy poses them (the mistake: the second skin's
    joints read at the first's offset of the frame's joint texture)."""
    from demoengine.geometry.deform import cofactor  # noqa: F401  (the reference's normal rule)
    from demoengine.scene.pose import pose
    scene, nodes = two_skins()
    for node, primitive in nodes:
        got = renderer.deformed_vertices(node)["POSITION"]
        world = scene.world_matrix(node).astype(np.float64)
        expected = pose(node, primitive)["POSITION"] @ world[:3, :3].T + world[:3, 3]
        np.testing.assert_allclose(got, expected, atol=1e-5 * np.ptp(expected, axis=0).max())


def test_the_gpus_sh_polynomial_is_the_nine_coefficients_irradiance(device):
    """Radiance 1.5 + 0.3 y + 0.6 xy + 0.5 yz + 0.2 z^2 + 0.3 xz + 0.4 (x^2 - y^2) (every band-2 term),
    turned by 30 degrees: the GPU's
    polynomial (render/environment.glsl's environment_diffuse_bands, which the pre-integrated skin
    scales band by band) at 200 directions is NumPy's irradiance / pi from the projected coefficients
    at the turned directions (the mistake: a band-2 term of the GPU's polynomial wrong)."""
    from types import SimpleNamespace
    from demoengine.geometry.cubemap import face_directions
    from demoengine.geometry.spherical_harmonics import irradiance_sh9, project_sh9
    from demoengine.gpu import Buffer
    from demoengine.gpu.compute import ComputeProgram
    from demoengine.render.environment import pack_environment
    from demoengine.render.uniforms import LIGHTS_BLOCK
    from demoengine.scene import Environment
    d = face_directions(32)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    faces = (1.5 + 0.3 * y + 0.6 * x * y + 0.5 * y * z + 0.2 * z * z + 0.3 * x * z + 0.4 * (x * x - y * y))[..., None]
    environment = Environment((faces * np.ones(3)).astype(np.float32), "band two", rotation=30.0)
    sh = project_sh9(environment.faces)
    packed = pack_environment(environment, SimpleNamespace(sh=sh, specular=SimpleNamespace(levels=1))).reshape(10, 4)
    block = LIGHTS_BLOCK.pack(u_env_sh=packed[:9], u_env_params=packed[9])
    directions = np.random.default_rng(5).normal(size=(200, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    source = """#version 430 core
#define HAS_ENVIRONMENT 1
layout(local_size_x = 1) in;
#include "render/environment.glsl"
layout(std430, binding = 6) buffer Directions { vec4 directions[]; };
layout(std430, binding = 7) buffer Diffuse { vec4 diffuse[]; };
void main() {
    uint i = gl_GlobalInvocationID.x;
    diffuse[i] = vec4(environment_diffuse_bands(directions[i].xyz, vec3(1.0), vec3(1.0)), 0.0);
}
"""
    device.shaders.add_source("tests/sh_polynomial.comp.glsl", source)
    program = ComputeProgram(device, "tests/sh_polynomial.comp.glsl")
    lights = Buffer(device, block)
    inputs = Buffer(device, np.c_[directions, np.zeros(200)].astype(np.float32))
    outputs = Buffer(device, np.zeros((200, 4), np.float32))
    try:
        lights.bind_to_uniform_block(device.state.block_binding("Lights"))
        inputs.bind_to_storage_block(6)
        outputs.bind_to_storage_block(7)
        program.run(200)
        got = outputs.read_array(np.float32).reshape(200, 4)[:, :3]
    finally:
        for resource in (lights, inputs, outputs, program):
            resource.release()
    c, s_ = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    turned = np.stack([c * directions[:, 0] - s_ * directions[:, 2], directions[:, 1],
                       s_ * directions[:, 0] + c * directions[:, 2]], axis=1)
    np.testing.assert_allclose(got, np.maximum(irradiance_sh9(sh, turned) / np.pi, 0.0), rtol=1e-4, atol=1e-5)


def test_a_sampler_that_interpolates_cannot_drive_what_only_steps():
    """A bool or an int property takes a STEP sampler only: LINEAR or CUBICSPLINE would give values
    between its states (the mistake: a LINEAR sampler accepted on a bool channel)."""
    from demoengine.effects import DepthOfFieldOptions
    options = DepthOfFieldOptions()  # show_coc: an animatable bool
    for interpolation, values in (("LINEAR", [[0.0], [1.0]]), ("CUBICSPLINE", [[0.0]] * 6)):
        with pytest.raises(ConfigError, match="bool parameter show_coc takes a STEP sampler"):
            Channel(AnimationSampler([0.0, 1.0], values, interpolation), options, "show_coc")
    Channel(AnimationSampler([0.0, 1.0], [[0.0], [1.0]], "STEP"), options, "show_coc")
    with pytest.raises(ConfigError, match="int parameter samples takes a STEP sampler"):
        Channel(AnimationSampler([0.0, 1.0], [[2.0], [8.0]], "LINEAR"), Light("directional"), "shadow/samples")


def test_events_given_out_of_order_play_in_time_order(device):
    """Events on one path listed later-first (the mistake: events taken in the order given)."""
    from demoengine.scene import Camera
    from demoengine.scene.timeline import Event, Timeline
    wide = Node("wide", camera=Camera(), translation=(0.0, 1.0, 5.0))
    close = Node("close", camera=Camera(), translation=(0.0, 1.0, 2.0))
    scene = Scene([wide, close])
    view = View(scene, wide)
    bound = Timeline(events=[Event(6.0, "view/camera", "wide"), Event(8.0, "view/camera", "close"),
                             Event(4.0, "view/camera", "close")]).bind(scene, view)
    seen = {}
    for t in (3.0, 5.0, 7.0, 9.0):
        bound.apply(t)
        seen[t] = view.camera.name
    assert seen == {3.0: "wide", 5.0: "close", 7.0: "wide", 9.0: "close"}


def test_the_eyes_pupil_reflects_what_a_cornea_of_index_1376_reflects(renderer):
    """The pupil is black, so under a constant environment of radiance L all it shows where the eye
    looks straight at the camera is the cornea's reflection: (F0 A + B) L with F0 = ((1.376 - 1) /
    (1.376 + 1))^2 = 0.025 and (A, B) the split sum at n.v = 1 integrated by NumPy (the mistake: the
    cornea's F0 changed)."""
    from demoengine.scene import Camera, Environment
    from test_environment import ggx_split_sum
    radiance = 4.0
    sphere = primitives.uv_sphere(1.0, 64, 48)  # v = 0, the pupil's centre, at the north pole (+Y)
    eye = Node("eye", mesh=Mesh([Primitive({"POSITION": sphere.positions, "NORMAL": sphere.normals,
                                            "TEXCOORD_0": sphere.texcoords}, sphere.indices,
                                           material=Material("eye", {"cornea_roughness": 0.2}))]))
    camera = placed("camera", (0.0, 6.0, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                    camera=Camera(fov_y=0.3, near=1.0, far=20.0))
    environment = Environment(np.full((6, 8, 8, 3), radiance, np.float32), "constant")
    image = float_frame(renderer, Scene([eye, camera]), camera, (32, 32), environment=environment)
    f0 = ((1.376 - 1) / (1.376 + 1)) ** 2
    a, b = ggx_split_sum(0.999, 0.2)
    np.testing.assert_allclose(image[15:17, 15:17], (f0 * a + b) * radiance, rtol=0.04)
