"""The viewer's controls (scene/controls.py): generated from the declarations of everything in a view,
named by timeline paths, with widgets and tooltips from the declarations; setting one checks it and
changes what is drawn; edits become a timeline snapshot that plays them back, laid over a demo's own."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.demos import get_demo
from demoengine.errors import ConfigError
from demoengine.render import Renderer
from demoengine.viewer import controls_for, snapshot


@pytest.fixture
def toys(device):
    demo = get_demo("toys", device)
    demo.view_at(3.0)
    yield demo
    demo.release()


def test_every_declared_parameter_in_the_view_is_a_control_with_its_widget_and_tooltip(toys):
    controls = {c.path: c for c in controls_for(toys.scene, toys.view)}
    assert "view/time" not in controls  # the timeline's
    widgets = {path: controls[path].widget for path in (
        "view/wireframe", "view/post/depth_of_field/technique", "view/background", "view/post/depth_of_field/max_coc",
        "view/exposure", "cameras/lens/f_number", "materials/floor/params/shininess")}  # f-stops: 0.001..1e6
    assert widgets == {"view/wireframe": "checkbox", "view/post/depth_of_field/technique": "combo",
                       "view/background": "color", "view/post/depth_of_field/max_coc": "slider",
                       "view/exposure": "drag", "cameras/lens/f_number": "drag",
                       "materials/floor/params/shininess": "slider"}
    light = next(p for p in controls if p.startswith("lights/") and p.endswith("/shadow/radius"))
    assert controls[light].value == 2.5  # the window light's soft shadows
    tip = controls["view/shadows/distance"].tooltip
    assert "directional light" in tip and "in m" in tip and "0.1" in tip
    assert controls["view/post/depth_of_field/technique"].group == "view/post/depth_of_field"
    assert "event" in controls["view/post/depth_of_field/technique"].tooltip  # not animatable


def test_a_control_sets_what_it_names_checked_and_the_frame_shows_it(device, toys):
    controls = {c.path: c for c in controls_for(toys.scene, toys.view)}
    controls["view/post/depth_of_field/max_coc"].set(0.02)
    assert toys.dof.options.max_coc == 0.02
    with pytest.raises(ConfigError, match="max_coc"):
        controls["view/post/depth_of_field/max_coc"].set(5.0)
    renderer = Renderer(device)
    try:
        before = toys.render(renderer, 3.0, (64, 36), msaa=0).astype(np.float64)
        controls["view/post/color_matrix/saturation"].set(0.0)  # held until the timeline poses it again
        grey = renderer.render_image(toys.view, (64, 36)).astype(np.float64)
    finally:
        renderer.release()
    spread = lambda image: float((image[..., :3].max(-1) - image[..., :3].min(-1)).mean())  # noqa: E731
    assert spread(before) > 8 and spread(grey) < 1.0


def test_edits_become_a_snapshot_that_plays_them_back_over_the_demos_timeline(device, toys):
    controls = controls_for(toys.scene, toys.view)
    initial = {c.path: c.value for c in controls}
    by_path = {c.path: c for c in controls}
    by_path["view/exposure"].set(1.5)
    by_path["view/post/depth_of_field/technique"].set("simple")
    by_path["view/post/color_matrix/saturation"].set(0.25)
    recorded = snapshot(controls, initial, time=0.0)
    assert sorted(t.path for t in recorded.tracks) == ["view/exposure", "view/post/color_matrix/saturation"]
    assert [(e.path, e.value) for e in recorded.events] == [("view/post/depth_of_field/technique", "simple")]
    fresh = get_demo("toys", device)
    try:
        played = fresh.timeline.overridden(recorded)
        assert len(played.tracks) == len(fresh.timeline.tracks) + 1  # saturation's own track replaced
        bound = played.bind(fresh.scene, fresh.view)
        for t in (0.0, 8.0):
            bound.apply(t)
            assert (fresh.view.exposure, fresh.grade.options.saturation, fresh.dof.options.technique) == \
                (1.5, 0.25, "simple")
    finally:
        fresh.release()
