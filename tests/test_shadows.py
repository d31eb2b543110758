"""Shadow passes against geometry: a cut-out card shadows exactly its
opaque texels, blended surfaces cast none unless asked, and the shadow
settings that move or fit the map (normal bias, texel snapping, a spot
light's range) do what they say."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.geometry import primitives, transforms
from demoengine.render import AmbientOptions, ShadowOptions, View
from demoengine.scene import Light, Material, Scene, ShadowSettings, Texture, TextureRef, TextureSampler

from scenes import hdr_frame, mesh_node, placed, top_down_camera, top_down_pixel

DARK = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
SIZE = 64
HALF = 2.0  # the top-down camera sees x and z in -2..2
SUN_LUX = 3.0
LIT = SUN_LUX / math.pi  # a white Lambert floor at normal incidence
#: Which texels of the 4 x 4 card are opaque (alpha 255) and which cut out (alpha 0).
PATTERN = np.array([[1, 0, 0, 1],
                    [1, 1, 0, 0],
                    [0, 1, 0, 1],
                    [0, 0, 1, 1]], dtype=bool)


def hdr(renderer, view, size=(SIZE, SIZE)):
    """The view's linear frame (float32, top row first)."""
    return hdr_frame(renderer, view, size)


def card_scene(alpha_mode: str, cast_shadows=None):
    """A white floor, and a 2 x 2 m card 1 m above it facing down (so the
    camera above sees its culled back: only its shadow shows), textured with
    PATTERN's alpha, under a sun straight above."""
    floor = mesh_node("floor", primitives.plane((8.0, 8.0)),
                      Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}))
    texels = np.zeros((4, 4, 4), np.uint8)
    texels[..., :3] = 200
    texels[..., 3] = np.where(PATTERN, 255, 0)
    nearest = TextureSampler(filter="nearest", mipmaps=False)
    card_material = Material("unlit", textures={"color_map": TextureRef(Texture(texels), nearest)},
                             alpha_mode=alpha_mode, alpha_cutoff=0.5, cast_shadows=cast_shadows)
    card = mesh_node("card", primitives.plane((2.0, 2.0)), card_material,
                     matrix=transforms.translation((0.0, 1.0, 0.0)) @ transforms.rotation((1, 0, 0), math.pi))
    sun = placed("sun", (0.0, 10.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1), light=Light(
        "directional", intensity=SUN_LUX, cast_shadows=True,
        shadow=ShadowSettings(map_size=1024, samples=1, radius=0.0, normal_bias=0.5)))
    camera = top_down_camera(HALF)
    return View(Scene([floor, card, sun, camera]), camera, msaa=0, ambient=DARK)


def texel_centres():
    """(row, column) of the floor pixel under each card texel's centre, and whether that texel is opaque.
    The card's u runs along +x, its v along -z (it is turned over), over x, z in -1..1."""
    for row in range(4):
        for column in range(4):
            x, z = (column + 0.5) / 2 - 1.0, 1.0 - (row + 0.5) / 2
            yield top_down_pixel(x, z, SIZE, HALF), PATTERN[row, column]


def test_a_cut_out_card_shadows_only_its_opaque_texels(renderer):
    frame = hdr(renderer, card_scene("mask"))
    for (row, column), opaque in texel_centres():
        assert frame[row, column, 0] == pytest.approx(0.0 if opaque else LIT, abs=2e-3), (row, column)
    assert frame[top_down_pixel(1.6, 1.6, SIZE, HALF)][0] == pytest.approx(LIT, rel=2e-3)  # past the card


def test_an_opaque_card_shadows_all_of_its_square(renderer):
    frame = hdr(renderer, card_scene("opaque"))
    for (row, column), _ in texel_centres():
        assert frame[row, column, 0] == pytest.approx(0.0, abs=2e-3)


