"""Regression: a `uint` uniform's own declared default is refused by every runtime.

Found by: tests/fuzz differential (program generator), every runtime.
Bug: `npshader.check_kind` (shared by `run_numpy`, `run_gl` and `run_webgpu` through
`runtime.inputs.prepare`) receives the declared default of a `uint`/`uvecN` field as a Python
int, makes an int64 array of it and rejects it: "uniform 'u0': expected uint (uint components),
got dtype int64". The compiler wrote that default itself; the runtime must accept it.
What must hold: the effect runs on NumPy, GL and WebGPU with its defaults and returns 3.0.
When fixed: delete "uint_uniform" from `KNOWN_BUGS` in tests/fuzz/generator.py.
"""

import numpy as np
import pytest

SOURCE = '''class P(Uniforms):
    u0: uint = uint(3)

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V, p: P) -> vec4:
    return vec4(float(p.u0))
'''


@pytest.mark.parametrize("runtime", ["numpy", "gl", "webgpu"])
def test_a_uint_uniform_runs_with_its_declared_default(runtime: str) -> None:
    from fuzz.differential import Runtimes, _numpy_run, _run_on

    from shaderkit.api import load_source
    from shaderkit.runtime.numpy_runner import run_numpy

    effect = load_source(SOURCE, "uint_uniform.py")
    inputs = {"uv": np.zeros((2, 2, 2), np.float32)}
    if runtime == "numpy":
        out = run_numpy(_numpy_run(effect), "fs", inputs=inputs)
    else:
        rt = Runtimes.start()
        if rt.reason[runtime] is not None:
            pytest.skip(rt.reason[runtime])
        out = _run_on(runtime, effect, "fs", {"inputs": inputs})
    assert np.all(out["color"] == 3.0)
