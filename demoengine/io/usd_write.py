"""The scene graph written as USD through Pixar's library (the ``usd``
extra): a stage in metres, +Y up; a node as an Xform prim (its local matrix
as one ``xformOp:transform``), each primitive of its mesh a Mesh prim under
it (triangles with ``subdivisionScheme = none``, or a subdivision surface's
control mesh as ``catmullClark`` with its creases, corners and boundary
rule), with normals, ``st`` (v up, as USD has it) and ``displayColor`` as
vertex primvars; materials as UsdPreviewSurface (the PBR surface's factors
and base colour texture, written as PNG beside the file), and every other
surface as a UsdPreviewSurface fallback of its base colour plus its
parameters under ``demoengine:``, which ``usd_read`` reads back; cameras as
UsdGeomCamera with their lens; lights as UsdLux distant and sphere lights
(a spot's cone through ShapingAPI). The file is written atomically."""

from __future__ import annotations

import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from ..errors import AssetError, OutputError
from ..output import check_destination, write_image
from ..scene import Scene
from ..surfaces import get_surface
from .asset import Asset
from .usd_read import USD_FORMATS, pxr


def write_usd(content: Scene | Asset, path: str | Path) -> Path:
    """Write a scene (an asset's default scene) as .usda, .usdc, .usd or .usdz at ``path``."""
    Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade = pxr()
    destination = Path(path)
    suffix = destination.suffix.lower()
    if suffix not in USD_FORMATS:
        raise AssetError(f"cannot tell USD from the suffix {destination.suffix!r}", where=str(destination),
                         hint="use " + ", ".join(USD_FORMATS))
    folder = check_destination(destination)
    scene = content.scene if isinstance(content, Asset) else content
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    with tempfile.TemporaryDirectory(dir=folder, prefix=f".{destination.name}.") as scratch:
        # Textures go beside the file, or into the package: where the layer's relative paths lead.
        writer = _Writer(stage, Path(scratch) if suffix == ".usdz" else folder, destination.stem)
        root = UsdGeom.Xform.Define(stage, "/" + _identifier(scene.name or destination.stem)).GetPrim()
        stage.SetDefaultPrim(root)
        for node in scene.roots:
            writer.node(node, root.GetPath())
        written = Path(scratch) / ("scene.usdc" if suffix == ".usdz" else f"scene{suffix}")
        if not stage.GetRootLayer().Export(str(written)):
            raise OutputError("USD could not write the stage", where=str(destination))
        if suffix == ".usdz":
            from pxr import UsdUtils
            package = Path(scratch) / "scene.usdz"
            if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(written)), str(package)):
                raise OutputError("USD could not package the stage", where=str(destination))
            written = package
        os.replace(written, destination)
    return destination


def _identifier(name: str) -> str:
    """A name as a USD prim name: letters, digits and underscores, not starting with a digit."""
    clean = re.sub(r"[^A-Za-z0-9_]", "_", name) or "node"
    return clean if not clean[0].isdigit() else f"_{clean}"


