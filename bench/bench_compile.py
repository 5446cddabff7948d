"""Compile speed: a 150-line effect to all four text targets, warm; a cold `shaderkit compile`.

Run: python bench/bench_compile.py [--runs N]
Targets (issue 2): warm compile < 15 ms median; cold process < 400 ms wall.
Baselines measured in the same run: parsing alone (warm), and `python -c pass` (cold start).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
EFFECT = HERE / "effects" / "lit_parallax150.py"
TARGETS = ("glsl330", "glsl450", "gles300", "wgsl")


def median_ms(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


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

    compile_all()  # warm up imports, the grammar and the caches
    warm = median_ms(compile_all, args.runs)
    uncached = median_ms(compile_all_uncached, args.runs)
    parse = median_ms(parse_only, args.runs)

    exe = Path(sys.executable).parent / "shaderkit"
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(exe), "compile", str(EFFECT), "--target", "all", "-o", out]
        subprocess.run(cmd, check=True, capture_output=True)  # the grammar cache is on disk after this
        cold = median_ms(lambda: subprocess.run(cmd, check=True, capture_output=True), args.cold_runs)
        py = median_ms(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True), args.cold_runs)

    print(f"effect: {EFFECT.name} ({lines} lines), targets: {', '.join(TARGETS)}; medians of {args.runs} runs")
    print(f"{'measure':<46} {'median':>10} {'target':>10}")
    print(f"{'warm compile, 4 targets (parse cached)':<46} {warm:>8.1f}ms {'< 15 ms':>10}")
    print(f"{'warm compile, 4 targets, parse included':<46} {uncached:>8.1f}ms")
    print(f"{'  baseline: parse alone':<46} {parse:>8.1f}ms")
    print(f"{'cold `shaderkit compile --target all`':<46} {cold:>8.1f}ms {'< 400 ms':>10}")
    print(f"{'  baseline: `python -c pass`':<46} {py:>8.1f}ms")
    print(f"ratios: compile/parse {uncached / parse:.2f}x, cold/python-startup {cold / py:.2f}x")


if __name__ == "__main__":
    main()
