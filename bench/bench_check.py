"""`shaderkit check library/*.py`: wall time of the whole command, every validator run on every output.

Run: python bench/bench_check.py [--runs N] [--before DIR] [FILE ...]
Target (issue 21 item 5): < 3 s for the library.
Each run is a fresh `shaderkit check` process (load, compile every variant, glslang + spirv-val
on the GLSL outputs, naga through wgpu on the WGSL, as a user runs it). Rows, alternated run by
run so that the machine's load falls on each alike:
  after            this checkout (glslang's library in-process where it is installed)
  after, processes this checkout with SHADERKIT_GLSLANG=process (glslangValidator processes)
  before           the tree in --before (e.g. `git worktree add /tmp/val-before 992a5ad`), if given
Each row: the median wall time, and the median CPU time (user + sys of the process and the
validator processes it started: steadier than wall on a shared machine), with the 1-minute
load average before and after, since the machine is shared.
"""

from __future__ import annotations

import argparse
import glob
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def run_once(tree: Path, files: list[str], extra_env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of one `shaderkit check` of `files` with `tree` on PYTHONPATH."""
    env = dict(os.environ, PYTHONPATH=str(tree), **extra_env)
    if "SHADERKIT_GLSLANG" not in extra_env:
        env.pop("SHADERKIT_GLSLANG", None)
    # the console script (PYTHONPATH picks which tree it imports)
    cmd = [str(Path(sys.executable).with_name("shaderkit")), "check", *files]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: shaderkit check failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}"
                         f"{proc.stderr[-2000:]}")
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", help="effect files (default: library/*.py)")
    ap.add_argument("--runs", type=int, default=5, help="runs of each row (default 5)")
    ap.add_argument("--before", type=Path, help="a checkout to compare with (its shaderkit/ is imported)")
    args = ap.parse_args()
    files = args.files or sorted(glob.glob(str(ROOT / "library" / "*.py")))
    rows: dict[str, tuple[Path, dict[str, str]]] = {
        "after": (ROOT, {}),
        "after, processes": (ROOT, {"SHADERKIT_GLSLANG": "process"}),
    }
    if args.before is not None:
        if not (args.before / "shaderkit").is_dir():
            raise SystemExit(f"--before {args.before}: no shaderkit/ there")
        rows["before"] = (args.before.resolve(), {})
    # one warm-up each (bytecode, the OS's file cache), not counted
    for tree, env in rows.values():
        run_once(tree, files, env)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in rows}
    load_start = os.getloadavg()[0]
    for _ in range(args.runs):
        for name, (tree, env) in rows.items():
            times[name].append(run_once(tree, files, env))
    load_end = os.getloadavg()[0]
    print(f"shaderkit check of {len(files)} files, {args.runs} runs each, alternating; "
          f"{os.cpu_count()} CPUs, load average (1 min) {load_start:.2f} -> {load_end:.2f}")
    print(f"{'':<18} {'wall median':>12} {'min':>8} {'CPU median':>12}")
    for name, ts in times.items():
        walls = [w for w, _ in ts]
        cpus = [c for _, c in ts]
        print(f"{name:<18} {statistics.median(walls):>10.2f} s {min(walls):>6.2f} s "
              f"{statistics.median(cpus):>10.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
