"""The layer picture of docs/architecture.md against the code: every import
of the package goes from a layer to one below it (or to its own line), and
the plain-data layers load without a GL library, in a fresh interpreter."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "demoengine"


def picture_layers() -> list[set[str]]:
    """The picture's lines, top to bottom, as the sets of top-level modules and packages each names in its
    first column (24 characters; a line starting with spaces continues the one above)."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text.split("```", 2)[1]
    layers = []
    for line in block.splitlines():
        if not line.strip() or line[0] == " ":
            continue
        names = {name.rstrip("/").removesuffix(".py") for name in re.split(r"[\s,]+", line[:24]) if name}
        layers.append(names)
    return layers


def imports_of(path: Path) -> set[str]:
    """The top-level modules and packages of demoengine that ``path`` imports (relative or absolute)."""
    parts = path.relative_to(PACKAGE).parts
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level == 0:
            if node.module and node.module.startswith("demoengine."):
                found.add(node.module.split(".")[1])
            continue
        base = list(parts[:-1])[:len(parts) - node.level]
        named = base + [m for m in (node.module or "").split(".") if m]
        found |= {named[0]} if named else {alias.name for alias in node.names}
    return {name.removesuffix(".py") for name in found}


def test_every_import_goes_down_the_picture():
    layers = picture_layers()
    level = {name: depth for depth, names in enumerate(layers) for name in names}
    modules = {p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in PACKAGE.glob("*")
               if (p.suffix == ".py" or p.is_dir()) and p.name not in ("__init__.py", "__main__.py", "__pycache__",
                                                                        "shaders")}
    assert modules == set(level), f"the picture and the package differ: {modules ^ set(level)}"
    wrong = []
    for path in PACKAGE.rglob("*.py"):
        own = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
        if own in ("__init__", "__main__"):
            continue
        for target in imports_of(path) - {own}:
            if level[target] < level[own]:
                wrong.append(f"{path.relative_to(ROOT)} imports {target} (above it)")
    assert not wrong, "\n".join(sorted(wrong))


def test_the_plain_data_layers_load_without_a_gl_library():
    code = ("import sys; import demoengine.scene, demoengine.io, demoengine.geometry, demoengine.params; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('moderngl', 'glcontext', 'OpenGL') "
            "or m.startswith(('demoengine.gpu', 'demoengine.render'))))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]", result.stdout


def test_no_function_of_the_renderer_is_over_sixty_lines():
    """The renderer's layer is kept in small pieces (issue 26's bar): a function that grows past 60
    lines is split where it does two things."""
    long = []
    for path in sorted((PACKAGE / "render").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno >= 60:
                long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} "
                            f"({node.end_lineno - node.lineno + 1} lines)")
    assert not long, "\n".join(long)
