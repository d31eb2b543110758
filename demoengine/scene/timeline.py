"""Timelines as data: tracks of keyframes (glTF's samplers) and events,
each bound to a parameter path, resolved and checked once when the
timeline is bound to a stage (a scene and the view that shows it), so a
path naming nothing, or keys the property cannot take, is refused then,
with the path; afterwards ``apply(t)`` only sets checked values.

A path is ``<collection>/<name>/<property>``: ``nodes/camera/translation``,
``materials/paint/params/age``, ``cameras/lens/focus_distance``,
``lights/sun/intensity``, or on the view ``view/exposure`` and
``view/post/<effect>/<option>`` (a post pass by its ``effect`` name, such
as ``view/post/color_matrix/saturation``). An event sets a value at a time
and it holds until the next event on its path: ``view/camera`` cuts to the
camera node it names; an event may set what a track cannot interpolate (a
technique, a flag). Every track and every event path is evaluated at every
time (a track holds its first value before its first key and its last
after its last; an event path holds its value from bind time until its
first event), so a frame is a pure function of time by construction."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import ConfigError
from .animation import Animation, AnimationSampler, Channel
from .binding import bind_property

#: The scene's collections a path may name an object of.
COLLECTIONS = ("nodes", "materials", "cameras", "lights")
#: The event path that cuts between cameras.
CAMERA_CUT = "view/camera"


@dataclass(frozen=True)
class Track:
    """Keyframes driving the property at ``path``."""

    path: str
    sampler: AnimationSampler


@dataclass(frozen=True)
class Event:
    """At ``time`` seconds the property at ``path`` takes ``value`` (for ``view/camera``, a camera node's
    name), and holds it until the path's next event."""

    time: float
    path: str
    value: object


@dataclass
class Timeline:
    """A demo's motion as data: ``tracks`` and ``events`` over ``duration`` seconds (by default the last
    key or event)."""

    tracks: list = field(default_factory=list)
    events: list = field(default_factory=list)
    name: str = ""
    length: float | None = None

    @property
    def duration(self) -> float:
        """Seconds the timeline runs: its stated length, else its last key or event."""
        if self.length is not None:
            return float(self.length)
        return max([t.sampler.duration for t in self.tracks] + [e.time for e in self.events], default=0.0)

    def overridden(self, other: "Timeline") -> "Timeline":
        """This timeline with ``other``'s tracks and events in place of its own on the same paths (a
        viewer's recorded edits laid over a demo's timeline)."""
        paths = {t.path for t in other.tracks} | {e.path for e in other.events}
        return Timeline([t for t in self.tracks if t.path not in paths] + list(other.tracks),
                        [e for e in self.events if e.path not in paths] + list(other.events),
                        name=self.name, length=self.length)

    def bind(self, scene, view=None) -> "BoundTimeline":
        """Resolve every path against ``scene`` (objects by name) and ``view`` (its fields and post
        passes); ConfigError names the first path that cannot be bound, and why."""
        stage = Stage(scene, view)
        channels = [stage.channel(track) for track in self.tracks]
        by_path: dict[str, list[Event]] = {}
        for event in sorted(self.events, key=lambda e: e.time):
            by_path.setdefault(event.path, []).append(event)
        return BoundTimeline(Animation(channels, name=self.name),
                             [_at_path(path, lambda: stage.bind_events(path, events))
                              for path, events in by_path.items()])


def _at_path(path: str, bind):
    """``bind()``, its refusal said of the timeline path (the binding below names only its own part)."""
    try:
        return bind()
    except ConfigError as exc:
        where = f"timeline path {path!r}"
        if exc.where is not None and exc.where.startswith("timeline"):
            raise
        raise ConfigError(exc.what, where=where, hint=exc.hint) from None


