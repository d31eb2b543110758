"""A plain scene file as a demo, shown as ``render FILE`` and ``view FILE``
show it: its first animation played (or those ``animation`` names), its
material variant (``variant``; none: its own materials), its
first camera (or the one ``camera`` names) fitted to the output's aspect,
else a camera framing the model over its whole animation (or circling it:
a turntable), a sun when it has no light and no
environment, and the looks the command line chose."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..render import View
from ..render.framing import animated_bounds, default_sun, fitted_camera, framing_camera, turned_about
from .base import Demo


class SceneFileDemo(Demo):
    """A scene file posed as a function of time by its animations."""

    def __init__(self, asset, where: str = "", *, animation: str | None = None, camera: str | None = None,
                 background=None, exposure: float | None = None, environment: str | None = None,
                 turntable: float | None = None, variant: str | None = None):
        self.scene = asset.scene if asset.scenes else asset.library_scene()  # a library shows every mesh
        self.name, self.where = Path(where).stem, where or "the scene"
        if turntable is not None and not (math.isfinite(turntable) and turntable > 0):
            raise ConfigError(f"a turntable of {turntable} seconds: a turn takes a positive time",
                              hint="e.g. --turntable 8")
        if turntable is not None and camera is not None:
            raise ConfigError("--turntable circles the model with the framing camera; --camera names another",
                              hint="leave one of them out")
        self.turntable = turntable
        self.chosen = None if turntable is not None else chosen_camera(self.scene, camera, where=self.where)
        self.looks = {name: value for name, value in (("background", background), ("exposure", exposure))
                      if value is not None}
        if environment is not None:
            from ..io import load_environment
            self.looks["environment"] = load_environment(environment)
        elif not any(n.light is not None for n in self.scene.nodes):  # an environment is light enough itself
            self.scene.add(default_sun())
        self.choose_animation(animation)
        self.scene.select_variant(variant)
        self.view = None

    @property
    def variants(self) -> list[str]:
        """The file's material variants' names (KHR_materials_variants)."""
        return self.scene.variants

    def choose_variant(self, name: str | None) -> None:
        """Draw the file's material variant ``name`` (None: every primitive in its own material)."""
        self.scene.select_variant(name)

    @property
    def animations(self) -> list:
        """Every animation of the file, in its order."""
        return self.scene.animations

    def choose_animation(self, choice: str | None) -> None:
        """Play the animations ``choice`` names (``chosen_animations``: None the first, a number, a name,
        ``all``), framed once over everything they do: a camera framing each pose would follow the
        model, and a walk, a jump or a growing scale would not show."""
        self.playing = chosen_animations(self.scene.animations, choice, where=self.where)
        self.duration = max([a.duration for a in self.playing] + [self.turntable or 0.0])
        self.bounds = animated_bounds(self.scene, self.playing)
        self.framing = None if self.chosen else framing_camera(self.scene, bounds=self.bounds)

    @property
    def size(self) -> tuple[int, int]:
        """540 rows at the aspect of the file's camera, where it states one; else 512x512 (the framing
        camera's sphere fills a square)."""
        camera = self.chosen.camera if self.chosen is not None else None
        own = None if camera is None else camera.aspect if camera.projection == "perspective" else \
            camera.xmag / camera.ymag
        if own is None:
            return 512, 512
        return max(2, 2 * round(270 * min(max(own, 0.1), 10.0))), 540

    def view_at(self, time: float) -> View:
        """The scene posed at ``time``, seen by its camera fitted to ``aspect`` (or the one framing the
        whole animation, turned about the model's vertical axis once every ``turntable`` seconds)."""
        for animation in self.playing:
            animation.apply(time)
        aspect = self.aspect or 1.0
        camera = fitted_camera(self.scene, self.chosen, aspect) if self.chosen else self.framing
        if self.turntable is not None:
            centre = np.zeros(3) if self.bounds is None else (self.bounds[0] + self.bounds[1]) / 2
            camera = turned_about(camera, centre, 2 * math.pi * time / self.turntable)
        if self.view is None:
            self.view = View(self.scene, camera, time=time, **self.looks)
        self.view.camera, self.view.time = camera, float(time)
        return self.view


def chosen_camera(scene, choice: str | None, *, where: str = "the scene"):
    """The camera node ``--camera`` names: None takes the first in scene
    order (or None when there is none), a number picks by index among the
    camera nodes, anything else by node or camera name."""
    cameras = [n for n in scene.nodes if n.camera is not None]
    if choice is None:
        return cameras[0] if cameras else None
    names = ", ".join(f"{i}: {n.name or n.camera.name or '(unnamed)'}" for i, n in enumerate(cameras)) or "none"
    if not cameras:
        raise ConfigError(f"--camera {choice!r}: {where} has no cameras", hint="leave --camera out to frame the model")
    if choice.isdigit():
        if int(choice) < len(cameras):
            return cameras[int(choice)]
        raise ConfigError(f"--camera {choice}: {where} has {len(cameras)} cameras", hint=names)
    named = [n for n in cameras if choice in (n.name, n.camera.name)]
    if not named:
        raise ConfigError(f"--camera {choice!r}: {where} has no camera of that name", hint=names)
    return named[0]


def chosen_animations(animations, choice: str | None, *, where: str = "the scene") -> list:
    """The animations ``--animation`` names: None plays the first (if any),
    ``all`` plays every one, a number picks by index, anything else by name."""
    if choice is None:
        return list(animations[:1])
    names = ", ".join(f"{i}: {a.name or '(unnamed)'}" for i, a in enumerate(animations)) or "none"
    if not animations:
        raise ConfigError(f"--animation {choice!r}: {where} has no animations")
    if choice == "all":
        return list(animations)
    if choice.isdigit():
        if int(choice) < len(animations):
            return [animations[int(choice)]]
        raise ConfigError(f"--animation {choice}: {where} has {len(animations)} animations", hint=names)
    named = [a for a in animations if a.name == choice]
    if not named:
        raise ConfigError(f"--animation {choice!r}: {where} has no animation of that name", hint=names)
    return named[:1]
