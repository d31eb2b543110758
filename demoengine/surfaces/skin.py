"""The demos' skins: Dawn's 2003 shader as the GeForce FX talk wrote it
(cube-map lighting, blood mixed in by view-angle terms) and, beside it,
pre-integrated subsurface scattering (Penner and Borshukov 2011), so a demo
can switch between the hack and a physically based skin; and the Ogre's
(colour, Blinn bump, specular and shadow maps, per-vertex occlusion). Their
shading code is in ``shaders/surfaces/skin_2003.glsl``,
``skin_preintegrated.glsl`` and ``skin_ogre.glsl``."""

from __future__ import annotations

from ..params import Param, TextureSlot
from .registry import register_surface
from .surface import DISPLACEMENT_PARAMS, DISPLACEMENT_TEXTURE, Surface

_OCCLUSION = Param("occlusion_strength", "float", 1.0, range=(0.0, 1.0),
                   doc="how much the vertices' baked _OCCLUSION darkens the environment's light")

SKIN_2003 = register_surface(Surface(
    "skin_2003", "surfaces/skin_2003.glsl",
    doc="The Dawn demo's skin: irradiance, specular and hilight cubes, blood colour mixed in by "
        "dot(transmission, (V.N, 1-V.N, (V.N)^k, (1-V.N)^k)), per-vertex occlusion.",
    params=(
        Param("color", "color3", (0.62, 0.43, 0.34), range=(0.0, 1.0), per_instance=True,
              doc="skin colour, linear RGB; multiplies the colour map"),
        Param("blood_color", "color3", (0.55, 0.07, 0.05), range=(0.0, 1.0),
              doc="colour of the blood seen through the skin; multiplies the blood colour map"),
        Param("blood_transmission", "vec4", (0.0, 0.25, 0.0, 0.45), range=(0.0, 4.0),
              doc="weights of the terms (V.N, 1-V.N, (V.N)^k, (1-V.N)^k) in the blood amount; "
                  "multiply the blood transmission map"),
        Param("blood_power", "float", 3.0, range=(0.0, 64.0), doc="k, the power of the third and fourth terms"),
        Param("front_specular", "float", 0.06, range=(0.0, 1.0),
              doc="specular colour facing the eye; multiplies the colour map's alpha"),
        Param("side_specular", "float", 0.2, range=(0.0, 1.0),
              doc="specular colour at the side; multiplies the bump map's alpha"),
        Param("specular_terms", "vec4", (0.0, 0.0, 1.0, 0.0), range=(0.0, 4.0),
              doc="weights of the four terms in the front-to-side specular blend (the seed used the third)"),
        Param("specular_roughness", "float", 0.35, range=(0.0, 1.0),
              doc="which level of the prefiltered specular cube is read (and the punctual lights' GGX lobe)"),
        Param("pass_through", "float", 0.15, range=(0.0, 16.0),
              doc="strength of the hilight cube's light passing through the skin along the eye ray"),
        Param("bump_scale", "float", 1.0, range=(0.0, 10.0), doc="strength of the bump map"),
        Param("normalization_cube", "bool", True,
              doc="normalize the eye vector with the seed's normalization cube (an environment's) "
                  "rather than arithmetic"),
        _OCCLUSION,
    ),
    textures=(TextureSlot("color_map", "2d", "srgb", doc="rgb: colour, a: front specular"),
              TextureSlot("bump_map", "2d", "linear", doc="rgb: tangent-space normal, a: side specular"),
              TextureSlot("blood_color_map", "2d", "srgb", doc="rgb: blood colour"),
              TextureSlot("blood_transmission_map", "2d", "linear",
                          doc="rgba: blood pass-through by V.N, 1-V.N, (V.N)^k, (1-V.N)^k")),
    base_color="color", base_color_map="color_map",
))

SKIN_PREINTEGRATED = register_surface(Surface(
    "skin_preintegrated", "surfaces/skin_preintegrated.glsl",
    doc="Pre-integrated subsurface scattering (Penner and Borshukov 2011): skin's diffusion profile "
        "integrated over the surface's curvature for lights (a table by n.l and curvature) and for the "
        "environment (its SH bands scaled); GGX specular.",
    params=(
        Param("color", "color3", (0.62, 0.43, 0.34), range=(0.0, 1.0), per_instance=True,
              doc="diffuse albedo, linear RGB; multiplies the colour map"),
        Param("roughness", "float", 0.45, range=(0.0, 1.0), doc="perceptual roughness of the skin's oily layer"),
        Param("specular", "float", 0.028, range=(0.0, 1.0), doc="reflectance at normal incidence (0.028: index 1.4)"),
        Param("normal_scale", "float", 1.0, range=(0.0, 10.0), doc="strength of the normal map"),
        Param("normal_blur", "color3", (0.9, 0.55, 0.3), range=(0.0, 1.0),
              doc="per colour channel, how far the diffuse normal leans from the map's to the geometric one "
                  "(red scatters furthest)"),
        Param("millimetres_per_unit", "float", 1000.0, unit="mm", range=(1e-6, 1e9),
              doc="the scene's length unit in millimetres (the profile is measured in mm)"),
        Param("curvature_scale", "float", 1.0, range=(0.0, 100.0),
              doc="multiplies the curvature: 0 is a flat surface's Lambert, above 1 more translucent"),
        _OCCLUSION,
    ),
    textures=(TextureSlot("color_map", "2d", "srgb", doc="rgb: albedo"),
              TextureSlot("normal_map", "2d", "linear", doc="tangent-space normals")),
    base_color="color", base_color_map="color_map",
))

SKIN_OGRE = register_surface(Surface(
    "skin_ogre", "surfaces/skin_ogre.glsl",
    doc="The Ogre demo's skin: colour, Blinn bump (the normal moved along tangent and binormal by the bump's x "
        "and y), specular map, Lambert plus normalized Blinn-Phong with shadows, per-vertex occlusion.",
    params=(
        Param("color", "color3", (0.45, 0.5, 0.32), range=(0.0, 1.0), per_instance=True,
              doc="diffuse albedo, linear RGB; multiplies the colour map"),
        Param("specular", "color3", (0.08, 0.08, 0.07), range=(0.0, 1.0),
              doc="specular reflectance; multiplies the specular map"),
        Param("shininess", "float", 24.0, range=(1.0, 4096.0), doc="Blinn-Phong exponent"),
        Param("bump_scale", "float", 1.0, range=(0.0, 10.0), doc="how far the bump map moves the normal"),
        *DISPLACEMENT_PARAMS,
    ),
    textures=(TextureSlot("color_map", "2d", "srgb", doc="rgb: albedo"),
              TextureSlot("bump_map", "2d", "linear", doc="rg: the bump's x and y along tangent and binormal, "
                                                          "encoded 0.5 + 0.5 x"),
              TextureSlot("specular_map", "2d", "linear", doc="rgb: multiplies the specular reflectance"),
              DISPLACEMENT_TEXTURE),
    base_color="color", base_color_map="color_map",
))
