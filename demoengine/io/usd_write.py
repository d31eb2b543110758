"""The scene graph written as USD through Pixar's library (the ``usd``
extra): a stage in metres, +Y up; a node as an Xform prim (its local matrix
as one ``xformOp:transform``, or, where the animation moves it, translate,
orient and scale ops with time samples), each primitive of its mesh a Mesh
prim under it (triangles with ``subdivisionScheme = none``, or a subdivision
surface's control mesh as ``catmullClark`` with its creases, corners and
boundary rule), with normals, ``st`` (v up, as USD has it) and
``displayColor`` as vertex primvars (a subdivision surface's face-varying
colours as ``uniform`` or ``faceVarying``) and the engine's ``_NAME``
attributes as ``demoengine:_NAME`` primvars; lines and camera-facing ribbons
(hair) as linear BasisCurves, a ribbon's widths and colours, skin and blend
shapes a point; materials as UsdPreviewSurface (the PBR surface's factors,
ior and clearcoat, its five glTF maps, written as PNG beside the file; its
other numbers and maps as ``demoengine:`` attributes and textures named
after their slots), and every other surface as a UsdPreviewSurface fallback
of its base colour (its colour map feeding it) plus its parameters and 2D
textures the same way; a material's alpha mode, cutoff and shadow casting as
``demoengine:state:`` attributes, its sidedness as the gprims' doubleSided;
cameras as UsdGeomCamera with their lens; lights as UsdLux distant and
sphere lights (a spot's cone through ShapingAPI, shadows through ShadowAPI,
shadow settings, range and mask as ``demoengine:light:``). ``usd_read``
reads all of it back; usd-core's validators (UsdValidation) pass on what is
written. Names that are not prim identifiers are kept as display names.

Skins, morph targets and their animation are UsdSkel under a SkelRoot (the
stage's root prim, when the scene has any): see usd_skeleton. The scene's
first animation is the stage's time samples (usd_time says at which times);
a channel with no USD attribute (a light's cone, a camera's clipping
range), the other animations and a timeline are left out with a warning.
The file is written atomically."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..errors import AssetError, OutputError
from ..geometry.transforms import continuous_quaternions
from ..output import check_destination, write_image
from ..scene import Primitive, Scene
from ..scene.node import TRANSFORM_PATHS
from ..surfaces import get_surface
from .asset import Asset
from .extensions import AssetWarning
from .usd_read import ADAPTIVE_ATTRIBUTE, GENERATOR, LEVEL_ATTRIBUTE, USD_FORMATS, pxr
from .usd_skeleton import SkelWriter, plan_skeletons, usd_matrix
from .usd_preview import PREVIEW_TEXTURES, TEXCOORD_PRIMVARS, texture_scale_bias, usd_transform
from .usd_time import (ANIMATION_NAME, CAMERA_ATTRIBUTES, LIGHT_ATTRIBUTES, PARAMETER_PREFIX, PREVIEW_FLOATS,
                       BAKED_OCCLUSION_PREFIX, LIGHT_PREFIX, NODE_SHADOWS_ATTRIBUTE, NODE_STATIC_ATTRIBUTE,
                       PREVIEW_INPUTS, STATE_PREFIX, VIEW_ASPECT_ATTRIBUTE, TIME_CODES_PER_SECOND, Motion, own_trs,
                       sample_times, time_code)


def write_usd(content: Scene | Asset, path: str | Path) -> Path:
    """Write a scene (an asset's default scene) as .usda, .usdc, .usd or .usdz at ``path``."""
    Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade = modules = pxr()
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
    animation = _chosen_animation(scene, str(destination))
    motion = Motion(animation)
    plans = plan_skeletons(scene, _identifier)
    with tempfile.TemporaryDirectory(dir=folder, prefix=f".{destination.name}.") as scratch:
        # Textures go beside the file, or into the package: where the layer's relative paths lead.
        writer = _Writer(stage, modules, Path(scratch) if suffix == ".usdz" else folder, destination, motion, plans)
        skinned = plans or any(n.mesh is not None and any(p.targets for p in n.mesh.primitives)
                               for n in scene.traverse())
        root_path = "/" + _identifier(scene.name or destination.stem)
        root = (_skel_root(stage, root_path) if skinned else UsdGeom.Xform.Define(stage, root_path)).GetPrim()
        stage.SetDefaultPrim(root)
        stage.GetRootLayer().documentation = GENERATOR  # the tool that wrote it, as glTF's asset.generator
        writer.write(scene, root.GetPath(), animation.name if animation is not None else "animation")
        if animation is not None:
            stage.SetTimeCodesPerSecond(TIME_CODES_PER_SECOND)
            stage.SetStartTimeCode(0.0)
            stage.SetEndTimeCode(time_code(animation.duration))
            stage.GetRootLayer().customLayerData = {ANIMATION_NAME: animation.name}
        for channel in motion.unwritten():
            warnings.warn(AssetWarning(f"{destination}: animation {animation.name!r} drives {channel.path!r} of "
                                       f"{type(channel.target).__name__} {getattr(channel.target, 'name', '')!r}, "
                                       "which has no USD attribute here; that channel is left out"), stacklevel=2)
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


def _skel_root(stage, path: str):
    """A SkelRoot at ``path``: skinned meshes and blend shapes are deformed only below one."""
    from pxr import UsdSkel
    return UsdSkel.Root.Define(stage, path)


def _chosen_animation(scene: Scene, where: str):
    """The scene's first animation (a USD stage has one timeline), saying what else is left out."""
    if len(scene.animations) > 1:
        warnings.warn(AssetWarning(f"{where}: a USD stage plays one animation; {scene.animations[0].name!r} is "
                                   "written and " + ", ".join(repr(a.name) for a in scene.animations[1:]) +
                                   " left out"), stacklevel=3)
    if scene.timeline is not None:
        warnings.warn(AssetWarning(f"{where}: the scene's timeline is not written to USD (save it as .glb, "
                                   "which keeps it)"), stacklevel=3)
    return scene.animations[0] if scene.animations else None


def _keep_name(prim, name: str) -> None:
    """Keep ``name`` as the prim's display name where the prim's own name is not it."""
    if name and prim.GetName() != name:
        prim.SetDisplayName(name)


def _identifier(name: str) -> str:
    """A name as a USD prim name: letters, digits and underscores, not starting with a digit."""
    clean = re.sub(r"[^A-Za-z0-9_]", "_", name) or "node"
    return clean if not clean[0].isdigit() else f"_{clean}"


class _Writer:
    def __init__(self, stage, modules, texture_root: Path, destination: Path, motion: Motion, plans: list):
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, self.UsdLux, self.UsdShade = modules
        self.stage, self.texture_root, self.motion = stage, texture_root, motion
        self.destination = destination
        self.materials: dict[int, object] = {}
        self.images: dict[int, str] = {}
        self.plans = plans
        self.skel = SkelWriter(stage, modules, motion, _identifier)
        self.plan_of_joint = {id(j): plan for plan in plans for j in plan.joints}
        self.plan_of_skin = {id(skin): plan for plan in plans for skin in plan.skins}
        self.plans_held: dict[int, list] = {}  # id(node) -> the plans whose root joints hang under it
        for plan in plans:
            self.plans_held.setdefault(id(plan.holder), []).append(plan)
        self.beside: dict[int, tuple] = {}  # id(plan) -> (the prim what hangs under its joints goes under, its world)
        self.bindings: list[tuple] = []  # (mesh prim, node, primitive, its node's prim path), bound at the end
        self.suffixes: dict[tuple, int] = {}  # (parent path, name) -> the next "_k" to try
        self.uses: dict[int, int] = {}  # id(mesh) -> how many nodes draw it
        self.prototypes: dict[int, object] = {}  # id(mesh) -> the prim its instances reference

    def write(self, scene: Scene, root, animation_name: str) -> None:
        """Every node under ``root``, then the skeletons' bindings and animations."""
        for plan in self.plans_held.get(id(None), []):  # their root joints are the scene's roots
            self.skel.skeleton(plan, self._child_path(root, plan.name))
            self.beside[id(plan)] = (root, np.eye(4))
        for node in scene.traverse():
            if node.mesh is not None:
                self.uses[id(node.mesh)] = self.uses.get(id(node.mesh), 0) + 1
        for node in scene.roots:
            self.node(node, root)
        for mesh_prim, node, primitive, parent in self.bindings:
            plan = self.plan_of_skin.get(id(node.skin)) if node.skin is not None else None
            self.skel.bind(mesh_prim, node, primitive, plan, parent)
        self.skel.animations(self.plans, animation_name)

    def _child_path(self, parent, name: str):
        """A path for a new child of ``parent`` named after ``name``, unique among its siblings: the
        name, else its next free ``_k`` (counted on from the last one taken, so 2,000 siblings of one
        name cost 2,000 looks, not 2 million)."""
        base = _identifier(name)
        key = (str(parent), base)
        k = self.suffixes.get(key, 0)
        candidate = parent.AppendChild(base if k == 0 else f"{base}_{k}")
        while self.stage.GetPrimAtPath(candidate):
            k += 1
            candidate = parent.AppendChild(f"{base}_{k}")
        self.suffixes[key] = k + 1
        return candidate

    def node(self, node, parent) -> None:
        """``node`` and everything below it (without recursion). A joint is no prim of its own (it is in
        its skeleton); a node that holds only a skeleton's root joints is the Skeleton prim."""
        stack = [(node, parent, None)]  # (node, parent prim path, the local matrix written instead of its own)
        while stack:
            current, holder, placed = stack.pop()
            plan = self.plan_of_joint.get(id(current))
            if plan is not None:
                stack.extend(reversed(self._under_joint(current, plan)))
                continue
            path = self._child_path(holder, current.name or "node")
            skeletons = self.plans_held.get(id(current), [])
            whole = next((p for p in skeletons if p.holds_only_joints()), None)
            if whole is not None:
                self.skel.skeleton(whole, path)
                prim = self.UsdGeom.Xformable(self.stage.GetPrimAtPath(path))
            else:
                prim = self.UsdGeom.Xform.Define(self.stage, path)
            _keep_name(prim.GetPrim(), current.name)
            if not current.cast_shadows:  # no schema says it: usd_read reads it back
                _custom(prim.GetPrim(), NODE_SHADOWS_ATTRIBUTE, False, self.Sdf)
            if current.static:
                _custom(prim.GetPrim(), NODE_STATIC_ATTRIBUTE, True, self.Sdf)
            self._transform(prim, current, placed)
            if self._instanced(current):  # a mesh several nodes draw: written once, referenced by each
                prim.GetPrim().GetReferences().AddInternalReference(self._prototype(current.mesh))
                prim.GetPrim().SetInstanceable(True)
            else:
                self._content(current, path)
            for held in skeletons:
                if held is not whole:
                    self.skel.skeleton(held, self._child_path(path, held.name))
                self.beside[id(held)] = (path, current.composed_world_matrix())
            stack.extend((child, path, None) for child in reversed(current.children))

    def _instanced(self, node) -> bool:
        """Whether ``node`` is drawn as a USD instance of its mesh: a mesh other nodes draw too, on a leaf
        of nothing else (no children, camera, light, skin or blend shapes, which an instance cannot hold)."""
        return node.mesh is not None and self.uses.get(id(node.mesh), 0) > 1 and not node.children and \
            node.camera is None and node.light is None and node.skin is None and \
            not any(p.targets for p in node.mesh.primitives)

    def _prototype(self, mesh):
        """The path of the mesh's prims, written once under the root's ``prototypes`` class (abstract: drawn
        only through the instances that reference it)."""
        made = self.prototypes.get(id(mesh))
        if made is None:
            root = self.stage.GetDefaultPrim().GetPath()
            holder = root.AppendChild("prototypes")
            if not self.stage.GetPrimAtPath(holder):
                self.stage.CreateClassPrim(holder)
            made = self._child_path(holder, mesh.name or "mesh")
            self.UsdGeom.Xform.Define(self.stage, made)
            for k, primitive in enumerate(mesh.primitives):
                self.primitive(primitive, made, primitive.name or f"{mesh.name or 'mesh'}_{k}")
            self.prototypes[id(mesh)] = made
        return made

    def _under_joint(self, joint, plan) -> list:
        """What to write for a joint: its joints as joints, everything else beside the skeleton at its
        place now (its own content on an Xform named after it), saying so."""
        beside, world = self.beside[id(plan)]
        inverse = np.linalg.inv(world)
        attached = [c.name for c in joint.children if id(c) not in self.plan_of_joint]
        content = joint.mesh is not None or joint.camera is not None or joint.light is not None
        if content or attached:
            what = ", ".join(([f"{joint.name}'s own content"] if content else []) + attached)
            warnings.warn(AssetWarning(f"{self.destination}: {what} hang(s) under joint {joint.name!r}; USD prims "
                                       "cannot hang under a joint, so they are written where they are now, not "
                                       "following it"), stacklevel=5)
        if content:
            path = self._child_path(beside, joint.name or "joint")
            xform = self.UsdGeom.Xform.Define(self.stage, path)
            xform.AddTransformOp().Set(usd_matrix(self.Gf, inverse @ joint.composed_world_matrix()))
            self._content(joint, path)
        return [(child, None, None) if id(child) in self.plan_of_joint else
                (child, beside, inverse @ child.composed_world_matrix()) for child in joint.children]

    def _transform(self, prim, node, placed) -> None:
        """The node's local transform: one matrix, or, where the animation moves it, translate, orient and
        scale ops with their time samples (USD interpolates each op; orient by slerp)."""
        Gf, UsdGeom = self.Gf, self.UsdGeom
        channels = {c.path: c for c in self.motion.transform_channels(node)} if placed is None else {}
        if not channels:
            prim.AddTransformOp().Set(usd_matrix(Gf, node.local_matrix() if placed is None else placed))
            return
        double = UsdGeom.XformOp.PrecisionDouble
        ops = {"translation": prim.AddTranslateOp(double), "rotation": prim.AddOrientOp(double),
               "scale": prim.AddScaleOp(double)}

        def value(path, v):
            return Gf.Quatd(float(v[3]), Gf.Vec3d(*(float(c) for c in v[:3]))) if path == "rotation" else \
                Gf.Vec3d(*(float(c) for c in v))
        for path, rest in zip(TRANSFORM_PATHS, own_trs(node)):
            ops[path].Set(value(path, rest))
            channel = channels.get(path)
            if channel is None:
                continue
            times = sample_times([channel.sampler])
            values = np.array([channel.sampler.evaluate(t, rotation=path == "rotation") for t in times])
            if path == "rotation":
                values = continuous_quaternions(values)
            for t, v in zip(times, values):
                ops[path].Set(value(path, v), time_code(t))

    def _content(self, node, path) -> None:
        """The node's meshes, camera and light, as prims under ``path``."""
        if node.mesh is not None:
            for k, primitive in enumerate(node.mesh.primitives):
                mesh_prim, points = self.primitive(primitive, path, primitive.name or f"{node.name or 'mesh'}_{k}")
                if node.skin is not None or primitive.targets:
                    self.bindings.append((mesh_prim, node, points, path))
        if node.camera is not None:
            self.camera(node.camera, path)
        if node.light is not None:
            self.light(node.light, path)

    # -- meshes ---------------------------------------------------------------------------------
    def primitive(self, primitive, parent, name: str) -> tuple:
        """A primitive as a prim under ``parent``: a Mesh of its faces, or BasisCurves of its lines or
        ribbons (``curves``); returned with the primitive its points are (for its skin and blend shapes)."""
        if primitive.mode == "points":
            raise AssetError(f"primitive {name!r} draws points, which the engine sizes in pixels and USD's "
                             "Points in scene units", hint="write them as triangles, lines or ribbons")
        if primitive.mode not in ("triangles", "triangle_strip", "triangle_fan") or "_RIBBON" in primitive.attributes:
            return self.curves(primitive, parent, name)
        UsdGeom = self.UsdGeom
        mesh = UsdGeom.Mesh.Define(self.stage, self._child_path(parent, name))
        positions = np.asarray(primitive.values("POSITION"), np.float64)
        mesh.CreatePointsAttr(positions.tolist())
        surface = primitive.subdivision
        if surface is None:
            triangles = primitive.elements()
            mesh.CreateFaceVertexCountsAttr(np.full(len(triangles), 3).tolist())
            mesh.CreateFaceVertexIndicesAttr(triangles.reshape(-1).tolist())
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        else:
            mesh.CreateFaceVertexCountsAttr(surface.face_counts.astype(np.int64).tolist())
            mesh.CreateFaceVertexIndicesAttr(surface.face_indices.astype(np.int64).tolist())
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.catmullClark)
            mesh.CreateInterpolateBoundaryAttr({"edge_only": "edgeOnly", "edge_and_corner": "edgeAndCorner"}
                                               [surface.boundary])
            prim = mesh.GetPrim()
            prim.CreateAttribute(ADAPTIVE_ATTRIBUTE, self.Sdf.ValueTypeNames.Bool, custom=True).Set(surface.adaptive)
            prim.CreateAttribute(LEVEL_ATTRIBUTE, self.Sdf.ValueTypeNames.Int, custom=True).Set(int(surface.level))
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
            mesh.CreateNormalsAttr(np.asarray(primitive.values("NORMAL"), np.float64).tolist())
            mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        corner_uv = surface.face_varying.get("TEXCOORD_0") if surface is not None else None
        for index, primvar in enumerate(TEXCOORD_PRIMVARS):
            seamed = index == 0 and corner_uv is not None  # one a face corner, seams and all
            if seamed or f"TEXCOORD_{index}" in primitive.attributes:
                given = corner_uv if seamed else primitive.values(f"TEXCOORD_{index}")
                uv = np.asarray(given, np.float64)[:, :2].copy()
                uv[:, 1] = 1.0 - uv[:, 1]  # USD's st has v up
                api.CreatePrimvar(primvar, Sdf.ValueTypeNames.TexCoord2fArray,
                                  UsdGeom.Tokens.faceVarying if seamed else UsdGeom.Tokens.vertex).Set(uv.tolist())
        corner_colors = surface.face_varying.get("COLOR_0") if surface is not None else None
        if corner_colors is not None:  # a colour a face where each face's corners agree, else one a corner
            color, interpolation = _per_face(surface.face_counts, np.asarray(corner_colors, np.float64)[:, :3])
            api.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray, interpolation).Set(color.tolist())
        elif "COLOR_0" in primitive.attributes:
            color = np.asarray(primitive.values("COLOR_0"), np.float64)
            api.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray,
                              UsdGeom.Tokens.vertex).Set(color[:, :3].tolist())
        self._custom_primvars(mesh.GetPrim(), primitive)
        self._bind_material(mesh.GetPrim(), primitive)
        return mesh.GetPrim(), primitive

    def _custom_primvars(self, prim, primitive) -> None:
        """The primitive's own attributes (``_NAME``: baked occlusion, curvature) as ``vertex`` primvars
        ``demoengine:_NAME``, and how its occlusion was baked as ``demoengine:baked_occlusion:`` attributes
        (usd_read reads both back)."""
        Sdf, api = self.Sdf, self.UsdGeom.PrimvarsAPI(prim)
        kinds = {1: Sdf.ValueTypeNames.FloatArray, 2: Sdf.ValueTypeNames.Float2Array,
                 3: Sdf.ValueTypeNames.Float3Array, 4: Sdf.ValueTypeNames.Float4Array}
        for name in primitive.attributes:
            if name.startswith("_"):
                values = np.asarray(primitive.values(name), np.float32)
                values = values.reshape(len(values), -1)
                primvar = api.CreatePrimvar(f"{PARAMETER_PREFIX}{name}", kinds[values.shape[1]],
                                            self.UsdGeom.Tokens.vertex)
                primvar.Set(values.reshape(-1).tolist() if values.shape[1] == 1 else values.tolist())
        for key, value in (primitive.baked_occlusion or {}).items():
            _custom(prim, f"{BAKED_OCCLUSION_PREFIX}{key}", value, Sdf)

    def curves(self, primitive, parent, name: str) -> tuple:
        """Lines (strips and loops unrolled) as linear BasisCurves through their vertices, a curve each
        run of joined segments; camera-facing ribbons (``_RIBBON``, as hair.curve_ribbons lays them out:
        two vertices a point, a segment's quad from its start's first vertex) as linear BasisCurves through
        their centrelines with their widths, which usd_read draws as ribbons again; displayColor one a
        point. Returned with the primitive of the curves' points (their vertices' attributes and targets)."""
        UsdGeom = self.UsdGeom
        segments = primitive.elements()
        ribbon = "_RIBBON" in primitive.attributes
        if ribbon:
            starts = segments[0::2, 0]
            segments = np.stack([starts, starts + 2], axis=1)
        order, counts = _chains(segments)
        points = _vertices_of(primitive, order)
        curves = UsdGeom.BasisCurves.Define(self.stage, self._child_path(parent, name))
        curves.CreateTypeAttr(UsdGeom.Tokens.linear)
        curves.CreateCurveVertexCountsAttr(counts.tolist())
        curves.CreatePointsAttr(np.asarray(points.values("POSITION"), np.float64).tolist())
        if ribbon:
            curves.CreateWidthsAttr((2.0 * np.abs(points.values("_RIBBON").reshape(-1))).astype(np.float64).tolist())
            curves.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
        if "COLOR_0" in points.attributes:
            color = np.asarray(points.values("COLOR_0"), np.float64)[:, :3]
            UsdGeom.PrimvarsAPI(curves.GetPrim()).CreatePrimvar(
                "displayColor", self.Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex).Set(color.tolist())
        self._bind_material(curves.GetPrim(), primitive)
        return curves.GetPrim(), points

    def _bind_material(self, prim, primitive) -> None:
        """The primitive's material bound to the prim, its sidedness the gprim's doubleSided (where USD
        keeps it)."""
        material = primitive.base_material
        if material is not None:
            self.UsdShade.MaterialBindingAPI.Apply(prim).Bind(self.material(material))
            if material.double_sided:
                self.UsdGeom.Gprim(prim).CreateDoubleSidedAttr(True)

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
        _keep_name(made.GetPrim(), material.name)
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
            for name, (usd, _) in PREVIEW_FLOATS.items():
                shader.CreateInput(usd, Sdf.ValueTypeNames.Float).Set(float(params[name]))
            shader.CreateInput("emissiveColor", Sdf.ValueTypeNames.Color3f).Set(
                self.Gf.Vec3f(*(float(c) for c in params["emissive"])))
            for slot, (feeds, colour_space) in PREVIEW_TEXTURES.items():
                if slot == "base_color_map" and material.alpha_mode != "opaque":
                    feeds = feeds + (("opacity", "a"),)  # its alpha is the coverage
                if slot in material.textures:
                    self._texture(made, shader, slot, material.textures[slot], feeds, colour_space,
                                  texture_scale_bias(slot, params))
            for path, (name, factor) in PREVIEW_INPUTS.items():
                self._animate(material, path, shader.GetPrim().GetAttribute(name), factor)
            self._animate(material, "params/base_color", shader.GetInput("opacity").GetAttr(), convert=lambda v: v[3:])
            carried = {path.removeprefix("params/") for path in PREVIEW_INPUTS}
            extra = [p for p in surface.params if p.name not in carried and (
                params[p.name] != p.default or self.motion.channel(material, f"params/{p.name}") is not None)]
            named = {slot: ref for slot, ref in material.textures.items() if slot not in PREVIEW_TEXTURES}
        else:  # the engine's own effect: a preview of its colour, and its parameters for a round trip
            _custom(made.GetPrim(), f"{PARAMETER_PREFIX}surface", material.surface, Sdf)
            extra, named = surface.params, material.textures
        for param in extra:  # what the preview surface has no input for, as demoengine:<name>
            attribute = _custom(made.GetPrim(), f"{PARAMETER_PREFIX}{param.name}", params[param.name], Sdf)
            self._animate(material, f"params/{param.name}", attribute)
        self._named_textures(made, shader, material, surface, named)
        self._state(made.GetPrim(), shader, material)
        self.materials[id(material)] = made
        return made

    def _state(self, prim, shader, material) -> None:
        """The material's alpha mode, a mask's cutoff (the preview's opacityThreshold too) and whether it
        casts shadows, as ``demoengine:state:`` attributes usd_read reads back."""
        Sdf = self.Sdf
        _custom(prim, f"{STATE_PREFIX}alpha_mode", material.alpha_mode, Sdf)
        if material.alpha_mode == "mask":
            _custom(prim, f"{STATE_PREFIX}alpha_cutoff", float(material.alpha_cutoff), Sdf)
            shader.CreateInput("opacityThreshold", Sdf.ValueTypeNames.Float).Set(float(material.alpha_cutoff))
        if material.cast_shadows is not None:
            _custom(prim, f"{STATE_PREFIX}cast_shadows", bool(material.cast_shadows), Sdf)

    def _named_textures(self, made, shader, material, surface, textures: dict) -> None:
        """2D textures no preview input reads (an engine surface's; the pbr surface's beyond
        PREVIEW_TEXTURES) as UsdUVTextures named after their slots (usd_read reads them back by those
        names), an engine surface's base colour map feeding the preview's diffuse colour; cube maps,
        arrays and float images, which a UsdUVTexture cannot hold, left out with a warning (a table
        slot's computed twin then runs instead)."""
        left = []
        for slot, ref in textures.items():
            dtype = np.asarray(ref.texture.image).dtype
            if ref.texture.kind != "2d" or dtype != np.uint8:
                left.append(f"{slot} ({ref.texture.kind}, {dtype})")
                continue
            feeds = (("diffuseColor", "rgb"),) if slot == surface.base_color_map else ()
            colour_space = "sRGB" if ref.texture.colorspace == "srgb" else "raw"
            self._texture(made, shader, slot, ref, feeds, colour_space, ((1.0,) * 4, (0.0,) * 4))
        if left:
            warnings.warn(AssetWarning(f"{self.destination}: material {material.name!r} ({material.surface}) "
                                       f"textures {', '.join(left)} have no UsdUVTexture equivalent and are "
                                       "left out"), stacklevel=4)

    def _image_file(self, texture) -> str:
        """The texture as a PNG beside the file (or in the package), once however many read it: its path
        relative to the layer."""
        name = self.images.get(id(texture))
        if name is None:
            image = np.asarray(texture.image)
            if image.dtype != np.uint8:
                raise AssetError(f"texture {texture.name!r} holds {image.dtype} pixels; USD gets it as PNG, 8 bits",
                                 hint="convert it to uint8")
            folder = self.texture_root / f"{self.destination.stem}_textures"
            folder.mkdir(exist_ok=True)
            name = f"{folder.name}/{len(self.images)}.png"
            write_image(self.texture_root / name, image)
            self.images[id(texture)] = name
        return name

    def _texture(self, material, shader, slot: str, ref, feeds: tuple, colour_space: str,
                 scale_bias: tuple) -> None:
        """A texture slot as a PNG beside the file, read by a UsdUVTexture named after the slot through its
        coordinate set's primvar (``st``, ``st1``) and, where the slot has a KHR_texture_transform, a
        UsdTransform2d; ``scale_bias`` carry the factors glTF multiplies it by (a normal map's -1..1 and
        scale, the occlusion's strength: texture_scale_bias), and it feeds the shader's inputs ``feeds``
        names (each an input and the output it reads)."""
        UsdShade, Sdf = self.UsdShade, self.Sdf
        name = self._image_file(ref.texture)
        if ref.texcoord >= len(TEXCOORD_PRIMVARS):
            raise AssetError(f"texture slot {slot} reads TEXCOORD_{ref.texcoord}; USD's preview reads "
                             f"{', '.join(TEXCOORD_PRIMVARS)}", hint="use texture coordinate set 0 or 1")
        primvar = TEXCOORD_PRIMVARS[ref.texcoord]
        reader_path = material.GetPath().AppendChild(f"{primvar}_reader")
        reader = UsdShade.Shader(self.stage.GetPrimAtPath(reader_path))
        if not reader:
            reader = UsdShade.Shader.Define(self.stage, reader_path)
            reader.CreateIdAttr("UsdPrimvarReader_float2")
            reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set(primvar)  # UsdValidation: a string
            reader.CreateOutput("result", Sdf.ValueTypeNames.Float2)
        coordinates = (reader, "result")
        if tuple(ref.offset) != (0.0, 0.0) or ref.rotation != 0.0 or tuple(ref.scale) != (1.0, 1.0):
            moved = UsdShade.Shader.Define(self.stage, material.GetPath().AppendChild(f"{slot}_transform"))
            moved.CreateIdAttr("UsdTransform2d")
            moved.CreateInput("in", Sdf.ValueTypeNames.Float2).ConnectToSource(reader.ConnectableAPI(), "result")
            rotation, scale, translation = usd_transform(ref)
            moved.CreateInput("rotation", Sdf.ValueTypeNames.Float).Set(rotation)
            moved.CreateInput("scale", Sdf.ValueTypeNames.Float2).Set(self.Gf.Vec2f(*scale))
            moved.CreateInput("translation", Sdf.ValueTypeNames.Float2).Set(self.Gf.Vec2f(*translation))
            moved.CreateOutput("result", Sdf.ValueTypeNames.Float2)
            coordinates = (moved, "result")
        texture = UsdShade.Shader.Define(self.stage, material.GetPath().AppendChild(slot))
        texture.CreateIdAttr("UsdUVTexture")
        texture.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(name)
        texture.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(coordinates[0].ConnectableAPI(),
                                                                              coordinates[1])
        texture.CreateInput("sourceColorSpace", Sdf.ValueTypeNames.Token).Set(colour_space)
        for axis, wrap in (("wrapS", ref.sampler.wrap_s), ("wrapT", ref.sampler.wrap_t)):
            texture.CreateInput(axis, Sdf.ValueTypeNames.Token).Set(wrap)
        scale, bias = scale_bias
        if not feeds:  # read by the engine alone: its colour all the same declared
            texture.CreateOutput("rgba", Sdf.ValueTypeNames.Float4)
        texture.CreateInput("scale", Sdf.ValueTypeNames.Float4).Set(self.Gf.Vec4f(*scale))
        if any(bias):
            texture.CreateInput("bias", Sdf.ValueTypeNames.Float4).Set(self.Gf.Vec4f(*bias))
        for name_in, output in feeds:
            kind = Sdf.ValueTypeNames.Float if len(output) == 1 else Sdf.ValueTypeNames.Float3
            texture.CreateOutput(output, kind)
            target = shader.GetInput(name_in) or shader.CreateInput(
                name_in, Sdf.ValueTypeNames.Normal3f if name_in == "normal" else kind)
            target.ConnectToSource(texture.ConnectableAPI(), output)

    # -- cameras and lights ---------------------------------------------------------------------
    def _animate(self, target, path: str, attribute, factor: float = 1.0, convert=None, dense=False) -> None:
        """Time samples on ``attribute`` from the channel driving ``path`` on ``target``, if there is one
        (its values times ``factor``, or through ``convert``; ``dense`` for a curved ``convert``)."""
        channel = self.motion.channel(target, path)
        if channel is None:
            return
        kind = attribute.GetTypeName()
        vector = kind.type.pythonClass  # Gf.Vec3f for a colour; None for a float
        for t in sample_times([channel.sampler], dense=dense):
            value = channel.sampler.evaluate(t)
            value = convert(value) if convert is not None else value * factor
            if kind.isArray:
                sample = [float(v) for v in value]
            elif vector is not None:
                sample = vector(*(float(v) for v in value[:vector.dimension]))
            else:
                sample = float(value[0])
            attribute.Set(sample, time_code(t))

    def camera(self, camera, parent) -> None:
        prim = self.UsdGeom.Camera.Define(self.stage, parent.AppendChild("camera"))
        _keep_name(prim.GetPrim(), camera.name)
        prim.CreateClippingRangeAttr(self.Gf.Vec2f(float(camera.near), float(camera.far or 1e6)))
        if camera.projection == "orthographic":
            prim.CreateProjectionAttr(self.UsdGeom.Tokens.orthographic)
            prim.CreateHorizontalApertureAttr(float(camera.xmag) * 20.0)  # tenths of a metre, the whole width
            prim.CreateVerticalApertureAttr(float(camera.ymag) * 20.0)
            return
        vertical = float(camera.sensor_height) * 10.0  # tenths of a metre
        prim.CreateVerticalApertureAttr(vertical)
        prim.CreateHorizontalApertureAttr(vertical * float(camera.aspect or 1.5))
        if camera.aspect is None:  # the apertures' 1.5 is for other viewers; the engine's follows the view
            _custom(prim.GetPrim(), VIEW_ASPECT_ATTRIBUTE, True, self.Sdf)
        prim.CreateFocalLengthAttr(float(camera.focal_length) * 10.0)
        prim.CreateFStopAttr(float(camera.f_number))
        prim.CreateFocusDistanceAttr(float(camera.focus_distance))
        for path, (name, factor) in CAMERA_ATTRIBUTES.items():
            self._animate(camera, path, prim.GetPrim().GetAttribute(name), factor)
        self._animate(camera, "fov_y", prim.GetFocalLengthAttr(),  # the field of view is the focal length's
                      convert=lambda v: 10.0 * camera.sensor_height / (2.0 * np.tan(v / 2.0)), dense=True)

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
        _keep_name(made.GetPrim(), light.name)
        made.CreateIntensityAttr(float(light.intensity))
        made.CreateColorAttr(self.Gf.Vec3f(*(float(c) for c in light.color)))
        for path, (name, factor) in LIGHT_ATTRIBUTES.items():
            self._animate(light, path, made.GetPrim().GetAttribute(name), factor)
        self._light_extras(made.GetPrim(), light)

    def _light_extras(self, prim, light) -> None:
        """Whether the light casts shadows (UsdLux's ShadowAPI), and what UsdLux has no attribute for: its
        shadow map's settings, its range and its projected mask (a PNG), as ``demoengine:light:``."""
        Sdf = self.Sdf
        self.UsdLux.ShadowAPI.Apply(prim).CreateShadowEnableAttr(bool(light.cast_shadows))
        if light.cast_shadows:
            for field in dataclasses.fields(light.shadow):
                _custom(prim, f"{LIGHT_PREFIX}shadow:{field.name}", getattr(light.shadow, field.name), Sdf)
        if light.range is not None:
            _custom(prim, f"{LIGHT_PREFIX}range", float(light.range), Sdf)
        if light.mask is not None:  # its image, colour space and wrap
            mask = light.mask
            prim.CreateAttribute(f"{LIGHT_PREFIX}mask", Sdf.ValueTypeNames.Asset).Set(self._image_file(mask.texture))
            for name, value in (("color_space", mask.texture.colorspace), ("wrap_s", mask.sampler.wrap_s),
                                ("wrap_t", mask.sampler.wrap_t)):
                _custom(prim, f"{LIGHT_PREFIX}mask:{name}", value, Sdf)


