"""USD read into the scene graph through Pixar's library (``usd-core``, the
``usd`` extra): the stage's composed result (references, payloads, variants
at their selection, instances flattened) as nodes with their local matrices;
meshes with their vertex and face-varying primvars (normals, ``st``,
``displayColor``), a ``catmullClark`` mesh as a ``SubdivisionSurface`` with
its creases, corners and boundary rule, drawn as its limit surface, and its
material GeomSubsets as primitives; Cube, Sphere, Cylinder, Cone and Capsule
as meshes of their size; a PointInstancer's instances as nodes sharing its
prototypes' meshes; BasisCurves along their basis, as ribbons of their widths
or lines, with their colours, skins and blend shapes through the basis;
UsdPreviewSurface materials as the PBR surface
(constants, ior and clearcoat, and its five glTF maps with their coordinate
sets, transforms and factors: io/usd_preview.py; an opacityThreshold a mask,
an opacity below 1 a blend); UsdGeomCamera with its lens; UsdLux
distant and sphere lights, shadowed where ShadowAPI says; what usd_write
keeps as ``demoengine:`` attributes (an engine surface and its parameters,
textures named after their slots, a material's draw state, a light's shadow
settings, range and mask, a camera's free aspect, ``_NAME`` primvars and how
occlusion was baked); ``doubleSided`` (a double-sided copy of the
material), ``orientation`` (left-handed faces wound the other way) and
``purpose`` (render or, by LoadOptions, proxy; never guides). Attributes are
read at the stage's start time code (an attribute authored only as samples
has no default). The stage's units and up axis become
a root transform (the engine is metres, +Y up).

What has no equivalent, and what is done: ``interpolateBoundary = none``
(boundary faces not drawn) is read as ``edgeOnly`` with a warning; hole faces
are left out of the control mesh (their neighbours then see an open
boundary, where OpenSubdiv keeps the hole's vertices in their stencils), with
a warning; the ``loop`` and ``bilinear`` schemes are read as polygons, with a
warning; face-varying primvars of a subdivision mesh are kept only where each
vertex has one value (otherwise dropped, with a warning: the engine's
subdivision interpolates vertex data).

UsdSkel: a skeleton's joints become nodes under the skeleton's node, at their
rest transforms (or, without them, their bind transforms relative to their
parents'), named by its ``jointNames`` where it has them; a skinned mesh
gets JOINTS/WEIGHTS (a point's strongest 8 influences, scaled to add up to
one: the renderer skins with 4 or 8) and a skin whose inverse binds are the
joints' inverse bind transforms times the mesh's geometry bind transform,
blending them linearly or, where ``skel:skinningMethod`` says, as dual
quaternions. Blend shapes become morph targets (dense displacements, normal
offsets too; each inbetween a target of its own, the shape's weight turned
into its subshapes' as USD reaches them piecewise: io/usd_inbetweens.py);
a skeleton of no joints only drives blend shapes and is no node.

Time samples become one animation (a stage has one timeline; named by the
layer's ``demoengine:animation``, else its skeleton animation's name), keyed
in seconds from the stage's start time code at its time codes per second,
LINEAR between samples as USD interpolates them: skeleton animations'
joint translations, rotations and scales as authored and their blend shape
weights; a prim's transform where its ops have samples (sampled at each and
taken apart); a camera's focal length, f-stop and focus distance, a light's
intensity and colour, UsdPreviewSurface inputs and ``demoengine:``
parameters. Prims whose names were not identifiers carry the engine's name
as their display name, which is read back."""

from __future__ import annotations

import math
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..errors import AssetError, ConfigError
from ..geometry import primitives
from ..geometry.hair import curve_ribbons
from ..geometry.transforms import continuous_quaternions, decompose, rotation
from ..scene import (Animation, AnimationSampler, Camera, Channel, Light, Material, Mesh, Node, Primitive, Scene,
                     ShadowSettings, Skin, SubdivisionSurface, Texture, TextureRef, TextureSampler)
from ..scene.node import TRANSFORM_PATHS
from ..scene.subdivision import FACE_VARYING, fan_triangles
from ..surfaces import PBR, find_surface
from .asset import Asset
from .extensions import AssetWarning
from .options import LoadOptions
from .usd_curves import CURVE_STEPS, cubic_segments, curve_sampling
from .usd_inbetweens import INBETWEEN_EPSILON, crossing_times, subshape_weights
from .usd_preview import PREVIEW_TEXTURES, TEXCOORD_PRIMVARS, gltf_transform, slot_params
from .usd_time import (ANIMATION_NAME, BAKED_OCCLUSION_PREFIX, CAMERA_ATTRIBUTES, LIGHT_PREFIX,
                       NODE_SHADOWS_ATTRIBUTE, NODE_STATIC_ATTRIBUTE, PARAMETER_PREFIX, PREVIEW_FLOATS,
                       PREVIEW_INPUTS, STATE_PREFIX, VIEW_ASPECT_ATTRIBUTE)

USD_FORMATS = (".usd", ".usda", ".usdc", ".usdz")

#: USD's interpolateBoundary rules and the core's boundary modes.
BOUNDARY_RULES = {"edgeOnly": "edge_only", "edgeAndCorner": "edge_and_corner", "none": "edge_only"}
#: UsdSkel's skinning methods as the engine's (Skin.method).
USD_SKINNING_METHODS = {"classicLinear": "linear", "dualQuaternion": "dual_quaternion"}
#: Joints a vertex is skinned to at most (the renderer's 8); a point of more keeps its strongest.
MAX_INFLUENCES = 8


#: The engine's own attributes of a catmullClark mesh: whether it is drawn adaptively tessellated (USD
#: means the limit surface: true where absent) and its refinement level.
ADAPTIVE_ATTRIBUTE, LEVEL_ATTRIBUTE = "demoengine:adaptive", "demoengine:level"
#: What the engine's USD writer puts in a layer's documentation (its name, as glTF's asset.generator).
GENERATOR = "demoengine"


def pxr():
    """Pixar's modules, or an AssetError naming the extra."""
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade
    except ImportError:
        raise AssetError("reading and writing USD needs Pixar's library (usd-core), which is not installed",
                         hint='pip install "demoengine[usd]"') from None
    return Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade


def read_usd(path: str | Path, options: LoadOptions = LoadOptions()) -> Asset:
    """The USD file at ``path`` as an asset of one scene (the composed stage)."""
    Gf, Sdf, Usd, UsdGeom, UsdLux, UsdShade = pxr()
    source = Path(path)
    where = str(source)
    if not source.is_file():
        raise AssetError("the file does not exist", where=where)
    with _usd_diagnostics(where):
        layers = _scanned_layers(source, options, where)  # held open: the stage reuses them
        try:
            stage = Usd.Stage.Open(layers[0])
        except Exception as exc:  # pxr's Tf errors: a corrupt or truncated file
            raise AssetError(f"USD cannot open it ({_first_line(exc)})", where=where,
                             hint="check that the file is whole and is USD (usda, usdc or usdz)") from None
        if stage is None:
            raise AssetError("USD cannot open it", where=where)
        _check_composition(stage, source, options, where)
        reader = _Reader(stage, source, options, where)
        scene = reader.scene()
    generator = stage.GetRootLayer().documentation.strip().splitlines()  # what wrote it, where the layer says
    return Asset([scene], 0, generator=generator[0] if generator else "", where=where,
                 materials=list(reader.materials.values()))


@contextmanager
def _usd_diagnostics(where: str):
    """Pixar's library prints its warnings and errors to stderr in its own words (its source file and
    line first), before any message of the engine's: trapped here, they are given as AssetWarnings of
    the file, once each, when the read succeeds; when it fails, the engine's error (which carries what
    USD said where it matters) is the one message."""
    from pxr import Tf
    with Tf.DiagnosticTrap() as trap:
        try:
            yield
        except BaseException:
            trap.Clear()
            raise
        said = [" ".join(d.commentary.split()) for d in list(trap.GetErrors()) + list(trap.GetWarnings())]
        trap.Clear()
    for text in dict.fromkeys(said):
        warnings.warn(AssetWarning(f"{where}: USD says: {text}"), stacklevel=3)


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def _scanned_layers(source: Path, options: LoadOptions, where: str) -> list:
    """Every layer the stage will compose (sublayers, references, payloads, theirs in turn), each
    checked before Pixar's library opens it: a regular file (a FIFO or a device would block the read
    forever), inside the asset's folder unless ``options.allow_outside``. Returns them opened, the root
    first; a dependency that does not resolve is left to the composition check."""
    from pxr import Ar, Sdf
    folder = source.resolve().parent
    resolver = Ar.GetResolver()

    def checked(path: str, named: str, by: str) -> None:
        container = Path(path.split("[", 1)[0])  # a file, or the .usdz package that holds it
        real = container.resolve()
        if not real.is_file():
            raise AssetError(f"{named} is not a regular file (a pipe, a device or a folder)", where=by,
                             hint="a layer must be a file USD can read to its end")
        if not options.allow_outside and folder not in real.parents and real != source.resolve():
            raise AssetError(f"the stage reads {real}, outside the asset's folder", where=by,
                             hint="LoadOptions(allow_outside=True) for trusted files")
    try:
        root = Sdf.Layer.FindOrOpen(str(source))
    except Exception as exc:  # pxr's Tf errors: a corrupt or truncated file
        raise AssetError(f"USD cannot open it ({_first_line(exc)})", where=where,
                         hint="check that the file is whole and is USD (usda, usdc or usdz)") from None
    if root is None:
        raise AssetError("USD cannot open it", where=where)
    layers, seen, pending = [root], {root.identifier}, [root]
    while pending:
        layer = pending.pop()
        for named in layer.GetCompositionAssetDependencies():
            if not named:  # an internal reference (to a prim of this layer) names no asset
                continue
            identifier = Sdf.ComputeAssetPathRelativeToLayer(layer, named)
            resolved = str(resolver.Resolve(identifier))
            if not resolved or identifier in seen:
                continue
            seen.add(identifier)
            checked(resolved, named, f"{where} (a layer that {layer.GetDisplayName()} composes)")
            try:
                opened = Sdf.Layer.FindOrOpen(identifier)
            except Exception:  # a layer that does not parse: the stage's composition says so, with its site
                continue
            if opened is not None:
                layers.append(opened)
                pending.append(opened)
    return layers


