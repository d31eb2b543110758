"""Strand hair's surface: Kajiya-Kay, or Marschner's two lobes shifted as
Scheuermann shifts them, on camera-facing ribbons, drawn in the
order-independent pass when blended. Its shading code is
``shaders/surfaces/hair.glsl``; the strands come from ``geometry/hair.py``."""

from __future__ import annotations

from ..params import Param
from .registry import register_surface
from .surface import Surface

HAIR = register_surface(Surface(
    "hair", "surfaces/hair.glsl", cull="none", order_independent=True,
    doc="Strands on camera-facing ribbons: Kajiya-Kay diffuse and highlight, or Marschner's R and TRT lobes "
        "shifted along the strand; coverage fading to the tip; shadows of a declared density.",
    params=(
        Param("root_color", "color3", (0.09, 0.05, 0.03), range=(0.0, 1.0), per_instance=True,
              doc="albedo at the root, linear RGB"),
        Param("tip_color", "color3", (0.25, 0.16, 0.09), range=(0.0, 1.0), doc="albedo at the tip"),
        Param("shading", "enum", "kajiya_kay", choices=("kajiya_kay", "marschner"), animatable=False,
              doc="one Kajiya-Kay highlight, or Marschner's two shifted lobes"),
        Param("specular_color", "color3", (0.3, 0.28, 0.26), range=(0.0, 10.0),
              doc="the highlight's colour (Marschner's R lobe: the light reflected off the cuticle)"),
        Param("specular_exponent", "float", 80.0, range=(1.0, 4096.0), doc="sharpness of the highlight"),
        Param("primary_shift", "float", -0.1, range=(-1.0, 1.0),
              doc="Marschner: the R lobe's tilt of the strand along its normal (towards the root when negative)"),
        Param("secondary_shift", "float", 0.15, range=(-1.0, 1.0), doc="Marschner: the TRT lobe's tilt"),
        Param("secondary_exponent", "float", 20.0, range=(1.0, 4096.0), doc="Marschner: the TRT lobe's sharpness"),
        Param("secondary_strength", "float", 0.5, range=(0.0, 10.0),
              doc="Marschner: the TRT lobe's strength, tinted by the hair's colour"),
        Param("opacity", "float", 0.7, range=(0.0, 1.0), doc="coverage at the middle of a strand's root"),
        Param("tip_fade", "float", 0.6, range=(0.0, 1.0), doc="how much of the coverage is gone at the tip"),
        Param("shadow_density", "float", 0.6, range=(0.0, 1.0),
              doc="the fraction of shadow-map texels a strand covers: how dark hair's shadow is"),
    ),
    base_color="root_color",
))