class _Writer:
    def __init__(self, stage, texture_root: Path, stem: str):
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, self.UsdLux, self.UsdShade = pxr()
        self.stage, self.texture_root, self.stem = stage, texture_root, stem
        self.materials: dict[int, object] = {}
        self.images: dict[int, str] = {}

    def _child_path(self, parent, name: str):
        """A path for a new child of ``parent`` named after ``name``, unique among its siblings."""
        base = _identifier(name)
        candidate, k = parent.AppendChild(base), 1
        while self.stage.GetPrimAtPath(candidate):
            candidate, k = parent.AppendChild(f"{base}_{k}"), k + 1
        return candidate

    def node(self, node, parent) -> None:
        """``node`` and everything below it (without recursion)."""
        stack = [(node, parent)]
        while stack:
            current, holder = stack.pop()
            path = self._child_path(holder, current.name or "node")
            xform = self.UsdGeom.Xform.Define(self.stage, path)
            xform.AddTransformOp().Set(self.Gf.Matrix4d(np.asarray(current.local_matrix(), np.float64).T.tolist()))
            if current.mesh is not None:
                for k, primitive in enumerate(current.mesh.primitives):
                    self.primitive(primitive, path, primitive.name or f"{current.name or 'mesh'}_{k}")
            if current.camera is not None:
                self.camera(current.camera, path)
            if current.light is not None:
                self.light(current.light, path)
            stack.extend((child, path) for child in reversed(current.children))

    # -- meshes ---------------------------------------------------------------------------------
    def primitive(self, primitive, parent, name: str) -> None:
        if primitive.mode != "triangles":
            raise AssetError(f"primitive {name!r} draws {primitive.mode}; USD meshes are faces",
                             hint="write triangles (points and lines have no Mesh equivalent here)")
        UsdGeom = self.UsdGeom
        mesh = UsdGeom.Mesh.Define(self.stage, self._child_path(parent, name))
        positions = np.asarray(primitive.attributes["POSITION"], np.float64)
        mesh.CreatePointsAttr(positions.tolist())
        surface = primitive.subdivision
        if surface is None:
            triangles = primitive.indices if primitive.indices is not None else np.arange(len(positions))
            triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
            mesh.CreateFaceVertexCountsAttr(np.full(len(triangles), 3).tolist())
            mesh.CreateFaceVertexIndicesAttr(triangles.reshape(-1).tolist())
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        else:
            mesh.CreateFaceVertexCountsAttr(surface.face_counts.astype(np.int64).tolist())
            mesh.CreateFaceVertexIndicesAttr(surface.face_indices.astype(np.int64).tolist())
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.catmullClark)
            mesh.CreateInterpolateBoundaryAttr({"edge_only": "edgeOnly", "edge_and_corner": "edgeAndCorner"}
                                               [surface.boundary])
            if len(surface.edge_creases):
                mesh.CreateCreaseIndicesAttr(surface.edge_creases.astype(np.int64).reshape(-1).tolist())
                mesh.CreateCreaseLengthsAttr(np.full(len(surface.edge_creases), 2).tolist())
                mesh.CreateCreaseSharpnessesAttr(surface.edge_sharpness.astype(np.float64).tolist())
            if len(surface.vertex_creases):
                mesh.CreateCornerIndicesAttr(surface.vertex_creases.astype(np.int64).tolist())
                mesh.CreateCornerSharpnessesAttr(surface.vertex_sharpness.astype(np.float64).tolist())
        api = UsdGeom.PrimvarsAPI(mesh.GetPrim())
        Sdf = self.Sdf
        if "NORMAL" in primitive.attributes:
            mesh.CreateNormalsAttr(np.asarray(primitive.attributes["NORMAL"], np.float64).tolist())
            mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        if "TEXCOORD_0" in primitive.attributes:
            uv = np.asarray(primitive.attributes["TEXCOORD_0"], np.float64)[:, :2].copy()
            uv[:, 1] = 1.0 - uv[:, 1]  # USD's st has v up
            api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex).Set(uv.tolist())
        if "COLOR_0" in primitive.attributes:
            color = np.asarray(primitive.attributes["COLOR_0"], np.float64)
            api.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray,
                              UsdGeom.Tokens.vertex).Set(color[:, :3].tolist())
        if primitive.material is not None:
            self.UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(self.material(primitive.material))

    # -- materials ------------------------------------------------------------------------------
    def material(self, material):
        held = self.materials.get(id(material))
        if held is not None:
            return held
        UsdShade, Sdf = self.UsdShade, self.Sdf
        scope = self.Sdf.Path(f"/{self.stage.GetDefaultPrim().GetName()}/Materials")
        if not self.stage.GetPrimAtPath(scope):
            self.UsdGeom.Scope.Define(self.stage, scope)
        made = UsdShade.Material.Define(self.stage, self._child_path(scope, material.name or "material"))
        shader = UsdShade.Shader.Define(self.stage, made.GetPath().AppendChild("surface"))
        shader.CreateIdAttr("UsdPreviewSurface")
        made.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        surface = get_surface(material.surface)
        params = {p.name: material.params.get(p.name, p.default) for p in surface.params}
        color_name = "base_color" if material.surface == "pbr" else surface.base_color
        color = params.get(color_name, (0.8, 0.8, 0.8)) if color_name else (0.8, 0.8, 0.8)
        color = tuple(float(c) for c in color)
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(self.Gf.Vec3f(*color[:3]))
        if material.surface == "pbr":
            shader.CreateInput("opacity", Sdf.ValueTypeNames.Float).Set(float(color[3]) if len(color) > 3 else 1.0)
            shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(float(params["metallic"]))
            shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(float(params["roughness"]))
            shader.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(
                self.Gf.Vec3f(*(float(c) for c in params["emissive"])))
            base = material.textures.get("base_color_map")
            if base is not None:
                self._texture(made, shader, base)
        else:  # the engine's own effect: a preview of its colour, and its parameters for a round trip
            prim = made.GetPrim()
            prim.CreateAttribute("demoengine:surface", Sdf.ValueTypeNames.String).Set(material.surface)
            for param in surface.params:
                _custom(prim, f"demoengine:{param.name}", params[param.name], Sdf)
        self.materials[id(material)] = made
        return made

    def _texture(self, material, shader, ref) -> None:
        """A base colour texture as a PNG beside the file, read by a UsdUVTexture through ``st``."""
        UsdShade, Sdf = self.UsdShade, self.Sdf
        image = np.asarray(ref.texture.image)
        if image.dtype != np.uint8:
            raise AssetError(f"texture {ref.texture.name!r} holds {image.dtype} pixels; USD gets it as PNG, 8 bits",
                             hint="convert it to uint8")
        name = self.images.get(id(ref.texture))
        if name is None:
            folder = self.texture_root / f"{self.stem}_textures"
            folder.mkdir(exist_ok=True)
            name = f"{folder.name}/{len(self.images)}.png"
            write_image(self.texture_root / name, image)
            self.images[id(ref.texture)] = name
        reader = UsdShade.Shader.Define(self.stage, material.GetPath().AppendChild("st_reader"))
        reader.CreateIdAttr("UsdPrimvarReader_float2")
        reader.CreateInput("varname", Sdf.ValueTypeNames.Token).Set("st")
        texture = UsdShade.Shader.Define(self.stage, material.GetPath().AppendChild("base_color_map"))
        texture.CreateIdAttr("UsdUVTexture")
        texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(name)
        texture.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
        texture.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
        shader.GetInput("diffuseColor").ConnectToSource(texture.ConnectableAPI(), "rgb")

    # -- cameras and lights ---------------------------------------------------------------------
    def camera(self, camera, parent) -> None:
        prim = self.UsdGeom.Camera.Define(self.stage, parent.AppendChild("camera"))
        prim.CreateClippingRangeAttr(self.Gf.Vec2f(float(camera.near), float(camera.far or 1e6)))
        if camera.projection == "orthographic":
            prim.CreateProjectionAttr(self.UsdGeom.Tokens.orthographic)
            prim.CreateHorizontalApertureAttr(float(camera.xmag) * 20.0)  # tenths of a metre, the whole width
            prim.CreateVerticalApertureAttr(float(camera.ymag) * 20.0)
            return
        vertical = float(camera.sensor_height) * 10.0  # tenths of a metre
        prim.CreateVerticalApertureAttr(vertical)
        prim.CreateHorizontalApertureAttr(vertical * float(camera.aspect or 1.5))
        prim.CreateFocalLengthAttr(float(camera.focal_length) * 10.0)
        prim.CreateFStopAttr(float(camera.f_number))
        prim.CreateFocusDistanceAttr(float(camera.focus_distance))

    def light(self, light, parent) -> None:
        UsdLux = self.UsdLux
        if light.kind == "directional":
            made = UsdLux.DistantLight.Define(self.stage, parent.AppendChild("light"))
        else:
            made = UsdLux.SphereLight.Define(self.stage, parent.AppendChild("light"))
            made.CreateTreatAsPointAttr(True)
            if light.kind == "spot":
                shaping = UsdLux.ShapingAPI.Apply(made.GetPrim())
                shaping.CreateShapingConeAngleAttr(math.degrees(light.outer_cone_angle))
                softness = 1.0 - light.inner_cone_angle / max(light.outer_cone_angle, 1e-9)
                shaping.CreateShapingConeSoftnessAttr(float(softness))
        made.CreateIntensityAttr(float(light.intensity))
        made.CreateColorAttr(self.Gf.Vec3f(*(float(c) for c in light.color)))


def _custom(prim, name: str, value, Sdf) -> None:
    """A declared parameter's value as a custom attribute of its type."""
    if isinstance(value, bool):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Bool).Set(value)
    elif isinstance(value, int):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Int).Set(value)
    elif isinstance(value, str):
        prim.CreateAttribute(name, Sdf.ValueTypeNames.String).Set(value)
    elif np.ndim(value) == 0:
        prim.CreateAttribute(name, Sdf.ValueTypeNames.Double).Set(float(value))
    else:
        prim.CreateAttribute(name, Sdf.ValueTypeNames.DoubleArray).Set([float(v) for v in value])
