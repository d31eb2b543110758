"""DEMOENGINE_node_shadows: a node whose meshes stay out of shadow maps
(docs/scene-format.md): a backdrop, a sky dome, a light's bulb."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A node's ``cast_shadows``."""
    fields["cast_shadows"] = reader.doc.get(value, "castShadows", pointer, bool, True)


def write(writer, node) -> dict | None:
    """``castShadows: false`` for a node kept out of shadow maps (casting is the default)."""
    return None if node.cast_shadows else {"castShadows": False}


EXTENSION = register_extension(GltfExtension("DEMOENGINE_node_shadows", "node", read, write,
                                             doc="a node's meshes kept out of shadow maps"))
