"""Regression: comparison and `and`/`or` chains are not bounded by MAX_CHAIN.

Found by: tests/test_hostile.py (operator chains of 3,000 and 10,000 operands).
Bug: docs/diagnostics.md says E005 covers "an operator chain over 2000 operands", and the
parser's `binchain` rule enforces it for arithmetic, but `a < b < c < ...` (the `comparison`
rule) and `a and b and ...` (`and_op`/`or_op`) take any number of operands: 10,000 compile (in
~10 s), and then the GLSL/WGSL writers die of RecursionError
(tests/regressions/test_regress_long_chain_emission.py).
What must hold: a chain of 2,100 comparisons or `and`s (`or` is the same rule) ends in E005 at
the chain, like 2,100 `+`.
"""

import pytest

from shaderkit.compiler import compile_source
from shaderkit.diagnostics import ShaderkitError

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''


@pytest.mark.parametrize("joiner", [" < ", " and "])
def test_a_chain_of_2100_comparisons_or_ands_is_E005(joiner: str) -> None:
    operand = "v.uv.x" if joiner == " < " else "(v.uv.x < 0.5)"
    text = HEAD + "    b = " + joiner.join([operand] * 2100) + "\n    return vec4(float(b))\n"
    with pytest.raises(ShaderkitError) as info:
        compile_source(text, "chain.py")
    assert [d.code for d in info.value.diagnostics] == ["E005"]
    assert info.value.diagnostics[0].span.line == 7
