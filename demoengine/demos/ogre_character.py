"""The Ogre, box-modelled procedurally as a Catmull-Clark control mesh: a
torso box with a pot belly, thick legs and feet, arms with hands of four
fingers and a thumb, a neck and a head with a jaw, a brow ridge, ears and a
nose, all extruded from it, then one modelling subdivision and the creases
a modeller would put (the lips, the brow, the knuckles' nails); and his
loincloth, a sheet hung from a belt over him. Metres; +Y up, facing +Z; his
left is +X.
"""

from __future__ import annotations

import numpy as np

from ..geometry import primitives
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
    mesh.extrude(belly, (0.0, -0.06, 0.14), 1.1)  # a pot belly, low and forward, rounding in
    mesh.extrude(belly, (0.0, -0.02, 0.06), 0.75)
    for s in (1.0, -1.0):
        # A leg from the bottom: hip, thigh, knee, shin, ankle; then the foot forward and toes.
        leg = mesh.select(lambda c, n, s=s: (n[:, 1] < -0.9) & (s * c[:, 0] > 0.12) & (np.abs(c[:, 2]) < 0.16))
        for drop, scale in ((0.1, (1.65, 1.0, 1.15)), (0.12, 1.0), (0.12, 0.85), (0.1, 0.95), (0.06, 1.08),
                            (0.12, 0.95), (0.12, 0.8), (0.1, 0.85), (0.06, 1.0)):  # hip, thigh, knee, calf, shin, ankle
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
        # Four fingers from the hand's end, two joints each, spread from the hand's middle.
        hand = mesh.select(lambda c, n, s=s: (s * n[:, 0] > 0.7) & (s * c[:, 0] > 1.0))
        normals, centroids = mesh.normals(), mesh.centroids()
        middle = centroids[hand].mean(axis=0)
        for f in hand.tolist():
            away = centroids[f] - middle
            way = normals[f] + 0.6 * away / np.linalg.norm(away)
            for length, scale in ((0.07, 0.8), (0.06, 0.85), (0.055, 0.7)):
                mesh.extrude([f], way / np.linalg.norm(way) * length, scale)
        # A thumb from the front of the hand by the palm: forward, then bending out along the fingers.
        thumb = mesh.select(lambda c, n, s=s: (n[:, 2] > 0.85) & (s * c[:, 0] > 1.2) & (s * c[:, 0] < 1.28) &
                            (c[:, 1] < 1.2))
        for offset, scale in (((0.0, -0.02, 0.08), 0.9), ((s * 0.04, -0.01, 0.06), 0.85),
                              ((s * 0.05, 0.0, 0.04), 0.7)):
            mesh.extrude(thumb, offset, scale)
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
    """The Ogre's control mesh: the box steps and the modelling subdivision, creases kept; then his nose,
    from the finer faces of the snout's slope between his eyes (out over the upper lip, then its bulb), and
    his brow over his eyes."""
    mesh = box_steps().subdivided(MODELLING_LEVELS)
    bridge = mesh.select(lambda c, n: (n[:, 1] > 0.5) & (n[:, 2] > 0.6) & (np.abs(c[:, 0]) < 0.1) &
                         (c[:, 1] > 2.07) & (c[:, 1] < 2.12) & (c[:, 2] > 0.3))
    mesh.extrude(bridge, (0.0, 0.0, 0.06), (0.75, 1.0, 1.0))
    mesh.extrude(bridge, (0.0, -0.05, 0.06), (1.15, 1.1, 1.0))  # the bulb, broader than the bridge
    # A heavy brow: the row of faces above his eyes brought forward and down over them, its rim a little sharp.
    ridge = mesh.select(lambda c, n: (n[:, 2] > 0.3) & (np.abs(c[:, 0]) < 0.24) & (c[:, 1] > 2.15) &
                        (c[:, 1] < 2.185))
    mesh.extrude(ridge, (0.0, -0.03, 0.1), (1.08, 0.9, 1.0))
    mesh.crease(ridge, 0.6)
    return mesh


