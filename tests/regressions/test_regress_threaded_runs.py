"""Regression: `run(backend="glsl")` from a thread other than the context's returns garbage.

Found by: issue 19 item 5 (every threaded run wrong).
Bug: the GL runtime's one EGL context was made current on whichever thread called; an EGL
context is current in one thread at a time (the second `eglMakeCurrent` fails with
EGL_BAD_ACCESS, which moderngl does not check), and the cached buffers, targets and input
textures were shared without a lock, so concurrent runs drew into each other's state. The
WebGPU runtime shares its cached buffers the same way.
What must hold: N threads running the same run, and different runs (vertex and fragment,
different sizes and effects), concurrently, each get exactly the single-thread result, on GL
and on WebGPU.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable

import numpy as np
import pytest
from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

THREADS = 6
ROUNDS = 3


def _runtime(name: str):
    from shaderkit.runtime import gl, webgpu

    mod = gl if name == "gl" else webgpu
    reason = mod.unavailable_reason()
    if reason is not None:
        missing(f"no {name}: {reason}")
    return mod.run_gl if name == "gl" else mod.run_webgpu


def _cases() -> list[Callable[[Callable], dict]]:
    from test_runtime_gl import fragment_inputs, probe, textures_of, vertex_inputs

    e, other = probe(), probe()  # two Effects: two programs in the caches at once
    tex = textures_of(e, "fs")
    return [
        lambda run: run(e, "fs", fragment_inputs(8, 8), textures=tex),
        lambda run: run(e, "fs", fragment_inputs(12, 20), textures=tex),
        lambda run: run(other, "deriv", fragment_inputs(16, 16), textures=textures_of(other, "deriv")),
        lambda run: run(e, "vs", vertex_inputs(300, seed=2)),
        lambda run: run(other, "vs", vertex_inputs(77, seed=3)),
    ]


def _equal(a: dict, b: dict) -> bool:
    return set(a) == set(b) and all(a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("backend", ["gl", "webgpu"])
def test_concurrent_runs_get_the_single_thread_results(backend: str) -> None:
    run = _runtime(backend)
    cases = _cases()
    ref = [case(run) for case in cases]  # single-threaded, on this thread
    failures: list[str] = []
    start = threading.Barrier(THREADS)

    def worker(t: int) -> None:
        start.wait()
        for r in range(ROUNDS):
            for i in ([t % len(cases)] * 2 if t < 2 else range(len(cases))):  # same and different runs
                try:
                    got = cases[i](run)
                except Exception as exc:  # noqa: BLE001 - reported below with the thread and case
                    failures.append(f"thread {t} round {r} case {i}: {type(exc).__name__}: {exc}")
                    continue
                if not _equal(got, ref[i]):
                    failures.append(f"thread {t} round {r} case {i}: result differs from the single-thread run")

    threads = [threading.Thread(target=worker, args=(t,)) for t in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not any(t.is_alive() for t in threads), "a runtime call hung"
    assert not failures, failures[:5]
