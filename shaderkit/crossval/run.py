"""`shaderkit crossval`: every entry point of every variant on every backend, against NumPy.

    shaderkit crossval FILE... [--size N] [--json] [--images DIR] [--backend numpy,glsl,wgsl]
                       [-I DIR] [--option NAME=VALUE]

Deterministic inputs (seeded by effect and entry name; see `make_case`), uniforms at their
defaults, procedural textures; each output compared with the NumPy reference under the
tolerance of the built-in families the entry reaches (`TOLERANCES`, docs/runtime.md). Exit
status: 0 all pass, 1 any failure (a mismatch, NaN/Inf, a driver error, or a backend that
could not start under SHADERKIT_REQUIRE_ALL=1), 2 a malformed command line.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shaderkit.crossval_command import BACKENDS  # one list for the CLI and the runs
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, StructType, Vector, kind_of
from shaderkit.ir.walk import body_expressions
from shaderkit.testing import checker, ulp_diff, value_noise

__all__ = ["BACKENDS", "TOLERANCES", "Case", "Row", "Tolerance", "crossval", "family_of", "make_case"]


# ---------------------------------------------------------------------------------------------
# Tolerances per built-in family (docs/runtime.md has the measurements behind each number)


@dataclass(frozen=True)
class Tolerance:
    """An element passes when `|a - e| <= atol * max(1, |e|)` or it is within `ulps` float32
    steps; integer and bool outputs must be equal."""

    family: str
    atol: float
    ulps: int

    def ok(self, a: np.ndarray, e: np.ndarray) -> np.ndarray:
        err = np.abs(a.astype(np.float64) - e.astype(np.float64))
        return (err <= self.atol * np.maximum(1.0, np.abs(e.astype(np.float64)))) | (
            ulp_diff(a, e) <= self.ulps)


    def scaled(self, factor: float) -> Tolerance:
        return Tolerance(self.family, self.atol * factor, self.ulps)


# Ordered loosest last: an entry gets the loosest family it reaches.
TOLERANCES: dict[str, Tolerance] = {
    "arithmetic": Tolerance("arithmetic", 1e-5, 8),
    "texture": Tolerance("texture", 2e-4, 16),
    "transcendental": Tolerance("transcendental", 5e-4, 64),
    "derivative": Tolerance("derivative", 2e-3, 64),
    "fract": Tolerance("fract", 5e-3, 64),
    "implicit-lod": Tolerance("implicit-lod", 2e-2, 64),
}
HALF_TEXTURES = 2e-3  # floor for texture-reading entries when textures are rgba16float
TRANSCENDENTAL = frozenset("sin cos tan asin acos atan atan2 exp exp2 log log2 pow inversesqrt".split())
DERIVATIVE = frozenset(("dpdx", "dpdy", "fwidth"))
IMPLICIT_LOD = frozenset(("sample",))  # the driver's LOD from quad derivatives (approximate log2)
TEXTURE = frozenset(("sample_lod", "texel_fetch"))
FRACT = frozenset(("fract", "mod"))  # and float `%` / `//`: they keep the absolute error of big values


def family_of(program: ir.Program, entry: str) -> Tolerance:
    """The loosest family among the built-ins `entry` and the helpers it reaches call."""
    e = program.entry(entry)
    bodies = [e.body] + [program.function(f).body for f in e.functions]
    found = {"arithmetic"}
    floor_ops = (ir.BinaryOp.FLOOR_MOD, ir.BinaryOp.FLOOR_DIV)
    for body in bodies:
        for x in body_expressions(body):
            if isinstance(x, ir.BuiltinCall):
                for fam, names in (("derivative", DERIVATIVE), ("transcendental", TRANSCENDENTAL),
                                   ("texture", TEXTURE), ("fract", FRACT), ("implicit-lod", IMPLICIT_LOD)):
                    if x.name in names:
                        found.add(fam)
            elif isinstance(x, ir.Binary) and x.op is ir.BinaryOp.POW:
                found.add("transcendental")
            elif isinstance(x, ir.Binary) and x.op in floor_ops and kind_of(x.type) is Kind.FLOAT:
                found.add("fract")
    order = list(TOLERANCES)
    return TOLERANCES[max(found, key=order.index)]


# ---------------------------------------------------------------------------------------------
# Deterministic inputs


@dataclass
class Case:
    entry: str
    stage: str
    inputs: dict[str, np.ndarray]
    textures: dict[str, np.ndarray]
    grid: tuple[int, ...] | None = None


def _seed(*parts: str) -> int:
    return zlib.crc32("/".join(parts).encode())


def procedural_texture(name: str, size: int = 64) -> np.ndarray:
    """A tileable 64x64 RGBA float32 texture: seeded value noise blended with a checker (so both
    smooth gradients and hard edges are filtered), alpha varying too."""
    seed = _seed("texture", name) % 2**31
    noise = value_noise(size, size, seed=seed, octaves=4, channels=4)
    noise[..., 3] = value_noise(size, size, seed=seed + 1, octaves=2, channels=1)[..., 0]
    return (0.75 * noise + 0.25 * checker(size, size, 8)).astype(np.float32)


def _width(t: Any) -> int:
    return t.size if isinstance(t, Vector) else 1


def _smooth(rng: np.random.Generator, u: np.ndarray, v: np.ndarray, k: int, lo: float, hi: float) -> np.ndarray:
    """k smooth functions of (u, v) in [lo, hi]: low-frequency sines, so neighbouring pixels
    differ a little (derivatives and implicit LODs are well conditioned)."""
    out = []
    for _ in range(k):
        a, b = rng.uniform(0.3, 1.2, 2) * rng.choice([-1.0, 1.0], 2)
        ph = rng.uniform(0, 2 * np.pi)
        out.append(0.5 * (lo + hi) + 0.5 * (hi - lo) * np.sin(2 * np.pi * (a * u + b * v) + ph))
    return np.stack(out, -1)


def _name_kind(name: str) -> str:
    n = name.lower()
    if "uv" in n or "texcoord" in n:
        return "uv"
    if "normal" in n or n in ("n", "nrm") or "tangent" in n:
        return "unit"
    if "pos" in n:
        return "position"
    return "other"


def _fragment_field(rng: np.random.Generator, name: str, t: Any, u: np.ndarray, v: np.ndarray,
                    xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    k = _width(t)
    if t.kind is not Kind.FLOAT:
        # piecewise constant on 8x8 blocks: whole 2x2 quads agree, integers stay small
        block = (xs // 8 + 3 * (ys // 8)).astype(np.int64)
        vals = np.stack([(block + 5 * c) % 7 - (3 if t.kind is Kind.INT else 0) for c in range(k)], -1)
        return vals.astype(np.int32 if t.kind is Kind.INT else np.uint32)
    role = _name_kind(name)
    if role == "uv" and k == 2:
        return np.stack([u, v], -1).astype(np.float32)
    if role == "unit" and k >= 2:
        d = _smooth(rng, u, v, k, -0.6, 0.6)
        d[..., -1] = np.abs(d[..., -1]) + 0.6  # facing +z: a surface seen from the front
        return (d / np.linalg.norm(d, axis=-1, keepdims=True)).astype(np.float32)
    if role == "position":
        return _smooth(rng, u, v, k, -1.0, 1.0).astype(np.float32)
    return _smooth(rng, u, v, k, 0.1, 0.9).astype(np.float32)


def _vertex_field(rng: np.random.Generator, name: str, t: Any, n: int) -> np.ndarray:
    k = _width(t)
    if t.kind is Kind.INT:
        return rng.integers(-8, 9, (n, k)).astype(np.int32)
    if t.kind is Kind.UINT:
        return rng.integers(0, 17, (n, k)).astype(np.uint32)
    role = _name_kind(name)
    if role == "unit" and k >= 3:
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        if k == 4:
            d = np.concatenate([d, rng.choice([-1.0, 1.0], (n, 1))], -1)  # tangent handedness
        return d.astype(np.float32)
    if role == "position":
        p = rng.uniform(-1.0, 1.0, (n, k))
        if k == 4:
            p[:, 3] = 1.0
        return p.astype(np.float32)
    if role == "uv":
        return rng.uniform(0.0, 1.0, (n, k)).astype(np.float32)
    return rng.uniform(0.0, 1.0, (n, k)).astype(np.float32)


def make_case(program: ir.Program, entry: str, size: int) -> Case:
    """The deterministic inputs of one entry: vertex N = size * size seeded attributes;
    fragment an (size, size) grid of smooth Varyings (`position` left to the backends: the
    real window position); compute a (size, size, 1) grid rounded up to the workgroup size."""
    e = program.entry(entry)
    rng = np.random.default_rng(_seed(program.effect, entry))
    textures = {t: procedural_texture(t) for t in e.textures}
    fields = e.input.type.fields if e.input is not None and isinstance(e.input.type, StructType) else ()
    if e.stage is ir.Stage.COMPUTE:
        wx, wy, wz = e.workgroup_size
        grid = (-(-size // wx) * wx, -(-size // wy) * wy, wz)
        return Case(entry, "compute", {}, textures, grid)
    if e.stage is ir.Stage.VERTEX:
        n = size * size
        inputs = {f.name: _vertex_field(rng, f.name, f.type, n) for f in fields if f.builtin is None}
        return Case(entry, "vertex", inputs, textures)
    ys, xs = np.mgrid[0:size, 0:size]
    u, v = (xs + 0.5) / size, (ys + 0.5) / size
    inputs = {}
    for f in fields:
        if f.builtin is None and isinstance(f.type, (Scalar, Vector)):
            inputs[f.name] = _fragment_field(rng, f.name, f.type, u, v, xs, ys)
    return Case(entry, "fragment", inputs, textures, (size, size) if not inputs else None)


# ---------------------------------------------------------------------------------------------
# Backends


@dataclass
class _Backend:
    name: str
    run: Callable[..., dict[str, np.ndarray]]
    describe: Callable[[], str]
    stages: tuple[str, ...] = ("vertex", "fragment", "compute")
    why_not: dict[str, str] = field(default_factory=dict)
    close: Callable[[], None] = lambda: None

    def tolerance(self, base: Tolerance, program: ir.Program, entry: str) -> Tolerance:
        """`base`, floored at the half-float one where this backend's textures are rgba16float."""
        if "rgba16float" in self.describe() and program.entry(entry).textures and base.atol < HALF_TEXTURES:
            return Tolerance(f"{base.family}+rgba16float", HALF_TEXTURES, base.ulps)
        return base


