"""DEMOENGINE_baked_occlusion: how a primitive's _OCCLUSION attribute was
baked (method, rays or directions, reach), so a later bake or a reader
knows what it has (docs/scene-format.md)."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A Primitive's ``baked_occlusion``, which needs the attribute it describes."""
    if "_OCCLUSION" not in fields.get("attributes", {}):
        raise reader.doc.error(pointer, "baked occlusion needs the primitive's _OCCLUSION attribute")
    fields["baked_occlusion"] = dict(value)


def write(writer, primitive) -> dict | None:
    """How the primitive's occlusion was baked, where it was."""
    return None if primitive.baked_occlusion is None else dict(primitive.baked_occlusion)


EXTENSION = register_extension(GltfExtension("DEMOENGINE_baked_occlusion", "primitive", read, write,
                                             doc="how a primitive's _OCCLUSION was baked"))
