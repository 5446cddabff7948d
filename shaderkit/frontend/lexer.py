"""The tokens lark's parser reads, in one pass: lark's basic lexer, Python's indenter and the
depth bound fused into one loop over a regular expression built from the grammar's terminals
(per first character, one of only the terminals that can start there).

lark's own pipeline (its lexer, a line counter, `PythonIndenter`, our bound check: a generator
layer each) gives the same tokens, positions included (tests/test_lexer.py compares the two on
every library effect and on generated programs); this one does a few C calls and one Python step
per token. An error stops it, but is only raised when the parser gets to that place, as with
lark's lazy lexer: a syntax error earlier in the file is still the one reported.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator

from lark import Token
from lark.exceptions import UnexpectedCharacters
from lark.indenter import DedentError

from shaderkit.frontend.first_chars import ASCII as _ASCII
from shaderkit.frontend.first_chars import first_chars as _first_chars
from shaderkit.frontend.grammar_table import Terminal
from shaderkit.frontend.lark_adapter import token

# how each bracket changes the depth: one look-up per token for both kinds
_BRACKETS = {"LPAR": 1, "LSQB": 1, "LBRACE": 1, "RPAR": -1, "RSQB": -1, "RBRACE": -1}
_TAB_LEN = 8  # Python's tokenizer (a tab moves to the next multiple of 8)
_BOM = "\ufeff"


class TooDeep(Exception):
    """More open brackets or indentation levels than the bound, at `tok`."""

    def __init__(self, tok: Token):
        self.tok = tok


class InconsistentTabs(Exception):
    """Python's TabError: the indentation at `tok` (a newline) means a different block with a
    tab as 8 columns than with a tab as 1."""

    def __init__(self, tok: Token):
        self.tok = tok


class Lexer:
    """Built from the grammar's terminals as lark reads them (`grammar_table.Terminal`): the
    same terminals in the same order as lark's basic lexer, and the same keyword rule (a string
    terminal that a regular terminal matches whole, such as `if` for NAME, is found by looking
    the match up)."""

    def __init__(self, terminals_in: Iterable[Terminal], ignore: Iterable[str], max_nesting: int):
        terminals = sorted(terminals_in, key=lambda t: (-t.priority, -t.max_width, -len(t.value), t.name))
        by_name = {t.name: t for t in terminals}
        keywords: dict[str, dict[str, str]] = {}
        embedded = set()
        for r in terminals:
            if r.kind != "re":
                continue
            rx = re.compile(r.regexp)
            for s in terminals:
                if s.kind == "str" and s.priority == r.priority:
                    m = rx.match(s.value)
                    if m is not None and m.group(0) == s.value:
                        keywords.setdefault(r.name, {})[s.value] = s.name
                        if set(s.flags) <= set(r.flags):
                            embedded.add(s.name)
        scanned = [t for t in terminals if t.name not in embedded]
        self._ignore = ignore = frozenset(ignore)
        # Blanks between tokens are skipped with the token before them (one match, not two),
        # where the grammar ignores a run of blanks and no other terminal starts with one.
        blank_name = next((t.name for t in scanned if t.name in ignore and _is_blanks(t.regexp)), None)
        blank = f"(?:{by_name[blank_name].regexp})?" if blank_name else ""

        # Each alternative is the terminal's pattern, then an empty group named after it (the last
        # group closed: `lastgroup` is the terminal, and where the group is the token ends), then
        # the blanks after it. With the group around the pattern, as lark writes it, `re` enters
        # every alternative to fail it; one that starts with a literal or a set is skipped on its
        # first character.
        def scanner(blank: str, kept: Iterable[Terminal] = scanned) -> re.Pattern:
            return re.compile("|".join(f"(?:{t.regexp})(?P<{t.name}>)"
                                       + (blank if t.name not in ignore else "") for t in kept))

        rx = scanner(blank)
        if blank and any((m := rx.match(c + "x")) is None or m.lastgroup != blank_name for c in " \t\f"):
            blank = ""  # another terminal starts with a blank: blanks are tokens of their own
            rx = scanner(blank)
        self._match = rx.match
        # `re` tries the alternatives in turn, and enters the ones it can't skip on their first
        # character (~40 of them, a group each): per ASCII first character, a scanner of only the
        # alternatives that can start with it, in the same order (so the same one wins).
        firsts = [_first_chars(t.regexp) for t in scanned]
        by_alternatives: dict[tuple[int, ...], Callable] = {}
        self._by_first: dict[str, Callable] = {}
        for c in _ASCII:
            kept = tuple(i for i, first in enumerate(firsts) if first is None or c in first)
            if kept:  # (none: the full scanner, which fails there too)
                if kept not in by_alternatives:
                    by_alternatives[kept] = scanner(blank, [scanned[i] for i in kept]).match
                self._by_first[c] = by_alternatives[kept]
        self._keywords = keywords
        self._allowed = {t.name for t in scanned} - ignore
        self._max_nesting = max_nesting

    def tokens(self, text: str) -> Iterator[Token]:
        """The tokens of `lex`, then its error raised."""
        tokens, error = self.lex(text)
        yield from tokens
        if error is not None:
            raise error

    def lex(self, text: str) -> tuple[list[Token], Exception | None]:
        """The tokens of `text` through `$END`; or those before the first error, and the error
        (`UnexpectedCharacters`, `DedentError` or `TooDeep`), to raise where the parser gets to it."""
        # (`before` is the offset before the line's first character: a column is `pos - before`)
        pos, line, before, end_of_text = 0, 1, -1, len(text)
        if text.startswith(_BOM):  # (as Python: a UTF-8 BOM starts the file; columns count after it)
            pos, before = 1, 0
        paren, levels, alt_levels = 0, [0], [0]  # (alt: the same indents with tab = 1; `_tab_error`)
        too_deep = False  # paren > bound or len(levels) > bound: raised at the next token, as lark's chain did
        tok = None  # the last token scanned (not an ignored one)
        out: list[Token] = []
        while pos < end_of_text:
            m = self._by_first.get(text[pos], self._match)(text, pos)
            if m is None:
                return out, UnexpectedCharacters(text, pos, line, pos - before, allowed=self._allowed)
            name = m.lastgroup
            end = m.end(name)
            value = text[pos:end]
            kw = self._keywords.get(name)
            typ = name if kw is None else kw.get(value, name)
            start_line, column = line, pos - before
            if "\n" in value:
                line += value.count("\n")
                before = pos + value.rindex("\n")
            if name in self._ignore:  # (blanks are rarely here: they go with the token before)
                pos = m.end()
                continue
            tok = token(typ, value, pos, start_line, column, line, end - before, end)
            pos = m.end()
            # Python's indenter: newlines inside brackets vanish; a line's indent opens or closes blocks
            if typ == "_NEWLINE":
                if paren > 0:
                    continue
                if too_deep:
                    return out, TooDeep(tok)
                out.append(tok)
                indent_str = value.rsplit("\n", 1)[1]
                indent, alt = _indents(indent_str) if "\t" in indent_str else (len(indent_str), len(indent_str))
                if _tab_error(indent, alt, levels, alt_levels):
                    return out, InconsistentTabs(tok)
                if indent > levels[-1]:
                    levels.append(indent)
                    alt_levels.append(alt)
                    indent_tok = Token.new_borrow_pos("_INDENT", indent_str, tok)
                    if len(levels) > self._max_nesting:
                        return out, TooDeep(indent_tok)
                    out.append(indent_tok)
                else:
                    while indent < levels[-1]:
                        levels.pop()
                        alt_levels.pop()
                        out.append(Token.new_borrow_pos("_DEDENT", indent_str, tok))
                    if indent != levels[-1]:
                        expected = levels[-1]
                        return out, DedentError(f"Unexpected dedent to column {indent}. Expected dedent to {expected}")
                too_deep = len(levels) > self._max_nesting
                continue
            if too_deep:
                return out, TooDeep(tok)
            out.append(tok)
            step = _BRACKETS.get(typ)
            if step is not None:  # (after a closing one too_deep stays False: it was, to get here)
                paren += step
                too_deep = paren > self._max_nesting
        while len(levels) > 1:
            levels.pop()
            out.append(Token.new_borrow_pos("_DEDENT", "", tok) if tok else Token("_DEDENT", "", 0, 0, 0, 0, 0, 0))
        # what lark's parser appends: the end, at the last token it was given, or (as lark does
        # for a last token whose text is empty, a dedent) at the start of the file
        last = out[-1] if out else None
        out.append(Token.new_borrow_pos("$END", "", last) if last else Token("$END", "", 0, 1, 1))
        return out, None


def _indents(indent: str) -> tuple[int, int]:
    """A line's indentation as Python's tokenizer measures it twice: a tab to the next multiple
    of 8 columns, and a tab as 1 (a form feed restarts both)."""
    col = alt = 0
    for c in indent:
        if c == "\t":
            col = (col // _TAB_LEN + 1) * _TAB_LEN
            alt += 1
        elif c == "\f":
            col = alt = 0
        else:
            col += 1
            alt += 1
    return col, alt


def _tab_error(col: int, alt: int, levels: list[int], alt_levels: list[int]) -> bool:
    """Python's rule (TabError): the line must open, stay in or close to the same block under
    both measures. `levels` / `alt_levels` are the open blocks' indents by each."""
    if col == levels[-1]:
        return alt != alt_levels[-1]
    if col > levels[-1]:
        return alt <= alt_levels[-1]
    i = len(levels) - 1
    while i > 0 and col < levels[i]:
        i -= 1
    return col == levels[i] and alt != alt_levels[i]  # (no level at all: the dedent error)


def _is_blanks(pattern: str) -> bool:
    rx = re.compile(pattern)
    return bool(rx.fullmatch(" \t\f")) and not (rx.match("\n") or rx.match("x"))
