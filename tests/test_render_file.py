"""``demoengine render FILE``: which camera looks, how its view fits the
output size (never stretched), and the background and exposure options."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from demoengine import io
from demoengine.cli import main
from demoengine.colorspace import srgb_encode
from demoengine.geometry import primitives
from demoengine.render.framing import fitted_camera
from demoengine.scene import Camera, Material, Node, Scene

from scenes import mesh_node, placed

GREY = 0.25  # linear value of the unlit quads


def quad(name: str, color, x: float, size=(2.0, 2.0)) -> Node:
    """An unlit quad in the z = 0 plane facing +z, centred at (x, 0, 0)."""
    import demoengine.geometry.transforms as transforms
    matrix = transforms.translation((x, 0.0, 0.0)) @ transforms.rotation((1, 0, 0), math.pi / 2)
    return mesh_node(name, primitives.plane(size), Material("unlit", {"color": color}), matrix=matrix)


def two_quads_two_cameras(folder):
    """A red quad at x = -10 seen by camera "left", a green one at x = +10 seen by "right" (aspect 1)."""
    lens = dict(fov_y=math.radians(30.0), aspect=1.0, near=0.1, far=100.0)
    scene = Scene([quad("red", (1.0, 0.0, 0.0, 1.0), -10.0), quad("green", (0.0, 1.0, 0.0, 1.0), 10.0),
                   placed("left", (-10.0, 0.0, 8.0), (-10.0, 0.0, 0.0), camera=Camera(**lens)),
                   placed("right", (10.0, 0.0, 8.0), (10.0, 0.0, 0.0), camera=Camera(**lens))])
    return io.save(scene, folder / "two.glb")


def render(path, out, *args, size="64x64") -> np.ndarray:
    assert main(["render", str(path), "-o", str(out), "--size", size, "--msaa", "0", *args]) == 0
    return np.asarray(Image.open(out))[..., :3].astype(int)


def test_fitting_widens_the_field_where_the_output_is_narrower_and_keeps_it_where_wider():
    camera_node = placed("cam", (0.0, 0.0, 5.0), (0.0, 0.0, 0.0),
                         camera=Camera(fov_y=0.8, aspect=2.0, near=0.1, far=50.0))
    scene = Scene([camera_node])
    narrow = fitted_camera(scene, camera_node, 1.0)
    np.testing.assert_allclose(narrow.matrix, scene.world_matrix(camera_node), atol=1e-6)
    assert narrow.camera.aspect is None
    # The camera's horizontal edge (x = d tan(fov/2) aspect at depth d) lands on the narrow output's edge.
    edge = 3.0 * math.tan(0.4) * 2.0
    clip = narrow.camera.projection_matrix(1.0) @ np.array([edge, 0.0, -3.0, 1.0])
    assert clip[0] / clip[3] == pytest.approx(1.0)
    wide = fitted_camera(scene, camera_node, 3.0)
    assert wide.camera.fov_y == pytest.approx(0.8) and wide.camera.aspect is None
    ortho = Node("o", camera=Camera("orthographic", xmag=2.0, ymag=1.0, near=0.0, far=10.0))
    scene = Scene([ortho])
    square = fitted_camera(scene, ortho, 1.0).camera
    assert (square.xmag, square.ymag) == (2.0, 2.0)
    wider = fitted_camera(scene, ortho, 4.0).camera
    assert (wider.xmag, wider.ymag) == (4.0, 1.0)


def test_the_camera_is_chosen_by_name_or_index(tmp_path, capsys):
    path = two_quads_two_cameras(tmp_path)
    shots = {name: render(path, tmp_path / f"{name}.png", *args)
             for name, args in {"default": [], "name": ["--camera", "right"], "index": ["--camera", "1"],
                                "first": ["--camera", "0"]}.items()}
    centre = (32, 32)
    assert tuple(shots["default"][centre]) == (255, 0, 0) and tuple(shots["first"][centre]) == (255, 0, 0)
    assert tuple(shots["name"][centre]) == (0, 255, 0) and tuple(shots["index"][centre]) == (0, 255, 0)
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--camera", "5"]) == 2
    assert "has 2 cameras" in (error := capsys.readouterr().err) and "0: left, 1: right" in error
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--camera", "top"]) == 2
    assert "no camera of that name" in capsys.readouterr().err
    assert main(["render", "check", "-o", str(tmp_path / "x.png"), "--camera", "0"]) == 2
    assert "--camera is for scene files" in capsys.readouterr().err
    lonely = io.save(Scene([quad("red", (1.0, 0.0, 0.0, 1.0), 0.0)]), tmp_path / "lonely.glb")
    assert main(["render", str(lonely), "-o", str(tmp_path / "x.png"), "--camera", "0"]) == 2
    assert "has no cameras" in capsys.readouterr().err


def test_a_square_stays_square_whatever_the_output_size(tmp_path):
    path = two_quads_two_cameras(tmp_path)
    for size in ("96x48", "48x96"):
        image = render(path, tmp_path / f"{size}.png", size=size)
        red = (image[..., 0] > 128) & (image[..., 1] < 64)
        rows, columns = np.flatnonzero(red.any(axis=1)), np.flatnonzero(red.any(axis=0))
        height, width = rows[-1] - rows[0] + 1, columns[-1] - columns[0] + 1
        assert abs(height - width) <= 2, (size, width, height)
        assert min(height, width) > 10


def test_background_and_exposure_change_the_picture(tmp_path, capsys):
    scene = Scene([quad("grey", (GREY, GREY, GREY, 1.0), 0.0),
                   placed("cam", (0.0, 0.0, 8.0), (0.0, 0.0, 0.0), camera=Camera(fov_y=math.radians(30.0)))])
    path = io.save(scene, tmp_path / "grey.glb")
    plain = render(path, tmp_path / "plain.png")
    hex_red = render(path, tmp_path / "red.png", "--background", "#ff0000")
    hex_grey = render(path, tmp_path / "grey.png", "--background", "#808080")  # sRGB: drawn as 128, not 188
    assert tuple(hex_grey[1, 1]) == (128, 128, 128)
    linear = render(path, tmp_path / "green.png", "--background", "0,0.5,0")
    brighter = render(path, tmp_path / "bright.png", "--exposure", "2")
    corner, centre = (1, 1), (32, 32)
    assert tuple(plain[corner]) == (0, 0, 0)
    assert tuple(hex_red[corner]) == (255, 0, 0)
    expected = round(float(srgb_encode(np.array([0.5]))[0]) * 255)
    assert abs(linear[corner][1] - expected) <= 1 and linear[corner][0] == 0
    assert abs(plain[centre][0] - round(float(srgb_encode(np.array([GREY]))[0]) * 255)) <= 1
    assert abs(brighter[centre][0] - round(float(srgb_encode(np.array([2 * GREY]))[0]) * 255)) <= 1
    for bad, words in ((["--exposure", "-1"], "exposure is a number in 0..1e+06"),
                       (["--exposure", "1e9"], "exposure is a number in 0..1e+06"),
                       (["--exposure", "nan"], "not a finite number"), (["--background", "1,2"], "is not R,G,B"),
                       (["--background", "0,-1,0"], "background is 3 numbers in 0..1e+06"),
                       (["--background", "#ff00"], "is not R,G,B")):
        with pytest.raises(SystemExit) as stopped:
            main(["render", str(path), "-o", str(tmp_path / "x.png"), *bad])
        assert stopped.value.code == 2 and words in capsys.readouterr().err


def animated_quad(folder, name: str, translations, scales):
    """A red unlit quad facing +z, moved and scaled from its first key (0 s) to its second (2 s)."""
    from demoengine.scene import Animation, AnimationSampler, Channel
    moving = mesh_node("red", primitives.plane((2.0, 2.0)), Material("unlit", {"color": (1.0, 0.0, 0.0, 1.0)}),
                       rotation=(math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)))
    scene = Scene([moving])
    scene.animations.append(Animation([
        Channel(AnimationSampler([0.0, 2.0], translations), moving, "translation"),
        Channel(AnimationSampler([0.0, 2.0], scales), moving, "scale")], name=name))
    return io.save(scene, folder / f"{name}.glb")


def red_extent(path, out, t: float) -> tuple[float, int]:
    """The red quad's mean column and width in a 96x96 frame at ``t``, all of it in view."""
    red = render(path, out, "--time", str(t), size="96x96")[..., 0] > 100
    rows, columns = np.flatnonzero(red.any(axis=1)), np.flatnonzero(red.any(axis=0))
    assert rows[0] > 0 and columns[0] > 0 and rows[-1] < 95 and columns[-1] < 95, t  # all of it in view
    return columns.mean(), columns[-1] - columns[0]


