"""Views of scenes that bring no camera or light of their own: a camera that
frames the scene's bounds, and a sun so that lit effects show something."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..geometry import transforms
from ..scene import Camera, Light, Node, Scene


def camera_node_of(scene: Scene) -> Node | None:
    """The first node (in scene order) that carries a camera."""
    return next((n for n in scene.nodes if n.camera is not None), None)


def fitted_camera(scene: Scene, node: Node, aspect: float) -> Node:
    """A camera node (not added to the scene) at ``node``'s world transform
    that shows all that ``node``'s camera frames, at the output's ``aspect``
    (width / height), without stretching: the camera's vertical field is kept
    where the output is wider than the camera (more shows at the sides), and
    widened where it is narrower, so the camera's whole width stays in view.
    Orthographic cameras widen xmag or ymag the same way."""
    camera = node.camera
    own = camera.aspect if camera.projection == "perspective" else camera.xmag / camera.ymag
    if camera.projection == "orthographic":
        fitted = dataclasses.replace(camera, xmag=max(camera.xmag, camera.ymag * aspect),
                                     ymag=max(camera.ymag, camera.xmag / aspect))
    elif own is None or aspect >= own:
        fitted = dataclasses.replace(camera, aspect=None)
    else:
        fov_y = 2.0 * math.atan(math.tan(camera.fov_y / 2.0) * own / aspect)
        fitted = dataclasses.replace(camera, aspect=None, fov_y=min(fov_y, math.pi - 1e-6))
    return Node(f"{node.name} (fitted)", camera=fitted, matrix=scene.world_matrix(node).astype(np.float64))


#: Even steps over an animation at which framing takes the scene's box (besides its keys).
FRAMING_STEPS = 24
#: The most key times framing poses the scene at (evenly chosen among them beyond that).
FRAMING_KEYS = 48


def animated_bounds(scene: Scene, animations) -> tuple[np.ndarray, np.ndarray] | None:
    """The scene's exact box (deformed meshes posed on the CPU) over the whole
    of ``animations`` played together: the union of its boxes at their keys
    (at most FRAMING_KEYS of them) and at FRAMING_STEPS even steps between 0
    and the last key (cubic splines may overshoot between keys). The scene is
    left posed at time 0. None when the scene has no visible mesh."""
    duration = max((a.duration for a in animations), default=0.0)
    keys = np.unique(np.concatenate([[0.0]] + [c.sampler.times for a in animations for c in a.channels]))
    if len(keys) > FRAMING_KEYS:
        keys = keys[np.linspace(0, len(keys) - 1, FRAMING_KEYS).round().astype(np.int64)]
    times = np.union1d(keys, np.linspace(0.0, duration, FRAMING_STEPS + 1)) if duration > 0 else [0.0]
    lows, highs = [], []
    for t in times[::-1]:  # the last pose set is time 0
        for animation in animations:
            animation.apply(float(t))
        box = scene.bounds(exact=True)
        if box is not None:
            lows.append(box[0])
            highs.append(box[1])
    return (np.min(lows, axis=0), np.max(highs, axis=0)) if lows else None


def framing_camera(scene: Scene, fov_y: float = math.radians(40.0), bounds=None) -> Node:
    """A camera node (not added to the scene) that looks at the bounding
    sphere of ``bounds`` (default: the scene's exact box as it is posed now)
    from the front, above and to the right, filling the view."""
    bounds = scene.bounds(exact=True) if bounds is None else bounds
    lo, hi = (np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])) if bounds is None else bounds
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-3)
    distance = radius / math.sin(fov_y / 2) * 1.1
    direction = np.array([0.55, 0.45, 1.0])
    eye = centre + direction / np.linalg.norm(direction) * distance
    camera = Camera(fov_y=fov_y, near=max(distance - radius * 1.5, distance * 1e-3), far=distance + radius * 1.5)
    return Node("framing camera", camera=camera, matrix=np.linalg.inv(transforms.look_at(eye, centre)))


def turned_about(node: Node, centre, angle: float) -> Node:
    """A copy of camera ``node`` (not in a scene) carried ``angle`` radians about the vertical (+Y) axis
    through ``centre``, still looking where it looked relative to it: a turntable's camera."""
    from ..geometry.transforms import rotation, translation
    centre = np.asarray(centre, np.float64)
    turn = translation(centre) @ rotation((0.0, 1.0, 0.0), angle) @ translation(-centre)
    return Node(node.name, camera=node.camera, matrix=turn @ node.local_matrix())


def default_sun(direction=(-0.4, -1.0, -0.6), illuminance: float = 3.0) -> Node:
    """A directional light node (not added to a scene) shining along ``direction``."""
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    up = (0.0, 0.0, -1.0) if abs(d[1]) > 0.99 else (0.0, 1.0, 0.0)
    return Node("default sun", light=Light("directional", intensity=illuminance),
                matrix=np.linalg.inv(transforms.look_at(-d, (0.0, 0.0, 0.0), up)))