def test_a_blended_card_casts_no_shadow_unless_asked(renderer):
    frame = hdr(renderer, card_scene("blend"))
    for (row, column), _ in texel_centres():
        assert frame[row, column, 0] == pytest.approx(LIT, rel=2e-3)
    asked = hdr(renderer, card_scene("blend", cast_shadows=True))  # where its alpha reaches the cutoff
    for (row, column), opaque in texel_centres():
        assert asked[row, column, 0] == pytest.approx(0.0 if opaque else LIT, abs=2e-3)
    refused = hdr(renderer, card_scene("opaque", cast_shadows=False))
    assert refused[top_down_pixel(0.25, 0.25, SIZE, HALF)][0] == pytest.approx(LIT, rel=2e-3)


def slanted_sun_scene(normal_bias: float, stable: bool = True):
    """A 1 m box on the floor under a sun 40 degrees from straight up."""
    floor = mesh_node("floor", primitives.plane((8.0, 8.0)),
                      Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}))
    box = mesh_node("box", primitives.box((1.0, 1.0, 1.0)), floor.mesh.primitives[0].material,
                    translation=(0.0, 0.5, 0.0))
    tilt = math.radians(40.0)
    sun = placed("sun", (10 * math.sin(tilt), 10 * math.cos(tilt), 0.0), (0.0, 0.0, 0.0), light=Light(
        "directional", intensity=SUN_LUX, cast_shadows=True,
        shadow=ShadowSettings(map_size=256, samples=1, radius=0.0, normal_bias=normal_bias)))
    camera = top_down_camera(HALF)
    return View(Scene([floor, box, sun, camera]), camera, msaa=0, ambient=DARK,
                shadows=ShadowOptions(stable=stable)), tilt


def shadow_edge(frame) -> float:
    """Where, along x through z = 0, the shadow behind the box ends (the first lit column past it)."""
    row = top_down_pixel(0.0, 0.0, 256, HALF)[0]
    profile = frame[row, :, 0]
    start = top_down_pixel(-0.5, 0.0, 256, HALF)[1]  # the box's -x face; its shadow falls towards -x
    lit = np.flatnonzero(profile[:start] > LIT / 2)
    return (lit.max() + 1) / 256 * 2 * HALF - HALF  # metres


def test_the_normal_bias_moves_the_lookup_along_the_receivers_normal(renderer):
    edges = {}
    for bias in (0.0, 12.0):
        view, tilt = slanted_sun_scene(bias)
        offset = renderer.prepare(view, (256, 256)).shadows[0].normal_offset  # metres
        edges[bias] = (shadow_edge(hdr(renderer, view, (256, 256))), offset)
    (plain, zero), (biased, offset) = edges[0.0], edges[12.0]
    assert zero == 0.0 and offset > 0.05
    # a lookup raised by the offset sees the floor point the light ray through it would hit:
    # the shadow's far edge moves towards the box by offset * tan(tilt)
    assert biased - plain == pytest.approx(offset * math.tan(tilt), abs=2 * 2 * HALF / 256)


def test_stable_maps_keep_world_points_on_the_same_texel_fraction_as_the_camera_moves(renderer):
    for stable, varies in ((True, False), (False, True)):
        view, _ = slanted_sun_scene(1.0, stable=stable)
        fractions = []
        for step in range(5):
            view.camera.matrix = np.linalg.inv(transforms.look_at((0.013 * step, 5.0, 0.007 * step),
                                                                  (0.013 * step, 0.0, 0.007 * step), (0, 0, -1)))
            matrix = renderer.prepare(view, (64, 64)).shadows[0].matrix
            clip = matrix @ np.array([0.3, 0.0, 0.2, 1.0])
            texels = (clip[:2] / clip[3] * 0.5 + 0.5) * 256
            fractions.append(texels % 1.0)
        spread = np.ptp(np.array(fractions), axis=0).max()
        assert (spread > 1e-3) == varies, (stable, spread)


