"""Render speed: the lab scene at 1280x720 on OpenGL (llvmpipe here), cold process and warm frame.

Run: python bench/bench_render.py [--runs N] [--cold-runs N] [--size WxH] [--backend gl|wgsl] [--json F]
Target (issue 5): the lab at 1280x720 renders in under 2 s on llvmpipe on a 2-core machine.

Measured in the same run, each a median:
- cold: `shaderkit render library/lab.toml -o x.png` as a fresh process (imports, effect
  compile, context, shader JIT, draw, PNG), for the lab and for an empty scene (the baseline:
  process start, imports, context, one clear, PNG);
- warm: one more frame in a process that already rendered one (what an animation pays per
  frame), for the lab and the empty scene;
- stages of one in-process run: scene load (effects compiled), renderer setup (context,
  programs linked, meshes and textures uploaded), first frame (the driver compiles shader
  variants on first use), and the warm frame split per pass (with a finish after each pass).
Mesa keeps compiled shaders in its disk cache (~/.cache/mesa_shader_cache): the cold runs
after the first one hit it, as a user's second run does; `--no-mesa-cache` measures without.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAB = ROOT / "library" / "lab.toml"
EMPTY = "[render]\nsize = [1280, 720]\n"


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def cold(scene: Path, out: Path, args: argparse.Namespace, env: dict[str, str]) -> tuple[float, float]:
    """(wall seconds, CPU seconds) of one fresh `shaderkit render` process. On a shared machine
    the CPU time (user + sys, all threads) is the better guide to an idle machine's wall time."""
    cmd = [sys.executable, "-m", "shaderkit", "render", str(scene), "-o", str(out), "--size", args.size,
           "--backend", args.backend, "-q"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, cwd=ROOT, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def medians(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return median([r[0] for r in runs]), median([r[1] for r in runs])


def stages(scene_path: Path, size: tuple[int, int], backend: str, runs: int) -> dict:
    from shaderkit.render.frames import make_renderer
    from shaderkit.render.scene import load_scene

    t0 = time.perf_counter()
    scene = load_scene(scene_path)
    t1 = time.perf_counter()
    r = make_renderer(scene, size, backend, None)
    t2 = time.perf_counter()
    r.frame(scene.settings.time)
    t3 = time.perf_counter()
    warm = []
    for _ in range(runs):
        t = time.perf_counter()
        r.frame(scene.settings.time)
        warm.append(time.perf_counter() - t)
    per_pass: dict[str, float] = {}
    if hasattr(r, "profile"):
        samples = [r.profile(scene.settings.time) for _ in range(max(3, runs // 2))]
        per_pass = {k: median([s[k] for s in samples]) for k in samples[0]}
    describe = r.describe()
    r.release()
    return {"load": t1 - t0, "setup": t2 - t1, "first_frame": t3 - t2, "warm": median(warm), "per_pass": per_pass,
            "device": describe, "objects": len(scene.objects), "passes": len(scene.passes)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=9, help="warm frames per measurement")
    ap.add_argument("--cold-runs", type=int, default=5, help="fresh processes per scene")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--backend", default="gl")
    ap.add_argument("--no-mesa-cache", action="store_true", help="MESA_SHADER_CACHE_DISABLE=true for the cold runs")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args()
    size = tuple(int(x) for x in args.size.lower().split("x"))
    env = dict(os.environ)
    if args.no_mesa_cache:
        env["MESA_SHADER_CACHE_DISABLE"] = "true"

    with tempfile.TemporaryDirectory() as tmp:
        empty = Path(tmp) / "empty.toml"
        empty.write_text(EMPTY.replace("[1280, 720]", f"[{size[0]}, {size[1]}]"))
        out = Path(tmp) / "x.png"
        cold(LAB, out, args, env)  # fills the grammar and shader caches, as any earlier run would
        cold_lab, cpu_lab = medians([cold(LAB, out, args, env) for _ in range(args.cold_runs)])
        cold_empty, cpu_empty = medians([cold(empty, out, args, env) for _ in range(args.cold_runs)])
        lab = stages(LAB, size, args.backend, args.runs)  # type: ignore[arg-type]
        base = stages(empty, size, args.backend, args.runs)  # type: ignore[arg-type]

    print(f"lab scene: {lab['objects']} objects, {lab['passes']} passes, {args.size}, backend {args.backend}")
    print(f"device: {lab['device']}; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the end; "
          f"medians ({args.cold_runs} cold processes, {args.runs} warm frames)")
    print(f"{'measure':<44} {'lab':>9} {'empty':>9} {'target':>9}")
    print(f"{'cold process (shaderkit render ... -o x.png)':<44} {cold_lab:>8.2f}s {cold_empty:>8.2f}s {'< 2 s':>9}")
    print(f"{'  its CPU time (user + sys, all threads)':<44} {cpu_lab:>8.2f}s {cpu_empty:>8.2f}s")
    print(f"{'warm frame':<44} {lab['warm']:>8.3f}s {base['warm']:>8.3f}s {'< 2 s':>9}")
    print("stages of one in-process run:")
    for k, label in (("load", "scene load (parse TOML, compile effects)"),
                     ("setup", "renderer setup (context, link, uploads)"),
                     ("first_frame", "first frame (driver compiles variants)")):
        print(f"  {label:<42} {lab[k]:>8.3f}s {base[k]:>8.3f}s")
    if lab["per_pass"]:
        passes = {k: v for k, v in lab["per_pass"].items() if "/" not in k}
        draws = sorted(((k, v) for k, v in lab["per_pass"].items() if "/" in k), key=lambda x: -x[1])
        print("warm frame per pass (the driver finishes each draw before the clock stops):")
        for k, v in passes.items():
            print(f"  {k:<42} {v:>8.3f}s")
        print("the most expensive draws (pass/object):")
        for k, v in draws[:6]:
            print(f"  {k:<42} {v:>8.3f}s")
    if args.json:
        Path(args.json).write_text(json.dumps({"size": args.size, "backend": args.backend, "cold_lab": cold_lab,
                                               "cold_lab_cpu": cpu_lab, "cold_empty": cold_empty,
                                               "cold_empty_cpu": cpu_empty, "lab": lab, "empty": base,
                                               "load_average": os.getloadavg()[0]}, indent=2))


if __name__ == "__main__":
    main()
