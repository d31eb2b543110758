"""Keyframe animation with glTF 2.0's samplers (STEP, LINEAR with slerp for
rotations, CUBICSPLINE), driving node transforms, morph weights, or any
animatable property reached by a path (a material parameter, a camera's
focus distance)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..geometry.transforms import slerp
from .node import TRANSFORM_PATHS, Node, assign_transforms

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")


class AnimationSampler:
    """Keyframe times (K,) in seconds, strictly increasing, and outputs.

    Outputs are (K, C) for STEP and LINEAR, and (3K, C) for CUBICSPLINE: for
    each key an in-tangent, a value and an out-tangent, as glTF stores them.
    Before the first key the first value holds, after the last the last.
    The arrays are read-only: samplers are shared between channels and
    their padded copies (:class:`KeyTable`) are made once.
    """

    def __init__(self, times, values, interpolation: str = "LINEAR"):
        if interpolation not in INTERPOLATIONS:
            raise ConfigError(f"interpolation {interpolation!r} is not one of {INTERPOLATIONS}")
        times = np.array(times, dtype=np.float64).reshape(-1)
        values = np.array(values, dtype=np.float64)
        if values.ndim == 1:
            values = values[:, None]
        values = values.reshape(len(values), -1)
        per_key = 3 if interpolation == "CUBICSPLINE" else 1
        if len(times) == 0 or len(values) != per_key * len(times):
            raise ConfigError(f"{interpolation} sampler with {len(times)} keys needs {per_key * len(times)} "
                              f"outputs, got {len(values)}")
        if np.any(np.diff(times) <= 0) or not np.all(np.isfinite(times)):
            raise ConfigError("keyframe times must be finite and strictly increasing")
        if not np.all(np.isfinite(values)):
            raise ConfigError(f"keyframe values must be finite; output row "
                              f"{int(np.argmin(np.isfinite(values).all(axis=1)))} is not")
        self._hold(times, values, interpolation)

    def _hold(self, times: np.ndarray, values: np.ndarray, interpolation: str) -> None:
        """Keep checked keys, read-only."""
        times.setflags(write=False)
        values.setflags(write=False)
        self.times = times
        self.values = values
        self.interpolation = interpolation
        self._table = None

    @classmethod
    def many(cls, times, tracks, interpolation: str = "LINEAR") -> list[AnimationSampler]:
        """Samplers sharing keyframe ``times`` (K,), one a track of ``tracks`` (K or 3K outputs, tracks,
        components): a skeleton's joints, checked in one step rather than one sampler at a time."""
        tracks = np.array(tracks, dtype=np.float64)
        if tracks.ndim == 2:
            tracks = tracks[:, :, None]
        checked = cls(times, tracks.reshape(len(tracks), -1), interpolation)  # every track's rows at once
        samplers = []
        for track in range(tracks.shape[1]):
            sampler = cls.__new__(cls)
            sampler._hold(checked.times, np.ascontiguousarray(tracks[:, track]), interpolation)
            samplers.append(sampler)
        return samplers

    @property
    def duration(self) -> float:
        """The last key's time in seconds."""
        return float(self.times[-1])

    @property
    def width(self) -> int:
        """Components per output value."""
        return self.values.shape[1]

    def evaluate(self, t: float, *, rotation: bool = False) -> np.ndarray:
        """The output at time ``t``; ``rotation`` treats outputs as unit quaternions
        (slerp for LINEAR, normalized results for CUBICSPLINE)."""
        if self._table is None:
            self._table = KeyTable([self])
        return self._table.evaluate(t, rotation=rotation)[0]


