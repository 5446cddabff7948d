"""The front end's shortcuts give what the plain ways give: the lexer's per-first-character
scanners choose the token its one full scanner chooses."""

from __future__ import annotations

import glob
from pathlib import Path

import pytest

from shaderkit.frontend import lexer, parser

REPO = Path(__file__).resolve().parents[1]
SOURCES = sorted({*glob.glob(str(REPO / "library" / "*.py")), *glob.glob(str(REPO / "examples" / "*.py")),
                  str(REPO / "bench" / "effects" / "lit_parallax150.py")})
# What may follow a first character: every way a token goes on, and ways it stops short
TAILS = ["", " ", "x", "1", "_a1", ".5", "5e-3j", "=", "==", "*=", "**", "//=", "..", "...", '"', "'", '""',
         '""x"""', "\n", "\n  #c\n\t", "\\\n", "rb'x'", "#c", "é", "\r\n"]


def _choice(match, text: str) -> tuple[str, int, int] | None:
    m = match(text, 0)
    return (m.lastgroup, m.end(m.lastgroup), m.end()) if m is not None else None


def _scanners() -> lexer.Lexer:
    lex, _ = parser._fast()
    return lex


@pytest.mark.parametrize("code", range(128))
def test_each_ascii_first_character_gets_the_full_scanners_token(code: int) -> None:
    lex = _scanners()
    c = chr(code)
    for tail in TAILS:
        text = c + tail
        assert _choice(lex._by_first.get(c, lex._match), text) == _choice(lex._match, text), repr(text)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(Path(p).relative_to(REPO)))
def test_every_source_scans_as_the_full_scanner_does(path: str) -> None:
    lex = _scanners()
    text = Path(path).read_text(encoding="utf-8")
    pos = 0
    while pos < len(text):
        ours = lex._by_first.get(text[pos], lex._match)(text, pos)
        full = lex._match(text, pos)
        assert (ours.lastgroup, ours.end()) == (full.lastgroup, full.end()), (path, pos)
        pos = full.end()


def test_the_dispatch_is_in_use() -> None:
    by_first = _scanners()._by_first
    assert by_first["("] is not by_first["a"] and by_first["a"] is by_first["z"]


@pytest.mark.parametrize("src", ["é = 1\n", "x = ünïcode + 1\n", "名前 = 2\n", "a = b\u00a0\n"])
def test_non_ascii_text_lexes_as_lark_does(src: str) -> None:
    from test_lexer import assert_same_tokens, parse_both

    assert_same_tokens(src)
    ours, lark = parse_both(src)
    assert ours == lark


@pytest.mark.parametrize("pattern, chars", [
    ("abc", "a"), ("[a-c]x", "abc"), (r"\d+", "0123456789"), ("(?i:k)", "kK"), ("a?b", "ab"),
    ("(?:ab|cd)+", "ac"), ("(?>q)", "q"), ("[^\\W\\d]", None),
])
def test_first_characters(pattern: str, chars: str | None) -> None:
    got = lexer._first_chars(pattern)
    if chars is None:  # (a set too large to spell: check a few)
        assert got is not None and {"a", "Z", "_"} <= got and not {"1", " ", "#"} & got
    else:
        assert got == frozenset(chars)


@pytest.mark.parametrize("pattern", ["a*", "(?:x|)", r"\b", "(?=a)", "(?=x)y", r"(a)?\1b"])
def test_a_pattern_that_may_match_nothing_or_is_not_understood_may_start_anywhere(pattern: str) -> None:
    assert lexer._first_chars(pattern) is None


def test_a_run_of_hand_up_reductions_ends_where_lark_steps_it_to() -> None:
    """Each (terminal, state below) of every one-step run gives the state reached by reducing
    one rule at a time (the grammar's own table, lark's analysis: its gotos)."""
    _, table = parser._fast()
    grammar = parser._grammar()
    lark_states = grammar.states
    below_of: dict[int, set[int]] = {}
    for below, actions in enumerate(lark_states):
        for target in actions.values():
            if target >= 0:
                below_of.setdefault(target, set()).add(below)

    def hands_up(state: int, term: str) -> bool:
        act = table.states[state].get(term)
        return type(act) is tuple and act[2] is None

    checked = 0
    for state, row in enumerate(table.states):
        for term, act in row.items():
            if not hands_up(state, term):
                continue
            for below in below_of.get(state, ()):
                end = state
                while hands_up(end, term):
                    rule = grammar.rules[-1 - lark_states[end][term]]
                    end = lark_states[below][rule.origin]
                assert act[1][below] == end
                checked += 1
    assert checked > 1000
