"""Surface declarations and what the renderer generates from them: the
std140 parameter block, the per-instance slots, texture slots of every
kind, program variants; each value read back through a shader."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.colorspace import srgb_decode
from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.params import Param, TextureSlot
from demoengine.render import Renderer, View
from demoengine.render.layout import SurfaceLayout, surface_layout
from demoengine.render.uniforms import INSTANCE_BASE_BYTES
from demoengine.render.variants import ProgramVariants, Variant, fragment_source, instance_capacity
from demoengine.scene import Material, Scene, Texture, TextureRef, TextureSampler
from demoengine.surfaces import PBR, UNLIT, Surface, find_surface, get_surface, register_surface, surface_names

from scenes import hdr_frame, mesh_node, top_down_camera

PROBE_GLSL = """#pragma once
// Writes one declared input per pixel column, so a test reads them all back.
vec4 g_out;

float surface_prepare() {
    int column = int(gl_FragCoord.x);
    g_out = vec4(0.0);
    if (column == 0) g_out = vec4(u_f, float(u_i) / 100.0, u_b ? 1.0 : 0.0, float(u_e) / 10.0);
    if (column == 1) g_out = vec4(u_v2, 0.0, 0.0);
    if (column == 2) g_out = vec4(u_v3, 0.0);
    if (column == 3) g_out = u_v4;
    if (column == 4) g_out = u_c4;
    if (column == 5) g_out = vec4(u_v4.w, u_c4.w, u_g, 0.0);
#ifdef HAS_FLAT
    if (column == 6) g_out = texture(u_flat, slot_uv(FLAT_UV, u_flat_transform));
#endif
#ifdef HAS_CUBE
    if (column == 7) g_out = texture(u_cube, vec3(1.0, 0.0, 0.0));
#endif
#ifdef HAS_LAYERS
    if (column == 8) g_out = texture(u_layers, vec3(0.5, 0.5, 2.0));
#endif
#ifdef HAS_VOLUME
    if (column == 9) g_out = texture(u_volume, vec3(0.5, 0.5, 0.75));
#endif
    return 1.0;
}

vec3 surface_shade() {
    return g_out.rgb;
}
"""

PROBE = Surface(
    "probe", "test/probe.glsl", lit=False,
    params=(Param("f", "float", 0.0), Param("i", "int", 0, range=(0, 100)), Param("b", "bool", False),
            Param("v2", "vec2", (0.0, 0.0)), Param("v3", "vec3", (0.0, 0.0, 0.0)),
            Param("v4", "vec4", (0.0, 0.0, 0.0, 0.0)), Param("c4", "color4", (0.0, 0.0, 0.0, 0.0), per_instance=True),
            Param("g", "float", 0.0, per_instance=True), Param("e", "enum", "a", choices=("a", "b", "c", "d"))),
    textures=(TextureSlot("flat", "2d", "srgb"), TextureSlot("cube", "cube", "linear"),
              TextureSlot("layers", "array", "srgb"), TextureSlot("volume", "3d", "linear")))
NEAREST = TextureSampler(filter="nearest", mipmaps=False)


@pytest.fixture
def renderer(device):
    register_surface(PROBE)
    device.shaders.add_source("test/probe.glsl", PROBE_GLSL)
    r = Renderer(device)
    yield r
    r.release()


def probe_values(renderer, material) -> np.ndarray:
    """The probe surface's columns, drawn on a plane that fills a 10 x 1 view."""
    camera = top_down_camera(1.0)
    camera.camera.xmag, camera.camera.ymag = 1.0, 0.1
    floor = mesh_node("floor", primitives.plane((2.0, 2.0)), material)
    view = View(Scene([floor, camera]), camera, msaa=0)
    return hdr_frame(renderer, view, (10, 1))[0].astype(np.float64)


def test_every_parameter_kind_reaches_the_shader_where_the_layout_put_it(renderer):
    values = {"f": 0.75, "i": 25, "b": True, "e": "c", "v2": (0.25, 0.5), "v3": (0.125, 0.25, 0.375),
              "v4": (1.0, 2.0, 3.0, 0.625), "c4": (0.5, 0.25, 0.75, 0.875), "g": 0.375}
    columns = probe_values(renderer, Material("probe", values))
    np.testing.assert_allclose(columns[0, :3], [0.75, 0.25, 1.0], atol=1e-3)
    np.testing.assert_allclose(columns[1, :2], [0.25, 0.5], atol=1e-3)
    np.testing.assert_allclose(columns[2, :3], [0.125, 0.25, 0.375], atol=1e-3)
    np.testing.assert_allclose(columns[3, :3], [1.0, 2.0, 3.0], atol=1e-3)
    np.testing.assert_allclose(columns[4, :3], [0.5, 0.25, 0.75], atol=1e-3)
    np.testing.assert_allclose(columns[5, :3], [0.625, 0.875, 0.375], atol=1e-3)  # the w components, and g
    defaults = probe_values(renderer, Material("probe", {"e": "d"}))
    assert defaults[0, 2] == 0.0 and defaults[4, :3].max() == 0.0  # declared defaults fill in


