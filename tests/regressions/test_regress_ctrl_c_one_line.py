"""Regression: Ctrl-C during `variants` printed every worker's traceback.

Found by: issue 19 item 20 (Ctrl-C mid-build).
Bug: a terminal's Ctrl-C sends SIGINT to the whole process group: each pool worker raised
KeyboardInterrupt wherever it was (mostly in its queue's `get`) and printed
"Process ForkProcess-N: Traceback ...", however the main process handled it.
What must hold: one line, "shaderkit: interrupted", exit 130, no traceback, nothing written -
for variants mid-build and for compile, check and crossval (here each is stopped while it
reads its input from a FIFO, so the signal lands at a known place past start-up).
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_tree import descendants

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not hasattr(os, "killpg") or not Path("/proc/self/stat").exists(),
                                reason="POSIX process groups and /proc")


def start(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    # a session of its own: the SIGINT goes to its group, as a terminal's Ctrl-C does
    return subprocess.Popen([sys.executable, "-m", "shaderkit", *args], cwd=REPO, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)


def interrupt(p: subprocess.Popen) -> tuple[int, str]:
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    return p.returncode, err


def test_ctrl_c_mid_build_of_variants(tmp_path: Path, require_tool) -> None:
    require_tool("glslangValidator")
    out = tmp_path / "out"
    p = start("variants", str(REPO / "library" / "parallax.py"), "-t", "glsl330,wgsl", "--no-cache", "-j", "2",
              "-o", str(out))
    deadline = time.monotonic() + 60
    while descendants(p.pid) < 2 and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)  # until its workers are running
    assert p.poll() is None, "the build ended before it could be interrupted"
    time.sleep(0.3)
    rc, err = interrupt(p)
    assert rc == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1] == "shaderkit: interrupted", err
    assert not out.exists()


def wait_for_reader(fifo: Path, p: subprocess.Popen) -> int:
    """Open `fifo` for writing once the command opened it for reading (it then blocks in read)."""
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and p.poll() is None:
        try:
            return os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
        except OSError as e:
            if e.errno != errno.ENXIO:  # (no reader yet)
                raise
            time.sleep(0.02)
    raise AssertionError(f"the command never read its input: {p.poll()}")


@pytest.mark.parametrize("command", [["compile", "-o", "OUT"], ["check"], ["crossval", "--backend", "numpy"]])
def test_ctrl_c_while_reading_the_input(tmp_path: Path, command: list[str]) -> None:
    fifo = tmp_path / "fx.py"
    os.mkfifo(fifo)
    out = tmp_path / "out"
    p = start(command[0], str(fifo), *[str(out) if a == "OUT" else a for a in command[1:]])
    fd = wait_for_reader(fifo, p)
    try:
        time.sleep(0.1)
        rc, err = interrupt(p)
    finally:
        os.close(fd)
    assert rc == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip() == "shaderkit: interrupted", err
    assert not out.exists()
