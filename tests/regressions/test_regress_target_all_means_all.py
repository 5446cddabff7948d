"""`--target all` silently left out numpy although the README's table reads `...,numpy|all`.
Now `all` is every target (numpy included) and `gpu` the four shader languages (the default)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.emit import ALL_TARGETS, TEXT_TARGETS, parse_targets

ROOT = Path(__file__).resolve().parents[2]


def test_all_means_every_target_and_gpu_the_shader_languages() -> None:
    assert parse_targets("all") == list(ALL_TARGETS)
    assert "numpy" in parse_targets("all")
    assert parse_targets("gpu") == list(TEXT_TARGETS)
    assert parse_targets("gpu,numpy") == list(ALL_TARGETS)
    with pytest.raises(ValueError, match="gpu, all"):
        parse_targets("gpuu")


def _compile(tmp_path: Path, *target: str) -> set[str]:
    out = tmp_path / ("_".join(target) or "default")
    r = subprocess.run([sys.executable, "-m", "shaderkit", "compile", str(ROOT / "examples" / "crt.py"), *target,
                        "-o", str(out)], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return {p.name for p in out.iterdir()}


def test_cli_all_writes_numpy_and_the_default_does_not(tmp_path: Path) -> None:
    every = _compile(tmp_path, "--target", "all")
    default = _compile(tmp_path)
    assert "crt.numpy.py" in every
    assert every - default == {"crt.numpy.py"}
    assert _compile(tmp_path, "--target", "gpu") == default
