"""The Time Machine demo: the timeline drives every aging material's one
input (age, 0 to 60 years), frames are a pure function of time, and the
truck visibly ages: rust spreads over its paint as the reveal maps say."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest

from demoengine.demos import TimeMachineDemo
from demoengine.demos import timemachine_truck as truck
from demoengine.demos.timemachine import AGING, DURATION, age_at
from demoengine.geometry import transforms
from demoengine.geometry.primitives import MeshData
from demoengine.render import Renderer


@pytest.fixture(scope="module")
def demo(device):
    built = TimeMachineDemo(device)
    yield built
    built.release()


def test_the_timeline_drives_every_aging_material(demo):
    assert age_at(0.0) == 0.0 and age_at(DURATION) == pytest.approx(60.0) and age_at(DURATION / 3) == \
        pytest.approx(20.0)
    demo.view_at(8.0)
    ages = {name: demo.materials[name].params["age"] for name in AGING}
    assert all(age == pytest.approx(40.0) for age in ages.values())
    assert {p.material for p in truck.parts()} == set(AGING) | {"rubber"}
    assert set(demo.materials) == set(AGING) | {"rubber"}


def test_the_reveal_maps_spread_rust_over_decades():
    light = truck.paint_maps()["rust"][..., 0] * truck.YEARS
    rusted = [float(np.mean(age > light)) for age in (0.0, 20.0, 40.0, 60.0)]
    assert rusted[0] == 0.0 and rusted[1] < rusted[2] < rusted[3] and 0.05 < rusted[1] and rusted[3] > 0.6
    weather = truck._weathering(11)
    assert weather[-4:].mean() > weather[40:80, 40:80].mean()  # the low side and the edges weather first


def test_the_paints_maps_are_one_size_on_every_panel(demo):
    """The paint's texture coordinates run in metres on every panel and every face of one (a bonnet 3 m
    round and a tailgate a few centimetres tall each read a 0..1 square), so its tiled maps - oxidation,
    bubbles, the rust's grain - are one size all over the truck."""
    parts = {p.name: p for p in truck.parts() if p.material == "paint"}
    painted = [n for n in demo.scene.nodes if n.name in parts]
    scales = []
    for node in painted:
        primitive = node.mesh.primitives[0]
        uv = primitive.values("TEXCOORD_0")
        mesh = MeshData(primitive.values("POSITION"), primitive.values("NORMAL"), uv, primitive.indices.reshape(-1, 3))
        np.testing.assert_allclose(mesh.texcoords_in_metres(node.matrix), uv, rtol=1e-3, atol=1e-5, err_msg=node.name)
        square = parts[node.name].mesh.texcoords
        scales.append(np.ptp(uv, axis=0) / np.maximum(np.ptp(square, axis=0), 1e-9))
    assert len(painted) == len(parts) and np.ptp(np.log10(scales)) > 1  # the squares were ten times apart and more
    assert "rust_grain_map" in demo.materials["paint"].textures


def test_every_window_sits_in_a_rubber_seal_and_shows_the_dark_cab_behind():
    """Four rubber strips frame each pane along its edges, standing proud of the glass on both faces; the
    cab behind the glass is dark below the sills and above the headliner's edge, and between them shows
    the barn through the windows across it, cut by the pillars."""
    parts = truck.parts()
    panes = [p for p in parts if p.material == "window"]
    for pane in panes:
        seals = [p for p in parts if p.name.startswith(pane.name + "_seal")]
        assert len(seals) == 4 and all(s.material == "rubber" for s in seals)
        low, high = pane.mesh.bounds()
        thin = int(np.argmin(high - low))
        inverse = np.linalg.inv(pane.matrix)
        corners = np.concatenate([transforms.transform_points(inverse @ s.matrix, s.mesh.positions) for s in seals])
        assert corners[:, thin].min() < low[thin] and corners[:, thin].max() > high[thin]  # proud both sides
        wide = [axis for axis in range(3) if axis != thin]
        assert np.all(corners[:, wide].min(axis=0) < low[wide]) and np.all(corners[:, wide].max(axis=0) > high[wide])
        half, middle = (high - low) / 2, (high + low) / 2
        for seal in seals:  # each strip's middle on one of the pane's edges
            centre = transforms.transform_points(inverse @ seal.matrix, seal.mesh.positions).mean(axis=0) - middle
            assert sorted(np.isclose(np.abs(centre[wide]), half[wide], atol=0.01).tolist()) == [False, True]
    from demoengine.geometry.environments import barn_radiance

    def toward(azimuth, elevation):
        a, e = np.radians(azimuth), np.radians(elevation)
        return np.array([[np.cos(e) * np.sin(a), np.sin(e), np.cos(e) * np.cos(a)]])
    seat, roof = truck.cab_interior(toward(90.0, -30.0))[0], truck.cab_interior(toward(90.0, 40.0))[0]
    across = truck.cab_interior(toward(90.0, 5.0))[0]
    np.testing.assert_allclose(across, 0.5 * barn_radiance(toward(90.0, 5.0))[0])
    assert seat.max() < 0.02 and roof.max() < 0.04 and truck.cab_interior(toward(40.0, 5.0))[0].max() < 0.04


