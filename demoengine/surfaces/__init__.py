"""Surface shaders as declarations, with no GL context: each surface names
its GLSL shading code and declares its parameters, texture slots and
pipeline state once (:class:`Surface`); materials name a surface, and the
renderer, scene files, animation and the viewer all read its declaration.
"""

from .aging import AGING_CHROME, AGING_GLASS, AGING_PAINT, AGING_WOOD
from .builtin import BLINN_PHONG, PBR, UNLIT
from .eye import EYE
from .hair import HAIR
from .skin import SKIN_2003, SKIN_OGRE, SKIN_PREINTEGRATED
from .registry import find_surface, get_surface, register_surface, surface_names
from .surface import ALPHA_MODES, BLEND_MODES, CULL_MODES, Surface

__all__ = ["AGING_CHROME", "AGING_GLASS", "AGING_PAINT", "AGING_WOOD", "ALPHA_MODES", "BLEND_MODES", "BLINN_PHONG", "CULL_MODES", "EYE", "HAIR", "PBR", "SKIN_2003",
           "SKIN_OGRE", "SKIN_PREINTEGRATED", "Surface", "UNLIT", "find_surface", "get_surface", "register_surface",
           "surface_names"]
