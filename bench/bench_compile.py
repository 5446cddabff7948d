"""Compile speed: a 150-line effect to all four text targets, warm; a cold `shaderkit compile`.

Run: python bench/bench_compile.py [--runs N]
Targets (issue 2): warm compile < 15 ms median; cold process < 400 ms wall.
"Warm" is a warm process compiling the text: parse included (the first row). The row with the
parsed module cached by content, and parsing alone, are shown for where the time goes.
Cold: `shaderkit compile` in a fresh process, with Python's bytecode cache in use as in any
installed package (the bench points PYTHONPYCACHEPREFIX at a temporary folder, so it works
where PYTHONDONTWRITEBYTECODE is set and writes nothing into the checkout), and also without
bytecode (every module compiled from source, what PYTHONDONTWRITEBYTECODE=1 does to a checkout).
Baselines measured in the same run: parsing alone (warm), and `python -c pass` (cold start).
Each cold row gives the wall time and the process's CPU time (user + sys, steadier than wall
on a loaded machine).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import median_ms  # bench/timing.py (this script's folder is on the path)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# Measure this checkout, not whichever tree the venv's editable install points at.
sys.path.insert(0, str(ROOT))
EFFECT = HERE / "effects" / "lit_parallax150.py"
TARGETS = ("glsl330", "glsl450", "gles300", "wgsl")


def median_child_ms(cmd: list[str], runs: int, env: dict[str, str]) -> tuple[float, float]:
    """Median wall and median CPU (user + sys of the child) of running `cmd`, in ms."""
    walls, cpus = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        walls.append((time.perf_counter() - t) * 1000)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append((after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime) * 1000)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--cold-runs", type=int, default=7)
    args = ap.parse_args()

    from shaderkit.compiler import check_program, load_modules
    from shaderkit.emit import emit_target
    from shaderkit.frontend import parser

    text = EFFECT.read_text()
    lines = len(text.splitlines())

    def compile_all() -> None:  # source text -> four targets; the parsed module is cached by content
        program = check_program(load_modules(text, str(EFFECT)))
        for t in TARGETS:
            emit_target(program, t)

    def compile_all_uncached() -> None:
        parser._MODULE_CACHE.clear()
        compile_all()

    def parse_only() -> None:
        parser._MODULE_CACHE.clear()
        parser.parse_module(text, str(EFFECT))

    modules = load_modules(text, str(EFFECT))
    program = check_program(modules)

    def check_only() -> None:
        check_program(modules)

    def emit_only() -> None:  # (a fresh program: emitters keep per-program analyses on it)
        p = check_program(modules)
        for t in TARGETS:
            emit_target(p, t)

    compile_all()  # warm up imports, the grammar and the caches
    warm = median_ms(compile_all, args.runs)
    uncached = median_ms(compile_all_uncached, args.runs)
    parse = median_ms(parse_only, args.runs)
    check = median_ms(check_only, args.runs)
    emit = median_ms(emit_only, args.runs) - check
    assert program.entry_points

    exe = Path(sys.executable).parent / "shaderkit"
    with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as pyc:
        cmd = [str(exe), "compile", str(EFFECT), "--target", "all", "-o", out]
        here = {"PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env |= {"PYTHONPYCACHEPREFIX": pyc} | here
        no_pyc = os.environ | {"PYTHONDONTWRITEBYTECODE": "1"} | here
        subprocess.run(cmd, check=True, capture_output=True, env=env)  # grammar and bytecode caches now on disk
        cold, cold_cpu = median_child_ms(cmd, args.cold_runs, env)
        src, src_cpu = median_child_ms(cmd, args.cold_runs, no_pyc)
        py, py_cpu = median_child_ms([sys.executable, "-c", "pass"], args.cold_runs, env)

    print(f"effect: {EFFECT.name} ({lines} lines), targets: {', '.join(TARGETS)}; medians of {args.runs} runs")
    print(f"{'measure':<50} {'median':>10} {'cpu':>9} {'target':>10}")
    print(f"{'warm compile, 4 targets, parse included':<50} {uncached:>8.1f}ms {'':>9} {'< 15 ms':>10}")
    print(f"{'  warm compile, 4 targets, parsed module cached':<50} {warm:>8.1f}ms")
    print(f"{'  baseline: parse alone':<50} {parse:>8.1f}ms")
    print(f"{'  check alone (text parsed)':<50} {check:>8.1f}ms")
    print(f"{'  four emitters (check subtracted)':<50} {emit:>8.1f}ms")
    print(f"{'cold `shaderkit compile --target all`':<50} {cold:>8.1f}ms {cold_cpu:>7.1f}ms {'< 400 ms':>10}")
    print(f"{'  the same without bytecode caching':<50} {src:>8.1f}ms {src_cpu:>7.1f}ms")
    print(f"{'  baseline: `python -c pass`':<50} {py:>8.1f}ms {py_cpu:>7.1f}ms")
    print(f"ratios: compile/parse {uncached / parse:.2f}x, "
          f"cold/python-startup {cold / py:.2f}x (cpu {cold_cpu / py_cpu:.2f}x)")

if __name__ == "__main__":
    main()
