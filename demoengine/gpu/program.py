"""Programs: GLSL stages compiled and linked, their parameters reflected and
set by name with type and shape checks, and the cache that builds each
(stages, defines) permutation once.
"""

from __future__ import annotations

import struct
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import moderngl
import numpy as np

from ..errors import ParameterError, ShaderError
from .device import Device
from .gltypes import GLType, gl_type
from .shader_source import Diagnostic, ExpandedSource, ShaderLibrary, normalize_defines, parse_compiler_log

#: Stage names in pipeline order, and moderngl's keyword for each.
STAGES = ("vertex", "tess_control", "tess_evaluation", "geometry", "fragment")
_MODERNGL_STAGE = {s: f"{s}_shader" for s in (*STAGES, "compute")}


@dataclass(frozen=True)
class UniformInfo:
    """A uniform the linked program uses: its type, the active array length
    (the driver drops trailing elements the shader never reads) and location."""

    name: str
    type: GLType
    array_length: int
    location: int


@dataclass(frozen=True)
class AttributeInfo:
    """A vertex attribute the program reads."""

    name: str
    type: GLType
    location: int


@dataclass(frozen=True)
class UniformBlockInfo:
    """A uniform block: its size in bytes and the binding point it reads from."""

    name: str
    size: int
    binding: int


_PACK_CODE = {"float": "f", "int": "i", "uint": "I", "bool": "i", "double": "d"}
_NUMPY_DTYPE = {"float": np.float32, "int": np.int32, "uint": np.uint32, "bool": np.int32,
                "double": np.float64}
_ACCEPTED_KINDS = {"float": "fiub", "double": "fiub", "int": "iub", "uint": "iub", "bool": "iub"}


class _UniformWriter:
    """Writes one uniform: a struct fast path for scalars and small vectors,
    NumPy for matrices and arrays; every path checks type and shape."""

    __slots__ = ("info", "program", "_uniform", "_struct", "_components", "_simple")

    def __init__(self, program: "Program", info: UniformInfo, uniform):
        self.info = info
        self.program = program
        self._uniform = uniform
        kind = info.type.kind
        self._components = info.type.components
        self._simple = info.array_length == 1 and not info.type.is_matrix
        self._struct = struct.Struct("=" + _PACK_CODE[kind] * self._components)

    def __call__(self, value) -> None:
        if self._simple and not isinstance(value, np.ndarray):
            self._uniform.write(self._pack_simple(value))
        else:
            self._uniform.write(self._pack_array(value))

    def _pack_simple(self, value) -> bytes:
        try:
            if self._components == 1:
                if isinstance(value, (list, tuple)):
                    raise self._error(f"a sequence of {len(value)}")
                return self._struct.pack(value)
            if not isinstance(value, (list, tuple)) or len(value) != self._components:
                what = f"a sequence of {len(value)}" if isinstance(value, (list, tuple)) else type(value).__name__
                raise self._error(what)
            return self._struct.pack(*value)
        except struct.error:
            raise self._error(repr(value)) from None

    def _pack_array(self, value) -> bytes:
        info = self.info
        array = np.asarray(value)
        if array.dtype.kind not in _ACCEPTED_KINDS[info.type.kind]:
            raise self._error(f"an array of {array.dtype}")
        shape = info.type.shape
        if array.shape == shape and info.array_length == 1:
            elements = array[None]
        elif array.shape[1:] == shape and array.ndim == len(shape) + 1:
            elements = array
        else:
            raise self._error(f"an array of shape {array.shape}")
        if len(elements) < info.array_length:
            raise self._error(f"{len(elements)} elements where the program reads {info.array_length}")
        elements = elements[:info.array_length]
        if info.type.is_matrix:
            elements = elements.swapaxes(-1, -2)
        return np.ascontiguousarray(elements, dtype=_NUMPY_DTYPE[info.type.kind]).tobytes()

    def _error(self, got: str) -> ParameterError:
        info = self.info
        element = f"{info.type.glsl}" + (f"[{info.array_length}]" if info.array_length > 1 else "")
        shape = info.type.shape
        expected = (f"shape {shape}" if shape else "a scalar") + \
                   (f", or ({info.array_length}, {', '.join(map(str, shape))})" if info.array_length > 1 else "")
        return ParameterError(f"parameter {info.name!r} is a {element}; got {got}",
                              where=f"program {self.program.label!r}",
                              hint=f"give {info.type.kind} values of {expected}")


