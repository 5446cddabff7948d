"""Regression: an output location that can't be written was reported as a shaderkit bug.

Found by: issue 19 item 17 (hostile output locations).
Bug: `-o` naming a regular file, a path through a file, a name too long or a folder without
write permission, and `crossval --images FILE`, all ended in "internal error (this is a
shaderkit bug)", exit 3, from a raw OSError (render too, after drawing every frame).
What must hold: it is the user's environment: one line naming the path and the OS's reason,
exit 1, no traceback, and nothing written (no file, no temporary, no folder made) - found
before the work where it can be (variants, crossval and render check first).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FADE = str(REPO / "library" / "fade.py")
SCENE = str(REPO / "library" / "lab.toml")


# Root writes into a 0555 folder anyway (CAP_DAC_OVERRIDE): for the read-only cases the command
# runs without those capabilities, as an ordinary user's would (util-linux's setpriv).
_AS_A_USER = ["setpriv", "--inh-caps=-dac_override,-dac_read_search",
              "--bounding-set=-dac_override,-dac_read_search"]


def run_cli(*args: str, as_a_user: bool = False) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    prefix = _AS_A_USER if as_a_user and os.geteuid() == 0 else []
    return subprocess.run([*prefix, sys.executable, "-m", "shaderkit", *args], capture_output=True, text=True,
                          env=env, cwd=REPO, timeout=300)


def commands(out: str) -> dict[str, list[str]]:
    return {
        "compile": ["compile", FADE, "-o", out],
        "variants": ["variants", FADE, "-t", "glsl330", "--no-cache", "--no-validate", "-o", out],
        "crossval --images": ["crossval", FADE, "--backend", "numpy", "--size", "4", "--images", out],
        "render -o": ["render", SCENE, "--size", "16x16", "-o", str(Path(out) / "frame.png")],
    }


def snapshot(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def check_refused(r: subprocess.CompletedProcess, path: str, reason: str) -> None:
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert path in r.stderr and reason in r.stderr, r.stderr


@pytest.mark.parametrize("command", ["compile", "variants", "crossval --images", "render -o"])
def test_output_is_a_regular_file(tmp_path: Path, command: str) -> None:
    f = tmp_path / "taken"
    f.write_text("mine")
    out = str(f) if command != "render -o" else str(tmp_path)
    args = commands(out)[command]
    if command == "render -o":
        args[-1] = str(f / "frame.png")
    before = snapshot(tmp_path)
    r = run_cli(*args)
    check_refused(r, str(f), "not a folder")
    assert snapshot(tmp_path) == before and f.read_text() == "mine"


@pytest.mark.parametrize("command", ["compile", "variants", "crossval --images", "render -o"])
def test_output_under_a_regular_file(tmp_path: Path, command: str) -> None:
    f = tmp_path / "taken"
    f.write_text("mine")
    before = snapshot(tmp_path)
    r = run_cli(*commands(str(f / "sub" / "dir"))[command])
    check_refused(r, str(f), "is not a folder")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", ["compile", "variants", "crossval --images", "render -o"])
def test_output_name_too_long(tmp_path: Path, command: str) -> None:
    out = tmp_path / ("x" * 300) / "y"
    before = snapshot(tmp_path)
    r = run_cli(*commands(str(out))[command])
    check_refused(r, "x" * 300, "File name too long")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", ["compile", "variants", "crossval --images", "render -o"])
def test_output_in_a_read_only_folder(tmp_path: Path, command: str) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        r = run_cli(*commands(str(ro / "out"))[command], as_a_user=True)
        check_refused(r, str(ro), "Permission denied")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)
