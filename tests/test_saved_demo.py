"""Demos as scene files (demos/saved.py, DEMOENGINE_timeline and DEMOENGINE_view): a timeline
round-trips through .gltf and .glb exactly, its tracks on the scene's objects as a glTF animation
other viewers play; the Toys and Ogre demos saved and played from their files are bit-identical to the built-in ones;
what a file cannot hold, or holds wrongly, is refused with where."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demoengine import io
from demoengine.cli import main
from demoengine.demos import get_demo
from demoengine.demos.content import mesh_node
from demoengine.demos.saved import SavedDemo, save_demo
from khronos import assert_khronos_clean
from demoengine.errors import AssetError, ConfigError
from demoengine.geometry import primitives
from demoengine.render import Renderer
from demoengine.scene import AnimationSampler, Camera, Event, Material, Node, Scene, Timeline, Track


def timed_scene() -> Scene:
    paint = Material("aging_paint", {}, name="paint")
    scene = Scene([mesh_node("truck", primitives.box(), paint), Node("wide", camera=Camera(name="wide lens")),
                   Node("close", camera=Camera(name="close lens"))])
    rng = np.random.default_rng(1)
    single = lambda a: np.asarray(a, np.float32)  # noqa: E731  (what a file keeps)
    scene.timeline = Timeline([
        Track("nodes/truck/translation", AnimationSampler(single([0.0, 0.5, 1.0]), single(rng.random((3, 3))))),
        Track("nodes/truck/rotation", AnimationSampler(single([0.0, 2.0]), single([(0, 0, 0, 1), (0, 0.6, 0, 0.8)]))),
        Track("materials/paint/params/age", AnimationSampler(single([0.0, 10.0]), single([0.0, 60.0]), "STEP")),
        Track("cameras/close lens/focus_distance", AnimationSampler(
            single([0.0, 1.0]), single(rng.random((6, 1)) + 0.5), "CUBICSPLINE")),
        Track("view/exposure", AnimationSampler(single([0.0, 4.0]), single([1.0, 0.5])))],
        [Event(4.0, "view/camera", "close"), Event(5.0, "view/post/depth_of_field/technique", "gather")],
        name="drive", length=12.0)
    return scene


@pytest.mark.parametrize("suffix", [".gltf", ".glb"])
def test_a_timeline_round_trips_exactly(tmp_path, suffix):
    scene = timed_scene()
    path = io.save(scene, tmp_path / f"timed{suffix}")
    back = io.read_asset(path).scene
    written, read = scene.timeline, back.timeline
    assert (read.name, read.length, read.events) == (written.name, written.length, written.events)
    assert [t.path for t in read.tracks] == [t.path for t in written.tracks]
    for a, b in zip(written.tracks, read.tracks):
        assert a.sampler.interpolation == b.sampler.interpolation
        np.testing.assert_array_equal(a.sampler.times, b.sampler.times)
        np.testing.assert_array_equal(a.sampler.values, b.sampler.values)
    assert back.animations == []  # the timeline's animation is the timeline's, not one more of the scene's
    if suffix == ".gltf":  # other viewers see the tracks on the scene's objects as an animation
        document = json.loads(path.read_text())
        assert document["scenes"][0]["extensions"]["DEMOENGINE_timeline"]["animation"] == 0
        channels = document["animations"][0]["channels"]
        assert {c["target"]["path"] for c in channels} == {"translation", "rotation", "pointer"}


@pytest.mark.parametrize("name, times, size", [("toys", np.linspace(0.0, 10.0, 10), (96, 54)),
                                               ("ogre", (0.5, 5.5), (64, 36))])  # subdivision, displacement, skins
def test_a_demo_played_from_its_file_is_the_built_in_demo_bit_for_bit(device, tmp_path, name, times, size):
    built_in = get_demo(name, device)
    renderer = Renderer(device)
    try:
        path = save_demo(built_in, tmp_path / f"{name}.glb")
        assert_khronos_clean([path])  # its camera is animated: written as TRS, never as a matrix
        saved = SavedDemo(device, io.read_asset(path), str(path))
        try:
            assert saved.duration == built_in.duration
            for t in times:
                np.testing.assert_array_equal(saved.render(renderer, t, size, msaa=0),
                                              built_in.render(renderer, t, size, msaa=0), err_msg=f"t = {t}")
        finally:
            saved.release()
    finally:
        built_in.release()
        renderer.release()


def test_what_a_saved_demo_cannot_hold_or_holds_wrongly_is_refused(device, tmp_path):
    check = get_demo("check", device)
    try:
        with pytest.raises(ConfigError, match="poses its frames in code"):
            save_demo(check, tmp_path / "check.glb")
        with pytest.raises(ConfigError, match="USD cannot hold"):  # a .usda would lose the view and timeline
            save_demo(check, tmp_path / "check.usda")
        assert not (tmp_path / "check.usda").exists()
    finally:
        check.release()
    scene = timed_scene()
    scene.extensions["DEMOENGINE_view"] = {"camera": "wide", "post": [{"effect": "depth_of_field"}]}
    path = io.save(scene, tmp_path / "timed.gltf")
    demo = SavedDemo(device, io.read_asset(path), str(path))  # a file written by hand: binds and plays
    demo.view_at(6.0)
    assert demo.view.camera.name == "close" and demo.view.post[0].options.technique == "gather"
    demo.release()
    for view, message in (({"camera": "truck"}, "carries no camera"), ({"camera": "lorry"}, "no node is named"),
                          ({"camera": "wide", "post": [{"effect": "bloom"}]}, "not a post effect"),
                          ({"camera": "wide", "post": [{"effect": "depth_of_field", "options": {"radius": 2}}]},
                           "no option 'radius'"),
                          ({"camera": "wide", "zoom": 2}, "no property 'zoom'")):
        scene.extensions["DEMOENGINE_view"] = view
        path = io.save(scene, tmp_path / "bad.gltf")
        with pytest.raises(ConfigError, match=message):
            SavedDemo(device, io.read_asset(path), str(path))
    document = json.loads(path.read_text())
    document["scenes"][0]["extensions"]["DEMOENGINE_timeline"]["tracks"][0]["path"] = "nodes/truck/scale"
    path.write_text(json.dumps(document))
    with pytest.raises(AssetError, match="not on the view"):
        io.read_asset(path)


def test_the_command_line_saves_a_demo_and_renders_it_refusing_a_files_options(tmp_path, capsys):
    path = tmp_path / "toys.glb"
    assert main(["save", "toys", str(path)]) == 0 and path.exists()
    assert main(["save", "check", str(tmp_path / "check.glb")]) == 2  # it poses its frames in code
    out = tmp_path / "frame.png"
    assert main(["render", str(path), "--time", "3", "-o", str(out), "--size", "64x36", "--msaa", "0"]) == 0
    assert out.exists()
    assert main(["render", str(path), "--camera", "camera", "-o", str(out), "--size", "64x36"]) == 2
    assert "sets its own" in capsys.readouterr().err