def _custom(prim, name: str, value, Sdf):
    """A declared parameter's value as a custom attribute of its type (returned)."""
    if isinstance(value, bool):
        kind = Sdf.ValueTypeNames.Bool
    elif isinstance(value, int):
        kind = Sdf.ValueTypeNames.Int
    elif isinstance(value, str):
        kind = Sdf.ValueTypeNames.String
    elif np.ndim(value) == 0:
        kind, value = Sdf.ValueTypeNames.Double, float(value)
    else:
        kind, value = Sdf.ValueTypeNames.DoubleArray, [float(v) for v in value]
    attribute = prim.CreateAttribute(name, kind)
    attribute.Set(value)
    return attribute


def _chains(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segments (n, 2) joined into polylines where one starts at the vertex the one before ends: every
    polyline's vertices in order, one array, and how many each has."""
    if not len(segments):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    starts = np.flatnonzero(np.r_[True, segments[1:, 0] != segments[:-1, 1]])
    counts = np.diff(np.r_[starts, len(segments)]) + 1
    order = np.empty(len(segments) + len(starts), np.int64)
    first = starts + np.arange(len(starts))  # where each polyline's first vertex goes
    taken = np.ones(len(order), bool)
    taken[first] = False
    order[first] = segments[starts, 0]
    order[taken] = segments[:, 1]
    return order, counts


def _vertices_of(primitive, order: np.ndarray):
    """A points-only primitive of ``primitive``'s vertices ``order`` (its attributes and morph targets
    there): what a curve's points carry."""
    return Primitive({name: np.asarray(values)[order] for name, values in primitive.attributes.items()},
                     mode="points", targets=[{name: np.asarray(d)[order] for name, d in target.items()}
                                             for target in primitive.targets],
                     normalized=[name for name in primitive.attributes if primitive.normalized(name)],
                     name=primitive.name)


def _per_face(counts: np.ndarray, corner_values: np.ndarray) -> tuple[np.ndarray, str]:
    """Values one a face corner as USD's ``uniform`` (one a face) where every face's corners agree, else
    as they are, ``faceVarying``."""
    counts = np.asarray(counts, np.int64)
    first = np.cumsum(counts) - counts
    faces = corner_values[first]
    if np.array_equal(np.repeat(faces, counts, axis=0), corner_values):
        return faces, "uniform"
    return corner_values, "faceVarying"
