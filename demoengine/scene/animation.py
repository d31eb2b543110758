"""Keyframe animation with glTF 2.0's samplers (STEP, LINEAR with slerp for
rotations, CUBICSPLINE), driving node transforms, morph weights, or any
animatable property reached by a path (a material parameter, a camera's
focus distance)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigError
from ..geometry.transforms import slerp

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")


class AnimationSampler:
    """Keyframe times (K,) in seconds, strictly increasing, and outputs.

    Outputs are (K, C) for STEP and LINEAR, and (3K, C) for CUBICSPLINE: for
    each key an in-tangent, a value and an out-tangent, as glTF stores them.
    Before the first key the first value holds, after the last the last.
    """

    def __init__(self, times, values, interpolation: str = "LINEAR"):
        if interpolation not in INTERPOLATIONS:
            raise ConfigError(f"interpolation {interpolation!r} is not one of {INTERPOLATIONS}")
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        values = np.asarray(values, dtype=np.float64)
        if values.ndim == 1:
            values = values[:, None]
        values = values.reshape(len(values), -1)
        per_key = 3 if interpolation == "CUBICSPLINE" else 1
        if len(times) == 0 or len(values) != per_key * len(times):
            raise ConfigError(f"{interpolation} sampler with {len(times)} keys needs {per_key * len(times)} "
                              f"outputs, got {len(values)}")
        if np.any(np.diff(times) <= 0) or not np.all(np.isfinite(times)):
            raise ConfigError("keyframe times must be finite and strictly increasing")
        self.times = times
        self.values = values
        self.interpolation = interpolation

    @property
    def duration(self) -> float:
        """The last key's time in seconds."""
        return float(self.times[-1])

    def evaluate(self, t: float, *, rotation: bool = False) -> np.ndarray:
        """The output at time ``t``; ``rotation`` treats outputs as unit quaternions
        (slerp for LINEAR, normalized results for CUBICSPLINE)."""
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        key_values = self.values[1::3] if cubic else self.values
        if t <= times[0] or len(times) == 1:
            return key_values[0].copy()
        if t >= times[-1]:
            return key_values[-1].copy()
        k = int(np.searchsorted(times, t, side="right")) - 1
        if self.interpolation == "STEP":
            return key_values[k].copy()
        span = times[k + 1] - times[k]
        s = (t - times[k]) / span
        if not cubic:
            if rotation:
                return slerp(key_values[k], key_values[k + 1], s)
            return key_values[k] * (1 - s) + key_values[k + 1] * s
        v0, out0 = self.values[3 * k + 1], self.values[3 * k + 2]
        in1, v1 = self.values[3 * (k + 1)], self.values[3 * (k + 1) + 1]
        s2, s3 = s * s, s * s * s
        value = ((2 * s3 - 3 * s2 + 1) * v0 + span * (s3 - 2 * s2 + s) * out0
                 + (-2 * s3 + 3 * s2) * v1 + span * (s3 - s2) * in1)
        return value / np.linalg.norm(value) if rotation else value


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
        self.binding.check_sampler(sampler)

    def apply(self, t: float) -> None:
        """Set the target property to the sampler's value at ``t``."""
        self.binding.set(self.sampler.evaluate(t, rotation=self.path == "rotation"))


class Animation:
    """Channels played together; ``apply(t)`` poses everything at time ``t``."""

    def __init__(self, channels: Sequence[Channel] = (), *, name: str = "", extras: dict | None = None):
        self.channels = list(channels)
        self.name = name
        self.extras = dict(extras or {})

    @property
    def duration(self) -> float:
        """The latest key of any channel, in seconds."""
        return max((c.sampler.duration for c in self.channels), default=0.0)

    def apply(self, t: float, *, loop: bool = False) -> None:
        """Pose every target at ``t`` seconds (wrapped into the duration with ``loop``)."""
        if loop and self.duration > 0:
            t = t % self.duration
        for channel in self.channels:
            channel.apply(t)
