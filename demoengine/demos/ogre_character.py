"""The Ogre, box-modelled procedurally as a Catmull-Clark control mesh: a
torso box, legs and feet, arms with hands and four fingers each, a neck and
a head with a jaw, a brow ridge and ears, all extruded from it, then one
modelling subdivision and the creases a modeller would put (the lips, the
brow, the knuckles' nails). Metres; +Y up, facing +Z; his left is +X.
"""

from __future__ import annotations

import numpy as np

from ..geometry.modelling import QuadMesh

#: Modelling subdivisions after the box steps (each multiplies the quads by four).
MODELLING_LEVELS = 1


def _round(mesh: QuadMesh, vertices, centre, radii, amount: float) -> None:
    """Move vertices ``amount`` of the way onto the ellipsoid of ``radii`` about ``centre`` (along rays from it)."""
    centre, radii = np.asarray(centre, float), np.asarray(radii, float)
    offset = mesh.positions[vertices] - centre
    on = offset / np.maximum(np.linalg.norm(offset / radii, axis=1, keepdims=True), 1e-12)
    mesh.positions[vertices] = centre + offset + amount * (on - offset)


def box_steps() -> QuadMesh:
    """The creature as a modeller's low box cage, before the modelling subdivision."""
    mesh = QuadMesh.box((0.9, 0.9, 0.6), (0.0, 1.25, 0.0), splits=4)
    _round(mesh, np.arange(len(mesh.positions)), (0.0, 1.25, 0.0), (0.5, 0.48, 0.36), 0.6)  # a barrel, not a box
    belly = mesh.select(lambda c, n: (n[:, 2] > 0.7) & (c[:, 1] < 1.3))
    mesh.extrude(belly, (0.0, -0.03, 0.08), 1.05)
    for s in (1.0, -1.0):
        # A leg from the bottom: hip, thigh, knee, shin, ankle; then the foot forward and toes.
        leg = mesh.select(lambda c, n, s=s: (n[:, 1] < -0.9) & (s * c[:, 0] > 0.12) & (np.abs(c[:, 2]) < 0.16))
        for drop, scale in ((0.1, 1.05), (0.12, 0.97), (0.12, 0.95), (0.1, 0.9), (0.06, 0.95), (0.12, 1.0),
                            (0.12, 0.9), (0.1, 0.85), (0.06, 0.95)):  # hip, thigh, knee, calf, shin, ankle
            mesh.extrude(leg, (0.0, -drop, 0.0), scale)
        front = mesh.select(lambda c, n, s=s: (n[:, 2] > 0.9) & (c[:, 1] < 0.2) & (s * c[:, 0] > 0.0))
        mesh.extrude(front, (0.0, -0.02, 0.18), (1.1, 0.7, 1.0))
        mesh.extrude(front, (0.0, -0.01, 0.08), (1.0, 0.8, 1.0))
        # An arm from the upper side: shoulder, upper arm, elbow, forearm, wrist, hand.
        arm = mesh.select(lambda c, n, s=s: (s * n[:, 0] > 0.9) & (c[:, 1] > 1.35) & (np.abs(c[:, 2]) < 0.16))
        for reach, drop, scale in ((0.1, 0.0, 1.1), (0.15, -0.04, 0.95), (0.15, -0.04, 0.9), (0.06, -0.02, 0.9),
                                   (0.08, -0.02, 1.05), (0.15, -0.05, 1.0), (0.12, -0.05, 0.85),
                                   (0.05, -0.02, 0.85), (0.06, -0.01, 1.2), (0.08, -0.01, 1.05)):
            mesh.extrude(arm, (s * reach, drop, 0.0), scale)  # shoulder, upper arm, elbow, forearm, wrist, hand
        # Four fingers from the hand's end, two joints each.
        hand = mesh.select(lambda c, n, s=s: (s * n[:, 0] > 0.7) & (s * c[:, 0] > 1.0))
        normals = mesh.normals()
        for f in hand.tolist():
            for length, scale in ((0.06, 0.8), (0.05, 0.85), (0.04, 0.7)):
                mesh.extrude([f], normals[f] * length, scale)
    # The neck and head from the top, then the jaw, the brow ridge and the ears.
    neck = mesh.select(lambda c, n: (n[:, 1] > 0.9) & (np.abs(c[:, 0]) < 0.12) & (c[:, 2] > -0.16) &
                       (c[:, 2] < 0.16))
    mesh.extrude(neck, (0.0, 0.06, 0.06), 0.95)
    mesh.extrude(neck, (0.0, 0.08, 0.07), 1.5)
    mesh.extrude(neck, (0.0, 0.12, 0.02), 1.05)  # two rows of face: the jaw's and the brow's
    mesh.extrude(neck, (0.0, 0.12, 0.0), 1.0)
    mesh.extrude(neck, (0.0, 0.1, -0.02), 0.8)
    mesh.extrude(neck, (0.0, 0.05, -0.02), 0.6)
    head_front = mesh.select(lambda c, n: (n[:, 2] > 0.8) & (c[:, 1] > 1.85) & (c[:, 1] < 2.1))
    centroids = mesh.centroids()
    jaw = head_front[centroids[head_front, 1] < np.median(centroids[head_front, 1])]
    brow = head_front[centroids[head_front, 1] >= np.median(centroids[head_front, 1])]
    mesh.extrude(jaw, (0.0, -0.03, 0.1), (1.0, 0.9, 1.0))
    mesh.crease(jaw, 2.5)  # the lips: sharp still after the modelling subdivision
    mesh.extrude(brow, (0.0, 0.01, 0.05), (1.05, 0.8, 1.0))
    mesh.crease(brow, 2.0)
    for s in (1.0, -1.0):
        side = mesh.select(lambda c, n, s=s: s * n[:, 0] > 0.8)
        ear = side[[np.argmin(np.linalg.norm(mesh.centroids()[side] - [s * 0.3, 2.05, 0.0], axis=1))]]
        mesh.extrude(ear, (s * 0.1, 0.05, -0.03), 0.55)
        mesh.extrude(ear, (s * 0.05, 0.04, -0.02), 0.4)
    return mesh


def ogre_cage() -> QuadMesh:
    """The Ogre's control mesh: the box steps and the modelling subdivision, creases kept."""
    return box_steps().subdivided(MODELLING_LEVELS)
