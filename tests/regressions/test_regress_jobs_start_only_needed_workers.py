"""Regression: `variants -j N` forked all N workers up front, whatever the build needed.

Found by: issue 19 item 16 (`-j 64` on a one-variant build peaked at 2.3 GB resident, summed
over 65 processes).
Bug: `ProcessPoolExecutor` with the fork start method starts every worker on the first submit;
`-j` was passed through unchecked, so a build with two validation tasks forked 64 workers.
What must hold: no more worker processes than validation tasks, and no more than fit in memory
(`WORKER_MEMORY` each against half the available memory, docs/variants.md).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_tree import descendants

from shaderkit.variants.build import WORKER_MEMORY, EffectSource, build_variants, memory_cap

REPO = Path(__file__).resolve().parents[2]


def test_a_small_build_starts_one_worker_per_task_at_most(require_tool) -> None:
    require_tool("glslangValidator")
    src = EffectSource.from_file(REPO / "library" / "fade.py")
    r = build_variants(src, None, ["glsl330"], jobs=64, cache=None)
    assert r.ok, r.diagnostics
    # one variant, two GLSL stages: one batch of validation, so one worker
    assert r.stats.validated == 2
    assert 1 <= r.stats.workers <= 1, r.stats


def test_the_worker_count_is_capped_by_memory() -> None:
    assert memory_cap(64, available=4 * WORKER_MEMORY) == 2
    assert memory_cap(64, available=0) == 1
    assert memory_cap(3, available=1000 * WORKER_MEMORY) == 3


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="counts processes through /proc")
def test_the_command_line_with_j_64_runs_a_handful_of_processes(tmp_path: Path, require_tool) -> None:
    require_tool("glslangValidator")
    cmd = [sys.executable, "-m", "shaderkit", "variants", str(REPO / "library" / "fade.py"), "-t", "glsl330",
           "-o", str(tmp_path / "out"), "--no-cache", "-j", "64"]
    p = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    peak = 0
    deadline = time.monotonic() + 120
    while p.poll() is None and time.monotonic() < deadline:
        peak = max(peak, descendants(p.pid))
        time.sleep(0.01)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    # one worker, and the glslangValidator processes it runs (one at a time here)
    assert peak <= 4, peak
