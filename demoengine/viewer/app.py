"""The live viewer: a demo (or a saved one) in a window (gpu/window.py),
with the timeline to play, pause and scrub, an orbit camera beside the
demo's, a panel of controls generated from the declarations of everything
in the view (``scene/controls.py``), the frame time from the renderer's stats and
GPU timers (and, over the last seconds, each stage's and pass's as a graph:
``viewer/history.py``), screenshots, and shader hot reload (edited .glsl files rebuild
the programs that use them; a broken edit is shown with its file and line
while the last good program keeps drawing). ``Viewer`` is the logic, on
any window (the tests drive it on the headless one); ``run_viewer`` opens
a real one. The ``viewer`` extra provides the window and imgui."""

from __future__ import annotations

import math
import time as clock
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import ConfigError, DemoEngineError
from ..geometry import transforms
from ..gpu import RenderTarget
from ..gpu.window import Window
from ..output import write_image
from ..render import Renderer
from ..render.framing import fitted_camera
from ..scene import Camera, Node, Timeline
from ..scene.controls import controls_for, snapshot
from .history import FrameHistory

#: Moments of the demo's timeline the viewer draws once before its first frame (Renderer.warm), so
#: that playing it does not stall where a later moment needs a program compiled.
WARM_TIMES = 6
#: Seconds between looks for edited shader files.
RELOAD_INTERVAL = 0.5
#: What one arrow key press steps the timeline by.
STEP = 1.0 / 30.0
#: The viewer's keys, by the names moderngl-window's key tables give them.
KEYS = ("SPACE", "RIGHT", "LEFT", "HOME", "C", "R", "F12", "W", "A", "S", "D")
#: What one W/A/S/D press moves the orbit camera by, as a share of its distance.
FLY_STEP = 0.05


def key_names(keys) -> dict:
    """A window library's key codes of the viewer's keys, to their names (none where the library tells
    keys apart by no code: the headless window has no keyboard)."""
    codes = [getattr(keys, name, None) for name in KEYS]
    return dict(zip(codes, KEYS)) if None not in codes and len(set(codes)) == len(codes) else {}


class OrbitCamera:
    """A camera circling a point: drag to turn it, scroll to move nearer or farther."""

    def __init__(self, target, distance: float, yaw: float = 0.6, pitch: float = 0.35):
        self.target = np.asarray(target, np.float64)
        self.distance, self.yaw, self.pitch = float(distance), yaw, pitch
        self.node = Node("orbit camera", camera=Camera(fov_y=math.radians(40.0), near=distance * 0.01,
                                                       far=distance * 20.0))
        self._place()

    def fly(self, forward: float, right: float) -> None:
        """Move the camera and the point it circles along its view (``forward``) and across it, by
        shares of its distance."""
        m = self.node.local_matrix()
        step = (-m[:3, 2] * forward + m[:3, 0] * right) * self.distance
        self.target = self.target + step
        self._place()

    def drag(self, dx: float, dy: float) -> None:
        """Turn by a mouse movement in pixels."""
        self.yaw -= dx * 0.01
        self.pitch = float(np.clip(self.pitch + dy * 0.01, -1.5, 1.5))
        self._place()

    def zoom(self, steps: float) -> None:
        """Move nearer (positive steps) or farther."""
        self.distance *= 0.9 ** steps
        self._place()

    def _place(self) -> None:
        direction = np.array([math.cos(self.pitch) * math.sin(self.yaw), math.sin(self.pitch),
                              math.cos(self.pitch) * math.cos(self.yaw)])
        eye = self.target + self.distance * direction
        self.node.matrix = np.linalg.inv(transforms.look_at(eye, self.target))


