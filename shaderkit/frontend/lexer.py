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
from lark.lexer import TerminalDef as Terminal

# `re`'s own parser (CPython 3.11+), for the first characters of each terminal (`_first_chars`)
try:
    from re import _compiler as _re_compiler
    from re import _constants as _re_constants
    from re import _parser as _re_parser
except ImportError:  # each terminal may start with any character: no dispatch
    _re_compiler = _re_constants = _re_parser = None

# how each bracket changes the depth: one look-up per token for both kinds
_BRACKETS = {"LPAR": 1, "LSQB": 1, "LBRACE": 1, "RPAR": -1, "RSQB": -1, "RBRACE": -1}
_TAB_LEN = 8  # Python's tokenizer (a tab moves to the next multiple of 8)
_BOM = "\ufeff"
_ASCII = [chr(i) for i in range(128)]
_ASCII_SET = frozenset(_ASCII)


class TooDeep(Exception):
    """More open brackets or indentation levels than the bound, at `tok`."""

    def __init__(self, tok: Token):
        self.tok = tok


class InconsistentTabs(Exception):
    """Python's TabError: the indentation at `tok` (a newline) means a different block with a
    tab as 8 columns than with a tab as 1."""

    def __init__(self, tok: Token):
        self.tok = tok


class Unsupported(Exception):
    """The grammar uses a lexer feature this loop does not reproduce (global regex flags)."""


class Lexer:
    """Built from lark's lexer configuration (`Lark.lexer_conf`): the same terminals in the same
    order as lark's basic lexer, and the same keyword rule (a string terminal that a regular
    terminal matches whole, such as `if` for NAME, is found by looking the match up)."""

    def __init__(self, conf, max_nesting: int):
        if conf.g_regex_flags:  # a terminal's own flags are inline in its regexp
            raise Unsupported("global regex flags")
        terminals = sorted(conf.terminals, key=lambda t: (-t.priority, -t.pattern.max_width,
                                                          -len(t.pattern.value), t.name))
        keywords: dict[str, dict[str, str]] = {}
        embedded = set()
        for r in terminals:
            if r.pattern.type != "re":
                continue
            rx = re.compile(r.pattern.to_regexp())
            for s in terminals:
                if s.pattern.type == "str" and s.priority == r.priority:
                    m = rx.match(s.pattern.value)
                    if m is not None and m.group(0) == s.pattern.value:
                        keywords.setdefault(r.name, {})[s.pattern.value] = s.name
                        if s.pattern.flags <= r.pattern.flags:
                            embedded.add(s.name)
        scanned = [t for t in terminals if t.name not in embedded]
        self._ignore = ignore = frozenset(conf.ignore)
        # Blanks between tokens are skipped with the token before them (one match, not two),
        # where the grammar ignores a run of blanks and no other terminal starts with one.
        blank_name = next((t.name for t in scanned if t.name in ignore and _is_blanks(t.pattern.to_regexp())), None)
        blank = f"(?:{conf.terminals_by_name[blank_name].pattern.to_regexp()})?" if blank_name else ""

        # Each alternative is the terminal's pattern, then an empty group named after it (the last
        # group closed: `lastgroup` is the terminal, and where the group is the token ends), then
        # the blanks after it. With the group around the pattern, as lark writes it, `re` enters
        # every alternative to fail it; one that starts with a literal or a set is skipped on its
        # first character.
        def scanner(blank: str, kept: Iterable[Terminal] = scanned) -> re.Pattern:
            return re.compile("|".join(f"(?:{t.pattern.to_regexp()})(?P<{t.name}>)"
                                       + (blank if t.name not in ignore else "") for t in kept))

        rx = scanner(blank)
        if blank and any((m := rx.match(c + "x")) is None or m.lastgroup != blank_name for c in " \t\f"):
            blank = ""  # another terminal starts with a blank: blanks are tokens of their own
            rx = scanner(blank)
        self._match = rx.match
        # `re` tries the alternatives in turn, and enters the ones it can't skip on their first
        # character (~40 of them, a group each): per ASCII first character, a scanner of only the
        # alternatives that can start with it, in the same order (so the same one wins).
        firsts = [_first_chars(t.pattern.to_regexp()) for t in scanned]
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
        by_first, full, keywords, ignore = self._by_first.get, self._match, self._keywords, self._ignore
        bound, brackets = self._max_nesting, _BRACKETS
        new = str.__new__
        # (`before` is the offset before the line's first character: a column is `pos - before`)
        pos, line, before, end_of_text = 0, 1, -1, len(text)
        if text.startswith(_BOM):  # (as Python: a UTF-8 BOM starts the file; columns count after it)
            pos, before = 1, 0
        paren, levels, alt_levels = 0, [0], [0]  # (alt: the same indents with tab = 1; `_tab_error`)
        too_deep = False  # paren > bound or len(levels) > bound: raised at the next token, as lark's chain did
        tok = None  # the last token scanned (not an ignored one)
        out: list[Token] = []  # (`out.append(t)` runs inline; a bound `append` local is a call)
        while pos < end_of_text:
            m = by_first(text[pos], full)(text, pos)
            if m is None:
                return out, UnexpectedCharacters(text, pos, line, pos - before, allowed=self._allowed)
            name = m.lastgroup
            end = m.end(name)
            value = text[pos:end]
            kw = keywords.get(name)
            typ = name if kw is None else kw.get(value, name)
            t = new(Token, value)  # (made for an ignored one too: they are rare, blanks go with the token before)
            # (one store a statement: a 4-tuple assignment builds and unpacks a tuple per token)
            t.type = typ
            t.value = value
            t.start_pos = pos
            t.end_pos = end
            t.line = line
            t.column = pos - before
            if "\n" in value:
                line += value.count("\n")
                before = pos + value.rindex("\n")
            t.end_line = line
            t.end_column = end - before
            pos = m.end()
            if name in ignore:
                continue
            tok = t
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
                    if len(levels) > bound:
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
                too_deep = len(levels) > bound
                continue
            if too_deep:
                return out, TooDeep(tok)
            out.append(tok)
            step = brackets.get(typ)
            if step is not None:  # (after a closing one too_deep stays False: it was, to get here)
                paren += step
                too_deep = paren > bound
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


