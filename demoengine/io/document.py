"""Typed, pointer-aware reads of a glTF JSON document: every value taken
from the file is checked for presence, type and range, and an error names
its JSON pointer (``/accessors/3/count``). Every index read is recorded,
so that what nothing refers to can be reported."""

from __future__ import annotations

import math

from ..errors import AssetError

_MISSING = object()
#: The largest magnitude a JSON number may have: everything ends up in float32 on the GPU.
FLOAT32_MAX = 3.4028234663852886e38
_TYPE_NAMES = {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
               int: "an integer", float: "a number"}


class Document:
    """The JSON document of one asset, with the file name for messages."""

    def __init__(self, json: dict, where: str):
        self.json = json
        self.where = where
        self._arrays: dict[str, list] = {}  # top-level arrays, each checked once
        self.used: dict[str, set[int]] = {}  # array name -> the indices something refers to

    def error(self, pointer: str, what: str, hint: str | None = None) -> AssetError:
        """An AssetError at ``pointer``."""
        return AssetError(what, where=f"{self.where} {pointer}", hint=hint, pointer=pointer)

    def get(self, obj: dict, key: str, pointer: str, kind, default=_MISSING):
        """``obj[key]`` checked to be of ``kind`` (a type or tuple); ``default``
        when absent, or an error if there is none (a required property)."""
        if key not in obj:
            if default is _MISSING:
                raise self.error(f"{pointer}/{key}", "a required property is missing")
            return default
        value = obj[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        valid = isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            valid = True
        if not valid:
            expected = " or ".join(_TYPE_NAMES.get(k, k.__name__) for k in kinds)
            raise self.error(f"{pointer}/{key}", f"must be {expected}, not {type(value).__name__}")
        return value

    def integer(self, obj: dict, key: str, pointer: str, default=_MISSING, minimum: int = 0,
                maximum: int | None = None) -> int:
        """An integer property within [minimum, maximum]."""
        value = self.get(obj, key, pointer, int, default)
        if value is default and default is not _MISSING:
            return value
        if value < minimum or (maximum is not None and value > maximum):
            bounds = f"{minimum}..{maximum}" if maximum is not None else f">= {minimum}"
            raise self.error(f"{pointer}/{key}", f"{value} is out of range ({bounds})")
        return value

    def number(self, obj: dict, key: str, pointer: str, default=_MISSING) -> float:
        """A finite number property."""
        value = self.get(obj, key, pointer, float, default)
        if value is default and default is not _MISSING:
            return value
        return self.finite(value, f"{pointer}/{key}")

    def finite(self, value, pointer: str) -> float:
        """``value`` as a float, refused when it is not finite or beyond float32's range."""
        if isinstance(value, int) and abs(value) > FLOAT32_MAX:  # float() of a huge int overflows
            value = math.inf if value > 0 else -math.inf
        value = float(value)
        if not math.isfinite(value) or abs(value) > FLOAT32_MAX:
            raise self.error(pointer, f"{value!r} is not a finite number within float32's range (±3.4e38)")
        return value

    def numbers(self, obj: dict, key: str, pointer: str, length: int | None, default=_MISSING) -> list[float]:
        """An array of finite numbers, of ``length`` if given."""
        value = self.get(obj, key, pointer, list, default)
        if value is default and default is not _MISSING:
            return value
        if length is not None and len(value) != length:
            raise self.error(f"{pointer}/{key}", f"must hold {length} numbers, not {len(value)}")
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise self.error(f"{pointer}/{key}/{i}", "must be a number")
        return [self.finite(v, f"{pointer}/{key}/{i}") for i, v in enumerate(value)]

    def array(self, name: str) -> list:
        """A top-level array (empty when absent), every item an object."""
        items = self._arrays.get(name)
        if items is None:
            items = self.get(self.json, name, "", list, [])
            for i, item in enumerate(items):
                if not isinstance(item, dict):
                    raise self.error(f"/{name}/{i}", "must be an object")
            self._arrays[name] = items
        return items

    def index(self, obj: dict, key: str, pointer: str, array: str, default=_MISSING) -> int:
        """An index into the top-level ``array``, checked to be in range."""
        value = self.get(obj, key, pointer, int, default)
        if value is default and default is not _MISSING:
            return value
        return self.reference(value, f"{pointer}/{key}", array)

    def reference(self, value, pointer: str, array: str) -> int:
        """``value`` checked to be an index into the top-level ``array``, and recorded as used."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(pointer, "must be an index (an integer)")
        count = len(self.array(array))
        if not 0 <= value < count:
            raise self.error(pointer, f"index {value} is out of range: there are {count} {array}")
        self.used.setdefault(array, set()).add(value)
        return value

    def extensions(self, obj: dict, pointer: str) -> dict:
        """The object's ``extensions`` (each an object)."""
        extensions = self.get(obj, "extensions", pointer, dict, {})
        for name, value in extensions.items():
            if not isinstance(value, dict):
                raise self.error(f"{pointer}/extensions/{name}", "must be an object")
        return extensions

    def extras(self, obj: dict, pointer: str) -> dict:
        """The object's ``extras`` as a dict (other JSON values are kept under ``"value"``)."""
        extras = obj.get("extras", {})
        return dict(extras) if isinstance(extras, dict) else {"value": extras}
