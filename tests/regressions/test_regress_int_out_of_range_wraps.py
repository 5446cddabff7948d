"""Regression: integers that don't fit 32 bits wrapped silently on every backend.

Found by: issue 19 item 6 (adversarial use of `Effect.run`).
Bug: `check_call` and `npshader.as_uniform` cast whatever integer array they were given to
int32 / uint32 with NumPy's `astype`, which wraps: an int64 stage input of 2**33 + 1 ran as 1,
an int uniform of 2**40 as 0 and `np.uint64(2**33)` for a uint as 0, on NumPy, GL and WebGPU.
What must hold: each is a `ShaderInputError` naming the input or uniform and the 32-bit range;
the largest values that do fit (2**31 - 1, 2**32 - 1) still run exactly.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''class U(Uniforms):
    k: int = 1
    u: uint = uint(1)

class VI(Attributes):
    i: int
    t: uint

class VO(Varyings):
    position: vec4 = builtin.position
    i: int
    t: uint

@vertex
def vs(p: U, a: VI) -> VO:
    return VO(position=vec4(0.0, 0.0, 0.0, 1.0), i=a.i + p.k, t=a.t + p.u)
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


def _inputs(i: object = None, t: object = None) -> dict:
    return {"i": np.zeros((3, 1), np.int32) if i is None else i, "t": np.zeros((3, 1), np.uint32) if t is None else t}


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
@pytest.mark.parametrize(("kw", "named", "value"), [
    ({"inputs": _inputs(i=np.full((3, 1), 2**33 + 1, np.int64))}, "stage input 'i'", "8589934593"),
    ({"inputs": _inputs(i=np.full((3, 1), -(2**31) - 1, np.int64))}, "stage input 'i'", "-2147483649"),
    ({"inputs": _inputs(t=np.full((3, 1), 2**33, np.uint64))}, "stage input 't'", "8589934592"),
    ({"inputs": _inputs(), "uniforms": {"k": 2**40}}, "uniform 'k'", "1099511627776"),
    ({"inputs": _inputs(), "uniforms": {"u": np.uint64(2**33)}}, "uniform 'u'", "8589934592"),
    ({"inputs": _inputs(), "uniforms": {"u": -1}}, "uniform 'u'", "-1"),
])
def test_an_integer_outside_32_bits_is_refused(backend: str, kw: dict, named: str, value: str) -> None:
    _backend(backend)
    e = load_source(SOURCE, "ints.py")
    with pytest.raises(ShaderInputError) as info:
        e.run("vs", backend, **kw)
    msg = str(info.value)
    assert named in msg and value in msg and "32-bit" in msg, msg


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
def test_the_largest_32_bit_values_still_run_exactly(backend: str) -> None:
    _backend(backend)
    e = load_source(SOURCE, "ints.py")
    out = e.run("vs", backend, inputs=_inputs(i=np.full((3, 1), 2**31 - 2, np.int64),
                                              t=np.full((3, 1), 2**32 - 3, np.uint64)),
                uniforms={"k": 1, "u": np.int64(2)})
    assert (out["i"] == 2**31 - 1).all() and (out["t"] == 2**32 - 1).all()
