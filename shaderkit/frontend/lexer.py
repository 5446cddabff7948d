"""The tokens lark's parser reads, in one pass: lark's basic lexer, Python's indenter and the
depth bound fused into one loop over one regular expression built from the grammar's terminals.

lark's own pipeline (its lexer, a line counter, `PythonIndenter`, our bound check: a generator
layer each) gives the same tokens, positions included (tests/test_lexer.py compares the two on
every library effect and on generated programs); this one does a few C calls and one Python step
per token. It is lazy, like lark's: an error at a token is raised only when the parser asks for
that token, so a syntax error earlier in the file is still the one reported.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

from lark import Token
from lark.exceptions import UnexpectedCharacters
from lark.indenter import DedentError

_OPEN = frozenset({"LPAR", "LSQB", "LBRACE"})
_CLOSE = frozenset({"RPAR", "RSQB", "RBRACE"})
_TAB_LEN = 8  # lark's PythonIndenter


class TooDeep(Exception):
    """More open brackets or indentation levels than the bound, at `tok`."""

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
        # group closed: `lastindex` is the terminal, and where the group is the token ends), then
        # the blanks after it. With the group around the pattern, as lark writes it, `re` enters
        # every alternative to fail it; one that starts with a literal or a set is skipped on its
        # first character.
        def scanner(blank: str) -> re.Pattern:
            return re.compile("|".join(f"(?:{t.pattern.to_regexp()})(?P<{t.name}>)"
                                       + (blank if t.name not in ignore else "") for t in scanned))

        rx = scanner(blank)
        if blank and any((m := rx.match(c + "x")) is None or m.lastgroup != blank_name for c in " \t\f"):
            rx = scanner("")  # another terminal starts with a blank: blanks are tokens of their own
        self._match = rx.match
        self._types: list[str | None] = [None] * (rx.groups + 1)
        for name, index in rx.groupindex.items():
            self._types[index] = name
        self._keywords = keywords
        self._allowed = {t.name for t in scanned} - ignore
        self._max_nesting = max_nesting


    def tokens(self, text: str) -> Iterator[Token]:
        match, types, keywords, ignore = self._match, self._types, self._keywords, self._ignore
        bound, opening, closing = self._max_nesting, _OPEN, _CLOSE
        new = str.__new__
        pos, line, line_start, end_of_text = 0, 1, 0, len(text)
        paren, levels = 0, [0]
        too_deep = False  # paren > bound or len(levels) > bound: raised at the next token, as lark's chain did
        tok = shown = None  # the last token scanned, the last one yielded
        while pos < end_of_text:
            m = match(text, pos)
            if m is None:
                raise UnexpectedCharacters(text, pos, line, pos - line_start + 1, allowed=self._allowed)
            i = m.lastindex
            typ = types[i]
            end = m.end(i)
            value = text[pos:end]
            start_line, start_col = line, pos - line_start + 1
            if "\n" in value:
                line += value.count("\n")
                line_start = pos + value.rindex("\n") + 1
            if typ in ignore:
                pos = m.end()
                continue
            kw = keywords.get(typ)
            if kw is not None:
                typ = kw.get(value, typ)
            tok = new(Token, value)
            tok.type, tok.value, tok.start_pos, tok.end_pos = typ, value, pos, end
            tok.line, tok.column, tok.end_line, tok.end_column = start_line, start_col, line, end - line_start + 1
            pos = m.end()
            # Python's indenter: newlines inside brackets vanish; a line's indent opens or closes blocks
            if typ == "_NEWLINE":
                if paren > 0:
                    continue
                if too_deep:
                    raise TooDeep(tok)
                shown = tok
                yield tok
                indent_str = value.rsplit("\n", 1)[1]
                indent = indent_str.count(" ") + indent_str.count("\t") * _TAB_LEN
                if indent > levels[-1]:
                    levels.append(indent)
                    shown = Token.new_borrow_pos("_INDENT", indent_str, tok)
                    if len(levels) > bound:
                        raise TooDeep(shown)
                    yield shown
                else:
                    while indent < levels[-1]:
                        levels.pop()
                        shown = Token.new_borrow_pos("_DEDENT", indent_str, tok)
                        yield shown
                    if indent != levels[-1]:
                        raise DedentError(f"Unexpected dedent to column {indent}. Expected dedent to {levels[-1]}")
                too_deep = len(levels) > bound
                continue
            if too_deep:
                raise TooDeep(tok)
            shown = tok
            yield tok
            if typ in opening:
                paren += 1
                too_deep = paren > bound
            elif typ in closing:
                paren -= 1
        while len(levels) > 1:
            levels.pop()
            shown = Token.new_borrow_pos("_DEDENT", "", tok) if tok else Token("_DEDENT", "", 0, 0, 0, 0, 0, 0)
            yield shown
        # what lark's parser appends: the end, at the last token it was given, or (as lark does
        # for a last token whose text is empty, a dedent) at the start of the file
        yield Token.new_borrow_pos("$END", "", shown) if shown else Token("$END", "", 0, 1, 1)


def _is_blanks(pattern: str) -> bool:
    rx = re.compile(pattern)
    return bool(rx.fullmatch(" \t\f")) and not (rx.match("\n") or rx.match("x"))