class Viewer:
    """A demo in a window (a gpu.window.Window): ``frame(dt)`` advances the timeline (when playing),
    looks for edited shaders, draws the scene when anything changed and the panel over it.
    ``make_demo(device)`` builds the demo on the window's device; ``screenshots`` is where F12 writes."""

    def __init__(self, window: Window, make_demo: Callable, *, screenshots: str | Path = "screenshots",
                 record: str | Path | None = None, loop: bool = True):
        from imgui_bundle import imgui  # the window's library check has passed: the viewer extra is there
        self.window = window
        self.device = window.device
        self.renderer = Renderer(self.device, timing=True)
        self.demo = make_demo(self.device)
        self.demo.aspect = window.size[0] / window.size[1]
        self.screenshots, self.record_path = Path(screenshots), record
        self.time, self.playing, self.speed, self.loop = 0.0, False, 1.0, bool(loop)
        self.status = ""  # the last thing the viewer did (a screenshot written), shown in the panel
        self.view = self.demo.view_at(0.0)
        self.controls = controls_for(self.demo.scene, self.view)
        self.initial = {c.path: c.value for c in self.controls}
        bounds = self.demo.scene.bounds()
        low, high = bounds if bounds is not None else (np.full(3, -1.0), np.full(3, 1.0))
        self.orbit = OrbitCamera((low + high) / 2, max(float(np.linalg.norm(high - low)), 1e-3) * 1.2)
        self.use_orbit = False
        #: The cameras C steps through: the demo's, then the scene's other camera nodes (the one a scene
        #: file's view was fitted from is the demo's already).
        looking = getattr(self.demo, "chosen", None) or self.view.camera
        self.cameras = [self.view.camera] + [n for n in self.demo.scene.nodes
                                             if n.camera is not None and n is not looking]
        self.camera_index = 0
        self.target = RenderTarget(self.device, window.size, color=("srgba8",), depth="depth24")
        self.renderer.warm((self.demo.view_at(t) for t in np.linspace(0.0, self.duration, WARM_TIMES)), self.target)
        self.view = self.demo.view_at(0.0)
        self.errors: list[str] = []
        self.stats = None
        self.history = FrameHistory()
        self.dirty = True
        self._last_reload = clock.monotonic()
        self._imgui = imgui
        self._key_names = key_names(window.keys)
        self._open_groups = False

    # -- the timeline ------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """The demo's length in seconds."""
        return float(self.demo.duration)

    def seek(self, time: float) -> None:
        """Pose everything at ``time`` (clamped to the timeline)."""
        self.time = float(min(max(time, 0.0), self.duration))
        self.view = self.demo.view_at(self.time)
        self.dirty = True

    def toggle_play(self) -> None:
        """Play or pause (playing from the end starts again)."""
        self.playing = not self.playing
        if self.playing and self.time >= self.duration:
            self.seek(0.0)

    # -- a frame -----------------------------------------------------------------------
    def frame(self, dt: float) -> None:
        """One frame of the window: the timeline, reloads, the scene if anything changed, the panel."""
        if self.playing:
            later = self.time + dt * self.speed
            if self.loop and self.duration > 0 and later > self.duration:
                later %= self.duration
            self.seek(later)
            if self.time >= self.duration and not self.loop:
                self.playing = False
        if clock.monotonic() - self._last_reload > RELOAD_INTERVAL:
            self.reload_shaders()
        if self.window.size != self.target.size:
            self.target.resize(self.window.size)
            self.demo.aspect = self.window.size[0] / self.window.size[1]
            self.seek(self.time)
        if self.dirty:
            camera = self.orbit.node if self.use_orbit else None if self.camera_index == 0 else \
                fitted_camera(self.demo.scene, self.cameras[self.camera_index], self.demo.aspect)
            view = self.view if camera is None else replace(self.view, camera=camera)
            self.stats = self.renderer.render(view, self.target)
            self.history.add(clock.monotonic(), self.stats)
            self.dirty = False
        self.window.show(self.target)
        self._draw_panel()

    def reload_shaders(self) -> None:
        """Rebuild the programs whose shader files were edited; keep the errors of those that broke."""
        self._last_reload = clock.monotonic()
        generation = self.device.programs.generation
        errors = self.device.programs.reload()
        if errors or self.device.programs.generation != generation:
            self.errors = [str(e) for e in errors]
            self.dirty = True

    def set_control(self, path: str, value) -> None:
        """Set a control by its path (checked) and draw again."""
        next(c for c in self.controls if c.path == path).set(value)
        self.dirty = True

    def screenshot(self, path: str | Path | None = None, *, panel: bool = False) -> Path:
        """Write the scene as drawn (or, with ``panel``, the window as it looks), atomically; to
        ``screenshots`` by default."""
        if path is None:
            self.screenshots.mkdir(parents=True, exist_ok=True)
            path = self.screenshots / f"{self.demo.name or 'view'}-{self.time:07.3f}s.png"
        written = write_image(Path(path), self.window.read() if panel else self.target.read())
        self.status = f"wrote {written}"
        print(self.status)
        return written

    def record(self, path: str | Path | None = None) -> Path:
        """Save the demo with the edited controls laid over its timeline (a snapshot that holds them)."""
        from ..demos.saved import save_demo
        edits = snapshot(self.controls, self.initial, 0.0, name="recorded")
        timeline = (self.demo.timeline or Timeline(length=self.duration)).overridden(edits)
        return save_demo(self.demo, path or self.record_path, timeline=timeline)

    # -- input --------------------------------------------------------------------------
    def key(self, key, action, modifiers=None) -> None:
        """A key event from the window: the panel's when it has the keyboard, else a press of one of
        the viewer's keys (``press``)."""
        self.window.panel.key_event(key, action, modifiers)
        if action == self.window.keys.ACTION_PRESS and not self._imgui.get_io().want_capture_keyboard \
                and key in self._key_names:
            self.press(self._key_names[key])

    def press(self, name: str) -> None:
        """A key of the viewer's, by name: SPACE plays and pauses, RIGHT and LEFT step, HOME rewinds, C
        steps through the demo's camera, the scene's other cameras and the orbit camera, W, A, S and D
        fly the orbit camera, R reloads shaders, F12 takes a screenshot."""
        if name not in KEYS:
            raise ConfigError(f"the viewer has no key {name!r}", hint="keys: " + ", ".join(KEYS))
        if name == "SPACE":
            self.toggle_play()
        elif name in ("RIGHT", "LEFT"):
            self.seek(self.time + (STEP if name == "RIGHT" else -STEP))
        elif name == "HOME":
            self.seek(0.0)
        elif name == "C":
            self.next_camera()
        elif name in ("W", "A", "S", "D"):
            forward = {"W": FLY_STEP, "S": -FLY_STEP}.get(name, 0.0)
            self.orbit.fly(forward, {"D": FLY_STEP, "A": -FLY_STEP}.get(name, 0.0))
            self.use_orbit, self.dirty = True, True
        elif name == "R":
            self.reload_shaders()
        else:
            self.screenshot()

    def next_camera(self) -> None:
        """Look through the next camera: the demo's, the scene's others, then the orbit camera."""
        if self.use_orbit:
            self.use_orbit, self.camera_index = False, 0
        elif self.camera_index + 1 < len(self.cameras):
            self.camera_index += 1
        else:
            self.use_orbit = True
        self.dirty = True

    def drag(self, x: int, y: int, dx: int, dy: int) -> None:
        """A mouse drag: over the panel it is the panel's, else it turns the orbit camera."""
        self.window.panel.mouse_drag_event(x, y, dx, dy)
        if not self._imgui.get_io().want_capture_mouse:
            self.orbit.drag(dx, dy)
            self.use_orbit, self.dirty = True, True

    def scroll(self, dx: float, dy: float) -> None:
        """A mouse wheel: the panel's over it, else the orbit camera's distance."""
        self.window.panel.mouse_scroll_event(dx, dy)
        if not self._imgui.get_io().want_capture_mouse:
            self.orbit.zoom(dy)
            self.use_orbit, self.dirty = True, True

    # -- the panel ----------------------------------------------------------------------
    def _draw_panel(self) -> None:
        imgui = self._imgui
        imgui.new_frame()
        imgui.set_next_window_size((360, 0), imgui.Cond_.first_use_ever)
        imgui.begin(f"demoengine: {self.demo.name or 'view'}")
        if imgui.button("pause" if self.playing else "play"):
            self.toggle_play()
        imgui.same_line()
        changed, time = imgui.slider_float("time", self.time, 0.0, max(self.duration, 1e-3), "%.2f s")
        if changed:
            self.playing = False
            self.seek(time)
        _, self.loop = imgui.checkbox("loop", self.loop)
        self._animation_picker()
        self._variant_picker()
        imgui.text_wrapped(self._frame_time())
        self._timing_graphs()
        imgui.text_wrapped(f"camera: {self._camera_name()} (C: the next; drag, wheel, WASD: the orbit camera)")
        if self.status:
            imgui.text_wrapped(self.status)
        for error in self.errors:
            imgui.push_style_color(imgui.Col_.text, (1.0, 0.35, 0.3, 1.0))
            imgui.text_wrapped(error)
            imgui.pop_style_color()
        group = None
        for control in self.controls:
            if control.group != group:
                if self._open_groups:
                    imgui.set_next_item_open(True)
                elif group is None:  # the view's own fields open at first
                    imgui.set_next_item_open(True, imgui.Cond_.first_use_ever)
                group = control.group
                shown = imgui.collapsing_header(group)
            if shown:
                self._draw_control(control)
        imgui.end()
        imgui.render()
        self.window.draw_panel(imgui.get_draw_data())
        self._open_groups = False

    def _timing_graphs(self) -> None:
        """Under a header, closed at first: each CPU stage's and GPU pass's milliseconds over the last
        seconds, one graph each from 0, its latest and its largest figure written over it."""
        imgui = self._imgui
        if not len(self.history):
            return
        if self._open_groups:
            imgui.set_next_item_open(True)
        if not imgui.collapsing_header("timings"):
            return
        for name, values in self.history.series().items():
            top = float(values.max())
            imgui.plot_lines(f"{name}##timing", values, overlay_text=f"{values[-1]:.2f} ms (top {top:.2f})",
                             scale_min=0.0, scale_max=max(top, 1e-3), graph_size=(0, 32))

    def _animation_picker(self) -> None:
        """A scene file's animations to choose from, where it has more than one."""
        animations = getattr(self.demo, "animations", ())
        if len(animations) < 2:
            return
        names = [a.name or f"animation {i}" for i, a in enumerate(animations)]
        current = animations.index(self.demo.playing[0]) if self.demo.playing else 0
        changed, chosen = self._imgui.combo("animation", current, names)
        if changed:
            self.choose_animation(chosen)

    def _variant_picker(self) -> None:
        """A scene file's material variants to choose from (its own materials first), where it has any."""
        variants = getattr(self.demo, "variants", ())
        if not variants:
            return
        names = ["(its own materials)", *variants]
        current = names.index(self.demo.scene.variant) if self.demo.scene.variant in variants else 0
        changed, chosen = self._imgui.combo("variant", current, names)
        if changed:
            self.choose_variant(None if chosen == 0 else names[chosen])

    def choose_variant(self, name: str | None) -> None:
        """Draw a scene file's material variant ``name`` (None: its own materials)."""
        self.demo.choose_variant(name)

    def choose_animation(self, index: int) -> None:
        """Play a scene file's animation ``index`` from the start."""
        self.demo.choose_animation(str(index))
        self.seek(0.0)

    def open_groups(self) -> None:
        """Open every group of controls in the panel on its next frame."""
        self._open_groups = True

    def _camera_name(self) -> str:
        if self.use_orbit:
            return "the orbit camera"
        if self.camera_index == 0:
            return "the demo's"
        node = self.cameras[self.camera_index]
        return repr(node.name or node.camera.name or f"camera {self.camera_index}")

    def _frame_time(self) -> str:
        stats = self.stats
        if stats is None:
            return "frame: -"
        gpu = sum(v for v in stats.gpu_ms.values() if v is not None) if stats.gpu_ms else None
        cpu = sum(stats.cpu_ms.values()) if stats.cpu_ms else 0.0
        return f"frame: cpu {cpu:.1f} ms" + (f", gpu {gpu:.1f} ms" if gpu is not None else "") + \
            f", {stats.draws} draws, {stats.triangles} triangles"

    def _draw_control(self, control) -> None:
        imgui = self._imgui
        label, value, param = control.path.rsplit("/", 1)[1] + f"##{control.path}", control.value, control.param
        widget, changed, new = control.widget, False, value
        if value is None:
            imgui.text_disabled(f"{label.split('##')[0]}: none")
        elif widget == "checkbox":
            changed, new = imgui.checkbox(label, value)
        elif widget == "combo":
            index = param.choices.index(value)
            changed, chosen = imgui.combo(label, index, list(param.choices))
            new = param.choices[chosen]
        elif widget == "color":
            changed, new = (imgui.color_edit3 if param.components == 3 else imgui.color_edit4)(
                label, list(value), imgui.ColorEditFlags_.hdr | imgui.ColorEditFlags_.float)
        elif widget == "slider" and param.kind == "int":
            changed, new = imgui.slider_int(label, int(value), int(param.range[0]), int(param.range[1]))
        elif widget == "slider":
            changed, new = imgui.slider_float(label, float(value), float(param.range[0]), float(param.range[1]))
        elif param.components == 1:
            changed, new = (imgui.drag_int if param.kind == "int" else imgui.drag_float)(label, value)
        else:
            vector = {2: imgui.input_float2, 3: imgui.input_float3, 4: imgui.input_float4}[param.components]
            changed, new = vector(label, list(value))
        if imgui.is_item_hovered():
            imgui.set_tooltip(control.tooltip)
        if changed:
            try:
                self.set_control(control.path, tuple(new) if isinstance(new, list) else new)
            except DemoEngineError as exc:
                self.errors = [str(exc)]

    def release(self) -> None:
        """Free the demo, the renderer and the target (the window stays open)."""
        self.demo.release()
        self.target.release()
        self.renderer.release()


