"""DEMOENGINE_node_static: a node declared not to move (``Node.static``,
docs/scene-format.md), whose meshes the renderer merges from the first
frame (render/merging.py): a set, a city block, a forest."""

from __future__ import annotations

from .registry import node_flag_extension

EXTENSION = node_flag_extension("DEMOENGINE_node_static", "static", "static", False,
                                doc="a node declared not to move, merged from the first frame")
