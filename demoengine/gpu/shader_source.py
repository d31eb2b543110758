"""GLSL sources: finding files, ``#include``, ``#define`` permutations, and
mapping compiler messages back to the file and line they came from.

This module is plain Python (no GL context): a stage is expanded into one
string whose every file boundary carries a ``#line <line> <file-number>``
directive, so the driver's messages name a file number and a line inside
that file, which :func:`parse_compiler_log` turns back into paths.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

from ..errors import ConfigError, ShaderError

#: Prepended to a stage file that does not start with its own ``#version``.
DEFAULT_VERSION = "#version 410 core"

PACKAGE_SHADERS = Path(__file__).resolve().parent.parent / "shaders"

_INCLUDE = re.compile(r'^\s*#\s*include\s+(?:"([^"]*)"|<([^>]*)>)\s*(?://.*)?$')
_VERSION = re.compile(r"^\s*#\s*version\b")
_PRAGMA_ONCE = re.compile(r"^\s*#\s*pragma\s+once\s*(?://.*)?$")
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Diagnostic:
    """One compiler message, located in the original source file."""

    file: str
    line: int
    severity: str
    message: str
    text: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.severity}: {self.message}\n    {self.line} | {self.text}"


@dataclass(frozen=True)
class ExpandedSource:
    """A stage's text after preprocessing, with the files it was made from.

    ``files[k]`` is the display path of source-string number ``k`` and
    ``file_lines[k]`` its lines, kept so that an error can quote the line.
    """

    text: str
    files: tuple[str, ...]
    file_lines: tuple[tuple[str, ...], ...]

    def locate(self, file_number: int, line: int) -> tuple[str, int, str]:
        """Return (path, line, line text) for a driver's (file number, line)."""
        if 0 <= file_number < len(self.files):
            lines = self.file_lines[file_number]
            text = lines[line - 1].strip() if 1 <= line <= len(lines) else ""
            return self.files[file_number], line, text
        return f"<source {file_number}>", line, ""


def normalize_defines(defines: Mapping[str, object] | None) -> tuple[tuple[str, str], ...]:
    """Turn a permutation dict into a sorted, hashable tuple of (name, text).

    ``True`` becomes ``1``; ``False`` and ``None`` leave the name undefined, so
    ``#ifdef`` tests read naturally; numbers and strings are written as given.
    """
    if not defines:
        return ()
    result = []
    for name, value in defines.items():
        if not isinstance(name, str) or not _IDENTIFIER.match(name):
            raise ConfigError(f"#define name {name!r} is not a GLSL identifier",
                              hint="use letters, digits and underscores, not starting with a digit")
        if value is None or value is False:
            continue
        if value is True:
            text = "1"
        elif isinstance(value, (int, float, str)):
            text = str(value)
        else:
            raise ConfigError(f"#define {name} has a value of type {type(value).__name__}",
                              hint="give a bool, a number or a string")
        if "\n" in text or "\r" in text:
            raise ConfigError(f"#define {name} value contains a line break")
        result.append((name, text))
    return tuple(sorted(result))


class ShaderLibrary:
    """Finds ``.glsl`` files in user folders and in the package's shaders.

    Folders added later are searched first, then the package's own
    ``demoengine/shaders``. An ``#include "x.glsl"`` is looked up next to the
    including file first. Sources can also be registered from strings under a
    virtual name, for generated code.
    """

    def __init__(self, paths: Iterable[str | Path] = (), *, include_package: bool = True):
        self._paths: list[Path] = []
        self._package = PACKAGE_SHADERS if include_package else None
        self._virtual: dict[str, str] = {}
        self._file_cache: dict[Path, tuple[int, int, str]] = {}
        for path in paths:
            self.add_path(path)

    @property
    def search_paths(self) -> tuple[Path, ...]:
        """Folders searched, in order."""
        package = (self._package,) if self._package else ()
        return tuple(reversed(self._paths)) + package

    def add_path(self, path: str | Path) -> None:
        """Search ``path`` (a folder) before every folder added earlier."""
        folder = Path(path).resolve()
        if not folder.is_dir():
            raise ShaderError(f"shader folder {folder} does not exist",
                              hint="pass an existing folder of .glsl files")
        self._paths.append(folder)

    def add_source(self, name: str, text: str) -> None:
        """Register ``text`` under the virtual file name ``name``."""
        self._virtual[name] = text

    def expand(self, name: str | Path, defines: Mapping[str, object] | None = None) -> ExpandedSource:
        """Preprocess the stage file ``name`` with the given permutation defines."""
        return _Expander(self, normalize_defines(defines)).run(name)

    # -- lookup ---------------------------------------------------------------
    def _resolve(self, name: str, relative_to: str | None) -> str | None:
        """Return the key of the file ``name``: a virtual name or a resolved path."""
        if name in self._virtual:
            return name
        candidate = Path(name)
        if candidate.is_absolute():
            return str(candidate) if candidate.is_file() else None
        folders = []
        if relative_to is not None and relative_to not in self._virtual:
            folders.append(Path(relative_to).parent)
        folders.extend(self.search_paths)
        for folder in folders:
            path = folder / candidate
            if path.is_file():
                return str(path.resolve())
        return None

    def changed_files(self, keys) -> set[str]:
        """Of the files ``keys`` (as ExpandedSource.files names them), those edited or removed on disk since
        this library read them (virtual sources are never changed)."""
        changed = set()
        for key in keys:
            cached = None if key in self._virtual else self._file_cache.get(Path(key))
            if cached is None:
                continue
            try:
                stat = Path(key).stat()
            except OSError:
                changed.add(key)
                continue
            if (stat.st_mtime_ns, stat.st_size) != cached[:2]:
                changed.add(key)
        return changed

    def _read(self, key: str) -> str:
        if key in self._virtual:
            return self._virtual[key]
        path = Path(key)
        stat = path.stat()
        cached = self._file_cache.get(path)
        if cached and cached[0] == stat.st_mtime_ns and cached[1] == stat.st_size:
            return cached[2]
        text = path.read_text(encoding="utf-8")
        self._file_cache[path] = (stat.st_mtime_ns, stat.st_size, text)
        return text


