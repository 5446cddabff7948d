"""Prototypes of the backend/runtime changes proposed in docs/numpy.md, for measurement only.

Nothing here is used by shaderkit: each patch swaps a function of `shaderkit.runtime.npshader`
(or edits the emitted module text) inside this process, so the proposal can be timed against
the unpatched generated code and the hand-written baseline in one run, with the outputs
checked to stay identical. The real change belongs in `npshader.py` / `backends/numpy.py`.

lodplan, channels and scalarpow are now what the runtime and the backend do themselves
(`npshader._lod_plan`, plane-by-plane reads, splat constants emitted as scalars; see
docs/numpy.md), so "as emitted" already has them: the patches below replace the built-in
versions with these first prototypes (scalarpow finds nothing left to replace).

Run: python bench/handwritten/proposals.py pom --runs 5 --configs ,lodplan
     python bench/handwritten/proposals.py crt --runs 5 --configs ,scalarpow,channels,scalarpow+channels

Patches (join with `+`; an empty config is the code as emitted):
- lodplan: `_sample` with a per-lane LOD computes the mip weights and each level's lanes and
  weights once per LOD array (cached by identity), not at every read;
- channels: multi-channel reads gather and filter only the swizzled channels (a cached
  contiguous copy per level and channel set) and `_assemble` returns that array as it is;
- scalarpow: the emitted `sk.vec3(2.2, 2.2, 2.2)` / `sk.vec3(0.45454544, ...)` pow exponents
  become `np.float32` scalars (what the backend would emit for a splat constant);
- compact78: `LoopLanes` compacts at 7/8 of the lanes active instead of 1/2;
- leave78: compact78, with compaction storing only the lanes that leave (not every current lane).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import weakref
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import bench_numpy as bench  # noqa: E402

from shaderkit.backends.common import Emitted  # noqa: E402
from shaderkit.runtime import npshader as sk  # noqa: E402
from shaderkit.runtime.numpy_runner import load_module  # noqa: E402

F32 = np.float32
_ORIG = {n: getattr(sk, n) for n in ("_sample", "_take", "_assemble")}
_ORIG_WORTH = sk.LoopLanes.worth_compacting
_ORIG_COMPACT = sk.LoopLanes.compact
_plans: dict = {}


def _plan(lod_obj, lod_l, q, filt):
    key = (id(lod_obj), q, filt)
    hit = _plans.get(key)
    if hit is not None and hit[0]() is lod_obj:
        return hit[1]
    k0, k1, f = sk._mip_weights(lod_l, q, filt)
    kmin, kmax = int(k0.min()), int(k1.max())
    g = sk._ONE - f
    n = lod_l.shape[0]
    levels = []
    for k in range(kmin, kmax + 1):
        w = np.where(k0 == k, g, sk._ZERO)
        w += np.where((k1 == k) & (k1 != k0), f, sk._ZERO)
        idx = np.flatnonzero(w)
        if idx.size:
            levels.append((k, None if idx.size == n else idx, w if idx.size == n else w[idx]))
    plan = (kmin, kmax, levels)
    if len(_plans) > 8:
        _plans.clear()
    _plans[key] = (weakref.ref(lod_obj), plan)
    return plan


def sample_with_plan(tex, uv, lod, swizzle):
    uv = np.asarray(uv, F32)
    lod = np.asarray(lod, F32)
    if lod.size == 1 or tex._data.level_count() == 1:
        return _ORIG["_sample"](tex, uv, lod, swizzle)
    want, scalar = sk._parse_swizzle(swizzle)
    lead = np.broadcast_shapes(uv.shape[:-1], lod.shape)
    data = tex._data
    q = data.level_count() - 1
    n = int(np.prod(lead))
    u = np.broadcast_to(uv[..., 0], lead).reshape(n)
    v = np.broadcast_to(uv[..., 1], lead).reshape(n)
    filt, wrap = tex.filter, tex.wrap
    kmin, kmax, levels = _plan(lod, np.broadcast_to(lod, lead).reshape(n), q, filt)
    if kmin == kmax:
        return sk._assemble(lead, want, scalar, tex.channels,
                            lambda chans: sk._filter_level(data, kmin, u, v, filt, wrap, chans))

    def fetch_lanes(chans):
        out = np.zeros((n,) if len(chans) == 1 else (n, len(chans)), F32)
        for k, idx, w in levels:
            ww = w if len(chans) == 1 else w[:, None]
            if idx is None:
                out += sk._filter_level(data, k, u, v, filt, wrap, chans) * ww
            else:
                out[idx] += sk._filter_level(data, k, u[idx], v[idx], filt, wrap, chans) * ww
        return out

    return sk._assemble(lead, want, scalar, tex.channels, fetch_lanes)


def take_channels(data, k, idx, chans):
    if len(chans) == 1:
        return data.plane(k, chans[0]).take(idx)
    if chans == tuple(range(data.image.shape[2])):
        return data.flat(k).take(idx, axis=0)
    sub = data._planes.get((k, chans))
    if sub is None:
        sub = data._planes[(k, chans)] = np.ascontiguousarray(data.flat(k)[:, list(chans)])
    return sub.take(idx, axis=0)


def assemble_direct(lead, want, scalar, have, fetch):
    if not scalar and len(want) > 1 and all(c < have for c in want) and len(set(want)) == len(want):
        return fetch(tuple(want)).reshape((lead or (1,)) + (len(want),))
    return _ORIG["_assemble"](lead, want, scalar, have, fetch)


def worth_at_seven_eighths(self, mask):
    m = np.asarray(mask)
    if m.ndim == 0 or m.shape[0] < self.MIN_LANES:
        return False
    return 8 * int(np.count_nonzero(m)) <= 7 * m.shape[0]


def compact_storing_leavers(self, mask, written, read):
    if self.idx is None:
        return _ORIG_COMPACT(self, mask, written, read)
    size = mask.shape[0]
    keep = np.flatnonzero(mask)
    leave = np.flatnonzero(~mask)
    for j, v in enumerate(written):
        if not self.owned[j]:
            self.full_w[j] = sk._owned(self.full_w[j], self.n)
            self.owned[j] = True
        sk._scatter(self.full_w[j], self.idx[leave], sk._gather(v, leave, size))
    self.idx = self.idx[keep]
    return (tuple(sk._gather(v, keep, size) for v in (mask, *written)),
            tuple(sk._gather(v, keep, size) for v in read))


def configure(kernel: bench.Kernel, patches: list[str]) -> None:
    sk._sample = sample_with_plan if "lodplan" in patches else _ORIG["_sample"]
    sk._take = take_channels if "channels" in patches else _ORIG["_take"]
    sk._assemble = assemble_direct if "channels" in patches else _ORIG["_assemble"]
    early = "compact78" in patches or "leave78" in patches
    sk.LoopLanes.worth_compacting = worth_at_seven_eighths if early else _ORIG_WORTH
    sk.LoopLanes.compact = compact_storing_leavers if "leave78" in patches else _ORIG_COMPACT
    _plans.clear()
    em = kernel.effect.outputs("numpy")[0].emitted
    text = em.text
    if "scalarpow" in patches:
        text = text.replace("sk.vec3(2.2, 2.2, 2.2)", "np.float32(2.2)")
        text = text.replace("sk.vec3(0.45454544, 0.45454544, 0.45454544)", "np.float32(0.45454544)")
    name = f"proposal_{kernel.name.replace('-', '_')}_{'_'.join(patches) or 'none'}"
    kernel.effect._numpy_module = load_module(Emitted(text, em.source_map), name)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("kernel", help="pom, pom-direct, crt or crt-direct")
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--configs", default=",lodplan", help="comma-separated; patches joined with +")
    args = ap.parse_args()
    configs = [tuple(c.split("+")) if c else () for c in args.configs.split(",")]
    k = bench.Kernel(args.kernel, args.size)
    ref = k.hand()
    for c in configs:  # warm up, and check that the output is unchanged
        configure(k, list(c))
        print(f"{'+'.join(c) or 'as emitted'}: max |generated - hand| = {float(np.abs(k.generated() - ref).max())}")
    times: dict[tuple, list[float]] = {c: [] for c in configs}
    th: list[float] = []
    for _ in range(args.runs):
        th.append(bench.timed(k.hand))
        for c in configs:
            configure(k, list(c))
            times[c].append(bench.timed(k.generated))
    mh = statistics.median(th)
    print(f"{k.name} {args.size}x{args.size}: hand median {mh * 1e3:.0f} ms ({' '.join(f'{t * 1e3:.0f}' for t in th)})")
    for c, ts in times.items():
        m = statistics.median(ts)
        print(f"  {'+'.join(c) or 'as emitted':24s} {m * 1e3:7.0f} ms  x{m / mh:.2f} of hand   "
              f"({' '.join(f'{t * 1e3:.0f}' for t in ts)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
