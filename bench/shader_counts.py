"""Instruction and texture counts of fragment programs: from the compiled
program where the driver reports it (Mesa prints each linked stage's NIR
under MESA_GLSL=dump, so a child process compiles the sources with that
set and the counts are read from its fragment stage), else counted from the
expanded GLSL source. Static counts, as the seed's are: every instruction
once, whichever branch a pixel takes.

    python bench/shader_counts.py < sources.json   (the child: compiles, the driver prints)
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

#: NIR texture instructions that sample or fetch (not size or level queries).
NIR_FETCHES = {"tex", "txb", "txl", "txd", "txf", "txf_ms", "tg4"}
#: NIR instructions that move or name values rather than compute them.
NIR_BOOKKEEPING = {"load_const", "undefined", "phi", "intrinsic", "vec2", "vec3", "vec4", "mov"}
NIR_INSTRUCTION = re.compile(r"^\s*(?:vec\d+|\w+) \d+ ssa_\d+ = (?:\(\w+\))?(\w+)")
MARKER = "=== demoengine program "


def driver_counts(programs: dict[str, dict[str, str]]) -> dict[str, dict[str, int]] | None:
    """Per label, the fragment stage's ``alu`` and ``texture`` instruction counts as the driver
    compiled it, for ``programs`` ({label: {stage: GLSL text}}); None where the driver prints nothing."""
    env = dict(os.environ, MESA_GLSL="dump", MESA_SHADER_CACHE_DISABLE="true")
    child = subprocess.run([sys.executable, __file__], input=json.dumps(programs), env=env, capture_output=True,
                           text=True, timeout=600)
    if child.returncode != 0:
        raise RuntimeError(f"compiling the programs for their counts failed:\n{child.stderr[-2000:]}")
    counts = {}
    for part in child.stderr.split(MARKER)[1:]:
        label, _, dump = part.partition("\n")
        fragment = dump.rsplit("shader: MESA_SHADER_FRAGMENT", 1)
        if len(fragment) == 2:
            counts[label.strip()] = nir_counts(fragment[1])
    return counts if len(counts) == len(programs) else None


def nir_counts(nir: str) -> dict[str, int]:
    """ALU and texture instructions in one stage's printed NIR."""
    alu = texture = 0
    for line in nir.splitlines():
        match = NIR_INSTRUCTION.match(line)
        if match is None or match.group(1).startswith("deref") or match.group(1) in NIR_BOOKKEEPING:
            continue
        if match.group(1) in NIR_FETCHES:
            texture += 1
        elif not match.group(1).startswith("tx"):
            alu += 1
    return {"alu": alu, "texture": texture}


def source_counts(text: str) -> dict[str, int]:
    """Arithmetic (operators and built-in calls) and texture reads in expanded GLSL, comments and
    preprocessor lines left out: a rough stand-in where the driver reports nothing."""
    code = "\n".join(line.split("//")[0] for line in text.splitlines() if not line.strip().startswith("#"))
    reads = len(re.findall(r"\b(texture|textureLod|texelFetch|textureGrad)\s*\(", code))
    arithmetic = len(re.findall(r"(?<![+\-*/=<>!])[+\-*/](?![+\-*/=])", code)) + len(re.findall(
        r"\b(mix|clamp|pow|exp2|log2|exp|dot|cross|normalize|max|min|sqrt|inversesqrt|length|reflect|smoothstep)\s*\(",
        code))
    return {"alu": arithmetic, "texture": reads}


def _compile_each() -> None:
    """The child: compile each program from standard input, a marker before each on standard error."""
    import moderngl

    programs = json.load(sys.stdin)
    context = moderngl.create_standalone_context(backend="egl", require=410)
    for label, stages in programs.items():
        sys.stderr.write(f"{MARKER}{label}\n")
        sys.stderr.flush()
        context.program(vertex_shader=stages["vertex"], fragment_shader=stages["fragment"]).release()
        context.finish()
        sys.stderr.flush()


if __name__ == "__main__":
    _compile_each()
