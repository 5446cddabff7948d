"""The NumPy backend against hand-written NumPy (issue 3): time and peak memory.

Run: python bench/bench_numpy.py [--size 1024] [--runs 5] [--kernels pom,crt] [--rss] [--profile]

Kernels, each over size x size fragment invocations (1024 x 1024 by default):
- pom: `library/parallax.py`, `parallax_fs` with METHOD=2 (parallax occlusion mapping) and
  LAYERS=32 (an option value, so no extra effect is needed), a perspective floor
  (`bench/handwritten/scenes.py`: the mip level varies per lane, 0 ... ~4.6), 512x512 textures;
- crt: `library/crt.py`, `crt_fs` (defaults: MASK=2, CURVED=True), a 320x240 RGBA picture;
- pom-direct, crt-direct (not in the default list): the same generated runs against hand
  versions closer to the generated code's structure: POM without sorting the lanes by mip
  level (per-level index lists, rebuilt at each compaction), CRT with the effect's own loop
  structure (column weights per row, coordinates per texel). They show how much of the gap
  is the hand versions' lane sorting and loop-invariant hoisting.

"generated" is the public API, `Effect.run(entry, backend="numpy", inputs=..., uniforms=...,
textures=...)`: the runner's checks, the module's entry wrapper and the body, everything a
user pays. "runner + wrapper alone" is what the runner and the entry wrapper cost on their own:
the same call with the body replaced by a constant (an upper bound: the wrapper then also
broadcasts that constant to N lanes). Textures are `npshader.Texture` objects made once, and
the baselines' textures are prepared once (`prepare`), so neither side pays for mip chains
or layout copies inside the timed call (both are per-texture, like an upload).
"hand" is `bench/handwritten/pom.py` / `crt.py`. Both run once untimed first (their outputs
are compared: max abs error), then `--runs` times each, interleaved (generated, hand, hand,
generated, ...), so load from elsewhere on the machine hits both alike; medians.

Peak memory: `tracemalloc`'s peak over one call (NumPy reports its array allocations to
tracemalloc), measured in separate, untimed calls. `--rss` also runs each kernel once in a
fresh subprocess (inputs loaded from .npz, textures prepared and warmed first) and reports
how far the resident set grew over the call: the peak (`VmHWM` in `/proc/self/status`, reset
to the current size just before the call through `/proc/self/clear_refs`; Linux) minus the
size before. glibc's
mmap threshold is fixed at 128 KiB there, so freed arrays leave the resident set instead of
staying in the heap for reuse.

Targets: generated time <= 1.25 x hand, generated peak memory <= 2 x hand.
`--profile` times every line of the generated module and of `shaderkit/runtime/npshader.py`
(exclusive time, one call per kernel) and prints the most expensive lines.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ATOL = 1e-5  # what tests/test_numpy_bench_baselines.py allows between the two versions
sys.path.insert(0, str(ROOT))

import shaderkit  # noqa: E402
from bench.handwritten import crt as hand_crt  # noqa: E402
from bench.handwritten import pom as hand_pom  # noqa: E402
from bench.handwritten.scenes import crt_scene, pom_scene  # noqa: E402
from shaderkit.runtime import npshader as sk  # noqa: E402


class Kernel:
    """One benchmark: the effect's entry through `Effect.run`, and its hand-written twin."""

    def __init__(self, name: str, size: int, inputs=None, textures=None) -> None:
        self.name = name
        self.size = size
        scene_size = size if inputs is None else 2  # (given inputs: only the uniforms are needed)
        if name in ("pom", "pom-direct"):
            self.effect = shaderkit.load(ROOT / "library" / "parallax.py", {"METHOD": 2, "LAYERS": 32})
            self.entry, wrap = "parallax_fs", "repeat"
            scene = pom_scene(scene_size)
        elif name in ("crt", "crt-direct"):
            self.effect = shaderkit.load(ROOT / "library" / "crt.py")
            self.entry, wrap = "crt_fs", "clamp"
            scene = crt_scene(scene_size)
        else:
            raise SystemExit(f"unknown kernel {name!r}: pom, pom-direct, crt or crt-direct")
        self.inputs, self.uniforms, self.images = scene
        if inputs is not None:
            self.inputs, self.images = inputs, textures
        self.textures = {k: sk.Texture(v, "linear", wrap) for k, v in self.images.items()}
        if name.startswith("pom"):
            self.hand_tex = hand_pom.prepare(self.images["height_map"], self.images["color_map"])
        else:
            self.hand_tex = hand_crt.prepare(self.images["screen"])

    def generated(self) -> np.ndarray:
        return self.effect.run(self.entry, backend="numpy", inputs=self.inputs, uniforms=self.uniforms,
                               textures=self.textures)["color"]

    def hand(self) -> np.ndarray:
        i = self.inputs
        if self.name.startswith("pom"):
            return hand_pom.parallax_fs(i["uv"], i["eye_ts"], i["light_ts"], *self.hand_tex, self.uniforms,
                                        sort_lanes=self.name == "pom")
        return hand_crt.crt_fs(i["uv"], self.hand_tex, self.uniforms, hoist=self.name == "crt")

    def wrapper_only(self) -> float:
        """Seconds for `Effect.run` with the body replaced by a constant (median of 5)."""
        mod = self.effect.numpy_module()
        body_name = f"{self.entry}_body"
        body = getattr(mod, body_name)
        setattr(mod, body_name, lambda *a, **k: np.zeros((1, 4), np.float32))
        try:
            return statistics.median(timed(self.generated) for _ in range(5))
        finally:
            setattr(mod, body_name, body)



