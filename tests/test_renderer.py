"""The renderer against analytic predictions: where a cube lands, light in
KHR_lights_punctual units, the BRDFs at normal incidence, shadows, blend
order, instancing, culling and the statistics that count them."""

from __future__ import annotations

import gc
import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.geometry.textures import checkerboard
from demoengine.gpu import RenderTarget
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.scene import (Animation, AnimationSampler, Camera, Channel, Light, Material, Mesh, Node,
                              Primitive, Scene, ShadowSettings, Texture, TextureRef, TextureSampler)

from scenes import hdr_frame as hdr
from scenes import mesh_node, placed, primitive, top_down_camera, top_down_pixel
from test_environment import ggx_split_sum

DARK = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def test_a_cube_lands_on_the_pixels_the_projection_predicts(renderer):
    width, height = 128, 96
    model = transforms.translation((0.3, -0.2, -4.0)) @ transforms.rotation((1, 1, 0), 0.6)
    cube = Node("cube", mesh=Mesh([primitive(primitives.box(), Material("unlit"))]), matrix=model)
    camera = Node("camera", camera=Camera(fov_y=math.radians(50), near=0.1, far=50))
    image = renderer.render_image(View(Scene([cube, camera]), camera, msaa=0, ambient=DARK), (width, height))
    drawn = image[..., 0] > 127
    corners = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)])
    ndc = transforms.transform_points(transforms.perspective(math.radians(50), width / height, 0.1, 50) @ model, corners)
    pixels = np.stack([(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height], -1)
    hull = ConvexHull(pixels)
    rows, columns = np.mgrid[0:height, 0:width]
    centres = np.stack([columns.ravel() + 0.5, rows.ravel() + 0.5], -1)
    predicted = (Delaunay(pixels[hull.vertices]).find_simplex(centres) >= 0).reshape(height, width)
    wrong = np.argwhere(drawn != predicted)
    # Disagreement only where a pixel centre lies within a pixel of the silhouette.
    edges = [(pixels[a], pixels[b]) for a, b in hull.simplices]
    for row, column in wrong:
        p = np.array([column + 0.5, row + 0.5])
        distance = min(np.linalg.norm(p - (a + np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1) * (b - a)))
                       for a, b in edges)
        assert distance < 1.0
    assert predicted.sum() > 500 and len(wrong) < 0.05 * predicted.sum()


def lambert_floor(effect="blinn_phong", **params):
    material = Material(effect, params or {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)})
    return mesh_node("floor", primitives.plane((12.0, 12.0), segments=4), material)


def test_point_light_follows_the_inverse_square_law_in_candela(renderer):
    size, height, intensity = 96, 2.0, 10.0
    light = Node("bulb", translation=(0.0, height, 0.0), light=Light("point", intensity=intensity))
    camera = top_down_camera()
    frame = hdr(renderer, View(Scene([lambert_floor(), light, camera]), camera, msaa=0, ambient=DARK), (size, size))
    for x in (0.0, 1.0, 2.0):
        row, column = top_down_pixel(x, 0.0, size)
        px = (column + 0.5) / size * 6 - 3  # the pixel centre's own x
        d = math.hypot(px, height)
        expected = intensity * (height / d) / (d * d) / math.pi
        assert frame[row, column, 0] == pytest.approx(expected, rel=0.01)


def test_point_light_range_window(renderer):
    size = 96
    light = Node("bulb", translation=(0.0, 1.0, 0.0), light=Light("point", intensity=5.0, range=2.5))
    camera = top_down_camera()
    frame = hdr(renderer, View(Scene([lambert_floor(), light, camera]), camera, msaa=0, ambient=DARK), (size, size))
    row, column = top_down_pixel(1.5, 0.0, size)
    px = (column + 0.5) / size * 6 - 3
    d = math.hypot(px, 1.0)
    window = max(0.0, 1.0 - (d / 2.5) ** 4)
    assert frame[row, column, 0] == pytest.approx(5.0 * (1.0 / d) / d**2 / math.pi * window, rel=0.02)
    row, column = top_down_pixel(2.9, 0.0, size)
    assert frame[row, column, 0] == 0.0  # beyond the range


