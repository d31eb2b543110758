"""The render targets a renderer keeps, in one pool with one keying and one
lifetime: the HDR and image targets, the shadow maps, the accumulation
targets of order-independent transparency, the post chain's ping-pong and
scratch targets, and the targets post passes redraw the scene into.

A target lives under a key (its purpose first, then what tells two of one
purpose apart) with its spec. Asked for again, it is resized when the spec
is the same, made again when not; it is released with the pool, or when
its purpose's family is trimmed to the most recently used few.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..gpu import Device, RenderTarget


@dataclass(frozen=True)
class TargetSpec:
    """What a target holds: colour formats, a depth format (None: no depth of its own), samples per pixel,
    and whether its depth is sampled as a shadow map (compared, clamped, no mipmaps)."""

    color: tuple[str, ...] = ("rgba16f",)
    depth: str | None = "depth24"
    samples: int = 0
    shadow_depth: bool = False


class TargetPool:
    """Render targets by key (see the module's docstring). ``depth_of`` makes a target that draws with
    another's depth: it is made again whenever that target's depth attachment is another one."""

    def __init__(self, device: Device):
        self.device = device
        self._held: dict[tuple, tuple[TargetSpec, object, RenderTarget]] = {}  # key -> (spec, depth shared, target)

    def get(self, key: tuple, size: tuple[int, int], spec: TargetSpec, *, depth_of: RenderTarget | None = None,
            label: str | None = None) -> RenderTarget:
        """The target under ``key`` at ``size`` with ``spec`` (samples capped by the device)."""
        spec = TargetSpec(spec.color, spec.depth, self.device.capabilities.usable_samples(spec.samples),
                          spec.shadow_depth)
        shared = depth_of.draw_depth if depth_of is not None else None
        held = self._held.pop(key, None)
        if held is not None and (held[0] != spec or held[1] is not shared):
            held[2].release()
            held = None
        fresh = held is None or held[2].size != tuple(size)
        if held is None:
            target = RenderTarget(self.device, size, color=spec.color, depth=spec.depth, samples=spec.samples,
                                  depth_of=depth_of, label=label or str(key[0]))
            held = (spec, shared, target)
        else:
            held[2].resize(size)
        if spec.shadow_depth and fresh:
            held[2].depth_texture.set_sampling(compare="<=", mipmap=None, wrap="clamp")
        self._held[key] = held  # the most recently used last
        return held[2]

    def trim(self, family, keep: int) -> None:
        """Release the least recently used targets whose key starts with ``family`` beyond the ``keep``
        most recent."""
        keys = [k for k in self._held if k[0] == family]
        for key in keys[:max(0, len(keys) - keep)]:
            self._held.pop(key)[2].release()

    def __len__(self) -> int:
        return len(self._held)

    def release(self) -> None:
        """Release every target of the pool."""
        for _, _, target in self._held.values():
            target.release()
        self._held.clear()
