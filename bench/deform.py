"""What deformation costs a frame, measured against the same mesh undeformed
in the same run, at 1280x720.

The character is the procedural tentacle (demoengine.demos.tentacle) at
50,000 vertices: 50 morph targets of which 8 or 9 are active at a time (a
window sliding along the list) and a 100-joint skin with 4 influences a
vertex, playing its 100-channel "swim" animation. The undeformed twin is
the same vertices, normals, texture coordinates and triangles with no skin
and no targets, standing still. Both are lit by a sun with a 2048 shadow
map (so the depth pass deforms too) and drawn without MSAA into an sRGB
target; rounds alternate between the two. Per frame:

* CPU ms: the animation's ``apply`` plus the renderer's stages, from
  FrameStats.cpu_ms, in two parts: the engine's own work (animation,
  transforms, culling, deform: joint matrices, morph weights, posed
  bounds) and draw submission (the shadow map and scene passes);
* GPU ms: the renderer's GPU timers (shadow map and scene passes). On a
  software rasterizer these are the rasterizer's threads; the vertex
  stage runs in the submitting thread and shows up in CPU ms instead.

The peer: pygfx (optional, ``pip install pygfx gltflib``), given the same
glTF file, playing the same animation, one directional light and no
shadows, against this renderer on the same scene without shadows; each
frame read back into NumPy. Without pygfx, or where pygfx cannot draw the
file on this device, the benchmark says so and why.

    python bench/deform.py [--size 1280x720] [--frames 30] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from demoengine import io
from demoengine.cli import parse_size
from demoengine.demos.tentacle import tentacle
from demoengine.gpu import Device, RenderTarget
from demoengine.render import AmbientOptions, Renderer, View
from demoengine.render.framing import framing_camera
from demoengine.render.options import ShadowOptions
from demoengine.scene import Light, Mesh, Node, Primitive, ShadowSettings

SHAPE = {"rings": 494, "segments": 99, "joints": 100, "influences": 4, "targets": 50, "active": 8}
FRAME_STEP = 1 / 30  # seconds of animation a frame
ENGINE_STAGES = ("transforms", "culling", "deform")  # the CPU stages before any draw is submitted


def character_scenes():
    """The tentacle and its undeformed twin, each with a shadow-casting sun."""
    deformed = tentacle(**SHAPE)
    posed = deformed.find("tentacle").mesh.primitives[0]
    kept = {name: posed.attributes[name] for name in ("POSITION", "NORMAL", "TEXCOORD_0")}
    still = Primitive(kept, posed.indices, material=posed.material, name="still")
    undeformed = type(deformed)([Node("tentacle", mesh=Mesh([still]))], name="undeformed")
    for scene in (deformed, undeformed):
        sun = Light("directional", intensity=3.0, cast_shadows=True, shadow=ShadowSettings(map_size=2048))
        scene.add(Node("sun", light=sun, rotation=(-0.38, 0.2, 0.08, 0.9)))
    return deformed, undeformed


class EngineLoop:
    """One scene drawn by the renderer each frame, its animation (if any) advanced."""

    def __init__(self, device, scene, size, *, shadows: bool = True):
        self.renderer = Renderer(device, timing=True)
        self.scene = scene
        self.animation = scene.animations[0] if scene.animations else None
        if self.animation is not None:
            self.animation.apply(1.0)
        camera = framing_camera(scene)  # framed once, on a pose
        self.view = View(scene, camera, msaa=0, shadows=ShadowOptions(enabled=shadows),
                         ambient=AmbientOptions((0.3, 0.34, 0.42), (0.1, 0.09, 0.08)))
        self.target = RenderTarget(device, size, color=("srgba8",), depth="depth24", label="bench")
        self.frame = 0

    def step(self, *, read: bool = False) -> tuple[float, float]:
        """One frame: (CPU ms, of which the engine's own work, GPU ms (NaN
        where a timer overflowed)); with ``read``, the pixels are read back too."""
        self.frame += 1
        start = time.perf_counter()
        if self.animation is not None:
            self.animation.apply(self.frame * FRAME_STEP, loop=True)
        animate = (time.perf_counter() - start) * 1e3
        stats = self.renderer.render(self.view, self.target)
        if read:
            self.target.read()
        gpu = [math.nan if ms is None else ms for ms in stats.gpu_ms.values()]
        own = animate + sum(stats.cpu_ms.get(stage, 0.0) for stage in ENGINE_STAGES)
        return animate + sum(stats.cpu_ms.values()), own, sum(gpu)

    def release(self) -> None:
        self.target.release()
        self.renderer.release()


def engine_figures(device, size, frames: int) -> dict:
    """Median CPU and GPU ms of the tentacle and its twin, rounds alternating."""
    deformed, undeformed = character_scenes()
    loops = {"deformed": EngineLoop(device, deformed, size), "undeformed": EngineLoop(device, undeformed, size)}
    try:
        for loop in loops.values():
            for _ in range(3):
                loop.step()  # programs, uploads
        samples = {name: [] for name in loops}
        for _ in range(frames):
            for name, loop in loops.items():
                samples[name].append(loop.step())
        animation = loops["deformed"].animation
        start = time.perf_counter()
        for i in range(100):
            animation.apply(i * FRAME_STEP, loop=True)
        animate_ms = (time.perf_counter() - start) * 10
    finally:
        for loop in loops.values():
            loop.release()
    out = {name: {"cpu_ms": statistics.median(s[0] for s in values),
                  "engine_cpu_ms": statistics.median(s[1] for s in values),
                  "gpu_ms": statistics.median(s[2] for s in values if math.isfinite(s[2]))}
           for name, values in samples.items()}
    out["animation_ms"] = animate_ms
    out["active_targets"] = int(np.count_nonzero(np.abs(deformed.find("tentacle").weights) > 1e-3))
    return out


# -- the peer ---------------------------------------------------------------------------------------
def pygfx_figures(device, size, frames: int) -> dict:
    """Frame wall ms (animation, draw, readback) of pygfx and of this renderer
    on the same file without shadows; or why pygfx was not measured."""
    try:
        import pygfx as gfx
        from rendercanvas.offscreen import RenderCanvas
    except ImportError as exc:
        return {"measured": False, "why": f"pygfx is not installed ({exc.name}): pip install pygfx gltflib"}
    deformed, _ = character_scenes()
    with tempfile.TemporaryDirectory() as folder:
        path = io.save(deformed, Path(folder) / "tentacle.glb")
        try:
            peer = _pygfx_loop(gfx, RenderCanvas, path, size)
            peer_ms = _median_ms(peer, 2, frames)
        except Exception as exc:  # the peer's own failure is the figure: report it, do not guess
            return {"measured": False, "why": f"pygfx could not draw the file here: {type(exc).__name__}: "
                                              f"{str(exc).strip().splitlines()[-1][:200]}"}
    loop = EngineLoop(device, io.load(path), size, shadows=False)
    device.make_current()
    try:
        ours = _median_ms(lambda: loop.step(read=True), 3, frames)
    finally:
        loop.release()
    return {"measured": True, "pygfx_ms": peer_ms, "demoengine_ms": ours, "ratio": ours / peer_ms}


def _pygfx_loop(gfx, canvas_type, path, size):
    """A function drawing one pygfx frame of the file's first animation into NumPy."""
    if "float32-filterable" not in _adapter_features():
        gfx.renderers.wgpu.enable_wgpu_features("!float32-filterable")  # the GL backend lacks it
    canvas = canvas_type(size=size, pixel_ratio=1)
    renderer = gfx.WgpuRenderer(canvas)
    gltf = gfx.load_gltf(str(path), quiet=True)
    scene = gfx.Scene()
    scene.add(gltf.scene, gfx.AmbientLight(intensity=0.3))
    sun = gfx.DirectionalLight(intensity=3.0)
    sun.local.position = (0.5, 1.0, 0.6)
    scene.add(sun)
    camera = gfx.PerspectiveCamera(40, size[0] / size[1])
    camera.show_object(gltf.scene)
    mixer = gfx.AnimationMixer()
    mixer.clip_action(gltf.animations[0]).play()
    canvas.request_draw(lambda: renderer.render(scene, camera))

    def frame():
        mixer.update(FRAME_STEP)
        return np.asarray(canvas.draw())
    image = frame()
    if not image.any():
        raise RuntimeError("pygfx drew an empty frame")
    return frame


