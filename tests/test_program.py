"""Programs: compile errors mapped to files, permutations, the cache,
reflection, and parameters set by name with type and shape checks."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.errors import ParameterError, ShaderError
from demoengine.gpu import Buffer, Program, ProgramCache, ShaderLibrary

from conftest import run_fragment


def test_syntax_error_in_an_included_file_names_that_file_and_line(device, tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "main.frag.glsl").write_text(
        "#version 410 core\n#include \"lib/helpers.glsl\"\nout vec4 c;\nvoid main() { c = vec4(helper()); }\n")
    (tmp_path / "lib" / "helpers.glsl").write_text(
        "// helpers\nfloat helper() {\n    float x = 1.0\n    return x;\n}\n")
    library = ShaderLibrary([tmp_path])
    with pytest.raises(ShaderError) as info:
        ProgramCache(device, library).get(vertex="fullscreen.vert.glsl", fragment="main.frag.glsl")
    error = info.value
    assert error.file.endswith("lib/helpers.glsl")
    # Mesa reports a missing ';' on the line where the parser notices it.
    assert error.line in (3, 4)
    assert error.diagnostics[0].text in ("float x = 1.0", "return x;")
    assert "helpers.glsl:" in str(error) and "fragment stage" in str(error)


def test_error_in_the_main_file_after_an_include_keeps_its_own_line_numbers(device):
    device.shaders.add_source("test/after_include.frag.glsl",
                              "#version 410 core\n#include \"lib/color.glsl\"\nout vec4 c;\n"
                              "void main() { c = undefined_name; }\n")
    with pytest.raises(ShaderError) as info:
        device.programs.get(vertex="fullscreen.vert.glsl", fragment="test/after_include.frag.glsl")
    assert info.value.file == "test/after_include.frag.glsl"
    assert info.value.line == 4
    assert "undefined_name" in str(info.value)


def test_link_error_is_a_shader_error_with_a_hint(device):
    device.shaders.add_source("test/link.vert.glsl", "out vec3 v_x;\nvoid main() { v_x = vec3(1); gl_Position = vec4(0); }\n")
    device.shaders.add_source("test/link.frag.glsl", "in vec4 v_x;\nout vec4 c;\nvoid main() { c = v_x; }\n")
    with pytest.raises(ShaderError) as info:
        device.programs.get(vertex="test/link.vert.glsl", fragment="test/link.frag.glsl")
    assert "link" in str(info.value) and "v_x" in str(info.value)
    assert info.value.hint


PERMUTED = """
out vec4 c;
void main() {
#ifdef RED
    c = vec4(1.0, 0.0, 0.0, 1.0);
#else
    c = vec4(0.0, 0.0, float(LEVEL) / 4.0, 1.0);
#endif
}
"""


def test_defines_select_code(device):
    assert run_fragment(device, PERMUTED, defines={"RED": True, "LEVEL": 1})[0, 0].tolist() == [1, 0, 0, 1]
    assert run_fragment(device, PERMUTED, defines={"RED": False, "LEVEL": 2})[0, 0].tolist() == [0, 0, 0.5, 1]


def test_cache_builds_each_permutation_once(device):
    cache = ProgramCache(device, device.shaders)
    a = cache.get(vertex="fullscreen.vert.glsl", fragment="post/encode_srgb.frag.glsl")
    b = cache.get(vertex="fullscreen.vert.glsl", fragment="post/encode_srgb.frag.glsl", defines={})
    c = cache.get(vertex="fullscreen.vert.glsl", fragment="post/encode_srgb.frag.glsl", defines={"X": 1})
    d = cache.get(vertex="fullscreen.vert.glsl", fragment="post/encode_srgb.frag.glsl", defines={"X": True})
    assert a is b and c is d and a is not c
    assert (cache.misses, cache.hits, len(cache)) == (2, 2, 2)
    key = ProgramCache.key(vertex="v.glsl", fragment="f.glsl", defines={"B": 1, "A": 2})
    assert key == ProgramCache.key(fragment="f.glsl", vertex="v.glsl", defines={"A": 2, "B": True})
    assert key.label == "f[A=2,B]"
    cache.clear()
    assert len(cache) == 0


REFLECTED_VERTEX = """
in vec3 in_position;
in vec2 in_uv;
uniform mat4 u_matrix;
uniform vec3 u_colors[4];
uniform int u_count;
uniform sampler2D u_tex;
layout(std140) uniform Frame { vec4 tint; mat4 extra; };
out vec3 v_color;
void main() {
    v_color = u_colors[0] + u_colors[3] + float(u_count) + texture(u_tex, in_uv).rgb + tint.rgb;
    gl_Position = extra * u_matrix * vec4(in_position, 1.0);
}
"""


def test_reflection_reports_uniforms_attributes_and_blocks(device):
    device.shaders.add_source("test/reflect.vert.glsl", REFLECTED_VERTEX)
    device.shaders.add_source("test/reflect.frag.glsl", "in vec3 v_color; out vec4 c; void main() { c = vec4(v_color, 1); }")
    program = device.programs.get(vertex="test/reflect.vert.glsl", fragment="test/reflect.frag.glsl")
    u = program.uniforms
    assert (u["u_matrix"].type.glsl, u["u_matrix"].type.shape) == ("mat4", (4, 4))
    assert (u["u_colors"].type.glsl, u["u_colors"].array_length) == ("vec3", 4)
    assert u["u_count"].type.kind == "int"
    assert u["u_tex"].type.glsl == "sampler2D"
    assert set(program.attributes) == {"in_position", "in_uv"}
    assert program.attributes["in_uv"].type.glsl == "vec2"
    assert program.uniform_blocks["Frame"].size == 80
    assert program.uniform_blocks["Frame"].binding == device.state.block_binding("Frame")


def test_parameter_type_and_shape_checks(device):
    device.shaders.add_source("test/reflect.vert.glsl", REFLECTED_VERTEX)
    device.shaders.add_source("test/reflect.frag.glsl", "in vec3 v_color; out vec4 c; void main() { c = vec4(v_color, 1); }")
    program = device.programs.get(vertex="test/reflect.vert.glsl", fragment="test/reflect.frag.glsl")
    program.set("u_count", 3)
    program.set("u_matrix", np.eye(4))
    program.set("u_colors", np.zeros((4, 3)))
    bad = [("u_count", 1.5), ("u_count", (1, 2)), ("u_matrix", np.eye(3)), ("u_matrix", "identity"),
           ("u_colors", np.zeros((2, 3))), ("u_colors", np.zeros((4, 4))), ("u_missing", 1.0),
           ("u_tex", 0)]
    for name, value in bad:
        with pytest.raises(ParameterError) as info:
            program.set(name, value)
        assert name in str(info.value)
    with pytest.raises(ParameterError, match="bind_texture"):
        program.set("u_tex", 0)
    program.update({"u_count": 1, "not_used": 2}, skip_missing=True)
    with pytest.raises(ParameterError):
        program.update({"not_used": 2})


VALUES_SHADER = """
uniform mat4 u_m;
uniform vec4 u_v;
uniform vec2 u_pair[3];
uniform ivec2 u_i;
uniform bool u_flag;
layout(location = 0) out vec4 c;
void main() {
    int column = int(gl_FragCoord.x);
    if (column == 0) c = u_m * u_v;
    else if (column == 1) c = vec4(u_pair[0], u_pair[2]);
    else c = vec4(vec2(u_i), u_flag ? 1.0 : 0.0, u_pair[1].x);
}
"""


def test_values_reach_the_shader_in_the_engine_convention(device):
    rng = np.random.default_rng(1)
    m = rng.normal(size=(4, 4)).astype(np.float32)
    v = rng.normal(size=4).astype(np.float32)
    pairs = rng.normal(size=(3, 2)).astype(np.float32)
    out = run_fragment(device, VALUES_SHADER, size=(3, 1),
                       params={"u_m": m, "u_v": tuple(v), "u_pair": pairs, "u_i": (-3, 7), "u_flag": True})
    np.testing.assert_allclose(out[0, 0], m @ v, rtol=1e-5, atol=1e-5)  # column vectors: M @ v
    np.testing.assert_array_equal(out[0, 1], np.concatenate([pairs[0], pairs[2]]))
    np.testing.assert_array_equal(out[0, 2], [-3, 7, 1, pairs[1, 0]])


BLOCK_SHADER = """
layout(std140) uniform Palette { vec4 first; vec4 second; };
layout(location = 0) out vec4 c;
void main() { c = gl_FragCoord.x < 1.0 ? first : second; }
"""


def test_uniform_block_reads_a_buffer(device):
    data = np.array([[0.25, 0.5, 0.75, 1.0], [2.0, 3.0, 4.0, 5.0]], dtype=np.float32)
    buffer = Buffer(device, data)
    from conftest import fragment_pass
    from demoengine.gpu import RenderTarget
    pass_ = fragment_pass(device, BLOCK_SHADER)
    pass_.program.bind_block("Palette", buffer)
    target = RenderTarget(device, (2, 1), color=("rgba32f",), depth=None)
    pass_.draw(target)
    np.testing.assert_array_equal(target.read()[0], data)
    with pytest.raises(ParameterError, match="no uniform block"):
        pass_.program.bind_block("Missing", buffer)
    target.release()
    buffer.release()


def test_program_needs_a_vertex_stage(device):
    with pytest.raises(ShaderError):
        Program(device, {"fragment": device.shaders.expand("post/encode_srgb.frag.glsl")})