def test_spot_light_cone(renderer):
    size, inner, outer = 96, math.radians(20), math.radians(30)
    spot = placed("spot", (0.0, 2.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1),
                  light=Light("spot", intensity=8.0, inner_cone_angle=inner, outer_cone_angle=outer))
    camera = top_down_camera()
    frame = hdr(renderer, View(Scene([lambert_floor(), spot, camera]), camera, msaa=0, ambient=DARK), (size, size))
    scale = 1 / (math.cos(inner) - math.cos(outer))
    for angle in (10.0, 25.0, 40.0):
        x = 2.0 * math.tan(math.radians(angle))
        row, column = top_down_pixel(x, 0.0, size)
        px = (column + 0.5) / size * 6 - 3
        d = math.hypot(px, 2.0)
        cos_angle = 2.0 / d
        cone = min(max(cos_angle * scale - math.cos(outer) * scale, 0.0), 1.0) ** 2
        expected = 8.0 * cos_angle / d**2 / math.pi * cone
        assert frame[row, column, 0] == pytest.approx(expected, rel=0.02, abs=1e-4)


#: The GGX lobe's directional albedo at n.v = 1, roughness 1 (the split sum's A + B), integrated in NumPy.
ROUGH_ALBEDO = float(sum(ggx_split_sum(0.999, 1.0, samples=1_000_000)))


@pytest.mark.parametrize("effect,params,expected_over_e", [
    # Lambert plus the normalized Blinn-Phong lobe at N.H = 1: 0.5 / pi + 0.1 * (16 + 8) / (8 pi)
    ("blinn_phong", {"diffuse": (0.5, 0.5, 0.5), "specular": (0.1, 0.1, 0.1), "shininess": 16.0},
     0.5 / math.pi + 0.1 * 24 / (8 * math.pi)),
    # glTF PBR, rough white dielectric at normal incidence: (1 - 0.04) / pi + 0.04 * D * V * k, D = 1 / pi,
    # V = 1/4, k = 1 + F0 (1 / E - 1) the multiple-scattering compensation (E: the lobe's albedo at n.v = 1)
    ("pbr", {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 0.0, "roughness": 1.0},
     0.96 / math.pi + 0.01 / math.pi * (1 + 0.04 * (1 / ROUGH_ALBEDO - 1))),
    # A rough metal reflects only specularly: F = base colour, and what single scattering loses comes back
    ("pbr", {"base_color": (0.8, 0.8, 0.8, 1.0), "metallic": 1.0, "roughness": 1.0},
     0.8 * 0.25 / math.pi * (1 + 0.8 * (1 / ROUGH_ALBEDO - 1))),
])
def test_brdfs_at_normal_incidence_match_their_formulas(renderer, effect, params, expected_over_e):
    size, illuminance = 64, 3.0
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1),
                 light=Light("directional", intensity=illuminance))
    camera = top_down_camera()
    frame = hdr(renderer, View(Scene([lambert_floor(effect, **params), sun, camera]), camera, msaa=0, ambient=DARK),
                (size, size))
    centre = frame[size // 2 - 1:size // 2 + 1, size // 2 - 1:size // 2 + 1, 0].mean()
    assert centre == pytest.approx(illuminance * expected_over_e, rel=0.01)


def shadow_scene(radius: float, light_kind: str = "directional", samples: int = 16):
    floor = lambert_floor()
    box = mesh_node("box", primitives.box((1.0, 1.0, 1.0)),
                    Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0, 0, 0)}),
                    translation=(0.0, 0.5, 0.0))
    settings = ShadowSettings(map_size=512, samples=samples, radius=radius)
    if light_kind == "directional":
        light = placed("sun", (5.0, 10.0, 0.0), (0, 0, 0), light=Light("directional", intensity=3.0,
                                                                         cast_shadows=True, shadow=settings))
    else:
        light = placed("spot", (0.6, 4.0, 0.0), (0, 0, 0), light=Light(
            "spot", intensity=40.0, outer_cone_angle=math.radians(50), cast_shadows=True, shadow=settings))
    camera = top_down_camera()
    return View(Scene([floor, box, light, camera]), camera, msaa=0, ambient=AmbientOptions((0.05,) * 3, (0.05,) * 3))


@pytest.mark.parametrize("kind", ["directional", "spot"])
def test_a_box_shadows_the_floor_behind_it(renderer, kind):
    size = 96
    frame = hdr(renderer, shadow_scene(1.0, kind), (size, size))
    # The light leans towards +x, so the shadow falls towards -x, past the box's -x face
    # (to x = -1 for the sun, -0.87 for the spot).
    shadowed = frame[top_down_pixel(-0.7, 0.0, size)][0]
    lit = frame[top_down_pixel(0.0, 1.2, size)][0]
    assert shadowed < 0.3 * lit