def _adapter_features() -> set:
    import wgpu
    return set(wgpu.gpu.request_adapter_sync(power_preference="high-performance").features)


def _median_ms(function, warm: int, frames: int) -> float:
    for _ in range(warm):
        function()
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        function()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--json", action="store_true", help="end with the figures as one JSON object")
    args = parser.parse_args()
    size = parse_size(args.size)
    with Device.headless() as device:
        engine = engine_figures(device, size, args.frames)
        peer = pygfx_figures(device, size, max(5, args.frames // 3))
        renderer = device.capabilities.renderer
    d, u = engine["deformed"], engine["undeformed"]
    ratios = {"cpu": d["cpu_ms"] / u["cpu_ms"], "gpu": d["gpu_ms"] / u["gpu_ms"] if u["gpu_ms"] else math.nan}
    print(f"{renderer}, {size[0]}x{size[1]}, {SHAPE['rings'] + 6} x {SHAPE['segments'] + 1} vertices, "
          f"{SHAPE['joints']} joints x {SHAPE['influences']} influences, {SHAPE['targets']} targets "
          f"({engine['active_targets']} active in the last frame)")
    print(f"  {'':<12}{'CPU ms':>10}{'of which engine':>17}{'GPU ms':>10}")
    for name in ("deformed", "undeformed"):
        row = engine[name]
        print(f"  {name:<12}{row['cpu_ms']:>10.2f}{row['engine_cpu_ms']:>17.2f}{row['gpu_ms']:>10.2f}")
    print(f"  {'ratio':<12}{ratios['cpu']:>10.2f}{'':>17}{ratios['gpu']:>10.2f}")
    print(f"  the animation alone: {engine['animation_ms']:.3f} ms a frame ({SHAPE['joints']} joints + weights)")
    if peer["measured"]:
        print(f"  pygfx, same file, no shadows, with readback: {peer['pygfx_ms']:.1f} ms; "
              f"demoengine {peer['demoengine_ms']:.1f} ms: {peer['ratio']:.2f}x pygfx's time")
    else:
        print(f"  pygfx: not measured: {peer['why']}")
    if args.json:
        print(json.dumps({"renderer": renderer, "size": list(size), **engine, "ratio": ratios, "pygfx": peer}))


if __name__ == "__main__":
    main()
