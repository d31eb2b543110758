"""KHR_materials_unlit: a material drawn in its base colour (times its
texture and the vertex colours), without lighting: the engine's ``unlit``
surface. Written for unlit materials beside the base colour glTF viewers
show, so another viewer draws them unlit too."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A glTF material marked unlit becomes an ``unlit`` one of its base colour and base colour map (the
    rest of its pbr values are fallbacks for viewers without the extension)."""
    if fields["surface"] != "pbr":
        return  # a DEMOENGINE_surface material says what it is
    params, textures = fields["params"], fields["textures"]
    fields["surface"] = "unlit"
    fields["params"] = {"color": params["base_color"]} if "base_color" in params else {}
    fields["textures"] = {"color_map": textures["base_color_map"]} if "base_color_map" in textures else {}


def write(writer, material) -> dict | None:
    """An empty object on unlit materials (their colour is written as the base colour)."""
    return {} if material.surface == "unlit" else None


EXTENSION = register_extension(GltfExtension("KHR_materials_unlit", "material", read, write,
                                             doc="materials drawn in their colour, unlit"))
