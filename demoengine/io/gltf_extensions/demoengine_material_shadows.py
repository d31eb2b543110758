"""DEMOENGINE_material_shadows: whether a material's draws cast shadows
(docs/scene-format.md)."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A material's ``cast_shadows``."""
    fields["cast_shadows"] = reader.doc.get(value, "castShadows", pointer, bool)


def write(writer, material) -> dict | None:
    """``castShadows`` where the material says (None: its surface decides)."""
    return None if material.cast_shadows is None else {"castShadows": material.cast_shadows}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_material_shadows", "material", read, write,
                                             doc="whether a material's draws cast shadows"))
