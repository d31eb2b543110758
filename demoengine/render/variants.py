"""Program variants (Filament's Variant): a draw's program is chosen by one
frozen value whose every field is an axis, so the program cache key is
derived from it and cannot forget a flag.

The axes: the surface (its generated parameter include and shading code),
the pass kind (``color``; ``depth`` for shadow maps and depth prepasses),
the vertex features (attributes present, per-instance parameter slots,
instanced or a single instance, and the deformers: morph targets and
skinning influences and method; or a tessellated patch table's stages in place of the
mesh's vertex stage), the texture slots filled and their texture coordinate
sets, the alpha mode, sidedness, and, for lit surfaces in the colour pass,
the lights' kinds, the shadow count and whether an environment lights them,
as compile-time constants. The vertex stage (or the tessellation stages) is
the same file for every pass, so every pass draws the same surface.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..errors import ConfigError
from ..geometry.subdivision.patches import END_CAP_POINTS
from ..geometry.subdivision.tessellation import MAX_LEVEL
from ..surfaces import Surface
from ..surfaces.surface import DISPLACEMENT_SLOT
from .layout import SurfaceLayout
from .pass_kinds import PASS_KINDS
from .tessellation import TESSELLATED_STAGES
from .uniforms import instance_bytes

MESH_VERTEX = "render/mesh.vert.glsl"
#: Texels a row of the joint texture holds (render/deform.glsl reads it as a define).
JOINT_TEXELS_PER_ROW = 3072
#: Vertex attributes a mesh shader can read, each with the define saying it is there.
ATTRIBUTE_DEFINES = {"NORMAL": "HAS_NORMAL", "TANGENT": "HAS_TANGENT", "TEXCOORD_0": "HAS_TEXCOORD_0",
                     "TEXCOORD_1": "HAS_TEXCOORD_1", "COLOR_0": "HAS_COLOR_0",
                     "_OCCLUSION": "HAS_OCCLUSION", "_CURVATURE": "HAS_CURVATURE", "_RIBBON": "HAS_RIBBON",
                     "_BENT_NORMAL": "HAS_BENT_NORMAL", "_INSTANCE_0": "INSTANCE_ATTRIBUTES"}
#: What a strand's ribbon needs in every pass, the depth pass of opaque draws included: its
#: direction and width.
RIBBON_ATTRIBUTES = frozenset({"TANGENT", "_RIBBON"})


@dataclass(frozen=True)
class Variant:
    """Everything that selects a program. ``surface`` is None for the depth
    pass of opaque draws, which needs no fragment stage at all."""

    pass_kind: str
    surface: str | None
    attributes: frozenset = frozenset()
    instance_slots: int = 0
    textures: tuple = ()  # (slot name, texture coordinate set) of the filled slots
    alpha_mode: str = "opaque"
    double_sided: bool = False
    lights: tuple = ()  # each light's kind code (render/uniforms.LIGHT_KIND_CODES), shadowed ones first
    shadows: int = 0
    masks: int = 0  # spot lights carrying a projected mask
    morph_targets: int = 0  # targets the Deform block holds (0: no morphing)
    morph_attributes: tuple = ()  # what the targets move, in layer order: POSITION, NORMAL, TANGENT
    skin_influences: int = 0  # joints per vertex: 0, 4 or 8
    skin_method: str = "linear"  # how the joints blend (geometry/deform.SKINNING_METHODS)
    instanced: bool = True
    environment: bool = False  # lit by the view's environment (image-based lighting)
    patches: str | None = None  # a tessellated patch table's end caps (gregory, bspline, bilinear); None: a mesh
    unlit_primitive: bool = False  # points or lines without normals: drawn in their colour, unlit (glTF)
    features: tuple = ()  # the defines of the material's feature parameters not at their defaults (clear coat)

    def __post_init__(self):
        if self.pass_kind not in PASS_KINDS:
            raise ConfigError(f"pass kind {self.pass_kind!r} is not one of {tuple(PASS_KINDS)}")

    def filtered(self) -> Variant:
        """This variant without the axes its pass kind does not compile (Filament's
        ``Variant::filterVariant``), so that draws the kind cannot tell apart share a program: an
        unshaded kind drops the lights, shadows, masks, environment and sidedness; a ``cutout`` kind
        keeps a surface only to cut by alpha (blended materials cut at their cutoff too) and, for an
        opaque draw, no fragment stage, only what shapes it (a strand's ribbon, a patch's attributes
        and displacement); a fixed fragment stage keeps no surface."""
        kind = PASS_KINDS[self.pass_kind]
        variant = self
        if not kind.shaded:
            variant = replace(variant, lights=(), shadows=0, masks=0, environment=False, double_sided=False)
        if kind.fragment == "cutout" and variant.alpha_mode != "opaque":
            return replace(variant, alpha_mode="mask")
        if kind.fragment == "cutout":
            patched = variant.patches is not None
            shape = variant.attributes if patched else \
                variant.attributes & RIBBON_ATTRIBUTES if "_RIBBON" in variant.attributes else frozenset()
            return replace(variant, surface=None, attributes=shape, features=(),
                           textures=tuple(t for t in variant.textures if patched and t[0] == DISPLACEMENT_SLOT))
        if kind.fixed_fragment is not None:
            return replace(variant, surface=None, textures=(), alpha_mode="opaque", features=())
        return variant

    def defines(self, instance_capacity: int) -> dict[str, object]:
        """The permutation defines of this variant (``instance_capacity``
        instances per draw; one for a variant that is not instanced)."""
        defines: dict[str, object] = {ATTRIBUTE_DEFINES[a]: True for a in self.attributes}
        defines["INSTANCE_SLOTS"] = self.instance_slots
        defines["INSTANCE_CAPACITY"] = instance_capacity if self.instanced else 1
        defines["SINGLE_INSTANCE"] = not self.instanced
        for slot, texcoord in self.textures:
            defines[f"HAS_{slot.upper()}"] = True
            defines[f"{slot.upper()}_UV"] = texcoord
        if self.alpha_mode != "opaque":
            defines[f"ALPHA_{self.alpha_mode.upper()}"] = True
        defines["DOUBLE_SIDED"] = self.double_sided
        for kind in PASS_KINDS.values():
            if kind.define is not None:
                defines[kind.define] = kind.name == self.pass_kind
        defines["LIGHT_COUNT"] = len(self.lights) or None
        defines["LIGHT_KINDS"] = ",".join(map(str, self.lights)) or None
        defines["SHADOW_COUNT"] = self.shadows or None
        defines["MASK_COUNT"] = self.masks or None
        defines["MORPH_TARGETS"] = self.morph_targets or None
        if self.morph_targets:
            defines["MORPH_PAIRS"] = self.morph_targets // 2
            defines["MORPH_LAYERS"] = len(self.morph_attributes)
            for layer, name in enumerate(self.morph_attributes):
                defines[f"MORPH_{name}"] = layer
        defines["SKIN_INFLUENCES"] = self.skin_influences or None
        if self.skin_influences:
            defines["JOINT_TEXELS_PER_ROW"] = JOINT_TEXELS_PER_ROW
            defines["SKIN_DUAL_QUATERNION"] = self.skin_method == "dual_quaternion"
        defines["HAS_ENVIRONMENT"] = self.environment
        defines["UNLIT_PRIMITIVE"] = self.unlit_primitive
        for feature in self.features:
            defines[feature] = True
        if self.patches is not None:
            defines["END_CAP_POINTS"] = END_CAP_POINTS[self.patches]
            defines["MAX_TESS_LEVEL"] = MAX_LEVEL
        return defines

    @property
    def displaced(self) -> bool:
        """Whether a tessellated surface is moved by its material's displacement map."""
        return self.patches is not None and any(slot == DISPLACEMENT_SLOT for slot, _ in self.textures)

    def stages(self) -> dict[str, str]:
        """The program's stages before the fragment stage: the mesh vertex
        stage, or a tessellated patch table's three (render/tessellation.py)."""
        if self.patches is None:
            return {"vertex": MESH_VERTEX}
        return dict(TESSELLATED_STAGES)


