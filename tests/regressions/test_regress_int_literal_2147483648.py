"""Regression: the literal `2147483648` silently means -2147483648.

Found by: tests/test_hostile.py (literals at the 32-bit edges).
Bug: in an int context the checker accepts `2147483648` (so that `-2147483648` can be written)
but then emits it as `(-2147483647 - 1)` / `i32(-2147483648)`, also when it isn't negated:
`x = 2147483648` is x = -2147483648, and `2147483647 + 1` folds to it too. Python (the
language's meaning) says 2147483648. `2147483649` .. `4294967295` become `uint` instead, and
`4294967296` is E041, so this one value is the odd one out.
What must hold: `float(2147483648)` is 2147483648.0 (the literal as uint, like 2147483649), or
the literal is E041; never a negative number. (`2147483647 + 1` wrapping is documented: ints
wrap at 32 bits. A literal isn't arithmetic.)
"""

import numpy as np

from shaderkit.api import load_source
from shaderkit.diagnostics import ShaderkitError

SOURCE = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    x = 2147483648
    return vec4(float(x) / 2147483648.0)
'''


def test_the_literal_2147483648_is_never_negative() -> None:
    from shaderkit.runtime.numpy_runner import load_module, run_numpy

    try:
        effect = load_source(SOURCE, "edge.py")
    except ShaderkitError as exc:
        assert exc.diagnostics[0].code == "E041"
        return
    out = run_numpy(load_module(effect.outputs("numpy")[0].emitted, "edge"), "fs",
                    inputs={"uv": np.zeros((1, 1, 2), np.float32)})
    assert out["color"][0, 0, 0] == 1.0
    for target in ("glsl330", "wgsl"):
        assert "-2147483" not in effect.outputs(target)[0].emitted.text
