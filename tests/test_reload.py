"""Shader hot reload (ProgramCache.reload): an edited .glsl file rebuilds the programs it went into,
the same Program objects, so a full-screen pass and the renderer's cached draws keep working and draw
the new code, uniforms keeping their values; a broken edit is reported with its file and line, and the
last good program keeps drawing."""

from __future__ import annotations

import os

import numpy as np
import pytest

from demoengine.gpu import FullscreenPass, RenderTarget
from demoengine.params import Param
from demoengine.surfaces import Surface, register_surface

FRAGMENT = """#version 410 core
#include "{include}"
uniform float u_scale;
out vec4 color;
void main() {{ color = vec4(probe_colour() * u_scale, 1.0); }}
"""


def edit(path, text: str) -> None:
    """Write ``text`` to ``path`` with a later modification time (as an editor's save gives)."""
    before = path.stat().st_mtime_ns if path.exists() else 0
    path.write_text(text)
    os.utime(path, ns=(before + 10**9, before + 10**9))


def colour(red: float, green: float) -> str:
    return f"#pragma once\nvec3 probe_colour() {{ return vec3({red:.2f}, {green:.2f}, 0.0); }}\n"


@pytest.fixture
def probe(device, tmp_path):
    """(the folder, the fragment file's name, its include's path): names of this test's own, since the
    device's program cache knows stage files by name."""
    device.shaders.add_path(tmp_path)
    include = tmp_path / f"{tmp_path.name}_colour.glsl"
    (tmp_path / f"{tmp_path.name}.frag.glsl").write_text(FRAGMENT.format(include=include.name))
    edit(include, colour(0.2, 0.4))
    return tmp_path, f"{tmp_path.name}.frag.glsl", include


def drawn(device, fullscreen) -> np.ndarray:
    target = RenderTarget(device, (4, 4), color=("rgba32f",), depth=None)
    try:
        fullscreen.draw(target)
        return target.read()[0, 0, :3]
    finally:
        target.release()


def test_an_edited_include_rebuilds_the_program_in_place_keeping_its_uniforms(device, probe):
    _, fragment, include = probe
    fullscreen = FullscreenPass(device, fragment)
    program = fullscreen.program
    program.set("u_scale", 0.5)
    np.testing.assert_allclose(drawn(device, fullscreen), (0.1, 0.2, 0.0), atol=1e-6)
    assert device.programs.reload() == []  # nothing edited: nothing rebuilt
    generation = device.programs.generation
    edit(include, colour(0.8, 0.6))
    assert device.programs.reload() == []
    assert fullscreen.program is program and program.generation == 1 and device.programs.generation == generation + 1
    np.testing.assert_allclose(drawn(device, fullscreen), (0.4, 0.3, 0.0), atol=1e-6)  # u_scale kept its 0.5
    fullscreen.release()


def test_a_broken_edit_names_its_file_and_line_and_the_last_good_program_keeps_drawing(device, probe):
    _, fragment, include = probe
    fullscreen = FullscreenPass(device, fragment)
    fullscreen.program.set("u_scale", 1.0)
    edit(include, "#pragma once\nvec3 probe_colour() {\n  return vec3(1.0, 0.0);\n}\n")
    errors = device.programs.reload()
    assert len(errors) == 1
    message = str(errors[0])
    assert f"{include.name}:3" in message, message
    np.testing.assert_allclose(drawn(device, fullscreen), (0.2, 0.4, 0.0), atol=1e-6)
    edit(include, colour(0.9, 0.1))  # mended: it draws the new code
    assert device.programs.reload() == []
    np.testing.assert_allclose(drawn(device, fullscreen), (0.9, 0.1, 0.0), atol=1e-6)
    fullscreen.release()


PROBE = register_surface(Surface("reload_probe", "reload_probe_surface.glsl", lit=False,
                                 params=(Param("gain", "float", 1.0, range=(0.0, 10.0)),)))


def test_the_renderer_draws_an_edited_surface_on_its_next_frame(device, probe):
    from demoengine.demos.content import mesh_node
    from demoengine.geometry import primitives
    from demoengine.render import Renderer, View
    from demoengine.scene import Material, Scene
    from scenes import float_frame, top_down_camera

    surface = probe[0] / "reload_probe_surface.glsl"
    edit(surface, "#pragma once\nfloat surface_prepare() { return 1.0; }\n"
                  "vec3 surface_shade() { return vec3(0.25, 0.5, 0.75) * u_gain; }\n")
    panel = mesh_node("panel", primitives.plane((2.0, 2.0)), Material("reload_probe", {"gain": 2.0}))
    camera = top_down_camera(1.0)
    view = View(Scene([panel, camera]), camera, msaa=0)
    renderer = Renderer(device)
    try:
        def frame():
            from demoengine.gpu import RenderTarget as Target
            target = Target(device, (8, 8), color=("rgba32f",), depth="depth24")
            try:
                renderer.draw_scene(renderer.prepare(view, (8, 8)), target)
                return target.read()[4, 4, :3]
            finally:
                target.release()
        np.testing.assert_allclose(frame(), (0.5, 1.0, 1.5), atol=1e-5)
        edit(surface, "#pragma once\nfloat surface_prepare() { return 1.0; }\n"
                      "vec3 surface_shade() { return vec3(1.0, 0.0, 0.5) * u_gain; }\n")
        assert device.programs.reload() == []
        np.testing.assert_allclose(frame(), (2.0, 0.0, 1.0), atol=1e-5)  # the same renderer, its cached draws
    finally:
        renderer.release()
