"""Which ASCII characters a match of a regular expression can start with, read from the
pattern's text by a small parser of our own (no `re` internals).

The lexer uses this to try, at each character, only the terminals that can start there. The
answer must never leave a character out (the lexer would then miss a token), so the parser
reads only what the grammar's terminals use (literals, escapes, classes, `.`, groups with
`?:`, `?>`, `?P<name>` or inline flags, `|`, and the quantifiers) and answers None ("any character")
for anything else: anchors, lookarounds, back references, conditionals. A single-character
piece (a literal, an escape, a class, `.`) is not interpreted here: its text is handed to
`re.compile` under the flags in force, and the ASCII characters it matches are its set.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

ASCII = tuple(chr(i) for i in range(128))
_FLAG_LETTERS = frozenset("aiLmsux")
_SINGLE_ESCAPES = frozenset("dDwWsS") | frozenset("nrtfvae\\.^$|?*+()[]{}-/#&~ '\"`!@%=:;,<>_")


class _Unknown(Exception):
    """A construct this parser doesn't read: the answer is "any character"."""


@dataclass
class _Node:
    kind: str  # "atom" (one character: `text` under `flags`), "seq", "alt", "repeat", "empty"
    text: str = ""
    flags: str = ""
    items: tuple[_Node, ...] = ()
    low: int = 1  # for "repeat": the fewest times


def first_chars(pattern: str) -> frozenset[str] | None:
    """The ASCII characters a match of `pattern` can start with (a non-ASCII one may too), or
    None where the pattern can match the empty string or uses what this doesn't read."""
    try:
        node = _Parser(pattern).parse()
        chars, empty = _first(node)
    except (_Unknown, re.error, IndexError):
        return None
    return None if empty else frozenset(chars)


def _first(node: _Node) -> tuple[set[str], bool]:
    """(first characters, whether the node can match the empty string)"""
    if node.kind == "atom":
        rx = re.compile(f"(?{node.flags}:{node.text})" if node.flags else node.text)
        return {c for c in ASCII if rx.fullmatch(c)}, False
    if node.kind == "empty":
        return set(), True
    if node.kind == "repeat":
        chars, empty = _first(node.items[0])
        return chars, empty or node.low == 0
    if node.kind == "alt":
        out: set[str] = set()
        any_empty = False
        for item in node.items:
            chars, empty = _first(item)
            out |= chars
            any_empty |= empty
        return out, any_empty
    out = set()  # "seq": up to and including the first item that can't be empty
    for item in node.items:
        chars, empty = _first(item)
        out |= chars
        if not empty:
            return out, False
    return out, True


class _Parser:
    def __init__(self, pattern: str):
        self.p = pattern
        self.i = 0

    def parse(self) -> _Node:
        node = self._alt("")
        if self.i != len(self.p):
            raise _Unknown(f"unbalanced `)` at {self.i}")
        return node

    def _peek(self) -> str:
        return self.p[self.i] if self.i < len(self.p) else ""

    def _alt(self, flags: str) -> _Node:
        seqs = [self._seq(flags)]
        while self._peek() == "|":
            self.i += 1
            seqs.append(self._seq(flags))
        return seqs[0] if len(seqs) == 1 else _Node("alt", items=tuple(seqs))

    def _seq(self, flags: str) -> _Node:
        items: list[_Node] = []
        while self._peek() not in ("", "|", ")"):
            items.append(self._quantified(self._piece(flags)))
        if not items:
            return _Node("empty")
        return items[0] if len(items) == 1 else _Node("seq", items=tuple(items))

    def _quantified(self, node: _Node) -> _Node:
        c = self._peek()
        if c in ("*", "+", "?"):
            self.i += 1
            low = 1 if c == "+" else 0
        elif c == "{":
            m = re.compile(r"\{(\d*)(?:,(\d*))?\}").match(self.p, self.i)
            if m is None:  # `re` reads a `{` that starts no repeat as a literal
                return node
            self.i = m.end()
            low = int(m.group(1) or 0)
        else:
            return node
        if self._peek() in ("?", "+"):  # lazy or possessive: the same characters can start it
            self.i += 1
        if self._peek() in ("*", "+", "?", "{"):
            raise _Unknown("a repeat of a repeat")
        return _Node("repeat", items=(node,), low=low)

    def _piece(self, flags: str) -> _Node:
        c = self._peek()
        if c == "(":
            return self._group(flags)
        if c == "[":
            return _Node("atom", self._class_text(), flags)
        if c == "\\":
            nxt = self.p[self.i + 1]
            if nxt == "x":
                text = self.p[self.i:self.i + 4]
            elif nxt in _SINGLE_ESCAPES:
                text = self.p[self.i:self.i + 2]
            else:  # \b \A \Z (positions), \1 (back references), \u ...: not read here
                raise _Unknown(f"escape \\{nxt}")
            self.i += len(text)
            return _Node("atom", text, flags)
        if c in ("^", "$"):
            raise _Unknown("an anchor")
        if c in ("*", "+", "?"):
            raise _Unknown("a quantifier with nothing before it")
        self.i += 1
        return _Node("atom", c, flags)  # a literal or `.`

    def _group(self, flags: str) -> _Node:
        self.i += 1  # `(`
        if self._peek() == "?":
            m = re.compile(r"\?(?::|>|P<\w+>|([aiLmsux]+):)").match(self.p, self.i)
            if m is None:  # lookarounds, (?P=name), (?(cond)...), (?flags) for the whole pattern
                raise _Unknown("a group kind not read here")
            self.i = m.end()
            if m.group(1):
                flags = "".join(sorted(set(flags) | set(m.group(1))))
        node = self._alt(flags)
        if self._peek() != ")":
            raise _Unknown("an unclosed group")
        self.i += 1
        return node

    def _class_text(self) -> str:
        """The text of a `[...]` class, as `re` delimits it (a `]` first is a member)."""
        start = self.i
        i = start + 1
        if i < len(self.p) and self.p[i] == "^":
            i += 1
        if i < len(self.p) and self.p[i] == "]":
            i += 1
        while i < len(self.p) and self.p[i] != "]":
            if self.p[i] == "\\":
                i += 1
            elif self.p[i] == "[":
                raise _Unknown("a nested `[` (a set operation, in future Pythons)")
            i += 1
        if i >= len(self.p):
            raise _Unknown("an unclosed class")
        self.i = i + 1
        return self.p[start:self.i]


__all__ = ["ASCII", "first_chars"]