def _numpy_backend() -> _Backend:
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    modules: dict[int, Any] = {}

    def run(effect: Any, entry: str, **kw: Any) -> dict[str, np.ndarray]:
        key = id(effect)
        if key not in modules:
            modules[key] = (effect, load_module(effect.outputs("numpy")[0].emitted, f"{effect.name}_crossval"))
        return run_numpy(modules[key][1], entry, **kw)

    return _Backend("numpy", run, lambda: f"NumPy {np.__version__} (reference)")


def _gl_backend() -> _Backend:
    from shaderkit.runtime import gl

    reason = gl.unavailable_reason()
    if reason is not None:
        raise RuntimeError(reason)
    return _Backend("glsl", lambda effect, entry, **kw: gl.run_gl(effect.program, entry, **kw), gl.describe,
                    ("vertex", "fragment"), {"compute": "glsl330 has no compute stage (NumPy and WebGPU cover it)"})


def _wgpu_backend(with_gl: bool) -> _Backend:
    env = os.environ.get("SHADERKIT_WGPU_BACKENDS", "")
    if with_gl and "gl" in [b.strip().lower() for b in env.split(",")]:
        worker = _WgpuWorker()  # wgpu's GL adapter would break moderngl in this process
        return _Backend("wgsl", worker.run, worker.describe, close=worker.close)
    from shaderkit.runtime import webgpu

    reason = webgpu.unavailable_reason()
    if reason is not None:
        raise RuntimeError(reason)
    return _Backend("wgsl", lambda effect, entry, **kw: webgpu.run_webgpu(effect.program, entry, **kw),
                    webgpu.describe)


