"""Skins and morph targets written as UsdSkel (for usd_write).

Skins that share joints become one Skeleton prim: the union of their joints
in scene order (parents before children, as UsdSkel requires), each joint's
path made of its joint ancestors' names (``jointNames`` keeps the nodes' own
names), its bind transform the inverse of its inverse bind matrix, its rest
transform its local matrix now relative to its parent joint (through any
nodes between them). Each skinned mesh names its skin's joints in its own
order (``skel:joints``), with a geometry bind transform that makes its
inverse binds the skeleton's (skins sharing a joint must agree up to that
one matrix). The skeleton goes where its root joints hang: a node that
holds nothing but them becomes the Skeleton prim itself; otherwise the
Skeleton is a child of that node's prim (or of the stage's root). USD
skinning ignores a skinned prim's own transform, as glTF does.

A morph target is a BlendShape (sparse: the points it moves) under its Mesh
prim. USD drives blend shapes from a skeleton's animation only, so a mesh
that morphs without a skin is bound to a Skeleton of no joints of its own.

The animation: a SkelAnimation under each Skeleton with the joints' local
transforms sampled where the channels on the joints (and on the nodes
between them) have keys, and each morphing mesh's weights.

A node parented to a joint has no place in USD (prims cannot hang under a
joint): it is written where it is now, beside the skeleton, not following
the joint, with a warning."""

from __future__ import annotations

import numpy as np

from ..errors import AssetError, ConfigError
from ..scene.pose import influences, morph_weights
from .usd_time import Motion, sample_times, time_code


def usd_matrix(Gf, matrix: np.ndarray):
    """A column-vector 4x4 as USD's row-vector Matrix4d."""
    return Gf.Matrix4d(np.asarray(matrix, np.float64).T.tolist())


class SkeletonPlan:
    """Skins that share joints, as one Skeleton."""

    def __init__(self, skins: list, order: list, identifier):
        self.skins = skins
        members = {}
        for skin in skins:
            members.update((id(j), j) for j in skin.joints)
        self.joints = [n for n in order if id(n) in members]
        if len(self.joints) != len(members):
            name = next(j.name for j in members.values() if all(j is not n for n in self.joints))
            raise AssetError(f"skin {skins[0].name!r} has joint {name!r}, which is not in the scene",
                             hint="add the joint to the scene or take it out of the skin")
        self.index = {id(j): k for k, j in enumerate(self.joints)}
        self.parents = []
        for joint in self.joints:
            above = next((a for a in joint.ancestors() if id(a) in self.index), None)
            self.parents.append(-1 if above is None else self.index[id(above)])
        self.holder = _common_ancestor([j for j, p in zip(self.joints, self.parents) if p < 0])
        self.chains = []  # for each joint, the nodes from below its parent joint (or the holder) down to it
        for joint, parent in zip(self.joints, self.parents):
            stop = self.joints[parent] if parent >= 0 else self.holder
            chain = [joint]
            for ancestor in joint.ancestors():
                if ancestor is stop:
                    break
                chain.append(ancestor)
            self.chains.append(chain[::-1])
        self.paths = []
        taken: set[str] = set()
        for joint, parent in zip(self.joints, self.parents):
            base = (self.paths[parent] + "/" if parent >= 0 else "") + identifier(joint.name or "joint")
            path, k = base, 1
            while path in taken:
                path, k = f"{base}_{k}", k + 1
            taken.add(path)
            self.paths.append(path)
        self.binds = np.zeros((len(self.joints), 4, 4))
        bound = np.zeros(len(self.joints), bool)
        self.geometry_binds = {}
        for skin in skins:
            rows = [self.index[id(j)] for j in skin.joints]
            inverse = skin.inverse_bind_matrices.astype(np.float64)
            fresh = ~bound[rows]
            self.binds[np.array(rows)[fresh]] = np.linalg.inv(inverse[fresh])
            bound[rows] = True
            geometry = self.binds[rows[0]] @ inverse[0]
            if not np.allclose(self.binds[rows] @ inverse, geometry, atol=1e-4 * max(1.0, np.abs(geometry).max())):
                raise AssetError(f"skins {', '.join(repr(s.name) for s in skins)} share joints but bind them "
                                 "differently, which one USD skeleton cannot hold",
                                 hint="give each skin its own joints")
            self.geometry_binds[id(skin)] = geometry

    @property
    def name(self) -> str:
        return next((s.name for s in self.skins if s.name), "skeleton")

    def holds_only_joints(self) -> bool:
        """Whether the holder node is nothing but the place of the root joints (it then becomes the
        Skeleton prim)."""
        holder = self.holder
        return holder is not None and holder.mesh is None and holder.camera is None and holder.light is None and \
            holder.skin is None and all(id(c) in self.index for c in holder.children)

    def rest(self, motion: Motion | None = None, t: float = 0.0) -> np.ndarray:
        """Each joint's local matrix (J, 4, 4) relative to its parent joint: now, or at ``t`` of ``motion``."""
        out = np.zeros((len(self.joints), 4, 4))
        for k, chain in enumerate(self.chains):
            matrix = np.eye(4)
            for node in chain:
                matrix = matrix @ (motion.local_at(node, t) if motion is not None else node.local_matrix())
            out[k] = matrix
        return out


