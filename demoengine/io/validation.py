"""Checking a scene file without stopping at the first problem: the reader's
validation pass run in collecting mode, plus what only matters to someone
checking a file (data nothing refers to). ``demoengine validate FILE``
prints the report.

    report = validate("model.glb")
    if not report.valid:
        for problem in report.errors:
            print(problem.pointer, problem.what)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AssetError
from .extensions import AssetWarning
from .container import open_container
from .gltf_read import Reader
from .options import LoadOptions

#: Arrays whose unreferenced items are reported (scenes are chosen, not referenced).
_REFERENCED = ("buffers", "bufferViews", "accessors", "images", "samplers", "textures", "materials", "meshes",
               "cameras", "skins", "nodes", "lights")


@dataclass(frozen=True)
class Problem:
    """One finding: ``severity`` "error" (the file is refused) or "warning"
    (it loads), the JSON pointer (empty for the file as a whole), what is
    wrong and what to do."""

    severity: str
    pointer: str
    what: str
    hint: str | None = None

    def as_dict(self) -> dict:
        """The problem as JSON-ready values."""
        return {"severity": self.severity, "pointer": self.pointer, "message": self.what, "hint": self.hint}


@dataclass
class Report:
    """Every problem found in one file."""

    file: str
    problems: list[Problem] = field(default_factory=list)

    @property
    def errors(self) -> list[Problem]:
        """The problems that make loading fail."""
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        """The problems the loader reads past."""
        return [p for p in self.problems if p.severity == "warning"]

    @property
    def valid(self) -> bool:
        """Whether the file loads."""
        return not self.errors

    def error(self, exc: AssetError) -> None:
        """Record an error (once: a problem met from two places is one problem)."""
        self._add(Problem("error", exc.pointer or "", exc.what, exc.hint))

    def warning(self, pointer: str, what: str) -> None:
        """Record a warning."""
        self._add(Problem("warning", pointer, what))

    def _add(self, problem: Problem) -> None:
        if problem not in self.problems:
            self.problems.append(problem)

    def as_dict(self) -> dict:
        """The report as one JSON-ready object."""
        return {"file": self.file, "valid": self.valid, "errors": [p.as_dict() for p in self.errors],
                "warnings": [p.as_dict() for p in self.warnings]}

    def lines(self) -> list[str]:
        """The report as text, one problem per line (hints indented below)."""
        lines = [f"{self.file}: {len(self.errors)} errors, {len(self.warnings)} warnings"]
        for p in self.errors + self.warnings:
            lines.append(f"{p.severity:<7}  {p.pointer or '(file)'}: {p.what}")
            if p.hint:
                lines.append(f"         hint: {p.hint}")
        return lines


def validate(source: str | Path | bytes, options: LoadOptions = LoadOptions()) -> Report:
    """Check a .gltf or .glb file (a path, or its bytes) completely and report
    every problem; never raises for a bad file."""
    report = Report("<bytes>" if isinstance(source, (bytes, bytearray)) else str(source))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AssetWarning)
        try:
            reader = Reader(open_container(source, options), options, report)
            reader.asset()
        except AssetError as exc:  # the container itself: nothing past it can be read
            report.error(exc)
            reader = None
    for warning in caught:
        if isinstance(warning.message, AssetWarning):
            text = str(warning.message)
            pointer = warning.message.pointer or ""
            prefix = f"{report.file} {pointer}: " if pointer else f"{report.file}: "
            report.warning(pointer, text[len(prefix):] if text.startswith(prefix) else text)
    if reader is not None:
        _report_unused(reader, report)
    return report


def _report_unused(reader: Reader, report: Report) -> None:
    """Objects nothing refers to: loaded and checked, but never shown."""
    doc = reader.doc
    for name in _REFERENCED:
        count = len(reader.checked[name])
        if name == "nodes" and not doc.json.get("scenes"):
            continue  # without scenes, the loader shows the root nodes
        unused = sorted(set(range(count)) - doc.used.get(name, set()))
        if unused:
            listed = ", ".join(map(str, unused[:10])) + (", ..." if len(unused) > 10 else "")
            pointer = "/extensions/KHR_lights_punctual/lights" if name == "lights" else f"/{name}"
            report.warning(pointer, f"{len(unused)} of {count} {name} are not used by anything ({listed})")
