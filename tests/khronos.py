"""The Khronos glTF validator (npm's gltf-validator, which `make test` installs into
.venv/gltf-validator), run over files the tests write."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VALIDATOR = ROOT / ".venv" / "gltf-validator"


def khronos_reports(files) -> list[dict]:
    """One report a file: {file, errors, warnings, messages (the first 20 errors and warnings)}."""
    assert (VALIDATOR / "node_modules" / "gltf-validator").exists(), \
        "make test installs the validator into .venv/gltf-validator"
    script = Path(__file__).with_name("validate_gltf.js")
    result = subprocess.run(["node", str(script), *map(str, files)], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "NODE_PATH": str(VALIDATOR / "node_modules")})
    assert result.returncode == 0, result.stdout + result.stderr
    return json.loads(result.stdout)


def assert_khronos_clean(files) -> None:
    """Every file has no error and no warning by the Khronos validator."""
    for report in khronos_reports(files):
        assert report["errors"] == 0 and report["warnings"] == 0, report