#: His loincloth: the belt's top and bottom, the hem's height at his sides and at the flaps before and
#: behind him, how far the cloth stands off his skin and flares out below the belt (metres).
BELT_TOP, BELT_BOTTOM, HEM_SIDES, HEM_FLAPS = 1.04, 0.97, 0.82, 0.5
CLOTH_CLEARANCE, CLOTH_FLARE = 0.012, 0.12


def loincloth(skin: np.ndarray, columns: int = 96, rows: int = 24, seed: int = 9):
    """His loincloth as a hide hangs from a belt: each column of the sheet falls straight down over
    whatever of him stands out below the belt (the belly, the thighs), a little off his ``skin`` (points on
    his rest surface) and flaring; short at his sides, long in flaps before and behind, the hem ragged.
    Returns the sheet (primitives.MeshData; v runs down it, the belt its top ``belt_share`` of v)."""
    joints, weights = skin_weights(skin)
    arms = [JOINT[f"{name}_{side}"] for name in ("shoulder", "elbow", "wrist") for side in "LR"]
    skin = skin[~np.isin(joints[np.arange(len(skin)), np.argmax(weights, axis=1)], arms)]  # his trunk and legs
    rng = np.random.default_rng(seed)
    angle = np.linspace(-np.pi, np.pi, columns + 1)  # from behind him, round by his right, the front, his left
    knots = rng.uniform(-1.0, 1.0, 24)
    ragged = np.interp(angle, np.linspace(-np.pi, np.pi, 25), np.r_[knots, knots[0]])  # round, no seam
    hem = HEM_SIDES + (HEM_FLAPS - HEM_SIDES) * np.abs(np.cos(angle)) ** 3 + 0.035 * ragged
    belt_rows = 3  # the belt's band, then the cloth from its bottom down to the hem
    band = np.linspace(BELT_TOP, BELT_BOTTOM, belt_rows + 1)[:, None]
    below = np.linspace(0.0, 1.0, rows - belt_rows + 1)[1:, None]
    height = np.concatenate([np.broadcast_to(band, (belt_rows + 1, columns + 1)),
                             BELT_BOTTOM + (hem[None] - BELT_BOTTOM) * below])  # (rows + 1, columns + 1)
    reach = _hanging_reach(skin, angle, height)
    belt = np.arange(rows + 1)[:, None] <= belt_rows
    out = reach + CLOTH_CLEARANCE + 0.008 * belt + CLOTH_FLARE * np.clip(BELT_BOTTOM - height, 0.0, None)
    positions = np.stack([out * np.sin(angle), height, out * np.cos(angle)], -1).reshape(-1, 3)
    texcoords, triangles = primitives.grid(columns, rows)
    texcoords[:, 1] = (BELT_TOP - height.reshape(-1)) / (BELT_TOP - HEM_FLAPS)
    texcoords[:, 0] *= 4.0  # the hide's texture four times round him
    return primitives.MeshData(positions.astype(np.float32), primitives.vertex_normals(positions, triangles),
                               texcoords.astype(np.float32), triangles.astype(np.uint32))


def _hanging_reach(skin: np.ndarray, angle: np.ndarray, height: np.ndarray) -> np.ndarray:
    """How far out from his axis a sheet hung from the belt must be at each of its columns' ``angle`` and
    ``height`` (rows, columns; the last column the first again): the skin's farthest point in that
    direction between the belt and that height, spread a column each way and smoothed round him."""
    from scipy.ndimage import gaussian_filter1d, maximum_filter1d
    columns = len(angle) - 1
    radius, direction = np.hypot(skin[:, 0], skin[:, 2]), np.arctan2(skin[:, 0], skin[:, 2])
    reach = np.zeros_like(height)
    below_belt = skin[:, 1] <= BELT_TOP + 0.02
    for j, a in enumerate(angle[:-1]):
        near = below_belt & (np.abs((direction - a + np.pi) % (2 * np.pi) - np.pi) < 1.5 * np.pi / columns)
        order = np.argsort(-skin[near, 1])  # the column's points from the belt down
        heights, farthest = -skin[near, 1][order], np.maximum.accumulate(radius[near][order]) if near.any() else None
        if farthest is None:
            continue
        passed = np.searchsorted(heights, 0.02 - height[:, j], side="right")  # points at or above y - 0.02
        reach[:, j] = np.where(passed > 0, farthest[np.maximum(passed - 1, 0)], 0.0)
    reach[:, :-1] = gaussian_filter1d(maximum_filter1d(reach[:, :-1], 3, axis=1, mode="wrap"), 1.5, axis=1,
                                      mode="wrap")
    reach = np.maximum.accumulate(reach, axis=0)  # it falls over what it passed, never back in
    reach[:, -1] = reach[:, 0]
    return reach


