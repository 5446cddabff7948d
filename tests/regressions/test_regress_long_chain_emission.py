"""Regression: a 500-operand sum compiles, then GLSL and WGSL emission die of RecursionError.

Found by: tests/test_hostile.py probing below the bounds (MAX_CHAIN = 2000 operands).
Bug: `shaderkit/backends/glsl.py` (expression writer, around lines 215/606) and
`shaderkit/backends/wgsl.py` (around lines 265/1171) recurse once per operand of a
left-nested `BinOp` chain; past ~450 operands Python's default recursion limit (1000, which
only the front end raises) is exceeded. The checker accepts such chains (E005 starts at 2001
operands), so every chain it accepts must emit: glsl330, glsl450, gles300, wgsl and numpy.
What must hold: `v.uv.x + v.uv.x + ... ` (500 and 2000 operands) emits for every target,
or, if the lead prefers a lower bound, ends in E005 at the chain (never a RecursionError).
"""

import pytest

from shaderkit.api import load_source
from shaderkit.diagnostics import ShaderkitError

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''


def chain(n: int, op: str = "+") -> str:
    return HEAD + "    x = " + f" {op} ".join(["v.uv.x"] * n) + "\n    return vec4(x)\n"


@pytest.mark.parametrize("n", [500, 2000])
@pytest.mark.parametrize("target", ["glsl330", "glsl450", "gles300", "wgsl"])
def test_every_chain_the_checker_accepts_is_emitted(n: int, target: str) -> None:
    try:
        effect = load_source(chain(n), "chain.py")
    except ShaderkitError as exc:  # a lower bound is an acceptable fix, a RecursionError is not
        assert [d.code for d in exc.diagnostics] == ["E005"]
        return
    text = effect.outputs(target)[0].emitted.text
    assert text.count("v_uv.x") + text.count("uv.x") >= n