def test_a_spot_lights_shadow_map_ends_at_its_range(renderer):
    for light_range in (None, 3.0):
        floor = mesh_node("floor", primitives.plane((20.0, 20.0)), Material("blinn_phong"))
        spot = placed("spot", (0.0, 6.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1), light=Light(
            "spot", intensity=10.0, range=light_range, outer_cone_angle=math.radians(40), cast_shadows=True))
        camera = top_down_camera(HALF)
        job = renderer.prepare(View(Scene([floor, spot, camera]), camera), (32, 32)).shadows[0]
        # the map's far plane: the range when it is nearer than the farthest caster, else that caster
        farthest = math.hypot(6.0, 10.0 * math.sqrt(2))
        far = light_range if light_range is not None else farthest
        ndc = job.matrix @ np.array([0.0, 6.0 - far, 0.0, 1.0])
        assert ndc[2] / ndc[3] == pytest.approx(1.0, abs=1e-6), light_range


def test_a_spot_lights_mask_is_projected_through_its_cone_and_kept_in_a_file(device, tmp_path):
    """A 4 x 4 mask of 1 and 0.25 (in 8 bits) on a spot light straight down: the floor's
    radiance over the unmasked light's is the mask, cell by cell, where a
    cone of half-angle a from height h lands (floor point (x, z) sees the
    mask at 0.5 + 0.5 (x, z) / (h tan a): the top-down image and the mask
    line up); the file keeps the mask."""
    from demoengine.io import load, save
    from scenes import float_frame
    height, angle, size = 3.0, np.radians(40.0), 60  # 15 pixels a mask texel: a pixel centre on each texel's
    reach = height * np.tan(angle)
    cells = np.where(np.indices((4, 4)).sum(axis=0) % 2 == 0, 255, 64).astype(np.uint8)  # 8 bits: a file keeps it
    mask = TextureRef(Texture(np.repeat(cells[..., None], 4, axis=-1), colorspace="linear"))

    def scene_with(with_mask: bool) -> tuple[Scene, object]:
        spot = placed("spot", (0.0, height, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                      light=Light("spot", intensity=20.0, outer_cone_angle=angle, inner_cone_angle=angle * 0.999,
                                  mask=mask if with_mask else None))
        camera = top_down_camera(reach)
        floor = mesh_node("floor", primitives.plane((4 * reach, 4 * reach)),
                          Material("blinn_phong", {"diffuse": (1.0, 1.0, 1.0), "specular": (0.0, 0.0, 0.0)}))
        return Scene([floor, spot, camera]), camera

    dark = AmbientOptions((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    masked_scene, camera = scene_with(True)
    masked = float_frame(device, View(masked_scene, camera, msaa=0, ambient=dark), (size, size))
    plain_scene, plain_camera = scene_with(False)
    plain = float_frame(device, View(plain_scene, plain_camera, msaa=0, ambient=dark), (size, size))
    lit = plain[7::15, 7::15, 0]  # the pixels on the mask texels' centres
    inside = lit > 1e-3  # the corner cells fall outside the cone
    ratio = masked[7::15, 7::15, 0][inside] / lit[inside]
    np.testing.assert_allclose(ratio, cells[inside] / 255.0, rtol=0.01)
    assert inside.sum() >= 8
    save(masked_scene, tmp_path / "masked.glb")
    loaded = load(tmp_path / "masked.glb")
    again = float_frame(device, View(loaded, loaded.find("top"), msaa=0, ambient=dark), (size, size))
    np.testing.assert_allclose(again, masked, rtol=1e-5, atol=1e-7)
    assert loaded.find("spot").light.mask.texture.colorspace == "linear"
    with pytest.raises(ConfigError, match="mask"):
        Light("directional", mask=mask)


def frame_and_stats(renderer, view):
    """The view's linear frame, and the stats of the frame that drew it."""
    target = renderer.hdr_target_like((SIZE, SIZE), 0)
    try:
        frame = renderer.prepare(view, (SIZE, SIZE))
        renderer.draw_scene(frame, target)
        return target.read().astype(np.float32), frame.stats
    finally:
        target.release()


def test_a_shadow_map_is_kept_while_what_it_was_drawn_from_is_unchanged(device):
    """ShadowMaps: a static scene's map is drawn once and then kept (the frame the same to the bit); moving
    a caster, turning the light, changing a cut-out caster's cutoff draw it again, each frame then as a
    fresh renderer draws it, as does another map size; an opaque caster's colour keeps it (its depth
    pass does not read it)."""
    from demoengine.render import Renderer
    view = card_scene("mask")
    card, sun = view.scene.find("card"), view.scene.find("sun")
    renderer = Renderer(device)
    try:
        first, stats = frame_and_stats(renderer, view)
        assert (stats.shadow_maps, stats.shadow_maps_kept) == (1, 0)
        again, stats = frame_and_stats(renderer, view)
        assert (stats.shadow_maps, stats.shadow_maps_kept) == (0, 1) and np.array_equal(again, first)

        def changed(change, drawn=1):
            change()
            image, stats = frame_and_stats(renderer, view)
            assert (stats.shadow_maps, stats.shadow_maps_kept) == (drawn, 1 - drawn), change.__code__.co_firstlineno
            fresh = Renderer(device)
            try:
                np.testing.assert_array_equal(image, frame_and_stats(fresh, view)[0])
            finally:
                fresh.release()
            return image

        moved = changed(lambda: setattr(card, "matrix", transforms.translation((0.5, 1.0, 0.0)) @
                                        transforms.rotation((1, 0, 0), math.pi)))
        assert not np.array_equal(moved, first)
        changed(lambda: setattr(sun, "matrix", np.linalg.inv(transforms.look_at((2.0, 10.0, 0.0), (0.0, 0.0, 0.0),
                                                                                (0.0, 0.0, -1.0)))))
        changed(lambda: setattr(card.mesh.primitives[0].material, "alpha_cutoff", 0.9))
        changed(lambda: setattr(sun.light.shadow, "map_size", 512))  # the pool's target resized in place
        floor = view.scene.find("floor").mesh.primitives[0].material
        changed(lambda: floor.params.update(diffuse=(0.5, 0.5, 0.5)), drawn=0)  # the floor: opaque
        changed(lambda: None, drawn=0)
    finally:
        renderer.release()


def test_a_posed_casters_shadow_map_is_drawn_every_frame(device):
    from demoengine.render import Renderer
    from demoengine.scene import Mesh, Primitive
    view = card_scene("opaque")
    card = view.scene.find("card")
    plain = card.mesh.primitives[0]
    target = {"POSITION": np.tile([0.0, 0.0, 0.5], (len(plain.attributes["POSITION"]), 1)).astype(np.float32)}
    card.mesh = Mesh([Primitive(dict(plain.attributes), plain.indices, material=plain.material, targets=[target])],
                     weights=[0.0])
    renderer = Renderer(device)
    try:
        for weight in (0.0, 0.0, 1.0):
            card.weights = [weight]
            _, stats = frame_and_stats(renderer, view)
            assert (stats.shadow_maps, stats.shadow_maps_kept) == (1, 0)
    finally:
        renderer.release()


def test_each_lights_shadow_map_is_kept_or_drawn_on_its_own(device):
    """Two shadowed lights (the sun and a spot), two slots: turning the spot draws its map again and keeps
    the sun's; the frame is then as a fresh renderer draws it."""
    from demoengine.render import Renderer
    view = card_scene("opaque")
    spot = placed("spot", (1.0, 6.0, 0.0), (0.0, 0.0, 0.0), up=(0, 0, -1), light=Light(
        "spot", intensity=20.0, outer_cone_angle=math.radians(40), cast_shadows=True,
        shadow=ShadowSettings(map_size=256)))
    view.scene.add(spot)
    renderer = Renderer(device)
    try:
        assert frame_and_stats(renderer, view)[1].shadow_maps == 2
        _, stats = frame_and_stats(renderer, view)
        assert (stats.shadow_maps, stats.shadow_maps_kept) == (0, 2)
        spot.matrix = np.linalg.inv(transforms.look_at((-1.0, 6.0, 0.5), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0)))
        image, stats = frame_and_stats(renderer, view)
        assert (stats.shadow_maps, stats.shadow_maps_kept) == (1, 1)
        fresh = Renderer(device)
        try:
            np.testing.assert_array_equal(image, frame_and_stats(fresh, view)[0])
        finally:
            fresh.release()
    finally:
        renderer.release()
