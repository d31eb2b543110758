"""What a surface's declaration becomes on the GPU, generated from the one
Python declaration so that GLSL never repeats it by hand:

* the ``SurfaceParams`` uniform block (std140): every parameter shared by
  a draw's instances, each 2D slot's KHR_texture_transform matrix and the
  alpha cutoff; one block per batch class, written when its values change;
* the per-instance parameters, packed into ``vec4`` slots that travel with
  each instance's model matrix and reach the fragment stage as flat
  varyings (``u_<name>`` is a macro for its slot's components there);
* the sampler declarations of the texture slots, by kind.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from ..params import Param
from ..surfaces import Surface

_STD140 = {"float": (4, 4), "int": (4, 4), "bool": (4, 4), "vec2": (8, 8), "vec3": (16, 12), "vec4": (16, 16),
           "mat3": (16, 48)}  # (alignment, size) in bytes
_SWIZZLE = "xyzw"
ALPHA_CUTOFF = "u_alpha_cutoff"
#: Bytes of one instance before its parameters: a mat4 model matrix and a
#: mat3 normal matrix (three vec4 columns in std140).
INSTANCE_BASE_BYTES = 64 + 48


@dataclass(frozen=True)
class BlockMember:
    """A member of the parameter block: its uniform name, GLSL type and byte offset."""

    name: str
    glsl_type: str
    offset: int


@dataclass(frozen=True)
class InstanceSlot:
    """Where a per-instance parameter rides: vec4 ``slot``, from component ``first``."""

    param: Param
    slot: int
    first: int

    @property
    def swizzle(self) -> str:
        """The components it occupies, as a GLSL swizzle."""
        return _SWIZZLE[self.first:self.first + self.param.components]


class SurfaceLayout:
    """The GPU form of one surface declaration: block members and size, the
    instance slots, and the generated GLSL include (under :attr:`include`)."""

    def __init__(self, surface: Surface):
        self.surface = surface
        members, offset = [], 0
        entries = [(f"u_{p.name}", p.glsl_type) for p in surface.uniform_params]
        entries += [(f"u_{t.name}_transform", "mat3") for t in surface.textures if t.kind == "2d"]
        entries.append((ALPHA_CUTOFF, "float"))
        for name, glsl_type in entries:
            align, size = _STD140[glsl_type]
            offset = -(-offset // align) * align
            members.append(BlockMember(name, glsl_type, offset))
            offset += size
        self.members = tuple(members)
        self.block_size = max(16, -(-offset // 16) * 16)
        self.instance_slots, self.slot_count = _pack_instance_params(surface.instance_params)
        self.instance_bytes = INSTANCE_BASE_BYTES + 16 * self.slot_count
        self.glsl = self._glsl()
        digest = hashlib.sha1(self.glsl.encode()).hexdigest()[:10]
        #: The virtual file name of the generated include (changes with the declaration).
        self.include = f"generated/{surface.name}-{digest}.params.glsl"
        self._by_name = {m.name: m for m in self.members}

    # -- CPU packing ---------------------------------------------------------------------
    def pack_block(self, material) -> bytes:
        """The block's bytes for a material: its shared parameters (defaults
        filled in), texture transforms (identity for empty slots) and cutoff."""
        data = np.zeros(self.block_size // 4, dtype=np.float32)
        ints = data.view(np.int32)
        surface = self.surface
        for param in surface.uniform_params:
            member = self._by_name[f"u_{param.name}"]
            value = surface.value(material.params, param.name)
            start = member.offset // 4
            if param.kind in ("int", "bool"):
                ints[start] = int(value)
            elif param.kind == "enum":
                ints[start] = param.choices.index(value)
            else:
                data[start:start + param.components] = value
        refs = material.textures
        for slot in surface.textures:
            if slot.kind != "2d":
                continue
            ref = refs.get(slot.name)
            matrix = ref.uv_matrix() if ref is not None else np.eye(3, dtype=np.float32)
            start = self._by_name[f"u_{slot.name}_transform"].offset // 4
            columns = np.zeros((3, 4), dtype=np.float32)
            columns[:, :3] = matrix.T  # std140 mat3: three vec4 columns
            data[start:start + 12] = columns.reshape(-1)
        data[self._by_name[ALPHA_CUTOFF].offset // 4] = material.alpha_cutoff
        return data.tobytes()

    def pack_instance(self, values: dict) -> np.ndarray:
        """The per-instance parameters (name -> checked value) as 4 * slot_count floats."""
        row = np.zeros(4 * self.slot_count, dtype=np.float32)
        for entry in self.instance_slots:
            start = 4 * entry.slot + entry.first
            row[start:start + entry.param.components] = values[entry.param.name]
        return row

    # -- GLSL --------------------------------------------------------------------------------
    def _glsl(self) -> str:
        surface = self.surface
        lines = [f"// Generated from the declaration of surface {surface.name!r} (demoengine.surfaces):",
                 "// its parameters, per-instance values and texture slots.", "#pragma once",
                 "layout(std140) uniform SurfaceParams {"]
        lines += [f"    {m.glsl_type} {m.name};" for m in self.members]
        lines.append("};")
        lines.append("#ifndef SURFACE_PARAMS_ONLY  // a stage before the fragment's reads the block and samplers alone")
        if self.slot_count:
            lines.append(f"flat in vec4 v_instance[{self.slot_count}];")
        for entry in self.instance_slots:
            lines.append(f"#define u_{entry.param.name} (v_instance[{entry.slot}].{entry.swizzle})")
        lines.append("#endif")
        for slot in surface.textures:
            lines += [f"#ifdef HAS_{slot.name.upper()}", f"uniform {slot.glsl_type} u_{slot.name};", "#endif"]
        return "\n".join(lines) + "\n"


def _pack_instance_params(params) -> tuple[tuple[InstanceSlot, ...], int]:
    """First-fit packing of per-instance parameters into vec4 slots."""
    free: list[int] = []
    placed = []
    for param in params:
        need = param.components
        slot = next((i for i, f in enumerate(free) if f >= need), None)
        if slot is None:
            free.append(4)
            slot = len(free) - 1
        placed.append(InstanceSlot(param, slot, 4 - free[slot]))
        free[slot] -= need
    return tuple(placed), len(free)


_LAYOUTS: dict[int, tuple[Surface, SurfaceLayout]] = {}


def surface_layout(surface: Surface) -> SurfaceLayout:
    """The (cached) layout of a surface declaration."""
    cached = _LAYOUTS.get(id(surface))
    if cached is None or cached[0] is not surface:
        cached = _LAYOUTS[id(surface)] = (surface, SurfaceLayout(surface))
    return cached[1]
