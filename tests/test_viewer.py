"""The viewer (viewer/app.py) driven on moderngl-window's headless window: a control changed while
paused draws the new value; scrubbing to a time draws what `render --time` draws; keys play, pause,
step, switch cameras and take screenshots, a drag turns the orbit camera; an edited shader reloads and
a broken one shows its file and line while the last good program keeps drawing; edits are recorded
as a timeline that plays them back. A real window is opened under Xvfb where it is installed."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

pytest.importorskip("moderngl_window", reason="the viewer extra (moderngl-window, imgui-bundle) is not installed")

from demoengine import io  # noqa: E402
from demoengine.cli import main  # noqa: E402
from demoengine.demos import Demo, get_demo, open_demo  # noqa: E402
from demoengine.gpu.window import Window  # noqa: E402
from demoengine.params import Param  # noqa: E402
from demoengine.surfaces import Surface, register_surface  # noqa: E402
from demoengine.viewer.app import STEP, Viewer  # noqa: E402

SIZE = (160, 90)


def headless_window(size=SIZE):
    return Window.open(size, kind="headless")


@pytest.fixture
def open_viewer(device, tmp_path):
    """A function making a viewer on a fresh headless window; everything made is closed afterwards."""
    made = []

    def make(make_demo=lambda d: get_demo("toys", d), size=SIZE):
        window = headless_window(size)
        viewer = Viewer(window, make_demo, screenshots=tmp_path / "shots")
        made.append((viewer, window))
        return viewer
    yield make
    for viewer, window in made:
        viewer.release()
        window.close()
    device.make_current()


def shown(viewer) -> np.ndarray:
    """The scene as the viewer drew it last (without its panel), top row first."""
    return viewer.target.read()[..., :3].astype(np.float64)


def test_a_control_changed_while_paused_draws_the_new_value(open_viewer):
    viewer = open_viewer()
    viewer.seek(3.0)
    viewer.frame(0.0)
    coloured, stats = shown(viewer), viewer.stats
    viewer.frame(0.0)
    assert viewer.stats is stats  # nothing changed: nothing drawn again
    viewer.set_control("view/post/color_matrix/saturation", 0.0)
    viewer.frame(0.0)
    grey = shown(viewer)
    spread = lambda image: float((image.max(-1) - image.min(-1)).mean())  # noqa: E731
    assert spread(coloured) > 8 and spread(grey) < 1.0 and viewer.stats is not stats


def test_the_panel_draws_every_kind_of_control(open_viewer):
    """Every group open: a checkbox, a combo, a colour, sliders and drags, vectors, a value of none."""
    viewer = open_viewer()
    widgets = {c.widget for c in viewer.controls} | {c.param.components for c in viewer.controls}
    assert {"checkbox", "combo", "color", "slider", "drag", 1, 3, 4} <= widgets
    viewer.open_groups()
    viewer.frame(0.0)
    viewer.frame(0.0)  # the panel's window has its size from the second frame on
    assert viewer.errors == []


def test_the_panel_graphs_every_stage_over_the_last_seconds(open_viewer):
    """Each frame drawn goes into the history the timing graphs show: the renderer's CPU stages."""
    viewer = open_viewer()
    viewer.open_groups()
    for time in (1.0, 2.0, 3.0):
        viewer.seek(time)
        viewer.frame(0.0)
    assert len(viewer.history) == 3 and viewer.errors == []
    series = viewer.history.series()
    assert {"cpu scene", "cpu transforms", "cpu lights"} <= set(series)
    assert all(len(values) == 3 for values in series.values()) and series["cpu scene"].min() > 0


def test_the_panel_is_drawn_over_a_textured_scene(open_viewer):
    """The check scene samples its textures through sampler objects; imgui binds its font to unit 0
    with none, and a sampler left there (mip-mapped, over a font with no mip levels) drew the whole
    panel black. Its title bar is imgui's blue and its text white, as over an untextured scene."""
    viewer = open_viewer(lambda d: get_demo("check", d), size=(320, 180))
    viewer.frame(0.0)
    viewer.frame(0.0)
    panel = viewer.window.read()[60:, 60:].astype(np.int64)  # imgui's first window starts at (60, 60)
    title = (panel[..., 2] > panel[..., 0] + 40).mean()
    text = (panel.min(axis=-1) > 200).mean()
    assert title > 0.02 and text > 0.002, (title, text)


