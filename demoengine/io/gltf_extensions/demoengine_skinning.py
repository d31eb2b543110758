"""DEMOENGINE_skinning: how a skin blends its joints (docs/scene-format.md),
where it is not glTF's linear blend: ``dual_quaternion``, UsdSkel's
``dualQuaternion`` method, which keeps a twisted or bent joint's volume."""

from __future__ import annotations

from ...geometry.deform import SKINNING_METHODS
from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A skin's ``method``."""
    method = reader.doc.get(value, "method", pointer, str)
    if method not in SKINNING_METHODS:
        raise reader.doc.error(f"{pointer}/method", f"{method!r} is not one of {SKINNING_METHODS}")
    fields["method"] = method


def write(writer, skin) -> dict | None:
    """``method`` where it is not glTF's linear blend."""
    return None if skin.method == "linear" else {"method": skin.method}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_skinning", "skin", read, write,
                                             doc="how a skin blends its joints (dual quaternions)"))
