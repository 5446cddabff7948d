"""The fused lexer (shaderkit/frontend/lexer.py) and our LALR loop give exactly what lark's own
pipeline gives: the same tokens at the same positions, the same syntax tree, the same errors.

lark's pipeline (its basic lexer, `PythonIndenter` and the depth bound, then `Lark.parse`) is the
reference; ours is the one every compile uses, and the fallback where lark's internals differ.
"""

from __future__ import annotations

import glob
from pathlib import Path

import pytest
from fuzz.mutate import Mutant, mutants, seeds
from hypothesis import HealthCheck, given, settings

from shaderkit.diagnostics import ShaderkitError
from shaderkit.frontend import parser

REPO = Path(__file__).resolve().parents[1]
EFFECTS = sorted({*glob.glob(str(REPO / "library" / "*.py")), *glob.glob(str(REPO / "examples" / "*.py")),
                  *glob.glob(str(REPO / "tests" / "effects" / "**" / "*.py"), recursive=True),
                  str(REPO / "bench" / "effects" / "lit_parallax150.py")})

# Where the indenter, the line counter and the lexer's corners meet.
CORNERS = {
    "unclosed bracket at the end": "x = f(1,\n",
    "newlines inside brackets": "x = (1 +\n     2)\ny = [\n  3,\n]\n",
    "a comment at every indent": "def f():\n    # a\n    x = 1  # b\n# c\n    return x\n",
    "tabs and spaces": "def f():\n\tif x:\n\t\treturn 1\n\treturn 2\n",
    "line continuation": "x = 1 + \\\n    2\n",
    "crlf": "def f():\r\n    return 1\r\n",
    "triple-quoted string over lines": 'x = """a\nb\nc"""\ny = 1\n',
    "bad dedent": "def f():\n        x = 1\n    y = 2\n",
    "stray character": "x = 1 $ 2\n",
    "stray closing bracket": "x = 1)\ny = 2\n",
    "keywords and names": "iffy = if_ = elif_x = None\nif iffy: pass\n",
    "soft keywords": "match = 1\ncase = match\nmatch x:\n    case 1:\n        pass\n",
    "empty": "",
    "only a comment": "# nothing\n",
    "deep indentation": "".join("    " * i + "if x:\n" for i in range(103)) + "    " * 103 + "pass\n",
    "deep brackets": "x = " + "(" * 105 + "1" + ")" * 105 + "\n",
    "numbers": "x = 0x1F + 0o7 + 0b1 + 1_000 + 1.5e-3 + .5 + 5. + 3j\n",
    "dedent to the end": "def f():\n    if x:\n        return 1",
}


def _fields(t) -> tuple:
    return (t.type, str(t), t.start_pos, t.line, t.column, t.end_line, t.end_column, t.end_pos)


def _outcome(tokens) -> tuple[list[tuple], str | None]:
    """The tokens until the stream ends or raises, and what it raised."""
    seen: list[tuple] = []
    try:
        for t in tokens:
            seen.append(_fields(t))
    except Exception as e:  # noqa: BLE001 - the kind and text of the error are compared
        return seen, f"{type(e).__name__}: {getattr(e, 'line', '')}:{getattr(e, 'column', '')} {e}"
    return seen, None


def _as_stream(tokens: list):
    """The parser's token list as a stream that raises where the lexer stopped, as lark's does."""
    for t in tokens:
        if isinstance(t, parser._LexerError):
            raise t.error
        yield t


def assert_same_tokens(src: str) -> None:
    lexer, _ = parser._fast()
    ours, our_error = _outcome(_as_stream(parser._lexed(lexer, src)))
    theirs, their_error = _outcome(parser._parser().lex(src))
    if their_error is None:
        last = theirs[-1] if theirs and theirs[-1][1] else None  # lark: `if token` (a dedent's text is "")
        end = ("$END", "", *(last[2:] if last else (0, 1, 1, None, None, None)))
        theirs.append(end)
    elif their_error.startswith("AssertionError"):
        # lark's indenter asserts on a stray closing bracket, after handing it on: the parser
        # stops there (the parse comparisons check that), so only the tokens up to it count
        ours, our_error, their_error = ours[: len(theirs)], None, None
    assert ours == theirs
    assert (our_error is None) == (their_error is None)
    if our_error is not None:
        assert our_error.split(" ", 1)[0] == their_error.split(" ", 1)[0]


def parse_both(src: str, path: str = "effect.py") -> tuple[str, str]:
    """`parse_module` through our loop and through `Lark.parse`: the tree's repr, or the diagnostics."""
    results = []
    for fast in (parser._fast, lambda: None):
        saved = parser._fast
        parser._fast = fast
        parser._MODULE_CACHE.clear()
        try:
            results.append(repr(parser.parse_module(src, path)))
        except ShaderkitError as e:
            results.append("error: " + "\n".join(d.render({path: src}) if hasattr(d, "render") else repr(d)
                                                  for d in e.diagnostics))
        finally:
            parser._fast = saved
            parser._MODULE_CACHE.clear()
    return results[0], results[1]


