"""A Toys clip with ground-truth depth of field (each frame the average of
64 views across the lens), rendered by one process, by N worker processes
and by N tasks at a time on a Ray started here (farm.py), in the same run,
into frames folders as `demoengine video` writes them: frames per second
each way, the speedups, each farm's overhead per frame (its wall time
beyond one process's time shared among the workers), and whether the frames
are byte-identical. Without the farm extra, Ray's row says "not measured".

One process here is the single-process path: one device, one demo, frames
in order. Each worker starts its own interpreter, device and demo (the
start is part of its time). On llvmpipe every process already rasterizes
on all the machine's cores, so the workers share the same cores.

    python bench/farm.py [--seconds 2] [--fps 30] [--size 640x360] [--workers 2] [--quick] [--json]

``--quick`` renders 12 frames at 320x180 (under two minutes on busy cores):
fewer and smaller frames, the same three ways and the same ratios.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import tempfile
import time
from pathlib import Path

from demoengine.cli import parse_size
from demoengine.demos import get_demo
from demoengine.farm import render_frames_in_processes, render_frames_on_ray
from demoengine.gpu import Device
from demoengine.render import Renderer
from demoengine.video import VideoSettings, frame_path, render_frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=None, help="clip length (default 2, quick 0.4)")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--size", type=parse_size, default=None, help="frame size (default 640x360, quick 320x180)")
    parser.add_argument("--quick", action="store_true", help="12 frames at 320x180")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON object last")
    args = parser.parse_args()
    args.seconds = args.seconds or (0.4 if args.quick else 2.0)
    args.size = args.size or ((320, 180) if args.quick else (640, 360))
    options = {"technique": "ground_truth"}
    settings = VideoSettings("toys", args.size, args.fps, max(1, round(args.seconds * args.fps)), 0, options)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        start = time.perf_counter()
        with Device.headless() as device:
            demo, renderer = get_demo("toys", device, options), Renderer(device)
            lens_samples = demo.dof.options.lens_samples
            one = render_frames(demo, renderer, folder / "one.mp4", settings)
            demo.release()
            renderer.release()
            renderer_name = device.capabilities.renderer
        one_seconds = time.perf_counter() - start
        farms = {"processes": lambda out: render_frames_in_processes("toys", out, settings, args.workers)}
        if importlib.util.find_spec("ray") is not None:
            farms["ray local"] = lambda out: render_frames_on_ray("toys", out, settings, "local", workers=args.workers)
        frames = settings.frames
        rows = {}
        for name, farm in farms.items():
            start = time.perf_counter()
            drawn = farm(folder / f"{name.replace(' ', '-')}.mp4")
            seconds = time.perf_counter() - start
            rows[name] = {"seconds": round(seconds, 2), "fps": round(frames / seconds, 4),
                          "speedup": round(one_seconds / seconds, 4),
                          "overhead_ms_per_frame": round((seconds - one_seconds / args.workers) / frames * 1e3, 1),
                          "frames_identical": all(frame_path(one, f).read_bytes() == frame_path(drawn, f).read_bytes()
                                                  for f in range(frames))}
    figures = {"quick": args.quick, "frames": frames, "size": list(args.size), "lens_samples": lens_samples,
               "workers": args.workers,
               "renderer": renderer_name, "one_process_seconds": round(one_seconds, 2),
               "one_process_fps": round(frames / one_seconds, 4), "farms": rows}
    print(f"Toys, {frames} frames at {args.size[0]}x{args.size[1]}, ground-truth depth of field ({lens_samples} "
          f"lens samples), on {renderer_name}")
    print(f"  {'1 process':<22} {one_seconds:7.1f} s  {figures['one_process_fps']:.3f} frames/s")
    for name in ("processes", "ray local"):
        label = f"{args.workers} {'processes' if name == 'processes' else 'Ray tasks (local)'}"
        row = rows.get(name)
        if row is None:
            print(f"  {label:<22} not measured (pip install 'demoengine[farm]')")
            continue
        print(f"  {label:<22} {row['seconds']:7.1f} s  {row['fps']:.3f} frames/s  speedup {row['speedup']:.2f}x  "
              f"overhead {row['overhead_ms_per_frame']:.0f} ms a frame beyond 1/{args.workers} of one process; "
              f"frames byte-identical: {row['frames_identical']}")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
