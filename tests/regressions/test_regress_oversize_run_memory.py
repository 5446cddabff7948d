"""Regression: an oversize run had no size check and died in a MemoryError or a driver error.

Found by: issue 19 item 14.
Bug: `grid=(100000, 100000)` went straight to NumPy (a raw `MemoryError` for 149 GiB), to
moderngl ("the framebuffer is not complete") or to wgpu (`GPUValidationError`); a compute
grid of 400000 x 100000 asked NumPy for 298 GiB.
What must hold: the run's memory is estimated from its invocations and interface before
anything is allocated and checked against the documented limit (half the physical memory, or
`SHADERKIT_RUN_MEMORY`): over it, a `ShaderInputError` naming the grid, the estimate and the
variable, in well under a second and without allocating; a malformed variable is named.
"""

from __future__ import annotations

import os
import time
import tracemalloc

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''class FP(Varyings):
    position: vec4 = builtin.position

@fragment
def fp(v: FP) -> vec4:
    return vec4(v.position.xy, 0.0, 1.0)

class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id

@compute(workgroup_size=(4, 1, 1))
def k(c: CS) -> vec4:
    return vec4(float(c.gid.x))
'''


def _backend(name: str) -> None:
    if name == "glsl":
        from shaderkit.runtime import gl

        if (why := gl.unavailable_reason()) is not None:
            missing(why)
    if name == "wgsl":
        from shaderkit.runtime import webgpu
        from shaderkit.validate import naga

        if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
            naga.configure_backends(["Vulkan"])
        if (why := webgpu.unavailable_reason()) is not None:
            missing(why)


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
@pytest.mark.parametrize(("entry", "grid"), [("fp", (100000, 100000)), ("k", (400000, 100000, 1))])
def test_an_oversize_grid_is_refused_before_allocating(monkeypatch, backend: str, entry: str, grid: tuple) -> None:
    monkeypatch.delenv("SHADERKIT_RUN_MEMORY", raising=False)
    _backend(backend)
    e = load_source(SOURCE, "huge.py")
    e.outputs("numpy")  # compiled outside the measurement
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(ShaderInputError) as info:
            e.run(entry, backend, grid=grid)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(info.value)
    assert f"grid {grid}" in msg and "SHADERKIT_RUN_MEMORY" in msg and "GiB" in msg, msg
    assert time.perf_counter() - t0 < 2.0
    assert peak < 50 << 20, peak


def test_the_limit_follows_the_environment(monkeypatch) -> None:
    e = load_source(SOURCE, "huge.py")
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "1M")
    with pytest.raises(ShaderInputError, match=r"over the 1\.0 MiB"):
        e.run("fp", "numpy", grid=(512, 512))
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "128M")
    assert e.run("fp", "numpy", grid=(512, 512))["color"].shape == (512, 512, 4)
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "lots")
    with pytest.raises(ShaderInputError, match="SHADERKIT_RUN_MEMORY='lots'"):
        e.run("fp", "numpy", grid=(2, 2))
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "unlimited")
    assert np.isfinite(e.run("fp", "numpy", grid=(2, 2))["color"]).all()
