"""KHR_texture_transform: a texture reference's offset, rotation and scale
of its texture coordinates, and the set it reads in place of texCoord."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """The transform into a TextureRef's fields (offset, rotation, scale; texcoord where it overrides)."""
    doc = reader.doc
    fields["offset"] = tuple(doc.numbers(value, "offset", pointer, 2, [0.0, 0.0]))
    fields["rotation"] = doc.number(value, "rotation", pointer, 0.0)
    fields["scale"] = tuple(doc.numbers(value, "scale", pointer, 2, [1.0, 1.0]))
    fields["texcoord"] = doc.integer(value, "texCoord", pointer, fields.get("texcoord", 0), maximum=7)


def write(writer, ref) -> dict | None:
    """A TextureRef's transform, where it is not the identity."""
    if ref.offset == (0.0, 0.0) and ref.rotation == 0.0 and ref.scale == (1.0, 1.0):
        return None
    return {"offset": [float(v) for v in ref.offset], "rotation": float(ref.rotation),
            "scale": [float(v) for v in ref.scale]}


EXTENSION = register_extension(GltfExtension("KHR_texture_transform", "textureInfo", read, write,
                                             doc="texture coordinate offset, rotation and scale"))
