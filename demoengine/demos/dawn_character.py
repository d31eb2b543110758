"""Dawn's body, built from procedural content in a second or two.

The head is a Catmull-Clark surface: a cube-sphere cage refined four times
by the engine's subdivision core, its vertices drawn towards the face by a
conformal map and laid onto the skull's proportions (a rounder cranium, a
narrower jaw), then sculpted by displacement fields over landmarks of a face
(eye sockets, brow ridge, nose and nostrils, lips, chin, jaw, cheekbones,
nasolabial folds, ears); the eyelids wrap the eyeballs and open on them.
Expressions are more displacement fields over regions of the face: 25 named
blendshapes, modifiers (blink, brows, jaw, smirks, ...) and emotions made of
them. The torso and arms are surfaces of revolution; eyes are spheres with
the eye shader; hair is grown over the scalp, brows over their arches,
lashes along the lids. Every part is skinned to one skeleton: chest, neck,
head, shoulders, elbows (and the wings' joints: dawn_wings).

Coordinates are metres, the head's centre at the origin, +Y up, the face
looking down +Z; her left (``_L``) is +X.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..colorspace import srgb_encode
from ..geometry import hair, primitives, transforms
from ..geometry.curvature import vertex_curvature
from ..geometry.deform import strongest_influences
from ..geometry.modelling import QuadMesh
from ..geometry.subdivision import ControlMesh, refine_uniform
from .content import smoothstep

#: Half width, half height, half depth of the skull before sculpting.
HEAD_RADII = np.array([0.074, 0.106, 0.096])
SUBDIVISION_LEVEL = 4
#: Cage quads along a side of the cube-sphere, and how much denser than uniform its vertices are on the face.
CAGE_SPLITS = 3
FACE_DENSITY = 2.0
EYE_RADIUS = 0.0118
#: The eyelids' thickness over the eyeball, and the eye's opening: half its width, how far above and below
#: the eyeball's centre its upper and lower lids' margins run, and how much higher its outer corner is.
LID = 0.0013
OPENING = (0.0108, 0.0040, 0.0036, 0.0012)
#: How far the cornea sits behind the unsculpted skull, under the brow.
EYE_RECESS = 0.0055
#: Joints, parents first: name, parent index, rest position (world).
JOINTS = (("chest", -1, (0.0, -0.35, 0.0)), ("neck", 0, (0.0, -0.135, -0.005)), ("head", 1, (0.0, -0.045, -0.01)),
          ("shoulder_L", 0, (0.17, -0.19, -0.01)), ("elbow_L", 3, (0.228, -0.464, -0.01)),
          ("shoulder_R", 0, (-0.17, -0.19, -0.01)), ("elbow_R", 5, (-0.228, -0.464, -0.01)),
          ("wing_L", 0, (0.025, -0.235, -0.112)), ("wing_R", 0, (-0.025, -0.235, -0.112)))
JOINT = {name: i for i, (name, _, _) in enumerate(JOINTS)}
#: How far (in standard deviations) an expression's field reaches: nothing moves beyond.
REGION_REACH = 3.0
#: The arms hang this far out from the vertical at rest (radians).
ARM_SPLAY = 0.21


def gaussian(points: np.ndarray, centre, sigma, reach: float | None = None) -> np.ndarray:
    """exp(-|(p - centre) / sigma|^2 / 2) per point, sigma per axis; with
    ``reach`` (in sigmas) lowered to reach zero there and nothing beyond, so
    a field keeps to its region."""
    scaled = (points - np.asarray(centre, dtype=np.float64)) / np.asarray(sigma, dtype=np.float64)
    value = np.exp(-0.5 * np.einsum("nc,nc->n", scaled, scaled))
    if reach is None:
        return value
    floor = np.exp(-0.5 * reach * reach)
    return np.maximum(value - floor, 0.0) / (1.0 - floor)


def displacement(points: np.ndarray, normals: np.ndarray, amount: float, centre, sigma, direction=None,
                 reach: float | None = None) -> np.ndarray:
    """A Gaussian bump of ``amount`` about ``centre`` (``gaussian``'s sigma and
    reach), along ``direction`` or else the surface normals: how the face is
    sculpted and its expressions made."""
    weight = amount * gaussian(points, centre, sigma, reach)[:, None]
    return weight * (normals if direction is None else np.asarray(direction, dtype=np.float64))


def cube_sphere_cage(splits: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box cut into splits x splits quads a side with its corners pushed
    onto the unit sphere: (face counts, indices, positions) of a control mesh."""
    box = QuadMesh.box((2.0, 2.0, 2.0), splits=splits)
    positions = box.positions / np.linalg.norm(box.positions, axis=1, keepdims=True)
    return np.full(box.face_count, 4), box.quads.reshape(-1), positions


def face_weighted(directions: np.ndarray, density: float = FACE_DENSITY) -> np.ndarray:
    """Directions drawn towards the face (+Z) by a conformal map of the sphere (stereographic from the
    back of the head, the plane scaled by 1 / ``density``): edges ``density`` times shorter at the
    front, as many longer at the back, shapes kept; so a uniform cage spends its vertices where a face
    needs them (lids, lips, nostrils), not under the hair."""
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    across = np.hypot(d[:, 0], d[:, 1])
    angle = 2.0 * np.arctan(np.tan(0.5 * np.arctan2(across, d[:, 2])) / density)
    scale = np.divide(np.sin(angle), across, out=np.zeros_like(across), where=across > 1e-12)
    return np.stack([d[:, 0] * scale, d[:, 1] * scale, np.where(across > 1e-12, np.cos(angle), d[:, 2])], axis=1)


