"""One backend's outputs against the NumPy reference: a verdict and per-output statistics."""

from __future__ import annotations

from typing import Any

import numpy as np

from shaderkit.crossval.tolerance import Tolerance
from shaderkit.testing import ulp_diff

__all__ = ["compare", "nonfinite"]


def nonfinite(a: np.ndarray) -> int:
    return int((~np.isfinite(a)).sum()) if a.dtype.kind == "f" else 0


def compare(ref: dict[str, np.ndarray], out: dict[str, np.ndarray], tol: Tolerance) -> tuple[str, dict[str, Any]]:
    """Verdict and per-output statistics of `out` against the reference `ref`."""
    stats: dict[str, Any] = {}
    verdict = "pass"
    alive = None
    if "discarded" in ref:
        dr, do = ref["discarded"], out.get("discarded")
        if do is None or do.shape != dr.shape:
            return "FAIL", {"discarded": {"error": "missing or misshapen discard mask"}}
        differ = int((dr != do).sum())
        stats["discarded"] = {"differ": differ, "of": int(dr.size)}
        if differ:
            verdict = "FAIL"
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
        if alive is not None:
            a, e = a[alive], e[alive]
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
            continue
        err = np.abs(a.astype(np.float64) - e.astype(np.float64))
        ok = tol.ok(a, e)
        rel = err / np.maximum(1.0, np.abs(e.astype(np.float64)))
        stats[name] = {"max_abs": float(err.max(initial=0.0)), "p99": _p99(err),
                       "max_rel": float(rel.max(initial=0.0)), "max_ulp": int(ulp_diff(a, e).max(initial=0)),
                       "outside": int((~ok).sum())}
        if not ok.all() and verdict == "pass":
            verdict = "FAIL"
    return verdict, stats


def _p99(err: np.ndarray) -> float:
    return float(np.percentile(err, 99)) if err.size else 0.0
