"""Regression: a long run of digits takes quadratic time to lex (hostile-input slowdown).

Found by: tests/test_hostile.py (a 5,000-digit int takes seconds; it should take milliseconds).
Bug: the grammar's `IMAG_NUMBER.2` terminal (grammar/shaderkit.lark),
`/(\\d[\\d_]*\\.?\\d*([eE][-+]?\\d+)?|\\.\\d+([eE][-+]?\\d+)?)[jJ]/`, is tried first at every
number; on n digits without a `j`, `[\\d_]*` and `\\d*` can split the run in n ways, so the
regex backtracks O(n^2): 1,000 digits 0.07 s, 4,000 digits 0.9 s per match, and the lexer
matches several times. A 1 MiB effect (the size bound) of digits would take hours.
Writing the optional fraction unambiguously, e.g. `\\d[\\d_]*(\\.[\\d_]*)?`, makes it linear.
What must hold: a 50,000-digit literal (50 KB, far under the 1 MiB bound) ends in a clear
error within a few seconds.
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

    compile_source(text, "digits.py")


def test_a_fifty_thousand_digit_literal_is_refused_quickly() -> None:
    r = bounded(compile_text, HEAD + "    x = " + "7" * 50_000 + "\n    return vec4(1.0)\n", seconds=3)
    assert r.kind == "error" and r.codes[0] in ("E002", "E041"), str(r)
