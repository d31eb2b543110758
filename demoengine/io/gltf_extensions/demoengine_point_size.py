"""DEMOENGINE_point_size: how wide a material's points primitives are drawn,
in pixels (docs/scene-format.md); glTF itself draws them 1 pixel wide."""

from __future__ import annotations

from ...scene.material import MATERIAL_PARAMS
from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A material's ``point_size``."""
    size = reader.doc.number(value, "size", pointer)
    declared = MATERIAL_PARAMS["point_size"]
    if not declared.range[0] <= size <= declared.range[1]:
        raise reader.doc.error(f"{pointer}/size", f"{size:g} px is not {declared.describe()}")
    fields["point_size"] = size


def write(writer, material) -> dict | None:
    """``size`` where it is not glTF's 1 pixel."""
    return None if material.point_size == 1.0 else {"size": material.point_size}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_point_size", "material", read, write,
                                             doc="the width in pixels points are drawn at"))
