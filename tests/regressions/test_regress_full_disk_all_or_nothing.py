"""Regression: on a full disk half the outputs were left written, and the error was a "bug".

Found by: issue 19 item 17 (a full disk: 4 of 8 files written, exit 3).
Bug: outputs were written one by one, each atomically, so the files before the one that hit
ENOSPC stayed; the OSError reached the CLI's catch-all ("internal error (this is a shaderkit
bug)", exit 3).
What must hold: every output or none - everything goes to temporaries first and is renamed into
place at the end, the temporaries are removed on failure - and one line naming the path and
"No space left on device", exit 1. For compile, variants, crossval --images and render -o.
The full disk is a real small tmpfs (mounted as root; skipped with the reason where mounting
isn't allowed).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LIBRARY = sorted(str(p) for p in (REPO / "library").glob("*.py"))


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "shaderkit", *args], capture_output=True, text=True,
                          env=env, cwd=REPO, timeout=300)


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 64 KiB tmpfs: room for a few outputs, not for all."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    mount = shutil.which("mount")
    if mount is None or os.geteuid() != 0:
        pytest.skip("needs root and mount(8) for a real small tmpfs")
    r = subprocess.run([mount, "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def check_nothing_written(r: subprocess.CompletedProcess, disk: Path, path: Path) -> None:
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert "No space left on device" in r.stderr and str(path) in r.stderr, r.stderr
    left = sorted(str(p.relative_to(disk)) for p in disk.rglob("*"))
    assert left == [], left


def test_compile(small_disk: Path) -> None:
    out = small_disk / "out"
    r = run_cli("compile", *LIBRARY, "--target", "all", "-o", str(out))
    check_nothing_written(r, small_disk, out)


def test_variants(small_disk: Path) -> None:
    out = small_disk / "out"
    r = run_cli("variants", *LIBRARY, "-t", "all", "--no-cache", "--no-validate", "-o", str(out))
    check_nothing_written(r, small_disk, out)


def test_crossval_images(small_disk: Path) -> None:
    out = small_disk / "images"
    r = run_cli("crossval", str(REPO / "library" / "parallax.py"), "--backend", "numpy", "--size", "64",
                "--images", str(out))
    check_nothing_written(r, small_disk, out)


def test_render_frames(small_disk: Path) -> None:
    out = small_disk / "frames" / "f.png"
    r = run_cli("render", str(REPO / "library" / "lab.toml"), "--size", "96x96", "--frames", "6", "-o", str(out))
    if r.returncode == 1 and "E820" in r.stderr:
        pytest.skip(f"no renderer here: {r.stderr.strip()}")
    check_nothing_written(r, small_disk, out.parent)
