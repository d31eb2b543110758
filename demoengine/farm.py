"""A video's frames rendered by several processes at once, each with its own
headless device and its own copy of the demo: the same frames folder, the
same atomic frames and the same resume rule as one process
(``video.render_frames``), since a frame is a pure function of time. The
missing frames are dealt out in small batches; a worker that dies (killed,
out of memory, a driver crash) loses at most the frame it was drawing: the
pool is rebuilt and the frames still missing are dealt out again, up to
``retries`` times, and a run stopped for good resumes at the missing
frames only.

On a Ray cluster (``render_frames_on_ray``, the ``farm`` extra) each batch
is a task that makes its own device and demo (a saved demo's file travels
with it, as bytes) and returns its frames as PNG bytes, which are written
into the folder as they come; Ray runs a task again when its worker dies."""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Callable

from .errors import DemoEngineError
from .output import png_bytes, write_bytes
from .video import Progress, VideoSettings, frame_path, missing_frames, prepare_frames, write_frame

#: Frames a task holds: small, so the work stays balanced and a lost worker loses little.
BATCH = 4

_worker: dict = {}


def render_frames_in_processes(source: str, path: str | Path, settings: VideoSettings, workers: int, *,
                               progress: Callable[[Progress], None] | None = None, retries: int = 2) -> Path:
    """Render every frame missing from the video's frames folder in ``workers`` processes, each drawing
    the demo ``source`` (a built-in demo's name or a saved demo's file); return the folder."""
    folder = prepare_frames(path, settings)
    total, start, rendered = settings.frames, time.perf_counter(), 0
    for attempt in range(retries + 1):
        missing = missing_frames(folder, settings)
        if not missing:
            break
        batches = [missing[i:i + BATCH] for i in range(0, len(missing), BATCH)]
        done = total - len(missing)
        try:
            with ProcessPoolExecutor(max_workers=min(workers, len(batches)), mp_context=get_context("spawn"),
                                     initializer=_start_worker, initargs=(source, settings)) as pool:
                for finished in as_completed([pool.submit(_draw, str(folder), batch) for batch in batches]):
                    count = finished.result()
                    done, rendered = done + count, rendered + count
                    if progress is not None:
                        progress(Progress(done, total, rendered, time.perf_counter() - start))
        except BrokenProcessPool:
            if attempt == retries:
                raise DemoEngineError(f"workers died {retries + 1} times; {len(missing_frames(folder, settings))} "
                                      "frames are still missing", where=str(folder),
                                      hint="run the command again: it resumes at the missing frames") from None
    return folder


def render_frames_on_ray(source: str, path: str | Path, settings: VideoSettings, address: str, *,
                         workers: int | None = None, progress: Callable[[Progress], None] | None = None,
                         retries: int = 3) -> Path:
    """Render every frame missing from the video's frames folder as Ray tasks on the cluster at
    ``address`` (``local``: a Ray started here with ``workers`` CPUs, and stopped after); return the
    folder. A task whose worker dies is run again, up to ``retries`` times."""
    ray = _ray()
    folder = prepare_frames(path, settings)
    missing = missing_frames(folder, settings)
    if not missing:
        return folder
    started = not ray.is_initialized()
    if started:
        _start_ray(ray, address, workers)
    try:
        from .demos import DEMOS
        payload = None if source in DEMOS else Path(source).read_bytes()  # the file goes where the task runs
        task = ray.remote(num_cpus=1, max_retries=retries)(_draw_batch)
        pending = {task.remote(source, payload, settings, missing[i:i + BATCH]): i
                   for i in range(0, len(missing), BATCH)}
        total, done, rendered, start = settings.frames, settings.frames - len(missing), 0, time.perf_counter()
        while pending:
            (finished,), _ = ray.wait(list(pending), num_returns=1)
            del pending[finished]
            try:
                frames = ray.get(finished)
            except ray.exceptions.RayError as exc:
                raise DemoEngineError(f"a batch of frames failed on Ray ({type(exc).__name__}: {exc})",
                                      where=str(folder), hint="run the command again: it resumes at the "
                                      "missing frames") from None
            for frame, png in frames:
                write_bytes(frame_path(folder, frame), png)
            done, rendered = done + len(frames), rendered + len(frames)
            if progress is not None:
                progress(Progress(done, total, rendered, time.perf_counter() - start))
    finally:
        if started:
            ray.shutdown()
    return folder


def _ray():
    try:
        import ray
    except ImportError:
        raise DemoEngineError("rendering on Ray needs ray, which is not installed",
                              hint="pip install 'demoengine[farm]'") from None
    return ray


def _start_ray(ray, address: str, workers: int | None) -> None:
    """Connect to the Ray cluster at ``address`` (or start one here for ``local``), its failures in the
    engine's words: Ray raises what its client, its address lookup or its socket raised."""
    try:
        ray.init(address=None if address == "local" else address, num_cpus=workers if address == "local" else None,
                 include_dashboard=False, log_to_driver=False)
    except Exception as exc:
        client = address.startswith("ray://")
        raise DemoEngineError(f"could not reach Ray at {address} ({type(exc).__name__}: "
                              f"{str(exc).splitlines()[0] if str(exc) else 'no reason given'})",
                              hint="ray:// addresses need Ray's client: pip install 'ray[client]'" if client and
                              "client" in str(exc).lower() else "is the cluster running, and the address its head's?"
                              ) from None


def _draw_batch(source: str, payload: bytes | None, settings: VideoSettings, frames: list[int]) -> list:
    """A Ray task: a device and the demo of its own, ``frames`` drawn and returned as (frame, PNG bytes)."""
    from .demos import open_demo
    from .gpu import Device
    from .render import Renderer
    with Device.headless() as device:
        demo = open_demo(source, device, settings.options, data=payload, looks=settings.looks)
        renderer = Renderer(device)
        try:
            return [(frame, png_bytes(demo.render(renderer, settings.time_of(frame), settings.size,
                                                  msaa=settings.msaa))) for frame in frames]
        finally:
            demo.release()
            renderer.release()


def _start_worker(source: str, settings: VideoSettings) -> None:
    """A worker process's device, renderer and demo, made once for all its tasks."""
    from .demos import open_demo
    from .gpu import Device
    from .render import Renderer
    device = Device.headless()
    _worker.update(device=device, renderer=Renderer(device),
                   demo=open_demo(source, device, settings.options, looks=settings.looks),
                   settings=settings)


def _draw(folder: str, frames: list[int]) -> int:
    """Render ``frames`` into the folder (each written atomically); how many were drawn."""
    demo, renderer, settings = _worker["demo"], _worker["renderer"], _worker["settings"]
    for frame in frames:
        write_frame(Path(folder), frame, demo.render(renderer, settings.time_of(frame), settings.size,
                                                     msaa=settings.msaa))
    return len(frames)
