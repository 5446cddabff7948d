"""Regression: `case` (after another statement) and `match` can't be used as names.

Found by: tests/fuzz differential (a local named `case`, second statement of an `if` block).
Bug: Python's `match` and `case` are soft keywords: `case = x` and `match = 1.0` are valid
Python (docs/language.md: effects parse with Python's own ast.parse). The grammar has a
`match_stmt` rule (so that a `match` statement gets E002 "use if/elif"), which turns them into
hard keywords in some LALR states: `case = x` compiles as the *first* statement of a block but
is "E001 syntax error: unexpected `case`" after any other statement, and `match = 1.0` is E001
everywhere. Whether a line parses must not depend on what precedes it.
What must hold: both names compile wherever a name can stand (if the lead prefers to reserve
them, then one diagnostic naming the reserved word, in every position; update this test).
Fixed: `match` and `case` are NAMEs to the lexer; the postlexer retypes them as the grammar's
MATCH / CASE only where they begin a match statement or a case clause (a `match` statement
still gets E002 "use if/elif").
"""

import ast

import pytest

from shaderkit.compiler import compile_source

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''
BODIES = {
    "first statement": "    {n} = v.uv.x\n    return vec4({n})\n",
    "second statement": "    x = v.uv.x\n    {n} = x\n    return vec4({n})\n",
    "in a block": "    y = 0.0\n    if v.uv.x < 0.5:\n        y = 1.0\n        {n} = y\n    return vec4(y)\n",
}


@pytest.mark.parametrize("name", ["case", "match"])
@pytest.mark.parametrize("where", sorted(BODIES))
def test_python_accepts_the_soft_keywords_as_names(name: str, where: str) -> None:
    ast.parse(HEAD + BODIES[where].format(n=name))


@pytest.mark.parametrize("name, where", [("case", "second statement"), ("case", "in a block"),
                                         ("match", "first statement"), ("match", "second statement")])
def test_soft_keywords_are_names_in_every_position(name: str, where: str) -> None:
    compile_source(HEAD + BODIES[where].format(n=name), "soft.py")


def test_case_is_already_a_name_as_the_first_statement() -> None:
    compile_source(HEAD + BODIES["first statement"].format(n="case"), "soft.py")
