"""One backend's outputs against the NumPy reference: a verdict and per-output statistics."""

from __future__ import annotations

from typing import Any

import numpy as np

from shaderkit.crossval.tolerance import Tolerance
from shaderkit.testing import ulp_diff

__all__ = ["compare", "nonfinite"]


def nonfinite(a: np.ndarray) -> int:
    return int((~np.isfinite(a)).sum()) if a.dtype.kind == "f" else 0


def _lane(flat_index: int, lead: tuple[int, ...]) -> list[int]:
    return [int(i) for i in np.unravel_index(flat_index, lead)]


def _values(a: np.ndarray) -> list[Any]:
    return np.atleast_1d(a).astype(np.float64 if a.dtype.kind == "f" else np.int64).tolist()


def compare(ref: dict[str, np.ndarray], out: dict[str, np.ndarray], tol: Tolerance,
            lead_ndim: int = 2, boundary: np.ndarray | None = None) -> tuple[str, dict[str, Any]]:
    """Verdict and per-output statistics of `out` against the reference `ref`. `lead_ndim`: the
    lane axes leading each output (fragment 2: row, column; vertex 1; compute 3: z, y, x); a
    failing output names its worst lane and both values there, a discard mismatch its first lane.
    `boundary`: lanes (a lead-shaped bool mask) where a comparison deciding a discard or a
    returned value is within the tolerance of its threshold; a mismatch there is counted as
    `boundary`, not a failure."""
    stats: dict[str, Any] = {}
    verdict = "pass"
    alive = None
    if "discarded" in ref:
        dr, do = ref["discarded"], out.get("discarded")
        if do is None or do.shape != dr.shape:
            return "FAIL", {"discarded": {"error": "missing or misshapen discard mask"}}
        mismatch = dr != do
        real = mismatch & ~boundary if boundary is not None else mismatch
        stats["discarded"] = {"differ": int(real.sum()), "of": int(dr.size),
                              "boundary": int((mismatch & ~real).sum())}
        if real.any():
            verdict = "FAIL"
            first = int(np.flatnonzero(real)[0])
            stats["discarded"].update(first=_lane(first, dr.shape), reference=bool(dr.flat[first]),
                                      backend=bool(do.flat[first]))
        alive = ~(dr | do)
    for name, e in ref.items():
        if name == "discarded":
            continue
        a = out.get(name)
        if a is None or a.shape != e.shape or a.dtype.kind != e.dtype.kind:
            got = "missing" if a is None else f"{a.dtype}{a.shape}"
            stats[name] = {"error": f"expected {e.dtype}{e.shape}, got {got}"}
            verdict = "FAIL"
            continue
        lanes = e.shape[:lead_ndim]
        near = None if boundary is None else boundary.reshape(-1)
        if alive is not None:
            lane_ids = np.flatnonzero(alive.reshape(-1))
            a, e = a[alive], e[alive]
        else:  # one row per lane, as the masked arrays have
            lane_ids = np.arange(int(np.prod(lanes)))
            a, e = a.reshape((-1,) + e.shape[lead_ndim:]), e.reshape((-1,) + e.shape[lead_ndim:])
        bad_a, bad_e = nonfinite(a), nonfinite(e)
        if bad_a or bad_e:
            stats[name] = {"nonfinite_backend": bad_a, "nonfinite_reference": bad_e}
            verdict = "NaN"
            continue
        if e.dtype.kind != "f":
            differ = int((a != e).sum())
            err = np.abs(a.astype(np.float64) - e.astype(np.float64))
            stats[name] = {"max_abs": float(err.max(initial=0.0)), "p99": _p99(err), "differ": differ}
            if differ:
                verdict = "FAIL" if verdict != "NaN" else verdict
                stats[name].update(_worst(a, e, err, lane_ids, lanes))
            continue
        err = np.abs(a.astype(np.float64) - e.astype(np.float64))
        ok = tol.ok(a, e)
        at_boundary = 0
        if near is not None:  # a lane whose decision sat at its threshold: tolerated, counted
            lane_near = near[lane_ids].reshape((-1,) + (1,) * (ok.ndim - 1))
            at_boundary = int((~ok.reshape(ok.shape[0], -1).all(-1) & lane_near.reshape(-1)).sum())
            ok = ok | lane_near
        rel = err / np.maximum(1.0, np.abs(e.astype(np.float64)))
        stats[name] = {"max_abs": float(err.max(initial=0.0)), "p99": _p99(err),
                       "max_rel": float(rel.max(initial=0.0)), "max_ulp": int(ulp_diff(a, e).max(initial=0)),
                       "outside": int((~ok).sum()), "boundary": at_boundary}
        if not ok.all():
            verdict = "FAIL" if verdict == "pass" else verdict
            stats[name].update(_worst(a, e, np.where(ok, 0.0, err), lane_ids, lanes))
    return verdict, stats


def _worst(a: np.ndarray, e: np.ndarray, err: np.ndarray, lane_ids: np.ndarray,
           lanes: tuple[int, ...]) -> dict[str, Any]:
    """The lane with the largest error (among those that fail) and both values there."""
    per_lane = err.reshape(err.shape[0], -1).max(-1)
    k = int(np.argmax(per_lane))
    bad_lanes = int((per_lane > 0).sum())
    return {"lanes": bad_lanes, "worst": {"lane": _lane(int(lane_ids[k]), lanes),
                                          "backend": _values(a[k]), "reference": _values(e[k])}}


def _p99(err: np.ndarray) -> float:
    return float(np.percentile(err, 99)) if err.size else 0.0
