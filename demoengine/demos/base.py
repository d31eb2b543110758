"""What a demo is to the command line and the tests: a scene built once and
posed as a pure function of time."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import replace

import numpy as np

from ..render import Renderer, View
from ..scene import Timeline


class Demo(ABC):
    """A demo: ``view_at(t)`` poses everything that moves (nodes, lens,
    grade) from ``t`` alone, so any frame can be rendered in any order (a
    video resumes mid-way; a test renders frame 3 after frame 7)."""

    #: Name on the command line.
    name = ""
    #: Seconds of the timeline (a video's default length).
    duration = 0.0
    #: What the command line may choose when building it (``--option NAME=VALUE``): declared parameters.
    options: tuple = ()
    #: The demo's motion as data (scene/timeline.Timeline) where it plays from one: then ``save_demo``
    #: can write it as a scene file (its ``scene`` and ``view`` with the timeline) that plays the same.
    timeline = None
    #: The output's width over height, for demos whose camera is fitted to it (a scene file's): set by
    #: ``render`` and by a viewer before they pose the demo.
    aspect = None
    #: The (width, height) ``render`` draws when no size is asked for: the demos are framed for 16:9.
    size = (960, 540)

    @abstractmethod
    def view_at(self, time: float) -> View:
        """The view of the frame at ``time`` seconds."""

    def render(self, renderer: Renderer, time: float, size: tuple[int, int], *, msaa: int | None = None) -> np.ndarray:
        """The frame at ``time`` as (rows, columns, 4) uint8 sRGB, top row first,
        with ``msaa`` samples per pixel (None: the renderer's default)."""
        self.aspect = size[0] / size[1]
        view = self.view_at(time)
        return renderer.render_image(view if msaa is None else replace(view, msaa=msaa), size)

    def release(self) -> None:
        """Free the demo's post passes (the scene's GPU data belongs to the renderer)."""
        for p in getattr(self, "post", ()):
            p.release()


#: Keys a second of the demos' recorded motion (a 30 fps video lands on keys).
KEY_RATE = 30.0


class TimelineDemo(Demo):
    """A demo whose every frame its timeline poses: ``play`` binds a timeline to the demo's ``scene``
    and ``view``, ``view_at`` applies it (and stamps the view with the time); ``record`` makes one
    from a posing function of time (the demo's motion, baked KEY_RATE times a second)."""

    def record(self, pose) -> Timeline:
        """``pose(t)``'s motion over the demo's ``duration`` as a timeline (scene.controls.record_timeline)."""
        from ..scene.controls import record_timeline
        times = np.arange(round(self.duration * KEY_RATE) + 1) / KEY_RATE
        return record_timeline(pose, self.scene, self.view, times, name=self.name, length=self.duration)

    def play(self, timeline) -> None:
        """Play ``timeline`` (bound here, once: a path it cannot bind is refused now)."""
        self.timeline = timeline
        self.duration = timeline.duration
        self.playing = timeline.bind(self.scene, self.view)

    def view_at(self, time: float) -> View:
        """The view at ``time``: the timeline sets everything it drives."""
        self.playing.apply(time)
        self.view.time = float(time)
        return self.view
