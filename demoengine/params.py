"""One declaration for every parameter of the engine (the Cg runtime's idea,
Filament's option structs): name, type, unit, range, default, whether
animation may drive it, whether it may vary per instance, and a sentence of
documentation.

The declarations are plain data with no GL context: surface shaders
(``demoengine.surfaces``), post-effect options, cameras, lights, animation
channels, scene files, the command line and the viewer all read the same
ones. :meth:`Param.check` turns a user's value into the one canonical form
of its type (``float``, ``int``, ``bool``, ``str`` or a tuple of floats) or
raises :class:`~demoengine.errors.ConfigError` saying what was wrong and
which values are allowed.

Dataclasses declare their fields with :func:`param_field`; :func:`declared`
lists a class's declarations and :func:`check_fields` checks an instance.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from .errors import ConfigError

#: Parameter types. ``color3``/``color4`` are linear RGB(A); ``enum`` is one
#: string of ``choices`` (an ``int`` index in GLSL).
KINDS = ("float", "int", "bool", "vec2", "vec3", "vec4", "color3", "color4", "enum")
_COMPONENTS = {"float": 1, "int": 1, "bool": 1, "enum": 1, "vec2": 2, "vec3": 3, "vec4": 4, "color3": 3, "color4": 4}
_GLSL = {"float": "float", "int": "int", "bool": "bool", "enum": "int", "vec2": "vec2", "vec3": "vec3",
         "vec4": "vec4", "color3": "vec3", "color4": "vec4"}
#: Kinds a per-instance parameter may have: they travel as floats.
INSTANCE_KINDS = ("float", "vec2", "vec3", "vec4", "color3", "color4")

#: Texture slot kinds and the GLSL sampler each binds to.
TEXTURE_KINDS = {"2d": "sampler2D", "cube": "samplerCube", "array": "sampler2DArray", "3d": "sampler3D"}
COLOR_SPACES = ("srgb", "linear")


@dataclass(frozen=True)
class Param:
    """A parameter's declaration.

    ``range`` bounds every component (inclusive); ``optional`` allows None
    (an infinite far plane, an unlimited light range); ``animatable`` lets
    animation channels drive it; ``per_instance`` lets each instance of a
    batched draw carry its own value (float and vector kinds only); ``gltf``
    is where a glTF 2.0 material keeps it, as a JSON pointer below the
    material (``pbrMetallicRoughness/metallicFactor``), when glTF has it.
    ``feature``: a define a surface's code is compiled with only while the
    parameter is not at its default (a clear coat costs nothing where a
    material has none; a shared parameter only, as it selects a program).
    """

    name: str
    kind: str
    default: object
    unit: str = ""
    range: tuple[float, float] | None = None
    choices: tuple[str, ...] = ()
    animatable: bool = True
    per_instance: bool = False
    optional: bool = False
    gltf: str = ""
    doc: str = ""
    feature: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"parameter {self.name!r} has kind {self.kind!r}, not one of {KINDS}")
        if (self.kind == "enum") != bool(self.choices):
            raise ConfigError(f"parameter {self.name!r}: choices belong to enum parameters, and enums need them")
        if self.per_instance and self.kind not in INSTANCE_KINDS:
            raise ConfigError(f"parameter {self.name!r} of kind {self.kind} cannot vary per instance",
                              hint=f"per-instance parameters are one of {INSTANCE_KINDS}")
        if self.range is not None and not self.range[0] <= self.range[1]:
            raise ConfigError(f"parameter {self.name!r} has an empty range {self.range}")
        if self.feature and (self.per_instance or not self.feature.isidentifier()):
            raise ConfigError(f"parameter {self.name!r}: feature {self.feature!r} must be a define's name, on a "
                              "shared parameter")
        object.__setattr__(self, "default", self.check(self.default, "its default"))

    @property
    def components(self) -> int:
        """Scalars in one value (1 for scalars and enums)."""
        return _COMPONENTS[self.kind]

    @property
    def glsl_type(self) -> str:
        """The GLSL type of its uniform."""
        return _GLSL[self.kind]

    def describe(self) -> str:
        """The allowed values in words, for error messages and help texts."""
        if self.kind == "enum":
            return "one of " + ", ".join(self.choices)
        what = {"float": "a number", "int": "an integer", "bool": "true or false"}.get(
            self.kind, f"{self.components} numbers")
        if self.range is not None:
            what += f" in {self.range[0]:g}..{self.range[1]:g}"
        if self.unit:
            what += f" {self.unit}"
        return what + (", or None" if self.optional else "")

    def check(self, value, where: str = ""):
        """``value`` in this parameter's canonical form, or ConfigError."""
        if value is None and self.optional:
            return None
        if isinstance(value, np.generic) or (isinstance(value, np.ndarray) and value.ndim == 0):
            value = value.item()
        kind = self.kind
        if kind == "bool":
            if isinstance(value, bool) or (isinstance(value, Real) and value in (0, 1)):
                return bool(value)
            raise self._error(value, where)
        if kind == "enum":
            if isinstance(value, str) and value in self.choices:
                return value
            raise self._error(value, where)
        if kind == "int":
            if isinstance(value, bool) or not isinstance(value, Real) or not float(value).is_integer():
                raise self._error(value, where)
            return self._in_range(int(value), value, where)
        if self.components == 1:
            if isinstance(value, bool) or not isinstance(value, Real) or not self._admits(value):
                raise self._error(value, where)
            return self._in_range(float(value), value, where)
        try:
            items = tuple(value)
        except TypeError:
            raise self._error(value, where) from None
        if len(items) != self.components or any(isinstance(v, bool) or not isinstance(v, Real)
                                                or not self._admits(v) for v in items):
            raise self._error(value, where)
        numbers = tuple(float(v) for v in items)
        for v in numbers:
            self._in_range(v, value, where)
        return numbers

    def _admits(self, number: Real) -> bool:
        """Whether a number may be a value: finite, or an infinity the range includes (glTF's
        attenuationDistance is infinite by default)."""
        return math.isfinite(number) or (self.range is not None and self.range[0] <= number <= self.range[1])

    def check_rows(self, rows: np.ndarray, where: str = "") -> None:
        """Refuse an array of values of a numeric parameter (one value a row: keyframes) in one step,
        with the error ``check`` gives the first value it would refuse."""
        rows = np.asarray(rows, dtype=np.float64).reshape(len(rows), -1)
        if self.kind == "enum":
            raise self._error(rows[0].tolist() if len(rows) else rows.tolist(), where)
        with np.errstate(invalid="ignore"):
            numbers = np.isfinite(rows) if self.range is None else ~np.isnan(rows)  # the range bounds infinities
            fine = numbers.all(axis=1) & (rows.shape[1] == self.components)
            if self.kind == "int":
                fine &= (rows == np.round(rows)).all(axis=1)
            elif self.kind == "bool":
                fine &= ((rows == 0) | (rows == 1)).all(axis=1)
            if self.range is not None:
                fine &= ((rows >= self.range[0]) & (rows <= self.range[1])).all(axis=1)
        if not fine.all():
            row = rows[int(np.argmin(fine))]
            self.check(row.item() if row.size == 1 else tuple(row.tolist()), where)
            raise self._error(tuple(row.tolist()), where)  # check took what the array refused: still refused

    def clamp(self, value):
        """A checked value pulled into the range (for spline overshoot)."""
        if self.range is None or value is None or self.kind in ("bool", "enum"):
            return value
        lo, hi = self.range
        if isinstance(value, tuple):
            return tuple(min(max(v, lo), hi) for v in value)
        return type(value)(min(max(value, lo), hi))

    def _in_range(self, number, original, where):
        if self.range is not None and not self.range[0] <= number <= self.range[1]:
            raise self._error(original, where)
        return number

    def _error(self, value, where: str) -> ConfigError:
        return ConfigError(f"{self.name} = {value!r} is not {self.describe()}", where=where or None)


