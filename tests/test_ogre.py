"""The Ogre demo: the skeleton's weights (whole, mirrored, on the right
limbs), the baked occlusion (darker in the folds than on the crown), the
animation (his arm and head move, frames are a pure function of time), the
tessellation (within the asked error of the limit surface at every distance
of the camera, more triangles as it closes in), and the wireframe inset."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from demoengine.cli import main
from demoengine.demos import OgreDemo
from demoengine.demos import ogre_character as character
from demoengine.geometry.subdivision.tessellation import screen_error, tessellate
from demoengine.render import Renderer
from demoengine.render.subdivision import control_values, surface_tables

SIZE = (128, 72)


@pytest.fixture(scope="module")
def demo(device):
    built = OgreDemo(device)
    yield built
    built.release()


@pytest.fixture(scope="module")
def tessellation(demo):
    return surface_tables(demo.body).tessellation


def test_the_weights_are_whole_mirrored_and_on_the_right_limbs():
    cage = character.ogre_cage()
    joints, weights = character.skin_weights(cage.positions)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-5)
    names = [name for name, _, _ in character.JOINTS]
    strongest = np.array(names)[joints[np.arange(len(joints)), np.argmax(weights, axis=1)]]
    hands = cage.positions[:, 0] > 1.3
    assert set(strongest[hands]) <= {"wrist_L"}
    feet = (cage.positions[:, 1] < 0.05) & (cage.positions[:, 0] < 0)
    assert set(strongest[feet]) <= {"ankle_R"}
    crown = cage.positions[:, 1] > 2.15
    assert set(strongest[crown]) == {"head"}
    # His left is his right mirrored: each vertex's weights by joint equal its mirror's, sides swapped.
    mirror = {i: names.index(n.replace("_L", "_X").replace("_R", "_L").replace("_X", "_R"))
              for i, n in enumerate(names)}
    dense = np.zeros((len(joints), len(names)))
    np.add.at(dense, (np.arange(len(joints))[:, None], joints), weights)
    distance, partner = cKDTree(cage.positions * [-1, 1, 1]).query(cage.positions)
    paired = distance < 1e-6  # the cage is mirrored to float32 rounding
    assert paired.all()
    swapped = dense[:, [mirror[i] for i in range(len(names))]]
    np.testing.assert_allclose(dense[paired], swapped[partner[paired]], atol=1e-5)


def test_the_baked_occlusion_is_darker_in_the_folds(demo):
    occlusion = np.asarray(demo.body.attributes["_OCCLUSION"]).reshape(-1)
    positions = demo.body.attributes["POSITION"]
    x, y, z = positions.T
    assert occlusion.min() >= 0 and occlusion.max() <= 1
    crown = occlusion[y > 2.15].mean()
    folds = {"the mouth": (np.abs(x) < 0.2) & (np.abs(y - 1.96) < 0.03) & (z > 0.3),
             "under the chin": (np.abs(x) < 0.12) & (np.abs(y - 1.66) < 0.02) & (z > 0.15)}
    assert crown > 0.95
    for name, where in folds.items():
        assert where.sum() >= 2 and occlusion[where].mean() < crown - 0.3, name
    hands = np.flatnonzero(np.abs(x) > 1.25)
    darkest = hands[np.argmin(occlusion[hands])]  # in the fold where the thumb leaves the front of the hand
    assert occlusion[darkest] < crown - 0.3 and z[darkest] > 0.1


def test_his_arm_and_head_move_and_frames_are_a_pure_function_of_time(device, demo):
    rest = demo.view_at(0.0)
    rest.scene.update()
    start = control_values(demo.creature, demo.body)[:, :3].copy()
    demo.view_at(5.5).scene.update()
    moved = control_values(demo.creature, demo.body)[:, :3]
    right_hand = start[:, 0] < -1.3
    assert np.mean(moved[right_hand, 1] - start[right_hand, 1]) > 0.5  # the wave has the hand up
    crown = start[:, 1] > 2.15
    assert np.abs(moved[crown] - start[crown]).max() > 0.05  # the head turned
    renderer = Renderer(device)
    try:
        first = demo.render(renderer, 6.0, SIZE, msaa=0)
        demo.render(renderer, 2.0, SIZE, msaa=0)
        again = demo.render(renderer, 6.0, SIZE, msaa=0)
    finally:
        renderer.release()
    np.testing.assert_array_equal(first, again)


def test_the_ground_ends_at_a_horizon_under_a_sky_that_casts_no_shadow(device, demo):
    """The set as a viewer sees it: above the horizon a sky (bluer and darker towards the zenith, not
    the flat background), below it textured ground (its tones vary); the dome keeps out of the key
    light's shadow map, so the ground beside the ogre is lit."""
    renderer = Renderer(device)
    try:
        image = demo.render(renderer, 2.0, (160, 90), msaa=0)[..., :3].astype(np.float64)
    finally:
        renderer.release()
    top, horizon = image[1].mean(axis=0), image[20].mean(axis=0)
    assert top[2] > top[0] + 20 and horizon.mean() > top.mean()  # blue overhead, hazier down to the horizon
    ground = image[60:, :40].mean(-1)
    assert ground.std() > 4 and ground.mean() > 40
    sky = next(n for n in demo.scene.nodes if n.name == "sky")
    assert not sky.cast_shadows and sky.mesh.primitives[0].material.surface == "unlit"