def _common_ancestor(roots: list):
    """The deepest node above every one of ``roots``, or None (the scene)."""
    lines = [list(reversed(list(r.ancestors()))) for r in roots]
    common = None
    for level in zip(*lines):
        if any(n is not level[0] for n in level):
            break
        common = level[0]
    return common


def plan_skeletons(scene, identifier) -> list[SkeletonPlan]:
    """The scene's skins grouped by shared joints, each group one plan."""
    order = list(scene.traverse())
    skins = []
    for node in order:
        if node.skin is not None and all(node.skin is not s for s in skins):
            skins.append(node.skin)
    groups: list[tuple[set, list]] = []  # (the joints' ids, the skins)
    for skin in skins:
        ids = {id(j) for j in skin.joints}
        touching = [g for g in groups if g[0] & ids]
        merged = (ids.union(*(g[0] for g in touching)), [s for g in touching for s in g[1]] + [skin])
        groups = [g for g in groups if all(g is not t for t in touching)] + [merged]
    plans = [SkeletonPlan(group, order, identifier) for _, group in groups]
    joints = {id(j): plan for plan in plans for j in plan.joints}
    for plan in plans:
        if plan.holder is not None and id(plan.holder) in joints:
            raise AssetError(f"skin {plan.name!r}'s joints hang under joint {plan.holder.name!r} of skin "
                             f"{joints[id(plan.holder)].name!r}; USD skeletons do not nest",
                             hint="make them one skin, or move the inner joints out from under the other's")
    return plans


