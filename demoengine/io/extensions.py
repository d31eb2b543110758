"""What reading and writing glTF warns with, and the property map behind
KHR_animation_pointer: which JSON pointer stands for which property of
which scene object, in both directions. The extensions the engine
understands are registered in io/gltf_extensions/."""

from __future__ import annotations

import re
import warnings

from ..surfaces import PBR

class AssetWarning(UserWarning):
    """Something in a file the engine keeps without understanding, cannot keep,
    or reads although it is not as the specification asks. ``pointer`` is the
    JSON pointer it concerns, when there is one."""

    def __init__(self, message: str, pointer: str | None = None):
        super().__init__(message)
        self.pointer = pointer


def warn(message: str, pointer: str | None = None) -> None:
    """Report something kept or dropped while reading or writing a file."""
    warnings.warn(AssetWarning(message, pointer), stacklevel=4)


# Animatable properties: the pointer below the object's index -> the scene
# path a channel binds. The pbr surface's parameters are where its
# declaration says glTF keeps them; other surfaces' are in DEMOENGINE_surface.
_MATERIAL_PATHS = {**{p.gltf: f"params/{p.name}" for p in PBR.params if p.gltf}, "alphaCutoff": "alpha_cutoff"}
_CAMERA_PATHS = {
    "perspective/yfov": "fov_y", "perspective/znear": "near", "perspective/zfar": "far",
    "perspective/aspectRatio": "aspect", "orthographic/xmag": "xmag", "orthographic/ymag": "ymag",
    "orthographic/znear": "near", "orthographic/zfar": "far",
    "extensions/DEMOENGINE_physical_camera/focusDistance": "focus_distance",
    "extensions/DEMOENGINE_physical_camera/fNumber": "f_number",
    "extensions/DEMOENGINE_physical_camera/focalLength": "focal_length",
}
_LIGHT_PATHS = {"color": "color", "intensity": "intensity", "range": "range",
                "spot/innerConeAngle": "inner_cone_angle", "spot/outerConeAngle": "outer_cone_angle"}
_NODE_PATHS = {"translation": "translation", "rotation": "rotation", "scale": "scale", "weights": "weights"}
_POINTER = re.compile(r"^/(nodes|materials|cameras|extensions/KHR_lights_punctual/lights)/(\d+)/(.+)$")
_SURFACE_PARAMETER = "extensions/DEMOENGINE_surface/parameters/"


def pointer_target(pointer: str) -> tuple[str, int, str] | None:
    """(collection, index, scene path) for a KHR_animation_pointer pointer the
    engine can animate, or None."""
    match = _POINTER.match(pointer)
    if not match:
        return None
    collection, index, rest = match.group(1), int(match.group(2)), match.group(3)
    collection = "lights" if collection.startswith("extensions") else collection
    if collection == "materials" and rest.startswith(_SURFACE_PARAMETER):
        return collection, index, "params/" + rest[len(_SURFACE_PARAMETER):]
    table = {"nodes": _NODE_PATHS, "materials": _MATERIAL_PATHS, "cameras": _CAMERA_PATHS,
             "lights": _LIGHT_PATHS}[collection]
    path = table.get(rest)
    return (collection, index, path) if path else None


def target_pointer(collection: str, index: int, path: str, *, pbr: bool = True, camera_kind: str = "perspective"
                   ) -> str | None:
    """The JSON pointer for a scene object's animated property, or None when glTF
    cannot name it. ``pbr`` says whether a material uses the glTF model (its
    parameters have glTF names) or another surface (DEMOENGINE_surface names)."""
    if collection == "materials" and path.startswith("params/") and not pbr:
        return f"/materials/{index}/{_SURFACE_PARAMETER}{path[len('params/'):]}"
    table = {"nodes": _NODE_PATHS, "materials": _MATERIAL_PATHS, "cameras": _CAMERA_PATHS,
             "lights": _LIGHT_PATHS}[collection]
    for pointer, scene_path in table.items():
        if scene_path == path and (collection != "cameras" or pointer.split("/")[0] in (camera_kind, "extensions")):
            prefix = "/extensions/KHR_lights_punctual/lights" if collection == "lights" else f"/{collection}"
            return f"{prefix}/{index}/{pointer}"
    return None
