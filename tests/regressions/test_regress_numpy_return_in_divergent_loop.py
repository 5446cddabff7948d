"""Regression: NumPy keeps running a loop for lanes that already returned from it.

Found by: tests/fuzz differential (a compute entry; NumPy 5.0, WebGPU 1.0), then minimised.
Target: the NumPy backend (`shaderkit/backends/numpy.py`); GL and WebGPU agree with Python.
Bug: in a loop whose trip count differs between lanes (`while n < 5 and v.uv.x < 0.5:`, or
`for i in range(4 - int(v.uv.x * 8.0))`), a `return` directly in the loop body (or under an `if`
whose condition folds to True) records `_done` and `_ret` for the active lanes, but the loop
mask is not narrowed by `~_done`: those lanes go on iterating, and each later iteration
overwrites `_ret`. The emitted code is

    _loop1 = _loop1 & ((n < 5) & (v.uv[..., 0] < 0.5))
    ...
    n = sk.merge(_loop1, n + 1, n)
    _ret = sk.merge(_loop1, sk.vec4(n.astype(np.float32)), _ret)
    _done = _done | _loop1          # <- and `_loop1 = _loop1 & ~_done` is missing

(A return under a data-dependent `if`, `break`, `continue` and `discard` in the same loops are
right.)
What must hold: NumPy, GL and WebGPU agree; the left half is 1.0 (the first iteration returns),
the right half 0.25 (the loop never runs).
Fixed: `masked_loop` in the backend now also emits `_loop1 = _loop1 & ~_done` after a body
that ends with a return (a body whose end no lane reaches), not only after one with a
`continue` mask; "loop_return" is out of `KNOWN_BUGS` in tests/fuzz/generator.py.
"""

import numpy as np
import pytest

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    n = 0
'''
BODY = "        n += 1\n        return vec4(float(n))\n    return vec4(0.25)\n"
LOOPS = {
    "while": "    while n < 5 and v.uv.x < 0.5:\n" + BODY,
    "for": "    for i in range(4 - int(v.uv.x * 8.0)):\n" + BODY,
    "folded if": "    while n < 5 and v.uv.x < 0.5:\n        n += 1\n        if not False:\n"
                 "            return vec4(float(n))\n    return vec4(0.25)\n",
}


@pytest.mark.parametrize("loop", sorted(LOOPS))
def test_a_return_in_a_divergent_loop_ends_the_loop_for_that_lane(loop: str) -> None:
    from shaderkit.api import load_source
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    effect = load_source(HEAD + LOOPS[loop], "loop_return.py")
    uv = np.array([[[0.25, 0.5], [0.75, 0.5]]], np.float32)  # left: the loop runs, right: it doesn't
    out = run_numpy(load_module(effect.outputs("numpy")[0].emitted, "loop_return"), "fs", inputs={"uv": uv})
    assert out["color"][0, :, 0].tolist() == [1.0, 0.25]


@pytest.mark.parametrize("loop", sorted(LOOPS))
def test_gl_and_webgpu_already_end_the_loop(loop: str) -> None:
    """The reference behaviour, on the real drivers (skipped where they are missing)."""
    from fuzz.differential import Runtimes, _run_on

    from shaderkit.api import load_source

    rt = Runtimes.start()
    effect = load_source(HEAD + LOOPS[loop], "loop_return.py")
    uv = np.array([[[0.25, 0.5], [0.75, 0.5]]], np.float32)
    ran = 0
    for name in ("gl", "webgpu"):
        if rt.reason[name] is None:
            out = _run_on(name, effect, "fs", {"inputs": {"uv": uv}})
            assert out["color"][0, :, 0].tolist() == [1.0, 0.25], name
            ran += 1
    if not ran:
        pytest.skip(f"no GPU runtime: {rt.reason}")
