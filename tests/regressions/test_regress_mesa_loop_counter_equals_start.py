"""Regression: Mesa miscompiles `counter == 0` inside a `while` loop that has just incremented it.

Found by: the long campaign (`python -m tests.fuzz --examples 100000 --chunk 250 --seed 12000`,
program 960 or so), minimised by hypothesis and then by hand.
Target: the Mesa 22.3.6 drivers, both of them: OpenGL on llvmpipe (from the GLSL) and WebGPU on
lavapipe (from the WGSL, through naga's SPIR-V). glslangValidator and naga accept both outputs,
and both outputs say what the effect says (the GLSL and WGSL below are read by hand); NumPy is
right.
Bug (the drivers'): in

    n = 0
    while n < 3:
        n += 1
        if n == 0:        # never true: n is 1..3 here
            return A
        x = v.uv.x
    return B(x)

llvmpipe takes the `return A` and lavapipe drops the assignment to `x`. Only equality with the
counter's start value after the increment shows it (`n == 7`, `n == 3`, `n < 0`, `n > 3` and a
`for` loop are right), which points at Mesa's loop analysis (induction variables) rather than
at anything shaderkit writes. The GLSL backend emits the loop as written; no workaround is
attempted, since the pattern can't be recognised in general (any expression equal to the start
value would do).
What must hold: GL and WebGPU agree with NumPy. Until Mesa is fixed (or a newer Mesa is what the
tests run on) this is a strict xfail, and the generator leaves a `while` counter unread in its
body (`KNOWN_BUGS` "while_counter" in tests/fuzz/generator.py).
"""

import pytest

SOURCE = '''from shaderkit.lang import *

class V(Varyings):
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    n = 0
    x = 0.5
    while n < 3:
        n += 1
        if n == 0:
            return vec4(1.0)
        x = v.uv.x
    return vec4(0.0, x, 0.0, 0.0)
'''


def _outcome(runtime: str):
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason[runtime] is not None:
        pytest.skip(rt.reason[runtime])
    return check_source(SOURCE, validate=True, run=("numpy", runtime), runtimes=rt)


@pytest.mark.xfail(strict=True, reason="Mesa 22.3.6 (llvmpipe, lavapipe) miscompiles `counter == start` in the loop")
@pytest.mark.parametrize("runtime", ["gl", "webgpu"])
def test_the_drivers_agree_with_numpy(runtime: str) -> None:
    outcome = _outcome(runtime)
    assert outcome.ok and outcome.compared, "\n".join(map(str, outcome.findings))


def test_numpy_runs_the_loop_as_python_does() -> None:
    import numpy as np

    from shaderkit.api import load_source

    uv = np.array([[0.25, 0.5], [0.75, 0.25]], dtype=np.float32)
    color = load_source(SOURCE, "counter.py").run("fs", backend="numpy", inputs={"uv": uv})["color"]
    np.testing.assert_array_equal(color[:, 1], uv[:, 0])  # the loop ran to its end: x = uv.x


@pytest.mark.parametrize("condition", ["n == 7", "n == 3", "n > 3"])
def test_the_drivers_are_right_for_other_comparisons_of_the_counter(condition: str) -> None:
    """The same loop with another condition: every backend agrees (so the effect is fine and the
    failure above is the one comparison)."""
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    available = [r for r in ("gl", "webgpu") if rt.reason[r] is None]
    if not available:
        pytest.skip(f"no driver: {rt.reason}")
    outcome = check_source(SOURCE.replace("n == 0", condition), validate=True, run=("numpy", *available),
                           runtimes=rt)
    assert outcome.ok and outcome.compared, "\n".join(map(str, outcome.findings))
