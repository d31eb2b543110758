"""The renderer: views of scenes turned into draws through the gpu layer.
A frame is prepared once (culling, lights, shadow maps) and passes run
over it; program variants per pass and per vertex feature; instanced
batches with per-instance parameters; the post-processing chain."""

from .frame import Frame, FrameStats, ScenePass
from .options import AmbientOptions, ShadowOptions
from .post import PostContext, PostPass
from .renderer import Renderer
from . import scattering, sheen  # register the skin and sheen tables  # noqa: F401
from .resources import RenderWarning
from .view import View

__all__ = ["AmbientOptions", "Frame", "FrameStats", "PostContext", "PostPass", "RenderWarning", "Renderer",
           "ScenePass", "ShadowOptions", "View"]