def skull(directions: np.ndarray) -> np.ndarray:
    """The unsculpted head along unit directions: an ellipsoid with a fuller
    cranium at the back and top, a jaw that narrows towards the chin and an
    underside flattened from the chin to the neck."""
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    points = d / np.linalg.norm(d / HEAD_RADII, axis=1, keepdims=True)
    y, z = points[:, 1], points[:, 2]
    lower = smoothstep(0.0, -0.09, y)
    points[:, 0] *= 1.0 - 0.3 * lower                                   # the jaw narrows to the chin
    points[:, 2] *= np.where(z < 0, 1.0 - 0.35 * lower, 1.0 - 0.1 * lower)  # the neck side tucks in
    points *= 1.0 + 0.05 * (smoothstep(0.0, 0.08, y) * smoothstep(0.0, -0.07, z))[:, None]  # the cranium
    underside = gaussian(points, (0.0, -0.1, 0.035), (0.035, 0.012, 0.03))  # from the chin back to the neck
    return points + 0.008 * underside[:, None] * [0.0, 1.0, -0.4]


def front(x: float, y: float) -> np.ndarray:
    """The skull's point in front (towards +Z) at height y and across x."""
    direction = np.array([[x / HEAD_RADII[0], y / HEAD_RADII[1], 1.0]])
    for _ in range(3):  # walk the direction until the skull point has the wanted x and y
        point = skull(direction)[0]
        direction[0, :2] += np.array([x - point[0], y - point[1]]) / HEAD_RADII[:2]
    return skull(direction)[0]


def outward(points: np.ndarray) -> np.ndarray:
    """The ellipsoid's normal at points near it (what sculpting pushes along)."""
    n = points / HEAD_RADII ** 2
    return n / np.linalg.norm(n, axis=1, keepdims=True)


@dataclass(frozen=True)
class Landmarks:
    """Where a face's features are, on the skull."""

    eyes: tuple[np.ndarray, np.ndarray]        # left (+X), right
    mouth: np.ndarray
    corners: tuple[np.ndarray, np.ndarray]
    upper_lip: np.ndarray
    lower_lip: np.ndarray
    nose_tip: np.ndarray
    brows: tuple[np.ndarray, np.ndarray]
    inner_brows: tuple[np.ndarray, np.ndarray]
    cheeks: tuple[np.ndarray, np.ndarray]
    nostrils: tuple[np.ndarray, np.ndarray]
    chin: np.ndarray


def landmarks() -> Landmarks:
    """The face's landmarks."""
    sides = (1.0, -1.0)
    return Landmarks(
        eyes=tuple(front(s * 0.031, 0.014) for s in sides), mouth=front(0.0, -0.048),
        corners=tuple(front(s * 0.024, -0.048) for s in sides), upper_lip=front(0.0, -0.042),
        lower_lip=front(0.0, -0.055), nose_tip=front(0.0, -0.022) + [0, 0, 0.02],
        brows=tuple(front(s * 0.031, 0.034) for s in sides), inner_brows=tuple(front(s * 0.015, 0.03) for s in sides),
        cheeks=tuple(front(s * 0.038, -0.028) for s in sides), nostrils=tuple(front(s * 0.011, -0.026) for s in sides),
        chin=front(0.0, -0.084))


def sculpt(points: np.ndarray, marks: Landmarks) -> np.ndarray:
    """The face carved into the skull: displacement fields over its landmarks."""
    n = outward(points)
    offset = np.zeros_like(points)

    def push(amount, centre, sigma, direction=None):
        offset[:] += displacement(points, n, amount, centre, sigma, direction)

    for s, eye, brow, cheek, nostril in zip((1.0, -1.0), marks.eyes, marks.brows, marks.cheeks, marks.nostrils):
        push(-0.006, eye, (0.016, 0.011, 0.02))                           # eye socket
        push(0.006, brow + [0, 0.002, 0], (0.021, 0.006, 0.02))           # brow ridge
        push(0.0045, cheek + [s * 0.006, 0.02, 0], (0.015, 0.011, 0.03))  # cheekbone
        push(0.0055, nostril, (0.0055, 0.0045, 0.02))                     # the nose's wings
        push(-0.003, (s * 0.066, 0.035, 0.035), (0.012, 0.015, 0.02))     # temple
        ear = np.array([s * 0.068, 0.0, -0.014])
        push(0.013, ear, (0.01, 0.02, 0.0065), (s, 0.0, -0.35))           # ear
        push(-0.004, ear + [s * 0.01, -0.003, 0.003], (0.005, 0.01, 0.004), (s, 0.0, 0.0))  # its hollow
        push(0.004, (s * 0.047, -0.074, -0.012), (0.014, 0.013, 0.018), (s * 0.6, -1.0, 0.0))  # the jaw's angle
        push(0.003, (s * 0.046, -0.05, 0.045), (0.016, 0.02, 0.03))       # the cheek's fullness over the jaw
        push(-0.0025, marks.corners[0 if s > 0 else 1], (0.004, 0.004, 0.02))  # mouth corner
        push(-0.0022, nostril + [-s * 0.0045, -0.0048, 0.0], (0.0026, 0.0018, 0.01), (0, 1, 0.2))  # nostril
        push(0.0012, (s * 0.0035, marks.upper_lip[1] + 0.0012, 0.0), (0.0026, 0.0016, 0.3), (0, 0.3, 1))  # lip's bow
        for t in np.linspace(0.0, 1.0, 5):  # the nasolabial fold, from the nose's wing to past the mouth's corner
            point = nostril + [s * 0.006, -0.002, 0.0] + t * np.array([s * 0.014, -0.022, 0.0])
            push(-0.0009, point, (0.0022, 0.0028, 0.02))
            push(0.0011, point + [s * 0.004, 0.003, 0.0], (0.004, 0.004, 0.02))  # the cheek above it
    push(0.0105, front(0.0, -0.014), (0.0055, 0.0125, 0.03), (0, 0, 1))   # nose bridge
    push(-0.002, front(0.0, 0.022), (0.008, 0.005, 0.03), (0, 0, 1))      # the dip at its root
    push(0.013, marks.nose_tip - [0, 0, 0.02], (0.0085, 0.0075, 0.03), (0, -0.15, 1))  # nose tip
    push(0.007, front(0.0, -0.052), (0.03, 0.022, 0.04), (0, 0, 1))       # the mouth and jaw forward
    push(-0.0025, front(0.0, -0.035), (0.004, 0.004, 0.02))               # the groove under it
    push(0.005, marks.upper_lip, (0.016, 0.0038, 0.02), (0, 0.1, 1))     # upper lip
    push(0.0058, marks.lower_lip, (0.0145, 0.0048, 0.02), (0, -0.2, 1))   # lower lip
    push(-0.004, marks.mouth, (0.021, 0.0014, 0.02), (0, 0, 1))           # the line between them
    push(0.011, marks.chin, (0.016, 0.012, 0.03), (0, -0.25, 1))          # chin
    return points + offset


