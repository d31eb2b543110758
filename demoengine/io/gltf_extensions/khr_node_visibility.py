"""KHR_node_visibility: a node (and its subtree) hidden."""

from __future__ import annotations

from .registry import node_flag_extension

EXTENSION = node_flag_extension("KHR_node_visibility", "visible", "visible", True,
                                doc="a node and its subtree hidden")
