"""Split a GPU run that exceeds the device's size limits into tiles, and put the results back.

Only the plumbing changes; what each invocation computes does not:
- fragment runs: the render target is cut into tiles of at most `side` x `side` pixels
  (`side` even, tiles starting at even offsets, so the 2x2 quads, and with them derivatives,
  are those of the whole target; only the last row or column of tiles can be odd, at the
  target's own edge, where the runtimes pad as they always do). Each tile reads its own slice
  of the inputs. An entry whose `position` builtin was left to the runner gets it as an
  explicit input holding the whole target's window position (pixel centre, z = 0.5, w = 1),
  so a tile's pixels see the coordinates they have in the untiled run;
- vertex runs: the lanes are cut into consecutive batches.
A run within the limits is passed through untouched (one call, the same objects).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from shaderkit.runtime.inputs import Prepared

__all__ = ["run_fragment_tiled", "run_lanes_batched"]

Run = Callable[[Prepared], dict[str, np.ndarray]]


def _window_position(y0: int, x0: int, th: int, tw: int) -> np.ndarray:
    out = np.empty((th * tw, 4), np.float32)
    out[:, 0] = np.tile(np.arange(x0, x0 + tw, dtype=np.float32) + np.float32(0.5), th)
    out[:, 1] = np.repeat(np.arange(y0, y0 + th, dtype=np.float32) + np.float32(0.5), tw)
    out[:, 2] = 0.5
    out[:, 3] = 1.0
    return out


def run_fragment_tiled(prep: Prepared, side: int, run: Run) -> dict[str, np.ndarray]:
    """`run(prep)`, over tiles of at most `side` pixels a side when the padded target is larger."""
    if max(prep.padded_target) <= side:
        return run(prep)
    h, w = prep.target
    flat = len(prep.lead) == 1  # (N,) lanes: one row of N pixels
    implicit = [k for k, f in prep.iface.inputs.items() if f.get("builtin") == "position" and k not in prep.inputs]
    grids = {k: a.reshape((h, w) + a.shape[1:]) for k, a in prep.inputs.items()}
    out: dict[str, np.ndarray] = {}
    for y0 in range(0, h, side):
        for x0 in range(0, w, side):
            th, tw = min(side, h - y0), min(side, w - x0)
            inputs = {k: np.ascontiguousarray(g[y0 : y0 + th, x0 : x0 + tw]).reshape((th * tw,) + g.shape[2:])
                      for k, g in grids.items()}
            for k in implicit:
                inputs[k] = _window_position(y0, x0, th, tw)
            part = run(dataclasses.replace(prep, lead=(tw,) if flat else (th, tw), inputs=inputs))
            for k, v in part.items():
                if k not in out:
                    out[k] = np.empty(prep.lead + v.shape[1 if flat else 2 :], v.dtype)
                if flat:
                    out[k][x0 : x0 + tw] = v
                else:
                    out[k][y0 : y0 + th, x0 : x0 + tw] = v
    return out


def run_lanes_batched(prep: Prepared, lanes: int, run: Run) -> dict[str, np.ndarray]:
    """`run(prep)`, in consecutive batches of at most `lanes` invocations when there are more
    (`lanes` = 0: no bound)."""
    n = prep.n
    if lanes <= 0 or n <= lanes:
        return run(prep)
    parts = []
    for c0 in range(0, n, lanes):
        c1 = min(n, c0 + lanes)
        inputs = {k: a[c0:c1] for k, a in prep.inputs.items()}
        parts.append(run(dataclasses.replace(prep, lead=(c1 - c0,), inputs=inputs)))
    return {k: np.concatenate([p[k] for p in parts]).reshape(prep.lead + parts[0][k].shape[1:]) for k in parts[0]}
