"""The run: every entry point of every variant on every backend, against NumPy.

    shaderkit crossval FILE... [--size N] [--json] [--images DIR] [--backend numpy,glsl,wgsl]
                       [-I DIR] [--option NAME=VALUE] [--uniform NAME=VALUE] [--texture NAME=FILE]
                       [--tolerance [ENTRY=]ATOL]

Deterministic inputs (seeded by effect and entry name; see `make_case`), uniforms at their
defaults and procedural textures unless the user gives theirs (`UserValues`); each output
compared with the NumPy reference under the tolerance of the built-in families the entry
reaches (`TOLERANCES`, docs/runtime.md) or the user's override. Exit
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
from shaderkit.crossval.boundary import boundary_lanes
from shaderkit.crossval.comparison import compare, nonfinite
from shaderkit.crossval.images import variant_tag, write_images
from shaderkit.crossval.inputs import make_case, quantise
from shaderkit.crossval.report import Row
from shaderkit.crossval.tolerance import family_of
from shaderkit.crossval.user import UserValueError, UserValues, effect_tolerances, known_names
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.runtime.inputs import check_run_memory

__all__ = ["crossval"]


def crossval(paths: list[str], size: int = 64, backends: list[str] | None = None, include: list[str] | None = None,
             options: dict[str, object] | None = None, images: str | None = None,
             progress: Callable[[Row], None] | None = None, tolerance_scale: float = 1.0,
             user: UserValues | None = None) -> list[Row]:
    """Rows for every (effect, variant, entry, backend): NumPy's as `reference`, the others
    compared with it; a backend that could not start gives `skip` rows with the reason.
    `tolerance_scale` multiplies every absolute tolerance (hardware filtering and LOD are
    coarser than llvmpipe's; see docs/runtime.md). `user`: uniforms, textures and tolerance
    overrides to use instead; a uniform or texture no entry reads raises `UserValueError`
    before anything runs."""
    from shaderkit.api import load

    user = user or UserValues()
    bases = [load(path, options, include) for path in paths]
    _check_user_names(bases, user)
    names = list(backends or BACKENDS)
    started, failed = start_backends(names)
    by_name = {b.name: b for b in started}
    rows: list[Row] = []

    def emit(row: Row) -> None:
        rows.append(row)
        if progress is not None:
            progress(row)

    try:
        for base in bases:
            constants = effect_tolerances(base)
            pinned = dict(options or {})
            variants = [v for v in base.option_space() if all(str(v.get(k)).lower() == str(val).lower()
                                                              for k, val in pinned.items())] or [base.options]
            for values in variants:
                effect = base.variant(**values)
                for ep in effect.program.entry_points:
                    _run_entry(effect, ep, values, size, names, by_name, failed, images, emit, tolerance_scale,
                               user, constants)
    finally:
        for b in started:
            b.close()
    return rows


def _run_entry(effect: Any, ep: ir.EntryPoint, values: dict[str, object], size: int, names: list[str],
               by_name: dict[str, Backend], failed: dict[str, str], images: str | None,
               emit: Callable[[Row], None], tolerance_scale: float = 1.0, user: UserValues | None = None,
               constants: dict[str, float] | None = None) -> None:
    user = user or UserValues()
    lanes = size * size if ep.stage is not ir.Stage.COMPUTE else math.prod(
        -(-s // w) * w for s, w in zip((size, size, 1), ep.workgroup_size, strict=True))
    check_run_memory(effect.program, ep.name, lanes, f"crossval --size {size}, entry {ep.name!r}")  # before make_case
    case = make_case(effect.program, ep.name, size)
    family = family_of(effect.program, ep.name)
    override = user.tolerance_for(effect.program, ep.name, family, constants or {})
    tol = override or family.scaled(tolerance_scale)
    kw = {"inputs": case.inputs, "textures": {**case.textures, **user.textures_for(ep)}, "grid": case.grid,
          "uniforms": user.uniforms_for(effect.program, ep)}
    ref: dict[str, np.ndarray] | None = None
    boundary: dict[str | None, np.ndarray | None] = {}  # per texture format, made on the first failure
    quantised: dict[str, tuple[dict[str, np.ndarray], dict[str, Any]]] = {}  # format -> (reference, inputs)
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
        fmt = b.texture_format() if kw["textures"] else None
        if fmt is not None:  # the reference samples what this driver stored (docs/runtime.md)
            if fmt not in quantised:
                qkw = {**kw, "textures": {t: quantise(a, fmt) for t, a in kw["textures"].items()}}
                quantised[fmt] = (by_name["numpy"].run(effect, ep.name, **qkw), qkw)
            ref_b, kw_b = quantised[fmt]
        else:
            ref_b, kw_b = ref, kw
        btol = tol if override is not None else b.tolerance(tol, effect.program, ep.name)
        lead_ndim = {"fragment": 2, "vertex": 1, "compute": 3}[case.stage]
        verdict, stats = compare(ref_b, out, btol, lead_ndim)
        if verdict == "FAIL" and case.stage == "fragment":  # at a discard/branch threshold?
            if fmt not in boundary:
                boundary[fmt] = boundary_lanes(effect.program, ep.name, kw_b, btol.atol)
            if boundary[fmt] is not None:
                verdict, stats = compare(ref_b, out, btol, lead_ndim, boundary[fmt])
        at_boundary = max((s.get("boundary", 0) for s in stats.values()), default=0)
        floats = [s for s in stats.values() if "max_abs" in s]
        row = Row(**{**common, "family": btol.family}, backend=name, verdict=verdict, driver=b.describe(),
                  outputs=stats, seconds=dt, boundary=at_boundary,
                  reason=why_failed(stats, btol) if verdict != "pass" else _boundary_text(stats),
                  max_abs=max((s["max_abs"] for s in floats), default=None),
                  p99=max((s["p99"] for s in floats), default=None))
        emit(row)
        if images:
            write_images(Path(images), f"{stem}.{name}", case.stage, out, ref_b, row.failed or at_boundary > 0,
                         boundary.get(fmt))


def _check_user_names(effects: list[Any], user: UserValues) -> None:
    """Every --uniform and --texture name is read by some entry of some variant."""
    if not user.uniforms and not user.textures:
        return
    known: dict[str, set[str]] = {"uniform": set(), "texture": set()}
    for base in effects:
        for values in base.option_space() or [base.options]:
            program = base.variant(**values).program
            for kind, found in known_names(program).items():
                known[kind] |= found
            for ep in program.entry_points:
                user.uniforms_for(program, ep)  # marks what it uses; a bad value raises here
                user.textures_for(ep)
    problems = user.unused(known)
    if problems:
        raise UserValueError("\n".join(problems))


def _lane_text(lane: list[int]) -> str:
    if len(lane) == 2:
        return f"row {lane[0]} column {lane[1]}"
    if len(lane) == 3:
        return f"z {lane[0]} y {lane[1]} x {lane[2]}"
    return f"invocation {lane[0]}"


def _vec(v: list[Any]) -> str:
    text = ", ".join(f"{x:.6g}" if isinstance(x, float) else str(x) for x in v)
    return text if len(v) == 1 else f"({text})"


def _boundary_text(stats: dict[str, Any]) -> str:
    parts = [f"{name}: {s['boundary']} boundary lanes (a discard or branch within the tolerance of its threshold)"
             for name, s in stats.items() if s.get("boundary")]
    return "\n".join(parts)


def why_failed(stats: dict[str, Any], tol: Any) -> str:
    """Why a row failed, one line per output: how many lanes, the worst lane and both values,
    discards that differ."""
    parts = []
    for name, s in stats.items():
        if "error" in s:
            parts.append(f"{name}: {s['error']}")
        elif name == "discarded" and s.get("differ"):
            parts.append(f"discarded: {s['differ']} of {s['of']} lanes differ (first at {_lane_text(s['first'])}: "
                         f"reference {'discards' if s['reference'] else 'keeps'}, backend "
                         f"{'discards' if s['backend'] else 'keeps'})"
                         + (f"; {s['boundary']} more at the threshold (boundary)" if s.get("boundary") else ""))
        elif "nonfinite_backend" in s:
            parts.append(f"{name}: NaN/Inf in {s['nonfinite_backend']} backend and {s['nonfinite_reference']} "
                         "reference values")
        elif "worst" in s:
            w = s["worst"]
            bound = f" outside {tol.atol:g}" if "outside" in s else " differ"
            parts.append(f"{name}: {s['lanes']} lanes{bound}; worst at {_lane_text(w['lane'])}: "
                         f"got {_vec(w['backend'])}, reference {_vec(w['reference'])}")
    return "\n".join(parts)
