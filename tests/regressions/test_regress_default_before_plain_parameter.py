"""Regression: a parameter without a default after one with a default is accepted.

Found by: tests/fuzz differential (the generator wrote one; Python's `ast.parse` refuses it).
Bug: the language is a strict subset of Python (docs/language.md: "It parses with Python's
own ast.parse"), but `def h(a: float = 1.0, b: float) -> float` compiles: the grammar's
`parameters` rule allows any order, and positional arguments then fill `a` first, so
`h(2.0)` is reported at the call ("argument `b` ...") instead of at the definition.
What must hold: the definition is an error at the parameter `b` (line 1), as in Python
("non-default argument follows default argument").
"""

import ast

import pytest

from shaderkit.compiler import compile_source
from shaderkit.diagnostics import ShaderkitError

SOURCE = '''def h(a: float = 1.0, b: float) -> float:
    return a + b

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    return vec4(h(2.0, 3.0))
'''


def test_python_refuses_it() -> None:
    with pytest.raises(SyntaxError):
        ast.parse(SOURCE)


def test_a_plain_parameter_after_a_defaulted_one_is_an_error_at_the_definition() -> None:
    with pytest.raises(ShaderkitError) as info:
        compile_source(SOURCE, "defaults.py")
    assert info.value.diagnostics[0].span.line == 1
