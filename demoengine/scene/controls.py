"""Controls generated from declarations: every declared parameter of what a
view shows (the view's own fields and option groups, its post passes'
options, and the scene's cameras, lights and materials that have names of
their own), each named by its timeline path, with the widget its type and
range call for and a tooltip from its documentation, unit and range.
Setting a control checks the value against the declaration, as an
animation channel does. Edits become a timeline snapshot (``snapshot``),
which ``Timeline.overridden`` lays over a demo's own timeline."""

from __future__ import annotations

from dataclasses import dataclass, is_dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry.transforms import continuous_quaternions, decompose
from ..params import Param, declared
from ..surfaces import get_surface
from .animation import AnimationSampler
from .binding import PropertyBinding, bind_property
from .timeline import COLLECTIONS, Event, Stage, Timeline, Track

#: View fields a control does not drive: the time is the timeline's, the viewport the window's.
NOT_CONTROLS = frozenset({"time"})
#: The view's option groups, each a dataclass of declared options.
VIEW_GROUPS = ("ambient", "shadows", "tessellation")
#: A range wider than this (high over low, or across zero) is dragged rather than slid.
SLIDER_SPAN = 1e4


@dataclass(frozen=True)
class Control:
    """One declared parameter of something in the view, bound: ``value`` reads it, ``set`` writes it."""

    path: str
    param: Param
    binding: PropertyBinding

    @property
    def group(self) -> str:
        """Where it sits in a panel: the path without its last part (``view/post/depth_of_field``)."""
        return self.path.rsplit("/", 1)[0]

    @property
    def value(self):
        """The parameter's value now."""
        return self.binding.read()

    def set(self, value) -> None:
        """Set the parameter, checked against its declaration (ConfigError naming the path)."""
        self.binding.assign(self.param.check(value, f"control {self.path!r}"))

    @property
    def widget(self) -> str:
        """``checkbox``, ``combo`` (an enum), ``color``, ``slider`` (a number in a range a slider can
        span) or ``drag`` (numbers without one)."""
        kind = self.param.kind
        if kind == "bool":
            return "checkbox"
        if kind == "enum":
            return "combo"
        if kind in ("color3", "color4"):
            return "color"
        low, high = self.param.range if self.param.range is not None else (None, None)
        sliding = low is not None and high is not None and high - low <= SLIDER_SPAN * max(abs(low), 1.0) \
            and high - low <= SLIDER_SPAN
        return "slider" if sliding and self.param.components == 1 else "drag"

    @property
    def tooltip(self) -> str:
        """The declaration's sentence, unit and allowed values."""
        parts = [self.param.doc] if self.param.doc else []
        if self.param.unit:
            parts.append(f"in {self.param.unit}")
        parts.append(self.param.describe())
        if not self.param.animatable:
            parts.append("(not animatable: an event sets it)")
        return "; ".join(parts)


def controls_for(scene, view) -> list[Control]:
    """Every control of a view and the scene it shows, in panel order: the view, its option groups,
    its post passes, then the cameras, lights and materials (those a path can name)."""
    stage = Stage(scene, view)
    paths = [f"view/{name}" for name in declared(view) if name not in NOT_CONTROLS]
    for group in VIEW_GROUPS:
        paths += [f"view/{group}/{name}" for name in declared(getattr(view, group))]
    for post in view.post:
        paths += [f"view/post/{post.effect}/{name}" for name in declared(post.options)]
    for collection in COLLECTIONS[1:]:  # nodes carry transforms, which the viewer's camera and gizmos move
        for name, items in sorted(stage.named_objects(collection).items()):
            paths += [f"{collection}/{name}/{rest}" for rest in _declared_paths(items[0])] if len(items) == 1 else []
    controls = []
    for path in paths:
        holder, rest = stage.resolve(path)
        binding = bind_property(holder, rest, discrete=True)
        controls.append(Control(path, binding.param, binding))
    return controls


