"""The live viewer (``app``: the window, the ``viewer`` extra) and the
controls it shows, generated from the parameter declarations of everything
in a view (``scene.controls``, GPU-free), edits recorded as a timeline
snapshot."""

from ..scene.controls import Control, controls_for, snapshot

__all__ = ["Control", "controls_for", "snapshot"]