@dataclass(frozen=True)
class TextureSlot:
    """A texture a surface may sample: its kind (``2d``, ``cube``, ``array``,
    ``3d`` lookup table), the colour space its images are in, and where a
    glTF 2.0 material keeps it (``pbrMetallicRoughness/baseColorTexture``).
    ``table``: the slot holds arithmetic baked into a texture, which the
    surface computes itself when the slot is empty (its computed twin), so
    a material runs with or without its tables."""

    name: str
    kind: str = "2d"
    colorspace: str = "srgb"
    gltf: str = ""
    doc: str = ""
    table: bool = False

    def __post_init__(self):
        if self.kind not in TEXTURE_KINDS:
            raise ConfigError(f"texture slot {self.name!r} has kind {self.kind!r}, not one of "
                              f"{tuple(TEXTURE_KINDS)}")
        if self.colorspace not in COLOR_SPACES:
            raise ConfigError(f"texture slot {self.name!r} has colour space {self.colorspace!r}")

    @property
    def glsl_type(self) -> str:
        """The GLSL sampler type it binds to."""
        return TEXTURE_KINDS[self.kind]


# -- dataclass fields ---------------------------------------------------------------------
_METADATA_KEY = "demoengine.param"


def param_field(kind: str, default, **declaration):
    """A dataclass field declared as a :class:`Param` (named after the field)."""
    if isinstance(default, (list, dict, set)):
        raise ConfigError("a parameter default must be immutable (use a tuple)")
    return dataclasses.field(default=default, metadata={_METADATA_KEY: (kind, declaration)})