class _WgpuWorker:
    """run_webgpu in a child process (spawned: no moderngl context inherited)."""

    def __init__(self) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        ok, text = self.pool.submit(_worker_describe).result()
        if not ok:
            raise RuntimeError(text)
        self.driver = text + " (own process)"

    def describe(self) -> str:
        return self.driver

    def close(self) -> None:
        self.pool.shutdown(wait=True)

    def run(self, effect: Any, entry: str, **kw: Any) -> dict[str, np.ndarray]:
        ok, result = self.pool.submit(_worker_run, effect.path, effect.include, effect.options, entry, kw).result()
        if not ok:
            raise BackendError(result)
        return result


class BackendError(Exception):
    """A driver's rejection reported from the worker process (diagnostics rendered as text)."""


_WORKER_EFFECTS: dict[tuple, Any] = {}


def _worker_describe() -> tuple[bool, str]:
    from shaderkit.runtime import webgpu

    reason = webgpu.unavailable_reason()
    return (False, reason) if reason else (True, webgpu.describe())


def _worker_run(path: str, include: list[str], options: dict[str, object], entry: str,
                kw: dict[str, Any]) -> tuple[bool, Any]:
    from shaderkit.api import load
    from shaderkit.runtime import webgpu

    key = (path, tuple(include), tuple(sorted((k, repr(v)) for k, v in options.items())))
    if key not in _WORKER_EFFECTS:
        _WORKER_EFFECTS[key] = load(path, options, include)
    try:
        return True, webgpu.run_webgpu(_WORKER_EFFECTS[key].program, entry, **kw)
    except ShaderkitError as exc:  # diagnostics don't pickle: send the rendered text
        return False, str(exc)


