"""glTF extensions as plug-ins: one module each, with its read and write
sides, registered with :mod:`.registry` when this package is imported.
The reader (io/gltf_read.py) and writer (io/gltf_write.py) run the
registered extensions of every object they read or write; a new
extension is a module here (or anywhere) that calls
:func:`register_extension`.
"""

from __future__ import annotations

from . import (demoengine_baked_occlusion, demoengine_light_mask, demoengine_light_shadows,  # noqa: F401
               demoengine_material_shadows, demoengine_physical_camera, demoengine_point_size, demoengine_subdivision,
               demoengine_texture,
               ext_mesh_gpu_instancing, ext_meshopt_compression, ext_texture_webp, khr_draco_mesh_compression,
               khr_materials_unlit, khr_materials_variants, khr_mesh_quantization, khr_node_visibility,
               khr_texture_transform)
from .registry import (OBJECT_KINDS, GltfExtension, extension_image_types, kept_extensions, read_extensions,
                       register_extension, registered_extensions, supported_extensions, write_extensions)

# The extensions that are the reader's and writer's own structure, not a property of one object.
for _extension in (
        GltfExtension("KHR_lights_punctual", "root", handled_by="io/gltf_read.py (_check_lights, _light_index) and "
                      "gltf_write.py (light)", doc="directional, point and spot lights, in lux and candela"),
        GltfExtension("KHR_animation_pointer", "animation", handled_by="io/gltf_read.py (channels), "
                      "io/extensions.py (the pointer table)", doc="animated properties named by JSON pointer"),
        GltfExtension("KHR_materials_emissive_strength", "material", handled_by="the pbr surface's declared "
                      "parameter emissive_strength (surfaces/builtin.py), read and written where it says",
                      doc="emission above 1"),
        GltfExtension("KHR_materials_ior", "material", handled_by="the pbr surface's declared parameter ior "
                      "(surfaces/builtin.py; shaders/surfaces/pbr.glsl)", doc="a dielectric's index of refraction"),
        GltfExtension("KHR_materials_specular", "material", handled_by="the pbr surface's declared parameters "
                      "specular and specular_color and slots specular_map, specular_color_map (surfaces/builtin.py; "
                      "shaders/surfaces/pbr.glsl)", doc="a dielectric's specular strength and F0 colour"),
        GltfExtension("KHR_materials_clearcoat", "material", handled_by="the pbr surface's declared parameters "
                      "clearcoat, clearcoat_roughness, clearcoat_normal_scale and slots clearcoat_map, "
                      "clearcoat_roughness_map, clearcoat_normal_map (surfaces/builtin.py; shaders/surfaces/pbr.glsl)",
                      doc="a clear coat over the material"),
        GltfExtension("KHR_materials_transmission", "material", handled_by="the pbr surface's declared parameter "
                      "transmission and slot transmission_map (surfaces/builtin.py), drawn in the renderer's "
                      "transmission pass (render/pass_kinds.py; shaders/render/transmission.glsl)",
                      doc="light through a surface from what lies behind it (glass)"),
        GltfExtension("KHR_materials_volume", "material", handled_by="the pbr surface's declared parameters "
                      "thickness, attenuation_distance, attenuation_color and slot thickness_map "
                      "(surfaces/builtin.py; shaders/render/transmission.glsl)",
                      doc="the refraction and absorption of a transmitting surface's volume"),
        GltfExtension("KHR_materials_dispersion", "material", handled_by="the pbr surface's declared parameter "
                      "dispersion (surfaces/builtin.py; shaders/render/transmission.glsl)",
                      doc="a transmitting volume's colours refracted apart"),
        GltfExtension("KHR_materials_sheen", "material", handled_by="the pbr surface's declared parameters "
                      "sheen_color, sheen_roughness and slots sheen_color_map, sheen_roughness_map "
                      "(surfaces/builtin.py; shaders/lib/sheen.glsl, render/sheen.py)",
                      doc="a fabric's sheen over the material"),
        GltfExtension("KHR_materials_anisotropy", "material", handled_by="the pbr surface's declared parameters "
                      "anisotropy_strength, anisotropy_rotation and slot anisotropy_map (surfaces/builtin.py; "
                      "shaders/lib/anisotropy.glsl)", doc="a specular rougher along one direction"),
        GltfExtension("KHR_materials_iridescence", "material", handled_by="the pbr surface's declared parameters "
                      "iridescence, iridescence_ior, iridescence_thickness_minimum and _maximum and slots "
                      "iridescence_map, iridescence_thickness_map (surfaces/builtin.py; shaders/lib/iridescence.glsl)",
                      doc="a thin film's interference colours"),
        GltfExtension("DEMOENGINE_surface", "material", handled_by="io/gltf_read.py (_material) and gltf_write.py "
                      "(material)", doc="a material of another surface than glTF's"),
        GltfExtension("DEMOENGINE_timeline", "scene", handled_by="io/gltf_read.py (_timeline) and gltf_write.py "
                      "(timeline)", doc="a scene's tracks and events"),
        GltfExtension("DEMOENGINE_view", "scene", kept=True, handled_by="demos/saved.py, which builds the view "
                      "it describes", doc="a saved demo's view and post passes")):
    register_extension(_extension)

__all__ = ["GltfExtension", "OBJECT_KINDS", "extension_image_types", "kept_extensions", "read_extensions", "register_extension",
           "registered_extensions", "supported_extensions", "write_extensions"]