def declared(cls_or_instance) -> dict[str, Param]:
    """The :class:`Param` of every field a dataclass declared with :func:`param_field`,
    and of the properties it lists in a ``DERIVED_PARAMS`` dict (a camera's
    focal length, which sets its field of view)."""
    cls = cls_or_instance if isinstance(cls_or_instance, type) else type(cls_or_instance)
    cached = cls.__dict__.get("_declared_params")
    if cached is None:
        cached = {}
        for f in dataclasses.fields(cls):
            spec = f.metadata.get(_METADATA_KEY)
            if spec is not None:
                kind, declaration = spec
                cached[f.name] = Param(f.name, kind, f.default, **declaration)
        cached.update(getattr(cls, "DERIVED_PARAMS", {}))
        setattr(cls, "_declared_params", cached)
    return cached


def check_fields(instance, where: str | None = None) -> None:
    """Check (and normalize in place) every declared field of a dataclass instance. The checked values
    are remembered on it (canonical values are immutable: None, numbers, strings, tuples), so a check
    of fields that still hold them, the same objects, is done at once (a camera's or a light's fields
    are checked every frame)."""
    fields = _declared_fields(type(instance))  # the derived properties follow from these
    values = tuple(getattr(instance, name) for name in fields)
    held = getattr(instance, _CHECKED, None)
    if held is not None and len(held) == len(values) and all(a is b for a, b in zip(values, held)):
        return
    owner = where or type(instance).__name__
    for name, param in declared(instance).items():
        value = getattr(instance, name)
        checked = param.check(value, owner)
        if checked is not value:
            object.__setattr__(instance, name, checked)
    object.__setattr__(instance, _CHECKED, tuple(getattr(instance, name) for name in fields))


#: The attribute holding the values :func:`check_fields` last found good on an instance.
_CHECKED = "_checked_field_values"


def _declared_fields(cls) -> tuple[str, ...]:
    """The names of a dataclass's declared fields (not its derived properties), found once a class."""
    cached = cls.__dict__.get("_declared_field_names")
    if cached is None:
        names = {f.name for f in dataclasses.fields(cls)}
        cached = tuple(name for name in declared(cls) if name in names)
        setattr(cls, "_declared_field_names", cached)
    return cached


def json_value(value, param: Param | None = None):
    """A parameter value as JSON, in its declared type: a number, an integer,
    a boolean, a string, a list of numbers, or null."""
    kind = param.kind if param is not None else None
    if value is None or kind in ("int", "bool", "enum") or isinstance(value, (bool, str)) or \
            (kind is None and isinstance(value, int)):
        return value
    array = np.asarray(value, dtype=np.float64)
    return float(array) if array.ndim == 0 else [float(v) for v in array.reshape(-1)]


def options_json(instance) -> dict:
    """Every declared field of an options dataclass (not its derived properties) as JSON, by name."""
    fields = {f.name for f in dataclasses.fields(instance)}
    return {name: json_value(getattr(instance, name), param) for name, param in declared(instance).items()
            if name in fields}


def options_from_json(cls, data, where: str):
    """An options dataclass ``cls`` from :func:`options_json`'s form; a name it does not declare, or a value
    its declaration refuses, raises ConfigError at ``where``."""
    if not isinstance(data, dict):
        raise ConfigError(f"{cls.__name__} options are an object of name: value, not {type(data).__name__}",
                          where=where)
    params = declared(cls)
    unknown = sorted(set(data) - set(params))
    if unknown:
        raise ConfigError(f"{cls.__name__} declares no option {unknown[0]!r}", where=where,
                          hint="declared: " + ", ".join(params))
    return cls(**{name: params[name].check(value, f"{where}: {name}") for name, value in data.items()})
