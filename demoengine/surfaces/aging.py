"""Time Machine's aging surfaces: materials whose layers are chosen per
texel by one declared input, ``age`` in years (driven by a timeline or the
command line), through reveal maps (when a texel changes) and velocity maps
(how fast), then lit once. Their shading code is in
``shaders/surfaces/aging_*.glsl`` on ``shaders/aging/``."""

from __future__ import annotations

from ..params import Param, TextureSlot
from .registry import register_surface
from .surface import Surface

#: The one animated input every aging surface shares.
AGE = Param("age", "float", 0.0, unit="years", range=(0.0, 200.0), doc="how old the surface is")

AGING_WOOD = register_surface(Surface(
    "aging_wood", "surfaces/aging_wood.glsl",
    doc="Time Machine's wood: a grain-coloured layer fading with the years (a velocity map) and cracks "
        "revealed over time (a reveal map) as a darkening and a bump; the layer chosen first, lit once.",
    params=(
        AGE,
        Param("color", "color3", (0.55, 0.36, 0.2), range=(0.0, 1.0), per_instance=True,
              doc="the new wood's albedo, linear RGB; multiplies the grain map"),
        Param("faded_color", "color3", (0.45, 0.43, 0.4), range=(0.0, 1.0),
              doc="the sun-bleached wood's albedo, over the grain's greyed pattern"),
        Param("fade_rate", "float", 0.03, unit="1/years", range=(0.0, 10.0),
              doc="how fast the wood fades, per year; multiplies the fade map"),
        Param("specular", "color3", (0.06, 0.05, 0.04), range=(0.0, 1.0), doc="the new wood's Ks"),
        Param("shininess", "float", 24.0, range=(1.0, 4096.0), doc="the new wood's Blinn-Phong exponent b"),
        Param("crack_darkening", "float", 0.7, range=(0.0, 1.0), doc="how much a crack darkens at its deepest"),
        Param("crack_bump", "float", 0.002, range=(0.0, 1.0),
              doc="a crack's depth in texture-coordinate units (its profile's 1), bending the normal"),
    ),
    textures=(TextureSlot("grain_map", "2d", "srgb", doc="rgb: the grain's colour"),
              TextureSlot("fade_map", "2d", "linear", doc="r: the fading's velocity (a share of fade_rate)"),
              TextureSlot("crack_map", "2d", "linear",
                          doc="r: a texel's crack reveal time over 60 years; g: the crack's depth profile")),
    base_color="color", base_color_map="grain_map",
))