def test_scrubbing_to_a_time_draws_what_render_draws(open_viewer, tmp_path):
    viewer = open_viewer()
    for _ in range(45):  # 1.5 s, a key press a frame
        viewer.press("RIGHT")
    assert viewer.time == pytest.approx(45 * STEP)
    viewer.frame(0.0)
    drawn = shown(viewer)  # before the command makes a context of its own current
    out = tmp_path / "render.png"
    assert main(["render", "toys", "--time", repr(viewer.time), "--size", f"{SIZE[0]}x{SIZE[1]}", "--msaa", "0",
                 "-o", str(out)]) == 0
    np.testing.assert_array_equal(drawn, np.asarray(Image.open(out))[..., :3].astype(np.float64))


def test_keys_play_pause_and_take_screenshots_and_a_drag_turns_the_orbit_camera(open_viewer, tmp_path):
    viewer = open_viewer()
    viewer.press("SPACE")
    viewer.frame(0.25)
    assert viewer.playing and viewer.time == pytest.approx(0.25)
    viewer.press("SPACE")
    viewer.frame(0.25)
    assert not viewer.playing and viewer.time == pytest.approx(0.25)
    viewer.press("F12")
    shots = list((tmp_path / "shots").glob("*.png"))
    assert len(shots) == 1 and Image.open(shots[0]).size == SIZE
    before = shown(viewer)
    viewer.drag(80, 45, 40, 0)  # over the scene, not the panel
    viewer.frame(0.0)
    assert viewer.use_orbit and np.abs(shown(viewer) - before).mean() > 1.0
    orbited = shown(viewer)
    viewer.press("W")  # fly nearer
    viewer.frame(0.0)
    assert np.abs(shown(viewer) - orbited).mean() > 1.0
    viewer.press("C")  # from the orbit camera back to the demo's
    viewer.frame(0.0)
    np.testing.assert_array_equal(shown(viewer), before)
    assert not viewer.use_orbit and viewer.camera_index == 0


def test_a_window_librarys_key_codes_become_the_viewers_keys(open_viewer):
    from demoengine.viewer.app import KEYS, key_names

    Keys = type("Keys", (), {name: 100 + code for code, name in enumerate(KEYS)})  # a library's table
    assert key_names(Keys) == {100 + code: name for code, name in enumerate(KEYS)}
    viewer = open_viewer()
    assert key_names(viewer.window.keys) == {}  # the headless window has no keyboard: every key "undefined"
    viewer._key_names = key_names(Keys)
    viewer.key(100 + KEYS.index("RIGHT"), viewer.window.keys.ACTION_PRESS)
    assert viewer.time == pytest.approx(STEP)
    with pytest.raises(Exception, match="no key 'Q'"):
        viewer.press("Q")


PROBE = register_surface(Surface("viewer_probe", "viewer_probe_surface.glsl", lit=False,
                                 params=(Param("gain", "float", 1.0, range=(0.0, 10.0)),)))


def probe_demo(folder):
    """A demo of one panel in the viewer_probe surface, whose shader lives in ``folder``."""
    from demoengine.demos.content import mesh_node
    from demoengine.geometry import primitives
    from demoengine.render import View
    from demoengine.scene import Material, Scene
    from scenes import top_down_camera

    class Probe(Demo):
        name, duration = "probe", 1.0

        def __init__(self, device):
            device.shaders.add_path(folder)
            panel = mesh_node("panel", primitives.plane((4.0, 4.0)), Material("viewer_probe", {}, name="probe"))
            camera = top_down_camera(1.0)
            self.scene = Scene([panel, camera])
            self.view = View(self.scene, camera, msaa=0)

        def view_at(self, time):
            return self.view
    return Probe


def edit(path, text: str) -> None:
    before = path.stat().st_mtime_ns if path.exists() else 0
    path.write_text(text)
    os.utime(path, ns=(before + 10**9, before + 10**9))


