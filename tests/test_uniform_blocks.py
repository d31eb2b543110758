"""Uniform blocks declared once (render/blocks.py): the offsets are std140's
(worked out by hand from the rules of the OpenGL 4.5 specification, 7.6.2.2),
and what ``pack`` writes is what the GL driver reads from the generated GLSL
(a compute stage copies every member out of the block into a storage buffer),
for a block of every kind of member and for the renderer's own Lights block."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.gpu import Buffer
from demoengine.render.blocks import Field, Struct, UniformBlock
from demoengine.render.uniforms import (DEFORM_BLOCK, INSTANCE_BASE_BYTES, INSTANCES_BLOCK, LIGHTS_BLOCK, MAX_LIGHTS,
                                       MAX_SHADOWS, instance_bytes, pack_deform, pack_lights)
from demoengine.scene import Light, ShadowSettings

ITEM = Struct("ProbeItem", (Field("weight", "float"), Field("axis", "vec3")))
PROBE = UniformBlock("Probe", (
    Field("a", "float"), Field("b", "vec3"), Field("c", "float"), Field("d", "vec2"), Field("e", "mat3"),
    Field("f", "float", "PROBE_COUNT"), Field("g", "ProbeItem", 2), Field("h", "int"), Field("i", "mat4")),
    structs=(ITEM,), limits={"PROBE_COUNT": 3}, doc="a member of every kind, to read back",
    include="generated/probe_block.glsl")

#: std140 by hand: c fills b's last 4 bytes; a mat3 is three vec4 columns; a float array's stride is 16; the
#: struct {float; vec3} is 32 bytes; the block is rounded up to 16.
PROBE_OFFSETS = {"a": 0, "b": 16, "c": 28, "d": 32, "e": 48, "f": 96, "g": 144, "h": 208, "i": 224}

COPY_OUT = """#version 430 core
layout(local_size_x = 1) in;
#include "generated/probe_block.glsl"
layout(std430, binding = 6) buffer Copied { float copied[]; };
void main() {
    int n = 0;
    copied[n++] = a;
    for (int k = 0; k < 3; ++k) copied[n++] = b[k];
    copied[n++] = c;
    copied[n++] = d.x; copied[n++] = d.y;
    for (int col = 0; col < 3; ++col) for (int row = 0; row < 3; ++row) copied[n++] = e[col][row];
    for (int k = 0; k < PROBE_COUNT; ++k) copied[n++] = f[k];
    for (int k = 0; k < 2; ++k) { copied[n++] = g[k].weight; for (int j = 0; j < 3; ++j) copied[n++] = g[k].axis[j]; }
    copied[n++] = float(h);
    for (int col = 0; col < 4; ++col) for (int row = 0; row < 4; ++row) copied[n++] = i[col][row];
}
"""


def copy_out(device, file: str, source: str, block_name: str, packed: bytes, floats: int,
             defines: dict | None = None) -> np.ndarray:
    """Run a compute stage that copies a block's members into a storage buffer; its floats."""
    from demoengine.gpu.compute import ComputeProgram
    device.shaders.add_source(file, source)
    program = ComputeProgram(device, file, defines)
    block, out = Buffer(device, packed), Buffer(device, np.zeros(floats, np.float32))
    try:
        block.bind_to_uniform_block(device.state.block_binding(block_name))
        out.bind_to_storage_block(6)
        program.run(1)
        return out.read_array(np.float32)
    finally:
        block.release()
        out.release()
        program.release()


def test_offsets_are_std140s():
    assert {name: PROBE.offset(name) for name in PROBE_OFFSETS} == PROBE_OFFSETS
    assert PROBE.size == 288
    lights = 5 * 16 * MAX_LIGHTS
    assert (LIGHTS_BLOCK.offset("u_shadow_matrices"), LIGHTS_BLOCK.offset("u_shadow_params")) == (
        lights, lights + 64 * MAX_SHADOWS)
    assert LIGHTS_BLOCK.offset("u_env_params") == lights + 80 * MAX_SHADOWS + 9 * 16


def test_the_driver_reads_what_pack_wrote(device):
    rng = np.random.default_rng(7)
    e, i = rng.normal(size=(3, 3)), rng.normal(size=(4, 4))
    b, d, f = rng.normal(size=3), rng.normal(size=2), rng.normal(size=3)
    weights, axes = rng.normal(size=2), rng.normal(size=(2, 3))
    packed = PROBE.pack(a=1.5, b=b, c=-2.25, d=d, e=e, f=f, g={"weight": weights, "axis": axes}, h=-7, i=i)
    expected = np.concatenate([[1.5], b, [-2.25], d, e.T.reshape(-1), f,
                               np.column_stack([weights, axes]).reshape(-1), [-7.0], i.T.reshape(-1)])
    copied = copy_out(device, "tests/probe_copy.comp.glsl", COPY_OUT, "Probe", packed, len(expected))
    np.testing.assert_allclose(copied, expected.astype(np.float32), rtol=0, atol=0)


