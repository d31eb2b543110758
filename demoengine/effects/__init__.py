"""The demos' techniques as reusable effects: post-processing passes (depth
of field, colour matrices) and, as the demos land, surface effects."""

from .color import ColorMatrix, ColorMatrixOptions, color_matrix
from .dof import TECHNIQUES, DepthOfField, DepthOfFieldOptions, coc_scale_bias, thin_lens_coc

#: The post effects by their ``effect`` name (timeline paths, scene files): each is made as
#: ``cls(device, cls.options_type(...))``.
EFFECTS = {cls.effect: cls for cls in (DepthOfField, ColorMatrix)}

__all__ = ["ColorMatrix", "ColorMatrixOptions", "DepthOfField", "DepthOfFieldOptions", "EFFECTS", "TECHNIQUES",
           "coc_scale_bias", "color_matrix", "thin_lens_coc"]
