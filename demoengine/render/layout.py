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
from .blocks import Field, UniformBlock
from .uniforms import instance_bytes

_SWIZZLE = "xyzw"
ALPHA_CUTOFF = "u_alpha_cutoff"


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


#: An empty texture slot's transform.
_IDENTITY = np.eye(3, dtype=np.float32)
_IDENTITY.flags.writeable = False


class SurfaceLayout:
    """The GPU form of one surface declaration: the ``SurfaceParams`` block
    (:attr:`block`), the instance slots, and the generated GLSL include
    (under :attr:`include`)."""

    def __init__(self, surface: Surface):
        self.surface = surface
        fields = [Field(f"u_{p.name}", p.glsl_type) for p in surface.uniform_params]
        fields += [Field(f"u_{t.name}_transform", "mat3") for t in surface.textures if t.kind == "2d"]
        fields.append(Field(ALPHA_CUTOFF, "float"))
        self.block = UniformBlock("SurfaceParams", fields, doc=f"surface {surface.name!r}'s shared values")
        self._slots = [t.name for t in surface.textures if t.kind == "2d"]
        self._pack = self.block.packer([f.name for f in fields])  # the fields' order: pack_block's values
        self.instance_slots, self.slot_count = _pack_instance_params(surface.instance_params)
        self.instance_bytes = instance_bytes(self.slot_count)
        self.glsl = self._glsl()
        digest = hashlib.sha1(self.glsl.encode()).hexdigest()[:10]
        #: The virtual file name of the generated include (changes with the declaration).
        self.include = f"generated/{surface.name}-{digest}.params.glsl"

    # -- CPU packing ---------------------------------------------------------------------
    def pack_block(self, material) -> bytes:
        """The block's bytes for a material: its shared parameters (defaults
        filled in; an enum as its choice's index), texture transforms
        (identity for empty slots) and cutoff."""
        surface, params, textures = self.surface, material.params, material.textures
        values = []
        for param in surface.uniform_params:
            value = surface.value(params, param.name)
            values.append(param.choices.index(value) if param.kind == "enum" else value)
        for slot in self._slots:
            ref = textures.get(slot)
            values.append(ref.uv_matrix() if ref is not None else _IDENTITY)
        values.append(material.alpha_cutoff)
        return self._pack(values)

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
                 self.block.declaration.rstrip("\n")]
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
