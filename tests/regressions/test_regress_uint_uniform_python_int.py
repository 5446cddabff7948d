"""Regression: a plain Python `7` for a `uint` uniform was refused.

Found by: issue 19 item 21.
Bug: `npshader.check_kind` took `np.asarray(7)` (int64, kind "i") as the wrong kind for a
uint field: "uniform 'u': expected uint (uint components), got dtype int64", on every backend.
What must hold: a Python int (or any integer dtype) in 0 .. 2**32 - 1 is accepted for a uint
uniform and a uvec, and gives the same result on NumPy, GL and WebGPU; a negative one is
refused with the range.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''class U(Uniforms):
    u: uint = uint(1)
    w: uvec2 = uvec2(uint(1), uint(2))

class FP(Varyings):
    position: vec4 = builtin.position

@fragment
def fp(p: U, v: FP) -> vec4:
    return vec4(float(p.u), float(p.w.x), float(p.w.y), 1.0)
'''


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
def test_a_python_int_for_a_uint_uniform_runs(backend: str) -> None:
    if backend == "glsl":
        from shaderkit.runtime import gl

        if (why := gl.unavailable_reason()) is not None:
            missing(why)
    if backend == "wgsl":
        from shaderkit.runtime import webgpu
        from shaderkit.validate import naga

        if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
            naga.configure_backends(["Vulkan"])
        if (why := webgpu.unavailable_reason()) is not None:
            missing(why)
    e = load_source(SOURCE, "u.py")
    out = e.run("fp", backend, grid=(2, 2), uniforms={"u": 7, "w": [3, 4000000000]})["color"]
    assert np.array_equal(out[0, 0], np.array([7.0, 3.0, 4e9, 1.0], np.float32))
    with pytest.raises(ShaderInputError, match=r"uniform 'u'.*-7.*32-bit uint"):
        e.run("fp", backend, grid=(2, 2), uniforms={"u": -7})
