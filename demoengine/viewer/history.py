"""The last seconds of the viewer's frames, for its panel's graphs: each
frame's CPU milliseconds per renderer stage (``FrameStats.cpu_ms``) and
GPU milliseconds per pass (``gpu_ms``, where the renderer times them), so
a stage that spikes or creeps shows as it happens."""

from __future__ import annotations

from collections import deque

import numpy as np

#: Seconds of frames the graphs show.
HISTORY_SECONDS = 4.0


class FrameHistory:
    """Frames drawn within the last ``seconds`` (at most ``most`` of them), oldest first."""

    def __init__(self, seconds: float = HISTORY_SECONDS, most: int = 1024):
        self.seconds = float(seconds)
        self._frames: deque = deque(maxlen=int(most))

    def add(self, now: float, stats) -> None:
        """Record a frame drawn at ``now`` (seconds, any monotonic clock) with its FrameStats; frames
        older than the window are let go."""
        figures = {f"cpu {stage}": ms for stage, ms in stats.cpu_ms.items()}
        figures.update({f"gpu {name}": ms for name, ms in (stats.gpu_ms or {}).items() if ms is not None})
        self._frames.append((now, figures))
        while self._frames and self._frames[0][0] < now - self.seconds:
            self._frames.popleft()

    def __len__(self) -> int:
        return len(self._frames)

    def series(self) -> dict[str, np.ndarray]:
        """Each figure's milliseconds a frame (float32, oldest first; 0 in a frame without it), CPU
        stages first then GPU passes, each in the order they first appear."""
        names: dict[str, None] = {}
        for _, figures in self._frames:
            names.update(dict.fromkeys(figures))
        ordered = sorted(names, key=lambda name: not name.startswith("cpu "))
        return {name: np.array([figures.get(name, 0.0) for _, figures in self._frames], dtype=np.float32)
                for name in ordered}
