"""The run: every entry point of every variant on every backend, against NumPy.

    shaderkit crossval FILE... [--size N] [--json] [--images DIR] [--backend numpy,glsl,wgsl]
                       [-I DIR] [--option NAME=VALUE]

Deterministic inputs (seeded by effect and entry name; see `make_case`), uniforms at their
defaults, procedural textures; each output compared with the NumPy reference under the
tolerance of the built-in families the entry reaches (`TOLERANCES`, docs/runtime.md). Exit
status: 0 all pass, 1 any failure (a mismatch, NaN/Inf, a driver error, or a backend that
could not start under SHADERKIT_REQUIRE_ALL=1), 2 a malformed command line.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from shaderkit.crossval import BACKENDS
from shaderkit.crossval.backends import Backend, BackendError, start_backends
from shaderkit.crossval.comparison import compare, nonfinite
from shaderkit.crossval.images import variant_tag, write_images
from shaderkit.crossval.inputs import make_case
from shaderkit.crossval.report import Row
from shaderkit.crossval.tolerance import family_of
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.runtime.inputs import check_run_memory

__all__ = ["crossval"]


def crossval(paths: list[str], size: int = 64, backends: list[str] | None = None, include: list[str] | None = None,
             options: dict[str, object] | None = None, images: str | None = None,
             progress: Callable[[Row], None] | None = None, tolerance_scale: float = 1.0) -> list[Row]:
    """Rows for every (effect, variant, entry, backend): NumPy's as `reference`, the others
    compared with it; a backend that could not start gives `skip` rows with the reason.
    `tolerance_scale` multiplies every absolute tolerance (hardware filtering and LOD are
    coarser than llvmpipe's; see docs/runtime.md)."""
    from shaderkit.api import load

    names = list(backends or BACKENDS)
    started, failed = start_backends(names)
    by_name = {b.name: b for b in started}
    rows: list[Row] = []

    def emit(row: Row) -> None:
        rows.append(row)
        if progress is not None:
            progress(row)

    try:
        for path in paths:
            base = load(path, options, include)
            pinned = dict(options or {})
            variants = [v for v in base.option_space() if all(str(v.get(k)).lower() == str(val).lower()
                                                              for k, val in pinned.items())] or [base.options]
            for values in variants:
                effect = base.variant(**values)
                for ep in effect.program.entry_points:
                    _run_entry(effect, ep, values, size, names, by_name, failed, images, emit, tolerance_scale)
    finally:
        for b in started:
            b.close()
    return rows


def _run_entry(effect: Any, ep: ir.EntryPoint, values: dict[str, object], size: int, names: list[str],
               by_name: dict[str, Backend], failed: dict[str, str], images: str | None,
               emit: Callable[[Row], None], tolerance_scale: float = 1.0) -> None:
    lanes = size * size if ep.stage is not ir.Stage.COMPUTE else math.prod(
        -(-s // w) * w for s, w in zip((size, size, 1), ep.workgroup_size, strict=True))
    check_run_memory(effect.program, ep.name, lanes, f"crossval --size {size}, entry {ep.name!r}")  # before make_case
    case = make_case(effect.program, ep.name, size)
    tol = family_of(effect.program, ep.name).scaled(tolerance_scale)
    kw = {"inputs": case.inputs, "textures": case.textures, "grid": case.grid}
    ref: dict[str, np.ndarray] | None = None
    stem = f"{effect.name}.{variant_tag(values)}.{ep.name}"
    common = dict(effect=effect.name, entry=ep.name, stage=case.stage, variant=dict(values), family=tol.family)
    for name in names:
        b = by_name.get(name)
        if b is None:
            emit(Row(**common, backend=name, verdict="skip", reason=failed.get(name, "not started"),
                     unavailable=True))
            continue
        if case.stage not in b.stages:
            emit(Row(**common, backend=name, verdict="skip", driver=b.describe(), reason=b.why_not[case.stage]))
            continue
        t0 = time.perf_counter()
        try:
            out = b.run(effect, ep.name, **kw)
        except (ShaderkitError, BackendError) as exc:
            emit(Row(**common, backend=name, verdict="error", driver=b.describe(), reason=str(exc)))
            continue
        dt = time.perf_counter() - t0
        if name == "numpy":
            ref = out
            bad = sum(nonfinite(v) for k, v in out.items() if k != "discarded")
            emit(Row(**common, backend=name, verdict="NaN" if bad else "reference", driver=b.describe(),
                     reason=f"{bad} NaN/Inf values in the reference" if bad else "", seconds=dt))
            if images:
                write_images(Path(images), f"{stem}.{name}", case.stage, out, None, False)
            continue
        if ref is None:
            emit(Row(**common, backend=name, verdict="skip", driver=b.describe(), seconds=dt,
                     reason="no NumPy reference to compare with (add numpy to --backend)"))
            continue
        btol = b.tolerance(tol, effect.program, ep.name)
        verdict, stats = compare(ref, out, btol)
        floats = [s for s in stats.values() if "max_abs" in s]
        row = Row(**{**common, "family": btol.family}, backend=name, verdict=verdict, driver=b.describe(),
                  outputs=stats, seconds=dt,
                  max_abs=max((s["max_abs"] for s in floats), default=None),
                  p99=max((s["p99"] for s in floats), default=None))
        emit(row)
        if images:
            write_images(Path(images), f"{stem}.{name}", case.stage, out, ref, row.failed)
