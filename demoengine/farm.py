"""A video's frames rendered by several processes at once, each with its own
headless device and its own copy of the demo: the same frames folder, the
same atomic frames and the same resume rule as one process
(``video.render_frames``), since a frame is a pure function of time. The
missing frames are dealt out in small batches; a worker that dies (killed,
out of memory, a driver crash) loses at most the frame it was drawing: the
pool is rebuilt and the frames still missing are dealt out again, up to
``retries`` times, and a run stopped for good resumes at the missing
frames only."""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Callable

from .errors import DemoEngineError
from .video import Progress, VideoSettings, missing_frames, prepare_frames, write_frame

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


def _start_worker(source: str, settings: VideoSettings) -> None:
    """A worker process's device, renderer and demo, made once for all its tasks."""
    from .demos import open_demo
    from .gpu import Device
    from .render import Renderer
    device = Device.headless()
    _worker.update(device=device, renderer=Renderer(device), demo=open_demo(source, device, settings.options),
                   settings=settings)


def _draw(folder: str, frames: list[int]) -> int:
    """Render ``frames`` into the folder (each written atomically); how many were drawn."""
    demo, renderer, settings = _worker["demo"], _worker["renderer"], _worker["settings"]
    for frame in frames:
        write_frame(Path(folder), frame, demo.render(renderer, settings.time_of(frame), settings.size,
                                                     msaa=settings.msaa))
    return len(frames)
