"""Uniform blocks declared once, in Python: each declaration gives both the
GLSL (its structs, the limits it is sized by as defines, and the
``layout(std140) uniform`` block, as a generated include the shaders pull
in) and the std140 packing of its values, so the offsets are never written
twice (Filament's UniformInterfaceBlock). A surface's parameter block is
one, made from the surface's declaration (``render/layout.py``).

std140 (OpenGL 4.5, section 7.6.2.2): a scalar aligns to 4 bytes, a vec2 to
8, a vec3 or vec4 to 16; a matrix is its columns, each a vec4; an array's
elements and a struct are rounded up to 16 bytes.

A limit is fixed (``limits``: written as a define) or set per program
variant (``variable``: a default under ``#ifndef``, the variant's define
wins); a member may be there only while a limit is above 0 (``when``).
:meth:`UniformBlock.sized` is the block at given variable limits, for packing.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from ..errors import ConfigError
from ..gpu import register_generated_source

#: GLSL type -> (alignment, size, columns, rows, NumPy kind) of one value in std140.
_TYPES = {"float": (4, 4, 1, 1, "f"), "int": (4, 4, 1, 1, "i"), "bool": (4, 4, 1, 1, "i"),
          "vec2": (8, 8, 1, 2, "f"), "vec3": (16, 12, 1, 3, "f"), "vec4": (16, 16, 1, 4, "f"),
          "ivec4": (16, 16, 1, 4, "i"), "mat3": (16, 48, 3, 3, "f"), "mat4": (16, 64, 4, 4, "f")}


@dataclass(frozen=True)
class Field:
    """One member: its name, GLSL type (a scalar, vector or matrix type, or a :class:`Struct`'s name),
    an array length (a number, or a limit's name), what it holds, and the limit whose being above 0
    it is declared under (None: always)."""

    name: str
    glsl_type: str
    count: int | str | None = None
    doc: str = ""
    when: str | None = None


@dataclass(frozen=True)
class Struct:
    """A struct the block's members may be of (their arrays packed from one array per field)."""

    name: str
    fields: tuple[Field, ...]


@dataclass(frozen=True)
class _Placed:
    offset: int
    stride: int  # bytes between array elements (the element's size for a single value)
    count: int   # 1 for a single value
    field: Field


class UniformBlock:
    """A std140 uniform block: ``declaration`` (its GLSL: limits, structs,
    block), ``size`` in bytes, and ``pack(**values)``: the bytes of the block
    for values by member name (missing ones zero). With ``include`` (a
    generated file name) the declaration is registered with the shader
    libraries under it; without, a caller puts it in GLSL it generates (a
    surface's ``SurfaceParams``, one block name for many declarations)."""

    def __init__(self, name: str, fields, *, structs=(), limits: dict | None = None, variable: dict | None = None,
                 doc: str = "", include: str | None = None):
        self.name, self.doc = name, doc
        self._fields, self._fixed, self._variable = tuple(fields), dict(limits or {}), dict(variable or {})
        self.limits = {**self._variable, **self._fixed}
        self._sized: dict[tuple, UniformBlock] = {}
        self.structs = {s.name: s for s in structs}
        for declared in structs:
            for field in declared.fields:
                if field.glsl_type not in _TYPES:
                    raise ConfigError(f"block {name}: {declared.name}.{field.name} is a {field.glsl_type!r}",
                                      hint="a struct's fields are scalars, vectors or matrices")
        self._struct_layouts = {s.name: self._lay_out(s.fields) for s in structs}
        self._members = self._lay_out(self._fields)
        self._where = {name: self._scatters(placed) for name, placed in self._members.items()}
        self._plain = _plain_writers(self._members)
        last = max((p.offset + p.stride * p.count for p in self._members.values()), default=0)
        self.size = max(16, -(-last // 16) * 16)
        self.declaration = self._declaration()
        self.include = include
        if include is not None:
            register_generated_source(include, f"// Generated from the declaration of the {name} block "
                                      f"(demoengine/render/blocks.py and its users): {doc}\n#pragma once\n"
                                      + self.declaration)

    def sized(self, **limits) -> UniformBlock:
        """This block with its variable limits at ``limits`` (the rest at their defaults), as a program
        variant compiled with those defines sees it: for packing (cached; nothing registered)."""
        unknown = set(limits) - set(self._variable)
        if unknown:
            raise ConfigError(f"block {self.name} has no variable limit {sorted(unknown)[0]!r}",
                              hint="variable limits: " + (", ".join(self._variable) or "none"))
        key = tuple(sorted(limits.items()))
        block = self._sized.get(key)
        if block is None:
            block = self._sized[key] = UniformBlock(self.name, self._fields, structs=tuple(self.structs.values()),
                                                    limits={**self._fixed, **self._variable, **limits}, doc=self.doc)
        return block

    # -- layout ------------------------------------------------------------------------------
    def _present(self, field: Field) -> bool:
        return field.when is None or self.limits.get(field.when, 0) > 0

    def _count(self, field: Field) -> int:
        if field.count is None:
            return 1
        count = self.limits.get(field.count, field.count) if isinstance(field.count, str) else field.count
        if not isinstance(count, int) or count < 1:
            raise ConfigError(f"block {self.name}: {field.name}'s length {field.count!r} is not a known limit")
        return count

    def _measure(self, glsl_type: str) -> tuple[int, int]:
        """(alignment, size) of one value of a type, structs included (rounded up to 16)."""
        if glsl_type in _TYPES:
            align, size = _TYPES[glsl_type][:2]
            return align, size
        if glsl_type not in self._struct_layouts:
            raise ConfigError(f"block {self.name}: no type {glsl_type!r}")
        layout = self._struct_layouts[glsl_type]
        end = max(p.offset + p.stride * p.count for p in layout.values())
        return 16, -(-end // 16) * 16

    def _lay_out(self, fields: tuple[Field, ...]) -> dict[str, _Placed]:
        placed, offset = {}, 0
        for field in fields:
            if not self._present(field):
                continue
            align, size = self._measure(field.glsl_type)
            count = self._count(field)
            if field.count is not None:  # an array's elements are each rounded up to a vec4
                align, size = 16, -(-size // 16) * 16
            offset = -(-offset // align) * align
            placed[field.name] = _Placed(offset, size, count, field)
            offset += size * count
        return placed

    def offset(self, name: str) -> int:
        """The byte offset of member ``name``."""
        return self._members[name].offset

    @property
    def member_names(self) -> tuple[str, ...]:
        """The members, in declaration order (those present at this block's limits)."""
        return tuple(self._members)

    def struct_size(self, name: str) -> int:
        """Bytes of one value of struct ``name`` (rounded up to 16, as in an array), at this block's limits."""
        return self._measure(name)[1]

    def struct_offset(self, name: str, field: str) -> int:
        """The byte offset of ``field`` inside struct ``name``, at this block's limits."""
        return self._struct_layouts[name][field].offset

    # -- packing ----------------------------------------------------------------------------
    def _leaf_words(self, placed: _Placed, base: int = 0) -> np.ndarray:
        """The 4-byte words of every element of a scalar, vector or matrix member: (count, columns, rows)."""
        _, _, columns, rows, _ = _TYPES[placed.field.glsl_type]
        element = base + placed.offset + np.arange(placed.count)[:, None, None] * placed.stride
        return (element + 16 * np.arange(columns)[None, :, None] + 4 * np.arange(rows)[None, None, :]) // 4

    def _scatters(self, placed: _Placed):
        """Where pack writes a member: its words, or for an array of structs a table of each field's."""
        if placed.field.glsl_type not in self.structs:
            return self._leaf_words(placed)
        starts = placed.offset + np.arange(placed.count) * placed.stride
        return {name: np.concatenate([self._leaf_words(inner, start) for start in starts])
                for name, inner in self._struct_layouts[placed.field.glsl_type].items()}

    def pack(self, **values) -> bytes:
        """The block's bytes: each given member written where std140 puts it (matrices as they are
        written in maths, rows first; arrays of structs as one array per field), the rest zero."""
        return self.packer(tuple(values))(values.values())

    def packer(self, names) -> Callable[[Iterable], bytes]:
        """``pack`` for members ``names`` whose values come in that order: what a frame repacks every
        time (a surface's parameter block), its members looked up once, not by name each time."""
        for name in names:
            if name not in self._members:
                raise ConfigError(f"block {self.name} has no member {name!r}",
                                  hint="members: " + ", ".join(self._members))
        writers = [(name, self._plain.get(name)) for name in names]

        def pack(values) -> bytes:
            data = bytearray(self.size)
            words = None
            for (name, plain), value in zip(writers, values):
                if plain is not None and _write_plain(data, plain, value):
                    continue
                if words is None:
                    words = np.frombuffer(data, np.float32)
                self._write(words, name, value)
            return bytes(data)
        return pack

    def _write(self, words: np.ndarray, name: str, value) -> None:
        """Write member ``name`` through NumPy's conversion (arrays, structs, any other form)."""
        placed, where = self._members[name], self._where[name]
        if isinstance(where, dict):
            declared = self.structs[placed.field.glsl_type]
            unknown = set(value) - set(where)
            if unknown:
                raise ConfigError(f"block {self.name}: {declared.name} has no field {sorted(unknown)[0]!r}")
            for field in declared.fields:
                if field.name in value:
                    self._scatter(words, where[field.name], field.glsl_type, value[field.name], name)
        else:
            self._scatter(words, where, placed.field.glsl_type, value, name)

    def _scatter(self, words: np.ndarray, where: np.ndarray, glsl_type: str, value, name: str) -> None:
        _, _, columns, rows, kind = _TYPES[glsl_type]
        array = np.asarray(value, dtype=np.int32 if kind == "i" else np.float32).reshape(-1, rows, columns)
        if len(array) > len(where):
            raise ConfigError(f"block {self.name}: {len(array)} values for {len(where)} {name}")
        target = words.view(np.int32) if kind == "i" else words
        target[where[:len(array)]] = array.transpose(0, 2, 1)  # a matrix's columns, each in its vec4

    # -- GLSL --------------------------------------------------------------------------------
    def _declaration(self) -> str:
        lines = [f"#ifndef {name}\n#define {name} {value}\n#endif" for name, value in self._variable.items()]
        lines += [f"#define {name} {value}" for name, value in self._fixed.items()]
        for declared in self.structs.values():
            lines.append(f"struct {declared.name} {{")
            lines += [self._member(f) for f in declared.fields]
            lines.append("};")
        lines.append(f"layout(std140) uniform {self.name} {{")
        lines += [self._member(f) for f in self._fields]
        lines.append("};")
        return "\n".join(lines) + "\n"

    @staticmethod
    def _member(field: Field) -> str:
        array = f"[{field.count}]" if field.count is not None else ""
        note = f"  // {field.doc}" if field.doc else ""
        line = f"    {field.glsl_type} {field.name}{array};{note}"
        return line if field.when is None else f"#if {field.when} > 0\n{line}\n#endif"


def _plain_writers(members: dict) -> dict[str, tuple[struct.Struct, int, tuple | None]]:
    """The single scalar, vector and matrix members' struct formats, offsets and (matrices) shapes:
    written by struct where their values are plain numbers, sequences or arrays of their shape (most of
    a frame's values; NumPy's path costs microseconds a member). A matrix is its columns, each in a vec4."""
    writers = {}
    for name, placed in members.items():
        kind = _TYPES.get(placed.field.glsl_type)
        if placed.count != 1 or kind is None:
            continue
        _, _, columns, rows, code = kind
        column = code * rows + ("4x" if columns > 1 and rows == 3 else "")
        writers[name] = (struct.Struct("<" + column * columns), placed.offset, (rows, columns) if columns > 1 else None)
    return writers


def _write_plain(data: bytearray, writer: tuple, value) -> bool:
    """Write a scalar (a number), a vector (a flat sequence of its length) or a matrix (an array of its
    shape, rows first) where ``writer`` says; False for any other value (an array of other dimensions,
    a float for an int), which NumPy converts."""
    packer, offset, shape = writer
    try:
        if shape is not None:
            if not (isinstance(value, np.ndarray) and value.shape == shape):
                return False
            packer.pack_into(data, offset, *value.T.flat)
        elif packer.size == 4:
            if not isinstance(value, (int, float, np.generic)):
                return False
            packer.pack_into(data, offset, value)
        else:
            if not isinstance(value, (tuple, list)) and not (isinstance(value, np.ndarray) and value.ndim == 1):
                return False
            packer.pack_into(data, offset, *value)
    except (struct.error, TypeError, OverflowError):
        return False
    return True


def pack_aligned(blocks, alignment: int) -> tuple[np.ndarray, bytes]:
    """Blocks laid end to end, each starting at a multiple of ``alignment`` (the device's uniform buffer
    offset alignment), with a whole ``alignment`` of padding after the last: (their byte offsets, the bytes)."""
    offsets, chunks, position = [], [], 0
    for block in blocks:
        offsets.append(position)
        chunks.append(block + bytes(-len(block) % alignment))
        position += len(chunks[-1])
    return np.asarray(offsets, dtype=np.int64), b"".join(chunks) + bytes(alignment)