def test_each_panel_rusts_its_own_way_low_down_and_round_the_arches_first():
    """The rust atlas: the two bed sides (one mesh, mirrored) read different rust, where every panel's own
    texture square read the same islands; low on the sides and round the wheel arches it comes first."""
    light = truck.paint_maps()["rust"][..., 0] * truck.YEARS
    parts = {p.name: p for p in truck.parts()}

    def reveal_at(part):  # at each vertex, the texel the atlas coordinates fall in
        uv = part.atlas_coordinates()
        return light[(uv[:, 1] * light.shape[0]).astype(int), (uv[:, 0] * light.shape[1]).astype(int)]
    left, right = reveal_at(parts["bed_left"]), reveal_at(parts["bed_right"])
    assert np.abs(left - right).mean() > 5.0 and np.mean(np.abs(left - right) < 0.5) < 0.1  # hardly a vertex alike
    points, facing = truck._atlas_points()
    y, z = points[..., 1], points[..., 2]
    sides = facing // 2 == 0
    assert light[sides & (y < 0.7)].mean() + 8.0 < light[sides & (y > 1.7)].mean()
    near = np.zeros_like(sides)
    for axle_z, axle_y in truck.AXLES:
        near |= (np.abs(np.hypot(z - axle_z, y - axle_y) - truck.ARCH_RADIUS) < 0.05) & (y > axle_y)
    band = sides & (y > 0.6) & (y < 1.0)
    assert light[band & near].mean() + 8.0 < light[band & ~near].mean()
    assert light[facing == 3].mean() < light[facing == 2].mean()  # the undersides before the roof
    chrome = truck.chrome_maps()["rust"][..., 0] * truck.YEARS  # pitting: spots, the plating between still bright
    assert 0.2 < float(np.mean(chrome < 60.0)) < 0.5 and float(np.mean(chrome < 20.0)) < 0.1


def test_frames_are_a_pure_function_of_time_and_the_truck_rusts(device, demo):
    """The truck's own pixels (where the frame differs from the set drawn without it): blue when new,
    rust-red when old; the same time gives the same frame."""
    renderer = Renderer(device)
    truck_node = demo.scene.find("truck")
    try:
        young = demo.render(renderer, 0.5, (96, 54), msaa=0).astype(np.float64)
        demo.render(renderer, 9.0, (96, 54), msaa=0)
        again = demo.render(renderer, 0.5, (96, 54), msaa=0).astype(np.float64)
        old = demo.render(renderer, 11.5, (96, 54), msaa=0).astype(np.float64)
        truck_node.visible = False
        sets = [demo.render(renderer, t, (96, 54), msaa=0).astype(np.float64) for t in (0.5, 11.5)]
    finally:
        truck_node.visible = True
        renderer.release()
    np.testing.assert_array_equal(young, again)

    def paint(image, bare):  # the truck's saturated pixels: its paint or rust, not chrome, glass or tyres
        rgb = image[..., :3]
        chosen = (np.abs(rgb - bare[..., :3]).max(-1) > 12) & ((rgb.max(-1) - rgb.min(-1)) > 25)
        assert chosen.sum() > 50
        return rgb[chosen]
    warmth = [float((p[:, 0] / np.maximum(p[:, 2], 1.0)).mean()) for p in (paint(young, sets[0]),
                                                                           paint(old, sets[1]))]
    assert warmth[0] < 1.0 < 2.0 < warmth[1]  # from a blue lacquer to rust
    mean = paint(young, sets[0]).mean(axis=0) / 255.0
    assert 200.0 < 360.0 * colorsys.rgb_to_hsv(*mean)[0] < 240.0  # blue, as it is named (it was violet: 292)
