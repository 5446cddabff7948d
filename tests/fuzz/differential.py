"""Compile one effect for every target, validate every output, run it everywhere, compare.

    check_source(text, options) -> Outcome

The steps, each of which can end in a `Finding` (a compiler bug unless the finding says it is
the fuzzer's own):

1. compile: `load_source` then `Effect.outputs(t)` for every target. A generated program is
   well typed by construction, so a `ShaderkitError` here is a finding too ("rejected"): the
   compiler refused a valid program (or the generator wrote an invalid one: read the message).
2. validate: `validate_outputs` on every output: glslangValidator for glsl330/gles300,
   glslangValidator + spirv-val for glsl450, naga (through wgpu) for WGSL. Any error is a
   finding. Warnings are ignored.
3. run and compare: the inputs `shaderkit.crossval.make_case` makes (seeded, deterministic),
   NumPy as the reference, GL (glsl330 on moderngl/llvmpipe) and WebGPU (WGSL on wgpu/lavapipe)
   compared with `shaderkit.crossval.compare` under the tolerance `shaderkit.crossval.family_of`
   picks: the documented tolerances, not new ones.

Runtimes start once per process (`Runtimes.start`), restricting wgpu to Vulkan *before* the
first validation (wgpu's GL adapter would break moderngl in the same process).
"""

from __future__ import annotations

import os
import re
import signal
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shaderkit.api import Effect, load_source
from shaderkit.diagnostics import ShaderkitError
from shaderkit.emit import ALL_TARGETS

GRID = 16  # fragment grid GRID x GRID, vertex count GRID * GRID (the generator assumes it)
RUNTIMES = ("numpy", "gl", "webgpu")


@dataclass(frozen=True)
class Finding:
    """One thing that went wrong for one program."""

    step: str  # compile | emit | validate | run | compare
    where: str  # a target (glsl450, wgsl, ...), a runtime (numpy, gl, webgpu) or "frontend"
    kind: str  # rejected | crash | invalid | error | mismatch | nonfinite | timeout
    detail: str

    def signature(self) -> str:
        """What identifies the bug, not the program: numbers and names are blurred, so two
        programs hitting the same bug usually share a signature."""
        first = self.detail.strip().splitlines()[0] if self.detail.strip() else ""
        first = re.sub(r"`[^`]*`", "`_`", first)
        first = re.sub(r"'[^']*'", "'_'", first)
        first = re.sub(r"\b[a-z]+\d+\b", "_", first)
        first = re.sub(r"\d+(\.\d+)?", "N", first)
        return f"{self.step}/{self.where}/{self.kind}: {first[:120]}"

    def __str__(self) -> str:
        return f"[{self.step} {self.where} {self.kind}] {self.detail}"


@dataclass
class Outcome:
    """How far one program got, and what went wrong on the way."""

    compiled: bool = False
    validated: bool = False
    compared: bool = False
    findings: list[Finding] = field(default_factory=list)
    effect: Effect | None = None

    @property
    def ok(self) -> bool:
        return not self.findings


class Timeout(Exception):
    """The per-example time limit ran out (a hang, or a pathological slowdown)."""


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise `Timeout` in the main thread after `seconds` (SIGALRM; a no-op elsewhere)."""
    if seconds <= 0 or not hasattr(signal, "setitimer") or os.name != "posix":
        yield
        return
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def fire(signum: int, frame: Any) -> None:
        raise Timeout(f"took longer than {seconds:g} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ---------------------------------------------------------------------------------------------
# Runtimes


class Runtimes:
    """The GL and WebGPU runtimes of this process, started once; `reason[name]` says why one
    didn't start (None when it did)."""

    _started: Runtimes | None = None

    def __init__(self) -> None:
        self.reason: dict[str, str | None] = {"numpy": None, "gl": "not started", "webgpu": "not started"}
        self.driver: dict[str, str] = {"numpy": f"NumPy {np.__version__}"}

    @classmethod
    def start(cls) -> Runtimes:
        if cls._started is None:
            cls._started = cls()
            cls._started._start()
        return cls._started

    def _start(self) -> None:
        os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")  # Mesa complains on stderr without it
        from shaderkit.validate import naga

        try:
            naga.configure_backends(["Vulkan"])
        except RuntimeError as exc:
            # the wgpu instance already exists without the restriction: its GL adapter may have
            # broken moderngl in this process, so GL results can't be trusted here
            self.reason["gl"] = f"wgpu was started before the fuzzer could restrict it to Vulkan ({exc})"
        try:
            from shaderkit.runtime import gl

            if self.reason["gl"] == "not started":
                self.reason["gl"] = gl.unavailable_reason()
                if self.reason["gl"] is None:
                    self.driver["gl"] = gl.describe()
        except ImportError as exc:
            self.reason["gl"] = f"shaderkit.runtime.gl is not importable: {exc}"
        try:
            from shaderkit.runtime import webgpu

            self.reason["webgpu"] = webgpu.unavailable_reason()
            if self.reason["webgpu"] is None:
                self.driver["webgpu"] = webgpu.describe()
        except ImportError as exc:
            self.reason["webgpu"] = f"shaderkit.runtime.webgpu is not importable: {exc}"

    def available(self) -> list[str]:
        return [r for r in RUNTIMES if self.reason.get(r) is None]


