"""The surfaces the engine ships: unlit, Blinn-Phong and glTF's
metallic-roughness model. Their shading code is in ``shaders/surfaces/``."""

from __future__ import annotations

import math

from ..params import Param, TextureSlot
from .registry import register_surface
from .surface import DISPLACEMENT_PARAMS, DISPLACEMENT_TEXTURE, Surface

UNLIT = register_surface(Surface(
    "unlit", "surfaces/unlit.glsl", lit=False, doc="A colour, optionally textured, not lit.",
    params=(Param("color", "color4", (1.0, 1.0, 1.0, 1.0), range=(0.0, 1e6), per_instance=True,
                  doc="linear RGBA; RGB may exceed 1 for emissive looks"),),
    textures=(TextureSlot("color_map", "2d", "srgb", doc="multiplies the colour"),),
    base_color="color", base_color_map="color_map",
))

BLINN_PHONG = register_surface(Surface(
    "blinn_phong", "surfaces/blinn_phong.glsl",
    doc="Lambert diffuse plus an energy-normalized Blinn-Phong highlight, with a tangent-space normal map.",
    params=(
        Param("diffuse", "color3", (0.8, 0.8, 0.8), range=(0.0, 1.0), per_instance=True,
              doc="diffuse albedo, linear RGB"),
        Param("specular", "color3", (0.04, 0.04, 0.04), range=(0.0, 1.0), doc="specular reflectance"),
        Param("shininess", "float", 32.0, range=(1.0, 4096.0), doc="Blinn-Phong exponent"),
        Param("opacity", "float", 1.0, range=(0.0, 1.0)),
        Param("normal_scale", "float", 1.0, range=(0.0, 10.0), doc="strength of the normal map"),
    ),
    textures=(TextureSlot("diffuse_map", "2d", "srgb", doc="multiplies diffuse and opacity"),
              TextureSlot("normal_map", "2d", "linear", doc="tangent-space normals")),
    base_color="diffuse", base_color_map="diffuse_map",
))