class KeyTable:
    """Samplers of one interpolation and width, padded into shared arrays so
    that all of them are evaluated at a time in a few NumPy steps: a binary
    search over every row at once, then one lerp, slerp or Hermite blend."""

    def __init__(self, samplers: Sequence[AnimationSampler]):
        kinds = {(s.interpolation, s.width) for s in samplers}
        if len(kinds) != 1:
            raise ConfigError(f"a key table holds samplers of one interpolation and width, got {sorted(kinds)}")
        (self.interpolation, width), = kinds
        counts = np.array([len(s.times) for s in samplers])
        rows, keys = len(samplers), int(counts.max())
        per_key = 3 if self.interpolation == "CUBICSPLINE" else 1
        self.times = np.full((rows, keys), np.inf)
        self.values = np.zeros((rows, keys, per_key, width))
        for row, sampler in enumerate(samplers):
            self.times[row, :counts[row]] = sampler.times
            self.values[row, :counts[row]] = sampler.values.reshape(-1, per_key, width)
        self.counts = counts
        self._rows = np.arange(rows)
        self._steps = max(1, int(keys).bit_length())
        #: The one time line every row keys on, where they share it (as joints keyed together do).
        self._shared_times = self.times[0] if np.all(counts == keys) and np.all(self.times == self.times[0]) \
            else None

    def _shared_keys_up_to(self, t: float) -> int:
        """Where every row keys on one time line: how many of its keys lie at or before ``t``."""
        return int(np.searchsorted(self._shared_times, t, side="right"))

    def _keys_up_to(self, t: float) -> np.ndarray:
        """For every row (each on its own time line), how many of its keys lie at or before ``t``: one
        binary search over every row at once."""
        lo, hi = np.zeros_like(self.counts), self.counts.copy()
        last = self.times.shape[1] - 1
        for _ in range(self._steps):
            mid = (lo + hi) // 2
            at_or_before = self.times[self._rows, np.minimum(mid, last)] <= t
            searching = lo < hi
            lo = np.where(searching & at_or_before, mid + 1, lo)
            hi = np.where(searching & ~at_or_before, mid, hi)
        return lo

    def _segment(self, t: float):
        """Each row's keys either side of ``t``, the fraction between them and their span: (values at the
        first key, at the second, s, span), s and span broadcast over rows ((rows, 1) columns, or plain
        numbers where every row keys on one time line and so shares them)."""
        if self._shared_times is not None:
            times = self._shared_times
            last = len(times) - 1
            k0 = min(max(self._shared_keys_up_to(t) - 1, 0), max(last - 1, 0))
            k1 = min(k0 + 1, last)
            t0 = float(times[k0])
            span = float(times[k1]) - t0
            s = min(max((t - t0) / span, 0.0), 1.0) if span > 0 else 0.0
            return self.values[:, k0], self.values[:, k1], s, span
        rows, last = self._rows, self.counts - 1
        k0 = np.clip(self._keys_up_to(t) - 1, 0, np.maximum(last - 1, 0))
        k1 = np.minimum(k0 + 1, last)
        t0 = self.times[rows, k0]
        span = self.times[rows, k1] - t0
        s = np.where(span > 0, np.clip((t - t0) / np.where(span > 0, span, 1.0), 0.0, 1.0), 0.0)
        return self.values[rows, k0], self.values[rows, k1], s[:, None], span[:, None]

    def evaluate(self, t: float, *, rotation: bool = False) -> np.ndarray:
        """Every sampler's output at ``t``, (rows, width) float64."""
        if self.interpolation == "STEP":
            if self._shared_times is not None:
                found = self._shared_keys_up_to(t) - 1
                return self.values[:, min(max(found, 0), len(self._shared_times) - 1), 0]
            found = self._keys_up_to(t) - 1
            return self.values[self._rows, np.clip(found, 0, self.counts - 1), 0]
        first, second, s, span = self._segment(t)
        if self.interpolation == "LINEAR":
            a, b = first[:, 0], second[:, 0]
            if rotation:
                return slerp(a, b, s[:, 0] if isinstance(s, np.ndarray) else s)
            return a * (1 - s) + b * s
        v0, out0, in1, v1 = first[:, 1], first[:, 2], second[:, 0], second[:, 1]
        s2, s3 = s * s, s * s * s
        value = (2 * s3 - 3 * s2 + 1) * v0 + span * (s3 - 2 * s2 + s) * out0 + (-2 * s3 + 3 * s2) * v1 \
            + span * (s3 - s2) * in1
        if rotation:
            with np.errstate(invalid="ignore"):  # a zero-length result is refused where it is set
                value = value / np.sqrt((value * value).sum(axis=1, keepdims=True))
        return value


