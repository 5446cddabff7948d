"""Regression: runs larger than the driver's sizes failed instead of being split.

Found by: issue 19 item 14.
Bug: a flat fragment batch is one row of N pixels, so over 16,384 lanes (llvmpipe's and
lavapipe's largest target side) GL raised moderngl's "framebuffer is not complete" and WebGPU
a raw `GPUValidationError`; a WebGPU vertex batch whose varyings overflow one storage binding
(128 MiB) or whose dispatch passes 65,535 workgroups failed the same way; a compute grid over
the dispatch limit too.
What must hold: the fragment target is cut into tiles (even sides, so 2x2 quads and
derivatives are those of the whole target; `position` handed to each tile as the whole
target's window position) and vertex lanes into batches; the results equal NumPy's (bit for
bit on these cheap effects) and a tiled run equals the untiled one (bit for bit, derivatives
and discards included). A compute grid, which can't be split without changing its builtins,
is refused with the grid and the limit.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''class FI(Varyings):
    position: vec4 = builtin.position
    x: float

@fragment
def fs(v: FI) -> vec4:
    return vec4(v.x * 2.0, v.position.x, v.position.y, 1.0)

@fragment
def fd(v: FI) -> vec4:
    if v.x > 0.8:
        discard()
    return vec4(dpdx(v.x * v.x), dpdy(v.x), fwidth(v.x), v.position.x + v.position.y)

class VI(Attributes):
    x: float

class VO(Varyings):
    position: vec4 = builtin.position
    a: vec4
    b: vec4
    c: vec4
    d: vec4
    e: vec4
    f: vec4
    g: vec4

@vertex
def vs(i: VI) -> VO:
    q = vec4(i.x, i.x * 2.0, i.x + 1.0, 1.0)
    return VO(position=q, a=q, b=q * 2.0, c=q + 1.0, d=q.yxzw, e=q.zzzz, f=q * q, g=-q)

class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id

@compute(workgroup_size=(4, 1, 1))
def k(c: CS) -> vec4:
    return vec4(float(c.gid.x))
'''


@pytest.fixture(params=["glsl", "wgsl"])
def backend(request) -> str:
    name = request.param
    if name == "glsl":
        from shaderkit.runtime import gl

        if (why := gl.unavailable_reason()) is not None:
            missing(why)
    else:
        from shaderkit.runtime import webgpu
        from shaderkit.validate import naga

        if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
            naga.configure_backends(["Vulkan"])
        if (why := webgpu.unavailable_reason()) is not None:
            missing(why)
    return name


@pytest.fixture(scope="module")
def effect():
    return load_source(SOURCE, "tiles.py")


def test_a_flat_batch_over_the_target_limit_matches_numpy(effect, backend: str) -> None:
    from shaderkit.runtime.backend import device_limits

    n = device_limits(backend).max_texture_2d + 3616  # 20,000 lanes here
    x = np.linspace(0.0, 1.0, n, dtype=np.float32)[:, None]
    got = effect.run("fs", backend, inputs={"x": x})["color"]
    ref = effect.run("fs", "numpy", inputs={"x": x})["color"]
    assert got.shape == (n, 4) and np.array_equal(got, ref)


def test_tiles_equal_the_whole_target_with_derivatives_and_discards(effect, backend: str, monkeypatch) -> None:
    ys, xs = np.mgrid[0:37, 0:51]
    x = (0.3 + xs * 0.01 + ys * 0.005).astype(np.float32)[..., None]  # smooth: NumPy's derivatives are a GPU's
    whole = effect.run("fd", backend, inputs={"x": x})
    monkeypatch.setenv("SHADERKIT_TILE", "16")
    tiled = effect.run("fd", backend, inputs={"x": x})
    assert set(tiled) == {"color", "discarded"}
    for k in whole:
        assert np.array_equal(whole[k], tiled[k]), k
    ref = effect.run("fd", "numpy", inputs={"x": x})
    assert np.array_equal(ref["discarded"], tiled["discarded"])
    alive = ~ref["discarded"]
    assert np.abs(ref["color"][alive] - tiled["color"][alive]).max() < 2e-3  # the derivative tolerance


def test_vertex_batches_match_numpy(effect, backend: str, monkeypatch) -> None:
    x = np.linspace(-1.0, 1.0, 1000, dtype=np.float32)[:, None]
    ref = effect.run("vs", "numpy", inputs={"x": x})
    whole = effect.run("vs", backend, inputs={"x": x})
    monkeypatch.setenv("SHADERKIT_TILE", "96")
    got = effect.run("vs", backend, inputs={"x": x})
    for k in ref:
        assert np.array_equal(whole[k], got[k]), k
        assert np.allclose(ref[k], got[k], rtol=1e-6, atol=1e-6), k


def test_a_webgpu_vertex_batch_over_one_storage_binding_matches_numpy(effect) -> None:
    from shaderkit.runtime import webgpu
    from shaderkit.validate import naga

    if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
        naga.configure_backends(["Vulkan"])
    if (why := webgpu.unavailable_reason()) is not None:
        missing(why)
    # 8 varying slots of 16 bytes a lane: 1.05M lanes overflow a 128 MiB binding
    n = webgpu.limits().max_storage_binding // (16 * 8) + 1000
    x = np.linspace(-1.0, 1.0, n, dtype=np.float32)[:, None]
    got = effect.run("vs", "wgsl", inputs={"x": x})
    ref = effect.run("vs", "numpy", inputs={"x": x})
    for k in ref:
        assert np.allclose(ref[k], got[k], rtol=1e-6, atol=1e-6), k
    assert np.array_equal(ref["g"], got["g"])  # exact: a negation


def test_a_compute_grid_over_the_dispatch_limit_is_refused(effect) -> None:
    from shaderkit.runtime import webgpu
    from shaderkit.validate import naga

    if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
        naga.configure_backends(["Vulkan"])
    if (why := webgpu.unavailable_reason()) is not None:
        missing(why)
    groups = webgpu.limits().max_workgroups + 1
    with pytest.raises(ShaderInputError, match=rf"grid \({groups * 4}, 1, 1\).*at most {groups - 1}"):
        effect.run("k", "wgsl", grid=(groups * 4, 1, 1))


def test_a_compute_grid_whose_results_overflow_one_binding_is_refused(effect, monkeypatch) -> None:
    monkeypatch.setenv("SHADERKIT_RUN_MEMORY", "unlimited")  # the device's limit, not the memory one, on any machine
    from shaderkit.runtime import webgpu
    from shaderkit.validate import naga

    if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
        naga.configure_backends(["Vulkan"])
    if (why := webgpu.unavailable_reason()) is not None:
        missing(why)
    side = 4 * (int((webgpu.limits().max_storage_binding // 16) ** 0.5) // 4 + 4)  # vec4 results: 16 bytes each
    with pytest.raises(ShaderInputError, match=r"results of 16 bytes exceed the .*storage binding"):
        effect.run("k", "wgsl", grid=(side, side, 1))