def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def traced_peak(fn) -> int:
    """Peak bytes allocated (and reported to tracemalloc) during one call of `fn`."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _rss_now_kb() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def _peak_rss_kb() -> int:
    """VmHWM: this image's peak resident set (not `ru_maxrss`, which also counts the
    pre-exec image a subprocess was forked from, i.e. the parent's size)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    raise RuntimeError("no VmHWM in /proc/self/status")


def rss_child(kernel: str, which: str, size: int, data: str) -> None:
    """(In a subprocess.) Print the peak-RSS growth, in kB, over one call."""
    z = np.load(data)
    inputs = {k[3:]: z[k] for k in z.files if k.startswith("in_")}
    textures = {k[4:]: z[k] for k in z.files if k.startswith("tex_")}
    k = Kernel(kernel, size, inputs, textures)
    small = Kernel(kernel, 2, {n: a[:2, :2] for n, a in inputs.items()}, textures)  # warm the texture
    small.textures, small.hand_tex = k.textures, k.hand_tex  # caches (mip chains) on a tiny grid
    (small.generated if which == "generated" else small.hand)()
    fn = k.generated if which == "generated" else k.hand
    with open("/proc/self/clear_refs", "w") as f:  # Linux: reset the peak (VmHWM, ru_maxrss) to now
        f.write("5")
    before = _rss_now_kb()
    fn()
    print(max(0, _peak_rss_kb() - before))


def rss_peaks(k: Kernel) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as d:
        data = os.path.join(d, "data.npz")
        np.savez(data, **{f"in_{n}": v for n, v in k.inputs.items()},
                 **{f"tex_{n}": v for n, v in k.images.items()})
        out = []
        for which in ("generated", "hand"):
            # a fixed mmap threshold: glibc then maps every large array and unmaps it when freed,
            # instead of keeping freed memory in the heap for reuse (which hides the growth)
            env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "131072"}
            r = subprocess.run([sys.executable, __file__, "--rss-child", k.name, which, str(k.size), data],
                               capture_output=True, text=True, check=True, env=env)
            out.append(int(r.stdout.split()[-1]) / 1024)
        return out[0], out[1]


# ---------------------------------------------------------------------------------------------
# --profile: exclusive time per source line of the generated module and of npshader


def line_profile(fn, files: tuple[str, ...]) -> dict[tuple[str, int], float]:
    acc: dict[tuple[str, int], float] = defaultdict(float)
    state = {"key": None, "t": time.perf_counter()}

    def charge(new_key):
        now = time.perf_counter()
        if state["key"] is not None:
            acc[state["key"]] += now - state["t"]
        state["key"], state["t"] = new_key, now

    def local(frame, event, arg):
        if event == "line":
            charge((frame.f_code.co_filename, frame.f_lineno))
        elif event == "return":
            back = frame.f_back
            charge((back.f_code.co_filename, back.f_lineno) if back and back.f_code.co_filename.startswith(files)
                   else None)
        return local

    def glob(frame, event, arg):
        if frame.f_code.co_filename.startswith(files):
            charge((frame.f_code.co_filename, frame.f_lineno))
            return local
        return None

    sys.settrace(glob)
    try:
        fn()
    finally:
        sys.settrace(None)
        charge(None)
    return acc