def test_the_penumbra_widens_with_the_filter_radius(renderer, artifacts):
    size = 128
    widths = []
    for radius in (0.5, 5.0):
        frame = hdr(renderer, shadow_scene(radius), (size, size))
        # A row across the shadow's far edge at x = -1 (the box top's edge, seen along the light).
        row = top_down_pixel(0.0, 0.0, size)[0]
        profile = frame[row, top_down_pixel(-1.8, 0.0, size)[1]:top_down_pixel(-0.55, 0.0, size)[1], 0]
        lo, hi = profile.min(), profile.max()
        widths.append(int(np.sum((profile > lo + 0.1 * (hi - lo)) & (profile < lo + 0.9 * (hi - lo)))))
    assert widths[1] > widths[0] >= 0, widths


def test_the_filter_takes_the_taps_asked_for(renderer):
    """One tap is the hardware's 2 x 2 comparison: a penumbra a texel or two
    wide whatever the radius; eight rotated-Poisson taps (the Ogre's) spread
    it over the radius, in more steps."""
    size = 128
    profiles = {}
    for samples in (1, 8):
        frame = hdr(renderer, shadow_scene(4.0, samples=samples), (size, size))
        row = top_down_pixel(0.0, 0.0, size)[0]
        profiles[samples] = frame[row - 4:row + 4, top_down_pixel(-1.8, 0.0, size)[1]:
                                  top_down_pixel(-0.55, 0.0, size)[1], 0]
    widths = {}
    for samples, profile in profiles.items():
        lo, hi = profile.min(), profile.max()
        widths[samples] = int(np.sum((profile > lo + 0.1 * (hi - lo)) & (profile < lo + 0.9 * (hi - lo))))
    assert widths[8] > 2 * widths[1]
    assert len(np.unique(np.round(profiles[8], 4))) > len(np.unique(np.round(profiles[1], 4)))


def own_copy(mesh: primitives.MeshData) -> primitives.MeshData:
    """The same mesh in arrays of its own (another geometry to the renderer)."""
    return primitives.MeshData(mesh.positions.copy(), mesh.normals.copy(), mesh.texcoords.copy(), mesh.indices.copy())


def cubes_scene(count: int, *, shared: bool = True, materials: int = 1):
    """count cubes in a row in front of the camera, another count behind it;
    ``shared``: one primitive for all, else each a geometry of its own."""
    box = primitives.box((0.3, 0.3, 0.3))
    palette = [Material("unlit", {"color": (0.2 + 0.1 * i, 0.5, 0.8, 1.0)}, double_sided=i % 2 == 1)
               for i in range(materials)]
    shared_primitives = [primitive(box, m) for m in palette]
    nodes = []
    for i in range(2 * count):
        z = -5.0 if i < count else 5.0
        material = i % materials
        prim = shared_primitives[material] if shared else primitive(own_copy(box), palette[material])
        nodes.append(Node(f"c{i}", translation=((i % count) * 0.4 - count * 0.2, 0.0, z), mesh=Mesh([prim])))
    camera = Node("camera", camera=Camera(fov_y=math.radians(90), near=0.1, far=50))
    return Scene(nodes + [camera]), camera


def test_stats_count_culling_instances_and_triangles(renderer, device):
    scene, camera = cubes_scene(20)
    target = RenderTarget(device, (96, 64), depth=None)
    stats = renderer.render(View(scene, camera, msaa=0), target)
    assert (stats.objects, stats.visible, stats.culled) == (40, 20, 20)
    assert (stats.draws, stats.instances, stats.triangles) == (1, 20, 20 * 12)
    assert stats.program_binds == 1 and stats.shadow_maps == 0 and stats.passes == 1
    assert set(stats.cpu_ms) >= {"transforms", "culling", "deform", "lights", "scene"}
    # State changes do not grow with the objects drawn: the same as for one cube.
    single, single_camera = cubes_scene(1)
    renderer.render(View(single, single_camera, msaa=0), target)
    one = renderer.render(View(single, single_camera, msaa=0), target).state_changes
    renderer.render(View(scene, camera, msaa=0), target)
    assert renderer.render(View(scene, camera, msaa=0), target).state_changes == one
    # materials 0 and 2 differ only in their colour, which rides with each instance: one batch;
    # material 1 is double-sided: another pipeline state, another batch
    scene3, camera3 = cubes_scene(20, materials=3)
    stats3 = renderer.render(View(scene3, camera3, msaa=0), target)
    assert (stats3.draws, stats3.instances) == (2, 20)
    target.release()


