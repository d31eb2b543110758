"""The renderer: views of scenes turned into draws through the gpu layer,
with culling, sorting, instancing, shadows and frame statistics."""

from .effects import (BLINN_PHONG, PBR, UNLIT, Effect, EffectParameter, EffectTexture, RenderWarning,
                      effect_names, get_effect, register_effect)
from .options import AmbientOptions, ShadowOptions
from .renderer import FrameStats, Renderer
from .view import View

__all__ = ["AmbientOptions", "BLINN_PHONG", "Effect", "EffectParameter", "EffectTexture", "FrameStats", "PBR",
           "RenderWarning", "Renderer", "ShadowOptions", "UNLIT", "View", "effect_names", "get_effect",
           "register_effect"]