def test_an_edited_shader_reloads_and_a_broken_edit_shows_its_line_while_the_last_good_one_draws(open_viewer,
                                                                                                   tmp_path):
    surface = tmp_path / "viewer_probe_surface.glsl"
    shade = "#pragma once\nfloat surface_prepare() {{ return 1.0; }}\nvec3 surface_shade() {{ return {}; }}\n"
    edit(surface, shade.format("vec3(0.2, 0.4, 0.6) * u_gain"))
    viewer = open_viewer(probe_demo(tmp_path))
    viewer.frame(0.0)
    first = shown(viewer)[45, 80]
    edit(surface, shade.format("vec3(0.9, 0.1, 0.1) * u_gain"))
    viewer.reload_shaders()  # what the viewer does by itself every half second
    viewer.frame(0.0)
    second = shown(viewer)[45, 80]
    assert second[0] > first[0] + 100 and second[2] < first[2] - 50 and viewer.errors == []
    edit(surface, shade.format("vec3(0.1, 0.9)"))  # a vec2 where a vec3 is returned: line 3
    viewer.reload_shaders()
    viewer.frame(0.0)
    assert viewer.errors and all("viewer_probe_surface.glsl:3" in e for e in viewer.errors)  # each variant's program
    np.testing.assert_array_equal(shown(viewer)[45, 80], second)  # the last good program draws on


def test_edits_are_recorded_as_a_timeline_that_plays_them_back(open_viewer, device, tmp_path):
    viewer = open_viewer()
    viewer.set_control("view/exposure", 1.7)
    viewer.set_control("view/post/depth_of_field/technique", "simple")
    path = viewer.record(tmp_path / "recorded.glb")
    played = open_demo(str(path), device)
    try:
        for t in (0.0, 6.0):
            view = played.view_at(t)
            assert view.exposure == pytest.approx(1.7) and view.post[0].options.technique == "simple"
    finally:
        played.release()


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed (apt-get install xvfb): the "
                                                         "real-window smoke test needs a display")