# ---------------------------------------------------------------------------------------------
# The steps


def _crash(step: str, where: str, exc: BaseException) -> Finding:
    tb = traceback.extract_tb(exc.__traceback__)
    frames = [f for f in tb if "/shaderkit/" in f.filename] or tb
    at = f" at {os.path.relpath(frames[-1].filename)}:{frames[-1].lineno}" if frames else ""
    return Finding(step, where, "crash", f"{type(exc).__name__}: {exc}{at}")


def compile_all(text: str, options: dict[str, object] | None = None, path: str = "fuzz.py",
                include: list[str] | None = None) -> tuple[Effect | None, list[Finding]]:
    """The effect and every target's outputs; findings for a rejection or a crash."""
    try:
        effect = load_source(text, path, options, include)
    except ShaderkitError as exc:
        return None, [Finding("compile", "frontend", "rejected", str(exc))]
    except Exception as exc:
        return None, [_crash("compile", "frontend", exc)]
    findings = []
    for target in ALL_TARGETS:
        try:
            effect.outputs(target)
        except ShaderkitError as exc:
            findings.append(Finding("emit", target, "rejected", str(exc)))
        except Exception as exc:
            findings.append(_crash("emit", target, exc))
    return effect, findings


def validate_all(effect: Effect | list[Effect]) -> list[Finding]:
    """Every text output (of one effect, or of several: variants, programs) through its
    validator, batched (`validate_outputs`: many GLSL shaders per glslangValidator process);
    an error (not a warning) is a finding."""
    from shaderkit.emit import TEXT_TARGETS
    from shaderkit.validate.run import validate_outputs

    effects = effect if isinstance(effect, list) else [effect]
    items = [(e.program, out) for e in effects for target in TEXT_TARGETS for out in e.outputs(target)]
    try:
        verdicts = validate_outputs(items)
    except Exception as exc:
        return [_crash("validate", "batch", exc)]
    findings = []
    for (_, out), diags in zip(items, verdicts, strict=True):
        errors = [d for d in diags if d.severity == "error"]
        if any(d.code == "E902" for d in errors):  # the validator itself is missing
            raise RuntimeError(errors[0].message)
        if errors:
            detail = "\n".join(f"{out.filename}: {d.code} {d.message}" + "".join(f"\n  note: {n}" for n in d.notes)
                               for d in errors)
            findings.append(Finding("validate", out.target, "invalid", detail))
    return findings


def _numpy_run(effect: Effect) -> Any:
    from shaderkit.runtime.numpy_runner import load_module

    return load_module(effect.outputs("numpy")[0].emitted, f"{effect.name}_fuzz")


def run_and_compare(effect: Effect, runtimes: Runtimes, which: tuple[str, ...] = RUNTIMES,
                    size: int = GRID) -> tuple[list[Finding], bool]:
    """Every entry point on NumPy and each available runtime in `which`, compared with NumPy.

    Returns the findings and whether anything was compared with the reference."""
    from shaderkit import crossval
    from shaderkit.runtime.numpy_runner import run_numpy

    findings: list[Finding] = []
    compared = False
    try:
        module = _numpy_run(effect)
    except Exception as exc:
        return [_crash("run", "numpy", exc)], False
    for ep in effect.program.entry_points:
        case = crossval.make_case(effect.program, ep.name, size)
        tol = crossval.family_of(effect.program, ep.name)
        kw = {"inputs": case.inputs, "textures": case.textures, "grid": case.grid}
        try:
            ref = run_numpy(module, ep.name, **kw)
        except Exception as exc:
            findings.append(_crash("run", "numpy", exc))
            continue
        bad = {k: int((~np.isfinite(v)).sum()) for k, v in ref.items() if v.dtype.kind == "f"}
        if any(bad.values()):
            findings.append(Finding("run", "numpy", "nonfinite", f"{ep.name}: NaN/Inf in the reference: {bad}"))
            continue
        for name in which:
            if name == "numpy" or runtimes.reason.get(name) is not None:
                continue
            if name == "gl" and case.stage == "compute":
                continue  # glsl330 has no compute stage
            try:
                out = _run_on(name, effect, ep.name, kw)
            except ShaderkitError as exc:
                findings.append(Finding("run", name, "error", f"{ep.name}: {exc}"))
                continue
            except Exception as exc:
                findings.append(_crash("run", name, exc))
                continue
            verdict, stats = crossval.compare(ref, out, tol)
            compared = True
            if verdict != "pass":
                kind = "nonfinite" if verdict == "NaN" else "mismatch"
                findings.append(Finding("compare", name, kind,
                                        f"{ep.name} ({case.stage}, {tol.family} tolerance): {stats}"
                                        + _first_difference(ref, out, tol)))
    return findings, compared


