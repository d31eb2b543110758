"""Change tracking for scene data that the renderer mirrors on the GPU."""

from __future__ import annotations

import itertools
import weakref
from collections.abc import MutableMapping
from typing import Callable, Iterator

_changes = itertools.count(1)
_last_change = 0


def _record() -> None:
    global _last_change
    _last_change = next(_changes)


class Versioned:
    """Data with two change counters, so the renderer can tell that its GPU
    copy is stale without comparing data (pygfx's trackables, in their
    simplest form). ``version`` counts changes of layout, which may need
    another shader permutation or vertex array (a texture slot filled, an
    attribute added); ``data_version`` counts changes of values in the same
    layout, which only need an upload (a parameter, new vertex positions).
    :func:`last_change` says whether anything at all changed since a given
    moment, so unchanged frames skip the checks."""

    version: int = 0
    data_version: int = 0

    def touch(self) -> None:
        """Record a change of layout."""
        self.version += 1
        _record()

    def touch_data(self) -> None:
        """Record a change of values (code that edits arrays in place calls it)."""
        self.data_version += 1
        _record()


def last_change() -> int:
    """A number that grows whenever any versioned object changes."""
    return _last_change


class TrackedValues(MutableMapping):
    """A dict of named values that checks each value as it is set and reports
    every change: a material's parameters, a node's per-instance values.
    ``check(owner, name, value)`` returns the value to store (or raises);
    ``changed(owner)`` is called after every change. The owner is held
    weakly, so owners are freed as soon as nothing else holds them."""

    def __init__(self, values, owner, check: Callable[[object, str, object], object],
                 changed: Callable[[object], None]):
        self._owner = weakref.ref(owner)
        self._check = check
        self._changed = changed
        self._values: dict[str, object] = {}
        for name, value in dict(values or {}).items():
            self._values[name] = check(owner, name, value)

    def __getitem__(self, name: str):
        return self._values[name]

    def __setitem__(self, name: str, value) -> None:
        owner = self._owner()
        self._values[name] = self._check(owner, name, value) if owner is not None else value
        if owner is not None:
            self._changed(owner)

    def __delitem__(self, name: str) -> None:
        del self._values[name]
        owner = self._owner()
        if owner is not None:
            self._changed(owner)

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return repr(self._values)