def start_backends(names: list[str]) -> tuple[list[_Backend], dict[str, str]]:
    """The backends that start, and why each other one didn't."""
    started: list[_Backend] = []
    failed: dict[str, str] = {}
    makers: dict[str, Callable[[], _Backend]] = {
        "numpy": _numpy_backend, "glsl": _gl_backend, "wgsl": lambda: _wgpu_backend("glsl" in names)}
    for n in names:
        try:
            started.append(makers[n]())
        except Exception as exc:  # a missing driver: skipped with the reason
            failed[n] = f"{type(exc).__name__}: {exc}"
    return started, failed


# ---------------------------------------------------------------------------------------------
# Comparison


@dataclass
class Row:
    effect: str
    entry: str
    stage: str
    variant: dict[str, object]
    backend: str
    verdict: str  # pass | FAIL | NaN | error | skip | reference
    driver: str = ""
    max_abs: float | None = None
    p99: float | None = None
    family: str = ""
    outputs: dict[str, dict[str, Any]] = field(default_factory=dict)
    reason: str = ""
    seconds: float = 0.0
    unavailable: bool = False  # skipped because the backend could not start

    @property
    def failed(self) -> bool:
        return self.verdict in ("FAIL", "NaN", "error")

    def to_json(self) -> dict[str, Any]:
        return {"effect": self.effect, "entry": self.entry, "stage": self.stage, "variant": self.variant,
                "backend": self.backend, "verdict": self.verdict, "driver": self.driver, "max_abs": self.max_abs,
                "p99": self.p99, "tolerance": self.family, "outputs": self.outputs, "reason": self.reason,
                "seconds": round(self.seconds, 4)}


def _nonfinite(a: np.ndarray) -> int:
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
        bad_a, bad_e = _nonfinite(a), _nonfinite(e)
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


# ---------------------------------------------------------------------------------------------
# Images


def _to_image(a: np.ndarray, stage: str) -> np.ndarray:
    """An output as an 8-bit picture: colour as is, other data min-max scaled; vertex and compute
    data laid out as a square grid of invocations."""
    x = a.astype(np.float64)
    if stage == "vertex":
        n = x.shape[0]
        side = int(np.ceil(np.sqrt(n)))
        pad = np.zeros((side * side, x.shape[1]))
        pad[:n] = x
        x = pad.reshape(side, side, -1)
    elif stage == "compute":
        x = x[0]
    if x.ndim == 2:
        x = x[..., None]
    x = x[..., :3]
    if stage != "fragment":
        lo, hi = np.nanmin(x), np.nanmax(x)
        x = (x - lo) / (hi - lo) if hi > lo else np.zeros_like(x)
    x = np.nan_to_num(np.clip(x, 0.0, 1.0))
    if x.shape[-1] == 1:
        x = np.repeat(x, 3, -1)
    elif x.shape[-1] == 2:
        x = np.concatenate([x, np.zeros_like(x[..., :1])], -1)
    return (x[::-1] * 255.0 + 0.5).astype(np.uint8)  # row 0 at the bottom of the picture


def _heat(err: np.ndarray, stage: str, scale: float) -> np.ndarray:
    e = err.reshape(err.shape[: (1 if stage == "vertex" else 3 if stage == "compute" else 2)] + (-1,)).max(-1)
    if stage == "vertex":
        side = int(np.ceil(np.sqrt(e.shape[0])))
        pad = np.zeros(side * side)
        pad[: e.shape[0]] = e
        e = pad.reshape(side, side)
    elif stage == "compute":
        e = e[0]
    t = np.clip(np.nan_to_num(e / scale, nan=1.0, posinf=1.0), 0.0, 1.0)
    rgb = np.stack([np.clip(3 * t, 0, 1), np.clip(3 * t - 1, 0, 1), np.clip(3 * t - 2, 0, 1)], -1)
    return (rgb[::-1] * 255 + 0.5).astype(np.uint8)  # black -> red -> yellow -> white


