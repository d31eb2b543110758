"""Converters from content tools' formats into the scene graph, behind the
``convert`` extra: OBJ, PLY, STL and OFF through trimesh; FBX, 3DS and DAE
through assimp (assimp-py). Names, texture coordinates, normals, vertex
colours, material names and colours are kept; a material is made only
where the file has one.

Polygons survive where the library hands them over: trimesh's OBJ and PLY
loaders give a mesh's faces untriangulated when every face has the same
number of sides, so an all-quad OBJ or PLY becomes a subdivision control
mesh (with a triangulated fallback). Mixed polygon meshes, and every OFF
file, arrive from trimesh already triangulated; assimp-py only imports
triangulated meshes, so FBX, 3DS and DAE polygons come in as triangles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import AssetError
from ..normalized import to_fractions
from ..scene import Material, Mesh, Node, Primitive, Scene, SubdivisionSurface, Texture, TextureRef
from .usd_read import USD_FORMATS

TRIMESH_FORMATS = (".obj", ".ply", ".stl", ".off")
ASSIMP_FORMATS = (".fbx", ".3ds", ".dae")
GLTF_FORMATS = (".gltf", ".glb")


def import_scene(path: str | Path) -> Scene:
    """Read any supported model file as a scene."""
    source = Path(path)
    suffix = source.suffix.lower()
    if not source.is_file():
        raise AssetError("the file does not exist", where=str(source))
    if suffix in GLTF_FORMATS or suffix in USD_FORMATS:
        from . import load
        return load(source)
    if suffix in TRIMESH_FORMATS:
        return _trimesh_scene(source)
    if suffix in ASSIMP_FORMATS:
        return _assimp_scene(source)
    raise AssetError(f"cannot convert {suffix or 'files without a suffix'}", where=str(source),
                     hint="supported: " + ", ".join(TRIMESH_FORMATS + ASSIMP_FORMATS + GLTF_FORMATS + USD_FORMATS))


def convert(source: str | Path, destination: str | Path) -> Path:
    """Convert a model file to .gltf, .glb or USD (the destination's suffix decides)."""
    from . import save
    return save(import_scene(source), destination)


def _require(module: str):
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise AssetError(f"converting this format needs the Python package {module!r}",
                         hint='install the convert extra: pip install "demoengine[convert]"') from None


def _primitive(name: str, vertices, faces, normals, texcoords, colors, material) -> Primitive:
    """A primitive from polygon faces (all with the same number of sides):
    triangles directly, larger polygons as a subdivision control mesh with a
    fan-triangulated fallback."""
    attributes = {"POSITION": np.ascontiguousarray(vertices, dtype=np.float32)}
    if normals is not None and len(normals) == len(vertices):
        attributes["NORMAL"] = np.ascontiguousarray(normals, dtype=np.float32)
    if texcoords is not None and len(texcoords) == len(vertices):
        attributes["TEXCOORD_0"] = np.ascontiguousarray(texcoords, dtype=np.float32)
    if colors is not None and len(colors) == len(vertices):
        attributes["COLOR_0"] = np.ascontiguousarray(colors)
    faces = np.asarray(faces, dtype=np.int64)
    if faces.ndim != 2 or faces.shape[1] < 3 or len(faces) == 0:
        raise AssetError(f"mesh {name!r} has no polygons")
    subdivision = None
    if faces.shape[1] > 3:
        subdivision = SubdivisionSurface(np.full(len(faces), faces.shape[1]), faces.reshape(-1))
        indices = subdivision.triangulate()
    else:
        indices = faces.astype(np.uint32).reshape(-1)
    return Primitive(attributes, indices.reshape(-1), material=material, name=name, subdivision=subdivision)


def _trimesh_material(visual, cache: dict) -> Material | None:
    """The file's material for a trimesh geometry; None when the file gave
    none (trimesh then makes a grey placeholder, which is not copied: it
    would draw models with UVs but no texture nearly black)."""
    from trimesh.visual.material import empty_material
    material = getattr(visual, "material", None)
    if material is None or hash(material) == hash(empty_material()):
        return None
    if id(material) in cache:
        return cache[id(material)]
    params, textures = {}, {}
    diffuse = getattr(material, "diffuse", None)
    if diffuse is None:
        diffuse = getattr(material, "baseColorFactor", None)
    if diffuse is not None:
        params["base_color"] = tuple(float(c) / 255.0 for c in np.asarray(diffuse).reshape(-1)[:4])
    image = getattr(material, "image", None) or getattr(material, "baseColorTexture", None)
    if image is not None:
        textures["base_color_map"] = TextureRef(Texture(np.asarray(image.convert("RGBA")), name="base_color"))
    params.update(metallic=0.0, roughness=0.8)
    converted = Material("pbr", params, textures, name=str(getattr(material, "name", "") or ""))
    cache[id(material)] = converted
    return converted


def _vertex_colors(geometry: dict, visual) -> np.ndarray | None:
    """Per-vertex colours as float fractions: trimesh's loaders put a PLY's and
    an OBJ's (``v x y z r g b``) beside the vertices, other paths in the visual."""
    colors = geometry.get("vertex_colors")
    if colors is None and getattr(visual, "kind", None) == "vertex":
        colors = visual.vertex_colors
    if colors is None:
        return None
    colors = np.asarray(colors)
    return to_fractions(colors) if colors.dtype.kind in "iu" else colors.astype(np.float32)


def _trimesh_scene(path: Path) -> Scene:
    _require("trimesh")
    from trimesh.exchange.load import mesh_loaders
    from trimesh.resolvers import FilePathResolver
    kind = path.suffix.lower()[1:]
    try:
        with open(path, "rb") as handle:
            loaded = mesh_loaders[kind](handle, file_type=kind, resolver=FilePathResolver(str(path)))
    except AssetError:
        raise
    except Exception as exc:  # trimesh raises what its parsers raise on a damaged file
        raise AssetError(f"trimesh could not read the file ({type(exc).__name__}: {exc})", where=str(path)) from None
    geometries = loaded.get("geometry") or {path.stem: loaded}
    scene, materials = Scene(name=path.stem), {}
    for name, geometry in geometries.items():
        visual = geometry.get("visual")
        uv = getattr(visual, "uv", None)
        texcoords = None if uv is None else np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])  # OBJ's v runs up
        colors = _vertex_colors(geometry, visual)
        primitive = _primitive(str(name), geometry["vertices"], geometry["faces"], geometry.get("vertex_normals"),
                               texcoords, colors, _trimesh_material(visual, materials))
        scene.add(Node(str(name), mesh=Mesh([primitive], name=str(name))))
    return scene


