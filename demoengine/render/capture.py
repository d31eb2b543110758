"""Reading back what the GPU computes per vertex (the deformed vertices of
a draw, evaluated patches, the vertices on tessellated patch sides): each
is drawn into float targets, one texel an element, and read back. One
helper makes the target, draws into it with depth off, reads it and lets
it go, whatever went wrong."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..gpu import Device, PipelineState, RenderTarget

#: Texels a row of a capture target.
CAPTURE_WIDTH = 4096
#: How a capture draws: every element written, none hidden or culled.
CAPTURE_STATE = PipelineState(depth_test=False, depth_write=False, cull="none")


def capture_size(count: int) -> tuple[int, int]:
    """The (width, height) of a capture target holding ``count`` elements, row by row."""
    return min(max(count, 1), CAPTURE_WIDTH), max(1, -(-count // CAPTURE_WIDTH))


def capture(device: Device, count: int, attachments: int, draw: Callable[[tuple[int, int]], None], *,
            label: str = "capture") -> list[np.ndarray]:
    """Call ``draw(size)`` with a cleared RGBA32F target of ``attachments`` colours bound (``size`` as
    :func:`capture_size` gives it, the capture state applied), and return each attachment's first
    ``count`` texels (count, 4) as float32."""
    size = capture_size(count)
    target = RenderTarget(device, size, color=("rgba32f",) * attachments, depth=None, label=label)
    try:
        target.clear()
        target.use()
        device.state.apply(CAPTURE_STATE)
        draw(size)
        return [target.read_elements(i, count) for i in range(attachments)]
    finally:
        target.release()