def _first_chars(pattern: str) -> frozenset[str] | None:
    """The ASCII characters a match of `pattern` can start with (a non-ASCII one may too). None
    where it can match the empty string, or uses what the analysis doesn't read: any character."""
    try:
        parsed = _re_parser.parse(pattern)
        chars, empty = _first(parsed.data, parsed.state.flags)
    except Exception:  # noqa: BLE001 - `re`'s internals differ: no first-character dispatch
        return None
    return None if chars is None or empty else frozenset(chars)


def _first(items: list, flags: int) -> tuple[set[str] | None, bool]:
    """The first characters of a parsed sequence (None: any), and whether it can match empty."""
    out: set[str] = set()
    for op, av in items:
        chars, empty = _first_op(op, av, flags)
        if chars is None:
            return None, True
        out |= chars
        if not empty:
            return out, False
    return out, True


def _first_op(op, av, flags: int) -> tuple[set[str] | None, bool]:
    c = _re_constants
    if op is c.LITERAL and not flags & c.SRE_FLAG_IGNORECASE:
        return {chr(av)} & _ASCII_SET, False
    if op in (c.LITERAL, c.NOT_LITERAL, c.IN, c.ANY):  # one character: ask `re` which ones
        single = _re_parser.SubPattern(_re_parser.State(), [(op, av)])
        match = _re_compiler.compile(single, flags).match
        return {ch for ch in _ASCII if match(ch)}, False
    if op is c.SUBPATTERN:  # a group, with its own flags
        _, add, remove, items = av
        return _first(items, (flags | add) & ~remove)
    if op is c.ATOMIC_GROUP:
        return _first(av, flags)
    if op is c.BRANCH:
        out: set[str] = set()
        any_empty = False
        for items in av[1]:
            chars, empty = _first(items, flags)
            if chars is None:
                return None, True
            out |= chars
            any_empty |= empty
        return out, any_empty
    if op in (c.MAX_REPEAT, c.MIN_REPEAT, c.POSSESSIVE_REPEAT):
        low, _, items = av
        chars, empty = _first(items, flags)
        return chars, empty or low == 0
    if op in (c.AT, c.ASSERT, c.ASSERT_NOT):  # anchors and lookarounds match no character
        return set(), True
    return None, True  # back references, conditionals ...
