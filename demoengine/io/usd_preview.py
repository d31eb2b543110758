"""The pbr surface's textures as UsdPreviewSurface holds them, both ways:
which inputs each slot feeds and through which UsdUVTexture output, the
texture's ``scale`` and ``bias`` that carry what glTF multiplies it by (the
base colour, metallic and roughness factors, the emissive colour, a normal
map's -1..1, the occlusion's strength), and KHR_texture_transform as a
UsdTransform2d: glTF's coordinates run down the image where USD's ``st``
runs up (v = 1 - t), so the transform is conjugated by that flip."""

from __future__ import annotations

import math

#: The pbr surface's texture slots as UsdPreviewSurface reads them: the inputs each feeds (with the
#: UsdUVTexture output each reads), and the texture's colour space.
PREVIEW_TEXTURES = {"base_color_map": ((("diffuseColor", "rgb"),), "sRGB"),
                    "metallic_roughness_map": ((("roughness", "g"), ("metallic", "b")), "raw"),
                    "normal_map": ((("normal", "rgb"),), "raw"),
                    "occlusion_map": ((("occlusion", "r"),), "raw"),
                    "emissive_map": ((("emissiveColor", "rgb"),), "sRGB")}
#: The texture coordinate primvar of each set (glTF's TEXCOORD_n).
TEXCOORD_PRIMVARS = ("st", "st1")


def texture_scale_bias(slot: str, params: dict) -> tuple[tuple, tuple]:
    """The UsdUVTexture scale and bias (RGBA) that give a pbr slot's texture as glTF uses it."""
    if slot == "base_color_map":
        return tuple(float(c) for c in params["base_color"]), (0.0,) * 4
    if slot == "metallic_roughness_map":
        return (1.0, float(params["roughness"]), float(params["metallic"]), 1.0), (0.0,) * 4
    if slot == "normal_map":  # UsdValidation allows only the -1..1 mapping: the scale goes as demoengine:
        return (2.0, 2.0, 2.0, 1.0), (-1.0, -1.0, -1.0, 0.0)
    if slot == "occlusion_map":
        strength = float(params["occlusion_strength"])  # 1 + strength (occlusion - 1)
        return (strength,) * 3 + (1.0,), (1.0 - strength,) * 3 + (0.0,)
    return (*(float(c) for c in params["emissive"]), 1.0), (0.0,) * 4  # the strength goes as demoengine:


def slot_params(slot: str, scale, bias, opacity: float) -> dict:
    """The pbr parameters a slot's texture scale and bias stand for (texture_scale_bias's inverse; the base
    colour's alpha is the shader's opacity, and a normal map without the -1..1 bias is at scale 1)."""
    scale = [float(c) for c in scale]
    if slot == "base_color_map":
        return {"base_color": (*scale[:3], float(opacity))}
    if slot == "metallic_roughness_map":
        return {"roughness": scale[1], "metallic": scale[2]}
    if slot == "normal_map":
        return {"normal_scale": scale[0] / 2.0 if float(bias[0]) < 0 else 1.0}
    if slot == "occlusion_map":
        return {"occlusion_strength": scale[0]}
    return {"emissive": tuple(scale[:3])}


def usd_transform(ref) -> tuple[float, tuple, tuple]:
    """A texture reference's KHR_texture_transform as a UsdTransform2d's rotation (degrees), scale and
    translation of ``st``."""
    c, s = math.cos(ref.rotation), math.sin(ref.rotation)
    sx, sy = (float(v) for v in ref.scale)
    return (math.degrees(ref.rotation), (sx, sy),
            (float(ref.offset[0]) + s * sy, 1.0 - float(ref.offset[1]) - c * sy))


def gltf_transform(rotation: float, scale, translation) -> dict:
    """A UsdTransform2d's rotation (degrees), scale and translation as a TextureRef's offset, rotation
    and scale (usd_transform's inverse)."""
    r = math.radians(float(rotation))
    sx, sy = (float(v) for v in scale)
    return {"rotation": r, "scale": (sx, sy),
            "offset": (float(translation[0]) - math.sin(r) * sy, 1.0 - float(translation[1]) - math.cos(r) * sy)}