def _assimp_scene(path: Path) -> Scene:
    assimp = _require("assimp_py")
    flags = assimp.Process_Triangulate | assimp.Process_FlipUVs | assimp.Process_ValidateDataStructure
    try:
        imported = assimp.import_file(str(path), flags)
    except Exception as exc:  # assimp reports every failure as an exception of its own choosing
        raise AssetError(f"assimp could not read the file ({type(exc).__name__}: {exc})", where=str(path)) from None
    materials = [Material("pbr", {"base_color": (*[float(c) for c in m.get("COLOR_DIFFUSE", (0.8, 0.8, 0.8))][:3],
                                                  float(m.get("OPACITY", 1.0))),
                                  "metallic": 0.0, "roughness": 0.8},
                          name=str(m.get("NAME", ""))) for m in imported.materials]
    meshes = []
    for mesh in imported.meshes:
        count = mesh.num_vertices
        vertices = np.frombuffer(mesh.vertices, dtype=np.float32).reshape(count, 3)
        normals = None if mesh.normals is None else np.frombuffer(mesh.normals, dtype=np.float32).reshape(count, 3)
        texcoords = None
        if mesh.texcoords:
            components = mesh.num_uv_components[0]
            texcoords = np.frombuffer(mesh.texcoords[0], dtype=np.float32).reshape(count, -1)[:, :2] \
                if components >= 2 else None
        faces = np.frombuffer(mesh.indices, dtype=np.uint32).reshape(-1, 3)
        material = materials[mesh.material_index] if 0 <= mesh.material_index < len(materials) else None
        meshes.append(Mesh([_primitive(mesh.name, vertices, faces, normals, texcoords, None, material)],
                           name=mesh.name))
    scene = Scene(name=path.stem)

    def build(source) -> Node:
        node = Node(source.name or "", matrix=np.asarray(source.transformation, dtype=np.float64))
        indices = list(source.mesh_indices)
        if len(indices) == 1:
            node.mesh = meshes[indices[0]]
        else:  # a glTF node carries one mesh: several become children
            for index in indices:
                node.add(Node(meshes[index].name, mesh=meshes[index]))
        for child in source.children:
            node.add(build(child))
        return node
    scene.add(build(imported.root_node))
    return scene
