"""Regression: the E041 message for a long literal repeats the whole literal.

Found by: tests/test_hostile.py (a 5,000-digit hex literal, a 5,000-digit float).
Bug: "integer literal `0xffff...` does not fit in 32 bits" prints all 5,000 digits (the
message is 5 KB and the caret line as long): not "a clear error". The decimal int of 5,000
digits gets E002 "numeric literal this long", so the wording exists.
What must hold: every diagnostic message stays under 200 characters; the span (not the
message) shows where the literal is.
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


@pytest.mark.parametrize("literal", ["0x" + "f" * 5000, "0b" + "1" * 5000])
def test_a_diagnostic_for_a_huge_literal_is_short(literal: str) -> None:
    with pytest.raises(ShaderkitError) as info:
        compile_source(HEAD + f"    x = {literal}\n    return vec4(1.0)\n", "long.py")
    for d in info.value.diagnostics:
        assert len(d.message) < 200, d.message[:300]
