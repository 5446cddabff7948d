"""Regression: 10,000 chained `**` (or conditional expressions) crash the parser with VisitError.

Found by: tests/test_hostile.py (10,000-level nesting of every operator).
Bug: `x ** x ** ...` and `a if c else a if c else ...` nest to the right, so the parse tree
is 10,000 levels deep. lark's Transformer recursion overflows; lark wraps the RecursionError
in `lark.exceptions.VisitError`, and `shaderkit.frontend.parser.parse_module` re-raises any
VisitError that isn't a `_ChainTooLong` (parser.py, `except VisitError`). The user sees an
internal error instead of E005 ("program nested too deeply"), which unary minus, `not` and
brackets at the same depth do get.
What must hold: 10,000 chained `**` end in a ShaderkitError with E005 (the conditional chain
has the same cause and is not a separate case, to keep this test short).
"""

from fuzz.bounded import bounded

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''


def compile_text(text: str) -> None:
    from shaderkit.compiler import compile_source

    compile_source(text, "deep.py")


def test_ten_thousand_chained_powers_are_E005() -> None:
    text = HEAD + "    x = " + " ** ".join(["v.uv.x"] * 10_000) + "\n    return vec4(x)\n"
    r = bounded(compile_text, text, seconds=60)
    assert r.kind == "error" and r.codes == ["E005"], str(r)
