"""Change tracking for scene data that the renderer mirrors on the GPU."""

from __future__ import annotations

import itertools

_changes = itertools.count(1)
_last_change = 0


class Versioned:
    """Data with a ``version`` counter that goes up whenever it changes, so
    the renderer can tell that its GPU copy is stale without comparing data.
    Methods that change the data call :meth:`touch`; code that edits arrays in
    place must call it too. :func:`last_change` says whether anything at all
    changed since a given moment, so unchanged frames skip the checks."""

    version: int = 0

    def touch(self) -> None:
        """Record a change."""
        global _last_change
        self.version += 1
        _last_change = next(_changes)


def last_change() -> int:
    """A number that grows whenever any versioned object changes."""
    return _last_change
