"""Animation targets resolved once (three.js's PropertyBinding): a path on
a scene object is parsed into the object that holds the property and the
property's declaration when a channel is made, so a bad path, a value of
the wrong type or outside its range is refused then, naming the path, and
every later frame only sets a checked value."""

from __future__ import annotations

from dataclasses import dataclass, is_dataclass
from typing import Callable

import numpy as np

from ..errors import ConfigError
from ..params import Param, declared
from ..surfaces import get_surface
from .material import MATERIAL_PARAMS, Material
from .node import Node

#: The node properties a channel can drive (glTF's animation paths).
NODE_PARAMS = {
    "translation": Param("translation", "vec3", (0.0, 0.0, 0.0), unit="m"),
    "rotation": Param("rotation", "vec4", (0.0, 0.0, 0.0, 1.0), doc="unit quaternion (x, y, z, w)"),
    "scale": Param("scale", "vec3", (1.0, 1.0, 1.0)),
}


@dataclass(frozen=True)
class PropertyBinding:
    """A resolved animation target: ``set(row)`` writes one sampler output row
    (a float64 array) to the property, in its declared form; ``read()``
    gives the property's value now."""

    path: str
    param: Param | None  # None for morph weights (one value per target)
    assign: Callable[[object], None]
    read: Callable[[], object]

    def value_of(self, row: np.ndarray):
        """A sampler output row as the property's value (clamped to its range)."""
        if self.param is None:
            return row.astype(np.float32)
        value = row.item() if self.param.components == 1 else tuple(row.tolist())
        return self.param.check(self.param.clamp(value), f"animation path {self.path!r}")

    def set(self, row: np.ndarray) -> None:
        """Write one sampler output row to the property."""
        self.assign(self.value_of(row))

    def check_samplers(self, samplers) -> None:
        """Refuse samplers whose keyframe values the property cannot take (their keys in one check)."""
        if self.param is None:
            return
        for sampler in samplers:
            width = sampler.values.shape[1]
            if width != self.param.components:
                raise ConfigError(f"the sampler gives {width} values per key; {self.param.name} takes "
                                  f"{self.param.describe()}", where=f"animation path {self.path!r}")
            if self.param.kind in ("int", "bool") and sampler.interpolation != "STEP":
                raise ConfigError(f"{self.param.kind} parameter {self.param.name} takes a STEP sampler, not "
                                  f"{sampler.interpolation}", where=f"animation path {self.path!r}")
        keys = [s.values[1::3] if s.interpolation == "CUBICSPLINE" else s.values for s in samplers]
        self.param.check_rows(np.concatenate(keys) if len(keys) > 1 else keys[0], f"animation path {self.path!r}")


def bind_property(target, path: str, *, discrete: bool = False) -> PropertyBinding:
    """Resolve ``path`` on ``target``: a node's ``translation``, ``rotation``,
    ``scale`` or ``weights``; a material's ``params/<name>`` or
    ``alpha_cutoff``; a declared field of a camera, light or options object,
    through attributes (``shadow/radius``). A path that names nothing
    animatable raises ConfigError naming the path; with ``discrete`` (a
    timeline's events, which set values rather than interpolate them) the
    declared parameters that cannot be animated may be bound too."""
    where = f"animation path {path!r} on {type(target).__name__}"
    try:
        return _resolve(target, path, where, discrete)
    except ConfigError as exc:
        if exc.where is not None:
            raise
        raise ConfigError(exc.what, where=where, hint=exc.hint) from None


def _resolve(target, path: str, where: str, discrete: bool) -> PropertyBinding:
    parts = path.split("/")
    if isinstance(target, Node):
        if path == "weights":
            def set_weights(value):
                target.weights = value
            return PropertyBinding(path, None, set_weights, lambda: target.weights)
        if path not in NODE_PARAMS:
            raise ConfigError(f"node channels drive translation, rotation, scale or weights, not {path!r}",
                              where=where)
        return PropertyBinding(path, NODE_PARAMS[path], lambda value: setattr(target, path, value),
                               lambda: tuple(getattr(target, path).tolist()))
    if isinstance(target, Material):
        if len(parts) == 2 and parts[0] == "params":
            name = parts[1]
            param = get_surface(target.surface).param(name)
            return _checked_binding(path, param, lambda value: target.params.__setitem__(name, value),
                                    lambda: target.params.get(name, param.default), where, discrete)
        if path in MATERIAL_PARAMS:
            return _checked_binding(path, MATERIAL_PARAMS[path], lambda value: setattr(target, path, value),
                                    lambda: getattr(target, path), where, discrete)
        raise ConfigError("material channels drive params/<name> or alpha_cutoff", where=where)
    holder = target
    for part in parts[:-1]:
        if not hasattr(holder, part):
            raise ConfigError(f"{type(holder).__name__} has no {part!r}", where=where)
        holder = getattr(holder, part)
    leaf = parts[-1]
    params = declared(holder) if is_dataclass(holder) else {}
    if leaf not in params:
        raise ConfigError(f"{type(holder).__name__} declares no animatable {leaf!r}", where=where,
                          hint="declared: " + (", ".join(params) or "none"))
    return _checked_binding(path, params[leaf], lambda value: setattr(holder, leaf, value),
                            lambda: getattr(holder, leaf), where, discrete)


def _checked_binding(path: str, param: Param, assign, read, where: str, discrete: bool) -> PropertyBinding:
    if not param.animatable and not discrete:
        raise ConfigError(f"{param.name} is not animatable", where=where, hint="an event can set it")
    return PropertyBinding(path, param, assign, read)