def test_a_file_without_a_camera_is_framed_once_over_its_whole_animation(tmp_path):
    """The camera framing a file is made once, over every pose, so a slide and a growth show (a camera
    framing each pose followed the quad and drew it the same at every time), and the quad stays in the
    frame throughout."""
    slide = animated_quad(tmp_path, "slide", [[-4.0, 0.0, 0.0], [4.0, 0.0, 0.0]], [[1.0] * 3, [1.0] * 3])
    (left, _), (middle, _), (right, _) = [red_extent(slide, tmp_path / f"s{t}.png", t) for t in (0.0, 1.0, 2.0)]
    assert left < middle - 10 < right - 20  # it slides across the frame, left to right
    grow = animated_quad(tmp_path, "grow", [[0.0] * 3, [0.0] * 3], [[1.0] * 3, [2.0] * 3])
    (_, small), (_, large) = [red_extent(grow, tmp_path / f"g{t}.png", t) for t in (0.0, 2.0)]
    assert 1.7 < large / small < 2.3  # and a growing one grows on screen


def test_a_turntable_circles_a_still_file_and_a_video_of_one_turns(tmp_path, capsys):
    """A red quad beside a green one, no animation: with --turntable 4 a quarter turn at 1 s shows them
    from another side, a whole turn at 4 s as at 0; a video of the still file without --seconds circles
    it in 8 s instead of being one frame."""
    scene = Scene([quad("red", (1.0, 0.0, 0.0, 1.0), -1.5, size=(1.0, 1.0)),
                   quad("green", (0.0, 1.0, 0.0, 1.0), 1.5, size=(1.0, 1.0))])
    path = io.save(scene, tmp_path / "still.glb")
    frames = [render(path, tmp_path / f"{t}.png", "--turntable", "4", "--time", str(t)) for t in (0.0, 1.0, 4.0)]
    assert np.abs(frames[0] - frames[1]).mean() > 5
    assert np.abs(frames[0] - frames[2]).max() <= 1
    assert main(["render", str(path), "-o", str(tmp_path / "x.png"), "--turntable", "4", "--camera", "0"]) == 2
    pytest.importorskip("imageio_ffmpeg")
    assert main(["video", str(path), "-o", str(tmp_path / "still.mp4"), "--size", "32x32", "--fps", "1",
                 "--quiet", "--msaa", "0"]) == 0
    captured = capsys.readouterr()
    assert "circling it once in 8 s" in captured.err and "(8 frames" in captured.out
