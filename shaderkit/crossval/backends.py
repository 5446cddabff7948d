"""The backends a crossval runs: NumPy (the reference), OpenGL (moderngl) and WebGPU (wgpu, in a
worker process where wgpu's GL adapter would share this process with moderngl)."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shaderkit.crossval.inputs import LOSSY_FORMATS
from shaderkit.crossval.tolerance import HALF_TEXTURES, Tolerance
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir

__all__ = ["Backend", "BackendError", "start_backends"]


@dataclass
class Backend:
    name: str
    run: Callable[..., dict[str, np.ndarray]]
    describe: Callable[[], str]
    stages: tuple[str, ...] = ("vertex", "fragment", "compute")
    why_not: dict[str, str] = field(default_factory=dict)
    close: Callable[[], None] = lambda: None

    def texture_format(self) -> str | None:
        """The lossy format this backend stores textures in (its driver line says which), or None."""
        text = self.describe()
        return next((f for f in LOSSY_FORMATS if f"textures {f}" in text), None)

    def tolerance(self, base: Tolerance, program: ir.Program, entry: str) -> Tolerance:
        """`base`, floored at the half-float one where this backend's textures are rgba16float."""
        if "rgba16float" in self.describe() and program.entry(entry).textures and base.atol < HALF_TEXTURES:
            return Tolerance(f"{base.family}+rgba16float", HALF_TEXTURES, base.ulps)
        return base


def _numpy_backend() -> Backend:
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    modules: dict[int, Any] = {}

    def run(effect: Any, entry: str, **kw: Any) -> dict[str, np.ndarray]:
        key = id(effect)
        if key not in modules:
            modules[key] = (effect, load_module(effect.outputs("numpy")[0].emitted, f"{effect.name}_crossval"))
        return run_numpy(modules[key][1], entry, **kw)

    return Backend("numpy", run, lambda: f"NumPy {np.__version__} (reference)")


def _registered(name: str, why_not: dict[str, str] | None = None) -> Backend:
    """A GPU runtime from the registry (`shaderkit.runtime.backend`), as crossval runs it."""
    from shaderkit.runtime.backend import get_backend

    runtime = get_backend(name)
    reason = runtime.unavailable_reason()
    if reason is not None:
        raise RuntimeError(reason)
    return Backend(name, lambda effect, entry, **kw: runtime.run(effect.program, entry, **kw), runtime.describe,
                   tuple(runtime.stages), why_not or {})


def _gl_backend() -> Backend:
    return _registered("glsl", {"compute": "glsl330 has no compute stage (NumPy and WebGPU cover it)"})


def _wgpu_backend(with_gl: bool) -> Backend:
    env = os.environ.get("SHADERKIT_WGPU_BACKENDS", "")
    if with_gl and "gl" in [b.strip().lower() for b in env.split(",")]:
        worker = _WgpuWorker()  # wgpu's GL adapter would break moderngl in this process
        return Backend("wgsl", worker.run, worker.describe, close=worker.close)
    return _registered("wgsl")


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


def start_backends(names: list[str]) -> tuple[list[Backend], dict[str, str]]:
    """The backends that start, and why each other one didn't."""
    started: list[Backend] = []
    failed: dict[str, str] = {}
    makers: dict[str, Callable[[], Backend]] = {
        "numpy": _numpy_backend, "glsl": _gl_backend, "wgsl": lambda: _wgpu_backend("glsl" in names)}
    for n in names:
        try:
            started.append(makers[n]())
        except Exception as exc:  # a missing driver: skipped with the reason
            failed[n] = f"{type(exc).__name__}: {exc}"
    return started, failed
