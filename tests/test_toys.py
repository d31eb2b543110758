"""The Toys demo: frames as pure functions of time, the rack focus, the
colour sequence, and its command-line renders (still and video)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from demoengine.cli import main
from demoengine.demos import DEMOS, get_demo
from demoengine.demos.base import KEY_RATE
from demoengine.demos.toys import COLOR_STEPS, RACK, ToysDemo, camera_at, car_pose, color_step_at, grade_at, top_pose
from demoengine.effects import ColorMatrixOptions
from demoengine.effects.dof import thin_lens_coc
from demoengine.errors import ConfigError
from demoengine.geometry import transforms
from demoengine.output import write_image
from demoengine.render import Renderer

SIZE = (160, 96)
BIG = (320, 192)


@pytest.fixture(scope="module")
def toys(device):
    device.make_current()
    demo = ToysDemo(device)
    renderer = Renderer(device)
    yield demo, renderer
    demo.release()
    renderer.release()


def pixel_of(demo: ToysDemo, point, size=SIZE) -> tuple[int, int]:
    """(row, column) where a world point lands in the current frame."""
    view = np.linalg.inv(demo.camera.world_matrix)
    clip = demo.lens.projection_matrix(size[0] / size[1]) @ view @ np.append(point, 1.0)
    ndc = clip[:3] / clip[3]
    return int((1 - ndc[1]) / 2 * size[1]), int((ndc[0] + 1) / 2 * size[0])


def difference(a: np.ndarray, b: np.ndarray, centre: tuple[int, int], radius: int = 10) -> float:
    """Mean absolute difference (8-bit levels) of two frames around a pixel."""
    window = (slice(centre[0] - radius, centre[0] + radius + 1), slice(centre[1] - radius, centre[1] + radius + 1))
    return float(np.abs(a[window][..., :3].astype(np.float64) - b[window][..., :3]).mean())


def test_a_frame_is_a_pure_function_of_time(toys):
    demo, renderer = toys
    first = demo.render(renderer, 3.0, SIZE)
    demo.render(renderer, 7.0, SIZE)
    again = demo.render(renderer, 3.0, SIZE)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, demo.render(renderer, 3.2, SIZE))  # and time does move things


def test_the_toys_motion_is_its_timeline_keyed_from_the_motions_functions(toys):
    """On a key the timeline gives the motion's own values; between keys it interpolates them closely;
    the camera, the lens and the grade are tracks too."""
    demo, _ = toys
    assert demo.timeline.duration == demo.duration
    paths = {track.path for track in demo.timeline.tracks}
    assert {"nodes/camera/translation", "nodes/camera/rotation", "cameras/lens/focus_distance",
            "view/post/color_matrix/saturation", "nodes/top 0/rotation", "nodes/locomotive/translation"} <= paths
    on_key = 75 / KEY_RATE
    demo.view_at(on_key)
    np.testing.assert_allclose(demo.camera.translation, camera_at(on_key)[0], atol=1e-6)  # keys in single precision
    np.testing.assert_allclose(demo.tops[1].translation, top_pose(1, on_key)[0], atol=1e-6)
    assert demo.grade.options.hue == pytest.approx(grade_at(on_key).hue, abs=1e-6)
    between = 75.5 / KEY_RATE
    demo.view_at(between)
    np.testing.assert_allclose(demo.cars[2].translation, car_pose(2, between)[0], atol=1e-4)  # 0.1 mm
    turn = np.abs(np.dot(demo.tops[0].rotation, top_pose(0, between)[1]))
    assert turn > np.cos(0.01)  # within a hundredth of a radian of the spin


def test_the_focus_racks_from_the_nearest_block_to_the_tower(toys):
    """Before the rack the lens follows the nearest block, after it the
    tower, and in between the focus distance only grows."""
    demo, _ = toys
    times = np.linspace(0, demo.duration, 41)
    rows = []
    for t in times:
        demo.view_at(t)
        view = np.linalg.inv(demo.camera.world_matrix)
        depth = [-(view @ np.append(demo.blocks[i].translation + (0, 0, 0.025), 1.0))[2] for i in (0, 5)]
        rows.append((demo.lens.focus_distance, *depth))
    focus, near, far = np.array(rows).T
    before, after = times <= RACK[0], times >= RACK[1]
    np.testing.assert_allclose(focus[before], near[before], rtol=1e-5)  # the world matrix is float32
    np.testing.assert_allclose(focus[after], far[after], rtol=1e-5)
    assert np.all(np.diff(focus[(times >= RACK[0]) & (times <= RACK[1])]) > 0)
    assert near.max() < 0.3 and far.min() > 1.2  # toys from very near the lens to far away


def test_the_picture_is_sharp_where_the_lens_is_focused(toys, artifacts):
    """Before the rack the nearest block is in focus and the tower blurred;
    after it the other way round: next to a render without depth of field,
    the focused toy differs by under 1 level in 255 on average, the other by
    over 10."""
    demo, renderer = toys
    differences = {}
    for t in (0.5, 9.0):
        demo.view_at(t)
        near_px = pixel_of(demo, demo.blocks[0].translation + (0, 0, 0.025), BIG)  # its front face
        far_px = pixel_of(demo, demo.blocks[5].translation + (0, 0, 0.025), BIG)
        blurred = demo.render(renderer, t, BIG)
        demo.post.remove(demo.dof)
        try:
            sharp = demo.render(renderer, t, BIG)
        finally:
            demo.post.insert(0, demo.dof)
        write_image(artifacts / f"toys-{t}.png", blurred)
        differences[t] = (difference(blurred, sharp, near_px), difference(blurred, sharp, far_px))
    assert differences[0.5][0] < 1 and differences[0.5][1] > 10, differences
    assert differences[9.0][0] > 10 and differences[9.0][1] < 1, differences
    # the blur at the out-of-focus end is strong: the lens's CoC there is several pixels
    demo.view_at(0.5)
    eye = demo.camera.world_matrix[:3, 3]
    coc = thin_lens_coc(demo.lens, demo.focus_depth(5, eye, eye + demo.camera.world_matrix[:3, :3] @ (0, 0, -1.0)))
    assert coc / demo.lens.sensor_height * BIG[1] > 6


def test_the_colour_sequence_steps_through_its_looks():
    middles = {name: (start + end) / 2 for name, start, end in COLOR_STEPS}
    assert [color_step_at(t) for t in middles.values()] == list(middles)
    assert grade_at(middles["neutral"]) == ColorMatrixOptions()
    assert abs(grade_at(middles["colour shift"]).hue) > 0.5
    assert grade_at(middles["black and white"]).saturation == pytest.approx(0.0, abs=1e-12)
    assert grade_at(middles["contrast"]).contrast > 1.3
    assert RACK[0] < RACK[1]


def test_black_and_white_frames_are_grey_and_colour_shifted_frames_are_not(toys):
    demo, renderer = toys
    grey = demo.render(renderer, 6.25, SIZE).astype(int)
    assert np.abs(grey[..., 0] - grey[..., 1]).max() <= 1 and np.abs(grey[..., 1] - grey[..., 2]).max() <= 1
    neutral = demo.render(renderer, 1.5, SIZE).astype(float)
    shifted = demo.render(renderer, 3.75, SIZE).astype(float)
    # the floor (bottom rows) is orange-brown; the hue shift turns it another way
    floor = (slice(SIZE[1] - 12, SIZE[1]), slice(SIZE[0] // 2, SIZE[0]))
    assert neutral[floor][..., 0].mean() > neutral[floor][..., 2].mean() + 30
    assert np.abs(shifted[floor][..., :3].mean(axis=(0, 1)) - neutral[floor][..., :3].mean(axis=(0, 1))).max() > 25


def test_every_dof_technique_renders_the_toys(device):
    for technique in ("simple", "multisample", "layered", "gather"):
        demo = ToysDemo(device, technique=technique)
        renderer = Renderer(device)
        image = demo.render(renderer, 3.0, (64, 40))
        assert image[..., :3].std() > 10
        demo.release()
        renderer.release()


def test_the_demos_are_registered_by_name(device):
    assert set(DEMOS) == {"check", "toys", "dawn", "ogre", "timemachine"}
    with pytest.raises(ConfigError, match="no demo"):
        get_demo("doom", device)
    with pytest.raises(ConfigError, match="has no option 'skin'"):
        get_demo("toys", device, {"skin": "modern"})


def test_render_toys_at_a_time_writes_the_frame(tmp_path, capsys):
    out = tmp_path / "toys.png"
    assert main(["render", "toys", "--time", "3", "-o", str(out), "--size", "96x64"]) == 0
    with Image.open(out) as image:
        assert image.size == (96, 64)
        assert np.asarray(image)[..., :3].std() > 10
    assert "t = 3 s" in capsys.readouterr().out


def test_video_writes_every_frame_and_resumes_after_an_interruption(tmp_path, device, capsys):
    import imageio_ffmpeg

    from demoengine.video import VideoSettings, frames_folder, render_frames, render_video

    out = tmp_path / "toys.mp4"
    settings = VideoSettings("toys", (64, 36), 4.0, 6)
    demo, renderer = ToysDemo(device), Renderer(device)
    try:
        class Interrupt(Exception):
            pass

        def stop_after_three(p):
            if p.rendered == 3:
                raise Interrupt

        with pytest.raises(Interrupt):
            render_frames(demo, renderer, out, settings, stop_after_three)
        folder = frames_folder(out)
        assert sorted(p.name for p in folder.glob("*.png")) == [f"{i:06d}.png" for i in range(3)]
        assert not out.exists()
        seen = []
        render_video(demo, renderer, out, settings, progress=seen.append, keep_frames=True)
        assert [p.rendered for p in seen] == [0, 0, 0, 1, 2, 3]  # only the missing frames were drawn
        frame4 = np.asarray(Image.open(folder / "000004.png"))
        np.testing.assert_array_equal(frame4, demo.render(renderer, 1.0, (64, 36)))  # frame 4 is t = 4 / 4 s
        # damaged frames (empty, cut short, another size) are rendered again on resume, and only they
        whole = {i: (folder / f"{i:06d}.png").read_bytes() for i in range(6)}
        (folder / "000001.png").write_bytes(b"")
        (folder / "000002.png").write_bytes(whole[2][: len(whole[2]) // 2])
        write_image(folder / "000005.png", np.zeros((8, 8, 3), np.uint8))
        from demoengine.errors import OutputError
        from demoengine.video import encode
        with pytest.raises(OutputError, match="frame 000001.png cannot be read"):
            encode(folder, out, settings)
        seen = []
        render_video(demo, renderer, out, settings, progress=seen.append, keep_frames=True)
        assert [p.rendered for p in seen] == [0, 1, 2, 2, 2, 3]
        assert all((folder / f"{i:06d}.png").read_bytes() == whole[i] for i in range(6))
        # a different setting refuses the folder instead of mixing frames, the demo's options included
        with pytest.raises(ConfigError, match="another render"):
            render_frames(demo, renderer, out, VideoSettings("toys", (64, 36), 8.0, 6))
        with pytest.raises(ConfigError, match="another render"):
            render_frames(demo, renderer, out, VideoSettings("toys", (64, 36), 4.0, 6, options={"skin": "x"}))
    finally:
        demo.release()
        renderer.release()
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (64, 36) and len(frames) == 6

    # the command line: a progress bar, the folder removed afterwards
    cli_out = tmp_path / "cli.mp4"
    assert main(["video", "toys", "-o", str(cli_out), "--seconds", "0.5", "--fps", "4", "--size", "32x18"]) == 0
    captured = capsys.readouterr()
    assert "2/2 frames" in captured.err and "wrote" in captured.out
    assert cli_out.is_file() and not frames_folder(cli_out).exists()


@pytest.mark.parametrize("args,message", [(["--size", "33x18"], "odd side"), (["-o", "x.gif"], "suffix"),
                                          (["--fps", "0"], "argument --fps: '0' is not above zero"),
                                          (["--seconds", "-1"], "argument --seconds: '-1' is not above zero")])
def test_video_arguments_are_checked(tmp_path, capsys, args, message):
    base = {"-o": str(tmp_path / "v.mp4"), "--size": "32x18", "--seconds": "0.5", "--fps": "4"}
    for flag, value in zip(args[::2], args[1::2]):
        base[flag] = value if flag != "-o" else str(tmp_path / value)
    argv = ["video", "toys"] + [x for pair in base.items() for x in pair]
    try:
        status = main(argv)
    except SystemExit as stopped:  # the argument parser's own refusal
        status = stopped.code
    assert status == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
