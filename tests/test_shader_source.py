"""The GLSL preprocessor: includes, defines, #version, #pragma once, and
mapping compiler messages back to files. No GL context needed."""

from __future__ import annotations

import re

import pytest

from demoengine.errors import ConfigError, ShaderError
from demoengine.gpu.shader_source import (DEFAULT_VERSION, ShaderLibrary, normalize_defines,
                                          parse_compiler_log, register_generated_source)


def write(folder, name, text):
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def line_table(expanded):
    """Replay the #line directives: map each output line to (file, line)."""
    table, file, line = [], None, None
    for text in expanded.text.splitlines():
        match = re.match(r"#line (\d+) (\d+)$", text)
        if match:
            line, file = int(match[1]), int(match[2])
            table.append(None)
            continue
        table.append((file, line) if file is not None else None)
        if line is not None:
            line += 1
    return table


def test_version_first_then_defines_then_body(tmp_path):
    write(tmp_path, "main.glsl", "// comment\n#version 450 core\nvoid main() {}\n")
    lib = ShaderLibrary([tmp_path], include_package=False)
    out = lib.expand("main.glsl", {"B": 2, "A": True, "OFF": False}).text.splitlines()
    assert out[0] == "#version 450 core"
    assert out[1:3] == ["#define A 1", "#define B 2"]  # sorted; False leaves it undefined
    assert "OFF" not in "\n".join(out)
    assert "#version" not in "\n".join(out[1:])


def test_default_version_when_missing(tmp_path):
    write(tmp_path, "main.glsl", "void main() {}\n")
    out = ShaderLibrary([tmp_path], include_package=False).expand("main.glsl").text
    assert out.splitlines()[0] == DEFAULT_VERSION


def test_include_maps_every_line_to_its_file(tmp_path):
    write(tmp_path, "main.glsl", "#version 410 core\nA1\n#include \"lib/x.glsl\"\nA4\n")
    write(tmp_path, "lib/x.glsl", "X1\n#include \"y.glsl\"\nX3\n")  # y next to x
    write(tmp_path, "lib/y.glsl", "Y1\n")
    lib = ShaderLibrary([tmp_path], include_package=False)
    expanded = lib.expand("main.glsl")
    names = [p.rsplit("/", 1)[-1] for p in expanded.files]
    assert names == ["main.glsl", "x.glsl", "y.glsl"]
    located = {}
    for text, where in zip(expanded.text.splitlines(), line_table(expanded)):
        if where and text.strip():
            located[text] = (names[where[0]], where[1])
    assert located == {"A1": ("main.glsl", 2), "X1": ("x.glsl", 1), "Y1": ("y.glsl", 1),
                       "X3": ("x.glsl", 3), "A4": ("main.glsl", 4)}


