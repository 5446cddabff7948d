"""scripts/main.sh (through setup.sh) was silent for a minute while apt-get installed
mesa-vulkan-drivers. Every install step (apt-get install, venv, pip install) and every main.sh
command is now announced on stderr first."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _unannounced(path: Path, step: re.Pattern[str]) -> list[str]:
    lines = path.read_text().splitlines()
    bad = []
    for i, line in enumerate(lines):
        if line.lstrip().startswith(("#", "echo")) or not step.search(line):
            continue
        before = [x for x in lines[max(0, i - 2):i] if "echo" in x]
        if not before:
            bad.append(f"{path.name}:{i + 1}: {line.strip()}")
    return bad


def test_every_install_is_announced() -> None:
    step = re.compile(r"apt-get (update|install)|-m venv|pip install")
    assert _unannounced(ROOT / "scripts" / "setup.sh", step) == []


def test_every_main_command_is_announced() -> None:
    assert _unannounced(ROOT / "scripts" / "main.sh", re.compile(r"^\s*shaderkit (check|compile|render) ")) == []