def _declared_paths(item) -> list[str]:
    """The property paths of a camera's, a light's or a material's declared parameters (a light's shadow
    settings below ``shadow/``)."""
    if hasattr(item, "surface"):  # a material: its surface's parameters
        return [f"params/{p.name}" for p in get_surface(item.surface).params]
    found = list(declared(item))
    for attribute in ("shadow",):
        nested = getattr(item, attribute, None)
        if is_dataclass(nested):
            found += [f"{attribute}/{name}" for name in declared(nested)]
    return found


def snapshot(controls, initial: dict, time: float = 0.0, name: str = "snapshot") -> Timeline:
    """The controls whose values differ from ``initial`` (path: value, as read before editing) as a
    timeline that holds them: a one-key track for what can be animated, an event at ``time`` for the
    rest."""
    tracks, events = [], []
    for control in controls:
        value = control.value
        if value == initial.get(control.path):
            continue
        numeric = control.param.kind not in ("bool", "enum", "int") and value is not None
        if control.param.animatable and numeric:
            tracks.append(Track(control.path, AnimationSampler([time], [value], "STEP")))
        else:
            events.append(Event(time, control.path, value))
    return Timeline(tracks, events, name=name)


#: A variation under this share of a value's size is a round trip's last bits (a float32 matrix's
#: scale), not motion.
NOISE = 1e-6


def record_timeline(pose, scene, view, times, name: str = "", length: float | None = None) -> Timeline:
    """A posing function sampled into a timeline, as an animation is baked from a rig: ``pose(t)`` sets
    whatever moves at each of ``times``; every uniquely named node's transform (its matrix taken apart
    into translation, rotation and scale, however it was set) and morph weights, and every control's
    value, are read after it, and those that vary become tracks (LINEAR, rotations slerped; kept in
    single precision, as a scene file keeps keys) or, where they cannot be interpolated, events at
    their changes."""
    times = np.asarray(times, np.float32)
    stage = Stage(scene, view)
    nodes = {name: items[0] for name, items in stage.named_objects("nodes").items() if len(items) == 1}
    controls = controls_for(scene, view)
    samples: dict[str, list] = {}
    matrices: dict[str, list] = {name: [] for name in nodes}
    for t in times:
        pose(float(t))
        for node_name, node in nodes.items():
            matrices[node_name].append(node.local_matrix())
            if node.weights is not None:
                samples.setdefault(f"nodes/{node_name}/weights", []).append(np.array(node.weights, np.float64))
        for control in controls:
            samples.setdefault(control.path, []).append(control.value)
    for node_name, held in matrices.items():
        stack = np.array(held)
        if np.ptp(stack, axis=0).max() > 0:  # it moves: its transform's parts, those that change become tracks
            parts = [decompose(m) for m in stack]
            for k, part in enumerate(("translation", "rotation", "scale")):
                samples[f"nodes/{node_name}/{part}"] = [p[k] for p in parts]
    params = {c.path: c.param for c in controls}
    tracks, events = [], []
    for path, values in samples.items():
        if len(values) != len(times):  # weights set at some times only: the mesh's own weights at the others
            raise ConfigError(f"the posing sets {path} at {len(values)} of {len(times)} times",
                              where="record_timeline", hint="set it at every time, or never")
        param = params.get(path)
        if param is not None and (not param.animatable or param.kind in ("bool", "enum", "int")
                                  or any(v is None for v in values)):
            changes = [Event(float(t), path, v) for k, (t, v) in enumerate(zip(times, values))
                       if k and v != values[k - 1]]
            # the value it starts with, as an event too: what the path holds before is what it was bound with
            events += [Event(float(times[0]), path, values[0])] + changes if changes else []
            continue
        keys = np.array(values, np.float64).reshape(len(times), -1)
        if path.endswith("/rotation"):
            keys = continuous_quaternions(keys)
        single = keys.astype(np.float32)  # as a file keeps it
        if (single != single[0]).any() and \
                np.ptp(single, axis=0).max() > NOISE * max(1.0, float(np.abs(single).max())):  # still: no track
            tracks.append(Track(path, AnimationSampler(times, single, "LINEAR")))
    return Timeline(tracks, events, name=name, length=length)

