"""Per-call overhead of running an entry point on the real drivers, after the first call.

Run: python bench/bench_runtime.py [--runs N] [--size 64] [--effect library/crt.py --entry crt_fs]
Target (issue 4): a 64x64 fragment run on GL and on WebGPU < 20 ms median after the first call.
Baseline measured in the same process: the NumPy reference run of the same entry and inputs
(ratios below are against it). The first call (context / device start, compile, pipeline) is
reported separately: it is paid once per process and per shader. Last, what thread safety costs
a call (docs/runtime.md "Threads"): the GL runtime's owner-thread hand-off and the WebGPU lock,
timed around an empty job.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

from timing import median_ms  # bench/timing.py (this script's folder is on the path)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def first_ms(fn: Callable[[], object]) -> float:
    t = time.perf_counter()
    fn()
    return (time.perf_counter() - t) * 1000


def _noop() -> None:
    pass


def median_us(fn: Callable[[], object], n: int) -> float:
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return sorted(times)[n // 2] * 1e6


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--effect", default=str(ROOT / "library" / "crt.py"))
    ap.add_argument("--entry", default="crt_fs")
    args = ap.parse_args()

    if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
        from shaderkit.validate import naga

        naga.configure_backends(["Vulkan"])  # moderngl shares the process
    from shaderkit.api import load
    from shaderkit.crossval import make_case
    from shaderkit.runtime import gl, webgpu
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    effect = load(args.effect)
    case = make_case(effect.program, args.entry, args.size)
    kw = {"inputs": case.inputs, "textures": case.textures, "grid": case.grid}
    module = load_module(effect.outputs("numpy")[0].emitted, f"{effect.name}_bench")
    runners: dict[str, Callable[[], object]] = {"numpy": lambda: run_numpy(module, args.entry, **kw)}
    drivers = {"numpy": "NumPy (reference)"}
    for name, mod, run in (("glsl", gl, gl.run_gl), ("wgsl", webgpu, webgpu.run_webgpu)):
        reason = mod.unavailable_reason()
        if reason is not None:
            print(f"{name}: skipped ({reason})")
            continue
        runners[name] = (lambda run=run: run(effect.program, args.entry, **kw))
        drivers[name] = mod.describe()

    print(f"{effect.name}.{args.entry} ({case.stage}), {args.size}x{args.size}, median of {args.runs} runs")
    results = {}
    for name, fn in runners.items():
        cold = first_ms(fn)
        results[name] = median_ms(fn, args.runs)
        print(f"  {name:<6} first call {cold:8.1f} ms   then {results[name]:7.2f} ms / run   [{drivers[name]}]")
    # what thread safety costs a call: the GL owner-thread hand-off, the WebGPU lock (an empty job)
    hops = {"glsl": lambda: gl._on_gl(_noop), "wgsl": lambda: webgpu._locked(_noop)}
    for name, hop in hops.items():
        if name in results:
            print(f"  {name} thread-safety cost {median_us(hop, 2000):6.1f} us / call "
                  f"({'owner-thread hand-off' if name == 'glsl' else 'lock'})")
    base = results["numpy"]
    ok = True
    for name in ("glsl", "wgsl"):
        if name in results:
            within = results[name] < 20.0
            ok &= within
            print(f"  {name} / numpy = {results[name] / base:.2f}x   target < 20 ms: {'ok' if within else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
