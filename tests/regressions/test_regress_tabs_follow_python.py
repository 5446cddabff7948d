"""Regression: mixed tabs and spaces that Python rejects were accepted (tab = 8 columns).

Found by: issue 19 item 10 (odd encodings and indentation).
Bug: the indenter counted a tab as 8 columns wherever it stood (lark's PythonIndenter), and
never checked the indentation with a tab as 1 column, as Python's tokenizer does. So
`    if x:` followed by `\\treturn x` was accepted though Python raises TabError: with a tab as 1
column the line is not inside the `if`, so the block a line belongs to depended on the reader's
tab width; and ` \\t` (a tab after a space, 8 columns in Python) counted as 9.
What must hold: effects indent exactly as Python: every mix Python accepts is accepted with the
same blocks, every TabError is an E001 "inconsistent use of tabs and spaces" at that line.
"""

from __future__ import annotations

import itertools

import pytest

from shaderkit.api import load_source
from shaderkit.compiler import compile_source
from shaderkit.diagnostics import ShaderkitError
from shaderkit.frontend.parser import parse_module

INDENTS = ["".join(p) for n in (1, 2, 3) for p in itertools.product(" \t", repeat=n)]


def python_verdict(src: str) -> str | None:
    try:
        compile(src, "t.py", "exec")
    except TabError:
        return "tab"
    except SyntaxError:
        return "syntax"
    return None


def our_verdict(src: str) -> str | None:
    try:
        parse_module(src, "t.py")
    except ShaderkitError as e:
        return "tab" if "tabs and spaces" in e.diagnostics[0].message else "syntax"
    return None


def test_every_mix_of_up_to_three_blanks_on_three_lines_is_judged_as_python_does() -> None:
    disagree = []
    for a, b, c in itertools.product(INDENTS, INDENTS, INDENTS):
        src = f"def f(x: float) -> float:\n{a}if x > 0.0:\n{b}y = 1.0\n{c}z = 2.0\n"
        if python_verdict(src) != our_verdict(src):
            disagree.append((src, python_verdict(src), our_verdict(src)))
    assert not disagree, f"{len(disagree)} of {len(INDENTS) ** 3}, e.g. {disagree[:3]}"


HEAD = "class V(Varyings):\n    position: vec4 = builtin.position\n    uv: vec2\n\n"


def test_the_tab_error_is_reported_at_its_line() -> None:
    src = HEAD + "@fragment\ndef fs(v: V) -> vec4:\n    if v.uv.x > 0.5:\n\treturn vec4(1.0)\n    return vec4(0.0)\n"
    assert python_verdict(src) == "tab"
    with pytest.raises(ShaderkitError) as e:
        compile_source(src, "fx.py")
    d = e.value.diagnostics[0]
    assert (d.code, d.span.line, d.span.col) == ("E001", 8, 1)
    assert "inconsistent use of tabs and spaces in indentation" in d.message


def test_consistent_tabs_compile_to_the_same_code_as_spaces() -> None:
    body = "@fragment\ndef fs(v: V) -> vec4:\n{i}if v.uv.x > 0.5:\n{i}{i}return vec4(1.0)\n{i}return vec4(0.0)\n"
    for target in ("glsl330", "wgsl"):
        spaces = load_source(HEAD + body.format(i="    "), "fx.py").outputs(target)
        tabs = load_source(HEAD + body.format(i="\t"), "fx.py").outputs(target)
        assert [o.emitted.text for o in spaces] == [o.emitted.text for o in tabs]