def test_a_frame_uploads_only_what_changed_and_no_padding(renderer, device):
    """FrameStats.uploaded_bytes: what the frame wrote to the GPU. Twenty static cubes drawn again
    upload the frame's and lights' blocks alone (each pass keeps its instance rows while its draws,
    their order and the rows are what they were); one cube moved, the pass uploads its rows again, the
    rows themselves (model and normal matrices, the colour), not the whole uniform block of padding
    the instance buffer keeps after its last batch (64 KB a pass, written every frame before)."""
    from demoengine.render.uniforms import INSTANCE_BASE_BYTES
    scene, camera = cubes_scene(20)
    target = RenderTarget(device, (96, 64), depth=None)
    try:
        first = renderer.render(View(scene, camera, msaa=0), target).uploaded_bytes
        again = renderer.render(View(scene, camera, msaa=0), target).uploaded_bytes
        scene.find("c3").translation = (0.0, 0.5, -5.0)
        moved = renderer.render(View(scene, camera, msaa=0), target)
        image = target.read()
    finally:
        target.release()
    assert again < 2048 < 20 * INSTANCE_BASE_BYTES <= moved.uploaded_bytes - again < 8 * 1024 < first + 64 * 1024
    fresh, fresh_target = Renderer(device), RenderTarget(device, (96, 64), depth=None)
    try:  # the kept rows drew what rows made afresh draw
        fresh.render(View(scene, camera, msaa=0), fresh_target)
        np.testing.assert_array_equal(fresh_target.read(), image)
    finally:
        fresh_target.release()
        fresh.release()


def test_warming_at_a_timelines_moments_compiles_what_its_later_frames_need(device):
    """Renderer.warm draws views once into a small target with the frames' formats: a material whose
    clear coat turns on later selects its program then, so a warm at both moments compiles both and the
    frames after compile nothing; a second warm compiles nothing; a view's viewport is left aside."""
    material = Material("pbr", {"base_color": (0.8, 0.3, 0.2, 1.0), "roughness": 0.4})
    scene = Scene([mesh_node("box", primitives.box((1.0, 1.0, 1.0)), material), top_down_camera()])
    camera = scene.find("top")

    def views():
        for coat in (0.0, 1.0):  # the timeline: no coat, then a coat
            material.params["clearcoat"] = coat
            yield View(scene, camera, msaa=0, viewport=(0, 0, 160, 90))
    renderer = Renderer(device)
    target = RenderTarget(device, (160, 90), color=("srgba8",), depth="depth24")  # drawn into directly
    try:
        assert renderer.warm(views(), target) >= 2
        assert renderer.warm(views(), target) == 0
        misses = device.programs.misses
        for view in views():
            renderer.render(view, target)
        assert device.programs.misses == misses
    finally:
        target.release()
        renderer.release()


def test_instancing_changes_nothing_in_the_image(renderer):
    shared, camera = cubes_scene(15)
    distinct, camera2 = cubes_scene(15, shared=False)
    a = renderer.render_image(View(shared, camera), (96, 64))
    b = renderer.render_image(View(distinct, camera2), (96, 64))
    np.testing.assert_array_equal(a, b)
    assert np.count_nonzero(a[..., 2]) > 50


def test_more_instances_than_one_batch_holds(renderer, device):
    capacity = renderer.variants.capacity(1)  # the unlit colour rides with each instance
    scene, camera = cubes_scene(capacity + 10)
    target = RenderTarget(device, (64, 64), depth=None)
    stats = renderer.render(View(scene, camera, msaa=0), target)
    visible = stats.visible
    assert stats.draws == math.ceil(visible / capacity) and stats.instances == visible
    target.release()


def quad(name, z, color):
    mesh = primitives.plane((2.0, 2.0))
    material = Material("unlit", {"color": color}, alpha_mode="blend", double_sided=True)
    return mesh_node(name, mesh, material, translation=(0, 0, z), rotation=transforms.quaternion_from_axis_angle((1, 0, 0), math.pi / 2))


