"""Typed, pointer-aware reads of a glTF JSON document: every value taken
from the file is checked for presence, type and range, and an error names
its JSON pointer (``/accessors/3/count``)."""

from __future__ import annotations

from ..errors import AssetError

_MISSING = object()
_TYPE_NAMES = {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
               int: "an integer", float: "a number"}


class Document:
    """The JSON document of one asset, with the file name for messages."""

    def __init__(self, json: dict, where: str):
        self.json = json
        self.where = where
        self._arrays: dict[str, list] = {}  # top-level arrays, each checked once

    def error(self, pointer: str, what: str, hint: str | None = None) -> AssetError:
        """An AssetError at ``pointer``."""
        return AssetError(what, where=f"{self.where} {pointer}", hint=hint)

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
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise self.error(f"{pointer}/{key}", "must be a finite number")
        return value

    def numbers(self, obj: dict, key: str, pointer: str, length: int | None, default=_MISSING) -> list[float]:
        """An array of finite numbers, of ``length`` if given."""
        value = self.get(obj, key, pointer, list, default)
        if value is default and default is not _MISSING:
            return value
        if length is not None and len(value) != length:
            raise self.error(f"{pointer}/{key}", f"must hold {length} numbers, not {len(value)}")
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)) or item != item \
                    or item in (float("inf"), float("-inf")):
                raise self.error(f"{pointer}/{key}/{i}", "must be a finite number")
        return [float(v) for v in value]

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
        count = len(self.array(array))
        if not 0 <= value < count:
            raise self.error(f"{pointer}/{key}", f"index {value} is out of range: there are {count} {array}")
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
