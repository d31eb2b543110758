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
* GPU ms: the renderer's GPU timers (shadow map and scene passes), from
  a second, timed renderer (timer queries make the CPU wait). On a
  software rasterizer these are the rasterizer's threads; the vertex
  stage runs in the submitting thread and shows up in CPU ms instead;
* frame ms: wall time from the animation until glFinish returns.

The peer: pygfx (optional, ``pip install pygfx gltflib``), given the same
glTF file, playing the same animation, one directional light and no
shadows, against this renderer on the same file and light without shadows;
each frame read back into NumPy. Without pygfx, or where pygfx cannot draw
the file on this device, the benchmark says so and why; in the second case
it compares the two on the skin-only twin (the same tentacle without morph
targets) instead. The undeformed twin is compared too, so that pygfx's
frame cost apart from deformation is in the same run.

    python bench/deform.py [--size 1280x720] [--frames 30] [--json]
"""

from __future__ import annotations

import argparse
import json
import logging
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
from timing import median_ms

SHAPE = {"rings": 494, "segments": 99, "joints": 100, "influences": 4, "targets": 50, "active": 8}
FRAME_STEP = 1 / 30  # seconds of animation a frame
ENGINE_STAGES = ("transforms", "culling", "deform")  # the CPU stages before any draw is submitted


def character_scenes(shape: dict = SHAPE, *, sun: bool = True):
    """The tentacle and its undeformed twin, each with a shadow-casting sun."""
    deformed = tentacle(**shape)
    posed = deformed.find("tentacle").mesh.primitives[0]
    kept = {name: posed.attributes[name] for name in ("POSITION", "NORMAL", "TEXCOORD_0")}
    still = Primitive(kept, posed.indices, material=posed.material, name="still")
    undeformed = type(deformed)([Node("tentacle", mesh=Mesh([still]))], name="undeformed")
    for scene in (deformed, undeformed) if sun else ():
        light = Light("directional", intensity=3.0, cast_shadows=True, shadow=ShadowSettings(map_size=2048))
        scene.add(Node("sun", light=light, rotation=(-0.38, 0.2, 0.08, 0.9)))
    return deformed, undeformed


class EngineLoop:
    """One scene drawn by the renderer each frame, its animation (if any)
    advanced; ``timing`` measures the GPU passes (which makes the CPU wait
    for them: its CPU figures are not taken from a timed loop)."""

    def __init__(self, device, scene, size, *, shadows: bool = True, timing: bool = False):
        self.device = device
        self.renderer = Renderer(device, timing=timing)
        self.scene = scene
        self.animation = scene.animations[0] if scene.animations else None
        if self.animation is not None:
            self.animation.apply(1.0)
        camera = framing_camera(scene)  # framed once, on a pose
        self.view = View(scene, camera, msaa=0, shadows=ShadowOptions(enabled=shadows),
                         ambient=AmbientOptions((0.3, 0.34, 0.42), (0.1, 0.09, 0.08)))
        self.target = RenderTarget(device, size, color=("srgba8",), depth="depth24", label="bench")
        self.frame = 0

    def step(self, *, read: bool = False) -> dict:
        """One frame's figures: ``cpu`` (the animation and every renderer
        stage), ``engine`` (the animation and the stages before any draw),
        ``frame`` (wall time until the GPU is done), ``gpu`` (the timed
        passes; NaN untimed or where a timer overflowed). With ``read``, the
        pixels are read back too."""
        self.device.gl.finish()
        self.frame += 1
        start = time.perf_counter()
        if self.animation is not None:
            self.animation.apply(self.frame * FRAME_STEP, loop=True)
        animate = (time.perf_counter() - start) * 1e3
        stats = self.renderer.render(self.view, self.target)
        if read:
            self.target.read()
        self.device.gl.finish()
        frame = (time.perf_counter() - start) * 1e3
        gpu = [math.nan if ms is None else ms for ms in stats.gpu_ms.values()] or [math.nan]
        return {"cpu": animate + sum(stats.cpu_ms.values()), "frame": frame, "gpu": sum(gpu),
                "engine": animate + sum(stats.cpu_ms.get(stage, 0.0) for stage in ENGINE_STAGES)}

    def release(self) -> None:
        self.target.release()
        self.renderer.release()


def engine_figures(device, size, frames: int) -> dict:
    """Median figures of the tentacle and its twin: CPU and frame times from
    untimed loops, GPU times from timed ones, rounds alternating."""
    deformed, undeformed = character_scenes()
    loops = {(name, timed): EngineLoop(device, scene, size, timing=timed)
             for name, scene in (("deformed", deformed), ("undeformed", undeformed)) for timed in (False, True)}
    try:
        for loop in loops.values():
            for _ in range(3):
                loop.step()  # programs, uploads
        samples = {key: [] for key in loops}
        for _ in range(frames):
            for key, loop in loops.items():
                samples[key].append(loop.step())
        animation = loops[("deformed", False)].animation
        start = time.perf_counter()
        for i in range(100):
            animation.apply(i * FRAME_STEP, loop=True)
        animate_ms = (time.perf_counter() - start) * 10
    finally:
        for loop in loops.values():
            loop.release()

    def median(name, timed, figure):
        values = [s[figure] for s in samples[(name, timed)] if math.isfinite(s[figure])]
        return statistics.median(values) if values else math.nan
    out = {name: {"cpu_ms": median(name, False, "cpu"), "engine_cpu_ms": median(name, False, "engine"),
                  "frame_ms": median(name, False, "frame"), "gpu_ms": median(name, True, "gpu")}
           for name in ("deformed", "undeformed")}
    out["animation_ms"] = animate_ms
    out["active_targets"] = int(np.count_nonzero(np.abs(deformed.find("tentacle").weights) > 1e-3))
    return out


# -- the peer ---------------------------------------------------------------------------------------
def pygfx_figures(device, size, frames: int) -> dict:
    """For the tentacle's file, its undeformed twin's and, when pygfx cannot
    draw the first, its skin-only twin's (no morph targets): frame wall ms
    (animation, draw, readback) of pygfx and of this renderer without
    shadows, or why pygfx was not measured."""
    try:
        import pygfx as gfx
        from rendercanvas.offscreen import RenderCanvas
    except ImportError as exc:
        return {"file": {"measured": False, "why": f"pygfx is not installed ({exc.name}): "
                                                   "pip install pygfx gltflib"}}
    if "float32-filterable" not in _adapter_features():
        gfx.renderers.wgpu.enable_wgpu_features("!float32-filterable")  # the GL backend lacks it
    deformed, undeformed = character_scenes(sun=False)
    files = {"file": deformed, "undeformed": undeformed}
    skin_only = character_scenes({**SHAPE, "targets": 0}, sun=False)[0]
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, scene in files.items():
            out[name] = _peer_on(device, gfx, RenderCanvas, io.save(scene, Path(folder) / "f.glb"), size, frames)
        if not out["file"]["measured"]:
            out["skin only"] = _peer_on(device, gfx, RenderCanvas, io.save(skin_only, Path(folder) / "s.glb"), size,
                                        frames)
    return out


def _peer_on(device, gfx, canvas_type, path, size, frames: int) -> dict:
    try:
        peer = _pygfx_loop(gfx, canvas_type, path, size)
        peer_ms = median_ms(peer, frames, warm=2)
    except Exception as exc:  # the peer's own failure is the figure: report it, do not guess
        return {"measured": False, "why": f"pygfx could not draw the file here: {type(exc).__name__}: "
                                          f"{str(exc).strip().splitlines()[-1][:300]}"}
    scene = io.load(path)
    scene.add(Node("sun", light=Light("directional", intensity=3.0), rotation=(-0.38, 0.2, 0.08, 0.9)))
    device.make_current()
    loop = EngineLoop(device, scene, size, shadows=False)
    try:
        ours = median_ms(lambda: loop.step(read=True), frames, warm=3)  # (its figures aside: wall time, as pygfx's)
    finally:
        loop.release()
    return {"measured": True, "pygfx_ms": peer_ms, "demoengine_ms": ours, "ratio": ours / peer_ms}


def _pygfx_loop(gfx, canvas_type, path, size):
    """A function drawing one pygfx frame of the file (its first animation
    playing, if it has one) into NumPy."""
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
    for clip in (gltf.animations or [])[:1]:
        mixer.clip_action(clip).play()
    canvas.request_draw(lambda: renderer.render(scene, camera))

    def frame():
        mixer.update(FRAME_STEP)
        return np.asarray(canvas.draw())
    errors = _LogLines()
    logging.getLogger().addHandler(errors)
    try:
        image = frame()
    finally:
        logging.getLogger().removeHandler(errors)
    model = np.any(image[..., :3] != image[:1, :1, :3], axis=-1).mean() if image.ndim == 3 else 0.0
    if model < 1e-3:  # no image, or nothing but the background: the draw failed
        reason = errors.lines[-1] if errors.lines else "no error logged"
        raise RuntimeError(f"pygfx drew an empty frame ({reason})")
    return frame


class _LogLines(logging.Handler):
    """The last line of each error logged (wgpu and its canvas log a failed draw rather than raise)."""

    def __init__(self):
        super().__init__(logging.ERROR)
        self.lines: list[str] = []

    def emit(self, record) -> None:
        text = str(record.exc_info[1]) if record.exc_info else record.getMessage()
        self.lines.append(text.strip().splitlines()[-1].strip())


def _adapter_features() -> set:
    import wgpu
    return set(wgpu.gpu.request_adapter_sync(power_preference="high-performance").features)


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
    ratios = {key: d[f"{key}_ms"] / u[f"{key}_ms"] for key in ("cpu", "frame", "gpu")}
    print(f"{renderer}, {size[0]}x{size[1]}, {SHAPE['rings'] + 6} x {SHAPE['segments'] + 1} vertices, "
          f"{SHAPE['joints']} joints x {SHAPE['influences']} influences, {SHAPE['targets']} targets "
          f"({engine['active_targets']} active in the last frame)")
    print(f"  {'':<12}{'CPU ms':>10}{'of which engine':>17}{'GPU ms':>10}{'frame ms':>10}")
    for name in ("deformed", "undeformed"):
        row = engine[name]
        print(f"  {name:<12}{row['cpu_ms']:>10.2f}{row['engine_cpu_ms']:>17.2f}{row['gpu_ms']:>10.2f}"
              f"{row['frame_ms']:>10.2f}")
    print(f"  {'ratio':<12}{ratios['cpu']:>10.2f}{'':>17}{ratios['gpu']:>10.2f}{ratios['frame']:>10.2f}")
    print(f"  the animation alone: {engine['animation_ms']:.3f} ms a frame ({SHAPE['joints']} joints + weights)")
    described = {"file": "the same file", "undeformed": "the undeformed twin",
                 "skin only": "the skin-only twin (no morph targets)"}
    for name, figures in peer.items():
        if figures["measured"]:
            print(f"  pygfx on {described[name]}, no shadows, with readback: {figures['pygfx_ms']:.1f} ms a frame; "
                  f"demoengine {figures['demoengine_ms']:.1f} ms: {figures['ratio']:.3f}x pygfx's time")
        else:
            print(f"  pygfx on {described[name]}: not measured: {figures['why']}")
    if args.json:
        print(json.dumps({"renderer": renderer, "size": list(size), **engine, "ratio": ratios, "pygfx": peer}))


if __name__ == "__main__":
    main()