def test_blended_surfaces_are_drawn_back_to_front(renderer):
    near, far = quad("near", -2.0, (1.0, 0.0, 0.0, 0.5)), quad("far", -3.0, (0.0, 0.0, 1.0, 0.5))
    camera = Node("camera", camera=Camera(near=0.1, far=10))
    frame = hdr(renderer, View(Scene([near, far, camera]), camera, msaa=0), (32, 32))
    # far first: blue * 0.5; then near over it: red * 0.5 + that * 0.5
    np.testing.assert_allclose(frame[16, 16, :3], [0.5, 0.0, 0.25], atol=2e-3)


def test_resources_are_released_when_scene_objects_go(renderer):
    scene, camera = cubes_scene(5, shared=False)
    renderer.render_image(View(scene, camera), (32, 32))
    # made lazily: only the 5 in view, 4 buffers each (position, normal, uv, indices)
    assert renderer.resources.counts()["buffers"] == 5 * 4
    for node in [n for n in scene.nodes if n.mesh is not None][:4]:
        scene.remove(node)
    del node
    gc.collect()
    renderer.render_image(View(scene, camera), (32, 32))
    assert renderer.resources.counts()["buffers"] == 4


def test_primitives_sharing_arrays_share_buffers_and_batch(renderer, device):
    box = primitives.box((0.3, 0.3, 0.3))
    nodes = [Node(f"c{i}", translation=(i * 0.4 - 1.0, 0.0, -2.0),
                  mesh=Mesh([primitive(box, Material("unlit", {"color": (i / 5, 0.5, 1.0, 1.0)}))]))
             for i in range(6)]
    camera = Node("camera", camera=Camera(fov_y=math.radians(90), near=0.1, far=50))
    target = RenderTarget(device, (64, 64), color=("srgba8",))
    stats = renderer.render(View(Scene(nodes + [camera]), camera, msaa=0), target)
    image = target.read()
    target.release()
    assert renderer.resources.counts()["buffers"] == 4 and (stats.draws, stats.instances) == (1, 6)
    # each cube its own colour: red rises with i along the row
    reds = [int(image[32, int(((i * 0.4 - 1.0) / 2.0 + 1) * 32), 0]) for i in range(6)]
    assert reds == sorted(reds) and reds[-1] - reds[0] > 150


def test_new_values_of_a_primitive_are_written_into_its_buffers(renderer):
    scene, camera = cubes_scene(1, shared=False)
    scene.find("c0").translation = (0.0, 0.0, -1.5)
    cube = scene.find("c0").mesh.primitives[0]
    first = renderer.render_image(View(scene, camera, msaa=0), (32, 32))
    buffers = renderer.resources.counts()
    cube.set_attribute("POSITION", cube.attributes["POSITION"] * 2.0)  # another array, the same layout
    second = renderer.render_image(View(scene, camera, msaa=0), (32, 32))
    assert np.count_nonzero(second[..., 2]) > 2 * np.count_nonzero(first[..., 2])
    assert renderer.resources.counts() == buffers  # written in place: no buffer or vertex array more
    positions = cube.attributes["POSITION"]
    positions *= 0.25  # edited in place, then said so
    cube.set_attribute("POSITION", positions)
    third = renderer.render_image(View(scene, camera, msaa=0), (32, 32))
    assert np.count_nonzero(third[..., 2]) < np.count_nonzero(first[..., 2])


def test_render_image_keeps_its_target_and_the_views_samples(renderer, device):
    scene, camera = cubes_scene(1)
    renderer.render_image(View(scene, camera), (32, 16))
    target = renderer.image_target
    renderer.render_image(View(scene, camera), (40, 20))
    assert renderer.image_target is target and target.size == (40, 20) and target.is_srgb
    assert renderer.samples_of(View(scene, camera)) == renderer.default_msaa
    assert renderer.default_msaa == (0 if device.capabilities.is_software else min(4, device.capabilities.max_samples))
    assert renderer.samples_of(View(scene, camera, msaa=16)) == device.capabilities.max_samples
    renderer.render_image(View(scene, camera, msaa=2), (40, 20))
    assert renderer.image_target.samples == 2


def test_a_frame_knows_how_deep_what_is_in_view_reaches(renderer):
    scene, camera = cubes_scene(3)  # cubes 0.3 m wide at z = -5 in view, and behind the camera
    frame = renderer.prepare(View(scene, camera), (32, 32))
    assert frame.depth_range() == pytest.approx((5.0 - 0.15, 5.0 + 0.15))
    camera.translation = (0.0, 0.0, 20.0)  # everything behind it now... in front; turn it away
    camera.rotation = transforms.quaternion_from_axis_angle((0, 1, 0), math.pi)
    assert renderer.prepare(View(scene, camera), (32, 32)).depth_range() is None


