"""Converters from content tools' formats into the scene graph, behind the
``convert`` extra: OBJ, PLY, STL and OFF through trimesh; FBX, 3DS and DAE
through assimp (assimp-py). Names, texture coordinates, normals, vertex
colours, material names and colours are kept; a material is made only
where the file has one. Vertex colours are decoded from sRGB, as Blender
and three.js read them (glTF's COLOR_0 is linear); meshes without normals
get smooth ones (area-weighted); a file of vertices alone becomes points;
a texture the file names but that cannot be read is warned about.
``ConvertOptions`` scales the model and turns a Z-up file to glTF's +Y up.

Polygons survive where the library hands them over: trimesh's OBJ and PLY
loaders give a mesh's faces untriangulated when every face has the same
number of sides, so an all-quad OBJ or PLY becomes a subdivision control
mesh (with a triangulated fallback). Mixed polygon meshes, and every OFF
file, arrive from trimesh already triangulated; assimp-py only imports
triangulated meshes, so FBX, 3DS and DAE polygons come in as triangles.
"""

from __future__ import annotations

import logging
import math
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..colorspace import srgb_decode
from ..errors import AssetError, ConfigError
from ..geometry.primitives import vertex_normals
from ..normalized import to_fractions
from ..scene import Material, Mesh, Node, Primitive, Scene, SubdivisionSurface, Texture, TextureRef
from .extensions import AssetWarning
from .formats import format_of
from .options import LoadOptions


def import_scene(path: str | Path, load: LoadOptions = LoadOptions()) -> Scene:
    """Read any file the engine reads or converts (io/formats.py's registry) as a scene: its default
    scene, or for a library of meshes one that shows them side by side."""
    source = Path(path)
    file_format = format_of(source, converting=True)
    if not source.is_file():
        raise AssetError("the file does not exist", where=str(source))
    asset = file_format.read(source, load)
    return asset.scene if asset.scenes else asset.library_scene()


@dataclass(frozen=True)
class ConvertOptions:
    """How a converted model is placed: ``scale`` (e.g. 0.01 for a file in
    centimetres) and ``up``, the file's up axis ("y", glTF's, or "z", as
    Blender, 3ds Max and many CAD tools write), both applied by one root node
    above the file's own."""

    scale: float = 1.0
    up: str = "y"

    def __post_init__(self):
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ConfigError(f"scale {self.scale} must be a positive finite number", hint="e.g. --scale 0.01")
        if self.up not in ("y", "z"):
            raise ConfigError(f"up axis {self.up!r} is not y or z")

    def matrix(self) -> np.ndarray | None:
        """The root's transform, or None when there is nothing to do."""
        if self.scale == 1.0 and self.up == "y":
            return None
        matrix = np.diag([self.scale, self.scale, self.scale, 1.0])
        if self.up == "z":  # +Z up becomes +Y up: a turn of -90 degrees about +X, (x, y, z) -> (x, z, -y)
            matrix = matrix @ np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], float)
        return matrix


def convert(source: str | Path, destination: str | Path, options: ConvertOptions = ConvertOptions(),
            load: LoadOptions = LoadOptions()) -> Path:
    """Convert a model file to .gltf, .glb or USD (the destination's suffix decides), placed by ``options``
    (read by ``load``: a trusted file may read outside its folder)."""
    from . import save
    scene = import_scene(source, load)
    matrix = options.matrix()
    if matrix is not None:
        root = Node(f"{Path(source).stem} (converted)", matrix=matrix)
        for node in list(scene.roots):
            scene.remove(node)
            root.add(node)
        scene.add(root)
    return save(scene, destination)


def _require(module: str):
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise AssetError(f"converting this format needs the Python package {module!r}",
                         hint='install the convert extra: pip install "demoengine[convert]"') from None


