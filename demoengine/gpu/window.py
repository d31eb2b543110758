"""A window for the gpu layer: a moderngl-window window (pyglet on a
desktop, its headless window without a display), the :class:`Device` on its
context, frames shown from a render target, and the imgui renderer that
draws a panel over them. The viewer (``demoengine.viewer``) speaks only this
and the rest of the gpu layer; the ``viewer`` extra provides the libraries."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import DemoEngineError, DeviceError
from .device import Device

#: moderngl-window's window classes by the name the command line gives them.
WINDOW_CLASSES = {"pyglet": "moderngl_window.context.pyglet.Window",
                  "headless": "moderngl_window.context.headless.Window"}


def _libraries():
    try:
        import moderngl_window
        from imgui_bundle import imgui
        from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer
    except ImportError:
        raise DemoEngineError("the viewer needs moderngl-window and imgui-bundle, which are not installed",
                              hint="pip install 'demoengine[viewer]'") from None
    return moderngl_window, imgui, ModernglWindowRenderer


class Window:
    """An open window: ``device`` draws on its context; ``show(target)`` puts a frame in it and
    ``draw_panel(draw_data)`` an imgui frame over that (the window makes the imgui context it draws);
    ``keys`` is the window library's key table."""

    def __init__(self, native):
        _, imgui, renderer_class = _libraries()
        self.native = native
        self.device = Device.wrap(native.ctx)
        imgui.create_context()
        self.panel = renderer_class(native)  # imgui's renderer: its input handlers take the window's events

    @classmethod
    def open(cls, size: tuple[int, int], *, kind: str = "pyglet", title: str = "demoengine") -> "Window":
        """Open a window of ``size`` with moderngl-window's ``kind`` of window (WINDOW_CLASSES); the
        headless one gets its context from EGL, as Device.headless does."""
        moderngl_window, _, _ = _libraries()
        from moderngl_window.conf import settings
        settings.WINDOW.update({"class": WINDOW_CLASSES[kind], "size": tuple(size), "gl_version": (4, 1),
                                "title": title, "vsync": True, "aspect_ratio": None})
        if kind == "headless":
            settings.WINDOW["backend"] = "egl"
        else:
            settings.WINDOW.pop("backend", None)
        try:
            native = moderngl_window.create_window_from_settings()
        except Exception as exc:  # pyglet raises its own kinds (no display, no GL config) from deep inside
            if kind == "headless":
                raise DeviceError(f"could not open a headless window ({type(exc).__name__}: {exc})") from None
            raise DeviceError(f"could not open a {kind} window ({type(exc).__name__}: {exc})",
                              hint="is there a display? without one: --window headless --frames N, or run it "
                                   "under Xvfb (xvfb-run demoengine view ...)") from None
        return cls(native)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return tuple(self.native.size)

    @property
    def keys(self):
        """The window library's key codes (``SPACE``, ``RIGHT``, ..., ``ACTION_PRESS``)."""
        return self.native.keys

    @property
    def is_closing(self) -> bool:
        """Whether the window was asked to close."""
        return self.native.is_closing

    def listen(self, *, key: Callable, drag: Callable, scroll: Callable) -> None:
        """Send the window's key, drag and wheel events to these; moving, pressing and releasing the
        mouse and resizing go to the panel."""
        native, panel = self.native, self.panel
        native.key_event_func, native.mouse_drag_event_func, native.mouse_scroll_event_func = key, drag, scroll
        native.mouse_position_event_func = panel.mouse_position_event
        native.mouse_press_event_func = panel.mouse_press_event
        native.mouse_release_event_func = panel.mouse_release_event
        native.resize_func = panel.resize

    def begin(self) -> None:
        """Make the window's context and framebuffer current for a frame."""
        self.native.use()

    def show(self, target) -> None:
        """Copy a render target of the window's size into the window, which then takes what follows
        (the panel), not the target."""
        target.copy_to(self.native.fbo)
        self.native.fbo.use()

    def draw_panel(self, draw_data) -> None:
        """Draw an imgui frame over the window; the state cache forgets the GL state imgui set behind it.
        imgui binds its font texture to unit 0 and no sampler object: one the scene's textures left
        there would filter the font with mip levels it does not have, and the panel came out black."""
        self.device.clear_samplers(0, 1)
        self.panel.render(draw_data)
        self.device.state.reset()

    def read(self) -> np.ndarray:
        """The window as it looks, (rows, columns, 3) uint8, top row first."""
        width, height = self.size
        pixels = np.frombuffer(self.native.fbo.read(components=3), np.uint8).reshape(height, width, 3)
        return pixels[::-1]  # GL's rows run bottom to top

    def present(self) -> None:
        """Put the frame on the screen."""
        self.native.swap_buffers()

    def close(self) -> None:
        """Close the window (the device on its context is gone with it)."""
        self.panel.shutdown()
        self.native.destroy()