def expression_fields(points: np.ndarray, marks: Landmarks) -> dict[str, np.ndarray]:
    """The named blendshapes as displacements of the sculpted head: modifiers
    over one region each, then emotions made of modifiers and their own touches."""
    n = outward(points)

    def field(amount, centre, sigma, direction=None):
        return displacement(points, n, amount, centre, sigma, direction, REGION_REACH)

    shapes: dict[str, np.ndarray] = {}
    for side, s, eye, brow, inner, corner, cheek, nostril in zip(
            "LR", (1.0, -1.0), marks.eyes, marks.brows, marks.inner_brows, marks.corners, marks.cheeks,
            marks.nostrils):
        shapes[f"blink_{side}"] = _lid_turn(points, marks, s, blink_angle())
        shapes[f"squint_{side}"] = field(1.0, eye + [0, -0.008, 0.003], (0.013, 0.005, 0.014), (0, 0.0045, 0.002)) \
            + field(1.0, cheek, (0.015, 0.012, 0.02), (0, 0.002, 0.001))
        shapes[f"brow_up_{side}"] = field(1.0, brow, (0.02, 0.011, 0.03), (0.0, 0.0075, 0.001))
        shapes[f"brow_down_{side}"] = field(1.0, inner, (0.012, 0.01, 0.03), (-s * 0.0035, -0.006, 0.002))
        shapes[f"smirk_{side}"] = field(1.0, corner, (0.012, 0.01, 0.02), (s * 0.0055, 0.0075, -0.003)) \
            + field(1.0, cheek, (0.016, 0.014, 0.02), (0.0, 0.003, 0.002))
        shapes[f"cheek_puff_{side}"] = field(0.009, cheek + [0, -0.01, 0], (0.015, 0.014, 0.02))
        shapes[f"sneer_{side}"] = field(1.0, nostril, (0.008, 0.008, 0.02), (0.0, 0.004, 0.001)) \
            + field(1.0, (s * 0.01, marks.upper_lip[1], marks.upper_lip[2]), (0.008, 0.004, 0.02), (0, 0.003, 0.001))
    mouth_region = (0.022, 0.012, 0.02)
    shapes["mouth_left"] = field(1.0, marks.mouth, mouth_region, (0.007, 0.0, -0.001))
    shapes["mouth_right"] = field(1.0, marks.mouth, mouth_region, (-0.007, 0.0, -0.001))
    lips = gaussian(points, marks.mouth, (0.02, 0.01, 0.02), REGION_REACH)[:, None]
    shapes["lip_pucker"] = lips * np.stack([-0.35 * (points[:, 0] - marks.mouth[0]), np.zeros(len(points)),
                                            np.full(len(points), 0.007)], axis=1)
    shapes["jaw_open"] = _jaw(points, marks, 0.3)

    def corners_by(vector):
        return sum(field(1.0, c, (0.011, 0.009, 0.02), (s * vector[0], vector[1], vector[2]))
                   for s, c in zip((1.0, -1.0), marks.corners))

    both = {name: shapes[f"{name}_L"] + shapes[f"{name}_R"] for name in ("blink", "squint", "brow_up", "brow_down",
                                                                      "smirk", "sneer")}
    upper_lids = _lid_turn(points, marks, 1.0, -0.15) + _lid_turn(points, marks, -1.0, -0.15)
    shapes["smile"] = both["smirk"] + 0.4 * both["squint"] + corners_by((0.002, 0.001, 0.0))
    shapes["frown"] = corners_by((0.0, -0.0065, 0.0)) + 0.5 * both["brow_down"]
    shapes["surprise"] = both["brow_up"] + 0.6 * shapes["jaw_open"] + upper_lids
    shapes["anger"] = 1.2 * both["brow_down"] + 0.5 * both["sneer"] + \
        field(1.0, marks.upper_lip, (0.016, 0.004, 0.02), (0, -0.002, 0)) + \
        field(1.0, marks.lower_lip, (0.015, 0.005, 0.02), (0, 0.0025, 0.001))
    shapes["sadness"] = sum(field(1.0, b, (0.01, 0.009, 0.03), (0, 0.0055, 0)) for b in marks.inner_brows) + \
        0.7 * corners_by((0.0, -0.006, 0.0))
    shapes["disgust"] = both["sneer"] + 0.5 * both["squint"] + \
        field(1.0, marks.upper_lip, (0.016, 0.004, 0.02), (0, 0.004, 0.002))
    shapes["fear"] = sum(field(1.0, b, (0.012, 0.01, 0.03), (-s * 0.003, 0.005, 0))
                         for s, b in zip((1.0, -1.0), marks.inner_brows)) + \
        corners_by((0.006, -0.002, 0.0)) + 0.25 * shapes["jaw_open"] + upper_lids
    return shapes