class Stage:
    """What a timeline's paths resolve against: the scene's nodes, materials, cameras and lights by name
    (a name shared by two objects a path cannot use), and the view."""

    def __init__(self, scene, view=None):
        self.scene, self.view = scene, view
        self._named: dict[str, dict[str, list]] = {c: {} for c in COLLECTIONS}
        for node in scene.nodes:
            self._add("nodes", node)
            if node.camera is not None:
                self._add("cameras", node.camera)
            if node.light is not None:
                self._add("lights", node.light)
            for primitive in node.mesh.primitives if node.mesh is not None else ():
                if primitive.material is not None:
                    self._add("materials", primitive.material)

    def channel(self, track: Track) -> Channel:
        """``track`` bound: a channel on what its path names (a refusal said of the whole path)."""
        return _at_path(track.path, lambda: Channel(track.sampler, *self.resolve(track.path)))

    def named_objects(self, collection: str) -> dict[str, list]:
        """The collection's objects by name (a name held by more than one cannot be used by a path)."""
        return dict(self._named[collection])

    def _add(self, collection: str, item) -> None:
        held = self._named[collection].setdefault(item.name, [])
        if not any(existing is item for existing in held):
            held.append(item)

    def resolve(self, path: str) -> tuple[object, str]:
        """(the object holding the property, the property's path on it) for a timeline path."""
        where = f"timeline path {path!r}"
        parts = path.split("/")
        if parts[0] == "view":
            if self.view is None:
                raise ConfigError("the path is on the view, and the timeline was bound without one", where=where)
            if len(parts) >= 4 and parts[1] == "post":
                return self._post_pass(parts[2], where).options, "/".join(parts[3:])
            if len(parts) < 2:
                raise ConfigError("a view path names a field: view/<field>", where=where)
            return self.view, "/".join(parts[1:])
        if parts[0] not in COLLECTIONS or len(parts) < 3:
            raise ConfigError(f"a path is <collection>/<name>/<property> with a collection of {COLLECTIONS} or "
                              "view/<field>", where=where)
        return self.named(parts[0], parts[1], where), "/".join(parts[2:])

    def named(self, collection: str, name: str, where: str):
        """The one object of ``collection`` called ``name``."""
        found = self._named[collection].get(name, [])
        if len(found) != 1:
            names = sorted(n for n, items in self._named[collection].items() if len(items) == 1)
            shown = ", ".join(repr(n) for n in names[:12]) + (", ..." if len(names) > 12 else "")
            what = f"{len(found)} {collection} are named {name!r}" if found else \
                f"no {collection[:-1]} is named {name!r}"
            raise ConfigError(what, where=where, hint=f"{collection} a path can name: {shown or 'none'}")
        return found[0]

    def _post_pass(self, effect: str, where: str):
        found = [p for p in self.view.post if getattr(p, "effect", None) == effect]
        if len(found) != 1:
            present = ", ".join(sorted({getattr(p, "effect", type(p).__name__) for p in self.view.post})) or "none"
            raise ConfigError(f"{len(found)} post passes of effect {effect!r} in the view", where=where,
                              hint=f"the view's effects: {present}")
        return found[0]

    def bind_events(self, path: str, events: list) -> "EventBinding":
        """The events on one path, checked: each value one the property takes (a camera node's name for
        view/camera), the value it has now kept for the times before the first."""
        where = f"timeline path {path!r}"
        if path == CAMERA_CUT:
            if self.view is None:
                raise ConfigError("a camera cut needs the view", where=where)
            values = []
            for event in events:
                node = self.named("nodes", str(event.value), where)
                if node.camera is None:
                    raise ConfigError(f"node {event.value!r} carries no camera", where=where)
                values.append(node)
            view = self.view
            return EventBinding(path, [e.time for e in events], values, view.camera,
                                lambda node: setattr(view, "camera", node))
        holder, rest = self.resolve(path)
        binding = bind_property(holder, rest, discrete=True)
        values = [binding.param.check(event.value, where) if binding.param is not None else event.value
                  for event in events]
        return EventBinding(path, [e.time for e in events], values, binding.read(), binding.assign)


@dataclass(frozen=True)
class EventBinding:
    """One path's events, resolved: ``initial`` holds until the first ``times``."""

    path: str
    times: list
    values: list
    initial: object
    assign: object

    def value_at(self, t: float):
        """The value the path holds at ``t``."""
        current = self.initial
        for time, value in zip(self.times, self.values):
            if time > t:
                break
            current = value
        return current


class BoundTimeline:
    """A timeline resolved against one stage: ``apply(t)`` poses every track and sets every event
    path's value at ``t``."""

    def __init__(self, animation: Animation, events: list):
        self.animation = animation
        self.events = events

    def apply(self, t: float) -> None:
        """Everything the timeline drives, as it is at ``t`` seconds."""
        self.animation.apply(float(t))
        for binding in self.events:
            binding.assign(binding.value_at(float(t)))