def test_viewport_layers_and_visibility(renderer, device):
    scene, camera = cubes_scene(1)
    cube = scene.find("c0")
    cube.translation, cube.scale = (0.0, 0.0, -2.0), (4.0, 4.0, 4.0)
    target = RenderTarget(device, (64, 64), depth=None)
    target.clear(color=(1.0, 0.0, 0.0, 1.0))
    renderer.render(View(scene, camera, viewport=(0, 0, 32, 32), msaa=0), target)
    image = target.read()
    np.testing.assert_array_equal(image[:32, :, 0], 255)           # the top half was not touched
    np.testing.assert_array_equal(image[32:, 32:, 0], 255)         # nor the bottom-right
    assert np.count_nonzero(image[32:, :32, 2]) > 20                 # the cube, in the bottom-left
    assert renderer.render(View(scene, camera, layers=2), target).visible == 0
    cube.visible = False
    assert renderer.render(View(scene, camera), target).visible == 0
    target.release()


def test_animated_material_parameters_reach_the_shader(renderer):
    scene, camera = cubes_scene(1)
    cube = scene.find("c0")
    cube.translation = (0.0, 0.0, -1.0)
    material = cube.mesh.primitives[0].material
    animation = Animation([Channel(AnimationSampler([0.0, 1.0], [[0, 0, 0, 1], [1, 1, 0, 1]]), material, "params/color")])
    for t, expected in ((0.0, (0, 0)), (1.0, (255, 255))):
        animation.apply(t)
        image = renderer.render_image(View(scene, camera, msaa=0), (16, 16))
        assert tuple(image[8, 8, :2]) == expected


def test_texture_transform_offsets_the_pattern(renderer):
    board = Texture(checkerboard(2, 2, (255, 255, 255, 255), (0, 0, 0, 255)), name="board")
    camera = top_down_camera(1.0)
    images = []
    for offset in (0.0, 0.5):
        nearest = TextureSampler(filter="nearest", mipmaps=False)
        material = Material("unlit", textures={"color_map": TextureRef(board, nearest, offset=(offset, 0.0))})
        floor = mesh_node("floor", primitives.plane((2.0, 2.0)), material)
        images.append(renderer.render_image(View(Scene([floor, camera]), camera, msaa=0), (32, 32)))
    # The top-left quarter shows the board's top-left square, white; shifted by half, the black one.
    assert images[0][8, 8, 0] == 255 and images[1][8, 8, 0] == 0


def test_double_sided_and_alpha_mask(renderer):
    camera = Node("camera", camera=Camera(near=0.1, far=10))
    results = {}
    for double_sided in (False, True):
        material = Material("unlit", double_sided=double_sided)
        plane = mesh_node("plane", primitives.plane((2.0, 2.0)), material, translation=(0, 0, -2),
                          rotation=transforms.quaternion_from_axis_angle((1, 0, 0), -math.pi / 2))  # faces away
        results[double_sided] = renderer.render_image(View(Scene([plane, camera]), camera, msaa=0), (16, 16))[8, 8, 0]
    assert results == {False: 0, True: 255}
    for alpha, drawn in ((0.3, False), (0.7, True)):
        material = Material("unlit", {"color": (1.0, 1.0, 1.0, alpha)}, alpha_mode="mask", alpha_cutoff=0.5)
        plane = mesh_node("plane", primitives.plane((2.0, 2.0)), material, translation=(0, 0, -2),
                          rotation=transforms.quaternion_from_axis_angle((1, 0, 0), math.pi / 2))
        pixel = renderer.render_image(View(Scene([plane, camera]), camera, msaa=0), (16, 16))[8, 8, 0]
        assert (pixel > 0) == drawn


def normal_map(n):
    texel = np.round((np.asarray(n) * 0.5 + 0.5) * 255).astype(np.uint8)
    return Texture(np.tile(np.r_[texel, 255].astype(np.uint8), (4, 4, 1)), colorspace="linear")


