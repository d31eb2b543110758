"""Depth of field: each technique's PSNR against the ground truth and its GPU
time relative to the simple method, on the Toys scene, in one run.

The Toys demo at a fixed time (mid rack focus, so blur lies both before and
behind the focus plane), 256x256, without the colour grade. The reference is
the accumulation-buffer ground truth with 256 lens samples; the ground truth
row itself uses the demo's 64, so its PSNR says how far 64 samples are from
converged. GPU time is the DOF pass alone (timer queries around it, median
of the repeats); layered and ground truth include the scene passes they draw.
The fast techniques clamp the CoC at the demo's max_coc (3.5% of the image
height); the ground truth does not, which is part of their error.

    python bench/dof_quality.py [--time 4.0] [--size 256] [--repeats 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics

import numpy as np

from demoengine.demos.toys import ToysDemo
from demoengine.effects.dof import TECHNIQUES
from demoengine.gpu import Device, GpuTimers
from demoengine.render import Renderer
from demoengine.render.post import PostPass


class TimedPass(PostPass):
    """A post pass measured with a GPU timer query."""

    def __init__(self, inner: PostPass, timers: GpuTimers):
        self.inner, self.timers, self.stage = inner, timers, inner.stage

    def apply(self, context, source, destination) -> None:
        with self.timers.measure("dof"):
            self.inner.apply(context, source, destination)


def psnr(image: np.ndarray, reference: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB of 8-bit RGB images."""
    mse = np.mean((image[..., :3].astype(np.float64) - reference[..., :3]) ** 2)
    return float("inf") if mse == 0 else float(10 * np.log10(255.0 ** 2 / mse))


def render(device, renderer, technique: str | None, time: float, size, repeats: int, timers,
           lens_samples: int | None = None):
    """The frame, and the DOF pass's median GPU milliseconds."""
    demo = ToysDemo(device, technique=technique or "simple")
    if lens_samples is not None:
        demo.dof.options.lens_samples = lens_samples
    demo.post[:] = [] if technique is None else [TimedPass(demo.dof, timers)]
    times = []
    image = None
    for _ in range(repeats + 1):  # the first compiles shaders and uploads textures
        image = demo.render(renderer, time, size)
        if technique is not None:
            times.append(timers.milliseconds()["dof"])
    demo.release()
    return image, (statistics.median(times[1:]) if len(times) > 1 else None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time", type=float, default=4.0)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    size = (args.size, args.size)
    with Device.headless() as device:
        renderer = Renderer(device)
        timers = GpuTimers(device)
        reference, _ = render(device, renderer, "ground_truth", args.time, size, 0, timers, lens_samples=256)
        rows = {}
        sharp, _ = render(device, renderer, None, args.time, size, 0, timers)
        rows["none (pinhole)"] = {"psnr_db": psnr(sharp, reference), "gpu_ms": 0.0}
        for technique in TECHNIQUES:
            image, ms = render(device, renderer, technique, args.time, size, args.repeats, timers)
            rows[technique] = {"psnr_db": psnr(image, reference), "gpu_ms": ms}
        renderer_name = device.capabilities.renderer
        renderer.release()
    simple = rows["simple"]["gpu_ms"]
    for row in rows.values():
        row["time_vs_simple"] = row["gpu_ms"] / simple if simple else None
    print(f"Toys at t = {args.time:g} s, {size[0]}x{size[1]}, {renderer_name}; "
          "reference: ground truth, 256 lens samples")
    print(f"{'technique':<16} {'PSNR dB':>8} {'GPU ms':>8} {'x simple':>9}")
    for name, row in rows.items():
        print(f"{name:<16} {row['psnr_db']:8.2f} {row['gpu_ms']:8.2f} {row['time_vs_simple']:9.2f}")
    if args.json:
        print(json.dumps({"time": args.time, "size": list(size), "renderer": renderer_name, "techniques": rows}))


if __name__ == "__main__":
    main()