def test_texture_slots_of_every_kind_are_sampled(renderer):
    flat = np.full((2, 2, 4), (128, 64, 32, 255), np.uint8)
    cube = np.zeros((6, 2, 2, 3), np.uint8)
    cube[0] = (200, 100, 50)  # the +X face
    layers = np.zeros((3, 2, 2, 4), np.uint8)
    layers[2] = (64, 128, 192, 255)
    volume = np.zeros((2, 2, 2, 3), np.uint8)
    volume[1] = (10, 20, 30)
    textures = {"flat": TextureRef(Texture(flat), NEAREST), "cube": TextureRef(Texture(cube, kind="cube",
                                                                                          colorspace="linear"), NEAREST),
                "layers": TextureRef(Texture(layers, kind="array"), NEAREST),
                "volume": TextureRef(Texture(volume, kind="3d", colorspace="linear"), NEAREST)}
    columns = probe_values(renderer, Material("probe", textures=textures))
    np.testing.assert_allclose(columns[6, :3], srgb_decode(np.array([128, 64, 32]) / 255), atol=2e-3)
    np.testing.assert_allclose(columns[7, :3], np.array([200, 100, 50]) / 255, atol=2e-3)
    np.testing.assert_allclose(columns[8, :3], srgb_decode(np.array([64, 128, 192]) / 255), atol=2e-3)
    np.testing.assert_allclose(columns[9, :3], np.array([10, 20, 30]) / 255, atol=2e-3)


def test_a_texture_of_another_kind_than_its_slot_is_refused(renderer):
    wrong = Material("probe", textures={"cube": TextureRef(Texture(np.zeros((2, 2, 3), np.uint8)))})
    with pytest.raises(ConfigError, match="takes a cube texture"):
        probe_values(renderer, wrong)


def test_the_std140_layout_aligns_each_member():
    layout = SurfaceLayout(Surface("aligned", "x.glsl", params=(
        Param("a", "float", 0.0), Param("b", "vec3", (0.0, 0.0, 0.0)), Param("c", "float", 0.0),
        Param("d", "vec2", (0.0, 0.0)), Param("k", "color4", (0.0, 0.0, 0.0, 0.0), per_instance=True),
        Param("m", "float", 0.0, per_instance=True), Param("n", "vec3", (0.0, 0.0, 0.0), per_instance=True)),
        textures=(TextureSlot("map"), TextureSlot("sky", "cube"))))
    offsets = {name: layout.block.offset(name) for name in layout.block.member_names}
    # a float at 0, a vec3 aligned to 16, a float packed after it, a vec2 aligned to 8,
    # then the 2D slot's mat3 (three vec4 columns) at 48, and the cutoff after it
    assert offsets == {"u_a": 0, "u_b": 16, "u_c": 28, "u_d": 32, "u_map_transform": 48, "u_alpha_cutoff": 96}
    assert "    mat3 u_map_transform;" in layout.glsl and "    vec3 u_b;" in layout.glsl
    assert layout.block.size == 112
    slots = {s.param.name: (s.slot, s.swizzle) for s in layout.instance_slots}
    assert slots == {"k": (0, "xyzw"), "m": (1, "x"), "n": (1, "yzw")} and layout.slot_count == 2
    assert layout.instance_bytes == INSTANCE_BASE_BYTES + 32
    np.testing.assert_array_equal(layout.pack_instance({"k": (1, 2, 3, 4), "m": 5.0, "n": (6, 7, 8)}),
                                  [1, 2, 3, 4, 5, 6, 7, 8])
    assert "uniform samplerCube u_sky;" in layout.glsl and "#define u_n (v_instance[1].yzw)" in layout.glsl