@pytest.mark.parametrize("tangents", [True, False], ids=["vertex-tangents", "derivative-frame"])
def test_normal_maps_tilt_the_shading_normal(renderer, tangents):
    size = 32
    tilted = np.array([0.6, 0.0, 0.8])  # tangent space: towards +u (world +x) on the floor
    sun_direction = np.array([0.6, 0.8, 0.0])  # towards the light
    sun = placed("sun", sun_direction * 10, (0, 0, 0), light=Light("directional", intensity=2.0))
    camera = top_down_camera(1.0)
    values = {}
    for name, texture in (("flat", normal_map([0, 0, 1])), ("tilted", normal_map(tilted))):
        material = Material("blinn_phong", {"diffuse": (1, 1, 1), "specular": (0, 0, 0)},
                            {"normal_map": TextureRef(texture)})
        floor = Node("floor", mesh=Mesh([primitive(primitives.plane((2.0, 2.0)), material, tangents=tangents)]))
        frame = hdr(renderer, View(Scene([floor, sun, camera]), camera, msaa=0, ambient=DARK), (size, size))
        values[name] = frame[size // 2, size // 2, 0]
    stored = (np.round((tilted * 0.5 + 0.5) * 255) / 255) * 2 - 1
    world_normal = np.array([stored[0], stored[2], -stored[1]])  # t = +x, b = -z, n = +y
    world_normal /= np.linalg.norm(world_normal)
    assert values["flat"] == pytest.approx(2.0 / math.pi * 0.8, rel=0.01)
    assert values["tilted"] == pytest.approx(2.0 / math.pi * float(world_normal @ sun_direction), rel=0.02)


def test_gpu_timing_and_unknown_parameters(device):
    r = Renderer(device, timing=True)
    scene, camera = cubes_scene(2)
    target = RenderTarget(device, (32, 32), depth=None)
    stats = r.render(View(scene, camera), target)
    assert set(stats.gpu_ms) == {"shadows", "scene", "post"}
    assert all(v is not None and v >= 0 for v in stats.gpu_ms.values())
    with pytest.raises(ConfigError, match="colour"):
        scene.find("c0").mesh.primitives[0].material.params["colour"] = 1.0
    target.release()
    r.release()


def test_a_primitive_without_material_uses_the_default(renderer):
    box = primitives.box()
    node = Node("plain", mesh=Mesh([Primitive({"POSITION": box.positions, "NORMAL": box.normals}, box.indices)]),
                translation=(0, 0, -3))
    camera = Node("camera", camera=Camera())
    sun = placed("sun", (0, 0, 10), (0, 0, 0), light=Light(intensity=3.0))
    image = renderer.render_image(View(Scene([node, camera, sun]), camera), (16, 16))
    assert image[8, 8, 0] > 100


@pytest.mark.parametrize("surface", ["blinn_phong", "pbr"])
def test_an_orthographic_view_sees_every_pixel_down_its_axis(renderer, surface):
    """A plane square to an orthographic camera, lit by a directional light:
    n, l and v are the same at every pixel, so is the highlight (seen from
    the camera's position instead, v would turn across the plane)."""
    params = {"diffuse": (0.0, 0.0, 0.0), "specular": (1.0, 1.0, 1.0), "shininess": 64.0} \
        if surface == "blinn_phong" else {"base_color": (1.0, 1.0, 1.0, 1.0), "metallic": 1.0, "roughness": 0.3}
    plane = mesh_node("plane", primitives.plane((4.0, 4.0)), Material(surface, params),
                      rotation=transforms.quaternion_from_axis_angle((1, 0, 0), math.pi / 2))
    camera = placed("camera", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
                    camera=Camera(projection="orthographic", xmag=1.5, ymag=1.5, near=0.1, far=5.0))
    sun = placed("sun", (0.3, 0.0, 1.0), (0.0, 0.0, 0.0), light=Light("directional", intensity=2.0))
    view = View(Scene([plane, camera, sun]), camera, ambient=AmbientOptions((0.0,) * 3, (0.0,) * 3))
    image = hdr(renderer, view, (32, 32))[..., :3]
    assert image.mean() > 0.01
    assert np.ptp(image) < 1e-3 * image.max()


@pytest.mark.parametrize("params", [
    {"ior": 1.5}, {"ior": 2.0}, {"ior": 1.5, "specular": 0.5, "specular_color": (1.0, 0.5, 0.25)},
    {"ior": 0.0, "specular_color": (0.2, 0.4, 0.6)},  # ior 0: F0 = the specular colour (spec-gloss conversions)
])
def test_ior_and_specular_set_the_dielectrics_fresnel(renderer, params):
    """KHR_materials_ior and KHR_materials_specular at normal incidence, against their formulas in NumPy:
    F0 = min(((ior - 1) / (ior + 1))^2 specular_color, 1) specular, reflecting (1 - F0) c / pi + F0 D V k
    per channel, D = 1 / (pi alpha^2), V = 1/4, k the multiple-scattering compensation."""
    size, illuminance, roughness = 32, 3.0, 0.5
    colour = np.array([0.5, 0.6, 0.7])
    material = {"base_color": (*colour, 1.0), "metallic": 0.0, "roughness": roughness, **params}
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1),
                 light=Light("directional", intensity=illuminance))
    camera = top_down_camera()
    frame = hdr(renderer, View(Scene([lambert_floor("pbr", **material), sun, camera]), camera, msaa=0, ambient=DARK),
                (size, size))
    centre = frame[size // 2 - 1:size // 2 + 1, size // 2 - 1:size // 2 + 1, :3].reshape(-1, 3).mean(axis=0)
    ior = params["ior"]
    f0 = np.minimum(((ior - 1) / (ior + 1)) ** 2 * np.asarray(params.get("specular_color", (1.0,) * 3)), 1.0) \
        * params.get("specular", 1.0)
    alpha = roughness ** 2
    albedo = float(sum(ggx_split_sum(0.999, roughness, samples=400_000)))
    expected = (1 - f0) * colour / math.pi + f0 / (math.pi * alpha ** 2) * 0.25 * (1 + f0 * (1 / albedo - 1))
    np.testing.assert_allclose(centre, illuminance * expected, rtol=0.015)


@pytest.mark.parametrize("coat,coat_roughness", [(1.0, 0.5), (0.5, 0.3)])
def test_a_clear_coat_adds_its_lobe_and_dims_what_is_under_it(renderer, coat, coat_roughness):
    """KHR_materials_clearcoat at normal incidence against its formula in NumPy: the base (a rough
    dielectric) times 1 - coat Fc, plus coat Fc D_c V, with Fc = 0.04, D_c = 1 / (pi alpha_c^2), V = 1/4;
    without a coat the program has no coat code at all."""
    size, illuminance, colour = 32, 3.0, np.array([0.5, 0.6, 0.7])
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1),
                 light=Light("directional", intensity=illuminance))
    camera = top_down_camera()
    material = {"base_color": (*colour, 1.0), "metallic": 0.0, "roughness": 1.0, "clearcoat": coat,
                "clearcoat_roughness": coat_roughness}
    frame = hdr(renderer, View(Scene([lambert_floor("pbr", **material), sun, camera]), camera, msaa=0, ambient=DARK),
                (size, size))
    centre = frame[size // 2 - 1:size // 2 + 1, size // 2 - 1:size // 2 + 1, :3].reshape(-1, 3).mean(axis=0)
    base = 0.96 * colour / math.pi + 0.04 * 0.25 / math.pi * (1 + 0.04 * (1 / ROUGH_ALBEDO - 1))
    lobe = 0.04 / (math.pi * coat_roughness ** 4) * 0.25
    np.testing.assert_allclose(centre, illuminance * (base * (1 - coat * 0.04) + coat * lobe), rtol=0.015)
    coated = {v.features for v, _ in renderer.variants.compiled() if v.surface == "pbr"}
    assert ("HAS_CLEARCOAT",) in coated


def test_a_coat_given_to_a_drawn_material_is_compiled_in(renderer):
    """A feature parameter changed on a material already drawn selects the program with the feature: the
    group's state is not kept past the change (a coat of 1 and roughness 0.3 more than doubles the
    centre's radiance)."""
    size = 16
    floor = lambert_floor("pbr", base_color=(0.5, 0.5, 0.5, 1.0), metallic=0.0, roughness=1.0,
                          clearcoat_roughness=0.3)
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1), light=Light("directional", intensity=3.0))
    camera = top_down_camera()
    view = View(Scene([floor, sun, camera]), camera, msaa=0, ambient=DARK)
    plain = hdr(renderer, view, (size, size))[size // 2, size // 2, 0]
    floor.mesh.primitives[0].material.params["clearcoat"] = 1.0
    coated = hdr(renderer, view, (size, size))[size // 2, size // 2, 0]
    assert coated > 2.0 * plain