def test_plain_values_and_arrays_pack_alike():
    """Numbers, flat sequences and arrays of a matrix's shape are written by struct; any other form
    (one-element arrays, rows of one, nested lists, a float for an int) goes
    through NumPy's conversion: the same bytes either way; and a packer of named members in an order
    packs what ``pack`` does."""
    rng = np.random.default_rng(3)
    e, i, b, d = rng.normal(size=(3, 3)), rng.normal(size=(4, 4)), rng.normal(size=3), rng.normal(size=2)
    plain = PROBE.pack(a=1.5, b=b, c=np.float32(-2.25), d=tuple(d), e=e, h=-7, i=i)
    converted = PROBE.pack(a=np.array([1.5]), b=b.reshape(1, 3), c=np.array(-2.25), d=d[None], e=e.tolist(),
                           h=-7.0, i=i.tolist())
    assert plain == converted
    names = ("e", "a", "g", "h")  # a packer takes its members' values in its own order, structs too
    values = (e, 1.5, {"weight": [0.5, 0.25]}, 3)
    assert PROBE.packer(names)(values) == PROBE.pack(**dict(zip(names, values)))
    with pytest.raises(ConfigError, match="no member 'z'"):
        PROBE.packer(("a", "z"))


def test_the_lights_block_reaches_the_shader_where_it_is_declared(device):
    """The renderer's Lights block: a spot light's row, the second shadow matrix and the environment's turn."""
    spot = Light("spot", color=(1.0, 0.5, 0.25), intensity=4.0, range=9.0, inner_cone_angle=0.2,
                 outer_cone_angle=0.6, shadow=ShadowSettings(samples=12, radius=2.5))
    sun = Light("directional", shadow=ShadowSettings(samples=4, radius=1.0))
    matrices = np.arange(32, dtype=np.float64).reshape(2, 4, 4)
    environment = np.arange(40, dtype=np.float32) / 8
    packed = pack_lights([(sun, (0, 0, 0), (0, -1, 0), (1, 0, 0), -1.0),
                          (spot, (1, 2, 3), (0, 0, -1), (0, 1, 0), 2.0)],
                         [(matrices[0], sun, 0.0), (matrices[1], spot, 0.5)], environment)
    source = """#version 430 core
layout(local_size_x = 1) in;
#include "generated/lights_block.glsl"
layout(std430, binding = 6) buffer Copied { float copied[]; };
void main() {
    Light light = u_lights[1];
    vec4 rows[5] = vec4[5](light.position_range, light.direction, light.color, light.spot, light.mask);
    for (int k = 0; k < 20; ++k) copied[k] = rows[k / 4][k % 4];
    for (int col = 0; col < 4; ++col) for (int row = 0; row < 4; ++row) copied[20 + 4 * col + row] = u_shadow_matrices[1][col][row];
    for (int k = 0; k < 4; ++k) { copied[36 + k] = u_shadow_params[1][k]; copied[40 + k] = u_env_params[k]; }
    copied[44] = float(MAX_LIGHTS);
}
"""
    copied = copy_out(device, "tests/lights_copy.comp.glsl", source, "Lights", packed, 45)
    scale = 1.0 / (math.cos(0.2) - math.cos(0.6))
    expected_row = [1, 2, 3, 9, 0, 0, -1, 0, 4, 2, 1, 0, scale, -math.cos(0.6) * scale, math.tan(0.6), 0, 0, 1, 0, 2]
    np.testing.assert_allclose(copied[:20], expected_row, rtol=1e-6)
    np.testing.assert_array_equal(copied[20:36], matrices[1].T.reshape(-1))
    np.testing.assert_array_equal(copied[36:40], [12, 2.5, 0.5, 0])
    np.testing.assert_array_equal(copied[40:44], environment[36:40])
    assert copied[44] == MAX_LIGHTS


def test_variable_limits_size_the_block_as_the_variant_compiles_it():
    """Instances and Deform: the variant's defines size them; a member under ``when`` is there only above 0."""
    assert "#ifndef INSTANCE_SLOTS" in INSTANCES_BLOCK.declaration
    assert "#if INSTANCE_SLOTS > 0\n    vec4 params[INSTANCE_SLOTS];" in INSTANCES_BLOCK.declaration
    assert INSTANCE_BASE_BYTES == 64 + 48  # a mat4, and a mat3 as three vec4 columns
    assert [instance_bytes(k) for k in range(4)] == [112, 128, 144, 160]
    three = INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=3, INSTANCE_SLOTS=2)
    assert three.size == 3 * 144 and three.struct_offset("Instance", "params") == 112
    assert DEFORM_BLOCK.member_names == ("u_deform",) and DEFORM_BLOCK.size == 16
    assert DEFORM_BLOCK.sized(MORPH_PAIRS=3).size == 16 + 3 * 16
    assert INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=3) is INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=3)
    with pytest.raises(ConfigError, match="no variable limit 'MAX_LIGHTS'"):
        LIGHTS_BLOCK.sized(MAX_LIGHTS=2)


