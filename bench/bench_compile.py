"""Compile speed: a 150-line effect to all four text targets, warm; a cold `shaderkit compile`.

Run: python bench/bench_compile.py [--runs N] [--instructions]
Targets (issue 2): warm compile < 15 ms median; cold process < 400 ms wall.
"Warm" is a warm process compiling the text: parse included (the first row). The row with the
parsed module cached by content, and parsing alone, are shown for where the time goes.
Cold: `shaderkit compile` in a fresh process, with Python's bytecode cache in use as in any
installed package (the bench points PYTHONPYCACHEPREFIX at a temporary folder, so it works
where PYTHONDONTWRITEBYTECODE is set and writes nothing into the checkout), and also without
bytecode (every module compiled from source, what PYTHONDONTWRITEBYTECODE=1 does to a checkout).
Baselines measured in the same run: parsing alone (warm), and `python -c pass` (cold start).
Each cold row gives the wall time and the process's CPU time (user + sys, steadier than wall
on a loaded machine). --instructions adds each warm stage's CPU instruction count (valgrind's
callgrind): times on this shared machine vary by 10-20% from run to run, the counts by none, so
they show what a change did.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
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


def stages(text: str, path: str) -> dict[str, Callable[[], object]]:
    """The measured pieces: the whole warm compile from text, parsing, checking, and the four
    emitters with the check that feeds them (a fresh program each time, and one `Analyses` for
    its four targets, as `shaderkit compile` has)."""
    from shaderkit.compiler import check_program, load_modules
    from shaderkit.emit import Analyses, emit_target
    from shaderkit.frontend import parser

    def compile_cached() -> None:  # source text -> four targets; the parsed module is cached by content
        program = check_program(load_modules(text, path))
        analyses = Analyses(program)
        for t in TARGETS:
            emit_target(program, t, analyses)

    def compile_from_text() -> None:
        parser._MODULE_CACHE.clear()
        compile_cached()

    def parse() -> None:
        parser._MODULE_CACHE.clear()
        parser.parse_module(text, path)

    modules = load_modules(text, path)

    def check() -> None:
        check_program(modules)

    def check_emit() -> None:
        p = check_program(modules)
        analyses = Analyses(p)
        for t in TARGETS:
            emit_target(p, t, analyses)

    compile_from_text()  # warm up imports, the grammar and the caches
    return {"compile": compile_from_text, "compile_cached": compile_cached, "parse": parse,
            "check": check, "check_emit": check_emit}


def count_instructions(stage: str) -> int | None:
    """CPU instructions of one `stage` run, counted by valgrind's callgrind: the same code gives
    the same count whatever else the machine runs (runs of 1 and 6 subtracted: startup cancels)."""
    if shutil.which("valgrind") is None:
        return None
    counts = []
    for repeat in (1, 6):
        cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
               __file__, "--child", stage, "--repeat", str(repeat)]
        run = subprocess.run(cmd, capture_output=True, text=True, check=True,
                             env=os.environ | {"PYTHONHASHSEED": "0"})
        counts.append(int(re.search(r"Collected : (\d+)", run.stderr).group(1)))
    return (counts[1] - counts[0]) // 5


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--cold-runs", type=int, default=7)
    ap.add_argument("--instructions", action="store_true",
                    help="also count each stage's CPU instructions with valgrind (deterministic; ~2 min)")
    ap.add_argument("--child", help=argparse.SUPPRESS)  # run one stage --repeat times (under valgrind)
    ap.add_argument("--repeat", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args()

    text = EFFECT.read_text()
    lines = len(text.splitlines())
    run = stages(text, str(EFFECT))
    if args.child:
        for _ in range(args.repeat):
            run[args.child]()
        return

    uncached = median_ms(run["compile"], args.runs)
    warm = median_ms(run["compile_cached"], args.runs)
    parse = median_ms(run["parse"], args.runs)
    check = median_ms(run["check"], args.runs)
    emit = median_ms(run["check_emit"], args.runs) - check

    exe = Path(sys.executable).parent / "shaderkit"
    with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as pyc:
        cmd = [str(exe), "compile", str(EFFECT), "--target", "gpu", "-o", out]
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
    print(f"{'cold `shaderkit compile --target gpu`':<50} {cold:>8.1f}ms {cold_cpu:>7.1f}ms {'< 400 ms':>10}")
    print(f"{'  the same without bytecode caching':<50} {src:>8.1f}ms {src_cpu:>7.1f}ms")
    print(f"{'  baseline: `python -c pass`':<50} {py:>8.1f}ms {py_cpu:>7.1f}ms")
    print(f"ratios: compile/parse {uncached / parse:.2f}x, "
          f"cold/python-startup {cold / py:.2f}x (cpu {cold_cpu / py_cpu:.2f}x)")
    if args.instructions:
        counts = {stage: count_instructions(stage) for stage in ("compile", "parse", "check", "check_emit")}
        if counts["compile"] is None:
            print("instructions: valgrind not found")
            return
        counts["emitters"] = counts.pop("check_emit") - counts["check"]
        print("instructions per run (callgrind): " + ", ".join(f"{k} {v / 1e6:.1f}M" for k, v in counts.items()))

if __name__ == "__main__":
    main()
