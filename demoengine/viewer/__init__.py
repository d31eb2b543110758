"""The live viewer's parts: controls generated from the parameter
declarations of everything in a view (``controls``), and edits recorded as a
timeline snapshot. The window itself needs the ``viewer`` extra."""

from .controls import Control, controls_for, snapshot

__all__ = ["Control", "controls_for", "snapshot"]