def _jaw(points: np.ndarray, marks: Landmarks, angle: float) -> np.ndarray:
    """The jaw turned open about its hinge: the face below the lips, fading out towards the back."""
    hinge = np.array([0.0, -0.012, -0.012])
    rotation = transforms.rotation((1.0, 0.0, 0.0), angle)[:3, :3]
    weight = smoothstep(marks.mouth[1] + 0.001, marks.mouth[1] - 0.012, points[:, 1]) * \
        smoothstep(-0.025, 0.01, points[:, 2])
    turned = (points - hinge) @ rotation.T + hinge
    return weight[:, None] * (turned - points)


EMOTIONS = ("smile", "frown", "surprise", "anger", "sadness", "disgust", "fear")


@dataclass
class Part:
    """One primitive's arrays: attributes by glTF name, triangle indices, and morph targets."""

    attributes: dict
    indices: np.ndarray
    targets: list
    target_names: list


def _skin_arrays(count: int, pairs: list[tuple[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """JOINTS_0 and WEIGHTS_0 from (joint name, weight per vertex) pairs, strongest first, normalized."""
    dense = np.zeros((count, len(JOINTS)))
    for name, weight in pairs:
        dense[:, JOINT[name]] += weight
    return strongest_influences(dense)


def _spherical_uv(points: np.ndarray) -> np.ndarray:
    """Longitude and colatitude of points about the head's centre, the seam at the back."""
    d = points / np.linalg.norm(points, axis=1, keepdims=True)
    return np.stack([np.arctan2(d[:, 0], d[:, 2]) / (2 * np.pi) + 0.5, np.arccos(np.clip(d[:, 1], -1, 1)) / np.pi],
                    axis=1).astype(np.float32)


def build_head() -> tuple[Part, np.ndarray, Landmarks]:
    """The sculpted head with its blendshapes (and the sculpt's own displacement, for occlusion)."""
    counts, indices, cage = cube_sphere_cage(CAGE_SPLITS)
    refined = refine_uniform(ControlMesh(counts, indices, cage), SUBDIVISION_LEVEL)
    quads = refined.face_indices.reshape(-1, 4)
    triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).astype(np.uint32)
    marks = landmarks()
    base = skull(face_weighted(refined.positions))
    positions = eyelids(sculpt(base, marks), marks)
    normals = primitives.vertex_normals(positions, triangles)
    depth = np.einsum("nc,nc->n", positions - base, outward(base))
    shapes = expression_fields(positions, marks)
    targets, names = [], []
    for name, delta in shapes.items():
        moved = primitives.vertex_normals(positions + delta, triangles)
        targets.append({"POSITION": delta.astype(np.float32), "NORMAL": (moved - normals).astype(np.float32)})
        names.append(name)
    y = positions[:, 1]
    joints, weights = _skin_arrays(len(positions), [("head", 1.0 - 0.6 * smoothstep(-0.06, -0.1, y)),
                                                    ("neck", 0.6 * smoothstep(-0.06, -0.1, y))])
    occlusion = np.clip(1.0 + 28.0 * np.minimum(depth, 0.0), 0.55, 1.0)  # the sculpt's dents: sockets, corners
    attributes = {"POSITION": positions.astype(np.float32), "NORMAL": normals, "TEXCOORD_0": _spherical_uv(positions),
                  "JOINTS_0": joints, "WEIGHTS_0": weights, "_OCCLUSION": occlusion.astype(np.float32),
                  "_CURVATURE": vertex_curvature(positions, normals, triangles)}
    return Part(attributes, triangles, targets, names), depth, marks


def _shape_torso(positions: np.ndarray) -> None:
    """A lathe's round section made a chest, in place: wider than deep below the shoulders, its top
    sloped down from the neck to the arms; the torso's and the dress's alike, so the dress keeps to her."""
    chest = smoothstep(-0.14, -0.19, positions[:, 1])
    positions[:, 0] *= 1.0 + 0.22 * chest
    positions[:, 2] *= 1.0 - 0.3 * chest
    _slope_shoulders(positions)


def _slope_shoulders(positions: np.ndarray) -> None:
    """Slope the top of the torso (and of the dress over it) from the neck down to the arms, as the
    trapezius does, where a lathe leaves a box's flat top: in place, more the farther out."""
    rise = smoothstep(-0.3, -0.2, positions[:, 1])
    positions[:, 1] -= 0.2 * rise * np.clip(np.abs(positions[:, 0]) - 0.05, 0.0, None)


#: Where the collarbones and the neck's sternocleidomastoid muscles run, seen from the front (x, y), her left.
CLAVICLE = np.array([(0.016, -0.168), (0.05, -0.173), (0.09, -0.179), (0.125, -0.181), (0.15, -0.187)])
NECK_MUSCLE = np.array([(0.04, -0.072), (0.03, -0.115), (0.011, -0.158)])


def _near_curve(points: np.ndarray, curve: np.ndarray, sigma: float) -> np.ndarray:
    """A ridge's weight: exp(-d^2 / 2 sigma^2) by each point's distance d (in x and y) to a polyline."""
    start, step = curve[:-1], np.diff(curve, axis=0)
    relative = points[:, None, :2] - start[None]
    t = np.clip(np.einsum("nkc,kc->nk", relative, step) / np.einsum("kc,kc->k", step, step), 0.0, 1.0)
    distance = np.linalg.norm(relative - t[..., None] * step[None], axis=2).min(axis=1)
    return np.exp(-0.5 * (distance / sigma) ** 2)


def _chest_and_neck(positions: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The front of the neck and chest carved as anatomy shows it: collarbones with the hollows above
    them, the notch between their inner ends, and the neck's muscles running down to it."""
    facing = smoothstep(0.0, 0.03, positions[:, 2])
    offset = np.zeros(len(positions))
    for s in (1.0, -1.0):
        mirror = np.array([s, 1.0])
        offset += 0.003 * _near_curve(positions, CLAVICLE * mirror, 0.0045)
        offset -= 0.0025 * _near_curve(positions, (CLAVICLE[1:4] + [0.0, 0.013]) * mirror, 0.006)
        offset += 0.0022 * _near_curve(positions, NECK_MUSCLE * mirror, 0.005)
    offset -= 0.0035 * gaussian(positions[:, :2], (0.0, -0.163), (0.01, 0.008))
    return positions + (facing * offset)[:, None] * normals


def build_body() -> Part:
    """Torso, neck and both arms, skinned to the chest, neck, shoulders and elbows."""
    profile = [(0.0, -0.66), (0.105, -0.65), (0.118, -0.5), (0.14, -0.34), (0.148, -0.255), (0.14, -0.21),
               (0.11, -0.175), (0.072, -0.15), (0.058, -0.128), (0.053, -0.09), (0.05, -0.05), (0.0, -0.02)]
    torso = primitives.lathe(primitives.smooth_profile(profile, 90), 96)
    positions = torso.positions.astype(np.float64) * [-1.0, 1.0, -1.0]  # the seam at her back
    y = positions[:, 1]
    _shape_torso(positions)
    positions = _chest_and_neck(positions, primitives.vertex_normals(positions, torso.indices))
    parts = [(positions, torso.indices, torso.texcoords,
              [("chest", 1.0 - smoothstep(-0.16, -0.11, y)), ("neck", smoothstep(-0.16, -0.11, y))])]
    arm_profile = [(0.0, 0.03), (0.03, 0.02), (0.041, 0.0), (0.037, -0.12), (0.03, -0.25), (0.031, -0.29),
                   (0.026, -0.45), (0.021, -0.5), (0.027, -0.54), (0.024, -0.6), (0.0, -0.625)]
    for side, s in (("L", 1.0), ("R", -1.0)):
        arm = primitives.lathe(primitives.smooth_profile(arm_profile, 48), 32)
        local = arm.positions.astype(np.float64) * [-1.0, 1.0, -1.0]  # the seam behind the arm
        along = -local[:, 1]
        rest = transforms.rotation((0.0, 0.0, 1.0), s * ARM_SPLAY)[:3, :3]
        shoulder = np.array(JOINTS[JOINT[f"shoulder_{side}"]][2])
        placed = local @ rest.T + shoulder + [-0.015 * s, -0.02, 0.0]  # its top sunk into the shoulder
        elbow = smoothstep(0.24, 0.31, along)
        torso_share = 0.35 * smoothstep(0.05, -0.02, along)
        parts.append((placed, arm.indices, arm.texcoords, [("chest", torso_share),
                                                          (f"shoulder_{side}", (1.0 - elbow) * (1.0 - torso_share)),
                                                          (f"elbow_{side}", elbow * (1.0 - torso_share))]))
    part = skinned_part(parts)
    part.attributes["_CURVATURE"] = vertex_curvature(part.attributes["POSITION"], part.attributes["NORMAL"],
                                                     part.indices)
    return part


def skinned_part(pieces) -> Part:
    """One part of several skinned pieces, each (points, triangles, texture coordinates, [(joint name,
    weights)]): each piece's normals from its own triangles, its triangles moved past the pieces before."""
    arrays = {"POSITION": [], "NORMAL": [], "TEXCOORD_0": [], "JOINTS_0": [], "WEIGHTS_0": []}
    indices, base = [], 0
    for points, triangles, texcoords, pairs in pieces:
        arrays["POSITION"].append(points.astype(np.float32))
        arrays["NORMAL"].append(primitives.vertex_normals(points, triangles))
        arrays["TEXCOORD_0"].append(texcoords)
        joints, weights = _skin_arrays(len(points), pairs)
        arrays["JOINTS_0"].append(joints)
        arrays["WEIGHTS_0"].append(weights)
        indices.append(triangles + base)
        base += len(points)
    attributes = {name: np.concatenate(values) for name, values in arrays.items()}
    return Part(attributes, np.concatenate(indices).astype(np.uint32), [], [])


def build_dress() -> Part:
    """A dress over the torso from under the arms down, skinned to the chest."""
    profile = [(0.0, -0.7), (0.125, -0.69), (0.128, -0.5), (0.146, -0.34), (0.15, -0.27), (0.1, -0.255)]
    dress = primitives.lathe(primitives.smooth_profile(profile, 60), 96)
    positions = dress.positions.astype(np.float64) * [-1.0, 1.0, -1.0]
    _shape_torso(positions)
    joints, weights = _skin_arrays(len(positions), [("chest", np.ones(len(positions)))])
    return Part({"POSITION": positions.astype(np.float32), "NORMAL": primitives.vertex_normals(positions, dress.indices),
                 "TEXCOORD_0": dress.texcoords, "JOINTS_0": joints, "WEIGHTS_0": weights}, dress.indices, [], [])


def scalp_mask(positions: np.ndarray) -> np.ndarray:
    """Where hair grows: above a hairline that runs from the forehead, over
    the temples, round behind the ears to the nape."""
    d = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    hairline = 0.034 + 0.048 * np.maximum(d[:, 2], 0.0) ** 1.5 - 0.095 * np.maximum(-d[:, 2], 0.0)
    ears = np.maximum(gaussian(positions, (0.075, -0.004, -0.01), (0.02, 0.03, 0.02)),
                      gaussian(positions, (-0.075, -0.004, -0.01), (0.02, 0.03, 0.02)))
    return smoothstep(hairline, hairline + 0.012, positions[:, 1]) * (1.0 - ears)


def build_hair(head: Part, guides: int = 400, strands: int = 11000, seed: int = 7) -> tuple[Part, hair.ScalpPoints]:
    """Long hair from a parting on her left, combed back over the top and
    falling down both sides of her face to the shoulders, its strands drawn
    into locks about their guides; the strands rooted on the scalp and skinned
    as it is; and the roots (each strand's vertices follow one another, two a
    point)."""
    positions, normals = head.attributes["POSITION"], head.attributes["NORMAL"]
    mask = scalp_mask(positions.astype(np.float64))
    field = hair.CombField(parting=(0.012, 0.088, 0.095), sweep=(0.0, 0.0, -0.75), gravity=1.6, spread=0.8)
    skull_box = ((0.0, 0.004, -0.006), HEAD_RADII * [1.04, 1.05, 1.05])
    guide_roots = hair.scalp_points(positions, normals, head.indices, mask, guides, seed=seed)
    guide_strands = hair.grow_strands(guide_roots, field, length=0.24, segments=14, stiffness=0.3, noise=0.1,
                                      lift=0.1, head=skull_box, seed=seed + 1)
    roots = hair.scalp_points(positions, normals, head.indices, mask, strands, seed=seed + 2)
    children = hair.child_strands(guide_strands, roots, clump=0.6, frizz=0.002, seed=seed + 3)
    attributes, indices = hair.ribbons(children, root_width=0.0012, tip_width=0.0005)
    joints, weights = hair.root_skin(head.attributes["JOINTS_0"], head.attributes["WEIGHTS_0"], head.indices, roots)
    points = children.shape[1] * 2
    attributes["JOINTS_0"] = np.repeat(joints, points, axis=0)
    attributes["WEIGHTS_0"] = np.repeat(weights, points, axis=0)
    shade = np.random.default_rng(seed + 4).uniform(0.8, 1.15, len(children)).astype(np.float32)
    attributes["COLOR_0"] = np.repeat(np.stack([shade, shade, shade, np.ones_like(shade)], 1), points, axis=0)
    return Part(attributes, indices, [], []), roots


def brow_mask(positions: np.ndarray) -> np.ndarray:
    """Where eyebrows grow: an arched band over each eye, five millimetres deep at its inner end
    tapering to two at its tail, highest two thirds of the way out."""
    across = np.abs(positions[:, 0])
    along = (across - 0.012) / 0.038
    arch = 0.028 + 0.0065 * np.sin(np.pi * np.clip(along, 0.0, 1.0) ** 0.8)
    depth = 0.0025 - 0.0015 * np.clip(along, 0.0, 1.0)
    band = smoothstep(depth + 0.0008, depth - 0.0008, np.abs(positions[:, 1] - arch))
    ends = smoothstep(-0.05, 0.08, along) * smoothstep(1.05, 0.9, along)
    return band * ends * (positions[:, 2] > 0.04)


def _lash_curves(marks: Landmarks, count: int, seed: int) -> list[np.ndarray]:
    """Eyelashes along each eye's upper margin (longest mid-lid) and, fewer and shorter, its lower one:
    each leaves the lid along the eyeball's normal and curls away from the eye, five points long."""
    rng = np.random.default_rng(seed)
    half_width, upper, lower, tilt = OPENING
    curl = np.linspace(0.0, 1.0, 5)[:, None]
    lids = []
    for share, height, length, lift in ((1.0, upper, 0.0085, 1.0), (0.45, -lower, 0.004, -1.0)):
        across = np.sort(rng.uniform(-0.97, 0.97, int(count * share)))  # +1 the outer corner, as in _opening
        lids.append((across, length * rng.uniform(0.85, 1.1, len(across)), height, lift))
    curves = []
    for side, centre in zip((1.0, -1.0), eye_centres(marks)):  # the right eye's the left's mirror image
        for across, lengths, height, lift in lids:
            for u, length in zip(across, lengths):
                bulge = 1.0 - u * u
                x, y = side * u * half_width, tilt * u + height * (bulge ** 0.7 if lift > 0 else bulge)
                normal = np.array([x, y, np.sqrt((EYE_RADIUS + LID) ** 2 - x * x - y * y)]) / (EYE_RADIUS + LID)
                root = centre + (EYE_RADIUS + LID) * normal
                reach = length * (0.45 + 0.55 * bulge)
                curves.append(root + reach * (0.9 * curl * normal + lift * curl ** 2 * [0.0, 0.6, 0.0] +
                                              side * 0.25 * u * curl * [1.0, 0.0, 0.0]))
    return curves


def build_face_hair(head: Part, marks: Landmarks, brows: int = 1400, lashes: int = 110, seed: int = 5) -> Part:
    """Eyebrows grown over ``brow_mask`` and lashes along the lids, as ribbons skinned to the head; each
    strand rides on its root through the face's blendshapes (their displacement at the root, the whole
    strand), so brows lift and lashes close with the lids."""
    positions, normals = head.attributes["POSITION"], head.attributes["NORMAL"]
    roots = hair.scalp_points(positions, normals, head.indices, brow_mask(positions.astype(np.float64)), brows,
                              seed=seed)
    field = hair.CombField(parting=(0.0, 0.016, 0.1), sweep=(0.0, 0.15, 0.0), gravity=0.0, spread=1.0)
    brow_strands = hair.grow_strands(roots, field, length=0.0075, segments=3, stiffness=0.2, noise=0.08,
                                     lift=0.12, seed=seed + 1)
    lash_curves = _lash_curves(marks, lashes, seed + 2)
    curves = list(brow_strands) + lash_curves
    widths = [np.linspace(0.00019, 0.00005, brow_strands.shape[1])] * len(brow_strands) + \
        [np.linspace(0.0003, 0.00008, len(curve)) for curve in lash_curves]
    attributes, indices = hair.curve_ribbons(curves, widths)
    starts = np.array([curve[0] for curve in curves])
    vertices = 2 * np.array([len(curve) for curve in curves])
    count = int(vertices.sum())
    attributes["JOINTS_0"], attributes["WEIGHTS_0"] = _skin_arrays(count, [("head", np.ones(count))])
    shapes = expression_fields(starts, marks)
    targets = [{"POSITION": np.repeat(shapes[name], vertices, axis=0).astype(np.float32)} for name in head.target_names]
    return Part(attributes, indices, targets, list(head.target_names))


def eye_centres(marks: Landmarks) -> tuple[np.ndarray, np.ndarray]:
    """Each eyeball's centre: behind its landmark, the cornea EYE_RECESS under the skull's surface."""
    return tuple(eye - [0.0, 0.0, EYE_RADIUS + EYE_RECESS] for eye in marks.eyes)


def _opening(points: np.ndarray, centre: np.ndarray, side: float) -> tuple[np.ndarray, np.ndarray]:
    """How far inside the eye's almond-shaped opening points lie (1 inside, 0 outside, a band of about
    two millimetres between), and how far up from its lower margin to its upper one (0 to 1)."""
    half_width, upper, lower, tilt = OPENING
    across = side * (points[:, 0] - centre[0]) / half_width
    bulge = np.clip(1.0 - across ** 2, 0.0, None)
    up = points[:, 1] - centre[1] - tilt * across
    top, bottom = upper * bulge ** 0.7, -lower * bulge
    inside = np.minimum(smoothstep(-0.0009, 0.0009, top - up), smoothstep(-0.0009, 0.0009, up - bottom))
    height = np.clip((up - bottom) / np.maximum(top - bottom, 1e-6), 0.0, 1.0)
    return inside * smoothstep(1.05, 0.9, np.abs(across)), height


def _lid_zone(points: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Where the lids wrap the eyeball: all of it over the ball, none from the orbit's rim out."""
    reach = np.hypot(points[:, 0] - centre[0], 1.2 * (points[:, 1] - centre[1]))
    return smoothstep(EYE_RADIUS + 0.006, EYE_RADIUS - 0.001, reach) * (points[:, 2] > centre[2])


def eyelids(points: np.ndarray, marks: Landmarks) -> np.ndarray:
    """The skin about each eye laid over its eyeball: a lid LID thick on the ball's sphere, and inside
    the opening tucked behind it, so that the ball shows through a clean almond (the depth test draws
    the lids' margins where the skin passes through the ball)."""
    z = points[:, 2].copy()
    for side, centre in zip((1.0, -1.0), eye_centres(marks)):
        zone = _lid_zone(points, centre)
        near = zone > 0
        r2 = (points[near, 0] - centre[0]) ** 2 + (points[near, 1] - centre[1]) ** 2
        lid = centre[2] + np.sqrt(np.clip((EYE_RADIUS + LID) ** 2 - r2, 0.0, None))
        tucked = centre[2] + np.sqrt(np.clip(EYE_RADIUS ** 2 - r2, 0.0, None)) - 0.003
        inside, _ = _opening(points[near], centre, side)
        z[near] += zone[near] * (lid + inside * (tucked - lid) - z[near])
    return np.column_stack([points[:, :2], z])


def _lid_turn(points: np.ndarray, marks: Landmarks, side: float, angle: float) -> np.ndarray:
    """The upper lid turned down over the eyeball by ``angle`` (radians; negative raises it) about the
    ball's centre, as the displacement of a blendshape: its margin and what is tucked under it all the
    way, fading out above the lid's fold."""
    centre = eye_centres(marks)[0 if side > 0 else 1]
    _, height = _opening(points, centre, side)
    weight = _lid_zone(points, centre) * smoothstep(0.0, 0.35, height) * \
        smoothstep(centre[1] + 0.014, centre[1] + 0.006, points[:, 1])
    turn = angle * weight
    relative = points - centre
    cos, sin = np.cos(turn), np.sin(turn)
    turned = np.column_stack([relative[:, 0], cos * relative[:, 1] - sin * relative[:, 2],
                              sin * relative[:, 1] + cos * relative[:, 2]])
    return turned - relative


def blink_angle() -> float:
    """How far the upper lid turns to meet the lower one (radians about the eyeball's centre)."""
    _, upper, lower, _ = OPENING
    reach = EYE_RADIUS + LID
    return float(np.arcsin(upper / reach) + np.arcsin(lower / reach))


def texel_points(size: int) -> np.ndarray:
    """The skull's point under each texel of the head's size x size spherical maps (``_spherical_uv``'s
    longitude and colatitude), row by row."""
    u, v = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size)
    theta, phi = v * np.pi, (u - 0.5) * 2 * np.pi
    directions = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), np.sin(theta) * np.cos(phi)], -1)
    return skull(directions.reshape(-1, 3))