def _check_composition(stage, source: Path, options: LoadOptions, where: str) -> None:
    """Refuse a stage whose composition failed (a cycle, a reference to no prim) or that read layers
    outside the asset's folder (unless ``options.allow_outside``). An asset USD cannot open (a missing
    file, a MaterialX document usd-core has no plugin for) is left out with a warning, as Pixar's library
    draws the rest of the stage."""
    for error in stage.GetCompositionErrors():
        site = getattr(error, "rootSite", None)
        prim = str(site.path) if site is not None and hasattr(site, "path") else ""
        said = " ".join(str(error).split())  # USD's message, its lines joined
        if type(error).__name__ == "ErrorInvalidAssetPath":
            warnings.warn(AssetWarning(f"{where} {prim}: what it composes is left out: {said[:400]}", prim),
                          stacklevel=3)
            continue
        raise AssetError(f"the stage does not compose: {said[:400]}", where=f"{where} {prim}".strip(),
                         hint="fix or remove the broken reference")
    if not options.allow_outside:
        folder = source.resolve().parent
        for layer in stage.GetUsedLayers():
            real = layer.realPath
            if real and folder not in Path(real).resolve().parents and Path(real).resolve() != source.resolve():
                raise AssetError(f"the stage reads {real}, outside the asset's folder", where=where,
                                 hint="LoadOptions(allow_outside=True) for trusted files")


