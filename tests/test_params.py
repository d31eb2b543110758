"""The one parameter declaration: each kind's canonical values and refusals,
ranges, clamping, texture slots, and declared dataclass fields."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from demoengine.errors import ConfigError
from demoengine.params import Param, TextureSlot, check_fields, declared, param_field
from demoengine.scene import Camera


@pytest.mark.parametrize("kind,value,canonical", [
    ("float", 2, 2.0), ("float", np.float32(0.5), 0.5), ("float", np.array(1.5), 1.5),
    ("int", 3, 3), ("int", 3.0, 3), ("int", np.int64(4), 4),
    ("bool", True, True), ("bool", 0, False), ("bool", np.bool_(True), True),
    ("vec2", [1, 2], (1.0, 2.0)), ("vec3", np.array([1, 2, 3]), (1.0, 2.0, 3.0)),
    ("color4", (0.1, 0.2, 0.3, 1), (0.1, 0.2, 0.3, 1.0)), ("enum", "b", "b"),
])
def test_values_take_their_kinds_canonical_form(kind, value, canonical):
    param = Param("p", kind, canonical, choices=("a", "b") if kind == "enum" else ())
    checked = param.check(value)
    assert checked == canonical and type(checked) is type(canonical)


@pytest.mark.parametrize("kind,value", [
    ("float", math.nan), ("float", math.inf), ("float", True), ("float", "1"), ("float", (1.0,)),
    ("int", 2.5), ("int", False), ("bool", 2), ("bool", "yes"), ("vec3", (1, 2)), ("vec3", (1, 2, math.nan)),
    ("vec2", 1.0), ("color3", (1, True, 0)), ("enum", "z"), ("enum", 0),
])
def test_values_of_the_wrong_kind_are_refused_saying_what_is_allowed(kind, value):
    default = {"float": 0.0, "int": 0, "bool": False, "vec2": (0, 0), "vec3": (0, 0, 0), "color3": (0, 0, 0),
               "enum": "a"}[kind]
    param = Param("p", kind, default, choices=("a", "b") if kind == "enum" else ())
    with pytest.raises(ConfigError, match=r"p = .* is not") as refused:
        param.check(value, "here")
    assert "here" in str(refused.value)


def test_an_infinity_is_a_value_only_where_the_range_includes_it():
    """glTF's attenuationDistance is infinite by default: a parameter whose range reaches infinity
    takes it; NaN, the other infinity and an unbounded parameter's infinity are still refused."""
    distance = Param("distance", "float", math.inf, range=(0.0, math.inf))
    assert distance.check(math.inf) == math.inf and distance.check(2.0) == 2.0
    for refused in (math.nan, -math.inf):
        with pytest.raises(ConfigError, match="distance = "):
            distance.check(refused)
    with pytest.raises(ConfigError):
        Param("p", "float", 0.0).check(math.inf)


def test_ranges_bound_every_component_and_clamp_pulls_values_in():
    param = Param("colour", "color3", (0.5, 0.5, 0.5), range=(0.0, 1.0), unit="")
    assert param.check((0.0, 1.0, 0.5)) == (0.0, 1.0, 0.5)
    with pytest.raises(ConfigError, match=r"in 0\.\.1"):
        param.check((0.0, 1.5, 0.5))
    assert param.clamp((-1.0, 2.0, 0.5)) == (0.0, 1.0, 0.5)
    count = Param("count", "int", 4, range=(1, 8), unit="taps")
    assert count.clamp(12) == 8 and type(count.clamp(12)) is int
    assert count.describe() == "an integer in 1..8 taps"
    assert Param("far", "float", None, optional=True).check(None) is None
    with pytest.raises(ConfigError):
        Param("near", "float", 1.0).check(None)


def test_kinds_give_components_and_glsl_types():
    assert [(Param("p", k, d, choices=c).components, Param("p", k, d, choices=c).glsl_type) for k, d, c in (
        ("float", 0.0, ()), ("int", 0, ()), ("bool", False, ()), ("enum", "a", ("a",)), ("vec2", (0, 0), ()),
        ("color3", (0, 0, 0), ()), ("color4", (0, 0, 0, 0), ()))] == [
        (1, "float"), (1, "int"), (1, "bool"), (1, "int"), (2, "vec2"), (3, "vec3"), (4, "vec4")]


@pytest.mark.parametrize("declaration,message", [
    (dict(kind="matrix", default=0.0), "kind 'matrix'"),
    (dict(kind="enum", default="a"), "choices"),
    (dict(kind="float", default=0.0, choices=("a",)), "choices"),
    (dict(kind="int", default=0, per_instance=True), "cannot vary per instance"),
    (dict(kind="float", default=0.0, range=(1.0, 0.0)), "empty range"),
    (dict(kind="float", default=5.0, range=(0.0, 1.0)), "its default"),
])
def test_a_bad_declaration_is_refused(declaration, message):
    with pytest.raises(ConfigError, match=message):
        Param("p", **declaration)


def test_texture_slots_know_their_sampler_types():
    assert [TextureSlot("t", k).glsl_type for k in ("2d", "cube", "array", "3d")] == [
        "sampler2D", "samplerCube", "sampler2DArray", "sampler3D"]
    with pytest.raises(ConfigError, match="kind"):
        TextureSlot("t", "1d")
    with pytest.raises(ConfigError, match="colour space"):
        TextureSlot("t", "2d", "gamma")


