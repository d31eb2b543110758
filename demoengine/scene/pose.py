"""A node's deformation from scene data, on the CPU: its morph weights (the
node's, else its mesh's, else zero, as glTF defines them), its skin's joint
matrices from the scene's world matrices in one vectorized step, and a
primitive's posed attributes (morph first, then skin), and boxes that hold
a deformed primitive at any pose, for culling and framing."""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry.bounds import transform_boxes
from ..geometry.deform import dual_quaternion_parts, morph, skin, skin_matrices
from ..normalized import to_fractions

#: The attributes morph targets and skinning move.
DEFORMED = ("POSITION", "NORMAL", "TANGENT")


def morph_weights(node, primitive) -> np.ndarray:
    """The weights (T,) of ``primitive``'s morph targets at ``node``."""
    count = len(primitive.targets)
    weights = node.weights if node.weights is not None else (node.mesh.weights if node.mesh is not None else None)
    if weights is None:
        return np.zeros(count, dtype=np.float32)
    weights = np.asarray(weights, dtype=np.float32).reshape(-1)
    if len(weights) != count:
        raise ConfigError(f"{len(weights)} morph weights for {count} targets", where=f"node {node.name!r}",
                          hint="give one weight per morph target")
    return weights


def joint_matrices(node) -> np.ndarray:
    """The joint matrices (J, 4, 4) of ``node``'s skin, in the node's space,
    from the world matrices of the scene the node is in."""
    if node.skin is None:
        raise ConfigError(f"node {node.name!r} has no skin")
    worlds = skin_joint_worlds(node, node.scene)  # the inverse binds already applied
    return skin_matrices(worlds, np.eye(4), node.scene.world_matrix(node))


#: Per skin: its scene (a weak reference), that scene's structure and the joints when their rows were
#: found, those rows, and the pose (transform version, inverse binds) its matrices were made at, and those.
_JOINT_WORLDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def skin_joint_worlds(node, scene) -> np.ndarray:
    """World matrix times inverse bind matrix (J, 4, 4, float64) of each joint of ``node``'s skin in
    ``scene``, now: made once a pose for every node and primitive the skin deforms (a character's
    body, clothes and hair share one), again when the scene moved, its structure, the skin's joints or
    its inverse binds (the array given, not its entries edited in place) changed."""
    skin = node.skin
    if scene is None:
        raise ConfigError(f"node {node.name!r} and its skin's joints must be in one scene")
    scene.update()
    joints = (scene.structure_version, tuple(map(id, skin.joints)))
    held = _JOINT_WORLDS.get(skin)
    if held is None or held[0]() is not scene or held[1] != joints:  # which rows the joints are
        if any(joint.scene is not scene for joint in skin.joints):
            raise ConfigError(f"node {node.name!r} and its skin's joints must be in one scene")
        held = _JOINT_WORLDS[skin] = [weakref.ref(scene), joints, scene.indices_of(skin.joints), None, None]
    binds = skin.inverse_bind_matrices  # held below (by identity: a new array is a new pose)
    if held[3] is None or held[3][0] != scene.transform_version or held[3][1] is not binds:
        worlds = scene.world[held[2]].astype(np.float64) @ np.asarray(binds, np.float64)
        worlds.flags.writeable = False  # shared by every caller this pose
        held[3:] = (scene.transform_version, binds), worlds
    return held[4]


def pose(node, primitive, names=DEFORMED) -> dict[str, np.ndarray]:
    """``primitive``'s POSITION, NORMAL and TANGENT (those it has, of ``names``) deformed at
    ``node``: its morph targets at the node's weights, then its skin (in the
    node's space: the node's transform comes after, as for a rigid mesh)."""
    attributes = {name for name in DEFORMED if name in names and name in primitive.attributes}
    posed = {}
    if primitive.targets:
        weights = morph_weights(node, primitive)
        for name in ("POSITION", "NORMAL"):
            if name in attributes:
                posed[name] = morph(primitive.values(name), [t.get(name) for t in primitive.targets], weights)
        if "TANGENT" in attributes:
            tangents = primitive.values("TANGENT")
            direction = morph(tangents[:, :3], [t.get("TANGENT") for t in primitive.targets], weights)
            posed["TANGENT"] = np.concatenate([direction, tangents[:, 3:]], axis=1)
    else:
        posed = {name: np.asarray(primitive.values(name), np.float64) for name in DEFORMED if name in attributes}
    if node.skin is not None:
        joints, weights = influences(primitive)
        posed["POSITION"], normals, tangents = skin(posed["POSITION"], joints, weights, joint_matrices(node),
                                                    normals=posed.get("NORMAL"), tangents=posed.get("TANGENT"),
                                                    method=node.skin.method)
        posed.update({k: v for k, v in (("NORMAL", normals), ("TANGENT", tangents)) if v is not None})
    return posed