class SkelWriter:
    """Skeleton prims, skin bindings, blend shapes and skeleton animations on a stage."""

    def __init__(self, stage, pxr_modules, motion: Motion, identifier):
        from pxr import UsdSkel, Vt
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, _, _ = pxr_modules
        self.UsdSkel, self.Vt = UsdSkel, Vt
        self.stage, self.motion, self.identifier = stage, motion, identifier
        self.skeleton_of: dict[int, object] = {}  # id(plan) -> Skeleton prim path
        self.morphs: dict[int, list] = {}  # id(plan or node) -> [(node, tokens)] that its animation weights
        self.morph_skeletons: dict[int, object] = {}  # id(node) -> its own Skeleton's path

    def skeleton(self, plan: SkeletonPlan, path) -> None:
        """Define ``plan``'s Skeleton prim at ``path`` (its transform, if any, is the caller's)."""
        Vt = self.Vt
        skeleton = self.UsdSkel.Skeleton.Define(self.stage, path)
        skeleton.CreateJointsAttr(plan.paths)
        skeleton.CreateJointNamesAttr([j.name for j in plan.joints])
        skeleton.CreateBindTransformsAttr(Vt.Matrix4dArray([usd_matrix(self.Gf, m) for m in plan.binds]))
        skeleton.CreateRestTransformsAttr(Vt.Matrix4dArray([usd_matrix(self.Gf, m) for m in plan.rest()]))
        self.skeleton_of[id(plan)] = path

    def morph_skeleton(self, node, parent) -> object:
        """A Skeleton of no joints under ``parent`` that drives ``node``'s blend shapes."""
        held = self.morph_skeletons.get(id(node))
        if held is None:
            path = parent.AppendChild("morph")
            k = 1
            while self.stage.GetPrimAtPath(path):
                path, k = parent.AppendChild(f"morph_{k}"), k + 1
            self.UsdSkel.Skeleton.Define(self.stage, path)
            held = self.morph_skeletons[id(node)] = path
        return held

    def bind(self, mesh_prim, node, primitive, plan: SkeletonPlan | None, parent) -> None:
        """Bind a written Mesh prim to its skeleton: its joint influences (when ``plan``) and its blend shapes."""
        UsdSkel = self.UsdSkel
        binding = UsdSkel.BindingAPI.Apply(mesh_prim)
        if plan is not None:
            skin = node.skin
            binding.CreateSkeletonRel().SetTargets([self.skeleton_of[id(plan)]])
            if [id(j) for j in skin.joints] != [id(j) for j in plan.joints]:
                binding.CreateJointsAttr([plan.paths[plan.index[id(j)]] for j in skin.joints])
            try:
                indices, weights = influences(primitive)
            except ConfigError as exc:
                raise AssetError(exc.what, where=f"node {node.name!r}",
                                 hint="give the primitive JOINTS_0 and WEIGHTS_0, or take the skin off") from None
            width = indices.shape[1]
            binding.CreateJointIndicesPrimvar(False, width).Set(self.Vt.IntArray.FromNumpy(
                np.ascontiguousarray(indices.reshape(-1), np.int32)))
            binding.CreateJointWeightsPrimvar(False, width).Set(self.Vt.FloatArray.FromNumpy(
                np.ascontiguousarray(weights.reshape(-1), np.float32)))
            binding.CreateGeomBindTransformAttr(usd_matrix(self.Gf, plan.geometry_binds[id(skin)]))
            if skin.method == "dual_quaternion":
                binding.CreateSkinningMethodAttr(UsdSkel.Tokens.dualQuaternion)
        if not primitive.targets:
            return
        key = id(plan) if plan is not None else id(node)
        if plan is None:
            binding.CreateSkeletonRel().SetTargets([self.morph_skeleton(node, parent)])
        names = node.mesh.target_names if len(node.mesh.target_names) == len(primitive.targets) else \
            [f"target_{k}" for k in range(len(primitive.targets))]
        tokens = self._tokens(key, node, names)
        paths = []
        count = primitive.vertex_count
        for token, target in zip(tokens, primitive.targets):
            path = mesh_prim.GetPath().AppendChild(token)  # tokens are identifiers already
            shape = UsdSkel.BlendShape.Define(self.stage, path)
            offsets, normals = target.get("POSITION"), target.get("NORMAL")
            moved = np.zeros(count, bool)
            for delta in (offsets, normals):
                if delta is not None:
                    moved |= np.any(np.asarray(delta) != 0, axis=1)
            chosen = np.flatnonzero(moved) if moved.any() else np.zeros(1, np.int64)
            shape.CreatePointIndicesAttr(self.Vt.IntArray.FromNumpy(chosen.astype(np.int32)))
            shape.CreateOffsetsAttr(self._vectors(offsets, chosen, count))
            if normals is not None:
                shape.CreateNormalOffsetsAttr(self._vectors(normals, chosen, count))
            paths.append(path)
        binding.CreateBlendShapesAttr(tokens)
        binding.CreateBlendShapeTargetsRel().SetTargets(paths)

    def _tokens(self, key: int, node, names: list) -> list:
        """The animation's names for ``node``'s targets: their own, or, where another node on the same
        skeleton took one already, prefixed with the node's name (numbered if need be)."""
        entries = self.morphs.setdefault(key, [])
        for held, tokens in entries:
            if held is node:
                return tokens
        taken = {token for _, tokens in entries for token in tokens}
        tokens = []
        for name in names:
            token = self.identifier(name)
            if token in taken:
                token = self.identifier(f"{node.name}_{name}")
            base, k = token, 1
            while token in taken:
                token, k = f"{base}_{k}", k + 1
            taken.add(token)
            tokens.append(token)
        entries.append((node, tokens))
        return tokens

    def _vectors(self, values, chosen, count):
        values = np.zeros((count, 3)) if values is None else np.asarray(values, np.float64)
        return self.Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(values[chosen], np.float32))

    def animations(self, plans: list[SkeletonPlan], name: str) -> None:
        """Each skeleton's animation (and each morph skeleton's): joint transforms and blend shape weights."""
        for plan in plans:
            self._animation(self.skeleton_of[id(plan)], plan, self.morphs.get(id(plan), []), name)
        for node_id, path in self.morph_skeletons.items():
            self._animation(path, None, self.morphs.get(node_id, []), name)

    def _animation(self, skeleton_path, plan: SkeletonPlan | None, morphing: list, name: str) -> None:
        UsdSkel, Vt, motion = self.UsdSkel, self.Vt, self.motion
        joint_channels = [c for chain in (plan.chains if plan is not None else []) for node in chain
                          for c in motion.transform_channels(node)]
        weight_channels = {id(node): motion.channel(node, "weights") for node, _ in morphing}
        if not joint_channels and not morphing:
            return
        animation = UsdSkel.Animation.Define(self.stage, skeleton_path.AppendChild(self.identifier(name)))
        if joint_channels:
            animation.CreateJointsAttr(plan.paths)
            translations, rotations, scales = (animation.CreateTranslationsAttr(), animation.CreateRotationsAttr(),
                                               animation.CreateScalesAttr())
            for t in sample_times([c.sampler for c in joint_channels]):
                moved, turned, scaled = UsdSkel.DecomposeTransforms(Vt.Matrix4dArray(
                    [usd_matrix(self.Gf, m) for m in plan.rest(motion, float(t))]))
                translations.Set(moved, time_code(t))
                rotations.Set(turned, time_code(t))
                scales.Set(scaled, time_code(t))
        if morphing:
            animation.CreateBlendShapesAttr([token for _, tokens in morphing for token in tokens])
            weights = animation.CreateBlendShapeWeightsAttr()

            def row(t):
                """Every morphing node's weights at ``t`` (its channel's, else its own), one array."""
                return Vt.FloatArray([float(w) for node, _ in morphing for w in (
                    weight_channels[id(node)].sampler.evaluate(t) if weight_channels[id(node)] is not None
                    else morph_weights(node, node.mesh.primitives[0]))])
            animated = [c.sampler for c in weight_channels.values() if c is not None]
            if not animated:
                weights.Set(row(0.0))
            for t in sample_times(animated):
                weights.Set(row(float(t)), time_code(t))
        UsdSkel.BindingAPI.Apply(self.stage.GetPrimAtPath(skeleton_path)).CreateAnimationSourceRel().SetTargets(
            [animation.GetPath()])

