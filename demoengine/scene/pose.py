"""A node's deformation from scene data, on the CPU: its morph weights (the
node's, else its mesh's, else zero, as glTF defines them), its skin's joint
matrices from the scene's world matrices in one vectorized step, and a
primitive's posed attributes (morph first, then skin)."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..geometry.deform import morph, skin, skin_matrices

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
    scene = node.scene
    if scene is None or any(joint.scene is not scene for joint in node.skin.joints):
        raise ConfigError(f"node {node.name!r} and its skin's joints must be in one scene")
    worlds = scene.world[scene.indices_of(node.skin.joints)]
    return skin_matrices(worlds, node.skin.inverse_bind_matrices, scene.world_matrix(node))


def pose(node, primitive) -> dict[str, np.ndarray]:
    """``primitive``'s POSITION, NORMAL and TANGENT (those it has) deformed at
    ``node``: its morph targets at the node's weights, then its skin (in the
    node's space: the node's transform comes after, as for a rigid mesh)."""
    attributes = primitive.attributes
    posed = {}
    if primitive.targets:
        weights = morph_weights(node, primitive)
        for name in ("POSITION", "NORMAL"):
            if name in attributes:
                posed[name] = morph(attributes[name], [t.get(name) for t in primitive.targets], weights)
        if "TANGENT" in attributes:
            direction = morph(attributes["TANGENT"][:, :3], [t.get("TANGENT") for t in primitive.targets], weights)
            posed["TANGENT"] = np.concatenate([direction, attributes["TANGENT"][:, 3:]], axis=1)
    else:
        posed = {name: np.asarray(attributes[name], np.float64) for name in DEFORMED if name in attributes}
    if node.skin is not None:
        joints, weights = influences(primitive)
        posed["POSITION"], normals, tangents = skin(posed["POSITION"], joints, weights, joint_matrices(node),
                                                    normals=posed.get("NORMAL"), tangents=posed.get("TANGENT"))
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
        return weights.astype(np.float64) / np.iinfo(weights.dtype).max
    return weights.astype(np.float64)