def test_a_real_window_opens_draws_and_closes_under_xvfb(tmp_path):
    display = ":97"
    server = subprocess.Popen(["Xvfb", display, "-screen", "0", "640x480x24"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        shot = tmp_path / "window.png"
        result = subprocess.run([sys.executable, "-m", "demoengine", "view", "check", "--frames", "5", "--size",
                                 "160x90", "--screenshot", str(shot)], env={**os.environ, "DISPLAY": display},
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert np.asarray(Image.open(shot))[..., :3].std() > 5  # something was drawn
    finally:
        server.terminate()
        server.wait()


def test_the_view_command_runs_on_the_headless_window_and_writes_the_window(tmp_path, device):
    shot, record = tmp_path / "window.png", tmp_path / "recorded.glb"
    assert main(["view", "check", "--window", "headless", "--frames", "3", "--size", "160x90",
                 "--screenshot", str(shot), "--record", str(record)]) == 0
    device.make_current()
    window = np.asarray(Image.open(shot))[..., :3].astype(np.float64)
    scene = tmp_path / "scene.png"
    assert main(["render", "check", "--size", "160x90", "--msaa", "0", "-o", str(scene)]) == 0
    device.make_current()
    differs = np.abs(window - np.asarray(Image.open(scene))[..., :3]).max(axis=-1) > 10
    assert 0.05 < differs.mean() < 0.95  # the panel over part of the scene
    assert record.exists()  # nothing edited: the demo as it is, with an empty snapshot


def test_c_steps_through_the_demos_camera_the_scenes_others_and_the_orbit_camera(open_viewer, tmp_path):
    from scenes import top_down_camera
    surface = tmp_path / "viewer_probe_surface.glsl"
    edit(surface, "#pragma once\nfloat surface_prepare() { return 1.0; }\n"
                  "vec3 surface_shade() { return vec3(v_texcoord_0, 0.5); }\n")

    def two_cameras(device):
        demo = probe_demo(tmp_path)(device)
        demo.scene.add(top_down_camera(2.0)).name = "wide"
        return demo
    viewer = open_viewer(two_cameras)
    seen = []
    for _ in range(4):
        viewer.frame(0.0)
        seen.append((viewer._camera_name(), shown(viewer)))
        viewer.press("C")
    assert [name for name, _ in seen] == ["the demo's", "'wide'", "the orbit camera", "the demo's"]
    assert np.abs(seen[0][1] - seen[1][1]).mean() > 1.0 and np.abs(seen[1][1] - seen[2][1]).mean() > 1.0
    np.testing.assert_array_equal(seen[0][1], seen[3][1])


def test_a_scene_files_cameras_are_fitted_listed_once_and_named(open_viewer, tmp_path, capsys):
    """A file with a red quad seen by camera "left" and a green one by an unnamed camera, both of aspect
    1, in a 16:9 window: C steps from the demo's view (the first camera, fitted) to the unnamed one,
    fitted too (its square quad stays square), then the orbit camera; the first is not listed twice."""
    from test_render_file import two_quads_two_cameras
    path = two_quads_two_cameras(tmp_path)
    scene = io.load(path)
    scene.find("right").name = ""
    path = io.save(scene, tmp_path / "unnamed.glb")
    viewer = open_viewer(lambda d: open_demo(str(path), d), size=(192, 108))
    seen = []
    for _ in range(3):
        viewer.frame(0.0)
        seen.append((viewer._camera_name(), shown(viewer)))
        viewer.press("C")
    assert [name for name, _ in seen] == ["the demo's", "'camera 1'", "the orbit camera"]
    green = (seen[1][1][..., 1] > 128) & (seen[1][1][..., 0] < 64)
    rows, columns = np.flatnonzero(green.any(axis=1)), np.flatnonzero(green.any(axis=0))
    assert abs((rows[-1] - rows[0]) - (columns[-1] - columns[0])) <= 2 and len(rows) > 10  # not stretched
    viewer.press("F12")
    assert "wrote" in capsys.readouterr().out and "wrote" in viewer.status


def test_a_scene_files_animations_loop_and_can_be_chosen(open_viewer, tmp_path):
    from test_render_file import animated_quad
    path = animated_quad(tmp_path, "slide", [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [[1.0] * 3, [1.0] * 3])
    scene = io.load(path)
    from demoengine.scene import Animation, AnimationSampler, Channel
    quad = scene.find("red")
    scene.animations.append(Animation([Channel(AnimationSampler([0.0, 4.0], [[1.0] * 3, [3.0] * 3]), quad, "scale")],
                                      name="grow"))
    path = io.save(scene, tmp_path / "two.glb")
    viewer = open_viewer(lambda d: open_demo(str(path), d))
    assert viewer.duration == pytest.approx(2.0)
    viewer.seek(1.9)
    viewer.press("SPACE")
    viewer.frame(0.3)
    assert viewer.playing and viewer.time == pytest.approx(0.2)  # round again, not stopped at the end
    viewer.choose_animation(1)
    assert viewer.duration == pytest.approx(4.0) and viewer.time == 0.0
    assert [a.name for a in viewer.demo.playing] == ["grow"]
    viewer.loop = False
    viewer.seek(3.9)
    viewer.frame(0.3)
    assert not viewer.playing and viewer.time == pytest.approx(4.0)


def test_view_headless_needs_frames_and_ctrl_c_still_writes_the_screenshot(tmp_path, device, capsys, monkeypatch):
    from demoengine.viewer import app
    assert main(["view", "check", "--window", "headless"]) == 2
    assert "--frames" in capsys.readouterr().err
    frames = []

    def interrupt_on_the_third(self, dt):
        frames.append(dt)
        if len(frames) == 3:
            raise KeyboardInterrupt
        original(self, dt)
    original = app.Viewer.frame
    monkeypatch.setattr(app.Viewer, "frame", interrupt_on_the_third)
    shot = tmp_path / "window.png"
    assert main(["view", "check", "--window", "headless", "--frames", "50", "--size", "160x90",
                 "--screenshot", str(shot)]) == 130
    device.make_current()
    assert shot.exists() and len(frames) == 3


def test_a_scene_files_material_variants_can_be_chosen(open_viewer, tmp_path):
    """The panel lists the file's variants (drawn each frame); choosing one draws the primitive in its
    material, and None in its own again."""
    from test_gltf_extensions import variants_file
    path = tmp_path / "variants.glb"
    path.write_bytes(variants_file())
    viewer = open_viewer(lambda d: open_demo(str(path), d))
    primitive = viewer.demo.scene.nodes[0].mesh.primitives[0]
    assert viewer.demo.variants == ["red", "blue", "unmapped"]
    viewer.frame(0.1)
    viewer.choose_variant("blue")
    viewer.frame(0.1)
    assert primitive.material.name == "blue" and viewer.demo.scene.variant == "blue"
    viewer.choose_variant(None)
    assert primitive.material.name == "grey"
