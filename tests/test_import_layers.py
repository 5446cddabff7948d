"""The import layers (`.importlinter`) hold on this tree, and import-linter really catches an
arrow that points up a layer or closes a cycle (a copy of the package with one import added)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


def lint(root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run([sys.executable, "-c", LINT, str(root / ".importlinter"), "--no-cache"],
                          cwd=root, env=env, capture_output=True, text=True, timeout=120)


def test_the_layers_and_the_no_cycle_contract_hold() -> None:
    r = lint(REPO)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Contracts: 2 kept, 0 broken." in r.stdout


@pytest.mark.parametrize(("module", "line", "expected"), [
    # a lazy import inside a function is an arrow too: the IR may not reach up to the API
    ("ir/walk.py", "def _up():\n    from shaderkit.api import load\n    return load\n",
     "shaderkit.ir.walk -> shaderkit.api"),
    # crossval's run imports its inputs; the inputs importing the run back closes a cycle
    ("crossval/inputs.py", "def _back():\n    from shaderkit.crossval.run import crossval\n    return crossval\n",
     "No cycles are allowed in shaderkit.crossval."),
])
def test_an_upward_import_or_a_cycle_breaks_a_contract(tmp_path: Path, module: str, line: str,
                                                        expected: str) -> None:
    shutil.copytree(REPO / "shaderkit", tmp_path / "shaderkit", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / ".importlinter", tmp_path / ".importlinter")
    target = tmp_path / "shaderkit" / module
    target.write_text(target.read_text() + "\n\n" + line)
    r = lint(tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert expected in r.stdout, r.stdout


@pytest.mark.parametrize("package", ["shaderkit.crossval", "shaderkit.variants"])
def test_every_lazy_export_is_the_object_even_after_its_submodules_are_imported(package: str) -> None:
    """A submodule named like an export (`crossval.compare` the module vs `compare` the function)
    would shadow the export once imported: every name must stay the object its module defines."""
    import importlib

    pkg = importlib.import_module(package)
    for module in set(pkg._EXPORTS.values()):
        importlib.import_module(f"{package}.{module}")
    for name, module in pkg._EXPORTS.items():
        assert getattr(pkg, name) is getattr(importlib.import_module(f"{package}.{module}"), name), name
