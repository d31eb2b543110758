"""viewer/history.py: the panel's timing graphs hold the last seconds of frames, each CPU stage and
GPU pass a series in the order they first appear, a frame without a figure counted as 0."""

from __future__ import annotations

import numpy as np

from demoengine.render.frame import FrameStats
from demoengine.viewer.history import FrameHistory


def stats(cpu: dict, gpu: dict | None = None) -> FrameStats:
    return FrameStats(cpu_ms=cpu, gpu_ms=gpu or {})


def test_the_history_keeps_the_last_seconds_and_a_series_a_figure():
    history = FrameHistory(seconds=1.0)
    history.add(0.0, stats({"scene": 1.0, "lights": 0.5}))
    history.add(0.5, stats({"scene": 2.0}, {"shadows": 0.25, "post": None}))  # a pass not timed: left out
    history.add(1.2, stats({"scene": 3.0, "post": 0.1}, {"shadows": 0.75}))
    assert len(history) == 2  # the frame at 0 is older than a second
    series = history.series()
    assert list(series) == ["cpu scene", "cpu post", "gpu shadows"]
    np.testing.assert_array_equal(series["cpu scene"], [2.0, 3.0])
    np.testing.assert_array_equal(series["cpu post"], np.float32([0.0, 0.1]))
    np.testing.assert_allclose(series["gpu shadows"], [0.25, 0.75])
    assert all(values.dtype == np.float32 for values in series.values())


def test_the_history_holds_at_most_its_frames():
    history = FrameHistory(seconds=100.0, most=3)
    for k in range(5):
        history.add(float(k), stats({"scene": float(k)}))
    np.testing.assert_array_equal(history.series()["cpu scene"], [2.0, 3.0, 4.0])
