"""Pass kinds as data: the table's rows drive the variants, the executor and
the pipeline state, so a new kind is one row plus its GLSL (a test adds one
and draws with it); the target pool's keying and lifetime; the capture
target's shape."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.render import AmbientOptions, View
from demoengine.render.capture import CAPTURE_WIDTH, capture_size
from demoengine.render.pass_kinds import PASS_KINDS, PassKind
from demoengine.render.passes import PassKey
from demoengine.render.queue import plan_batches
from demoengine.render.targets import TargetPool, TargetSpec
from demoengine.render.uniforms import pack_frame
from demoengine.render.variants import Variant
from demoengine.scene import Camera, Light, Material, Node, Scene

from scenes import mesh_node

SHADERS = Path(__file__).resolve().parents[1] / "demoengine" / "shaders"


def test_every_kinds_define_is_read_by_the_shaders():
    text = "\n".join(p.read_text() for p in SHADERS.rglob("*.glsl"))
    defines = [kind.define for kind in PASS_KINDS.values() if kind.define is not None]
    assert defines and all(define in text for define in defines)
    assert all(kind.fixed_fragment is None or (SHADERS / kind.fixed_fragment).is_file() for kind in PASS_KINDS.values())
    with pytest.raises(ConfigError, match="selects 'everything'"):
        PassKind("broken", "everything", shaded=False, fragment="surface", define=None, surface_state=False)


def test_each_kind_filters_the_axes_it_does_not_compile():
    full = dict(attributes=frozenset({"NORMAL", "TEXCOORD_0", "TANGENT", "_RIBBON"}), instance_slots=1,
                textures=(("base_color_map", 0), ("displacement_map", 0)), alpha_mode="opaque", double_sided=True,
                lights=(0, 2), shadows=1, masks=1, environment=True)
    color = Variant("color", "pbr", **full)
    assert color.filtered() == color
    depth = Variant("depth", "pbr", **full).filtered()
    assert (depth.surface, depth.lights, depth.shadows, depth.masks, depth.environment, depth.double_sided) == (
        None, (), 0, 0, False, False)
    assert depth.attributes == {"TANGENT", "_RIBBON"} and depth.textures == ()  # a ribbon's shape; no patch
    patch = Variant("depth", "pbr", **full, patches="gregory").filtered()
    assert patch.attributes == full["attributes"] and patch.textures == (("displacement_map", 0),)
    blended = Variant("depth", "pbr", **{**full, "alpha_mode": "blend"}).filtered()
    assert (blended.surface, blended.alpha_mode, blended.textures) == ("pbr", "mask", full["textures"])
    capture = Variant("capture", "pbr", **full).filtered()
    assert (capture.surface, capture.textures, capture.lights, capture.attributes) == (
        None, (), (), full["attributes"])
    with pytest.raises(ConfigError, match="pass kind 'glow'"):
        Variant("glow", "pbr")


def test_a_pass_key_holds_the_frames_lights_only_for_shaded_kinds():
    sun, spot = Light("directional"), Light("spot")
    frame = SimpleNamespace(lights=[(spot,), (sun,)], tessellated={})
    textures = {"u_shadow_maps": [object()], "u_env_specular": object()}
    assert PassKey.of(frame, "color", textures, True) == PassKey("color", (2, 0), 1, 0, True, True, True)
    assert PassKey.of(frame, "depth", textures, False) == PassKey("depth")
    rows = SimpleNamespace(order_independent=np.array([False, True, False, False]),
                           transmitting=np.array([False, False, False, True]),
                           casts=np.array([True, True, False, True]))
    draws = np.array([2, 1, 3])
    assert PASS_KINDS["color"].keeps(rows, draws).tolist() == [True, False, False]
    assert PASS_KINDS["oit"].keeps(rows, draws).tolist() == [False, True, False]
    assert PASS_KINDS["transmission"].keeps(rows, draws).tolist() == [False, False, True]
    assert PASS_KINDS["depth"].keeps(rows, draws).tolist() == [False, True, True]
    assert PASS_KINDS["capture"].keeps(rows, draws) is None


NORMALS_FRAGMENT = """#version 410 core
// A pass kind added by a test: each pixel its surface's world normal, unlit.
#include "render/varyings.glsl"
layout(location = 0) out vec4 out_color;
void main() { out_color = vec4(normalize(v_normal) * 0.5 + 0.5, 1.0); }
"""


def test_a_new_kind_is_one_row_and_its_glsl(renderer, monkeypatch):
    device = renderer.device
    device.shaders.add_source("tests/normals.frag.glsl", NORMALS_FRAGMENT)
    monkeypatch.setitem(PASS_KINDS, "normals", PassKind(
        "normals", "solid", shaded=False, fragment="tests/normals.frag.glsl", define="PASS_TEST_NORMALS",
        surface_state=False, state=(("cull", "back"),)))
    floor = mesh_node("floor", primitives.plane((4.0, 4.0)), Material("pbr"))  # faces +Y
    camera = Node("camera", translation=(0.0, 3.0, 0.0), rotation=(-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
                  camera=Camera(fov_y=math.radians(40)))
    view = View(Scene([floor, camera]), camera, msaa=0)
    size = (16, 16)
    frame = renderer.prepare(view, size)
    target = renderer.hdr_target_like(size)
    try:
        target.clear(color=(0.0, 0.0, 0.0, 0.0))
        block = pack_frame(frame.view_matrix, frame.projection, (0.0, 3.0, 0.0), 1.0, (0, 0, 0), (0, 0, 0), 0.0,
                           size)
        renderer.passes.execute(frame, "normals", np.flatnonzero(frame.visible), np.zeros(1), block, srgb=False)
        image = target.read().astype(np.float32)
    finally:
        target.release()
    np.testing.assert_allclose(image[8, 8, :3], [0.5, 1.0, 0.5], atol=2e-3)
    assert frame.stats.draws == 1
    program = renderer.passes.pass_tables(frame.draw_list, PassKey("normals")).states[0].program
    assert program is not renderer.passes.pass_tables(frame.draw_list, PassKey("depth")).states[0].program


def test_the_target_pool_keys_resizes_remakes_and_trims(device):
    pool = TargetPool(device)
    try:
        spec = TargetSpec(("rgba16f",), "depth24")
        first = pool.get(("hdr",), (8, 8), spec)
        assert pool.get(("hdr",), (16, 8), spec) is first and first.size == (16, 8)  # resized in place
        other = pool.get(("hdr",), (16, 8), TargetSpec(("rgba8",), "depth24"))
        assert other is not first and other.color_formats == ("rgba8",)  # another spec: made again
        shadow = pool.get(("shadow", 0), (32, 32), TargetSpec((), "depth24", shadow_depth=True))
        assert shadow.depth_texture._tex.compare_func == "<="  # sampled as a shadow map
        shared = pool.get(("oit", 1), (16, 8), TargetSpec(("r32f",), None), depth_of=other)
        assert pool.get(("oit", 1), (16, 8), TargetSpec(("r32f",), None), depth_of=other) is shared
        other.resize((8, 8))  # the depth it shares is another now
        again = pool.get(("oit", 1), (8, 8), TargetSpec(("r32f",), None), depth_of=other)
        assert again is not shared
        for index in range(2, 6):
            pool.get(("oit", index), (8, 8), TargetSpec(("r32f",), None), depth_of=other)
        pool.trim("oit", 2)
        assert len(pool) == 4  # hdr, shadow and the two most recent accumulation targets
    finally:
        pool.release()
    assert len(pool) == 0


def test_a_capture_target_holds_every_element_row_by_row():
    assert capture_size(1) == (1, 1)
    assert capture_size(CAPTURE_WIDTH) == (CAPTURE_WIDTH, 1)
    assert capture_size(CAPTURE_WIDTH + 1) == (CAPTURE_WIDTH, 2)


def test_only_the_materials_that_changed_are_packed_again(renderer, monkeypatch):
    """Of two materials, one animating: a frame packs the animated one's SurfaceParams block again and
    keeps the other's bytes; the image follows the animated value."""
    from demoengine.render.layout import SurfaceLayout
    still = Material("pbr", {"base_color": (0.0, 0.0, 0.0, 1.0), "emissive": (0.0, 1.0, 0.0)}, name="still")
    moving = Material("pbr", {"base_color": (0.0, 0.0, 0.0, 1.0), "emissive": (1.0, 0.0, 0.0)}, name="moving")
    quads = [mesh_node(f"quad{i}", primitives.plane((1.0, 1.0)), material)
             for i, material in enumerate((still, moving))]
    quads[0].translation, quads[1].translation = (-0.6, 0.0, 0.0), (0.6, 0.0, 0.0)
    camera = Node("camera", translation=(0.0, 3.0, 0.0), rotation=(-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
                  camera=Camera(fov_y=math.radians(50)))
    view = View(Scene([*quads, camera]), camera, msaa=0, ambient=AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    renderer.render_image(view, (32, 16))
    packed = []
    original = SurfaceLayout.pack_block
    monkeypatch.setattr(SurfaceLayout, "pack_block", lambda self, material: packed.append(material.name) or
                        original(self, material))
    moving.params["emissive"] = (0.0, 0.0, 1.0)
    image = renderer.render_image(view, (32, 16))
    assert packed == ["moving"]
    assert tuple(image[8, 12, :3]) == (0, 255, 0) and tuple(image[8, 19, :3]) == (0, 0, 255)


def test_animated_shared_values_keep_the_group_states_and_share_blocks(renderer):
    """A material whose shared values change every frame keeps the draw list's groups (its batch class
    changes, but not which draws batch together) and the pass tables and group states (programs, draw
    calls); one SurfaceParams block serves every group of one material, and the image follows the new
    values. A change that makes two materials' classes one regroups."""
    red = Material("pbr", {"base_color": (0.0, 0.0, 0.0, 1.0), "emissive": (1.0, 0.0, 0.0)})  # emissive: shared
    quads = [mesh_node(f"quad{i}", shape, red) for i, shape in enumerate(
        (primitives.plane((1.0, 1.0)), primitives.plane((1.0, 1.0), segments=2)))]  # two geometries: two groups
    quads[0].translation, quads[1].translation = (-0.6, 0.0, 0.0), (0.6, 0.0, 0.0)
    camera = Node("camera", translation=(0.0, 3.0, 0.0), rotation=(-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
                  camera=Camera(fov_y=math.radians(50)))
    view = View(Scene([*quads, camera]), camera, msaa=0, ambient=AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    first = renderer.render_image(view, (32, 16))
    draw_list = view.scene.mirrors[renderer][0]
    grouping = draw_list.grouping
    states = renderer.passes.pass_tables(draw_list, PassKey("color", srgb=True)).states
    assert len(states) == 2 and len(set(renderer.passes._params_offsets.tolist())) == 1
    tables = renderer.passes.pass_tables(draw_list, PassKey("color", srgb=True))
    red.params["emissive"] = (0.0, 0.0, 1.0)
    second = renderer.render_image(view, (32, 16))
    assert draw_list.grouping == grouping
    assert renderer.passes.pass_tables(draw_list, PassKey("color", srgb=True)) is tables
    again = tables.states
    assert all(a is b for a, b in zip(states, again))
    assert tuple(first[8, 12, :3]) == (255, 0, 0) and tuple(first[8, 19, :3]) == (255, 0, 0)
    assert tuple(second[8, 12, :3]) == (0, 0, 255) and tuple(second[8, 19, :3]) == (0, 0, 255)
    blue = Material("pbr", {"base_color": (0.0, 0.0, 0.0, 1.0), "emissive": (0.0, 1.0, 0.0)})
    quads[1].mesh.primitives[0].material = blue  # another material: the draw list is made again
    green = renderer.render_image(view, (32, 16))
    draw_list = view.scene.mirrors[renderer][0]
    assert tuple(green[8, 19, :3]) == (0, 255, 0) and len(draw_list.groups) == 2
    grouping = draw_list.grouping
    blue.params["emissive"] = (0.0, 0.0, 1.0)  # now one batch class with red: regrouped
    last = renderer.render_image(view, (32, 16))
    assert draw_list.grouping > grouping and tuple(last[8, 19, :3]) == (0, 0, 255)


def test_a_pass_plans_its_sorted_draws_once_per_sequence(renderer):
    """The batch plan of a sequence of groups is plan_batches' and is made once: the same sequence
    next frame gets the same plan back, another sequence its own."""
    quads = [mesh_node(f"quad{i}", primitives.plane((1.0, 1.0), segments=1 + i % 2), Material("unlit"))
             for i in range(3)]
    camera = Node("camera", translation=(0.0, 3.0, 0.0), rotation=(-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
                  camera=Camera(fov_y=math.radians(50)))
    view = View(Scene([*quads, camera]), camera, msaa=0)
    renderer.render_image(view, (16, 16))
    tables = renderer.passes.pass_tables(view.scene.mirrors[renderer][0], PassKey("color", srgb=True))
    groups = np.array([0, 0, 1, 0])
    plan = tables.plan(groups, 16)
    expected = plan_batches(groups, tables.strides, tables.capacities, 16)
    assert (plan.group.tolist(), plan.count.tolist(), plan.draw_offsets.tolist(), plan.end) == \
        (expected.group.tolist(), expected.count.tolist(), expected.draw_offsets.tolist(), expected.end)
    assert tables.plan(groups.copy(), 16) is plan
    assert tables.plan(np.array([1, 0, 0, 0]), 16) is not plan and tables.plan(groups, 32) is not plan
