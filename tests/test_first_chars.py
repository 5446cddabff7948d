"""shaderkit.frontend.first_chars: the lexer's first-character tables come from our own reading
of each terminal's regular expression. It must never leave out a character a match can start
with (checked by brute force against `re` on every terminal of the grammar), and must answer
"any character" (None) for what it doesn't read."""

from __future__ import annotations

import re

import pytest

from shaderkit.frontend import parser
from shaderkit.frontend.first_chars import ASCII, first_chars

# every second character that matters to the grammar's terminals, and the end of the text
_SECOND = ["", *ASCII, "\u00e9", "0", "00", "0.5e+1", "aa", "\"'", "x\n", "\n"]


def _terminals() -> list[tuple[str, str]]:
    return [(t.name, t.regexp) for t in parser._grammar().terminals]


def test_every_terminal_has_a_table_or_is_tried_everywhere() -> None:
    terms = _terminals()
    assert len(terms) > 50
    known = {name: first_chars(rx) for name, rx in terms}
    assert known["NAME"] == frozenset(c for c in ASCII if c.isalpha() or c == "_")
    assert known["NUMBER"] == frozenset("0123456789.")
    assert known["STRING"] == frozenset("rubfRUBF\"'")
    assert known["_NEWLINE"] == frozenset("\r\n#")
    assert sum(v is None for v in known.values()) == 0  # the grammar uses nothing it can't read


@pytest.mark.parametrize("name,rx", _terminals())
def test_no_character_a_match_starts_with_is_left_out(name: str, rx: str) -> None:
    chars = first_chars(rx)
    if chars is None:
        return
    compiled = re.compile(rx)
    for c in ASCII:
        if c in chars:
            continue
        hits = [c + rest for rest in _SECOND if compiled.match(c + rest)]
        assert hits == [], f"{name} matches {hits[:3]!r}, which start outside its table"


@pytest.mark.parametrize("pattern,expected", [
    ("abc", "a"),
    ("a?b", "ab"),
    ("(?:x|y)*z", "xyz"),
    ("(?i:a)", "aA"),
    ("(?P<n>q)r", "q"),
    ("[^\\W\\d]", None),  # (a class: asked of `re`; checked in full below)
    ("\\x41|\\d", "A0123456789"),
    ("[]a]", "]a"),
    ("a{0,2}b", "ab"),
    ("a{x", "a"),  # a `{` that starts no repeat is a literal
])
def test_small_patterns(pattern: str, expected: str | None) -> None:
    got = first_chars(pattern)
    if expected is None:
        assert got == frozenset(c for c in ASCII if re.fullmatch(pattern, c))
    else:
        assert got == frozenset(expected)


@pytest.mark.parametrize("pattern", [
    "", "a*", "(?:a|)", "^a", "a$", "\\ba", "(?=a)a", "(?<!b)a", "(a)\\1", "(?(1)a|b)", "(?i)a",
    "(?-i:a)", "[a", "(a", "a)", "*a", "\\Aa", "a**",
])
def test_what_it_does_not_read_or_can_match_empty_is_any_character(pattern: str) -> None:
    assert first_chars(pattern) is None
