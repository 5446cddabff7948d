"""Regression: diagnostics were printed in the order the checker found them, not by position.

Found by: issue 20, item 6 (what a new user tripped on).
Bug: module-level constants are checked before function bodies, so an error in a constant at the
end of the file was printed before an error in a helper above it.
What must hold: every error of one run in file order, then line and column.
"""

from __future__ import annotations

import pytest

from shaderkit import ShaderkitError, load_source

EFFECT = '''from shaderkit.lang import *

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2

def helper(x: float) -> float:
    return x + nope1

@fragment
def fs(v: V2F) -> vec4:
    return vec4(helper(v.uv.x), K, 0.0, 1.0)

K = 1.0 + bad_const
'''


def test_errors_come_in_source_order() -> None:
    with pytest.raises(ShaderkitError) as e:
        load_source(EFFECT, "order.py")
    found = [(d.span.line, d.span.col, d.message) for d in e.value.diagnostics]
    assert found == [(8, 16, "unknown name `nope1`"), (14, 11, "unknown name `bad_const`")]
    text = str(e.value)
    assert text.index("order.py:8:16") < text.index("order.py:14:11")
