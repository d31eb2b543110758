"""Frames rendered in several processes (farm.py), locally or as Ray tasks: the same frames, byte for
byte, as one process writes; a worker killed mid-run loses no frame (the pool is rebuilt and the
missing frames dealt out again; Ray runs the task again), and a run stopped for good resumes at the
missing frames only."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time

import pytest

from demoengine.demos import get_demo
from demoengine.errors import DemoEngineError
from demoengine.farm import render_frames_in_processes
from demoengine.render import Renderer
from demoengine.video import VideoSettings, frame_path, missing_frames, render_frames

SETTINGS = VideoSettings("toys", (64, 36), 10.0, 20, 0)


@pytest.fixture(scope="module")
def reference(device, tmp_path_factory):
    """Each frame's bytes as one process renders them."""
    path = tmp_path_factory.mktemp("one") / "toys.mp4"
    demo, renderer = get_demo("toys", device), Renderer(device)
    try:
        folder = render_frames(demo, renderer, path, SETTINGS)
    finally:
        demo.release()
        renderer.release()
    return [frame_path(folder, f).read_bytes() for f in range(SETTINGS.frames)]


def test_two_processes_render_the_frames_one_process_renders(tmp_path, reference):
    seen = []
    folder = render_frames_in_processes("toys", tmp_path / "toys.mp4", SETTINGS, 2, progress=seen.append)
    assert [frame_path(folder, f).read_bytes() for f in range(SETTINGS.frames)] == reference
    assert seen[-1].done == seen[-1].total == SETTINGS.frames and seen[-1].rendered == SETTINGS.frames


def kill_a_worker_once_a_frame_is_there(folder, killed: list) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if folder.is_dir() and any(folder.glob("*.png")):
            workers = multiprocessing.active_children()
            if workers:
                os.kill(workers[0].pid, signal.SIGKILL)
                killed.append(workers[0].pid)
                return
        time.sleep(0.02)


def test_a_worker_killed_mid_run_loses_no_frame(tmp_path, reference):
    path = tmp_path / "toys.mp4"
    killed = []
    killer = threading.Thread(target=kill_a_worker_once_a_frame_is_there, args=(tmp_path / "toys.mp4.frames", killed))
    killer.start()
    folder = render_frames_in_processes("toys", path, SETTINGS, 2)
    killer.join()
    assert killed  # a worker did die mid-run
    assert [frame_path(folder, f).read_bytes() for f in range(SETTINGS.frames)] == reference


def test_a_run_stopped_for_good_resumes_at_the_missing_frames_only(tmp_path, reference):
    path = tmp_path / "toys.mp4"
    killed = []
    killer = threading.Thread(target=kill_a_worker_once_a_frame_is_there, args=(tmp_path / "toys.mp4.frames", killed))
    killer.start()
    with pytest.raises(DemoEngineError, match="resumes at the missing frames"):
        render_frames_in_processes("toys", path, SETTINGS, 2, retries=0)
    killer.join()
    folder = tmp_path / "toys.mp4.frames"
    missing = missing_frames(folder, SETTINGS)
    kept = {f: frame_path(folder, f).stat().st_mtime_ns for f in range(SETTINGS.frames) if f not in missing}
    assert missing and kept  # some frames were drawn, some were lost with the pool
    seen = []
    render_frames_in_processes("toys", path, SETTINGS, 2, progress=seen.append)
    assert seen[-1].rendered == len(missing)  # only the missing frames were drawn again
    assert all(frame_path(folder, f).stat().st_mtime_ns == t for f, t in kept.items())
    assert [frame_path(folder, f).read_bytes() for f in range(SETTINGS.frames)] == reference


def test_the_command_line_renders_a_saved_demos_video_in_processes(tmp_path, capsys):
    from demoengine.cli import main
    saved = tmp_path / "toys.glb"
    assert main(["save", "toys", str(saved)]) == 0
    out = tmp_path / "toys.mp4"
    assert main(["video", str(saved), "-o", str(out), "--seconds", "0.4", "--fps", "10", "--size", "64x36",
                 "--msaa", "0", "--workers", "2", "--quiet"]) == 0
    assert out.stat().st_size > 0 and "4 frames" in capsys.readouterr().out
    assert not (tmp_path / "toys.mp4.frames").exists()  # encoded, then the frames removed


def kill_a_ray_task_once_a_frame_is_there(folder, killed: list) -> None:
    """SIGKILL one Ray worker while it draws a batch (its process is titled after the task)."""
    import subprocess
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if folder.is_dir() and any(folder.glob("*.png")):
            found = subprocess.run(["pgrep", "-f", "ray::_draw_batch"], capture_output=True, text=True).stdout.split()
            if found:
                os.kill(int(found[0]), signal.SIGKILL)
                killed.append(int(found[0]))
                return
        time.sleep(0.02)


@pytest.mark.parametrize("kill", [False, True], ids=["whole", "a-worker-killed"])
def test_ray_renders_the_frames_one_process_renders_even_when_a_worker_is_killed(tmp_path, reference, kill):
    pytest.importorskip("ray", reason="the farm extra (ray) is not installed")
    from demoengine.farm import render_frames_on_ray
    killed = []
    killer = threading.Thread(target=kill_a_ray_task_once_a_frame_is_there,
                              args=(tmp_path / "toys.mp4.frames", killed))
    if kill:
        killer.start()
    folder = render_frames_on_ray("toys", tmp_path / "toys.mp4", SETTINGS, "local", workers=2)
    if kill:
        killer.join()
        assert killed  # a worker did die mid-run, and Ray ran its task again
    assert [frame_path(folder, f).read_bytes() for f in range(SETTINGS.frames)] == reference
