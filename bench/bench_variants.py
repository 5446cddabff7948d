"""Variant builds: 64 parallax variants to glsl330 + wgsl, validated; the warm-cache rerun; and
enumerating a 2^20 option space whose constraints leave 1,000 combinations.

Run: python bench/bench_variants.py [--runs N] [--effect PATH]
Targets (issue 6): cold build < 20 s on a 2-core machine; warm rerun >= 20x faster than cold;
enumeration < 1 s. Baselines measured in the same run: the cold build with one worker (`-j 1`,
no process pool), and the full product that enumeration avoids (counted, never built).

A "build" is what `shaderkit variants` does after start-up: parse the effect, enumerate, compile
what the cache lacks, validate (glslangValidator, naga) in worker processes, and write the
folder + manifest. Every build runs in a fresh Python process (timed inside it, after its
imports; its CPU time counts the process and all its descendants), so no validator state carries
over. Each cold run has a fresh cache; each warm run reuses the cache the previous cold run filled.

The effect is `library/parallax.py` when it has at least 64 reachable variants, else the stand-in
`tests/effects/variants/parallax.py` (64 of 128); a library parallax with fewer is timed on a row
of its own.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shaderkit.compiler import load_modules  # noqa: E402
from shaderkit.variants.build import EffectSource, build_many, write_build  # noqa: E402
from shaderkit.variants.cache import VariantCache  # noqa: E402
from shaderkit.variants.space import space_of  # noqa: E402

TARGETS = ("glsl330", "wgsl")
STAND_IN = ROOT / "tests" / "effects" / "variants" / "parallax.py"
LIBRARY = ROOT / "library" / "parallax.py"


def timed(fn: Callable[[], object], runs: int) -> list[float]:
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def build_once(path: Path, cache_dir: Path | None, out_dir: Path, jobs: int | None, limit: int | None = 64):
    src = EffectSource.from_file(path)
    space = src.space()
    chosen = space.enumerate()[:limit] if limit else space.enumerate()
    cache = VariantCache(cache_dir) if cache_dir is not None else None
    result = build_many([(src, chosen, space)], TARGETS, jobs=jobs, cache=cache)
    if not result.ok:
        raise SystemExit("build failed:\n" + "\n".join(d.message for d in result.errors))
    write_build(result, out_dir)
    return result


def run_child(path: Path, cache_dir: Path | None, out_dir: Path, jobs: int | None) -> tuple[float, float, dict]:
    """One build in a fresh process, like one `shaderkit variants` run: (wall s measured inside
    the child after its imports, CPU s of the child and all its descendants, build stats)."""
    cmd = [sys.executable, __file__, "--child", str(path), "--out", str(out_dir)]
    if cache_dir is not None:
        cmd += ["--cache", str(cache_dir)]
    if jobs is not None:
        cmd += ["-j", str(jobs)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"child build failed:\n{done.stdout}\n{done.stderr[-3000:]}")
    report = json.loads(done.stdout.strip().splitlines()[-1])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return report["wall"], cpu, report["stats"]


def child_main(args: argparse.Namespace) -> None:
    t = time.perf_counter()
    r = build_once(args.child, args.cache, args.out, args.j)
    print(json.dumps({"wall": time.perf_counter() - t, "stats": r.stats.to_json()}))


def big_space_source() -> str:
    """20 bools (2**20 combinations); Y_i == X_i and one more rule leave exactly 1,000."""
    lines = ["from shaderkit.lang import *"]
    lines += [f"X{i} = option(False)" for i in range(10)] + [f"Y{i} = option(False)" for i in range(10)]
    lines += [f"requires(Y{i} == X{i})" for i in range(10)]
    lines.append("requires(not (X0 and X1 and X2 and X3 and X4) or not (X5 or X6))")
    lines += ["@fragment", "def f() -> vec4:", "    return vec4(1.0)"]
    return "\n".join(lines) + "\n"


def row(name: str, times: list[float], note: str = "") -> str:
    med = statistics.median(times)
    return f"{name:<46} {med:>9.3f} {min(times):>9.3f} {max(times):>9.3f} {len(times):>5}   {note}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3, help="cold builds per configuration (each ~5-10 s)")
    ap.add_argument("--warm-runs", type=int, default=7)
    ap.add_argument("--enum-runs", type=int, default=7)
    ap.add_argument("--effect", type=Path, default=None)
    ap.add_argument("--child", type=Path, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--cache", type=Path, default=None, help=argparse.SUPPRESS)
    ap.add_argument("-j", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        child_main(args)
        return

    effect = args.effect
    library_rows = False
    if effect is None:
        effect = STAND_IN
        if LIBRARY.exists():
            try:
                n = len(space_of(EffectSource.from_file(LIBRARY).modules).enumerate())
                effect, library_rows = (LIBRARY, False) if n >= 64 else (STAND_IN, True)
            except Exception as e:  # the library effect is someone's work in progress
                print(f"(library/parallax.py not usable: {type(e).__name__}: {e})")
    n = min(64, len(space_of(EffectSource.from_file(effect).modules).enumerate()))

    tmp = Path(tempfile.mkdtemp(prefix="bench-variants-"))
    results: dict[str, list[float]] = {}
    stats = {}
    cold, warm, serial, cold_cpu, serial_cpu = [], [], [], [], []
    for i in range(args.runs):
        # each build runs in a fresh process, as a `shaderkit variants` run would; cold builds
        # with the pool and with -j 1 alternate, so both see the same machine load
        cache = tmp / f"cache{i}"
        wall, cpu, stats["cold"] = run_child(effect, cache, tmp / f"out{i}", None)
        cold.append(wall)
        cold_cpu.append(cpu)
        wall, cpu, _ = run_child(effect, None, tmp / "serial", 1)
        serial.append(wall)
        serial_cpu.append(cpu)
        for _ in range(max(1, args.warm_runs // args.runs)):
            wall, _, w = run_child(effect, cache, tmp / f"out{i}", None)
            if w["compiled"]:  # the compiler's code changed meanwhile (a shared tree): refill, retry
                wall, _, w = run_child(effect, cache, tmp / f"out{i}", None)
            assert w["compiled"] == 0 and w["validated"] == 0, w
            warm.append(wall)
    results["cold"], results["warm"], results["serial"] = cold, warm, serial

    big = load_modules(big_space_source(), "big.py")
    count = {}

    def enumerate_big() -> None:
        sp = space_of(big)
        count["n"], count["size"], count["nodes"] = len(sp.enumerate()), sp.size, sp.stats.nodes
    results["enum"] = timed(enumerate_big, args.enum_runs)

    lib = None
    if library_rows:
        lib_n = len(space_of(EffectSource.from_file(LIBRARY).modules).enumerate())
        lib = (lib_n, [run_child(LIBRARY, None, tmp / "lib", None)[0] for _ in range(args.runs)])

    st = stats["cold"]
    cold_med = statistics.median(cold)
    rel = effect.relative_to(ROOT) if effect.is_relative_to(ROOT) else effect
    print(f"effect: {rel} ({n} variants), targets {', '.join(TARGETS)}; {os.cpu_count()} CPUs, "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"cold build: {st['outputs']} outputs -> {st['distinct_files']} distinct files validated "
          f"({st['validated']}), {st['compiled']} variants compiled; CPU seconds (all processes, median): "
          f"{statistics.median(cold_cpu):.2f} with the pool, {statistics.median(serial_cpu):.2f} with -j 1")
    print("(wall times depend on what else runs; on a shared machine compare CPU seconds and the load)")
    print()
    print(f"{'case':<46} {'median s':>9} {'min':>9} {'max':>9} {'runs':>5}   ratio / target")
    print(row(f"cold build, {n} variants, -j {os.cpu_count()}", cold,
              f"target < 20 s: {'ok' if cold_med < 20 else 'MISSED'}"))
    warm_ratio = cold_med / statistics.median(warm)
    print(row("warm rerun (every entry a cache hit)", warm,
              f"{warm_ratio:.1f}x faster than cold; target >= 20x: {'ok' if warm_ratio >= 20 else 'MISSED'}"))
    print(row("baseline: cold build -j 1 (no pool)", results["serial"],
              f"the pool is {statistics.median(results['serial']) / cold_med:.2f}x faster"))
    enum_med = statistics.median(results["enum"])
    print(row(f"enumerate 2^20 space -> {count['n']} reachable", results["enum"],
              f"{count['nodes']} partial assignments tried of {count['size']} combinations; "
              f"target < 1 s: {'ok' if enum_med < 1 else 'MISSED'}"))
    if lib is not None:
        print(row(f"library/parallax.py, all {lib[0]} variants, cold", lib[1], "(has fewer than 64 variants)"))
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
