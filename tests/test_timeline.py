"""Timelines (scene/timeline.py): tracks bound to parameter paths by name, on the scene's objects and on
the view and its post passes, and events that cut between cameras or switch what cannot be
interpolated; everything is evaluated at every time, so the pose is a pure function of time; a path
that names nothing, or keys its property cannot take, is refused when the timeline is bound, with the
path."""

from __future__ import annotations

import numpy as np
import pytest

from demoengine.effects import ColorMatrix, DepthOfField
from demoengine.errors import ConfigError
from demoengine.geometry import primitives
from demoengine.render import View
from demoengine.scene import AnimationSampler, Camera, Light, Material, Node, Scene
from demoengine.scene.timeline import Event, Timeline, Track
from demoengine.demos.content import mesh_node


@pytest.fixture
def stage(device):
    paint = Material("aging_paint", {}, name="paint")
    truck = mesh_node("truck", primitives.box(), paint)
    wide = Node("wide", camera=Camera(name="wide lens"), translation=(0.0, 1.0, 5.0))
    close = Node("close", camera=Camera(name="close lens"), translation=(0.0, 1.0, 2.0))
    sun = Node("sun", light=Light("directional", name="sun light"))
    scene = Scene([truck, wide, close, sun])
    post = [DepthOfField(device), ColorMatrix(device)]
    view = View(scene, wide, post=post)
    yield scene, view
    for p in post:
        p.release()


def linear(times, values):
    return AnimationSampler(times, values, "LINEAR")


def test_tracks_drive_the_scene_the_view_and_its_post_passes_and_hold_outside_their_keys(stage):
    scene, view = stage
    timeline = Timeline([Track("nodes/truck/translation", linear([1.0, 3.0], [(0, 0, 0), (2, 0, 0)])),
                         Track("materials/paint/params/age", linear([0.0, 10.0], [0.0, 60.0])),
                         Track("cameras/close lens/focus_distance", linear([0.0, 2.0], [1.0, 3.0])),
                         Track("lights/sun light/intensity", AnimationSampler([0.0, 1.0], [2.0, 5.0], "STEP")),
                         Track("view/exposure", linear([0.0, 4.0], [1.0, 0.5])),
                         Track("view/post/color_matrix/saturation", linear([0.0, 4.0], [1.0, 0.0]))], name="drive")
    bound = timeline.bind(scene, view)
    bound.apply(2.0)
    truck, paint = scene.find("truck"), scene.find("truck").mesh.primitives[0].material
    np.testing.assert_allclose(truck.translation, (1.0, 0.0, 0.0))
    assert paint.params["age"] == pytest.approx(12.0)
    assert scene.find("close").camera.focus_distance == pytest.approx(3.0)
    assert scene.find("sun").light.intensity == 5.0
    assert view.exposure == pytest.approx(0.75)
    grade = view.post[1].options
    assert grade.saturation == pytest.approx(0.5)
    bound.apply(-5.0)  # before every first key: the first values
    np.testing.assert_allclose(truck.translation, (0.0, 0.0, 0.0))
    assert (view.exposure, grade.saturation, paint.params["age"]) == (1.0, 1.0, 0.0)
    bound.apply(50.0)  # after every last key: the last values
    np.testing.assert_allclose(truck.translation, (2.0, 0.0, 0.0))
    assert (view.exposure, grade.saturation, paint.params["age"]) == (0.5, 0.0, 60.0)
    assert timeline.duration == 10.0 and Timeline(length=12.0).duration == 12.0


def test_events_cut_between_cameras_and_switch_what_cannot_be_interpolated(stage):
    scene, view = stage
    timeline = Timeline(events=[Event(4.0, "view/camera", "close"), Event(6.0, "view/camera", "wide"),
                                Event(5.0, "view/post/depth_of_field/technique", "gather")])
    bound = timeline.bind(scene, view)
    seen = {}
    for t in (7.0, 4.5, 0.0, 5.5, 4.0, 3.99):  # out of order: each time's pose from the time alone
        bound.apply(t)
        seen[t] = (view.camera.name, view.post[0].options.technique)
    assert seen == {0.0: ("wide", "simple"), 3.99: ("wide", "simple"), 4.0: ("close", "simple"),
                    4.5: ("close", "simple"), 5.5: ("close", "gather"), 7.0: ("wide", "gather")}
    assert timeline.duration == 6.0