class _Reader:
    """One stage's prims made into scene objects."""

    def __init__(self, stage, source: Path, options: LoadOptions, where: str):
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, self.UsdLux, self.UsdShade = pxr()
        self.stage, self.source, self.options, self.where = stage, source, options, where
        self.materials: dict[str, Material] = {}
        self.charged = 0
        self.node_at: dict[str, Node] = {}  # prim path -> the node made for it
        self.meshes: list = []  # (mesh or curves prim, node, its primitives, each vertex's point or a sampling)
        self.prototypes: set[str] = set()  # the paths of point instancers' prototypes
        self.textures: dict[tuple, Texture] = {}  # by resolved path and colour space
        self.instanced: dict[str, Mesh] = {}  # an instance prototype's path -> the mesh its instances share
        self.subshapes: dict[int, dict] = {}  # id(mesh) -> its inbetweened blend shapes' subshapes (_blend_shapes)
        self.animation = Animation([], name=str(stage.GetRootLayer().customLayerData.get(ANIMATION_NAME, "")))
        #: The time code attributes are read at: the stage's start where it declares one, else each
        #: attribute's first sample (or its default where it has none): an attribute authored only as time
        #: samples has no default value, and the schema's fallback is not what the file holds.
        Usd = self.Usd
        self.at = Usd.TimeCode(stage.GetStartTimeCode()) if stage.HasAuthoredTimeCodeRange() else \
            Usd.TimeCode.EarliestTime()

    def scene(self) -> Scene:
        """The stage as a scene: a default prim that is a plain Xform (as usd_write writes one) is the
        scene itself, its children the roots; a stage not in metres or not +Y up gets a root node that
        scales and turns it."""
        UsdGeom = self.UsdGeom
        name = self.source.stem
        tops = list(self.stage.GetPseudoRoot().GetFilteredChildren(self.Usd.TraverseInstanceProxies()))
        default = self.stage.GetDefaultPrim()
        if len(tops) == 1 and default and tops[0] == default and default.GetTypeName() in ("Xform", "SkelRoot") and \
                np.allclose(np.array(UsdGeom.Xformable(default).GetLocalTransformation()), np.eye(4)):
            name, tops = default.GetName(), list(default.GetFilteredChildren(self.Usd.TraverseInstanceProxies()))
        holder = Node("scene")
        for prim in tops:
            self._subtree(prim, holder)
        roots = list(holder.children)
        for root in roots:
            holder.remove(root)
        metres, z_up = UsdGeom.GetStageMetersPerUnit(self.stage), UsdGeom.GetStageUpAxis(self.stage) == "Z"
        if metres != 1.0 or z_up:
            units = Node("stage units and axis", scale=(metres, metres, metres),
                         rotation=(-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)) if z_up else (0.0, 0.0, 0.0, 1.0))
            for root in roots:
                units.add(root)
            roots = [units]
        self._skins()
        scene = Scene(roots, name=name)
        if self.animation.channels:
            self.animation.name = self.animation.name or name
            scene.animations = [self.animation]
        return scene

    def _subtree(self, prim, parent: Node) -> None:
        """``prim`` and everything below it, without recursion (stages nest deep). A Mesh, Camera or
        light prim with no transform of its own and no children is what its parent Xform holds (as
        usd_write writes a node's content), not a node of its own (``_held``)."""
        stack = [(prim, parent)]
        while stack:
            current, holder = stack.pop()
            if not self._shown(current) or self._shading(current):
                continue
            casts, static = current.GetAttribute(NODE_SHADOWS_ATTRIBUTE), current.GetAttribute(NODE_STATIC_ATTRIBUTE)
            node = Node(_name(current), cast_shadows=not casts or bool(casts.Get()),
                        static=bool(static and static.Get()))
            if current.IsA(self.UsdGeom.Xformable):
                self._transform(current, node)
            self._content(current, node)
            self.node_at[str(current.GetPath())] = node
            holder.add(node)
            if current.IsA(self.UsdGeom.PointInstancer):
                self.prototypes |= self._instancer(current, node)
            children = [child for child in current.GetFilteredChildren(self.Usd.TraverseInstanceProxies())
                        if str(child.GetPath()) not in self.prototypes]  # prototypes: drawn through instancers
            held = [self._held(child) for child in children]
            prototype = str(current.GetPrototype().GetPath()) if current.IsInstance() else None
            if prototype in self.instanced:  # another instance of one prototype: its mesh, shared
                node.mesh = self.instanced[prototype]
            else:
                for child, content in zip(children, held):
                    if content and self._shown(child):
                        self._content(child, node)
                if prototype is not None and node.mesh is not None:
                    self.instanced[prototype] = node.mesh
            stack.extend((child, node) for child, content in zip(reversed(children), reversed(held)) if not content)

    def _instancer(self, prim, node: Node) -> set[str]:
        """A PointInstancer's instances as child nodes of ``node``: each at its instance transform
        (positions, orientations, scales), holding a copy of its prototype's nodes that shares their
        meshes (drawn as instanced batches); instances its mask hides (invisibleIds, inactiveIds) left
        out. Returns the prototypes' paths, which are not drawn by themselves."""
        UsdGeom = self.UsdGeom
        instancer = UsdGeom.PointInstancer(prim)
        targets = [str(p) for p in instancer.GetPrototypesRel().GetTargets()]
        templates = []
        for path in targets:
            holder = Node("prototypes")
            prototype = self.stage.GetPrimAtPath(path)
            if prototype:
                self._subtree(prototype, holder)
            templates.append(holder.children[0] if holder.children else None)
        chosen = np.array(instancer.GetProtoIndicesAttr().Get(self.at) or [], np.int64)
        self._charge(NODE_BYTES * len(chosen), f"{self.where} {prim.GetPath()}")
        if len(chosen) and (chosen.min() < 0 or chosen.max() >= len(targets)):
            raise AssetError(f"protoIndices reach {int(chosen.max())}; the instancer has {len(targets)} prototypes",
                             where=f"{self.where} {prim.GetPath()}")
        matrices = instancer.ComputeInstanceTransformsAtTime(self.at, self.at, UsdGeom.PointInstancer.ExcludeProtoXform,
                                                             UsdGeom.PointInstancer.IgnoreMask)
        mask = list(instancer.ComputeMaskAtTime(self.at)) or [True] * len(chosen)
        for index, (matrix, kind) in enumerate(zip(matrices, chosen.tolist())):
            if mask[index] and templates[kind] is not None:
                node.add(Node(f"{node.name} instance {index}", matrix=np.array(matrix, np.float64).T,
                              children=[_sharing_copy(templates[kind])]))
        return set(targets)

    def _transform(self, prim, node: Node) -> None:
        """The prim's local transform on ``node``; where it has time samples, its translation, rotation and
        scale sampled at each of them as channels, those that vary by more than the rounding of taking a
        matrix apart (between samples USD interpolates each op, slerping an orient, so these equal it
        where the ops are translate, orient and scale; a rotate op's angles are sampled closely enough
        between its samples that slerping between them turns as USD turns: ``_transform_times``)."""
        xformable = self.UsdGeom.Xformable(prim)
        local = np.array(xformable.GetLocalTransformation(), np.float64).T  # USD's rows are our columns
        times = _transform_times(xformable)
        if not times:
            node.matrix = local
            return
        matrices = [np.array(xformable.GetLocalTransformation(t), np.float64).T for t in times]
        broken = [t for t, m in zip(times, matrices) if not np.isfinite(m).all()]
        if broken:  # (NaN compares as no change: the whole motion went without a word)
            raise AssetError(f"its transform at time code {broken[0]:g} is not finite (of {len(broken)} such "
                             f"samples)", where=f"{self.where} {prim.GetPath()}", hint="fix the sample's value")
        poses = [decompose(m) for m in matrices]
        unset = any(op.GetAttr().Get() is None for op in xformable.GetOrderedXformOps())
        node.translation, node.rotation, node.scale = poses[0] if unset else decompose(local)
        seconds = self._seconds(times)
        for part, path in enumerate(TRANSFORM_PATHS):
            values = np.array([pose[part] for pose in poses])
            if part == 1:
                values = continuous_quaternions(values)
            if len(times) > 1 and np.ptp(values, axis=0).max() > 1e-9 * max(1.0, np.abs(values).max()):
                self._keyed(seconds, values, node, path, prim.GetPath())

    def _shading(self, prim) -> bool:
        """Whether ``prim`` describes rather than places: a material, a shader, a scope of materials, a
        skeleton's animation, a blend shape, or a skeleton of no joints that drives blend shapes (read
        where what they belong to is)."""
        from pxr import UsdSkel
        UsdShade = self.UsdShade
        if prim.IsA(UsdShade.Material) or prim.IsA(UsdShade.Shader) or prim.IsA(UsdSkel.Animation) or \
                prim.IsA(UsdSkel.BlendShape):
            return True
        if prim.IsA(UsdSkel.Skeleton) and not UsdSkel.Skeleton(prim).GetJointsAttr().Get(self.at):
            return True
        children = list(prim.GetChildren())
        return prim.GetTypeName() == "Scope" and bool(children) and all(c.IsA(UsdShade.Material) for c in children)

    def _shown(self, prim) -> bool:
        """Whether ``prim`` is drawn: active, visible, and of no purpose or the one the load draws (render
        by default: a proxy drawn over its render geometry doubles it; guides never)."""
        UsdGeom = self.UsdGeom
        if not prim.IsActive():
            return False
        if not prim.IsA(UsdGeom.Imageable):
            return True
        imageable = UsdGeom.Imageable(prim)
        purpose = imageable.ComputePurpose()
        return imageable.ComputeVisibility() != UsdGeom.Tokens.invisible and \
            purpose in (UsdGeom.Tokens.default_, self.options.purpose)

    def _held(self, prim) -> bool:
        """Whether ``prim`` is content its parent node holds: a mesh, camera or light under a plain Xform,
        without a transform of its own or children but blend shapes (as usd_write writes a node's content)."""
        from pxr import UsdSkel
        UsdGeom, UsdLux = self.UsdGeom, self.UsdLux
        kind = prim.IsA(UsdGeom.Mesh) or prim.GetTypeName() in GPRIMS or prim.IsA(UsdGeom.BasisCurves) or \
            prim.IsA(UsdGeom.Camera) or prim.HasAPI(UsdLux.LightAPI)
        if not kind or any(not c.IsA(UsdSkel.BlendShape) for c in prim.GetChildren()) or \
                prim.GetParent().GetTypeName() != "Xform":
            return False
        if not prim.IsA(UsdGeom.Xformable):
            return True
        xformable = UsdGeom.Xformable(prim)
        return not xformable.GetTimeSamples() and bool(np.allclose(xformable.GetLocalTransformation(), np.eye(4)))

    def _content(self, prim, node: Node) -> None:
        """What ``prim`` draws or lights, put on ``node`` (a mesh's primitives added to the node's mesh)."""
        UsdGeom, UsdLux = self.UsdGeom, self.UsdLux
        try:
            if prim.IsA(UsdGeom.Mesh):
                mesh, points_of = self._mesh(prim)
                self.meshes.append((prim, node, list(mesh.primitives), points_of))  # before others join them
                _add_mesh(node, mesh)
            elif prim.IsA(UsdGeom.BasisCurves):
                mesh, sampling = self._curves(prim)
                self.meshes.append((prim, node, list(mesh.primitives), sampling))
                _add_mesh(node, mesh)
            elif prim.GetTypeName() in GPRIMS:
                _add_mesh(node, self._gprim(prim))
            elif prim.IsA(UsdGeom.Camera):
                node.camera = self._camera(prim)
            elif prim.IsA(UsdLux.DistantLight) or prim.IsA(UsdLux.SphereLight):
                node.light = self._light(prim)
            elif prim.HasAPI(UsdLux.LightAPI):
                self._warn(prim, f"{prim.GetTypeName()} has no punctual equivalent and is left out")
        except AssetError:
            raise
        except Exception as exc:  # a malformed attribute the library refuses
            raise AssetError(f"{prim.GetTypeName()} cannot be read ({_first_line(exc)})",
                             where=f"{self.where} {prim.GetPath()}") from None

    # -- meshes ---------------------------------------------------------------------------------
    def _mesh(self, prim) -> tuple[Mesh, np.ndarray]:
        """The mesh prim as a mesh, and each of its vertices' point (vertices are split per face corner
        where primvars vary per corner): one primitive, or one per GeomSubset bound to a material (and one
        of the faces no subset holds), sharing the vertices."""
        UsdGeom = self.UsdGeom
        mesh = UsdGeom.Mesh(prim)
        at = f"{self.where} {prim.GetPath()}"
        cached = mesh.GetPointsAttr().GetNumTimeSamples()
        if cached > 1:
            self._warn(prim, f"its points have {cached} time samples (a vertex cache), which have no equivalent; "
                       "the first is read")
        arrays = [mesh.GetPointsAttr().Get(self.at) or [], mesh.GetFaceVertexCountsAttr().Get(self.at) or [],
                  mesh.GetFaceVertexIndicesAttr().Get(self.at) or []]
        # Charged from the library's array lengths before any copy is made (a small crate file can declare
        # tens of millions of faces): the points, counts and indices as read, and their triangles.
        self._charge(24 * len(arrays[0]) + 8 * len(arrays[1]) + 20 * len(arrays[2]), at)
        points = np.array(arrays[0], np.float64).reshape(-1, 3)
        counts, indices = (np.array(a, np.int64) for a in arrays[1:])
        del arrays
        if not np.isfinite(points).all():
            bad = int(np.argmin(np.isfinite(points).all(axis=1)))
            raise AssetError(f"point {bad} of {len(points)} is not finite ({points[bad].tolist()})", where=at,
                             hint="fix the mesh where it was made")
        if counts.sum() != len(indices) or (len(counts) and counts.min() < 3) or \
                (len(indices) and (indices.min() < 0 or indices.max() >= len(points))):
            raise AssetError(f"faces of {int(counts.sum())} corners, {len(indices)} indices, {len(points)} points do "
                             "not fit together (a face needs 3 or more corners, an index a point)", where=at)
        holes = np.array(mesh.GetHoleIndicesAttr().Get(self.at) or [], np.int64)
        faces = np.arange(len(counts))  # each face's index in the file (holes are left out)
        if len(holes):
            self._warn(prim, f"{len(holes)} hole faces are left out of the control mesh")
            keep = np.ones(len(counts), bool)
            keep[holes[(holes >= 0) & (holes < len(counts))]] = False
            corner_face = np.repeat(np.arange(len(counts)), counts)
            indices, counts, faces = indices[keep[corner_face]], counts[keep], faces[keep]
        scheme = mesh.GetSubdivisionSchemeAttr().Get(self.at)
        subdivided = scheme == "catmullClark"
        if scheme not in ("catmullClark", "none"):
            self._warn(prim, f"the {scheme} scheme has no equivalent; the mesh is read as polygons")
        material = self._sided(self._material(prim), prim)
        left_handed = mesh.GetOrientationAttr().Get(self.at) == UsdGeom.Tokens.leftHanded
        attributes, corner, corner_data = self._primvars(mesh, prim, points, counts, indices, faces, subdivided)
        points_of = indices if corner is not None else np.arange(len(points))  # each vertex's point
        targets, names, subshapes = self._blend_shapes(prim, len(points), points_of)
        baked = {name: _plain(a.Get(self.at)) for name, a in _prefixed(prim, BAKED_OCCLUSION_PREFIX).items()}
        common = {"material": material, "name": _name(prim), "targets": targets, "baked_occlusion": baked or None}
        subsets = self.UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets()
        if subdivided:
            if subsets:
                self._warn(prim, f"{len(subsets)} material subsets of a subdivision surface have no equivalent; "
                           "it is drawn in the mesh's material")
            order = _reversed_faces(counts) if left_handed else slice(None)
            surface = self._subdivision(mesh, prim, counts, indices[order],
                                        {name: values[order] for name, values in corner_data.items()})
            parts = [Primitive(attributes, surface.triangulate(), subdivision=surface, **common)]
        else:
            triangles = fan_triangles(counts, corner if corner is not None else indices)
            if left_handed:  # its faces wind clockwise seen from their front: the engine's wind the other way
                triangles = np.ascontiguousarray(triangles[:, ::-1])
            parts = self._subset_primitives(subsets, faces, np.repeat(faces, counts - 2), attributes, triangles,
                                                 common)
        return self._morphed_mesh(parts, prim, names, subshapes), points_of

    def _morphed_mesh(self, parts: list, prim, names: list, subshapes: dict) -> Mesh:
        """A mesh of ``parts`` with its blend shapes' names, their weights at rest and their subshapes kept
        for the animation."""
        weights = np.zeros(len(names), np.float32) if names else None
        made = Mesh(parts, name=_name(prim), target_names=names, weights=weights)
        if subshapes:
            self.subshapes[id(made)] = subshapes
        return made

    def _subset_primitives(self, subsets, faces, triangle_face, attributes, triangles, common) -> list[Primitive]:
        """One primitive per material subset (its faces' triangles, in the subset's bound material) and
        one of the faces no subset holds (in the mesh's), over the same vertices; one primitive without
        subsets."""
        if not subsets:
            return [Primitive(attributes, triangles, **common)]
        parts, claimed = [], np.zeros(len(triangles), bool)
        for subset in subsets:
            chosen = np.isin(triangle_face, np.array(subset.GetIndicesAttr().Get(self.at) or [], np.int64))
            claimed |= chosen
            if chosen.any():
                material = self._sided(self._material(subset.GetPrim()), subset.GetPrim().GetParent())
                parts.append(Primitive(attributes, triangles[chosen], **{
                    **common, "material": material, "name": _name(subset.GetPrim())}))
        if not claimed.all():
            parts.append(Primitive(attributes, triangles[~claimed], **common))
        return parts

    def _gprim(self, prim) -> Mesh:
        """A Cube, Sphere, Cylinder, Cone or Capsule as a mesh of its size (its attributes, at their schema
        fallbacks where unauthored), about its axis, in its bound material and constant displayColor."""
        kind = prim.GetTypeName()

        def get(name: str):
            return prim.GetAttribute(name).Get(self.at)
        if kind == "Cube":
            shape = primitives.box((float(get("size")),) * 3)
        elif kind == "Sphere":
            shape = primitives.uv_sphere(float(get("radius")), GPRIM_SEGMENTS, GPRIM_SEGMENTS // 2)
        else:
            radius, height = float(get("radius")), float(get("height"))
            half = height / 2.0
            if radius <= 0 or height <= 0:
                raise AssetError(f"a {kind} of radius {radius:g} and height {height:g}", hint="give both above 0",
                                 where=f"{self.where} {prim.GetPath()}")
            if kind == "Cylinder":
                shape = primitives.cylinder(radius, height, GPRIM_SEGMENTS)
            elif kind == "Cone":
                shape = primitives.lathe([(0.0, -half), (radius, -half), (radius, -half), (0.0, half)], GPRIM_SEGMENTS)
            else:  # a capsule: a cylinder of the height between hemispheres of the radius
                arc = np.linspace(0.0, np.pi / 2, GPRIM_SEGMENTS // 4 + 1)
                bottom = np.c_[radius * np.sin(arc), -half - radius * np.cos(arc)]
                shape = primitives.lathe(np.r_[bottom, (bottom * [1, -1])[::-1]], GPRIM_SEGMENTS)
            shape = _about_axis(shape, str(get("axis")))
        attributes = {"POSITION": shape.positions.astype(np.float32), "NORMAL": shape.normals.astype(np.float32),
                      "TEXCOORD_0": shape.texcoords.astype(np.float32)}
        color = self.UsdGeom.PrimvarsAPI(prim).GetPrimvar("displayColor")
        if color and color.HasAuthoredValue() and len(color.ComputeFlattened(self.at) or []) >= 1:
            value = np.array(color.ComputeFlattened(self.at)[0], np.float32)
            attributes["COLOR_0"] = np.tile(value, (len(shape.positions), 1))
        primitive = Primitive(attributes, shape.indices, material=self._sided(self._material(prim), prim),
                              name=_name(prim))
        return Mesh([primitive], name=_name(prim))

    def _curves(self, prim) -> tuple[Mesh, object]:
        """BasisCurves along their points: linear curves through them, cubic ones (bezier, bspline,
        catmullRom; nonperiodic, periodic or pinned) sampled CURVE_STEPS times a segment on their basis, in
        the bound material, displayColor (constant, one a curve or one a point) and blend shapes; as
        camera-facing ribbons of their widths where they have widths (``vertex`` widths taken along the
        same basis, ``varying`` ones linearly from segment to segment, ``uniform`` a curve, ``constant``),
        else as lines a pixel wide. Returned with the sampling (a sparse matrix: each drawn vertex's
        weights of the points), through which point data reach the drawn vertices."""
        from scipy import sparse
        curves = self.UsdGeom.BasisCurves(prim)
        at = f"{self.where} {prim.GetPath()}"
        points = np.array(curves.GetPointsAttr().Get(self.at) or [], np.float64).reshape(-1, 3)
        counts = np.array(curves.GetCurveVertexCountsAttr().Get(self.at) or [], np.int64)
        if counts.sum() != len(points) or (len(counts) and counts.min() < 2):
            raise AssetError(f"curve vertex counts adding up to {int(counts.sum())} for {len(points)} points",
                             where=at, hint="each curve needs two or more points, and the counts all of them")
        kind, basis, wrap = (str(a.Get(self.at)) for a in (curves.GetTypeAttr(), curves.GetBasisAttr(),
                                                            curves.GetWrapAttr()))
        widths = self._curve_widths(curves, counts, kind, basis, wrap)
        self._charge((24 if widths is None else 80) * len(points) * CURVE_STEPS, at)  # a ribbon: 2 vertices a point
        samplings = [curve_sampling(count, kind, basis, wrap, at) for count in counts.tolist()]
        first = (np.cumsum(counts) - counts).tolist()
        lines = [sampling @ points[start:start + len(sampling.T)] for sampling, start in zip(samplings, first)]
        ribbons = widths is not None and bool(lines)
        if ribbons:
            if widths[0] == "points":  # through the basis with the points
                sampled_widths = [sampling @ width for sampling, width in zip(samplings, widths[1])]
            else:  # linearly from one segment's end to the next's
                ends = [np.r_[end, end[:1]] if wrap == "periodic" else end for end in widths[1]]
                sampled_widths = [np.interp(np.linspace(0.0, 1.0, len(line)), np.linspace(0.0, 1.0, len(end)), end)
                                  for line, end in zip(lines, ends)]
            attributes, indices = curve_ribbons(lines, [np.abs(width) for width in sampled_widths])
        else:
            sizes = [len(line) for line in lines]
            pairs = [base + np.c_[np.arange(size - 1), np.arange(1, size)]
                     for base, size in zip(np.cumsum(sizes) - sizes, sizes)]
            attributes = {"POSITION": (np.concatenate(lines) if lines else np.zeros((0, 3))).astype(np.float32)}
            indices = np.concatenate(pairs).reshape(-1).astype(np.uint32) if pairs else np.zeros(0, np.uint32)
        sampling = sparse.block_diag(samplings, format="csr") if samplings else sparse.csr_matrix((0, 0))
        if ribbons:  # two vertices a sample
            sampling = sampling[np.repeat(np.arange(sampling.shape[0]), 2)]
        color = self._curve_colors(prim, counts, sampling)
        if color is not None:
            attributes["COLOR_0"] = color
        targets, names, subshapes = self._blend_shapes(prim, len(points), sampling)
        primitive = Primitive(attributes, indices, mode="triangles" if ribbons else "lines",
                              material=self._sided(self._material(prim), prim), name=_name(prim), targets=targets)
        return self._morphed_mesh([primitive], prim, names, subshapes), sampling

    def _curve_colors(self, prim, counts: np.ndarray, sampling) -> np.ndarray | None:
        """The curves' displayColor at their drawn vertices (RGBA): one for all, one a curve, or one a
        point taken through the basis; None where it has none (or one of another interpolation, warned)."""
        color = self.UsdGeom.PrimvarsAPI(prim).GetPrimvar("displayColor")
        if not color or not color.HasAuthoredValue():
            return None
        values = np.array(color.ComputeFlattened(self.at) or [], np.float64).reshape(-1, 3)
        interpolation, Tokens = color.GetInterpolation(), self.UsdGeom.Tokens
        if interpolation == Tokens.constant and len(values):
            per_point = np.tile(values[:1], (int(counts.sum()), 1))
        elif interpolation == Tokens.uniform and len(values) == len(counts):
            per_point = np.repeat(values, counts, axis=0)
        elif interpolation == Tokens.vertex and len(values) == counts.sum():
            per_point = values
        else:
            self._warn(prim, f"{len(values)} {interpolation} display colours fit none of its {len(counts)} curves' "
                       f"{int(counts.sum())} points; drawn without them")
            return None
        drawn = sampling @ per_point
        return np.c_[drawn, np.ones(len(drawn))].astype(np.float32)

    def _curve_widths(self, curves, counts, kind: str, basis: str, wrap: str) -> tuple | None:
        """The curves' widths, or None where they have none: ("points", each curve's one a control
        point, to go through its basis with the points: ``vertex`` as they are, ``uniform`` one a
        curve, ``constant`` one for all), or ("segments", each curve's one a segment's end:
        ``varying``)."""
        attribute = curves.GetWidthsAttr()
        if not attribute.HasAuthoredValue():
            return None
        given = np.array(attribute.Get(self.at), np.float64).reshape(-1)
        interpolation = curves.GetWidthsInterpolation()
        first = np.cumsum(counts) - counts
        Tokens = self.UsdGeom.Tokens
        if interpolation == Tokens.constant and len(given) >= 1:
            return "points", [np.full(count, given[0]) for count in counts.tolist()]
        if interpolation == Tokens.uniform and len(given) == len(counts):
            return "points", [np.full(count, width) for count, width in zip(counts.tolist(), given)]
        if interpolation == Tokens.vertex and len(given) == counts.sum():
            return "points", [given[start:start + count] for start, count in zip(first.tolist(), counts.tolist())]
        if interpolation == Tokens.varying:
            ends = [count if kind == "linear" else cubic_segments(count, basis, wrap) + (wrap != "periodic")
                    for count in counts.tolist()]
            if len(given) == sum(ends):
                spans = (np.cumsum(ends) - ends).tolist()
                return "segments", [given[span:span + end] for span, end in zip(spans, ends)]
        self._warn(curves.GetPrim(), f"{len(given)} {interpolation} widths fit none of its {len(counts)} curves' "
                   f"{int(counts.sum())} points; drawn as lines")
        return None

    def _sided(self, material: Material | None, prim) -> Material | None:
        """``material``, or where the gprim is doubleSided and it is not, a double-sided copy of it (glTF's
        default material for none), one for every prim that asks."""
        if not self.UsdGeom.Gprim(prim).GetDoubleSidedAttr().Get(self.at) or \
                (material is not None and material.double_sided):
            return material
        key = f"{id(material)} double sided"
        if key not in self.materials:
            self.materials[key] = Material("pbr", double_sided=True, name="double sided") if material is None else \
                Material(material.surface, dict(material.params.items()), dict(material.textures),
                         alpha_mode=material.alpha_mode, alpha_cutoff=material.alpha_cutoff, double_sided=True,
                         cast_shadows=material.cast_shadows, point_size=material.point_size, name=material.name,
                         extras=material.extras)
        return self.materials[key]

    def _blend_shapes(self, prim, count: int, points_of) -> tuple[list, list, dict]:
        """The mesh's blend shapes as morph targets (dense displacements of every vertex; normal offsets
        too), their names, and the subshapes of those with inbetweens: each inbetween is a target of its
        own (named ``shape:inbetween``), and ``{shape: (levels, targets)}`` gives the subshapes' weights,
        sorted, the rest shape's 0 among them, and their targets (-1: the rest shape), from which
        _target_weights reaches them piecewise as USD does (io/usd_inbetweens.py)."""
        from pxr import UsdSkel
        if not prim.HasAPI(UsdSkel.BindingAPI):
            return [], [], {}
        binding = UsdSkel.BindingAPI(prim)
        paths = binding.GetBlendShapeTargetsRel().GetTargets()
        shape_names = [str(n) for n in (binding.GetBlendShapesAttr().Get(self.at) or [])]
        at = f"{self.where} {prim.GetPath()}"
        if len(shape_names) != len(paths):
            raise AssetError(f"{len(shape_names)} blend shape names for {len(paths)} blend shape targets", where=at)
        targets, names, subshapes = [], [], {}
        for path, shape_name in zip(paths, shape_names):
            shape = UsdSkel.BlendShape(self.stage.GetPrimAtPath(path))
            if not shape:
                raise AssetError(f"blend shape target {path} is not a BlendShape", where=at)
            chosen = shape.GetPointIndicesAttr().Get(self.at)
            chosen = np.arange(count) if chosen is None or len(chosen) == 0 else np.array(chosen, np.int64)
            if len(chosen) and (chosen.min() < 0 or chosen.max() >= count):
                raise AssetError(f"blend shape {path.name} has point indices outside its mesh's {count} points",
                                 where=at)
            primary = len(targets)
            targets.append(self._blend_target(shape.GetOffsetsAttr().Get(self.at),
                                              shape.GetNormalOffsetsAttr().Get(self.at), chosen, count, points_of,
                                              f"blend shape {path.name}", at))
            names.append(shape_name)
            levels = {0.0: -1, 1.0: primary}
            for inbetween in shape.GetInbetweens():
                level = inbetween.GetWeight()
                label = inbetween.GetAttr().GetBaseName()
                if level is None or min(abs(level), abs(level - 1.0)) <= INBETWEEN_EPSILON:
                    self._warn(prim, f"blend shape {path.name}'s inbetween {label} has weight {level}, which is "
                               "not an inbetween's; it is skipped (as UsdSkel skips it)")
                    continue
                levels[float(level)] = len(targets)
                targets.append(self._blend_target(inbetween.GetOffsets(), inbetween.GetNormalOffsets(), chosen,
                                                  count, points_of, f"blend shape {path.name}'s inbetween {label}", at))
                names.append(f"{shape_name}:{label}")
            if len(levels) > 2:
                order = sorted(levels)
                subshapes[shape_name] = (np.array(order), [levels[level] for level in order])
        return targets, names, subshapes

    def _blend_target(self, offsets, normal_offsets, chosen: np.ndarray, count: int, points_of, what: str,
                      at: str) -> dict:
        """One (sub)shape's morph target: its offsets (and normal offsets) at the ``chosen`` of ``count``
        points made dense over every vertex (``points_of``: each vertex's point, or a sampling: _gathered)."""
        moved = {name: np.array(values or [], np.float64).reshape(-1, 3)
                 for name, values in (("POSITION", offsets), ("NORMAL", normal_offsets))}
        authored = {name: len(values) for name, values in moved.items() if len(values)}  # normals alone will do
        if any(n != len(chosen) for n in authored.values()):
            raise AssetError(f"{what} has {authored or 'no'} offsets for {len(chosen)} point indices of {count} "
                             "points", where=at)
        self._charge(count * 24, at)
        target = {}
        for name, values in authored.items():
            dense = np.zeros((count, 3))
            dense[chosen] = moved[name]
            target[name] = _gathered(points_of, dense).astype(np.float32)
        return target

    def _primvars(self, mesh, prim, points, counts, indices, faces, subdivided: bool):
        """The POSITION, NORMAL, TEXCOORD_0/1 and COLOR_0 attributes; for a polygon mesh with face-varying
        or per-face (uniform) data, split per face corner (returning the corners' vertex numbering), else
        per point; and a subdivision surface's per-face or face-varying data it carries one value a face
        corner (FACE_VARYING: a colour a face), by attribute. ``faces``: the file's index of each face kept."""
        UsdGeom = self.UsdGeom
        api = UsdGeom.PrimvarsAPI(prim)
        wanted = {}
        normals = mesh.GetNormalsAttr()
        given = np.asarray(normals.Get(self.at)) if normals.HasAuthoredValue() else None
        if given is not None and (given.ndim != 2 or given.shape[1] != 3 or given.dtype.kind != "f"):
            self._warn(prim, f"its normals hold {given.dtype} {given.shape}, not 3-vectors; they are dropped (the "
                       "renderer computes them from the faces)")
        elif given is not None:
            wanted["NORMAL"] = (given.astype(np.float64), mesh.GetNormalsInterpolation())
        own = [(primvar.GetPrimvarName(), str(primvar.GetPrimvarName()).removeprefix(PARAMETER_PREFIX))
               for primvar in api.GetPrimvarsWithAuthoredValues()
               if str(primvar.GetPrimvarName()).startswith(f"{PARAMETER_PREFIX}_")]  # usd_write's _NAME attributes
        for name, attribute in [("st", "TEXCOORD_0"), ("st1", "TEXCOORD_1"), ("displayColor", "COLOR_0")] + own:
            primvar = api.GetPrimvar(name)
            if primvar and primvar.HasAuthoredValue():
                values = np.array(primvar.ComputeFlattened(self.at), np.float64)
                values, interp = values.reshape(len(values), -1), primvar.GetInterpolation()
                if interp == UsdGeom.Tokens.uniform and len(values) > int(faces.max(initial=-1)):
                    values = values[faces]  # one a face the mesh keeps (holes are left out)
                wanted[attribute] = (values, interp)
        per_corner = (UsdGeom.Tokens.faceVarying,) if subdivided else (UsdGeom.Tokens.faceVarying, UsdGeom.Tokens.uniform)
        face_varying = any(interp in per_corner for _, interp in wanted.values())
        corner_data = {}  # a subdivision surface's data one value a face corner (SubdivisionSurface.face_varying)
        if subdivided:
            for name, (values, interp) in list(wanted.items()):
                if interp == UsdGeom.Tokens.uniform and name in FACE_VARYING:
                    corner_data[name] = self._expand(values, interp, counts, indices, prim, name)
                    del wanted[name]
                if interp != UsdGeom.Tokens.faceVarying:
                    continue
                per_point = np.full((len(points), values.shape[1]), np.nan)
                per_point[indices] = values[:len(indices)]
                if np.allclose(values[:len(indices)], per_point[indices]) and not np.isnan(per_point).any():
                    wanted[name] = (per_point, UsdGeom.Tokens.vertex)
                elif name in FACE_VARYING:
                    corner_data[name] = self._expand(values, interp, counts, indices, prim, name)
                    del wanted[name]
                else:
                    self._warn(prim, f"{name} varies across the faces of a vertex; a subdivision surface takes one "
                               f"value a vertex (face-varying only for {tuple(FACE_VARYING)}), so it is dropped")
                    del wanted[name]
            face_varying = False
            corner_data = _finish(corner_data)
        corners = len(indices)
        if face_varying:  # one vertex a face corner
            attributes = {"POSITION": points[indices].astype(np.float32)}
            for name, (values, interp) in wanted.items():
                attributes[name] = self._expand(values, interp, counts, indices, prim, name)
            return _finish(attributes), np.arange(corners), corner_data
        attributes = {"POSITION": points.astype(np.float32)}
        for name, (values, interp) in wanted.items():
            if interp in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.varying) and len(values) == len(points):
                attributes[name] = values.astype(np.float32)
            elif interp == UsdGeom.Tokens.constant and len(values) >= 1:
                attributes[name] = np.repeat(values[:1], len(points), axis=0).astype(np.float32)
            elif interp == UsdGeom.Tokens.uniform:
                self._warn(prim, f"{name} is one value a face, which a subdivision surface carries only for "
                           f"{tuple(FACE_VARYING)} (it takes one value a vertex); it is dropped")
            else:
                self._warn(prim, f"{name} has {len(values)} {interp} values for {len(points)} points; it is dropped")
        return _finish(attributes), None, corner_data

    def _expand(self, values, interp, counts, indices, prim, name: str) -> np.ndarray:
        """A primvar as one value a face corner."""
        UsdGeom = self.UsdGeom
        corners = len(indices)
        if interp == UsdGeom.Tokens.faceVarying and len(values) == corners:
            return values.astype(np.float32)
        if interp in (UsdGeom.Tokens.vertex, UsdGeom.Tokens.varying):
            return values[indices].astype(np.float32)
        if interp == UsdGeom.Tokens.uniform and len(values) == len(counts):
            return np.repeat(values, counts, axis=0).astype(np.float32)
        if interp == UsdGeom.Tokens.constant:
            return np.repeat(values[:1], corners, axis=0).astype(np.float32)
        raise AssetError(f"{name} has {len(values)} {interp} values, which fit neither the points nor the corners",
                         where=f"{self.where} {prim.GetPath()}")

    def _subdivision(self, mesh, prim, counts, indices, face_varying: dict) -> SubdivisionSurface:
        """The control mesh with its creases (chains of edges, a sharpness a chain or an edge), corners
        and boundary rule, drawn as its limit surface (adaptive: tessellated to the view), as USD means a
        catmullClark mesh; the engine's writer's ``demoengine:adaptive`` and ``demoengine:level`` say
        otherwise where it wrote a uniformly refined surface."""
        crease_indices = np.array(mesh.GetCreaseIndicesAttr().Get(self.at) or [], np.int64)
        lengths = np.array(mesh.GetCreaseLengthsAttr().Get(self.at) or [], np.int64)
        sharpness = np.array(mesh.GetCreaseSharpnessesAttr().Get(self.at) or [], np.float64)
        at = f"{self.where} {prim.GetPath()}"
        if lengths.sum() != len(crease_indices) or (len(lengths) and lengths.min() < 2):
            raise AssetError(f"crease lengths {lengths.tolist()} do not divide {len(crease_indices)} crease indices "
                             "into chains of two or more", where=at)
        edges = sum(int(n) - 1 for n in lengths)
        if len(sharpness) not in (len(lengths), edges):
            raise AssetError(f"{len(sharpness)} crease sharpnesses for {len(lengths)} creases of {edges} edges",
                             where=at, hint="give one a crease or one an edge")
        pairs, values, start, edge = [], [], 0, 0
        for crease, length in enumerate(lengths):
            chain = crease_indices[start:start + length]
            for a, b in zip(chain[:-1], chain[1:]):
                pairs.append((a, b))
                values.append(sharpness[crease] if len(sharpness) == len(lengths) else sharpness[edge])
                edge += 1
            start += length
        corners = np.array(mesh.GetCornerIndicesAttr().Get(self.at) or [], np.int64)
        corner_sharpness = np.array(mesh.GetCornerSharpnessesAttr().Get(self.at) or [], np.float64)
        if len(corners) != len(corner_sharpness):
            raise AssetError(f"{len(corners)} corners and {len(corner_sharpness)} corner sharpnesses", where=at)
        rule = mesh.GetInterpolateBoundaryAttr().Get(self.at)
        if rule == "none":
            self._warn(prim, "interpolateBoundary none (boundary faces not drawn) has no equivalent; read as edgeOnly")
        adaptive, level = prim.GetAttribute(ADAPTIVE_ATTRIBUTE), prim.GetAttribute(LEVEL_ATTRIBUTE)
        adaptive = bool(adaptive.Get()) if adaptive and adaptive.HasAuthoredValue() else True
        if face_varying and not adaptive:  # drawn as its cage, in its vertices' data
            self._warn(prim, f"{sorted(face_varying)} one a face corner: the surface is not adaptive (drawn as its "
                       "cage, which takes one value a vertex), so they are dropped")
            face_varying = {}
        level = int(level.Get()) if level and level.HasAuthoredValue() else 2
        return SubdivisionSurface(counts, indices, np.array(pairs, np.int64).reshape(-1, 2), np.array(values),
                                  corners, corner_sharpness, boundary=BOUNDARY_RULES.get(rule, "edge_and_corner"),
                                  adaptive=adaptive, level=level, face_varying=face_varying)

    # -- skeletons -----------------------------------------------------------------------------
    def _skins(self) -> None:
        """Every skinned mesh's joints and weights (the strongest MAX_INFLUENCES of a point's, made to
        add up to one), its skeleton's joints as nodes under the skeleton's, its skin, and the
        skeleton's animation as channels on the joints."""
        from pxr import UsdSkel
        roots = [p for p in self.stage.Traverse() if p.IsA(UsdSkel.Root)]
        if not roots:
            return
        cache = UsdSkel.Cache()
        for root in roots:
            cache.Populate(UsdSkel.Root(root), self.Usd.PrimDefaultPredicate)
        skeletons: dict[str, tuple] = {}
        weighted: list[Node] = []  # nodes whose weights are read (a node's primitives share them)
        for prim, node, drawn, points_of in self.meshes:
            query = cache.GetSkinningQuery(prim)
            if not query or not (query.HasJointInfluences() or query.HasBlendShapes()):
                continue
            skeleton = UsdSkel.BindingAPI(prim).GetInheritedSkeleton()
            at = f"{self.where} {prim.GetPath()}"
            if not skeleton:
                self._warn(prim, "it is bound to no skeleton; it is drawn unskinned and unmorphed")
                continue
            key = str(skeleton.GetPath())
            if key not in skeletons:
                skeletons[key] = self._skeleton(skeleton, cache.GetSkelQuery(skeleton))
            joints, order, binds, source = skeletons[key]
            if drawn[0].targets and source and node not in weighted:
                weighted.append(node)
                self._blend_weights(source, node)
            if not query.HasJointInfluences():
                continue
            count = len(self.UsdGeom.PointBased(prim).GetPointsAttr().Get(self.at) or [])
            indices, weights = query.ComputeVaryingJointInfluences(count)
            per_point = query.GetNumInfluencesPerComponent()
            index = np.array(indices, np.int64).reshape(count, per_point)
            weight = np.array(weights, np.float64).reshape(count, per_point)
            local = query.GetJointOrder()
            if local:  # the mesh names its own joint order: to the skeleton's
                lookup = {str(j): k for k, j in enumerate(order)}
                missing = [str(j) for j in local if str(j) not in lookup]
                if missing:
                    raise AssetError(f"the mesh binds joint {missing[0]!r}, which its skeleton lacks", where=at)
                index = np.array([lookup[str(j)] for j in local], np.int64)[index]
            if len(joints) and (index.min() < 0 or index.max() >= len(joints)):
                raise AssetError(f"joint indices reach {int(index.max())}; the skeleton has {len(joints)} joints",
                                 where=at)
            index, weight = _strongest(index, weight)
            if per_point > MAX_INFLUENCES:
                self._warn(prim, f"{per_point} joints a point: the strongest {MAX_INFLUENCES} are kept, their "
                           "weights scaled to add up to one")
            index, weight = _drawn_influences(points_of, index, weight)
            for k in range(index.shape[1] // 4):
                joints_k = index[:, 4 * k:4 * k + 4].astype(np.uint16)
                weights_k = weight[:, 4 * k:4 * k + 4].astype(np.float32)
                for primitive in drawn:  # a mesh's subsets share its vertices: one array each
                    primitive.set_attribute(f"JOINTS_{k}", joints_k)
                    primitive.set_attribute(f"WEIGHTS_{k}", weights_k)
            geometry = np.array(query.GetGeomBindTransform(), np.float64).T
            node.skin = Skin(joints, np.linalg.inv(binds) @ geometry, skeleton=joints[0] if joints else None,
                             name=skeleton.GetPrim().GetName(), method=self._skinning_method(prim, query))

    def _skinning_method(self, prim, query) -> str:
        """The mesh's ``skel:skinningMethod`` as the engine's (classicLinear: linear; an unknown one is
        skinned linearly, with a warning)."""
        method = str(query.GetSkinningMethod())
        if method not in USD_SKINNING_METHODS:
            self._warn(prim, f"skinning method {method!r} is not one of {tuple(USD_SKINNING_METHODS)}; it is "
                       "skinned linearly")
        return USD_SKINNING_METHODS.get(method, "linear")

    def _skeleton(self, skeleton, query) -> tuple[list, list, np.ndarray, object]:
        """A skeleton's joints as nodes under its own (at their rest transforms, named by its jointNames),
        its joint order, its bind transforms (J, 4, 4) and its animation's query (its joint motion read
        into the scene's animation)."""
        holder = self.node_at.get(str(skeleton.GetPath()))
        order = [str(j) for j in query.GetJointOrder()]
        parents = list(query.GetTopology().GetParentIndices())
        binds = np.array([np.array(m, np.float64).T for m in (skeleton.GetBindTransformsAttr().Get(self.at) or [])])
        at = f"{self.where} {skeleton.GetPath()}"
        if len(binds) != len(order):
            raise AssetError(f"{len(binds)} bind transforms for {len(order)} joints", where=at)
        rest = skeleton.GetRestTransformsAttr().Get(self.at)
        if rest is not None and len(rest) == len(order):
            local = [np.array(m, np.float64).T for m in rest]
        else:  # from the bind pose: a joint's bind transform relative to its parent's
            local = [binds[j] if p < 0 else np.linalg.inv(binds[p]) @ binds[j] for j, p in enumerate(parents)]
        names = [str(n) for n in (skeleton.GetJointNamesAttr().Get(self.at) or [])]
        if len(names) != len(order):  # no jointNames (or not one a joint): the joint paths' last elements
            names = [path.rsplit("/", 1)[-1] for path in order]
        joints = []
        for j, (name, parent) in enumerate(zip(names, parents)):
            translation, rotation, scale = decompose(local[j])
            joint = Node(name, translation=translation, rotation=rotation, scale=scale)
            parent_node = joints[parent] if parent >= 0 else holder
            if parent_node is not None:
                parent_node.add(joint)
            joints.append(joint)
        source = query.GetAnimQuery()
        if source:
            self.animation.name = self.animation.name or source.GetPrim().GetName()
            self._joint_motion(source, order, joints)
        return joints, order, binds, source

    def _joint_motion(self, source, order: list, joints: list) -> None:
        """The skeleton animation's joint translations, rotations and scales (as authored, at each of its
        time samples) as channels on the joints it animates; an animation of untimed values is one pose,
        set on the joints."""
        lookup = {path: k for k, path in enumerate(order)}
        animated = [lookup.get(str(j)) for j in source.GetJointOrder()]
        times = list(source.GetJointTransformTimeSamples())
        if not times:
            posed = source.ComputeJointLocalTransformComponents(self.at)
            if posed and len(posed[0]) == len(animated):
                parts = [np.array(part, np.float64) for part in posed]
                for column, j in enumerate(animated):
                    if j is not None:
                        joints[j].translation, joints[j].rotation, joints[j].scale = (p[column] for p in parts)
            return
        samples = [source.ComputeJointLocalTransformComponents(t) for t in times]
        seconds = self._seconds(times)
        columns = [column for column, j in enumerate(animated) if j is not None]
        targets = [joints[animated[column]] for column in columns]
        for part, path in enumerate(TRANSFORM_PATHS):
            values = np.array([np.array(sample[part], np.float64) for sample in samples])  # (times, joints, width)
            keys = continuous_quaternions(values[:, columns]) if part == 1 else values[:, columns]
            self._keyed_tracks(seconds, keys, targets, path, source.GetPrim().GetPath())

    def _seconds(self, times) -> np.ndarray:
        """Time codes as seconds (at the stage's time codes per second, from its start time code)."""
        return (np.array(times, np.float64) - self.stage.GetStartTimeCode()) / self.stage.GetTimeCodesPerSecond()

    def _blend_weights(self, source, node: Node) -> None:
        """The skeleton animation's blend shape weights for the node's mesh (by name): a weights channel
        where they have time samples, else the mesh's weights."""
        order = [str(n) for n in source.GetBlendShapeOrder()]
        if not order:
            return
        names = node.mesh.target_names
        subshapes = self.subshapes.get(id(node.mesh), {})
        times = list(source.GetBlendShapeWeightTimeSamples())
        if len(times) > 1 and subshapes:  # keyed again where a weight crosses a subshape's
            keyed = np.array([source.ComputeBlendShapeWeights(t) for t in times], np.float64)
            for name, (levels, _) in subshapes.items():
                if name in order:
                    times = list(crossing_times(times, keyed[:, order.index(name)], levels))
        values = np.zeros((max(len(times), 1), len(names)))
        for k, t in enumerate(times or [self.Usd.TimeCode.Default()]):
            weights = dict(zip(order, source.ComputeBlendShapeWeights(self.Usd.TimeCode(t) if times else t)))
            values[k] = _target_weights(weights, names, subshapes)
        if times:
            self._keyed(self._seconds(times), values, node, "weights", source.GetPrim().GetPath())
        else:
            node.mesh.weights = values[0].astype(np.float32)

    # -- materials, cameras, lights -------------------------------------------------------------
    def _material(self, prim) -> Material | None:
        UsdShade = self.UsdShade
        bound, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
        if not bound:
            return None
        key = str(bound.GetPath())
        if key in self.materials:
            return self.materials[key]
        params, textures = {}, {}
        shader = bound.ComputeSurfaceSource()[0]
        if shader and shader.GetIdAttr().Get() == "UsdPreviewSurface":
            def value(name, default):
                found = shader.GetInput(name)
                if not found:
                    return default
                connected = found.GetConnectedSources()[0] if found.HasConnectedSource() else []
                if connected:
                    return connected[0]
                got = found.Get(self.at)
                return default if got is None else got
            diffuse = value("diffuseColor", (0.18, 0.18, 0.18))
            opacity = value("opacity", 1.0)
            opacity = 1.0 if isinstance(opacity, UsdShade.ConnectionSourceInfo) else float(opacity)
            linked = isinstance(diffuse, UsdShade.ConnectionSourceInfo)
            params["base_color"] = (*(float(c) for c in ((1.0,) * 3 if linked else diffuse)), opacity)
            for ours, (usd, default) in PREVIEW_FLOATS.items():
                got = value(usd, default)
                if not isinstance(got, UsdShade.ConnectionSourceInfo):
                    params[ours] = float(got)
            emissive = value("emissiveColor", (0.0, 0.0, 0.0))
            if not isinstance(emissive, UsdShade.ConnectionSourceInfo):
                params["emissive"] = tuple(float(c) for c in emissive)
            self._preview_textures(bound, value, params, textures)
        extra = {name: a for name, a in _prefixed(bound.GetPrim(), PARAMETER_PREFIX).items()
                 if not a.GetName().startswith(STATE_PREFIX)}
        surface = str(extra.pop("surface").Get(self.at)) if "surface" in extra else "pbr"
        if surface != "pbr":  # the preview is its stand-in for other viewers
            params, textures = {}, {}
        else:  # what the preview has no input for, of the pbr surface's own parameters
            extra = {name: a for name, a in extra.items() if name in {p.name for p in PBR.params}}
        params.update({name: _plain(a.Get(self.at)) for name, a in extra.items()})
        textures.update(self._named_textures(bound, surface, read=set(textures)))
        preview = shader if shader and shader.GetIdAttr().Get() == "UsdPreviewSurface" else None
        material = Material(surface, params, textures, name=_name(bound.GetPrim()),
                            **self._material_state(bound.GetPrim(), preview))
        self.materials[key] = material
        for name, attribute in extra.items():
            self._samples(attribute, material, f"params/{name}")
        if surface == "pbr" and preview is not None:
            opacity = shader.GetPrim().GetAttribute("inputs:opacity")

            def with_alpha(color, t):
                """The diffuse colour at ``t`` with the opacity at ``t`` (1 where it has none)."""
                alpha = opacity.Get(t)
                return (*color, 1.0 if alpha is None else float(alpha))
            for path, (name, _) in PREVIEW_INPUTS.items():
                self._samples(shader.GetPrim().GetAttribute(name), material, path,
                              with_alpha if path == "params/base_color" else None)
        return material

    def _preview_textures(self, bound, value, params: dict, textures: dict) -> None:
        """The pbr texture slots a UsdPreviewSurface's inputs read (PREVIEW_TEXTURES), each with its
        coordinate set, transform and wrap, and the factors its scale and bias carry; metallic and
        roughness from other than one texture's G and B (glTF's one map) are said and read as values."""
        UsdShade = self.UsdShade
        for slot, (feeds, _) in PREVIEW_TEXTURES.items():
            sources = [(value(name, None), output) for name, output in feeds]
            linked = [(s, output) for s, output in sources if isinstance(s, UsdShade.ConnectionSourceInfo)]
            if not linked:
                continue
            prims = {str(s.source.GetPath()) for s, _ in linked}
            if len(linked) != len(feeds) or len(prims) > 1 or any(str(s.sourceName) != out for s, out in linked):
                self._warn(bound.GetPrim(), f"{' and '.join(n for n, _ in feeds)} read from other than one "
                           f"texture's {'/'.join(o for _, o in feeds)} have no pbr equivalent; read as values")
                continue
            read = self._texture_ref(linked[0][0].source, PREVIEW_TEXTURES[slot][1] == "sRGB")
            if read is not None:
                textures[slot], scale, bias = read
                params.update(slot_params(slot, scale, bias, params["base_color"][3]))

    def _material_state(self, prim, preview) -> dict:
        """The material's alpha mode and cutoff and its shadow casting: the engine's own where it wrote
        them (``demoengine:state:``), else what a UsdPreviewSurface says (an opacityThreshold above 0: a
        mask at it; an opacity below 1 or read from a texture: blended)."""
        state = {name: _plain(a.Get(self.at)) for name, a in _prefixed(prim, STATE_PREFIX).items()}
        if "alpha_mode" not in state and preview is not None:
            threshold = float(self._input(preview, "opacityThreshold", 0.0))
            opacity = preview.GetInput("opacity")
            translucent = opacity and (opacity.HasConnectedSource() or float(self._input(preview, "opacity", 1.0)) < 1)
            if threshold > 0:
                state.update(alpha_mode="mask", alpha_cutoff=threshold)
            elif translucent:
                state["alpha_mode"] = "blend"
        return {name: state[name] for name in ("alpha_mode", "alpha_cutoff", "cast_shadows") if name in state}

    def _named_textures(self, bound, surface: str, read: set) -> dict:
        """A surface's textures that the UsdUVTextures under its material named after its slots hold (as
        usd_write writes them), each in the colour space its sourceColorSpace says; not the slots ``read``
        already (the preview's own, read through its inputs)."""
        found = find_surface(surface)
        slots = {slot.name for slot in found.textures} - read if found is not None else set()
        textures = {}
        for child in bound.GetPrim().GetChildren():
            if child.GetName() in slots:
                srgb = str(self._input(self.UsdShade.Shader(child), "sourceColorSpace", "sRGB")) != "raw"
                read = self._texture_ref(child, srgb)
                if read is not None:
                    textures[child.GetName()] = read[0]
        return textures

    def _texture_ref(self, shader_prim, srgb: bool):
        """A UsdUVTexture as a TextureRef (its file, coordinate set, UsdTransform2d and wrap) with its
        scale and bias, or None where it is another shader."""
        UsdShade = self.UsdShade
        texture = self._texture(shader_prim, srgb)
        if texture is None:
            return None
        shader = UsdShade.Shader(shader_prim)
        fields, set_index = {}, 0
        source = self._upstream(shader, "st")
        if source and source.GetIdAttr().Get() == "UsdTransform2d":
            fields = gltf_transform(self._input(source, "rotation", 0.0), self._input(source, "scale", (1.0, 1.0)),
                                    self._input(source, "translation", (0.0, 0.0)))
            source = self._upstream(source, "in")
        if source and source.GetInput("varname"):
            name = str(self._input(source, "varname", "st"))
            set_index = TEXCOORD_PRIMVARS.index(name) if name in TEXCOORD_PRIMVARS else 0
        wraps = [str(self._input(shader, axis, "repeat")) for axis in ("wrapS", "wrapT")]
        sampler = TextureSampler(wrap_s=_WRAPS.get(wraps[0], "repeat"), wrap_t=_WRAPS.get(wraps[1], "repeat"))
        ref = TextureRef(texture, sampler=sampler, texcoord=set_index, **fields)
        return ref, tuple(self._input(shader, "scale", (1.0,) * 4)), tuple(self._input(shader, "bias", (0.0,) * 4))

    def _input(self, shader, name: str, default):
        """A shader input's value at the read time, or ``default`` where it has none."""
        found = shader.GetInput(name)
        value = found.Get(self.at) if found else None
        return default if value is None else value

    def _upstream(self, shader, name: str):
        """The shader a shader's input is connected to, or None."""
        found = shader.GetInput(name)
        sources = found.GetConnectedSources()[0] if found and found.HasConnectedSource() else []
        return self.UsdShade.Shader(sources[0].source) if sources else None

    def _texture(self, shader_prim, srgb: bool = True) -> Texture | None:
        UsdShade = self.UsdShade
        shader = UsdShade.Shader(shader_prim)
        if shader.GetIdAttr().Get() != "UsdUVTexture":
            return None
        file_input = shader.GetInput("file")
        asset = file_input.Get(self.at) if file_input else None
        if asset is None:
            return None
        return self._image(asset, f"{self.where} {shader_prim.GetPath()}", srgb)

    def _image(self, asset, at: str, srgb: bool) -> Texture:
        """The image an asset path names, inside the asset's folder or package (unless trusted), charged to
        the budget, one texture however many read it in one colour space."""
        if not asset.resolvedPath:
            raise AssetError(f"texture {asset.path} does not exist", where=at)
        resolved = asset.resolvedPath
        container = Path(resolved.split("[", 1)[0])  # a file, or the .usdz package that holds it
        if not container.resolve().is_file():  # a FIFO would block the read forever
            raise AssetError(f"texture {asset.path} is not a regular file (a pipe, a device or a folder)", where=at)
        if not self.options.allow_outside and container.resolve() != self.source.resolve() and \
                self.source.resolve().parent not in container.resolve().parents:
            raise AssetError(f"texture {asset.path} is outside the asset's folder", where=at,
                             hint="LoadOptions(allow_outside=True) for trusted files")
        from pxr import Ar
        opened = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved))  # inside a package too
        if opened is None:
            raise AssetError(f"texture {asset.path} cannot be read", where=at)
        self._charge(opened.GetSize(), at)
        data = bytes(opened.GetBuffer())
        mime = "image/jpeg" if asset.path.lower().endswith((".jpg", ".jpeg")) else "image/png"
        key = (resolved, srgb)  # a file several inputs read (metallic and roughness) is one texture
        if key not in self.textures:
            self.textures[key] = Texture(encoded=data, mime_type=mime, colorspace="srgb" if srgb else "linear",
                                         name=Path(asset.path).stem)
        return self.textures[key]

    def _camera(self, prim) -> Camera:
        camera = self.UsdGeom.Camera(prim).GetCamera(self.at)
        metres = self.UsdGeom.GetStageMetersPerUnit(self.stage)
        tenth = 0.1 * metres  # focal length and apertures are in tenths of a scene unit
        near, far = camera.clippingRange.min, camera.clippingRange.max
        if camera.projection == self.Gf.Camera.Orthographic:
            return Camera("orthographic", xmag=camera.horizontalAperture * tenth / 2,
                          ymag=camera.verticalAperture * tenth / 2, near=near * metres, far=far * metres,
                          name=_name(prim))
        follows = prim.GetAttribute(VIEW_ASPECT_ATTRIBUTE)
        aspect = None if follows and follows.Get() else camera.horizontalAperture / camera.verticalAperture
        lens = Camera(aspect=aspect, near=near * metres, far=far * metres,
                      sensor_height=camera.verticalAperture * tenth, name=_name(prim))
        lens.focal_length = camera.focalLength * tenth
        if camera.fStop > 0:  # 0: no depth of field, which the lens's default keeps
            lens.f_number = camera.fStop
        if camera.focusDistance > 0:
            lens.focus_distance = camera.focusDistance * metres
        for path, (name, factor) in CAMERA_ATTRIBUTES.items():
            scale = metres / factor if path != "f_number" else 1.0 / factor  # lengths in scene units
            self._samples(prim.GetAttribute(name), lens, path, lambda v, t, scale=scale: v * scale)
        return lens

    def _light(self, prim) -> Light:
        UsdLux = self.UsdLux
        api = UsdLux.LightAPI(prim)
        exposure = 2.0 ** float(api.GetExposureAttr().Get(self.at))
        intensity = float(api.GetIntensityAttr().Get(self.at)) * exposure
        color = tuple(float(c) for c in api.GetColorAttr().Get(self.at))
        light = self._punctual(prim, color, intensity)
        self._light_extras(prim, light)
        self._samples(api.GetIntensityAttr(), light, "intensity", lambda v, t: v * exposure)
        self._samples(api.GetColorAttr(), light, "color")
        return light

    def _light_extras(self, prim, light: Light) -> None:
        """Shadows where UsdLux's ShadowAPI enables them, and the engine's own shadow map settings, range
        and mask (``demoengine:light:``) where usd_write wrote them."""
        UsdLux = self.UsdLux
        if prim.HasAPI(UsdLux.ShadowAPI):
            light.cast_shadows = bool(UsdLux.ShadowAPI(prim).GetShadowEnableAttr().Get(self.at))
        own = _prefixed(prim, LIGHT_PREFIX)
        settings = {name.removeprefix("shadow:"): _plain(a.Get(self.at)) for name, a in own.items()
                    if name.startswith("shadow:")}
        if settings:
            light.shadow = ShadowSettings(**settings)
        if "range" in own:
            light.range = float(own["range"].Get(self.at))
        if "mask" in own:
            given = {name: str(own[f"mask:{name}"].Get(self.at)) for name in ("color_space", "wrap_s", "wrap_t")
                     if f"mask:{name}" in own}
            image = self._image(own["mask"].Get(self.at), f"{self.where} {prim.GetPath()}",
                                given.pop("color_space", "srgb") == "srgb")
            light.mask = TextureRef(image, sampler=TextureSampler(**given))
        light.validate()

    def _punctual(self, prim, color, intensity: float) -> Light:
        """A distant light as directional, a sphere light as a point or (with a cone) a spot light."""
        UsdLux = self.UsdLux
        if prim.IsA(UsdLux.DistantLight):
            return Light("directional", color=color, intensity=intensity, name=_name(prim))
        if prim.HasAPI(UsdLux.ShapingAPI):  # a cone: a spot light, its softness the share of the cone that fades
            shaping = UsdLux.ShapingAPI(prim)
            outer = math.radians(float(shaping.GetShapingConeAngleAttr().Get(self.at)))
            softness = float(shaping.GetShapingConeSoftnessAttr().Get(self.at) or 0.0)
            outer = min(outer, math.pi / 2)
            return Light("spot", color=color, intensity=intensity, outer_cone_angle=outer,
                         inner_cone_angle=outer * (1.0 - min(max(softness, 0.0), 1.0)), name=_name(prim))
        return Light("point", color=color, intensity=intensity, name=_name(prim))

    # -- bookkeeping ----------------------------------------------------------------------------
    def _samples(self, attribute, target, path: str, convert=None) -> None:
        """A channel on ``target``'s ``path`` from ``attribute``'s time samples, if it has two or more (each
        value through ``convert``, given the value and its time code)."""
        times = attribute.GetTimeSamples() if attribute else []
        if len(times) < 2:
            return
        values = []
        for t in times:
            value = attribute.Get(t)
            if convert is not None:
                value = convert(value, t)
            values.append(np.atleast_1d(np.asarray(value, np.float64)))
        self._keyed(self._seconds(times), values, target, path, attribute.GetPath())

    def _keyed(self, seconds, values, target, path: str, at) -> None:
        """A LINEAR channel on ``target``'s ``path`` keyed at ``seconds``, added to the stage's animation;
        values it cannot take are an AssetError at ``at`` (the prim or attribute they came from)."""
        self._keyed_tracks(seconds, np.asarray(values)[:, None], [target], path, at)

    def _keyed_tracks(self, seconds, tracks, targets: list, path: str, at) -> None:
        """LINEAR channels on each of ``targets``' ``path``, keyed at ``seconds`` by its track of ``tracks``
        (keys, targets, components), checked in one step (a skeleton's joints)."""
        try:
            self.animation.channels += Channel.many(AnimationSampler.many(seconds, tracks, "LINEAR"), targets, path)
        except ConfigError as exc:
            raise AssetError(f"its time samples cannot drive {path}: {exc.what}", where=f"{self.where} {at}",
                             hint=exc.hint) from None


    def _charge(self, size: int, at: str) -> None:
        self.charged += int(size)
        if self.charged > self.options.max_bytes:
            raise AssetError(f"the stage's geometry needs more than {self.options.max_bytes} bytes", where=at,
                             hint="raise LoadOptions.max_bytes for a file you trust")

    def _warn(self, prim, message: str) -> None:
        warnings.warn(AssetWarning(f"{self.where} {prim.GetPath()}: {message}"), stacklevel=3)


