"""Wall time of `shaderkit crossval` over every library effect (every variant) at 128x128.

Run: python bench/bench_crossval.py [--runs N] [--size 128]
Target (issue 4): < 60 s on the 2-core development machine (llvmpipe + lavapipe).
Each run is a fresh process (device start, shader compiles and pipeline creation included, as a
user or CI pays them). Baseline in the same run: the same command with `--backend numpy` (the
compile and reference cost alone), so the ratio is what the two drivers add.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def timed(cmd: list[str]) -> tuple[float, dict]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    dt = time.perf_counter() - t
    try:
        data = json.loads(out.stdout)
    except json.JSONDecodeError:
        raise SystemExit(f"crossval printed no JSON (exit {out.returncode}):\n{out.stderr[-2000:]}") from None
    return dt, data


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", type=int, default=128)
    args = ap.parse_args()
    files = sorted(str(p) for p in (ROOT / "library").glob("*.py"))
    base_cmd = [sys.executable, "-m", "shaderkit", "crossval", *files, "--size", str(args.size), "--json"]
    full, numpy_only, last = [], [], {}
    for _ in range(args.runs):
        dt, last = timed(base_cmd)
        full.append(dt)
        dt_np, _ = timed([*base_cmd, "--backend", "numpy"])
        numpy_only.append(dt_np)
    rows = last["rows"]
    verdicts: dict[str, int] = {}
    for r in rows:
        verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
    drivers = sorted({r["driver"] for r in rows if r["backend"] != "numpy" and r["driver"]})
    med, med_np = statistics.median(full), statistics.median(numpy_only)
    print(f"crossval of {len(files)} library files at {args.size}x{args.size}: {len(rows)} rows {verdicts}")
    for d in drivers:
        print(f"  driver: {d}")
    print(f"  all backends : median {med:6.1f} s  (runs: {', '.join(f'{t:.1f}' for t in full)})")
    print(f"  numpy only   : median {med_np:6.1f} s  (runs: {', '.join(f'{t:.1f}' for t in numpy_only)})")
    print(f"  ratio {med / med_np:.2f}x; target < 60 s: {'ok' if med < 60 else 'MISSED'}; ok={last['ok']}")
    return 0 if med < 60 and last["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
