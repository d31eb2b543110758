"""DEMOENGINE_node_shadows: a node whose meshes stay out of shadow maps
(docs/scene-format.md): a backdrop, a sky dome, a light's bulb."""

from __future__ import annotations

from .registry import node_flag_extension

EXTENSION = node_flag_extension("DEMOENGINE_node_shadows", "cast_shadows", "castShadows", True,
                                doc="a node's meshes kept out of shadow maps")