def _target_weights(weights: dict, names: list, subshapes: dict) -> np.ndarray:
    """The morph targets' weights (by ``names``) for the blend shapes' ``weights`` (by name): a shape's
    own weight, or, for a shape with inbetweens, its subshapes' (io/usd_inbetweens.py)."""
    values = np.array([weights.get(name, 0.0) for name in names], np.float64)
    for name, (levels, targets) in subshapes.items():
        mixed = subshape_weights(levels, [weights.get(name, 0.0)])[0]
        for target, weight in zip(targets, mixed):
            if target >= 0:
                values[target] = weight
    return values


#: UsdUVTexture's wrap modes as glTF's.
_WRAPS = {"repeat": "repeat", "mirror": "mirror", "clamp": "clamp", "black": "clamp", "useMetadata": "repeat"}
#: USD's geometric primitives, read as meshes (_gprim), and the segments around their round ones.
GPRIMS = ("Cube", "Sphere", "Cylinder", "Cone", "Capsule")
GPRIM_SEGMENTS = 48
#: The turn taking the meshes' +Y (primitives.lathe's axis) to a gprim's axis.
_AXIS_TURNS = {"X": ((0, 0, 1), -math.pi / 2), "Y": ((1, 0, 0), 0.0), "Z": ((1, 0, 0), math.pi / 2)}