def write_images(folder: Path, stem: str, stage: str, outputs: dict[str, np.ndarray],
                 ref: dict[str, np.ndarray] | None, failed: bool) -> None:
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    for name, a in outputs.items():
        if name == "discarded":
            img = (np.repeat(a[..., None], 3, -1)[::-1] * 255).astype(np.uint8) if a.ndim == 2 else None
        else:
            img = _to_image(a, stage)
        if img is not None:
            Image.fromarray(img).save(folder / f"{stem}.{name}.png")
        if failed and ref is not None and name in ref and name != "discarded" and a.shape == ref[name].shape:
            err = np.abs(a.astype(np.float64) - ref[name].astype(np.float64))
            scale = float(np.nanmax(np.where(np.isfinite(err), err, 0))) or 1.0
            Image.fromarray(_heat(err, stage, scale)).save(folder / f"{stem}.{name}.diff.png")


def _variant_tag(options: dict[str, object]) -> str:
    return "_".join(f"{k}-{v}" for k, v in sorted(options.items())) or "default"


# ---------------------------------------------------------------------------------------------
# The run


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
               by_name: dict[str, _Backend], failed: dict[str, str], images: str | None,
               emit: Callable[[Row], None], tolerance_scale: float = 1.0) -> None:
    case = make_case(effect.program, ep.name, size)
    tol = family_of(effect.program, ep.name).scaled(tolerance_scale)
    kw = {"inputs": case.inputs, "textures": case.textures, "grid": case.grid}
    ref: dict[str, np.ndarray] | None = None
    stem = f"{effect.name}.{_variant_tag(values)}.{ep.name}"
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
            bad = sum(_nonfinite(v) for k, v in out.items() if k != "discarded")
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


# ---------------------------------------------------------------------------------------------
# Command line


def _format_row(r: Row) -> str:
    opts = ",".join(f"{k}={v}" for k, v in r.variant.items()) or "-"

    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:.3g}"

    verdict = r.verdict if r.verdict not in ("skip", "error") else f"{r.verdict}: {r.reason.splitlines()[0][:60]}"
    return (f"{r.effect:<12} {r.entry:<16} {opts:<28} {r.backend:<6} {num(r.max_abs):>9} {num(r.p99):>9} "
            f"{r.family:<14} {verdict:<10} {r.driver}")


HEADER = (f"{'effect':<12} {'entry':<16} {'variant':<28} {'backend':<6} {'max abs':>9} {'p99':>9} "
          f"{'tolerance':<14} {'verdict':<10} driver")


def cmd_crossval(args: argparse.Namespace) -> int:
    from shaderkit.cli import UsageError, _options

    names = [b.strip() for b in args.backend.split(",") if b.strip()]
    unknown = [n for n in names if n not in BACKENDS]
    if unknown or not names:
        raise UsageError(f"--backend takes a comma-separated subset of {', '.join(BACKENDS)}; got {args.backend!r}")
    if args.size < 2:
        raise UsageError("--size must be at least 2")
    require_all = os.environ.get("SHADERKIT_REQUIRE_ALL") == "1"
    if not args.json:
        print(HEADER)
    t0 = time.perf_counter()
    if not args.tolerance_scale > 0:
        raise UsageError("--tolerance-scale must be positive")
    rows = crossval(args.files, args.size, names, args.include, _options(args.option), args.images,
                    progress=None if args.json else (lambda r: print(_format_row(r), flush=True)),
                    tolerance_scale=args.tolerance_scale)
    failed = [r for r in rows if r.failed or (require_all and r.unavailable)]
    if args.json:
        print(json.dumps({"ok": not failed, "size": args.size, "tolerance_scale": args.tolerance_scale,
                          "rows": [r.to_json() for r in rows]}, indent=2))
    else:
        dt = time.perf_counter() - t0
        skipped = sum(r.verdict == "skip" for r in rows)
        print(f"crossval: {len(rows)} rows in {dt:.1f} s, {len(failed)} failed, {skipped} skipped"
              + (" (SHADERKIT_REQUIRE_ALL=1: a backend that can't start fails)" if require_all else ""))
    return 1 if failed else 0


if __name__ == "__main__":  # pragma: no cover
    from shaderkit.cli import main

    sys.exit(main(["crossval", *sys.argv[1:]]))
