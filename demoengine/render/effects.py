"""Effects: each declares its parameters and texture slots once (the Cg
runtime's idea). That one declaration gives the uniforms bound at draw time,
the defaults, the sliders' ranges, what animation may drive, and the
permutation defines, from which the program cache key is derived.

A parameter ``name`` is the uniform ``u_<name>``; a texture slot ``name`` is
the sampler ``u_<name>``, its KHR_texture_transform the ``mat3
u_<name>_transform``, and its presence the define ``HAS_<NAME>``, with
``<NAME>_UV`` saying which texture coordinate set it reads.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

from ..errors import ConfigError

GLSL_TYPES = ("float", "vec2", "vec3", "vec4", "int", "bool", "mat3", "mat4")

#: Vertex attributes a mesh shader can read, each with the define saying it is there.
ATTRIBUTE_DEFINES = {"NORMAL": "HAS_NORMAL", "TANGENT": "HAS_TANGENT", "TEXCOORD_0": "HAS_TEXCOORD_0",
                     "TEXCOORD_1": "HAS_TEXCOORD_1", "COLOR_0": "HAS_COLOR_0"}


class RenderWarning(UserWarning):
    """Something in the scene cannot be drawn as asked; the warning says what is drawn instead."""


@dataclass(frozen=True)
class EffectParameter:
    """One parameter: its GLSL type, default, unit, range and whether
    animation may drive it."""

    name: str
    glsl_type: str
    default: object
    unit: str = ""
    range: tuple[float, float] | None = None
    animatable: bool = True
    doc: str = ""

    def __post_init__(self):
        if self.glsl_type not in GLSL_TYPES:
            raise ConfigError(f"effect parameter {self.name!r} has type {self.glsl_type!r}, not one of {GLSL_TYPES}")

    @property
    def uniform(self) -> str:
        """The uniform the shader declares for it."""
        return "u_" + self.name


@dataclass(frozen=True)
class EffectTexture:
    """A texture slot and the colour space its images are in. When a material
    leaves the slot empty, the shader is compiled without it."""

    name: str
    colorspace: str = "srgb"
    doc: str = ""

    @property
    def define(self) -> str:
        """The define that says the slot holds a texture."""
        return "HAS_" + self.name.upper()

    @property
    def uniform(self) -> str:
        """The sampler uniform."""
        return "u_" + self.name


@dataclass(frozen=True)
class Effect:
    """A surface shader and its declared inputs.

    ``lit`` effects read the lights and shadow maps; ``vertex`` is the mesh
    stage shared by every effect unless one brings its own.
    """

    name: str
    fragment: str
    parameters: tuple[EffectParameter, ...] = ()
    textures: tuple[EffectTexture, ...] = ()
    vertex: str = "render/mesh.vert.glsl"
    lit: bool = True
    doc: str = ""
    _by_name: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        names = [p.name for p in self.parameters] + [t.name for t in self.textures]
        if len(set(names)) != len(names):
            raise ConfigError(f"effect {self.name!r} declares a name twice")
        object.__setattr__(self, "_by_name", {p.name: p for p in self.parameters})

    def parameter(self, name: str) -> EffectParameter:
        """The declaration of parameter ``name``."""
        try:
            return self._by_name[name]
        except KeyError:
            raise ConfigError(f"effect {self.name!r} has no parameter {name!r}",
                              hint="parameters: " + ", ".join(self._by_name)) from None

    def check_material(self, material) -> None:
        """Raise ConfigError for parameters or texture slots the effect does not declare."""
        for name in material.params:
            self.parameter(name)
        slots = {t.name for t in self.textures}
        for slot in material.textures:
            if slot not in slots:
                raise ConfigError(f"effect {self.name!r} has no texture slot {slot!r}",
                                  where=f"material {material.name!r}", hint="slots: " + ", ".join(sorted(slots)))

    def defines(self, material, attribute_names) -> dict[str, object]:
        """The permutation defines for a material drawn on a primitive with these attributes."""
        defines: dict[str, object] = {ATTRIBUTE_DEFINES[a]: True for a in attribute_names if a in ATTRIBUTE_DEFINES}
        textures = material.textures
        for slot in self.textures:
            ref = textures.get(slot.name)
            if ref is None:
                continue
            if f"TEXCOORD_{ref.texcoord}" not in attribute_names:
                warnings.warn(f"material {material.name!r} samples {slot.name} with TEXCOORD_{ref.texcoord}, "
                              "which the primitive lacks; the slot is drawn empty", RenderWarning, stacklevel=3)
                continue
            defines[slot.define] = True
            defines[slot.name.upper() + "_UV"] = int(ref.texcoord)
        if material.alpha_mode in ("mask", "blend"):
            defines["ALPHA_" + material.alpha_mode.upper()] = True
        if material.double_sided:
            defines["DOUBLE_SIDED"] = True
        return defines

    def uniform_values(self, material) -> dict[str, object]:
        """Every uniform of the material: parameters (defaults filled in), the
        texture transforms and the alpha cutoff."""
        values = {p.uniform: material.params.get(p.name, p.default) for p in self.parameters}
        for slot, ref in material.textures.items():
            values[f"u_{slot}_transform"] = ref.uv_matrix()
        values["u_alpha_cutoff"] = material.alpha_cutoff
        return values


_EFFECTS: dict[str, Effect] = {}


def register_effect(effect: Effect) -> Effect:
    """Make an effect available to materials by its name."""
    _EFFECTS[effect.name] = effect
    return effect


def get_effect(name: str) -> Effect:
    """The registered effect called ``name``."""
    try:
        return _EFFECTS[name]
    except KeyError:
        raise ConfigError(f"no effect called {name!r}", hint="effects: " + ", ".join(sorted(_EFFECTS))) from None


def effect_names() -> list[str]:
    """Names of every registered effect."""
    return sorted(_EFFECTS)


UNLIT = register_effect(Effect(
    "unlit", "effects/unlit.frag.glsl", lit=False, doc="A colour, optionally textured, not lit.",
    parameters=(EffectParameter("color", "vec4", (1.0, 1.0, 1.0, 1.0), range=(0.0, 1e6),
                                doc="linear RGBA; RGB may exceed 1 for emissive looks"),),
    textures=(EffectTexture("color_map", "srgb", "multiplies the colour"),),
))

BLINN_PHONG = register_effect(Effect(
    "blinn_phong", "effects/blinn_phong.frag.glsl",
    doc="Lambert diffuse plus an energy-normalized Blinn-Phong highlight, with a tangent-space normal map.",
    parameters=(
        EffectParameter("diffuse", "vec3", (0.8, 0.8, 0.8), range=(0.0, 1.0), doc="diffuse albedo, linear RGB"),
        EffectParameter("specular", "vec3", (0.04, 0.04, 0.04), range=(0.0, 1.0), doc="specular reflectance"),
        EffectParameter("shininess", "float", 32.0, range=(1.0, 4096.0), doc="Blinn-Phong exponent"),
        EffectParameter("opacity", "float", 1.0, range=(0.0, 1.0)),
        EffectParameter("normal_scale", "float", 1.0, range=(0.0, 10.0), doc="strength of the normal map"),
    ),
    textures=(EffectTexture("diffuse_map", "srgb", "multiplies diffuse and opacity"),
              EffectTexture("normal_map", "linear", "tangent-space normals")),
))

PBR = register_effect(Effect(
    "pbr", "effects/pbr.frag.glsl",
    doc="glTF 2.0 metallic-roughness: GGX specular, Smith height-correlated visibility, Schlick Fresnel, "
        "Lambert diffuse.",
    parameters=(
        EffectParameter("base_color", "vec4", (1.0, 1.0, 1.0, 1.0), range=(0.0, 1.0), doc="linear RGBA"),
        EffectParameter("metallic", "float", 1.0, range=(0.0, 1.0)),
        EffectParameter("roughness", "float", 1.0, range=(0.0, 1.0), doc="perceptual roughness"),
        EffectParameter("emissive", "vec3", (0.0, 0.0, 0.0), range=(0.0, 1.0), doc="emitted colour, linear RGB"),
        EffectParameter("emissive_strength", "float", 1.0, range=(0.0, 1e6),
                        doc="KHR_materials_emissive_strength multiplier"),
        EffectParameter("normal_scale", "float", 1.0, range=(0.0, 10.0)),
        EffectParameter("occlusion_strength", "float", 1.0, range=(0.0, 1.0)),
    ),
    textures=(EffectTexture("base_color_map", "srgb"), EffectTexture("metallic_roughness_map", "linear",
                                                                     "G: roughness, B: metallic"),
              EffectTexture("normal_map", "linear"), EffectTexture("occlusion_map", "linear", "R: occlusion"),
              EffectTexture("emissive_map", "srgb")),
))
