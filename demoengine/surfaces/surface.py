"""A surface shader's declaration: everything the engine needs to know about
it without a GL context, written once in Python.

From this one declaration come the GLSL declarations of its parameters (a
uniform block, and the per-instance values that ride with each instance),
the values animation may drive and their checks, the fields a scene file
stores (with their exact types) and the sliders a viewer shows. The GLSL
file only holds the shading code: ``float surface_prepare()`` reads the
inputs and returns the opacity, ``vec3 surface_shade()`` lights the
prepared surface; the renderer composes them with each pass's main().
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import ConfigError
from ..params import Param, TextureSlot

#: glTF's alpha modes, the order of the passes they draw in.
ALPHA_MODES = ("opaque", "mask", "blend")
#: A surface that declares these can be displaced: tessellated subdivision surfaces move along their
#: limit normal by displacement_scale x (the map's red - displacement_midlevel) (shaders/subdivision/
#: evaluation.glsl); other meshes are drawn where they are, with a warning.
DISPLACEMENT_SLOT = "displacement_map"
DISPLACEMENT_PARAMS = (
    Param("displacement_scale", "float", 0.0, unit="m", range=(-100.0, 100.0),
          doc="how far a subdivision surface moves along its limit normal per unit of the displacement map"),
    Param("displacement_midlevel", "float", 0.5, range=(0.0, 1.0),
          doc="the displacement map's value that leaves the surface where it is"),
)
DISPLACEMENT_TEXTURE = TextureSlot(DISPLACEMENT_SLOT, "2d", "linear",
                                   doc="R: height along the limit normal of a tessellated subdivision surface")
BLEND_MODES = ("alpha", "premultiplied", "additive", "multiply")
CULL_MODES = ("back", "front", "none")


@dataclass(frozen=True)
class Surface:
    """A surface shader and its declared inputs and pipeline state.

    ``shader`` is the GLSL file with ``surface_prepare`` and
    ``surface_shade``; ``lit`` surfaces read the frame's lights and shadow
    maps. ``blend`` is the blend mode of materials in the ``blend`` alpha
    mode; ``cull``, ``depth_test``, ``depth_write`` and ``polygon_offset``
    (factor, units) are the colour pass's state (double-sided materials
    cull nothing, blended ones write no depth). ``order_independent``
    draws its blended materials in the weighted blended transparency pass
    rather than sorted by object (hair: thousands of strands in one draw,
    which no object order sorts). ``base_color`` and
    ``base_color_map`` name the parameter and slot a glTF viewer without
    the engine's extensions shows instead.
    """

    name: str
    shader: str
    params: tuple[Param, ...] = ()
    textures: tuple[TextureSlot, ...] = ()
    lit: bool = True
    blend: str = "alpha"
    cull: str = "back"
    depth_test: bool = True
    depth_write: bool = True
    polygon_offset: tuple[float, float] = (0.0, 0.0)
    order_independent: bool = False
    base_color: str = ""
    base_color_map: str = ""
    doc: str = ""
    _params: dict = field(default=None, init=False, repr=False, compare=False)
    _slots: dict = field(default=None, init=False, repr=False, compare=False)
    _feature_params: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        names = [p.name for p in self.params] + [t.name for t in self.textures]
        if len(set(names)) != len(names):
            raise ConfigError(f"surface {self.name!r} declares a name twice")
        if self.blend not in BLEND_MODES or self.cull not in CULL_MODES:
            raise ConfigError(f"surface {self.name!r}: blend {self.blend!r} / cull {self.cull!r} is not one of "
                              f"{BLEND_MODES} / {CULL_MODES}")
        object.__setattr__(self, "_params", {p.name: p for p in self.params})
        object.__setattr__(self, "_slots", {t.name: t for t in self.textures})
        object.__setattr__(self, "_feature_params", tuple(p for p in self.params if p.feature))
        if self.base_color and self.base_color not in self._params:
            raise ConfigError(f"surface {self.name!r}: base_color names no parameter {self.base_color!r}")
        if self.base_color_map and self.base_color_map not in self._slots:
            raise ConfigError(f"surface {self.name!r}: base_color_map names no slot {self.base_color_map!r}")

    def param(self, name: str) -> Param:
        """The declaration of parameter ``name``."""
        return self._declared(self._params, name, "parameter", "parameters")

    def slot(self, name: str) -> TextureSlot:
        """The declaration of texture slot ``name``."""
        return self._declared(self._slots, name, "texture slot", "slots")

    def _declared(self, table: dict, name: str, what: str, listed: str):
        try:
            return table[name]
        except KeyError:
            raise ConfigError(f"surface {self.name!r} has no {what} {name!r}",
                              hint=f"{listed}: " + (", ".join(table) or "none")) from None

    @property
    def instance_params(self) -> tuple[Param, ...]:
        """The parameters each instance of a batched draw carries."""
        return tuple(p for p in self.params if p.per_instance)

    @property
    def uniform_params(self) -> tuple[Param, ...]:
        """The parameters shared by every instance of a draw (its material's)."""
        return tuple(p for p in self.params if not p.per_instance)

    def features(self, params) -> tuple[str, ...]:
        """The defines of the feature parameters (``Param.feature``) that a material's ``params`` set away
        from their defaults: the code the surface is compiled with for that material."""
        return tuple(p.feature for p in self._feature_params if self.value(params, p.name) != p.default)

    @property
    def table_slots(self) -> tuple[str, ...]:
        """The slots holding lookup tables, which the surface computes when they are empty."""
        return tuple(t.name for t in self.textures if t.table)

    def check_material(self, material) -> None:
        """Raise ConfigError for a parameter, value or texture the surface does not declare."""
        where = f"material {material.name!r}"
        for name, value in material.params.items():
            self.param(name).check(value, where)
        for slot_name, ref in material.textures.items():
            slot = self.slot(slot_name)
            if ref.texture.kind != slot.kind:
                raise ConfigError(f"slot {slot_name} takes a {slot.kind} texture, not a {ref.texture.kind} one",
                                  where=where)

    def value(self, params, name: str):
        """The value of parameter ``name`` in a material's ``params``, or the declared default."""
        value = params.get(name)
        return self._params[name].default if value is None else value
