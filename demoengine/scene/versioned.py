"""Change tracking for scene data that the renderer mirrors on the GPU."""

from __future__ import annotations

import itertools
import weakref
from collections import OrderedDict
from collections.abc import MutableMapping
from typing import Callable, Iterator

_changes = itertools.count(1)
_last_change = 0
#: The objects changed most recently, oldest first: id -> (weakref, change count).
_log: OrderedDict[int, tuple] = OrderedDict()
LOG_SIZE = 4096
_forgotten = 0  # the latest change count that fell out of the log


def _record(obj) -> None:
    global _last_change, _forgotten
    _last_change = next(_changes)
    key = id(obj)
    _log[key] = (weakref.ref(obj), _last_change)
    _log.move_to_end(key)
    if len(_log) > LOG_SIZE:
        _forgotten = _log.popitem(last=False)[1][1]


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
        _record(self)

    def touch_data(self) -> None:
        """Record a change of values (code that edits arrays in place calls it)."""
        self.data_version += 1
        _record(self)


def last_change() -> int:
    """A number that grows whenever any versioned object changes."""
    return _last_change


def changed_since(stamp: int) -> list | None:
    """The objects (still alive) that changed after ``last_change()`` was
    ``stamp``, newest first; None when more changed than the log keeps
    (LOG_SIZE objects), so that a caller must look at everything."""
    if _forgotten > stamp:
        return None
    changed = []
    for ref, when in reversed(_log.values()):
        if when <= stamp:
            break
        obj = ref()
        if obj is not None:
            changed.append(obj)
    return changed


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
