"""Regression: `crossval --size 20000` allocated 8 GB of inputs before failing.

Found by: issue 19 item 14.
Bug: `crossval` made every entry's seeded inputs (`make_case`: 400M lanes of Varyings) before
any check, so the process grew to ~8 GB and then died in a MemoryError or a driver error.
What must hold: the size is checked against the run memory limit (`SHADERKIT_RUN_MEMORY`)
before any input is made: exit 2, one line naming `--size`, the estimate and the variable, in
a few seconds and without growing; a size within the limit still runs.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_an_oversize_crossval_is_refused_before_making_inputs() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("SHADERKIT_RUN_MEMORY", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    # (main() called in-process, as the console script does)
    cli = "import sys; from shaderkit.commands import main; sys.exit(main(sys.argv[1:]))"
    out = subprocess.run([sys.executable, "-c", cli, "crossval", str(ROOT / "library" / "fade.py"),
                          "--size", "20000", "--backend", "numpy"], capture_output=True, text=True, env=env,
                         timeout=300)
    seconds = time.perf_counter() - t0
    peak_mb = max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024
    assert out.returncode == 2, out.stdout + out.stderr
    assert "crossval --size 20000" in out.stderr and "SHADERKIT_RUN_MEMORY" in out.stderr, out.stderr
    assert "internal error" not in out.stderr and "Traceback" not in out.stderr
    assert seconds < 60 and peak_mb < 1000, (seconds, peak_mb)


def test_the_limit_is_the_documented_variable(monkeypatch) -> None:
    from shaderkit.commands import main

    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "1K")
    assert main(["crossval", str(ROOT / "library" / "fade.py"), "--size", "8", "--backend", "numpy"]) == 2
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "1G")
    assert main(["crossval", str(ROOT / "library" / "fade.py"), "--size", "8", "--backend", "numpy"]) == 0