@pytest.mark.parametrize("time", [0.5, 4.0, 7.0, 9.5])
def test_the_tessellation_is_within_the_asked_error_at_every_distance_of_the_camera(demo, tessellation, time):
    """At 1280 x 720, the demo's pose and camera: the CPU tessellation at the
    view's levels against the limit surface, in pixels (before displacement,
    which moves both alike)."""
    view = demo.view_at(time)
    view.scene.update()
    values = control_values(demo.creature, demo.body)
    camera = view.camera.camera
    projection = camera.projection_matrix(1280 / 720).astype(np.float64)
    view_projection = projection @ np.linalg.inv(view.camera.world_matrix.astype(np.float64))
    model = demo.creature.world_matrix.astype(np.float64)
    options = view.tessellation
    levels = tessellation.levels(values, model, view_projection, 720, options.pixels_per_segment, options.max_error)
    result = tessellate(tessellation, values, levels)
    error = screen_error(tessellation, result, values, model, view_projection, 720)
    assert error.max() < options.max_error
    if time == 9.5:
        wide = tessellation.levels(values, model, _wide(demo), 720, options.pixels_per_segment, options.max_error)
        assert levels.pieces.sum() > 2 * wide.pieces.sum()


def _wide(demo):
    view = demo.view_at(0.5)
    projection = view.camera.camera.projection_matrix(1280 / 720).astype(np.float64)
    return projection @ np.linalg.inv(view.camera.world_matrix.astype(np.float64))


def test_the_wireframe_inset_shows_the_triangles_in_a_corner(device, tmp_path):
    plain = tmp_path / "plain.png"
    inset = tmp_path / "inset.png"
    for out, mode in ((plain, "off"), (inset, "inset")):
        assert main(["render", "ogre", "--time", "9.0", "-o", str(out), "--size", "160x90", "--msaa", "0",
                     "--option", f"wireframe={mode}"]) == 0
    from PIL import Image
    with Image.open(plain) as a, Image.open(inset) as b:
        a, b = np.asarray(a).astype(int), np.asarray(b).astype(int)
    corner = (slice(90 - 30, 90), slice(160 - 50, 160))
    assert np.abs(a[corner] - b[corner]).mean() > 10
    np.testing.assert_array_equal(a[:40, :80], b[:40, :80])  # the rest of the frame is the same