def _about_axis(shape, axis: str):
    """A surface of revolution about +Y turned about USD's ``axis`` (X, Y or Z)."""
    direction, angle = _AXIS_TURNS.get(axis, _AXIS_TURNS["Z"])
    turn = rotation(direction, angle)[:3, :3]
    return type(shape)(shape.positions @ turn.T, shape.normals @ turn.T, shape.texcoords, shape.indices)


#: The largest turn of an Euler rotate op between two of the times a transform is sampled at: a
#: quaternion slerp between them turns the short way, where USD turns the op's angle linearly (a full
#: turn, or 270 degrees, between two samples).
MAX_SAMPLED_TURN = 30.0


def _gathered(points_of, values: np.ndarray) -> np.ndarray:
    """Point data at the drawn vertices: each vertex's point's (``points_of`` an index a vertex), or its
    points' weighted by a sampling (a sparse matrix, as a curve's basis gives)."""
    return values[points_of] if isinstance(points_of, np.ndarray) else points_of @ values


def _drawn_influences(points_of, index: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each drawn vertex's joints and weights from its points' (``_gathered``): between points, their
    weights blended by the sampling's, negative blends (a catmullRom overshoot) dropped, and the strongest
    kept (``_strongest``), the blend of skinned points that linear skinning of blended weights approaches."""
    if isinstance(points_of, np.ndarray):
        return index[points_of], weight[points_of]
    from scipy import sparse
    rows = np.repeat(np.arange(len(index)), index.shape[1])
    per_point = sparse.csr_matrix((weight.reshape(-1), (rows, index.reshape(-1))),
                                  shape=(len(index), int(index.max(initial=0)) + 1))
    blended = (points_of @ per_point).tocsr()
    blended.sum_duplicates()
    counts = np.diff(blended.indptr)
    width = max(int(counts.max(initial=0)), 1)
    slot = np.arange(blended.nnz) - np.repeat(blended.indptr[:-1], counts)
    row = np.repeat(np.arange(blended.shape[0]), counts)
    joints, weights = np.zeros((blended.shape[0], width), np.int64), np.zeros((blended.shape[0], width))
    joints[row, slot], weights[row, slot] = blended.indices, np.maximum(blended.data, 0.0)
    return _strongest(joints, weights)


#: What the loader charges its budget for each node an instancer makes (as gltf_read.NODE_BYTES).
NODE_BYTES = 2048


def _prefixed(prim, prefix: str) -> dict:
    """The prim's attributes whose names start with ``prefix`` (usd_write's ``demoengine:`` namespaces), by
    the rest of their names."""
    return {a.GetName().removeprefix(prefix): a for a in prim.GetAttributes() if a.GetName().startswith(prefix)}


def _add_mesh(node: Node, mesh: Mesh) -> None:
    """Put ``mesh`` on ``node``: its mesh, or its primitives added to the mesh the node has already."""
    if node.mesh is None:
        node.mesh = mesh
    else:
        node.mesh.primitives.extend(mesh.primitives)


def _sharing_copy(node: Node) -> Node:
    """``node`` and its subtree as new nodes at the same local transforms, sharing their meshes, cameras
    and lights (an instance of a prototype)."""
    def twin(source: Node) -> Node:
        return Node(source.name, matrix=source.local_matrix(), mesh=source.mesh, camera=source.camera,
                    light=source.light, weights=source.weights)
    copy = twin(node)
    stack = [(node, copy)]
    while stack:
        source, made = stack.pop()
        for child in source.children:
            stack.append((child, made.add(twin(child))))
    return copy


def _reversed_faces(counts: np.ndarray) -> np.ndarray:
    """Where each face corner's index goes when every face's corners are turned the other way (the first
    kept: a, b, c, d becomes a, d, c, b)."""
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    local = np.arange(int(counts.sum())) - starts
    sizes = np.repeat(counts, counts)
    return starts + (sizes - local) % sizes


def _transform_times(xformable) -> list[float]:
    """The time codes a prim's transform is sampled at: its ops' samples and, between two samples of a
    rotate op whose angles differ by more than MAX_SAMPLED_TURN degrees, evenly spaced times between them
    so that none differ by more."""
    times = set(xformable.GetTimeSamples())
    for op in xformable.GetOrderedXformOps():
        if "Rotate" not in str(op.GetOpType()):
            continue
        samples = op.GetTimeSamples()
        for start, end in zip(samples, samples[1:]):
            turn = float(np.max(np.abs(np.subtract(op.Get(end), op.Get(start)))))
            pieces = math.ceil(turn / MAX_SAMPLED_TURN)
            times.update(start + (end - start) * k / pieces for k in range(1, pieces))
    return sorted(times)


def _strongest(index: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's strongest MAX_INFLUENCES joints (padded to 4 or 8 with weightless ones), their weights
    scaled to add up to one."""
    order = np.argsort(-weight, axis=1, kind="stable")[:, :MAX_INFLUENCES]
    index, weight = np.take_along_axis(index, order, 1), np.take_along_axis(weight, order, 1)
    width = 4 if index.shape[1] <= 4 else 8
    pad = width - index.shape[1]
    index = np.pad(index, ((0, 0), (0, pad)))
    weight = np.pad(weight, ((0, 0), (0, pad)))
    total = weight.sum(axis=1, keepdims=True)
    return index, np.where(total > 0, weight / np.where(total > 0, total, 1.0), weight)


def _finish(attributes: dict) -> dict:
    """Attributes in the engine's forms: colours RGBA, texture coordinates with v down (USD's st has v up)."""
    for name in ("TEXCOORD_0", "TEXCOORD_1"):
        if name in attributes:
            uv = attributes[name][:, :2].copy()
            uv[:, 1] = 1.0 - uv[:, 1]
            attributes[name] = uv.astype(np.float32)
    if "COLOR_0" in attributes and attributes["COLOR_0"].shape[1] == 3:
        color = attributes["COLOR_0"]
        attributes["COLOR_0"] = np.concatenate([color, np.ones((len(color), 1), np.float32)], 1)
    return attributes


def _name(prim) -> str:
    """A prim's name as the engine had it: its display name (usd_write keeps names that are not
    identifiers there, and a camera's or light's own), else its name."""
    return prim.GetDisplayName() or prim.GetName()


def _plain(value):
    """A USD attribute value as plain Python (tuples for vectors)."""
    if hasattr(value, "__len__") and not isinstance(value, str):
        return tuple(float(v) for v in value)
    return value