def test_instances_and_deform_reach_the_shader_at_the_variants_sizes(device):
    rng = np.random.default_rng(3)
    models, normals, params = rng.normal(size=(3, 4, 4)), rng.normal(size=(3, 3, 3)), rng.normal(size=(6, 4))
    block = INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=3, INSTANCE_SLOTS=2)
    packed = block.pack(u_instances={"model": models, "normal_matrix": normals, "params": params})
    source = """#version 430 core
layout(local_size_x = 1) in;
#include "generated/instances_block.glsl"
layout(std430, binding = 6) buffer Copied { float copied[]; };
void main() {
    Instance last = u_instances[2];
    for (int col = 0; col < 4; ++col) for (int row = 0; row < 4; ++row) copied[4 * col + row] = last.model[col][row];
    for (int col = 0; col < 3; ++col) for (int row = 0; row < 3; ++row) copied[16 + 3 * col + row] = last.normal_matrix[col][row];
    for (int k = 0; k < 4; ++k) copied[25 + k] = last.params[1][k];
}
"""
    copied = copy_out(device, "tests/instances_copy.comp.glsl", source, "Instances", packed, 29,
                      {"INSTANCE_CAPACITY": 3, "INSTANCE_SLOTS": 2})
    np.testing.assert_array_equal(copied[:16], models[2].T.reshape(-1).astype(np.float32))
    np.testing.assert_array_equal(copied[16:25], normals[2].T.reshape(-1).astype(np.float32))
    np.testing.assert_array_equal(copied[25:], params[5].astype(np.float32))

    pairs = np.array([[3.0, 0.25], [1.0, -0.5], [6.0, 0.75]])
    source = """#version 430 core
layout(local_size_x = 1) in;
#include "generated/deform_block.glsl"
layout(std430, binding = 6) buffer Copied { float copied[]; };
void main() {
    copied[0] = float(u_deform.x); copied[1] = float(u_deform.y);
    for (int k = 0; k < 8; ++k) copied[2 + k] = u_morph[k / 4][k % 4];
}
"""
    copied = copy_out(device, "tests/deform_copy.comp.glsl", source, "Deform", pack_deform(pairs, 17, 4), 10,
                      {"MORPH_PAIRS": 2})
    np.testing.assert_array_equal(copied, [3, 17, 3, 0.25, 1, -0.5, 6, 0.75, 0, 0])


def test_the_draw_lists_instance_rows_are_the_blocks_layout():
    """The renderer uploads a draw list's rows as they are; they must be Instance structs, as declared."""
    from demoengine.geometry import primitives
    from demoengine.render.draws import DrawList
    from demoengine.scene import Material, Mesh, Node, Scene

    from scenes import primitive
    material = Material("pbr")
    node = Node("box", translation=(1.0, 2.0, 3.0), rotation=(0.2, 0.3, 0.1, 0.927), scale=(2.0, 1.0, 0.5),
                mesh=Mesh([primitive(primitives.box(), material)]))
    scene = Scene([node])
    scene.update()
    draw_list = DrawList(scene, material)
    draw_list.refresh(scene)
    model = node.world_matrix.astype(np.float64)
    normal = np.linalg.inv(model[:3, :3]).T
    normal /= np.abs(normal).max()  # the renderer's scale (the shader normalizes)
    expected = INSTANCES_BLOCK.sized(INSTANCE_CAPACITY=1).pack(u_instances={"model": model[None],
                                                                            "normal_matrix": normal[None]})
    np.testing.assert_allclose(draw_list.base[0], np.frombuffer(expected, np.float32), rtol=1e-5, atol=1e-6)


def test_bad_values_are_refused_by_name():
    with pytest.raises(ConfigError, match="no member 'z'"):
        PROBE.pack(z=1.0)
    with pytest.raises(ConfigError, match="4 values for 3 f"):
        PROBE.pack(f=[1, 2, 3, 4])
    with pytest.raises(ConfigError, match="3 values for 2 g"):
        PROBE.pack(g={"weight": [1, 2, 3]})
    with pytest.raises(ConfigError, match="ProbeItem has no field 'mass'"):
        PROBE.pack(g={"mass": [1.0]})
    with pytest.raises(ConfigError, match="a struct's fields are scalars"):
        UniformBlock("Nested", (Field("x", "Outer"),), structs=(ITEM, Struct("Outer", (Field("item", "ProbeItem"),))))
    with pytest.raises(ConfigError, match="not a known limit"):
        UniformBlock("Unsized", (Field("x", "vec4", "NO_SUCH_LIMIT"),))
    with pytest.raises(ConfigError, match="no type 'dvec9'"):
        UniformBlock("Strange", (Field("x", "dvec9"),))