PBR = register_surface(Surface(
    "pbr", "surfaces/pbr.glsl",
    doc="glTF 2.0 metallic-roughness: GGX specular, Smith height-correlated visibility, Schlick Fresnel, "
        "Lambert diffuse; the energy single scattering loses given back (multiple scattering, Fdez-Aguera).",
    params=(
        Param("base_color", "color4", (1.0, 1.0, 1.0, 1.0), range=(0.0, 1.0), per_instance=True,
              gltf="pbrMetallicRoughness/baseColorFactor", doc="linear RGBA"),
        Param("metallic", "float", 1.0, range=(0.0, 1.0), gltf="pbrMetallicRoughness/metallicFactor"),
        Param("roughness", "float", 1.0, range=(0.0, 1.0), gltf="pbrMetallicRoughness/roughnessFactor",
              doc="perceptual roughness"),
        Param("emissive", "color3", (0.0, 0.0, 0.0), range=(0.0, 1.0), gltf="emissiveFactor",
              doc="emitted colour, linear RGB"),
        Param("emissive_strength", "float", 1.0, range=(0.0, 1e6),
              gltf="extensions/KHR_materials_emissive_strength/emissiveStrength",
              doc="KHR_materials_emissive_strength multiplier"),
        Param("normal_scale", "float", 1.0, range=(0.0, 10.0), gltf="normalTexture/scale"),
        Param("occlusion_strength", "float", 1.0, range=(0.0, 1.0), gltf="occlusionTexture/strength"),
        Param("ior", "float", 1.5, range=(0.0, 1e3), gltf="extensions/KHR_materials_ior/ior",
              doc="KHR_materials_ior: the dielectric's index of refraction, F0 = ((ior - 1) / (ior + 1))^2 "
                  "(0: F0 = 1, as specular-glossiness conversions ask)"),
        Param("specular", "float", 1.0, range=(0.0, 1.0), gltf="extensions/KHR_materials_specular/specularFactor",
              doc="KHR_materials_specular: the dielectric specular's strength (0: diffuse alone)"),
        Param("specular_color", "color3", (1.0, 1.0, 1.0), range=(0.0, 1e3),
              gltf="extensions/KHR_materials_specular/specularColorFactor",
              doc="KHR_materials_specular: the dielectric's F0 colour, times the F0 of its ior"),
        Param("clearcoat", "float", 0.0, range=(0.0, 1.0), gltf="extensions/KHR_materials_clearcoat/clearcoatFactor",
              feature="HAS_CLEARCOAT", doc="KHR_materials_clearcoat: a clear dielectric layer's strength"),
        Param("clearcoat_roughness", "float", 0.0, range=(0.0, 1.0),
              gltf="extensions/KHR_materials_clearcoat/clearcoatRoughnessFactor", doc="the clear coat's roughness"),
        Param("clearcoat_normal_scale", "float", 1.0, range=(0.0, 10.0),
              gltf="extensions/KHR_materials_clearcoat/clearcoatNormalTexture/scale"),
        Param("anisotropy_strength", "float", 0.0, range=(0.0, 1.0),
              gltf="extensions/KHR_materials_anisotropy/anisotropyStrength", feature="HAS_ANISOTROPY",
              doc="KHR_materials_anisotropy: how much rougher the specular is along the anisotropy's direction "
                  "than across it (brushed metal: highlights stretched across the brushing)"),
        Param("anisotropy_rotation", "float", 0.0, range=(-1e3, 1e3), unit="rad",
              gltf="extensions/KHR_materials_anisotropy/anisotropyRotation",
              doc="the anisotropy's direction, turned from the tangent towards the bitangent"),
        Param("sheen_color", "color3", (0.0, 0.0, 0.0), range=(0.0, 1.0),
              gltf="extensions/KHR_materials_sheen/sheenColorFactor", feature="HAS_SHEEN",
              doc="KHR_materials_sheen: the colour of a fabric's fuzz, a lobe towards grazing angles over the rest"),
        Param("sheen_roughness", "float", 0.0, range=(0.0, 1.0),
              gltf="extensions/KHR_materials_sheen/sheenRoughnessFactor",
              doc="the sheen's roughness (drawn from 0.07: the lobe narrower than that is not resolved)"),
        Param("transmission", "float", 0.0, range=(0.0, 1.0),
              gltf="extensions/KHR_materials_transmission/transmissionFactor", feature="HAS_TRANSMISSION",
              doc="KHR_materials_transmission: the share of the dielectric's diffuse light that passes through "
                  "it instead (glass), refracted from what is drawn behind it"),
        Param("dispersion", "float", 0.0, range=(0.0, 1e3), gltf="extensions/KHR_materials_dispersion/dispersion",
              feature="HAS_DISPERSION", doc="KHR_materials_dispersion: how far a transmitting volume spreads the "
                                            "colours it refracts, as 20 / its Abbe number (glass: 20/60 to 20/30)"),
        Param("thickness", "float", 0.0, range=(0.0, 1e6), unit="model units",
              gltf="extensions/KHR_materials_volume/thicknessFactor",
              doc="KHR_materials_volume: how far the light through it travels, in the mesh's own units "
                  "(0: a thin wall, which does not refract)"),
        Param("attenuation_distance", "float", math.inf, range=(0.0, math.inf), unit="world units",
              gltf="extensions/KHR_materials_volume/attenuationDistance",
              doc="KHR_materials_volume: the distance at which light through the volume is attenuation_color "
                  "(infinite: none is absorbed)"),
        Param("attenuation_color", "color3", (1.0, 1.0, 1.0), range=(0.0, 1.0),
              gltf="extensions/KHR_materials_volume/attenuationColor",
              doc="KHR_materials_volume: the colour white light becomes at attenuation_distance"),
        *DISPLACEMENT_PARAMS,
    ),
    textures=(TextureSlot("base_color_map", "2d", "srgb", gltf="pbrMetallicRoughness/baseColorTexture"),
              TextureSlot("metallic_roughness_map", "2d", "linear", gltf="pbrMetallicRoughness/metallicRoughnessTexture",
                          doc="G: roughness, B: metallic"),
              TextureSlot("normal_map", "2d", "linear", gltf="normalTexture"),
              TextureSlot("occlusion_map", "2d", "linear", gltf="occlusionTexture", doc="R: occlusion"),
              TextureSlot("emissive_map", "2d", "srgb", gltf="emissiveTexture"),
              TextureSlot("specular_map", "2d", "linear", gltf="extensions/KHR_materials_specular/specularTexture",
                          doc="A: multiplies specular"),
              TextureSlot("specular_color_map", "2d", "srgb",
                          gltf="extensions/KHR_materials_specular/specularColorTexture",
                          doc="RGB: multiplies specular_color"),
              TextureSlot("clearcoat_map", "2d", "linear", gltf="extensions/KHR_materials_clearcoat/clearcoatTexture",
                          doc="R: multiplies clearcoat"),
              TextureSlot("clearcoat_roughness_map", "2d", "linear",
                          gltf="extensions/KHR_materials_clearcoat/clearcoatRoughnessTexture",
                          doc="G: multiplies clearcoat_roughness"),
              TextureSlot("clearcoat_normal_map", "2d", "linear",
                          gltf="extensions/KHR_materials_clearcoat/clearcoatNormalTexture",
                          doc="the clear coat's own normal map (without one, the coat follows the geometry)"),
              TextureSlot("anisotropy_map", "2d", "linear",
                          gltf="extensions/KHR_materials_anisotropy/anisotropyTexture",
                          doc="RG: the direction in tangent space (0.5 + 0.5 xy), B: multiplies the strength"),
              TextureSlot("sheen_color_map", "2d", "srgb", gltf="extensions/KHR_materials_sheen/sheenColorTexture",
                          doc="RGB: multiplies sheen_color"),
              TextureSlot("sheen_roughness_map", "2d", "linear",
                          gltf="extensions/KHR_materials_sheen/sheenRoughnessTexture", doc="A: multiplies sheen_roughness"),
              TextureSlot("transmission_map", "2d", "linear",
                          gltf="extensions/KHR_materials_transmission/transmissionTexture",
                          doc="R: multiplies transmission"),
              TextureSlot("thickness_map", "2d", "linear", gltf="extensions/KHR_materials_volume/thicknessTexture",
                          doc="G: multiplies thickness"),
              DISPLACEMENT_TEXTURE),
    base_color="base_color", base_color_map="base_color_map",
))