def belt_share() -> float:
    """The share of the loincloth's v (and of its hide texture's rows) that its belt takes."""
    return (BELT_TOP - BELT_BOTTOM) / (BELT_TOP - HEM_FLAPS)


#: The skeleton: (name, parent index, rest position in metres). His left is +X; "_L" joints are his left.
JOINTS = (
    ("hips", -1, (0.0, 0.95, 0.0)),
    ("spine", 0, (0.0, 1.18, 0.0)),
    ("chest", 1, (0.0, 1.42, 0.0)),
    ("neck", 2, (0.0, 1.7, 0.04)),
    ("head", 3, (0.0, 1.86, 0.06)),
    ("shoulder_L", 2, (0.42, 1.54, 0.0)), ("elbow_L", 5, (0.82, 1.37, 0.0)), ("wrist_L", 6, (1.18, 1.24, 0.0)),
    ("shoulder_R", 2, (-0.42, 1.54, 0.0)), ("elbow_R", 8, (-0.82, 1.37, 0.0)), ("wrist_R", 9, (-1.18, 1.24, 0.0)),
    ("hip_L", 0, (0.27, 0.86, 0.0)), ("knee_L", 11, (0.28, 0.5, 0.0)), ("ankle_L", 12, (0.28, 0.12, 0.02)),
    ("hip_R", 0, (-0.27, 0.86, 0.0)), ("knee_R", 14, (-0.28, 0.5, 0.0)), ("ankle_R", 15, (-0.28, 0.12, 0.02)),
)
JOINT = {name: index for index, (name, _, _) in enumerate(JOINTS)}
#: Where his eyes sit, deep under the brow ridge (their tops under its rim, so he glowers).
EYES = ((0.14, 2.105, 0.3), (-0.14, 2.105, 0.3))
#: His lower tusks: each root on the lower lip and its tip, up and out past the upper lip.
TUSKS = (((0.11, 1.88, 0.45), (0.15, 2.0, 0.5)), ((-0.11, 1.88, 0.45), (-0.15, 2.0, 0.5)))
#: Where a joint without a child bone reaches: the head up, the hands out to the fingertips, the feet forward.
_REACH = {"head": (0.0, 0.34, 0.04), "wrist_L": (0.4, -0.06, 0.0), "wrist_R": (-0.4, -0.06, 0.0),
          "ankle_L": (0.0, -0.08, 0.3), "ankle_R": (0.0, -0.08, 0.3)}


def bones() -> tuple[np.ndarray, np.ndarray]:
    """Each joint's bone as a segment (J, 2, 3): from the joint to its first child (or its reach)."""
    positions = np.array([p for _, _, p in JOINTS], dtype=np.float64)
    ends = positions.copy()
    for index, (name, _, _) in enumerate(JOINTS):
        children = [c for c, (_, parent, _) in enumerate(JOINTS) if parent == index]
        ends[index] = positions[children[0]] if children else positions[index] + _REACH[name]
    return positions, ends