def _code_starts(lines: list[str]) -> list[bool]:
    """For each line, whether it begins outside a ``/* */`` comment, so that a
    directive inside a block comment is left alone."""
    starts = []
    in_comment = False
    for line in lines:
        starts.append(not in_comment)
        i = 0
        while i < len(line):
            if in_comment:
                end = line.find("*/", i)
                if end < 0:
                    break
                in_comment, i = False, end + 2
            else:
                line_comment = line.find("//", i)
                block = line.find("/*", i)
                if block < 0 or (0 <= line_comment < block):
                    break
                in_comment, i = True, block + 2
    return starts


class _Expander:
    """One stage's expansion: the output lines and the table of files."""

    def __init__(self, library: ShaderLibrary, defines: tuple[tuple[str, str], ...]):
        self.library = library
        self.defines = defines
        self.files: list[str] = []
        self.file_lines: list[tuple[str, ...]] = []
        self.once: set[str] = set()
        self.out: list[str] = []

    def run(self, name: str | Path) -> ExpandedSource:
        key = self.library._resolve(str(name), None)
        if key is None:
            raise ShaderError(f'cannot find shader file "{name}"',
                              hint="searched: " + ", ".join(map(str, self.library.search_paths)))
        lines = self.library._read(key).splitlines()
        version = DEFAULT_VERSION
        starts = _code_starts(lines)
        for i, line in enumerate(lines):
            if starts[i] and _VERSION.match(line):
                version = line.strip()
                lines = lines[:i] + [""] + lines[i + 1:]
                break
        self.out.append(version)
        self.out.extend(f"#define {k} {v}" for k, v in self.defines)
        self._emit(key, lines, stack=())
        return ExpandedSource("\n".join(self.out) + "\n", tuple(self.files), tuple(self.file_lines))

    def _emit(self, key: str, lines: list[str], stack: tuple[tuple[str, int], ...]) -> None:
        number = len(self.files)
        self.files.append(key)
        self.file_lines.append(tuple(lines))
        self.out.append(f"#line 1 {number}")
        starts = _code_starts(lines)
        for line_no, line in enumerate(lines, start=1):
            directive = starts[line_no - 1]
            include = _INCLUDE.match(line) if directive else None
            if include:
                self._include(include.group(1) or include.group(2), key, line_no, stack)
                self.out.append(f"#line {line_no + 1} {number}")
            elif directive and _PRAGMA_ONCE.match(line):
                self.once.add(key)
                self.out.append("")
            elif directive and _VERSION.match(line):
                raise ShaderError("#version may only appear in a stage's main file",
                                  where=f"{key}:{line_no}",
                                  hint="remove it from the included file")
            else:
                self.out.append(line)

    def _include(self, name: str, parent: str, line_no: int, stack) -> None:
        where = f"{parent}:{line_no}"
        child = self.library._resolve(name, parent)
        if child is None:
            raise ShaderError(f'cannot find included file "{name}"', where=where,
                              hint="searched next to the including file, then: "
                              + ", ".join(map(str, self.library.search_paths)))
        chain = [key for key, _ in stack] + [parent]
        if child in chain:
            cycle = " -> ".join(Path(k).name for k in chain[chain.index(child):] + [child])
            raise ShaderError(f"include cycle: {cycle}", where=where,
                              hint="break the cycle, or guard the shared file with #pragma once")
        if child in self.once:
            return
        self._emit(child, self.library._read(child).splitlines(), stack + ((parent, line_no),))


# Driver message formats: Mesa "0:12(5): error: ...", NVIDIA "0(12) : error C0000: ...",
# AMD, Intel on Windows and Apple "ERROR: 0:12: ...".
_LOG_FORMATS = (
    re.compile(r"^\s*(?P<file>\d+):(?P<line>\d+)\(\d+\):\s*(?P<sev>error|warning)\s*:?\s*(?P<msg>.*)$", re.I),
    re.compile(r"^\s*(?P<file>\d+)\((?P<line>\d+)\)\s*:\s*(?P<sev>error|warning)\s*(?:[A-Z]\d+\s*)?:?\s*(?P<msg>.*)$", re.I),
    re.compile(r"^\s*(?P<sev>error|warning)\s*:\s*(?P<file>\d+):(?P<line>\d+):\s*(?P<msg>.*)$", re.I),
)


def parse_compiler_log(log: str, source: ExpandedSource) -> list[Diagnostic]:
    """Map each message of a driver's compile log back to its original file and line.

    Lines of the log in no known format are kept as diagnostics without a
    location, so nothing the driver said is lost.
    """
    diagnostics = []
    for raw in log.splitlines():
        if not raw.strip():
            continue
        for pattern in _LOG_FORMATS:
            match = pattern.match(raw)
            if match:
                path, line, text = source.locate(int(match["file"]), int(match["line"]))
                diagnostics.append(Diagnostic(path, line, match["sev"].lower(), match["msg"].strip(), text))
                break
        else:
            diagnostics.append(Diagnostic("<driver>", 0, "note", raw.strip(), ""))
    return diagnostics