def _split_driver_message(message: str) -> tuple[str, str | None, str]:
    """moderngl reports "GLSL Compiler failed\\n\\n<stage>_shader\\n====\\n<log>";
    return (failure kind, stage or None for link errors, log)."""
    kind = "link" if "Linker" in message.split("\n", 1)[0] else "compile"
    stage = None
    for name, keyword in _MODERNGL_STAGE.items():
        if f"\n{keyword}\n" in message:
            stage = name
            break
    parts = message.split("\n")
    log_start = next((i + 1 for i, line in enumerate(parts) if line.startswith("===")), 1)
    return kind, stage, "\n".join(parts[log_start:])


def _describe_failure(message: str, sources: Mapping[str, ExpandedSource], label: str) -> ShaderError:
    kind, stage, log = _split_driver_message(message)
    if stage is not None:
        diagnostics = parse_compiler_log(log, sources[stage])
    else:
        diagnostics = [Diagnostic("<link>", 0, "error", line.strip(), "")
                       for line in log.splitlines() if line.strip()]
    located = [d for d in diagnostics if d.line > 0]
    errors = [d for d in located if d.severity == "error"] or located
    context = f"{stage} stage of program {label!r}" if stage else f"linking program {label!r}"
    if errors:
        first = errors[0]
        lines = [f"{first.severity}: {first.message} ({context})", f"    {first.line} | {first.text}"]
        lines += [f"  also {d.file}:{d.line}: {d.severity}: {d.message}" for d in errors[1:]]
        return ShaderError("\n".join(lines), where=f"{first.file}:{first.line}",
                           diagnostics=tuple(errors))
    detail = "; ".join(d.message for d in diagnostics) or message.strip()
    hint = ("check that each stage's outputs match the next stage's inputs in name and type"
            if kind == "link" else None)
    return ShaderError(f"{kind} failed ({context}): {detail}", hint=hint, diagnostics=tuple(diagnostics))


