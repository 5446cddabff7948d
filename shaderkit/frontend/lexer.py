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
        self._match = re.compile("|".join(f"(?P<{t.name}>{t.pattern.to_regexp()})" for t in scanned)).match
        self._keywords = keywords
        self._ignore = frozenset(conf.ignore)
        self._allowed = {t.name for t in scanned} - self._ignore
        self._max_nesting = max_nesting

    def tokens(self, text: str) -> Iterator[Token]:
        match, keywords, ignore, bound = self._match, self._keywords, self._ignore, self._max_nesting
        new = str.__new__
        pos, line, line_start, end_of_text = 0, 1, 0, len(text)
        paren, levels = 0, [0]
        tok = shown = None  # the last token scanned, the last one yielded
        while pos < end_of_text:
            m = match(text, pos)
            if m is None:
                raise UnexpectedCharacters(text, pos, line, pos - line_start + 1, allowed=self._allowed)
            typ = m.lastgroup
            value = m.group()
            end = m.end()
            start_line, start_col = line, pos - line_start + 1
            if "\n" in value:
                line += value.count("\n")
                line_start = pos + value.rindex("\n") + 1
            if typ in ignore:
                pos = end
                continue
            kw = keywords.get(typ)
            if kw is not None:
                typ = kw.get(value, typ)
            tok = new(Token, value)
            tok.type, tok.value, tok.start_pos, tok.end_pos = typ, value, pos, end
            tok.line, tok.column, tok.end_line, tok.end_column = start_line, start_col, line, end - line_start + 1
            pos = end
            # Python's indenter: newlines inside brackets vanish; a line's indent opens or closes blocks
            if typ == "_NEWLINE":
                if paren > 0:
                    continue
                if paren > bound or len(levels) > bound:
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
                continue
            if paren > bound or len(levels) > bound:
                raise TooDeep(tok)
            shown = tok
            yield tok
            if typ in _OPEN:
                paren += 1
            elif typ in _CLOSE:
                paren -= 1
        while len(levels) > 1:
            levels.pop()
            shown = Token.new_borrow_pos("_DEDENT", "", tok) if tok else Token("_DEDENT", "", 0, 0, 0, 0, 0, 0)
            yield shown
        # what lark's parser appends: the end, at the last token it was given, or (as lark does
        # for a last token whose text is empty, a dedent) at the start of the file
        yield Token.new_borrow_pos("$END", "", shown) if shown else Token("$END", "", 0, 1, 1)
