"""Regression: a bare uniform field name got no hint.

Found by: issue 20, item 6 (what a new user tripped on).
Bug: `rim_power` written where `h.rim_power` was meant (the field of the uniform-block parameter
`h`) was "unknown name `rim_power`" with no hint, or a did-you-mean of an unrelated name.
What must hold: the hint names the parameter's field, for uniform blocks and stage inputs alike.
"""

from __future__ import annotations

import pytest

from shaderkit import ShaderkitError, load_source

EFFECT = '''from shaderkit.lang import *

class Rim(Uniforms):
    rim_power: float = 2.0

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(h: Rim, v: V2F) -> vec4:
    a = rim_power
    b = uv.x
    return vec4(a, b, 0.0, 1.0)
'''


def test_the_hint_names_the_parameters_field() -> None:
    with pytest.raises(ShaderkitError) as e:
        load_source(EFFECT, "rim.py")
    got = [(d.span.line, d.span.col, d.message, d.hint) for d in e.value.diagnostics]
    assert got == [
        (12, 9, "unknown name `rim_power`",
         "did you mean `h.rim_power`? (`rim_power` is a field of the parameter `h`)"),
        (13, 9, "unknown name `uv`", "did you mean `v.uv`? (`uv` is a field of the parameter `v`)"),
    ]