def influences(primitive) -> tuple[np.ndarray, np.ndarray]:
    """Every vertex's joints and weights (N, 4 or 8): JOINTS_0/WEIGHTS_0 and,
    when present, JOINTS_1/WEIGHTS_1; integer weights as the fractions they stand for."""
    attributes = primitive.attributes
    if "JOINTS_0" not in attributes or "WEIGHTS_0" not in attributes:
        raise ConfigError(f"primitive {primitive.name!r} has no JOINTS_0 and WEIGHTS_0 to skin with")
    sets = [0, 1] if "JOINTS_1" in attributes and "WEIGHTS_1" in attributes else [0]
    joints = np.concatenate([attributes[f"JOINTS_{i}"] for i in sets], axis=1).astype(np.int64)
    weights = np.concatenate([weight_fractions(attributes[f"WEIGHTS_{i}"]) for i in sets], axis=1)
    return joints, weights


def weight_fractions(weights: np.ndarray) -> np.ndarray:
    """Skin weights as the fractions they stand for (normalized integers divided out), float64."""
    if weights.dtype.kind in "iu":
        return to_fractions(weights, np.float64)
    return weights.astype(np.float64)


@dataclass(frozen=True)
class DeformExtents:
    """What bounds a primitive's deformed shape, from its rest data alone:
    per morph target the smallest and largest POSITION delta (2, T, 3), and
    per joint that moves any vertex (``joints``, ascending) the rest box of
    those vertices (``joint_lows``, ``joint_highs``, (J, 3))."""

    target_deltas: np.ndarray | None
    joints: np.ndarray | None
    joint_lows: np.ndarray | None
    joint_highs: np.ndarray | None


def deform_extents(primitive) -> DeformExtents:
    """The :class:`DeformExtents` of ``primitive`` (compute once per data version)."""
    deltas = None
    if primitive.targets:
        zero = np.zeros((primitive.vertex_count, 3))
        moved = [np.asarray(t.get("POSITION", zero), np.float64) for t in primitive.targets]
        deltas = np.stack([np.array([d.min(axis=0) for d in moved]), np.array([d.max(axis=0) for d in moved])])
    if "JOINTS_0" not in primitive.attributes or "WEIGHTS_0" not in primitive.attributes:
        return DeformExtents(deltas, None, None, None)
    joints, weights = influences(primitive)
    positions = np.repeat(np.asarray(primitive.values("POSITION"), np.float64), joints.shape[1], axis=0)
    joints, used = joints.reshape(-1), weights.reshape(-1) > 0
    count = int(joints.max(initial=-1)) + 1
    lo, hi = np.full((count, 3), np.inf), np.full((count, 3), -np.inf)
    np.minimum.at(lo, joints[used], positions[used])
    np.maximum.at(hi, joints[used], positions[used])
    present = np.flatnonzero(np.isfinite(lo[:, 0]))
    return DeformExtents(deltas, present, lo[present], hi[present])


def posed_box(node, primitive, extents: DeformExtents | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A world-space (min, max) that holds ``primitive`` as ``node`` deforms it
    now: the rest box widened by the morph deltas at the current weights,
    then for a skinned node the union of every joint's widened rest box moved
    by that joint (conservative: a linear blend of joints stays inside their
    boxes). Dual quaternions blend along a screw, which bulges out of the
    chord between two joints' placements by at most tan(phi / 4) x its
    length for joints turned phi apart: the union widened by that much of
    its diagonal, phi the widest turn between any two of the joints."""
    extents = deform_extents(primitive) if extents is None else extents
    lo, hi = (np.asarray(b, np.float64) for b in primitive.bounds)
    if extents.target_deltas is not None:
        weights = morph_weights(node, primitive)[:, None].astype(np.float64)
        low, high = weights * extents.target_deltas[0], weights * extents.target_deltas[1]
        lo, hi = lo + np.minimum(low, high).sum(axis=0), hi + np.maximum(low, high).sum(axis=0)
    scene = node.scene
    if node.skin is None or extents.joints is None:
        box_lo, box_hi = transform_boxes(scene.world_matrix(node)[None].astype(np.float64), lo[None], hi[None])
        return box_lo[0], box_hi[0]
    present, skin = extents.joints, node.skin
    if len(present) and present[-1] >= len(skin.joints):
        raise ConfigError(f"primitive {primitive.name!r} names joint {int(present[-1])} of a skin of "
                          f"{len(skin.joints)} joints", where=f"node {node.name!r}")
    matrices = skin_joint_worlds(node, scene)[present]
    rest_lo, rest_hi = primitive.bounds
    box_lo, box_hi = transform_boxes(matrices, extents.joint_lows + (lo - rest_lo), extents.joint_highs + (hi - rest_hi))
    lo, hi = box_lo.min(axis=0), box_hi.max(axis=0)
    if skin.method == "dual_quaternion":
        real = dual_quaternion_parts(matrices)[0]
        widest = 2.0 * np.arccos(np.clip(np.abs(real @ real.T).min(), 0.0, 1.0))
        margin = np.tan(widest / 4.0) * np.linalg.norm(hi - lo)
        lo, hi = lo - margin, hi + margin
    return lo, hi


def posed_points_box(node, primitive) -> tuple[np.ndarray, np.ndarray]:
    """The world-space (min, max) of ``primitive``'s vertices posed by
    :func:`pose` at ``node``: exact, at the cost of deforming every vertex."""
    world = node.scene.world_matrix(node).astype(np.float64)
    points = pose(node, primitive)["POSITION"] @ world[:3, :3].T + world[:3, 3]
    return points.min(axis=0), points.max(axis=0)
