"""Regression: `sum([... for ...])` was only "unknown name `sum`".

Found by: issue 20, item 6 (what a new user tripped on).
Bug: the callee was checked first and the call given up, so the list comprehension, the construct
the user has to rewrite, was never mentioned, and `sum` had no hint.
What must hold: E020 for `sum` with the loop to write instead, and E002 at the comprehension.
"""

from __future__ import annotations

import pytest

from shaderkit import ShaderkitError, load_source

EFFECT = '''from shaderkit.lang import *

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V2F) -> vec4:
    a = sum([v.uv.x * float(i) for i in range(3)])
    return vec4(a, 0.0, 0.0, 1.0)
'''


def test_sum_and_the_comprehension_are_both_explained() -> None:
    with pytest.raises(ShaderkitError) as e:
        load_source(EFFECT, "total.py")
    got = [(d.code, d.span.line, d.span.col, d.message) for d in e.value.diagnostics]
    assert got == [("E020", 9, 9, "unknown name `sum`"),
                   ("E002", 9, 14, "list comprehension is not supported in effects")]
    assert "for i in range(n): total +=" in e.value.diagnostics[0].hint
