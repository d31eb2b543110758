"""The scene graph: plain data, no GL context needed.

Nodes carry transforms and what is drawn or lit there; the :class:`Scene`
keeps every world matrix in one array; meshes, materials, textures,
cameras, lights and animations are data the renderer reads.
"""

from .animation import Animation, AnimationSampler, Channel
from .camera import Camera
from .environment import Environment
from .light import Light, ShadowSettings
from .material import Material, Texture, TextureRef, TextureSampler
from .mesh import MODES, Mesh, Primitive, Skin
from .node import Node
from .scene import Scene
from .subdivision import SubdivisionSurface
from .timeline import Event, Timeline, Track
from .versioned import Versioned

__all__ = ["Animation", "AnimationSampler", "Camera", "Channel", "Environment", "Event", "Light", "MODES", "Material",
           "Mesh", "Node", "Primitive", "Scene", "ShadowSettings", "Skin", "SubdivisionSurface", "Texture", "TextureRef",
           "TextureSampler", "Timeline", "Track", "Versioned"]