def test_search_path_order_user_folders_before_package(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    write(first, "s.glsl", "FIRST\n")
    write(second, "s.glsl", "SECOND\n")
    lib = ShaderLibrary([first, second], include_package=False)
    assert "SECOND" in lib.expand("s.glsl").text  # added later, searched first
    package = ShaderLibrary()
    assert "v_uv" in package.expand("fullscreen.vert.glsl").text


def test_include_cycle_is_an_error_naming_the_chain(tmp_path):
    write(tmp_path, "main.glsl", "#include \"a.glsl\"\n")
    write(tmp_path, "a.glsl", "#include \"b.glsl\"\n")
    write(tmp_path, "b.glsl", "\n#include \"a.glsl\"\n")
    with pytest.raises(ShaderError) as info:
        ShaderLibrary([tmp_path], include_package=False).expand("main.glsl")
    message = str(info.value)
    assert "include cycle: a.glsl -> b.glsl -> a.glsl" in message
    assert "b.glsl:2" in message


def test_pragma_once_includes_a_file_once(tmp_path):
    write(tmp_path, "main.glsl", "#include \"c.glsl\"\n#include \"c.glsl\"\n")
    write(tmp_path, "c.glsl", "#pragma once\nCOMMON\n")
    text = ShaderLibrary([tmp_path], include_package=False).expand("main.glsl").text
    assert text.count("COMMON") == 1


def test_directives_inside_block_comments_are_ignored(tmp_path):
    write(tmp_path, "main.glsl", "/* an example:\n#include \"missing.glsl\"\n*/ void main() {}\n")
    text = ShaderLibrary([tmp_path], include_package=False).expand("main.glsl").text
    assert '#include "missing.glsl"' in text


def test_missing_include_names_the_including_line(tmp_path):
    write(tmp_path, "main.glsl", "\n\n#include \"nowhere.glsl\"\n")
    with pytest.raises(ShaderError) as info:
        ShaderLibrary([tmp_path], include_package=False).expand("main.glsl")
    assert "main.glsl:3" in str(info.value) and "nowhere.glsl" in str(info.value)


def test_version_in_an_include_is_an_error(tmp_path):
    write(tmp_path, "main.glsl", "#include \"v.glsl\"\n")
    write(tmp_path, "v.glsl", "#version 330\n")
    with pytest.raises(ShaderError, match="v.glsl:1"):
        ShaderLibrary([tmp_path], include_package=False).expand("main.glsl")


def test_missing_file_and_folder_errors(tmp_path):
    lib = ShaderLibrary([tmp_path], include_package=False)
    with pytest.raises(ShaderError, match="cannot find shader file"):
        lib.expand("absent.glsl")
    with pytest.raises(ShaderError, match="does not exist"):
        lib.add_path(tmp_path / "no-such-folder")


def test_virtual_sources_include_package_files():
    lib = ShaderLibrary()
    lib.add_source("gen/main.glsl", "#include \"lib/color.glsl\"\nvoid main() {}\n")
    assert "linear_to_srgb" in lib.expand("gen/main.glsl").text


def test_generated_sources_are_in_every_library_and_change_with_their_declaration(tmp_path):
    """A generated file is found from any file of any library (not next to its includer), once under
    #pragma once, and a new declaration of it is seen by a library that has expanded the old."""
    write(tmp_path, "deep/main.glsl", '#include "generated/test_decl.glsl"\n#include "generated/test_decl.glsl"\n')
    lib = ShaderLibrary([tmp_path], include_package=False)
    register_generated_source("generated/test_decl.glsl", "#pragma once\nFIRST_DECLARATION\n")
    text = lib.expand("deep/main.glsl").text
    assert text.count("FIRST_DECLARATION") == 1
    assert "generated/test_decl.glsl" in lib.expand("deep/main.glsl").files
    register_generated_source("generated/test_decl.glsl", "#pragma once\nSECOND_DECLARATION\n")
    assert "SECOND_DECLARATION" in lib.expand("deep/main.glsl").text
    with pytest.raises(ShaderError, match='cannot find included file "generated/undeclared.glsl"'):
        write(tmp_path, "bad.glsl", '#include "generated/undeclared.glsl"\n')
        lib.expand("bad.glsl")


def test_file_changes_are_seen(tmp_path):
    path = write(tmp_path, "m.glsl", "ONE\n")
    lib = ShaderLibrary([tmp_path], include_package=False)
    assert "ONE" in lib.expand("m.glsl").text
    path.write_text("TWO_CHANGED\n")
    assert "TWO_CHANGED" in lib.expand("m.glsl").text


def test_normalize_defines_validates():
    assert normalize_defines({"Z": 1.5, "A": "x"}) == (("A", "x"), ("Z", "1.5"))
    assert normalize_defines(None) == ()
    with pytest.raises(ConfigError):
        normalize_defines({"1BAD": 1})
    with pytest.raises(ConfigError):
        normalize_defines({"OK": "a\nb"})
    with pytest.raises(ConfigError):
        normalize_defines({"OK": [1]})


@pytest.mark.parametrize("log", [
    "1:2(7): error: syntax error, unexpected '}'",          # Mesa
    "1(2) : error C0000: syntax error, unexpected '}'",     # NVIDIA
    "ERROR: 1:2: syntax error, unexpected '}'",             # AMD, Intel on Windows, Apple
])
def test_compiler_logs_of_each_vendor_map_to_the_file(tmp_path, log):
    write(tmp_path, "main.glsl", "#include \"inc.glsl\"\n")
    write(tmp_path, "inc.glsl", "float a;\nvoid f() { float x = 1.0 }\n")
    expanded = ShaderLibrary([tmp_path], include_package=False).expand("main.glsl")
    (diagnostic,) = parse_compiler_log(log, expanded)
    assert diagnostic.file.endswith("inc.glsl")
    assert diagnostic.line == 2
    assert diagnostic.severity == "error"
    assert diagnostic.text == "void f() { float x = 1.0 }"
    assert "syntax error" in diagnostic.message


def test_unrecognised_log_lines_are_kept(tmp_path):
    write(tmp_path, "main.glsl", "void main() {}\n")
    expanded = ShaderLibrary([tmp_path], include_package=False).expand("main.glsl")
    (note,) = parse_compiler_log("something odd happened", expanded)
    assert note.severity == "note" and note.message == "something odd happened"
