"""glTF extensions as plug-ins: one module each, with its read and write
sides, registered with :mod:`.registry` when this package is imported.
The reader (io/gltf_read.py) and writer (io/gltf_write.py) run the
registered extensions of every object they read or write; a new
extension is a module here (or anywhere) that calls
:func:`register_extension`.
"""

from __future__ import annotations

from . import (demoengine_baked_occlusion, demoengine_light_mask, demoengine_light_shadows,  # noqa: F401
               demoengine_material_shadows, demoengine_node_shadows, demoengine_node_static,
               demoengine_physical_camera, demoengine_point_size, demoengine_skinning,
               demoengine_subdivision, demoengine_texture,
               ext_mesh_gpu_instancing, ext_meshopt_compression, ext_texture_webp, khr_draco_mesh_compression,
               khr_materials_unlit, khr_materials_variants, khr_mesh_quantization, khr_node_visibility,
               khr_texture_transform)
from .registry import (OBJECT_KINDS, GltfExtension, extension_image_types, kept_extensions, node_flag_extension,
                       read_extensions, register_extension, registered_extensions, supported_extensions,
                       write_extensions)

#: What each material extension the pbr surface's declaration holds adds to glTF's material.
PBR_EXTENSION_DOCS = {
    "KHR_materials_emissive_strength": "emission above 1",
    "KHR_materials_ior": "a dielectric's index of refraction",
    "KHR_materials_specular": "a dielectric's specular strength and F0 colour",
    "KHR_materials_clearcoat": "a clear coat over the material",
    "KHR_materials_sheen": "a fabric's sheen over the material",
    "KHR_materials_anisotropy": "a specular rougher along one direction",
    "KHR_materials_iridescence": "a thin film's interference colours",
    "KHR_materials_transmission": "light through a surface from what lies behind it (glass), in the renderer's "
                                  "transmission pass (render/pass_kinds.py)",
    "KHR_materials_volume": "the refraction and absorption of a transmitting surface's volume",
    "KHR_materials_dispersion": "a transmitting volume's colours refracted apart",
}


def _pbr_extensions() -> list[GltfExtension]:
    """The material extensions the pbr surface's parameters and texture slots are declared in (their glTF
    pointers run through extensions/<name>/), each handled by the declaration: read and written where it
    says, drawn by shaders/surfaces/pbr.glsl and what it includes."""
    from ...surfaces import PBR
    held: dict[str, list[str]] = {}
    for declared in (*PBR.params, *PBR.textures):
        if declared.gltf.startswith("extensions/"):
            held.setdefault(declared.gltf.split("/")[1], []).append(declared.name)
    return [GltfExtension(name, "material", doc=PBR_EXTENSION_DOCS[name],
                          handled_by=f"the pbr surface's declared {', '.join(names)} (surfaces/builtin.py; "
                                     "shaders/surfaces/pbr.glsl)") for name, names in held.items()]


# The extensions that are the reader's and writer's own structure, not a property of one object, and the
# pbr surface's material extensions.
for _extension in (*_pbr_extensions(),
        GltfExtension("KHR_lights_punctual", "root", handled_by="io/gltf_read.py (_check_lights, _light_index) and "
                      "gltf_write.py (light)", doc="directional, point and spot lights, in lux and candela"),
        GltfExtension("KHR_animation_pointer", "animation", handled_by="io/gltf_read.py (channels), "
                      "io/extensions.py (the pointer table)", doc="animated properties named by JSON pointer"),
        GltfExtension("DEMOENGINE_surface", "material", handled_by="io/gltf_read.py (_material) and gltf_write.py "
                      "(material)", doc="a material of another surface than glTF's"),
        GltfExtension("DEMOENGINE_timeline", "scene", handled_by="io/gltf_read.py (_timeline) and gltf_write.py "
                      "(timeline)", doc="a scene's tracks and events"),
        GltfExtension("DEMOENGINE_view", "scene", kept=True, handled_by="demos/saved.py, which builds the view "
                      "it describes", doc="a saved demo's view and post passes")):
    register_extension(_extension)

__all__ = ["GltfExtension", "OBJECT_KINDS", "extension_image_types", "kept_extensions", "node_flag_extension",
           "read_extensions", "register_extension",
           "registered_extensions", "supported_extensions", "write_extensions"]