class Channel:
    """A sampler driving one property: a node's ``translation``, ``rotation``,
    ``scale`` or ``weights``, or, on any object, a declared property by its
    path, such as ``"params/age"`` (a material parameter) or
    ``"focus_distance"``. The path is resolved and the keyframes checked
    against the property's declaration here, once."""

    def __init__(self, sampler: AnimationSampler, target, path: str):
        from .binding import bind_property
        self.sampler = sampler
        self.target = target
        self.path = path
        self.binding = bind_property(target, path)
        self.binding.check_samplers([sampler])

    @classmethod
    def many(cls, samplers: Sequence[AnimationSampler], targets: Sequence, path: str) -> list[Channel]:
        """Channels driving ``path`` on each of ``targets`` (a skeleton's joints), one sampler each, their
        keys checked against each declaration once for all the targets that share it."""
        from .binding import bind_property
        bindings = [bind_property(target, path) for target in targets]
        shared: dict[int, tuple] = {}
        for binding, sampler in zip(bindings, samplers):
            shared.setdefault(id(binding.param), (binding, []))[1].append(sampler)
        for binding, group in shared.values():
            binding.check_samplers(group)
        channels = []
        for sampler, target, binding in zip(samplers, targets, bindings):
            channel = cls.__new__(cls)
            channel.sampler, channel.target, channel.path, channel.binding = sampler, target, path, binding
            channels.append(channel)
        return channels

    def apply(self, t: float) -> None:
        """Set the target property to the sampler's value at ``t``."""
        self.binding.set(self.sampler.evaluate(t, rotation=self.path == "rotation"))


class Animation:
    """Channels played together; ``apply(t)`` poses everything at time ``t``.

    Channels are evaluated in batches (one :class:`KeyTable` for each
    interpolation, width and target kind) and node transforms are set in
    one step per path, so a character's hundreds of channels cost a few
    NumPy calls rather than one Python call each. The batches are rebuilt
    when the list of channels changes.
    """

    def __init__(self, channels: Sequence[Channel] = (), *, name: str = "", extras: dict | None = None):
        self.channels = list(channels)
        self.name = name
        self.extras = dict(extras or {})
        self._plan: tuple[tuple, list] = ((), [])

    @property
    def duration(self) -> float:
        """The latest key of any channel, in seconds."""
        return max((c.sampler.duration for c in self.channels), default=0.0)

    def _batches(self) -> list:
        key = tuple(map(id, self.channels))
        if self._plan[0] != key:
            groups: dict[tuple, list[Channel]] = {}
            for channel in self.channels:
                transform = channel.path if isinstance(channel.target, Node) and channel.path in TRANSFORM_PATHS \
                    else None
                kind = (channel.sampler.interpolation, channel.sampler.width, transform)
                groups.setdefault(kind, []).append(channel)
            batches = [(KeyTable([c.sampler for c in chans]), kind[2], chans) for kind, chans in groups.items()]
            self._plan = (key, batches)
        return self._plan[1]

    def apply(self, t: float, *, loop: bool = False) -> None:
        """Pose every target at ``t`` seconds (wrapped into the duration with ``loop``)."""
        duration = self.duration if loop else 0.0
        if duration > 0:
            t = t % duration
        for table, transform, channels in self._batches():
            values = table.evaluate(t, rotation=transform == "rotation")
            if transform is not None:
                assign_transforms([c.target for c in channels], transform, values)
            else:
                for channel, row in zip(channels, values):
                    channel.binding.set(row)