def skin_weights(points: np.ndarray, influences: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Joints (N, 4) and weights (N, 4) of points: each bone weighs 1 / (d^2 + r^2)^2 by the point's
    distance d to it (r a few centimetres, so a point on a bone is not all its; past its end d counts
    half again), the strongest four kept; a limb's points do not reach the other side's limbs."""
    from ..geometry.deform import strongest_influences
    starts, ends = bones()
    axis = ends - starts
    t = np.clip(np.einsum("njc,jc->nj", points[:, None] - starts, axis) / np.einsum("jc,jc->j", axis, axis), 0, 1)
    nearest = starts + t[..., None] * axis
    distance = np.linalg.norm(points[:, None] - nearest, axis=2)
    distance[t >= 1.0] *= 1.5  # past a bone's end its child's bone holds the point (a heel is the foot's)
    weights = 1.0 / (distance ** 2 + 0.04 ** 2) ** 2
    side = np.array([1.0 if name.endswith("_L") else -1.0 if name.endswith("_R") else 0.0 for name, _, _ in JOINTS])
    weights[(side[None] * points[:, :1] < -0.05) & (side[None] != 0)] = 0.0  # the left's bones skip the right
    joints, kept = strongest_influences(weights / weights.sum(axis=1, keepdims=True), influences)
    # On the midline a left bone weighs what its right twin does: keep both or neither, so he stays symmetric.
    twin = np.array([JOINT[name.replace("_L", "_X").replace("_R", "_L").replace("_X", "_R")]
                     for name, _, _ in JOINTS])
    middle = np.flatnonzero(np.abs(points[:, 0]) < 1e-6)
    lonely = (side[joints[middle]] != 0) & ~np.any(joints[middle][:, :, None] == twin[joints[middle]][:, None, :],
                                                  axis=1)
    kept[middle] = np.where(lonely, 0.0, kept[middle])
    return joints, kept / kept.sum(axis=1, keepdims=True)


def texture_coordinates(points: np.ndarray) -> np.ndarray:
    """The creature seen from the front, one map for front and back (its maps are noise, and he is
    thin from front to back): u across his 3.2 m span, v down his 2.3 m height."""
    return np.stack([points[:, 0] / 3.2 + 0.5, (2.25 - points[:, 1]) / 2.3], axis=1).astype(np.float32)


def skin_maps(size: int = 512, seed: int = 5) -> dict[str, np.ndarray]:
    """The skin's maps in those coordinates: colour (olive, mottled, paler on the belly), bump
    (warty slopes, encoded 0.5 + 0.5 x), specular (wetter warts), displacement (the warts' height).
    The warts' noise is blurred a texel and a half (at 512, a centimetre: they read on his face close
    up), the mottle's blobs some 25 cm across whatever the size."""
    from scipy.ndimage import gaussian_filter
    rng = np.random.default_rng(seed)
    mottle = gaussian_filter(rng.normal(0, 1, (size, size)), 7 * size / 256, mode="wrap")
    warts = np.clip(gaussian_filter(rng.normal(0, 1, (size, size)), 1.6, mode="wrap"), 0, None)
    warts /= warts.max()
    v = (np.arange(size) + 0.5)[:, None] / size
    u = (np.arange(size) + 0.5)[None, :] / size
    belly = np.exp(-((u - 0.5) / 0.09) ** 2 - ((v - 0.52) / 0.12) ** 2)
    tone = np.array([0.26, 0.33, 0.12]) * (1.0 + 0.18 * mottle / mottle.std())[..., None]
    colour = tone * (1 - 0.45 * belly[..., None]) + np.array([0.45, 0.42, 0.22]) * 0.45 * belly[..., None]
    colour = colour * (1 - 0.25 * warts[..., None])
    slope_y, slope_x = np.gradient(warts * 6.0)
    bump = np.stack([0.5 + 0.5 * np.clip(slope_x, -1, 1), 0.5 + 0.5 * np.clip(slope_y, -1, 1),
                     np.full_like(warts, 0.5)], -1)
    specular = np.repeat((0.4 + 0.6 * warts)[..., None], 3, axis=-1)

    def srgb8(linear):
        return (np.clip(linear, 0, 1) ** (1 / 2.2) * 255 + 0.5).astype(np.uint8)
    return {"color_map": srgb8(colour), "bump_map": (bump * 255 + 0.5).astype(np.uint8),
            "specular_map": (specular * 255 + 0.5).astype(np.uint8),
            "displacement_map": (warts * 255 + 0.5).astype(np.uint8)}  # 8 bits: a scene file keeps it as a PNG