def instance_capacity(layout_bytes: int, max_block_size: int) -> int:
    """Instances of ``layout_bytes`` each that one uniform block holds (at most 1024)."""
    return max(1, min(1024, max_block_size // layout_bytes))


def fragment_source(surface: Surface, layout: SurfaceLayout) -> tuple[str, str]:
    """(virtual file name, text) of a surface's fragment stage: the shared
    inputs, the generated parameter declarations, the surface's shading
    code, and the pass's main()."""
    text = "\n".join(["#version 410 core", f"// The fragment stage of surface {surface.name!r}, composed by the renderer.",
                      f'#include "{layout.include}"', '#include "render/surface.glsl"',
                      f'#include "{surface.shader}"', '#include "render/surface_main.glsl"', ""])
    return layout.include.replace(".params.glsl", ".frag.glsl"), text


def evaluation_source(surface: Surface, layout: SurfaceLayout) -> tuple[str, str]:
    """(virtual file name, text) of a displaced patch table's tessellation
    evaluation stage: the surface's parameter block and samplers (not its
    per-instance inputs), then the shared evaluation."""
    text = "\n".join(["#version 430 core", f"// The tessellation evaluation stage of surface {surface.name!r}, "
                      "composed by the renderer: its parameters displace the surface.", "#define SURFACE_PARAMS_ONLY",
                      f'#include "{layout.include}"', '#include "subdivision/evaluation.glsl"', ""])
    return layout.include.replace(".params.glsl", ".tese.glsl"), text


class ProgramVariants:
    """The programs of variants on one device: the generated sources are
    registered with the device's shader library, the programs come from its
    cache (so every renderer on the device shares them)."""

    def __init__(self, device):
        self.device = device
        self._programs: dict[tuple, object] = {}
        self._max_block = device.capabilities.max_uniform_block_size

    def capacity(self, instance_slots: int) -> int:
        """Instances per draw when each carries ``instance_slots`` vec4s of parameters."""
        return instance_capacity(instance_bytes(instance_slots), self._max_block)

    def compiled(self) -> list[tuple[Variant, object]]:
        """The variants compiled so far, each with its program (for tools that inspect them: counts, dumps)."""
        return [(key[0], program) for key, program in self._programs.items()]

    def program(self, variant: Variant, surface: Surface | None, layout: SurfaceLayout | None):
        """The compiled program of ``variant`` (``surface`` None: no fragment
        stage; a displaced variant's evaluation stage reads ``layout`` still)."""
        key = (variant, layout.include if surface is not None or variant.displaced else None)
        program = self._programs.get(key)
        if program is None:
            defines = variant.defines(self.capacity(variant.instance_slots))
            stages = variant.stages()
            if variant.displaced:
                library = self.device.shaders
                library.add_source(layout.include, layout.glsl)
                name, text = evaluation_source(layout.surface, layout)
                library.add_source(name, text)
                stages["tess_evaluation"] = name
            fixed = PASS_KINDS[variant.pass_kind].fixed_fragment
            if fixed is not None:
                program = self.device.programs.get(**stages, fragment=fixed, defines=defines)
            elif surface is None:
                program = self.device.programs.get(**stages, defines=defines)
            else:
                library = self.device.shaders
                library.add_source(layout.include, layout.glsl)
                name, text = fragment_source(surface, layout)
                library.add_source(name, text)
                program = self.device.programs.get(**stages, fragment=name, defines=defines)
            self._programs[key] = program
        return program
