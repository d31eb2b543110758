"""KHR_node_visibility: a node (and its subtree) hidden."""

from __future__ import annotations

from .registry import GltfExtension, register_extension


def read(reader, value: dict, pointer: str, fields: dict) -> None:
    """A node's ``visible``."""
    fields["visible"] = reader.doc.get(value, "visible", pointer, bool, True)


def write(writer, node) -> dict | None:
    """``visible: false`` for a hidden node (visible is the default)."""
    return None if node.visible else {"visible": False}


EXTENSION = register_extension(GltfExtension("KHR_node_visibility", "node", read, write,
                                             doc="a node and its subtree hidden"))
