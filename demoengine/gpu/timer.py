"""GPU timer queries: how many milliseconds the GPU spent on each named pass."""

from __future__ import annotations

from contextlib import contextmanager

from ..errors import ConfigError
from .device import Device

# moderngl reads GL_TIME_ELAPSED through a 32-bit query, which GL clamps.
_SATURATED = 0xFFFFFFFF


class GpuTimers:
    """Named GL_TIME_ELAPSED queries, one per pass.

    ``with timers.measure("shadow"): ...`` brackets the GL commands of a pass;
    ``milliseconds()`` waits for the GPU and returns each pass's last time.
    GL allows one timer query at a time, so measures cannot nest. A result
    that saturated the 32-bit counter (over 4.29 s) is reported as None.
    """

    def __init__(self, device: Device):
        self.device = device
        self._queries: dict[str, object] = {}
        self._active: str | None = None

    @contextmanager
    def measure(self, name: str):
        """Time the GL commands issued inside the block under ``name``."""
        if self._active is not None:
            raise ConfigError(f"timer {name!r} started inside timer {self._active!r}",
                              hint="GL timer queries cannot nest; measure passes one after another")
        query = self._queries.get(name)
        if query is None:
            query = self._queries[name] = self.device.timer_query()
        self._active = name
        try:
            with query:
                yield
        finally:
            self._active = None

    @property
    def active(self) -> str | None:
        """The name being measured now, or None."""
        return self._active

    def milliseconds(self) -> dict[str, float | None]:
        """Each measured pass's GPU time in milliseconds (waits for the GPU)."""
        result = {}
        for name, query in self._queries.items():
            elapsed = query.elapsed
            result[name] = None if elapsed >= _SATURATED else elapsed / 1e6
        return result