@pytest.mark.parametrize("track, message", [
    (Track("nodes/lorry/translation", linear([0.0], [(0, 0, 0)])), "no node is named 'lorry'"),
    (Track("nodes/truck/position", linear([0.0], [(0, 0, 0)])), "translation, rotation, scale or weights"),
    (Track("materials/paint/params/agee", linear([0.0], [1.0])), "agee"),
    (Track("materials/paint/params/age", linear([0.0], [(1.0, 2.0)])), "2 values per key"),
    (Track("view/exposure", linear([0.0], [-1.0])), "exposure"),
    (Track("view/post/bloom/strength", linear([0.0], [1.0])), "effect 'bloom'"),
    (Track("view/post/depth_of_field/technique", linear([0.0], [1.0])), "not animatable"),
    (Track("truck/translation", linear([0.0], [(0, 0, 0)])), "<collection>/<name>/<property>"),
])
def test_a_track_that_cannot_be_bound_is_refused_at_bind_time_naming_its_path(stage, track, message):
    scene, view = stage
    with pytest.raises(ConfigError, match=message) as caught:
        Timeline([track]).bind(scene, view)
    assert track.path in str(caught.value)


def test_events_and_names_that_cannot_be_bound_are_refused(stage):
    scene, view = stage
    with pytest.raises(ConfigError, match="carries no camera"):
        Timeline(events=[Event(1.0, "view/camera", "sun")]).bind(scene, view)
    with pytest.raises(ConfigError, match="technique"):
        Timeline(events=[Event(1.0, "view/post/depth_of_field/technique", "tilt-shift")]).bind(scene, view)
    scene.add(Node("truck"))  # two nodes of one name: a path cannot tell them apart
    with pytest.raises(ConfigError, match="2 nodes are named 'truck'"):
        Timeline([Track("nodes/truck/scale", linear([0.0], [(1, 1, 1)]))]).bind(scene, view)
    with pytest.raises(ConfigError, match="without one"):
        Timeline([Track("view/exposure", linear([0.0], [1.0]))]).bind(scene)


def test_a_posing_function_recorded_is_a_timeline_of_what_moves(stage):
    """record_timeline: what the pose moves becomes tracks (a matrix taken apart into its parts, a
    material parameter, a post option), what it switches becomes events at the switch, what stays put
    nothing; played back, the timeline gives the pose at every key."""
    from demoengine.geometry import transforms
    from demoengine.scene.controls import record_timeline
    scene, view = stage
    truck, wide = scene.find("truck"), scene.find("wide")
    paint = truck.mesh.primitives[0].material

    def pose(t):
        truck.matrix = transforms.translation((t, 0.0, 0.0)) @ transforms.rotation((0, 1, 0), 0.3 * t)
        paint.params["age"] = 6.0 * t
        view.post[1].options.saturation = 1.0 - 0.1 * t
        view.post[0].options.technique = "gather" if t >= 2.0 else "simple"
    times = np.arange(0, 31) / 10
    recorded = record_timeline(pose, scene, view, times, name="drive", length=3.0)
    assert sorted(t.path for t in recorded.tracks) == ["materials/paint/params/age", "nodes/truck/rotation",
                                                      "nodes/truck/translation", "view/post/color_matrix/saturation"]
    assert [(e.time, e.path, e.value) for e in recorded.events] == [
        (0.0, "view/post/depth_of_field/technique", "simple"), (2.0, "view/post/depth_of_field/technique", "gather")]
    assert wide.translation.tolist() == [0.0, 1.0, 5.0]  # the cameras stay: no tracks for them
    bound = recorded.bind(scene, view)
    for t in (0.0, 1.3, 2.0, 3.0):
        bound.apply(t)
        np.testing.assert_allclose(truck.local_matrix()[:3, 3], (t, 0.0, 0.0), atol=1e-6)
        assert paint.params["age"] == pytest.approx(6.0 * t, abs=1e-5)
        assert view.post[0].options.technique == ("gather" if t >= 2.0 else "simple")