class Program:
    """A linked GPU program with its parameters reflected.

    ``set(name, value)`` checks the value against the uniform's GLSL type and
    shape; ``bind_texture`` puts a texture on the unit the program assigned to
    a sampler uniform; ``bind_block`` binds a buffer to a uniform block (every
    program shares one binding point per block name, so per-frame data is
    bound once for all of them).
    """

    def __init__(self, device: Device, sources: Mapping[str, ExpandedSource], *, label: str = ""):
        unknown = set(sources) - set(STAGES)
        if unknown or "vertex" not in sources:
            raise ShaderError(f"a program needs a vertex stage and only the stages {STAGES}; got {sorted(sources)}")
        self.device = device
        self.label = label
        self.sources = dict(sources)
        #: How many times the program was rebuilt from edited sources (``rebuild``).
        self.generation = 0
        self._vertex_arrays: weakref.WeakSet = weakref.WeakSet()  # rebound to the new code by rebuild
        self._program = self._compile(self.sources)
        self.uniforms: dict[str, UniformInfo] = {}
        self.attributes: dict[str, AttributeInfo] = {}
        self.uniform_blocks: dict[str, UniformBlockInfo] = {}
        self._writers: dict[str, _UniformWriter] = {}
        self._texture_units: dict[str, int] = {}
        self._reflect()

    def _compile(self, sources: Mapping[str, ExpandedSource]):
        try:
            return self.device.gl.program(**{_MODERNGL_STAGE[stage]: src.text for stage, src in sources.items()})
        except moderngl.Error as exc:
            raise _describe_failure(str(exc), dict(sources), self.label) from None

    def rebuild(self, sources: Mapping[str, ExpandedSource]) -> None:
        """Compile ``sources`` in place of the program's own (a shader file was edited): on success this
        same object, and every vertex array made on it, draws the new code, the uniforms both versions
        declare alike keeping their values; on failure ShaderError, and the program draws as it did."""
        if set(sources) != set(self.sources):
            raise ShaderError(f"program {self.label!r} has the stages {sorted(self.sources)}, not {sorted(sources)}")
        new = self._compile(sources)
        old = self._program
        kept = {name: (member.gl_type, member.array_length, member.read()) for name in old
                if isinstance(member := old[name], moderngl.Uniform) and gl_type(member.gl_type).kind != "sampler"}
        self._program, self.sources = new, dict(sources)
        for table in (self.uniforms, self.attributes, self.uniform_blocks, self._writers, self._texture_units):
            table.clear()
        self._reflect()
        for name, (kind, length, data) in kept.items():
            member = new.get(name, None)
            if isinstance(member, moderngl.Uniform) and (member.gl_type, member.array_length) == (kind, length):
                member.write(data)
        old.release()
        self.generation += 1
        for vertex_array in list(self._vertex_arrays):
            vertex_array.bind()

    def files(self) -> set[str]:
        """Every file (and virtual source) the program's stages were made from."""
        return {name for source in self.sources.values() for name in source.files}

    def _reflect(self) -> None:
        next_unit = 0
        last_unit = self.device.capabilities.max_texture_units - 2  # the last unit is moderngl's own
        for name in sorted(self._program):
            member = self._program[name]
            if isinstance(member, moderngl.Uniform):
                info = UniformInfo(name, gl_type(member.gl_type), member.array_length, member.location)
                self.uniforms[name] = info
                if info.type.kind == "sampler":
                    units = list(range(next_unit, next_unit + info.array_length))
                    if units[-1] > last_unit:
                        raise ShaderError(f"program {self.label!r} uses more samplers than the device's "
                                          f"{last_unit + 1} texture units")
                    member.value = units[0] if len(units) == 1 else units
                    self._texture_units[name] = units[0]
                    next_unit += info.array_length
                elif info.type.kind != "opaque":
                    self._writers[name] = _UniformWriter(self, info, member)
            elif isinstance(member, moderngl.UniformBlock):
                binding = self.device.state.block_binding(name)
                member.binding = binding
                self.uniform_blocks[name] = UniformBlockInfo(name, member.size, binding)
            elif isinstance(member, moderngl.Attribute):
                self.attributes[name] = AttributeInfo(name, gl_type(member.gl_type), member.location)

    def has(self, name: str) -> bool:
        """Whether the program uses a uniform called ``name``."""
        return name in self.uniforms

    def set(self, name: str, value) -> None:
        """Set a uniform by name, checking its type and shape."""
        writer = self._writers.get(name)
        if writer is None:
            raise self._unknown(name)
        writer(value)

    def update(self, values: Mapping[str, object], *, skip_missing: bool = False) -> None:
        """Set several uniforms; with ``skip_missing`` names the program does not
        use are ignored (a permutation that compiled a feature out)."""
        writers = self._writers
        for name, value in values.items():
            writer = writers.get(name)
            if writer is not None:
                writer(value)
            elif not skip_missing:
                raise self._unknown(name)

    def bind_texture(self, name: str, texture, sampler=None, *, index: int = 0) -> None:
        """Bind ``texture`` (and optionally a :class:`Sampler`) for sampler uniform
        ``name``, or for element ``index`` of a sampler array."""
        unit = self._texture_units.get(name)
        if unit is None:
            raise self._unknown(name, samplers=True)
        if index:
            length = self.uniforms[name].array_length
            if not 0 <= index < length:
                raise ParameterError(f"sampler array {name!r} has {length} active elements, not {index + 1}",
                                     where=f"program {self.label!r}")
        self.device.state.bind_texture(unit + index, texture, sampler)

    def texture_unit(self, name: str) -> int:
        """The texture unit the program reads sampler uniform ``name`` from."""
        unit = self._texture_units.get(name)
        if unit is None:
            raise self._unknown(name, samplers=True)
        return unit

    def bind_block(self, name: str, buffer) -> None:
        """Bind a :class:`Buffer` to uniform block ``name``."""
        block = self.uniform_blocks.get(name)
        if block is None:
            raise ParameterError(f"program has no uniform block {name!r}", where=f"program {self.label!r}",
                                 hint="blocks: " + (", ".join(self.uniform_blocks) or "none"))
        buffer.bind_to_uniform_block(block.binding)

    def _unknown(self, name: str, samplers: bool = False) -> ParameterError:
        if name in self._texture_units and not samplers:
            return ParameterError(f"{name!r} is a sampler", where=f"program {self.label!r}",
                                  hint="bind a texture to it with bind_texture()")
        pool = self._texture_units if samplers else self._writers
        known = ", ".join(sorted(pool)) or "none"
        what = "sampler" if samplers else "parameter"
        return ParameterError(f"program has no active {what} {name!r}", where=f"program {self.label!r}",
                              hint=f"active {what}s: {known} (the compiler drops unused ones)")

    def release(self) -> None:
        """Free the GPU program."""
        self._program.release()


