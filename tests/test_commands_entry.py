"""The ways in: the console script in pyproject, `python -m shaderkit` and `python -m
shaderkit.commands` all reach `shaderkit.commands.main`, and the version they print is
`shaderkit.version`'s."""

from __future__ import annotations

import importlib
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import shaderkit
from shaderkit.commands.main import main
from shaderkit.version import __version__

REPO = Path(__file__).resolve().parent.parent


def test_the_console_script_names_commands_main() -> None:
    target = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]["shaderkit"]
    module, _, name = target.partition(":")
    assert getattr(importlib.import_module(module), name) is main


@pytest.mark.parametrize("module", ["shaderkit", "shaderkit.commands"])
def test_python_dash_m_runs_the_command_line(module: str) -> None:
    r = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True, cwd=REPO,
                       timeout=120)
    assert (r.returncode, r.stdout.strip()) == (0, f"shaderkit {__version__}")


def test_the_package_reexports_the_version() -> None:
    assert shaderkit.__version__ == __version__