def test_the_block_holds_the_texture_transform_and_the_cutoff():
    layout = surface_layout(UNLIT)
    material = Material("unlit", textures={"color_map": TextureRef(Texture(np.zeros((2, 2, 3), np.uint8)),
                                                                   offset=(0.5, 0.25), scale=(2.0, 3.0))},
                        alpha_cutoff=0.375)
    data = np.frombuffer(layout.pack_block(material), np.float32)
    by_name = {name: layout.block.offset(name) // 4 for name in layout.block.member_names}
    columns = data[by_name["u_color_map_transform"]:][:12].reshape(3, 4)[:, :3]
    np.testing.assert_allclose(columns.T, [[2.0, 0.0, 0.5], [0.0, 3.0, 0.25], [0.0, 0.0, 1.0]])
    assert data[by_name["u_alpha_cutoff"]] == 0.375
    assert surface_layout(UNLIT) is layout  # made once per declaration


def test_a_changed_declaration_gets_a_generated_file_of_its_own():
    first = SurfaceLayout(Surface("changing", "x.glsl", params=(Param("a", "float", 0.0),)))
    second = SurfaceLayout(Surface("changing", "x.glsl", params=(Param("a", "vec2", (0.0, 0.0)),)))
    assert first.include != second.include and first.include.startswith("generated/changing-")
    name, text = fragment_source(PROBE, surface_layout(PROBE))
    assert name.endswith(".frag.glsl") and text.index(surface_layout(PROBE).include) < text.index("test/probe.glsl")


def test_variant_defines_name_every_axis():
    variant = Variant("depth", "pbr", frozenset({"NORMAL", "TEXCOORD_0"}), 1, (("base_color_map", 0),), "mask",
                      True, (), 0, morph_targets=4, morph_attributes=("POSITION", "NORMAL"), skin_influences=8)
    defines = variant.defines(512)
    assert {k: v for k, v in defines.items() if v is not None and v is not False} == {
        "HAS_NORMAL": True, "HAS_TEXCOORD_0": True, "INSTANCE_SLOTS": 1, "INSTANCE_CAPACITY": 512,
        "HAS_BASE_COLOR_MAP": True, "BASE_COLOR_MAP_UV": 0, "ALPHA_MASK": True, "DOUBLE_SIDED": True,
        "PASS_DEPTH": True, "MORPH_TARGETS": 4, "MORPH_PAIRS": 2, "MORPH_LAYERS": 2, "MORPH_POSITION": 0, "MORPH_NORMAL": 1,
        "SKIN_INFLUENCES": 8, "JOINT_TEXELS_PER_ROW": 3072}
    lit = Variant("color", "pbr", lights=(2, 0, 1), shadows=1).defines(64)
    assert (lit["LIGHT_COUNT"], lit["LIGHT_KINDS"], lit["SHADOW_COUNT"], lit["PASS_DEPTH"]) == (3, "2,0,1", 1, False)
    assert instance_capacity(128, 65536) == 512 and instance_capacity(64, 1 << 20) == 1024
    with pytest.raises(ConfigError, match="pass kind"):
        Variant("velocity", "pbr")


def test_variants_share_programs_and_opaque_depth_needs_no_fragment_stage(device):
    variants = ProgramVariants(device)
    colour = variants.program(Variant("color", "pbr", frozenset({"NORMAL"}), 1, lights=(0,)), PBR, surface_layout(PBR))
    assert colour is variants.program(Variant("color", "pbr", frozenset({"NORMAL"}), 1, lights=(0,)), PBR,
                                      surface_layout(PBR))
    depth = variants.program(Variant("depth", None, instance_slots=1), None, None)
    assert "fragment" not in depth.sources and "u_shadow_maps" not in colour.uniforms
    shadowed = variants.program(Variant("color", "pbr", frozenset({"NORMAL"}), 1, lights=(2, 0), shadows=1), PBR,
                                surface_layout(PBR))
    assert shadowed.uniforms["u_shadow_maps"].array_length == 1
    assert variants.capacity(1) == instance_capacity(INSTANCE_BASE_BYTES + 16, device.capabilities.max_uniform_block_size)


def test_the_registry_finds_surfaces_by_name():
    assert {"unlit", "blinn_phong", "pbr"} <= set(surface_names())
    assert get_surface("pbr") is PBR and find_surface("no such") is None
    with pytest.raises(ConfigError, match="no surface called"):
        get_surface("no such")


def test_declarations_check_materials_and_fill_defaults():
    assert [p.name for p in PBR.instance_params] == ["base_color"]
    assert "metallic" in [p.name for p in PBR.uniform_params]
    assert PBR.value({}, "roughness") == 1.0 and PBR.value({"roughness": 0.25}, "roughness") == 0.25
    assert PBR.slot("normal_map").colorspace == "linear" and PBR.param("emissive").kind == "color3"
    with pytest.raises(ConfigError, match="no texture slot"):
        PBR.slot("bump_map")
    material = Material("pbr")
    with pytest.raises(ConfigError, match="roughness = 2"):
        material.params["roughness"] = 2.0
    with pytest.raises(ConfigError, match="declares a name twice"):
        Surface("twice", "x.glsl", params=(Param("a", "float", 0.0),), textures=(TextureSlot("a"),))
    with pytest.raises(ConfigError, match="base_color names no parameter"):
        Surface("odd", "x.glsl", base_color="colour")
    unregistered = Material("later", {"anything": 1.0})  # checked when drawn, once registered
    assert unregistered.params["anything"] == 1.0


def quads_view(front_material, back_material, *, gap: float = 0.5):
    """Two 2 x 2 m quads facing the camera, the second ``gap`` metres behind the first."""
    from demoengine.geometry import transforms
    from demoengine.scene import Camera, Node
    upright = transforms.rotation((1, 0, 0), np.pi / 2)
    front = mesh_node("front", primitives.plane((2.0, 2.0)), front_material,
                      matrix=transforms.translation((0.0, 0.0, -2.0)) @ upright)
    back = mesh_node("back", primitives.plane((2.0, 2.0)), back_material,
                     matrix=transforms.translation((0.0, 0.0, -2.0 - gap)) @ upright)
    camera = Node("camera", camera=Camera(fov_y=np.radians(40), near=0.1, far=10.0))
    return View(Scene([front, back, camera]), camera, msaa=0)


def centre(renderer, view) -> np.ndarray:
    return hdr_frame(renderer, view, (8, 8))[4, 4].astype(np.float64)


def test_a_surfaces_declared_pipeline_state_is_drawn_with(renderer):
    from dataclasses import replace
    red, blue = (1.0, 0.0, 0.0, 0.5), (0.0, 0.0, 1.0, 1.0)
    register_surface(replace(UNLIT, name="unlit_additive", blend="additive"))
    added = centre(renderer, quads_view(Material("unlit_additive", {"color": red}, alpha_mode="blend"),
                                        Material("unlit", {"color": blue})))
    np.testing.assert_allclose(added[:3], [1.0, 0.0, 1.0], atol=1e-3)  # red added over blue, not blended
    register_surface(replace(UNLIT, name="unlit_front", cull="front"))
    culled = centre(renderer, quads_view(Material("unlit_front", {"color": red}), Material("unlit", {"color": blue})))
    np.testing.assert_allclose(culled[:3], [0.0, 0.0, 1.0], atol=1e-3)  # its front faces culled: blue shows
    register_surface(replace(UNLIT, name="unlit_on_top", depth_test=False))
    # in the mask pass, after the nearer opaque quad, and not depth tested: it covers it
    on_top = centre(renderer, quads_view(Material("unlit", {"color": red}),
                                         Material("unlit_on_top", {"color": blue}, alpha_mode="mask")))
    np.testing.assert_allclose(on_top[:3], [0.0, 0.0, 1.0], atol=1e-3)
    register_surface(replace(UNLIT, name="unlit_decal", polygon_offset=(-1.0, -64.0)))
    decal = centre(renderer, quads_view(Material("unlit", {"color": red}),
                                        Material("unlit_decal", {"color": blue}, alpha_mode="mask"),
                                        gap=0.0))  # coplanar and drawn after it: only the offset decides
    np.testing.assert_allclose(decal[:3], [0.0, 0.0, 1.0], atol=1e-3)
    register_surface(replace(UNLIT, name="unlit_no_depth_write", depth_write=False))
    # the nearer quad leaves no depth, so the farther one, drawn after it (the mask pass), passes the test
    behind = centre(renderer, quads_view(Material("unlit_no_depth_write", {"color": red}),
                                         Material("unlit", {"color": blue}, alpha_mode="mask")))
    np.testing.assert_allclose(behind[:3], [0.0, 0.0, 1.0], atol=1e-3)
    written = centre(renderer, quads_view(Material("unlit", {"color": red}),
                                          Material("unlit", {"color": blue}, alpha_mode="mask")))
    np.testing.assert_allclose(written[:3], [1.0, 0.0, 0.0], atol=1e-3)