def _run_on(name: str, effect: Effect, entry: str, kw: dict[str, Any]) -> dict[str, np.ndarray]:
    if name == "gl":
        from shaderkit.runtime.gl import run_gl

        return run_gl(effect.program, entry, **kw)
    from shaderkit.runtime.webgpu import run_webgpu

    return run_webgpu(effect.program, entry, **kw)


def _first_difference(ref: dict[str, np.ndarray], out: dict[str, np.ndarray], tol: Any) -> str:
    """Where the first element outside the tolerance is, with both values (for the report)."""
    for k, e in ref.items():
        a = out.get(k)
        if a is None or a.shape != e.shape or k == "discarded":
            continue
        bad = ~tol.ok(a, e) if e.dtype.kind == "f" else (a != e)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            lead = idx[:-1] if e.ndim > 1 else idx
            return f"\n  first difference: {k}{list(lead)}: reference {e[lead].tolist()}, got {a[lead].tolist()}"
    return ""


def check_source(text: str, options: dict[str, object] | None = None, *, validate: bool = True,
                 run: tuple[str, ...] = RUNTIMES, runtimes: Runtimes | None = None,
                 timeout: float = 0.0) -> Outcome:
    """The whole differential check of one effect source."""
    outcome = Outcome()
    t0 = time.perf_counter()
    step = "compile"
    try:
        with time_limit(timeout):
            effect, found = compile_all(text, options)
            outcome.findings += found
            outcome.effect = effect
            if effect is None or found:
                return outcome
            outcome.compiled = True
            if validate:
                step = "validate"
                found = validate_all(effect)
                outcome.findings += found
                if found:
                    return outcome
                outcome.validated = True
            if run:
                step = "run"
                found, outcome.compared = run_and_compare(effect, runtimes or Runtimes.start(), run)
                outcome.findings += found
    except Timeout as exc:
        outcome.findings.append(Finding(step, "frontend" if step == "compile" else "any", "timeout",
                                        f"{exc} ({time.perf_counter() - t0:.1f} s)"))
    return outcome


# ---------------------------------------------------------------------------------------------
# The front end under mutation


def diagnostic_problems(text: str, path: str, exc: ShaderkitError) -> list[str]:
    """What is wrong with the diagnostics of a rejected file: none at all, or one whose span
    isn't inside the file (line 1..N+1, column 1..len(line)+2: the end of file sits on the line
    after the last)."""
    if not exc.diagnostics:
        return ["ShaderkitError without diagnostics"]
    lines = text.split("\n")
    problems = []
    for d in exc.diagnostics:
        s = d.span
        where = f"{d.code} at {s.file}:{s.line}:{s.col} ({d.message[:80]!r})"
        if s.file != path:
            problems.append(f"{where}: not in the compiled file")
            continue
        if not 1 <= s.line <= len(lines) + 1:
            problems.append(f"{where}: line outside 1..{len(lines) + 1}")
            continue
        width = len(lines[s.line - 1]) if s.line <= len(lines) else 0
        if not 1 <= s.col <= width + 2:
            problems.append(f"{where}: column outside 1..{width + 2}")
        if not d.message.strip():
            problems.append(f"{where}: empty message")
    return problems


def check_frontend(text: str, path: str, timeout: float = 10.0, emit: bool = True,
                   validate: bool = False) -> list[Finding]:
    """A mutated effect must compile (and then emit for every target, and with `validate` pass
    every validator) or raise a `ShaderkitError` whose diagnostics lie inside the file;
    anything else is a finding."""
    try:
        with time_limit(timeout):
            try:
                effect = load_source(text, path)
            except ShaderkitError as exc:
                return [Finding("compile", "frontend", "diagnostic", p) for p in diagnostic_problems(text, path, exc)]
            if not emit:
                return []
            _, found = compile_all_outputs(effect)
            if validate and not found:
                found = validate_all(effect)
            return found
    except Timeout as exc:
        return [Finding("compile", "frontend", "timeout", str(exc))]
    except RecursionError as exc:
        return [_crash("compile", "frontend", exc)]
    except Exception as exc:
        return [_crash("compile", "frontend", exc)]


def compile_all_outputs(effect: Effect) -> tuple[Effect, list[Finding]]:
    findings = []
    for target in ALL_TARGETS:
        try:
            effect.outputs(target)
        except ShaderkitError as exc:
            problems = diagnostic_problems(effect.modules.root.text, effect.path, exc)
            findings.append(Finding("emit", target, "rejected", f"{exc}" + "".join(f"\n{p}" for p in problems)))
        except Exception as exc:
            findings.append(_crash("emit", target, exc))
    return effect, findings
