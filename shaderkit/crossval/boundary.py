"""Boundary lanes: where a discard or a returned value was decided by a comparison within the
tolerance of its threshold, so float32 rounding on another driver may decide the other way.

The NumPy backend computes every lane; each decision probe (`ir.passes.probes`) is that entry
stopped just before a deciding `if`, returning the comparison's operands, emitted and run on
NumPy with the crossval's own inputs. A lane is at the boundary when, for some probe,
`|left - right| <= atol * max(1, |left|, |right|)`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shaderkit.ir import nodes as ir
from shaderkit.ir.passes.probes import decision_probes

__all__ = ["boundary_lanes"]


def boundary_lanes(program: ir.Program, entry: str, kw: dict[str, Any], atol: float) -> np.ndarray | None:
    """A lead-shaped bool mask of the boundary lanes of `entry` run with `kw`; None when the
    entry has no probed decision."""
    from shaderkit.emit import emit_target
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    near: np.ndarray | None = None
    for i, probe in enumerate(decision_probes(program, entry)):
        module = load_module(emit_target(probe.program, "numpy")[0].emitted, f"{program.effect}_probe_{entry}_{i}")
        out = run_numpy(module, entry, **kw)
        c = out["color"].astype(np.float64)
        left, right = c[..., 0], c[..., 1]
        m = np.abs(left - right) <= atol * np.maximum(1.0, np.maximum(np.abs(left), np.abs(right)))
        if "discarded" in out:
            m &= ~out["discarded"]  # an earlier discard decided this lane, not this comparison
        near = m if near is None else near | m
    return near