@dataclass(frozen=True)
class ProgramKey:
    """What makes a program distinct: its stage files and permutation defines."""

    stages: tuple[tuple[str, str], ...]
    defines: tuple[tuple[str, str], ...]

    @property
    def label(self) -> str:
        """A readable name: the fragment (or last) stage's file, then the defines."""
        name = Path(self.stages[-1][1]).name.removesuffix(".glsl")
        defines = ",".join(k if v == "1" else f"{k}={v}" for k, v in self.defines)
        return f"{name}[{defines}]" if defines else name


class ProgramCache:
    """Builds each (stage files, defines) permutation once per device; ``reload`` rebuilds those whose
    files were edited (``generation`` counts the reloads that rebuilt any, for holders of draws made
    on the old code)."""

    def __init__(self, device: Device, library: ShaderLibrary):
        self.device = device
        self.library = library
        self._programs: dict[ProgramKey, Program] = {}
        self.hits = 0
        self.misses = 0
        self.generation = 0

    def reload(self) -> list[ShaderError]:
        """Rebuild every program that a shader file edited on disk since it was read went into (the
        same Program objects, so whoever holds one keeps it); return the errors of those that no longer
        compile, file and line first, each of them still drawing as before. Compute programs, which
        bakes run once, are not reloaded."""
        programs = [(key, p) for key, p in self._programs.items() if isinstance(p, Program)]
        changed = self.library.changed_files(set().union(*(p.files() for _, p in programs)) if programs else set())
        errors, rebuilt = [], 0
        for key, program in programs:
            if program.files() & changed:
                try:
                    program.rebuild({stage: self.library.expand(name, dict(key.defines)) for stage, name in key.stages})
                    rebuilt += 1
                except ShaderError as exc:
                    errors.append(exc)
        if rebuilt:
            self.generation += 1
        return errors

    @staticmethod
    def key(*, defines: Mapping[str, object] | None = None, **stages: str | Path | None) -> ProgramKey:
        """The cache key for a permutation (stages given as keyword file names)."""
        named = tuple((s, str(stages[s])) for s in STAGES if stages.get(s) is not None)
        return ProgramKey(named, normalize_defines(defines))

    def get(self, *, vertex: str | Path, fragment: str | Path | None = None,
            geometry: str | Path | None = None, tess_control: str | Path | None = None,
            tess_evaluation: str | Path | None = None,
            defines: Mapping[str, object] | None = None) -> Program:
        """The program for these stage files and defines, compiled on first use."""
        key = self.key(vertex=vertex, fragment=fragment, geometry=geometry, tess_control=tess_control,
                       tess_evaluation=tess_evaluation, defines=defines)
        program = self._programs.get(key)
        if program is not None:
            self.hits += 1
            return program
        self.misses += 1
        defines_map = dict(key.defines)
        sources = {stage: self.library.expand(name, defines_map) for stage, name in key.stages}
        program = Program(self.device, sources, label=key.label)
        self._programs[key] = program
        return program

    def compute(self, file: str | Path, defines: Mapping[str, object] | None = None):
        """The :class:`~demoengine.gpu.compute.ComputeProgram` for a compute file and defines, compiled once."""
        from .compute import ComputeProgram
        key = ProgramKey((("compute", str(file)),), normalize_defines(defines))
        program = self._programs.get(key)
        if program is not None:
            self.hits += 1
            return program
        self.misses += 1
        program = self._programs[key] = ComputeProgram(self.device, str(file), dict(key.defines))
        return program

    def __len__(self) -> int:
        return len(self._programs)

    def clear(self) -> None:
        """Release every program (after shader files changed, or at shutdown)."""
        for program in self._programs.values():
            program.release()
        self._programs.clear()
