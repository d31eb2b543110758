"""The command line and atomic output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from demoengine.cli import main, parse_size
from demoengine.errors import ConfigError, OutputError
from demoengine.output import atomic_path, write_image


def test_render_check_writes_a_png_of_the_asked_size(tmp_path, capsys):
    out = tmp_path / "check.png"
    assert main(["render", "check", "-o", str(out), "--size", "96x64"]) == 0
    with Image.open(out) as image:
        assert image.size == (96, 64) and image.format == "PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["check.png"]  # no temporary left behind
    assert "wrote" in capsys.readouterr().out


def test_a_contact_sheet_tiles_a_demos_moments_with_their_times(tmp_path, capsys):
    """``render --sheet N``: N frames at the middles of even shares of the timeline, three across, each
    the frame ``render --time`` gives there (but for its label's corner), labelled with its time; the
    tiler refuses frames of two sizes or a label short."""
    from demoengine.output import contact_sheet
    out, single = tmp_path / "sheet.png", tmp_path / "one.png"
    assert main(["render", "toys", "--sheet", "4", "--size", "64x36", "--msaa", "0", "-o", str(out)]) == 0
    assert "4 frames over 10 s" in capsys.readouterr().out
    assert main(["render", "toys", "--time", "6.25", "--size", "64x36", "--msaa", "0", "-o", str(single)]) == 0
    with Image.open(out) as sheet, Image.open(single) as one:
        sheet, one = np.asarray(sheet.convert("RGB")), np.asarray(one.convert("RGB"))
    assert sheet.shape == (72, 192, 3)
    third = sheet[:36, 128:]  # the third frame (1.25, 3.75, 6.25, 8.75 s): first row, last column
    np.testing.assert_array_equal(third[:24], one[:24])  # above its label
    assert np.all(third[-12:, :4] == 0)  # the label's dark band
    assert not np.array_equal(sheet[:36, :64], sheet[:36, 64:128])  # the moments differ
    with pytest.raises(ConfigError, match="one size"):
        contact_sheet([one, one[:10]], ["a", "b"])
    with pytest.raises(ConfigError, match="one label each"):
        contact_sheet([one], [])
    with pytest.raises(SystemExit):
        main(["render", "toys", "--sheet", "40", "-o", str(out)])


@pytest.mark.parametrize("size,message", [("0x5", "positive"), ("ten", "WIDTHxHEIGHT"), ("-5x10", "--size=-VALUE"),
                                          ("100000x10", "larger than this device draws"),
                                          ("10x100000", "larger than this device draws")])
def test_bad_sizes_are_reported_in_one_line(tmp_path, capsys, size, message):
    """A size the arguments cannot be (argparse's exit, before any device) or the device cannot draw."""
    try:
        status = main(["render", "check", "-o", str(tmp_path / "x.png"), "--size", size])
    except SystemExit as stopped:
        status = stopped.code
    assert status == 2
    err = capsys.readouterr().err
    assert message in err and (len(err.splitlines()) == 1 or "hint:" in err.splitlines()[1])
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("arguments,message", [
    (["render", "toys", "--msaa", "3"], "'3' is not a sample count GL draws with"),
    (["render", "toys", "--option", "=x"], "is not NAME=VALUE"),
    (["render", "nosuchdemo"], "demos: check, toys, dawn, ogre, timemachine"),
    (["video", "toys", "--workers", "0"], "'0' is not between 1 and 65536"),
    (["video", "toys", "--seconds", "1e6"], "30,000,000 frames"),
    (["render"], "the following arguments are required"),
    (["bake-ao", "--rays", "0"], "between 1 and 65536"),
])
def test_misuse_exits_2_with_one_line_and_a_hint_at_most(tmp_path, capsys, arguments, message):
    try:
        status = main([*arguments, "-o", str(tmp_path / "x.mp4")])
    except SystemExit as stopped:
        status = stopped.code
    assert status == 2
    lines = capsys.readouterr().err.splitlines()
    assert message in "\n".join(lines) and lines[0].startswith("demoengine") and "Traceback" not in lines
    assert len(lines) == 1 or (len(lines) == 2 and lines[1].startswith("  hint:")), lines
    assert not any(tmp_path.iterdir())


def test_render_draws_a_demo_at_its_own_size(tmp_path):
    assert main(["render", "toys", "-o", str(tmp_path / "toys.png"), "--msaa", "0"]) == 0
    with Image.open(tmp_path / "toys.png") as image:
        assert image.size == (960, 540)


def test_a_missing_output_folder_is_reported(tmp_path, capsys):
    assert main(["render", "check", "-o", str(tmp_path / "no" / "x.png"), "--size", "8x8"]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["render", "check"], ["video", "check"]])
def test_a_folder_as_the_output_is_refused_before_any_work(tmp_path, capsys, monkeypatch, command):
    from demoengine.gpu import Device

    def no_device(*args, **kwargs):
        raise AssertionError("a device was made before the destination was checked")
    monkeypatch.setattr(Device, "headless", no_device)
    folder = tmp_path / "frames.mp4"
    folder.mkdir()
    assert main([*command, "-o", str(folder), "--size", "8x8"]) == 2
    error = capsys.readouterr().err
    assert "the destination is a folder" in error and str(folder) in error
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("arguments,message", [
    (["render", "check", "--time", "nan"], "'nan' is not a finite number"),
    (["render", "check", "--time", "inf"], "'inf' is not a finite number"),
    (["render", "check", "--time", "-1"], "'-1' is before the start"),
    (["render", "check", "--time", "soon"], "'soon' is not a number"),
    (["video", "check", "--fps", "nan"], "'nan' is not a finite number"),
    (["video", "check", "--fps", "0"], "'0' is not above zero"),
    (["video", "check", "--seconds", "inf"], "'inf' is not a finite number"),
])
def test_times_and_rates_must_be_finite_and_in_range(tmp_path, capsys, arguments, message):
    with pytest.raises(SystemExit) as stopped:
        main([*arguments, "-o", str(tmp_path / "x.mp4")])
    assert stopped.value.code == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_an_interrupt_is_one_line_and_status_130(tmp_path, capsys, monkeypatch):
    from demoengine import cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "_render_image", interrupted)
    assert main(["render", "check", "-o", str(tmp_path / "x.png"), "--size", "8x8"]) == 130
    assert capsys.readouterr().err == "demoengine: interrupted\n"
    assert not any(tmp_path.iterdir())