def _primitive(name: str, vertices, faces, normals, texcoords, colors, material, where: str = "") -> Primitive:
    """A primitive from polygon faces (all with the same number of sides):
    triangles directly, larger polygons as a subdivision control mesh with a
    fan-triangulated fallback, smooth normals where the file has none; no
    faces at all make points. ``colors`` are linear fractions."""
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
        raise AssetError(f"mesh {name!r} has vertices that are not finite (x, y, z) points", where=where or None)
    attributes = {"POSITION": np.ascontiguousarray(vertices, dtype=np.float32)}
    if texcoords is not None and len(texcoords) == len(vertices):
        attributes["TEXCOORD_0"] = np.ascontiguousarray(texcoords, dtype=np.float32)
    if colors is not None and len(colors) == len(vertices):
        attributes["COLOR_0"] = np.ascontiguousarray(colors, dtype=np.float32)
    faces = np.zeros((0, 3), np.int64) if faces is None else np.asarray(faces, dtype=np.int64)
    if len(faces) == 0:  # a point cloud: vertices alone
        return Primitive(attributes, mode="points", material=material, name=name)
    if faces.ndim != 2 or faces.shape[1] < 3 or faces.min() < 0 or faces.max() >= len(vertices):
        raise AssetError(f"mesh {name!r} has faces that are not polygons of its {len(vertices)} vertices",
                         where=where or None)
    subdivision = None
    if faces.shape[1] > 3:
        subdivision = SubdivisionSurface(np.full(len(faces), faces.shape[1]), faces.reshape(-1))
        indices = subdivision.triangulate()
    else:
        indices = faces.astype(np.uint32).reshape(-1)
    if normals is None or len(normals) != len(vertices):
        normals = vertex_normals(vertices, np.asarray(indices, np.int64).reshape(-1, 3))
    attributes["NORMAL"] = np.ascontiguousarray(normals, dtype=np.float32)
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
    fractions = to_fractions(colors) if colors.dtype.kind in "iu" else colors.astype(np.float32)
    linear = fractions.copy()
    linear[:, :3] = srgb_decode(np.clip(fractions[:, :3], 0.0, 1.0))  # files store sRGB; alpha is linear
    return linear


@contextmanager
def _unread_textures(path: Path):
    """Collect the texture files trimesh could not read while loading ``path`` (it logs them at debug
    level and goes on without them), and warn about each afterwards."""
    failures: list[str] = []

    class Collect(logging.Handler):
        def emit(self, record):
            if "image" in record.getMessage() and record.exc_info:
                failures.append(str(record.exc_info[1]))
    logger = logging.getLogger("trimesh")
    handler, level = Collect(logging.DEBUG), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.DEBUG)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)
    for failure in failures:
        warnings.warn(AssetWarning(f"{path}: a texture its material names could not be read ({failure}); the "
                                   "material is converted without it"), stacklevel=3)


def trimesh_scene(path: Path) -> Scene:
    """An OBJ, PLY, STL or OFF file read by trimesh, one node a geometry."""
    _require("trimesh")
    from trimesh.exchange.load import mesh_loaders
    from trimesh.resolvers import FilePathResolver
    kind = path.suffix.lower()[1:]
    try:
        with open(path, "rb") as handle, _unread_textures(path):
            loaded = mesh_loaders[kind](handle, file_type=kind, resolver=FilePathResolver(str(path)))
    except AssetError:
        raise
    except Exception as exc:  # trimesh raises what its parsers raise on a damaged file
        raise AssetError(f"trimesh could not read the file ({type(exc).__name__}: {exc})", where=str(path)) from None
    geometries = (loaded.get("geometry") or {path.stem: loaded}) if isinstance(loaded, dict) else {}
    scene, materials = Scene(name=path.stem), {}
    for name, geometry in geometries.items():
        if len(geometry.get("vertices", ())) == 0:
            continue
        visual = geometry.get("visual")
        uv = getattr(visual, "uv", None)
        texcoords = None if uv is None else np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])  # OBJ's v runs up
        colors = _vertex_colors(geometry, visual)
        primitive = _primitive(str(name), geometry["vertices"], geometry.get("faces"), geometry.get("vertex_normals"),
                               texcoords, colors, _trimesh_material(visual, materials), str(path))
        scene.add(Node(str(name), mesh=Mesh([primitive], name=str(name))))
    if not scene.roots:
        raise AssetError(f"the file holds no vertices trimesh could read as {kind.upper()}", where=str(path),
                         hint=f"is it a {kind.upper()} file? an empty or damaged one converts to nothing")
    return scene


def assimp_scene(path: Path) -> Scene:
    """An FBX, 3DS or DAE file read by assimp, triangulated."""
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
        meshes.append(Mesh([_primitive(mesh.name, vertices, faces, normals, texcoords, None, material, str(path))],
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