@dataclass
class Lens:
    f_number: float = param_field("float", 2.8, range=(0.5, 64.0), doc="aperture")
    blades: int = param_field("int", 6, range=(3, 16), animatable=False)
    tint: tuple = param_field("color3", (1.0, 1.0, 1.0))
    label: str = "plain field"

    def __post_init__(self):
        check_fields(self)


def test_dataclass_fields_are_declared_once_and_checked():
    params = declared(Lens)
    assert list(params) == ["f_number", "blades", "tint"] and params["blades"].animatable is False
    assert declared(Lens()) is params and params["f_number"].doc == "aperture"
    lens = Lens(f_number=4, tint=[0.5, 0.5, 0.5])
    assert lens.f_number == 4.0 and type(lens.f_number) is float and lens.tint == (0.5, 0.5, 0.5)
    with pytest.raises(ConfigError, match="blades = 2"):
        Lens(blades=2)
    with pytest.raises(ConfigError, match="immutable"):
        param_field("vec2", [0.0, 0.0])
    assert "focal_length" in declared(Camera)  # a property it declares beside its fields


def test_fields_checked_again_only_where_they_hold_other_values(monkeypatch):
    lens = Lens(tint=[0.5, 0.5, 0.5])
    checks = []
    original = Param.check
    monkeypatch.setattr(Param, "check", lambda self, value, where="": checks.append(self.name) or
                        original(self, value, where))
    check_fields(lens)
    assert checks == []  # the fields hold what was checked: nothing to do
    lens.f_number = 8
    check_fields(lens)
    assert "f_number" in checks and type(lens.f_number) is float
    lens.tint = [2.0, 0.0]  # a value refused is refused every time, not remembered
    for _ in range(2):
        with pytest.raises(ConfigError, match="tint"):
            check_fields(lens)
    lens.tint = np.array([0.25, 0.25, 0.25])  # an equal array is not the tuple checked: normalized again
    check_fields(lens)
    assert lens.tint == (0.25, 0.25, 0.25) and lens == Lens(f_number=8.0, tint=(0.25, 0.25, 0.25))
    camera = Camera()
    checks.clear()
    camera.validate()  # its derived focal length is a new number each time, its fields the same
    assert checks == []
    camera.focal_length = 0.035  # through the property: a field changes
    camera.validate()
    assert "fov_y" in checks and camera.focal_length == pytest.approx(0.035)


def test_options_go_to_json_and_back_and_refuse_what_they_do_not_declare():
    from demoengine.effects import DepthOfFieldOptions
    from demoengine.params import json_value, options_from_json, options_json
    from demoengine.render import AmbientOptions
    options = DepthOfFieldOptions(technique="gather", max_coc=0.035, gather_samples=32)
    data = options_json(options)
    assert data["technique"] == "gather" and data["gather_samples"] == 32 and isinstance(data["max_coc"], float)
    assert options_from_json(DepthOfFieldOptions, data, "here") == options
    sky = AmbientOptions((0.4, 0.5, 0.6), (0.1, 0.1, 0.1))
    assert options_json(sky)["sky_color"] == [0.4, 0.5, 0.6]
    assert options_from_json(AmbientOptions, options_json(sky), "here") == sky
    assert json_value(None) is None and json_value(np.float32(0.5)) == 0.5 and json_value(3) == 3
    with pytest.raises(ConfigError, match="no option 'radius'"):
        options_from_json(DepthOfFieldOptions, {"radius": 2.0}, "here")
    with pytest.raises(ConfigError, match="max_coc"):
        options_from_json(DepthOfFieldOptions, {"max_coc": -1.0}, "here")
    with pytest.raises(ConfigError, match="an object"):
        options_from_json(DepthOfFieldOptions, [1, 2], "here")


@pytest.mark.parametrize("param", [Param("f", "float", 0.5, range=(0.0, 2.0)), Param("i", "int", 1, range=(0, 5)),
                                   Param("b", "bool", False), Param("v", "vec3", (0.0, 0.0, 0.0)),
                                   Param("c", "color3", (1.0, 1.0, 1.0), range=(0.0, 1.0)),
                                   Param("d", "float", math.inf, range=(0.0, math.inf))])
def test_rows_are_refused_exactly_where_one_value_at_a_time_is(param):
    """check_rows (keyframes checked in one step: 200,000 keys took 7.8 s one at a time) refuses an
    array when, and with the words, check refuses its first bad value."""
    rng = np.random.default_rng(7)
    for trial in range(40):
        rows = rng.choice([0.0, 1.0, 0.5, 2.0, 3.0, -1.0, np.nan, np.inf], size=(6, param.components))
        first_bad = None
        for row in rows:
            try:
                param.check(row.item() if row.size == 1 else tuple(row.tolist()))
            except ConfigError as exc:
                first_bad = str(exc)
                break
        if first_bad is None:
            param.check_rows(rows)
        else:
            with pytest.raises(ConfigError) as refused:
                param.check_rows(rows)
            assert str(refused.value) == first_bad