def freckles(points: np.ndarray, marks: Landmarks, shape: tuple[int, int], count: int = 900,
             seed: int = 13) -> np.ndarray:
    """Freckles over the nose and the tops of the cheeks, as a map of ``shape`` over the texels whose
    skull points are ``points``: ``count`` spots of random strength scattered as densely as the zone is
    strong, each about two texels across; in [0, 1]."""
    from scipy.ndimage import gaussian_filter
    zone = gaussian(points, front(0.0, -0.006), (0.011, 0.012, 0.05)) + \
        sum(gaussian(points, cheek + [0.0, 0.012, 0.0], (0.02, 0.011, 0.04)) for cheek in marks.cheeks)
    zone *= points[:, 2] > 0
    rng = np.random.default_rng(seed)
    spots = np.zeros(len(points))
    np.add.at(spots, rng.choice(len(points), count, p=zone / zone.sum()), rng.uniform(0.3, 1.0, count))
    spots = gaussian_filter(spots.reshape(shape), 0.7, mode="wrap")
    return np.clip(spots / np.percentile(spots[spots > 0], 99), 0.0, 1.0)


def head_maps(size: int = 512, seed: int = 11) -> dict[str, np.ndarray]:
    """The head's maps in its spherical texture coordinates: colour (with
    the front specular in alpha; freckles over the nose and cheeks), bump
    (tangent-space normal, the side specular in alpha), blood colour, blood
    transmission (more blood where skin is thin: lips, nose, cheeks, ears)."""
    from scipy.ndimage import gaussian_filter
    points = texel_points(size)
    marks = landmarks()
    rng = np.random.default_rng(seed)
    blotch = gaussian_filter(rng.normal(0, 1, (size, size)), 6, mode="wrap")
    pores = gaussian_filter(rng.normal(0, 1, (size, size)), 0.8, mode="wrap")
    lips = (gaussian(points, marks.upper_lip, (0.017, 0.005, 0.03)) +
            gaussian(points, marks.lower_lip, (0.016, 0.006, 0.03))).reshape(size, size)
    flush = sum(gaussian(points, c, (0.02, 0.016, 0.04)) for c in marks.cheeks).reshape(size, size) + \
        gaussian(points, marks.nose_tip, (0.01, 0.01, 0.05)).reshape(size, size)
    ears = sum(gaussian(points, (s * 0.08, -0.004, -0.01), (0.015, 0.025, 0.015)) for s in (1, -1)).reshape(size, size)
    tone = np.array([0.6, 0.4, 0.31]) * (1.0 + 0.04 * blotch / blotch.std())[..., None]
    lip_share = 0.6 * np.clip(lips, 0, 1)[..., None] ** 0.7
    colour = tone * (1 - lip_share) + np.array([0.5, 0.16, 0.16]) * lip_share
    freckle = 0.3 * freckles(points, marks, (size, size))[..., None]
    colour = colour * (1 - freckle) + np.array([0.36, 0.17, 0.08]) * freckle
    front_specular = 0.55 + 0.35 * np.clip(lips, 0, 1) + 0.1 * np.clip(flush, 0, 1)
    slope_x, slope_y = np.gradient(pores / pores.std() * 0.01)
    bump = np.stack([-slope_x, -slope_y, np.ones_like(slope_x)], -1)
    bump /= np.linalg.norm(bump, axis=-1, keepdims=True)
    side_specular = np.full((size, size), 0.85)
    transmission = np.stack([np.full((size, size), 0.15), 0.35 + 0.5 * np.clip(ears + 0.6 * flush, 0, 1),
                             0.1 + 0.6 * np.clip(lips, 0, 1), 0.3 + 0.6 * np.clip(ears + flush, 0, 1)], -1)

    def rgba8(rgb, alpha):
        return np.clip(np.rint(np.concatenate([rgb, alpha[..., None]], -1) * 255), 0, 255).astype(np.uint8)

    return {"color_map": rgba8(srgb_encode(np.clip(colour, 0, 1)), np.clip(front_specular, 0, 1)),
            "bump_map": rgba8(bump * 0.5 + 0.5, side_specular),
            "blood_color_map": rgba8(srgb_encode(np.broadcast_to([0.72, 0.1, 0.07], (size, size, 3)) *
                                          (1 + 0.05 * blotch[..., None] / blotch.std())), np.ones((size, size))),
            "blood_transmission_map": np.clip(np.rint(transmission * 255), 0, 255).astype(np.uint8)}