def test_the_largest_image_is_bounded_by_every_limit(device):
    from dataclasses import replace
    caps = device.capabilities
    assert caps.max_image_size == (min(caps.max_texture_size, caps.max_renderbuffer_size, caps.max_viewport_dims[0]),
                                   min(caps.max_texture_size, caps.max_renderbuffer_size, caps.max_viewport_dims[1]))
    narrow = replace(caps, max_viewport_dims=(caps.max_texture_size, 1000), max_renderbuffer_size=2000)
    assert narrow.max_image_size == (2000, 1000)


def test_info_prints_capabilities_as_json(capsys):
    assert main(["info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["gl_version"] >= "4.1" and info["renderer"]


def test_the_module_runs_as_a_command():
    result = subprocess.run([sys.executable, "-m", "demoengine", "info"], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0 and "renderer" in result.stdout


def test_parse_size():
    assert parse_size("640x360") == (640, 360)
    assert parse_size(" 8 X 9 ") == (8, 9)
    with pytest.raises(ConfigError):
        parse_size("-1x4")


def test_a_failed_write_keeps_the_old_file(tmp_path):
    path = tmp_path / "image.png"
    first = np.full((4, 4, 3), 200, np.uint8)
    write_image(path, first)
    with pytest.raises(RuntimeError):
        with atomic_path(path) as temporary:
            temporary.write_bytes(b"half an ima")
            raise RuntimeError("the renderer crashed")
    np.testing.assert_array_equal(np.asarray(Image.open(path)), first)
    assert [p.name for p in tmp_path.iterdir()] == ["image.png"]


def test_written_files_get_the_usual_permissions(tmp_path):
    import os
    mask = os.umask(0o022)
    try:
        path = write_image(tmp_path / "image.png", np.zeros((2, 2, 3), np.uint8))
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_write_image_checks_its_input(tmp_path):
    with pytest.raises(ConfigError, match="suffix"):
        write_image(tmp_path / "x.exr", np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(ConfigError, match="uint8"):
        write_image(tmp_path / "x.png", np.zeros((2, 2, 3)))
    with pytest.raises(OutputError, match="does not exist"):
        write_image(tmp_path / "missing" / "x.png", np.zeros((2, 2, 3), np.uint8))
    jpeg = write_image(tmp_path / "x.jpg", np.zeros((2, 2, 4), np.uint8))
    assert Image.open(jpeg).format == "JPEG"


def test_info_of_a_scene_file_as_json(tmp_path, capsys):
    import sys
    sys.path.insert(0, str(Path(__file__).parent))
    from gltf_fixtures import skinned_strip, textured_box
    box = textured_box("binary", tmp_path)
    assert main(["info", str(box), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    required = {"nodes", "meshes", "primitives", "vertices", "indices", "materials", "textures", "images", "cameras",
                "lights", "skins", "joints", "morph_targets", "animations", "extensions_used", "bounds"}
    assert required <= set(info)
    assert (info["nodes"], info["meshes"], info["primitives"], info["vertices"], info["indices"]) == (3, 1, 1, 8, 36)
    assert (info["materials"], info["textures"], info["images"], info["cameras"], info["lights"]) == (1, 1, 1, 1, 1)
    assert info["bounds"] == {"min": [-0.5, 0.0, -0.5], "max": [0.5, 1.0, 0.5]}
    assert "KHR_texture_transform" in info["extensions_used"]
    strip = skinned_strip(tmp_path)
    assert main(["info", str(strip), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["skins"] == 1 and info["joints"] == [2]
    assert info["animations"] == [{"name": "bend", "duration": 2.0, "channels": 1}]
    assert main(["info", str(strip)]) == 0
    text = capsys.readouterr().out
    assert "root" in text and "tip" in text and "bend 2.00 s" in text


def test_convert_and_render_a_scene_file(tmp_path, capsys):
    obj = tmp_path / "tri.obj"
    obj.write_text("o Tri\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n")
    assert main(["convert", str(obj), str(tmp_path / "tri.glb")]) == 0
    assert main(["render", str(tmp_path / "tri.glb"), "-o", str(tmp_path / "tri.png"), "--size", "48x32"]) == 0
    image = np.asarray(Image.open(tmp_path / "tri.png"))
    assert image.shape == (32, 48, 4)
    assert image[16, 24, :3].max() > 40  # the framing camera and default sun show the triangle
    assert main(["render", str(tmp_path / "missing.glb"), "-o", str(tmp_path / "x.png")]) == 2
    assert "cannot read the file" in capsys.readouterr().err


def test_msaa_gives_a_rendered_files_edges_partial_coverage(tmp_path):
    from demoengine import io
    from demoengine.geometry import primitives
    from demoengine.scene import Camera, Material, Mesh, Node, Primitive, Scene
    box = primitives.box()
    white = Primitive({"POSITION": box.positions}, box.indices, material=Material("unlit"))
    scene = Scene([Node("box", mesh=Mesh([white]), translation=(0.0, 0.0, -3.0), rotation=(0.0, 0.3, 0.1, 0.95)),
                   Node("camera", camera=Camera())])
    path = io.save(scene, tmp_path / "box.glb")
    between = {}
    for samples in ("0", "4"):
        out = tmp_path / f"box-{samples}.png"
        assert main(["render", str(path), "-o", str(out), "--size", "64x64", "--msaa", samples]) == 0
        with Image.open(out) as image:
            grey = np.asarray(image.convert("L"))
        between[samples] = int(np.count_nonzero((grey > 0) & (grey < 255)))  # white on black: only edges
    assert between["0"] == 0 and between["4"] > 20
    with pytest.raises(SystemExit):
        main(["render", "check", "-o", str(tmp_path / "x.png"), "--msaa", "32"])


def test_parts_left_by_killed_writes_are_removed_by_the_next_success(tmp_path):
    import os
    import time
    from demoengine.output import write_image
    target = tmp_path / "shot [1].png"  # glob's special characters are taken literally
    stale = tmp_path / ".shot [1].png.k1ll3d.part"
    stale.write_bytes(b"half a png")
    os.utime(stale, (time.time() - 60, time.time() - 60))
    writing = tmp_path / ".shot [1].png.busy.part"  # another write still going: changed after ours began
    writing.write_bytes(b"still coming")
    os.utime(writing, (time.time() + 60, time.time() + 60))
    other = tmp_path / ".other.png.k1ll3d.part"
    other.write_bytes(b"not ours")
    os.utime(other, (time.time() - 60, time.time() - 60))
    write_image(target, np.zeros((2, 2, 3), np.uint8))
    assert target.is_file() and not stale.exists() and writing.exists() and other.exists()


LIGHT_START = """
import sys
class Stop:
    def find_spec(self, name, path, target=None):
        if name == sys.argv[1]:
            raise KeyboardInterrupt
        return None
sys.meta_path.insert(0, Stop())
from demoengine.cli import build_parser, main
if sys.argv[2] == "help":
    build_parser().format_help()
    print(sorted(m for m in sys.modules if m.startswith(("demoengine.", "numpy", "moderngl"))))
else:
    sys.exit(main(["video", "toys", "-o", "x.mp4"]))
"""


def test_the_command_line_starts_without_the_engine_and_a_ctrl_c_while_it_imports_is_one_line(tmp_path):
    """The command line imports the demos (most of a second) only when a command or a command's help
    needs them, so `demoengine --help` is quick, and a Ctrl-C while a command imports the engine is the
    one line of any interrupt (it was a traceback before main had started)."""
    import subprocess
    import sys
    shown = subprocess.run([sys.executable, "-c", LIGHT_START, "none", "help"], capture_output=True, text=True,
                           timeout=60, cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    loaded = eval(shown.stdout)
    assert "demoengine.demos" not in loaded and "moderngl" not in loaded and "numpy" not in loaded, loaded
    stopped = subprocess.run([sys.executable, "-c", LIGHT_START, "demoengine.video", "run"], capture_output=True,
                             text=True, timeout=60, cwd=tmp_path)
    assert stopped.returncode == 130 and stopped.stderr == "demoengine: interrupted\n", stopped.stderr


def test_the_looks_options_are_checked_and_described_by_the_views_declarations(monkeypatch):
    """--exposure and --background take the View's range and show its default: a changed declaration
    changes both, with nothing typed again in the command line."""
    import argparse
    from demoengine import cli
    from demoengine.params import declared
    from demoengine.render import View
    exposure = declared(View)["exposure"]
    monkeypatch.setitem(declared(View), "exposure", type(exposure)(**{**exposure.__dict__, "default": 0.5,
                                                                       "range": (0.0, 4.0)}))
    render = cli.build_parser()._subparsers._group_actions[0].choices["render"]
    text = " ".join(render.format_help().split())
    assert "display values (default 0.5)" in text and "hex colour (default 0,0,0)" in text
    assert cli.exposure("4") == 4.0
    with pytest.raises(argparse.ArgumentTypeError, match="exposure is a number in 0..4"):
        cli.exposure("4.5")


def test_render_draws_a_files_material_variant(tmp_path, capsys):
    """``--variant NAME`` draws that variant (the quad red, framed from above); ``info`` lists the variants;
    a name the file does not have is a clear error (exit 2) naming those it has."""
    from test_gltf_extensions import variants_file
    source = tmp_path / "variants.glb"
    source.write_bytes(variants_file())
    out = tmp_path / "red.png"
    assert main(["render", str(source), "--variant", "red", "-o", str(out), "--size", "32x32", "--msaa", "0"]) == 0
    with Image.open(out) as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3).astype(int)
    assert np.any((pixels[:, 0] > 200) & (pixels[:, 1] < 30) & (pixels[:, 2] < 30))
    assert main(["info", str(source), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["variants"] == ["red", "blue", "unmapped"]
    assert main(["render", str(source), "--variant", "green", "-o", str(out), "--size", "8x8"]) == 2
    assert "'red', 'blue', 'unmapped'" in capsys.readouterr().err
