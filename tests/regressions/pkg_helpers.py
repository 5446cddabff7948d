"""Shared by the issue-22 package regressions: build library packages once per test module and
run a snippet of ES module code with node against the real three.js of tests/browser."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

from conftest import missing

from shaderkit.commands import main

ROOT = Path(__file__).resolve().parents[2]
THREE = ROOT / "tests" / "browser" / "node_modules" / "three"


def build(out: Path, *effects: str, extra: tuple[str, ...] = ()) -> dict:
    """`shaderkit variants library/<effect>.py... --package threejs,webgpu -o out`; its --json summary."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["variants", *(str(ROOT / "library" / f"{e}.py") for e in effects), "--package",
                     "threejs,webgpu", "-o", str(out), "--no-cache", "--no-validate", "--json", *extra])
    assert code == 0, buf.getvalue()
    return json.loads(buf.getvalue())


def node_three(script: str, folder: Path) -> object:
    """Run `script` (an ES module printing one JSON line) in `folder` with the real three.js."""
    node = shutil.which("node")
    if node is None:
        missing("node is not on PATH")
    if not THREE.exists():
        missing("three.js is not installed in tests/browser/node_modules (scripts/setup.sh runs npm ci)")
    nm = folder / "node_modules"
    if not nm.exists():
        nm.mkdir()
        (nm / "three").symlink_to(THREE)
    (folder / "main.mjs").write_text(script)
    proc = subprocess.run([node, "main.mjs"], cwd=folder, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])
