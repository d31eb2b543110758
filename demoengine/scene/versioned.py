"""Change tracking for scene data that the renderer mirrors on the GPU."""

from __future__ import annotations


class Versioned:
    """Data with a ``version`` counter that goes up whenever it changes, so
    the renderer can tell that its GPU copy is stale without comparing data.
    Methods that change the data call :meth:`touch`; code that edits arrays in
    place must call it too."""

    version: int = 0

    def touch(self) -> None:
        """Record a change."""
        self.version += 1