def print_profile(k: Kernel, top: int = 25) -> None:
    import linecache

    mod = k.effect.numpy_module()
    gen_file = mod.__file__
    files = (gen_file, sk.__file__)
    k.generated()
    acc = line_profile(k.generated, files)
    total = sum(acc.values())
    print(f"\n--profile {k.name}: {total * 1e3:.0f} ms traced, exclusive time per line")
    for (f, line), t in sorted(acc.items(), key=lambda kv: -kv[1])[:top]:
        where = "gen" if f == gen_file else "npshader"
        text = linecache.getline(f, line).strip()
        print(f"{t * 1e3:8.0f} ms {100 * t / total:5.1f}%  {where}:{line:<5d} {text[:110]}")


# ---------------------------------------------------------------------------------------------


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--rss-child":
        rss_child(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5])
        return 0
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--kernels", default="pom,crt")
    ap.add_argument("--rss", action="store_true", help="also peak-RSS growth in a subprocess per kernel")
    ap.add_argument("--profile", action="store_true", help="line times of the generated code, then exit")
    args = ap.parse_args()

    kernels = [Kernel(name, args.size) for name in args.kernels.split(",")]
    if args.profile:
        for k in kernels:
            print_profile(k)
        return 0
    rows = []
    ok = True
    for k in kernels:
        g, h = k.generated(), k.hand()  # warm-up; the two must agree
        err = float(np.abs(g.astype(np.float64) - h).max())
        del g, h
        tg, th = [], []
        for r in range(args.runs):
            pair = [(tg, k.generated), (th, k.hand)]
            for times, fn in pair if r % 2 == 0 else pair[::-1]:
                times.append(timed(fn))
        wrap = k.wrapper_only()
        mg, mh = traced_peak(k.generated) / 2**20, traced_peak(k.hand) / 2**20
        rss = rss_peaks(k) if args.rss else None
        mdg, mdh = statistics.median(tg), statistics.median(th)
        rows.append((k, mdg, mdh, mg, mh, len(tg), err, wrap, rss, tg, th))
        ok &= mdg / mdh <= 1.25 and mg / mh <= 2.0

    print(f"\nNumPy backend vs hand-written NumPy, {args.size}x{args.size} invocations, medians of "
          f"{args.runs} interleaved runs; peak = tracemalloc peak over one call")
    head = ("kernel", "generated ms", "hand ms", "time ratio", "generated peak MB", "hand peak MB",
            "memory ratio", "runs")
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" for _ in head) + "|")
    for k, mdg, mdh, mg, mh, n, *_ in rows:
        print(f"| {k.name} | {mdg * 1e3:.0f} | {mdh * 1e3:.0f} | {mdg / mdh:.2f} | {mg:.0f} | {mh:.0f} | "
              f"{mg / mh:.2f} | {n} |")
    print()
    for k, mdg, _, _, _, _, err, wrap, rss, tg, th in rows:
        print(f"{k.name}: max |generated - hand| = {err:.3g}; runner + wrapper alone {wrap * 1e3:.1f} ms "
              f"({100 * wrap / mdg:.2f}% of the generated median)")
        print(f"  generated runs ms: {' '.join(f'{t * 1e3:.0f}' for t in tg)}")
        print(f"  hand runs ms:      {' '.join(f'{t * 1e3:.0f}' for t in th)}")
        ratios = [a / b for a, b in zip(tg, th, strict=True)]
        print(f"  per-run ratios:    {' '.join(f'{r:.2f}' for r in ratios)} (median {statistics.median(ratios):.2f}: "
              "each pair ran back to back, so this is the least noisy figure)")
        if rss is not None:
            print(f"  peak RSS growth over one call (subprocess): generated {rss[0]:.0f} MB, hand {rss[1]:.0f} MB, "
                  f"ratio {rss[0] / max(rss[1], 1e-9):.2f}")
    print(f"\ntargets (time <= 1.25x, peak memory <= 2x): {'met' if ok else 'NOT met'}")
    wrong = [k.name for k, *_, err, _wrap, _rss, _tg, _th in rows if not err <= ATOL]
    if wrong:  # a faster wrong answer is no answer: the comparison above would mean nothing
        print(f"error: generated and hand-written outputs differ by more than {ATOL:g}: {', '.join(wrong)}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