def run_viewer(make_demo: Callable, *, size: tuple[int, int] = (1280, 720), kind: str = "pyglet",
               frames: int | None = None, screenshot: str | Path | None = None,
               record: str | Path | None = None, title: str = "demoengine", loop: bool = True) -> None:
    """Open a window (gpu.window.WINDOW_CLASSES' ``kind``) on the demo and run until it closes, Ctrl-C
    is pressed (or for ``frames`` frames); ``screenshot`` (the window, panel and all) is written on
    leaving, and the edits are recorded into ``record`` when given. The timeline plays round unless
    ``loop`` is off."""
    if kind == "headless" and frames is None:
        raise ConfigError("a headless window has no close button, so it would never end",
                          hint="give --frames N with --window headless")
    window = Window.open(size, kind=kind, title=title)
    viewer = Viewer(window, make_demo, record=record, loop=loop)
    window.listen(key=viewer.key, drag=viewer.drag, scroll=viewer.scroll)
    drawn, last, interrupted = 0, clock.perf_counter(), False
    try:
        try:
            while not window.is_closing and (frames is None or drawn < frames):
                now = clock.perf_counter()
                window.begin()
                viewer.frame(now - last)
                window.present()
                last, drawn = now, drawn + 1
        except KeyboardInterrupt:  # Ctrl-C closes the viewer as the window's close button does
            interrupted = True
        if screenshot is not None and drawn:
            viewer.screenshot(screenshot, panel=True)
        if record is not None:
            viewer.record()
    finally:
        viewer.release()
        window.close()
    if interrupted:
        raise KeyboardInterrupt
