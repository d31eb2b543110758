"""DEMOENGINE_light_mask: an image a spot light projects (a gobo), and the
colour space of its texels (docs/scene-format.md)."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A Light's ``mask``: a texture reference in the colour space the extension names."""
    doc = reader.doc
    space = doc.get(value, "colorSpace", pointer, str, "srgb")
    if space not in ("srgb", "linear"):
        raise doc.error(f"{pointer}/colorSpace", f"is {space!r}, not 'srgb' or 'linear'")
    fields["mask"] = reader.texture_ref(doc.get(value, "texture", pointer, dict), f"{pointer}/texture", space)


def write(writer, light) -> dict | None:
    """The mask's texture reference and colour space."""
    if light.mask is None:
        return None
    return {"texture": writer.texture_info(light.mask), "colorSpace": light.mask.texture.colorspace}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_light_mask", "light", read, write,
                                             doc="an image a spot light projects"))