def test_our_loop_is_the_one_in_use() -> None:
    assert parser._fast() is not None


@pytest.mark.parametrize("path", EFFECTS, ids=lambda p: str(Path(p).relative_to(REPO)))
def test_every_effect_lexes_and_parses_as_lark_does(path: str) -> None:
    src = Path(path).read_text(encoding="utf-8")
    src = src if src.endswith("\n") else src + "\n"
    assert_same_tokens(src)
    ours, lark = parse_both(src, path)
    assert ours == lark


@pytest.mark.parametrize("name", sorted(CORNERS))
def test_corners_lex_and_parse_as_lark_does(name: str) -> None:
    src = CORNERS[name]
    src_n = src if src.endswith("\n") else src + "\n"
    assert_same_tokens(src_n)
    ours, lark = parse_both(src)
    assert ours == lark


def test_a_syntax_error_is_reported_at_the_same_token() -> None:
    ours, lark = parse_both("def f(:\n    return 1\n")
    assert ours.startswith("error: ") and ours == lark
    assert "E001" in ours


MUTANTS = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                   max_examples=150)


def assert_mutant_as_lark_does(m: Mutant) -> None:
    src = m.text if m.text.endswith("\n") else m.text + "\n"
    if "\x00" not in src:  # (parse_module refuses NUL before lexing)
        if tab_error_before_lark_differs(src):
            return
        assert_same_tokens(src)
    ours, lark = parse_both(m.text, m.path)
    assert ours == lark


def tab_error_before_lark_differs(src: str) -> bool:
    """Where our lexer stops with Python's TabError, lark's indenter (a tab is 8 columns, no
    second measure) goes on: there Python is the reference. The tokens before it are lark's,
    Python refuses the text too, and the diagnostic says so; True if this was such a text."""
    from shaderkit.frontend.lexer import InconsistentTabs

    lexer, _ = parser._fast()
    tokens = parser._lexed(lexer, src)
    if not (tokens and isinstance(tokens[-1], parser._LexerError) and isinstance(tokens[-1].error, InconsistentTabs)):
        return False
    theirs, _ = _outcome(parser._parser().lex(src))
    ours = [_fields(t) for t in tokens[:-1]]
    assert ours == theirs[: len(ours)]
    with pytest.raises(SyntaxError):  # (TabError, or an error Python meets first)
        compile(src, "effect.py", "exec")
    with pytest.raises(ShaderkitError) as e:
        parser._MODULE_CACHE.clear()
        parser.parse_module(src, "effect.py")
    assert e.value.diagnostics[0].code == "E001"
    return True


@settings(MUTANTS)
@given(mutants("byte"))
def test_byte_mutants_lex_and_parse_as_lark_does(m: Mutant) -> None:
    assert_mutant_as_lark_does(m)


@settings(MUTANTS)
@given(mutants("token"))
def test_token_mutants_lex_and_parse_as_lark_does(m: Mutant) -> None:
    assert_mutant_as_lark_does(m)


def test_the_seeds_cover_the_library() -> None:
    assert {"crt.py", "jelly.py"} <= {Path(p).name for p in seeds()}


@pytest.mark.parametrize("literal", ['""', "''", '""""""', '"a"', "'b c'", '"""doc\nstring"""', "'''x'''",
                                     '"\'\'"', '"""a "quoted" b"""', r'"tab\t"', r"'\''", 'r"raw\\n"',
                                     'b"bytes"', '"crlf\r"', '"""a\r\nb"""', 'f"{x}"', '"é ü"'])
def test_a_string_literal_means_what_python_says(literal: str) -> None:
    try:
        want = str(__import__("ast").literal_eval(literal))
    except (ValueError, SyntaxError):
        return  # (f-strings: the builder keeps the text; not a value either way)
    assert parser._string_value(literal) == want


@pytest.mark.parametrize("text", ["0", "7", "1_000", "0x1F", "0X1f", "0o17", "0b1010", "0B1_0", "1.5", ".5",
                                  "5.", "1e3", "1E-3", "2.5e+2", "0_1"])
def test_a_number_literal_means_what_python_says(text: str) -> None:
    module = parser.parse_module(f"x = {text}\n", "n.py")
    number = module.body[0].value
    want = 1 if text == "0_1" else eval(text)  # (Python refuses `0_1`; shaderkit reads it as 1)
    assert number.value == want and type(number.value) is type(want) and number.text == text
    assert number.is_float == isinstance(want, float)