def test_the_key_lights_shadow_map_fits_the_ogre_not_the_floor(device, demo):
    """The ground only receives: as a caster it stretched the 2048-texel map over its 100 m (coarse
    texels, acne on the lips close up). Fitted to the ogre the map is some 3 m across at every shot."""
    from demoengine.render import Renderer
    renderer = Renderer(device)
    try:
        demo.aspect = 16 / 9
        for t in (0.5, 5.5, 9.0):
            matrix = renderer.prepare(demo.view_at(t), (1280, 720)).shadows[0].matrix
            across = 2.0 / np.linalg.norm(matrix[:2, :3], axis=1)  # the map's width and height in metres
            assert across.max() < 4.5 and across.max() / 2048 < 2.5e-3, (t, across)
    finally:
        renderer.release()


def test_the_loincloth_hangs_off_his_skin_from_a_belt_longer_before_and_behind(demo):
    """Every point of his trunk and legs between the belt and the hem lies inside the sheet (each column
    falls over what stands out below the belt, never back in); the flaps before and behind him hang lower
    than its sides; it is skinned with his own skin by whole weights, each point held most by his hips or
    legs, and posed it moves as his skin beneath it does."""
    skin = character.ogre_cage().subdivided(1).positions
    sheet = character.loincloth(skin, columns=96, rows=24)
    grid = sheet.positions.reshape(25, 97, 3)
    height, radius = grid[..., 1], np.hypot(grid[..., 0], grid[..., 2])
    joints, weights = character.skin_weights(skin)
    arms = [character.JOINT[f"{name}_{side}"] for name in ("shoulder", "elbow", "wrist") for side in "LR"]
    trunk = skin[~np.isin(joints[np.arange(len(skin)), np.argmax(weights, axis=1)], arms)]
    column = np.rint((np.arctan2(trunk[:, 0], trunk[:, 2]) + np.pi) / (2 * np.pi) * 96).astype(int)
    margins = []
    for point, c in zip(trunk, column):
        if height[-1, c] <= point[1] <= character.BELT_TOP:
            row = np.searchsorted(-height[:, c], -point[1])  # the sheet's first row below the point
            margins.append(radius[row, c] - np.hypot(point[0], point[2]))
    assert len(margins) > 200 and min(margins) > 0.0
    hem = height[-1]
    assert max(hem[0], hem[48]) < min(hem[24], hem[72]) - 0.2  # behind (the seam) and before him; his sides
    cloth = next(node for node in demo.scene.traverse() if node.name == "loincloth")
    primitive = cloth.mesh.primitives[0]
    assert cloth.skin is demo.creature.skin and primitive.material.double_sided
    cloth_joints = np.asarray(primitive.attributes["JOINTS_0"])
    cloth_weights = np.asarray(primitive.attributes["WEIGHTS_0"])
    np.testing.assert_allclose(cloth_weights.sum(axis=1), 1.0, atol=1e-5)
    strongest = cloth_joints[np.arange(len(cloth_joints)), np.argmax(cloth_weights, axis=1)]
    assert set(strongest.tolist()) <= {character.JOINT[name] for name in ("hips", "spine", "hip_L", "hip_R",
                                                                         "knee_L", "knee_R")}
    # Posed, the second skinned node on his skin moves with him: as far as the skin's nearest control point.
    from demoengine.scene.pose import pose
    rest_cloth = np.asarray(primitive.attributes["POSITION"], np.float64)
    rest_body = np.asarray(demo.body.attributes["POSITION"], np.float64)
    nearest = cKDTree(rest_body).query(rest_cloth)[1]
    for time in (2.0, 5.5):
        demo.view_at(time).scene.update()
        moved = pose(cloth, primitive)["POSITION"].astype(np.float64) - rest_cloth
        skin_moved = pose(demo.creature, demo.body)["POSITION"].astype(np.float64)[nearest] - rest_body[nearest]
        assert np.abs(moved).max() > 0.005 and np.linalg.norm(moved - skin_moved, axis=1).mean() < 0.005
