"""Every use of lark's internals, in this one module, against the lark versions pinned in
pyproject.toml (`SUPPORTED`).

What is read here and nowhere else:
- the analysed grammar (`Lark.lexer_conf`'s terminals, the LALR `parse_table` with `Shift`,
  and the tree builder's callbacks: `ChildFilterLALR`, `ExpandSingleChild`, `partial(Tree)`),
  turned into our own data (`grammar_table.GrammarTable`) by `analyse`;
- `Token`'s fields, set directly by `token` (lark's public constructor is two Python calls);
- `PythonIndenter`'s depth counters (`paren_level`, `indent_level`), for the depth bound.

Where this lark differs (`analyse` raises `LarkMismatch`), the parser falls back to lark's
public pipeline (`public_parser`: `Lark(...)` with our builder as its transformer), which
gives the same syntax trees; `tests/test_lark_adapter.py` fails loudly on such a lark.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path

import lark
from lark import Lark, Token
from lark.indenter import PythonIndenter

from shaderkit.frontend.grammar_table import GrammarTable, Rule, Terminal

# [low, high) of lark versions whose internals this module reads; pyproject pins the same
SUPPORTED = ((1, 3), (1, 4))
# The parser's construction:
# lexer="basic": no terminal overlaps another, so one scanner serves every parser state;
# propagate_positions=False: spans come from tokens in the builder (3x faster parsing).
OPTIONS = dict(parser="lalr", lexer="basic", start="file_input", maybe_placeholders=True,
               propagate_positions=False)
VERSION = lark.__version__


class LarkMismatch(Exception):
    """This lark is not one whose internals this module reads."""


def version_supported(version: str = VERSION) -> bool:
    try:
        parts = tuple(int(p) for p in version.split(".")[:2])
    except ValueError:
        return False
    return SUPPORTED[0] <= parts < SUPPORTED[1]


def analyse(grammar: Path) -> GrammarTable:
    """lark's analysis of `grammar` (~1 s) as our data, or LarkMismatch."""
    if not version_supported():
        raise LarkMismatch(f"lark {VERSION} is outside {SUPPORTED}")
    try:
        from lark.parse_tree_builder import ChildFilterLALR, ChildFilterLALR_NoPlaceholders, ExpandSingleChild
        from lark.parsers.lalr_analysis import Shift
        from lark.tree import Tree

        built = Lark.open(str(grammar), postlex=PythonIndenter(), **OPTIONS)
        conf = built.lexer_conf
        if conf.g_regex_flags:  # our lexer reads a terminal's own flags, inline in its regexp
            raise LarkMismatch("global regex flags")
        terminals = tuple(
            Terminal(t.name, t.pattern.type, t.pattern.value, t.pattern.to_regexp(), t.priority,
                     t.pattern.max_width, tuple(sorted(t.pattern.flags)))
            for t in conf.terminals)

        def rule(r, callback) -> Rule:
            kind = type(callback)
            picks, trailing = None, 0
            if kind is ChildFilterLALR_NoPlaceholders:
                picks = tuple((i, bool(expand), 0) for i, expand in callback.to_include)
                callback = callback.node_builder
            elif kind is ChildFilterLALR:
                picks = tuple((i, bool(expand), nones) for i, expand, nones in callback.to_include)
                trailing = callback.append_none
                callback = callback.node_builder
            expand1 = type(callback) is ExpandSingleChild
            if expand1:
                callback = callback.node_builder
            if not (isinstance(callback, partial) and callback.func is Tree and len(callback.args) == 1
                    and not callback.keywords):
                raise LarkMismatch(f"a tree builder for {r.origin.name} this module doesn't know: {callback!r}")
            name = str(callback.args[0])
            if expand1 and name.startswith("_"):
                raise LarkMismatch(f"an inlined rule that hands a child up: {name}")
            return Rule(str(r.origin.name), len(r.expansion), name, expand1, picks, trailing)

        inner = built.parser.parser.parser  # lark's LALR `_Parser`: its table and its callbacks
        table = inner.parse_table
        index: dict[int, int] = {}  # keyed by identity: lark's `Rule` compares in Python (deep `__eq__`)
        rules: list[Rule] = []
        states: list[dict[str, int]] = [{} for _ in range(max(table.states) + 1)]
        for state, actions in table.states.items():
            row = states[state]
            for symbol, (action, arg) in actions.items():
                if action is Shift:
                    row[str(symbol)] = int(arg)
                    continue
                i = index.get(id(arg))
                if i is None:
                    i = index[id(arg)] = len(rules)
                    rules.append(rule(arg, inner.callbacks[arg]))
                row[str(symbol)] = -1 - i
        return GrammarTable(terminals, tuple(sorted(conf.ignore)), tuple(rules), tuple(states),
                            table.start_states["file_input"], table.end_states["file_input"])
    except (AttributeError, KeyError, TypeError, ValueError, ImportError) as e:
        raise LarkMismatch(f"lark's internals differ: {e!r}") from e


def token(type: str, value: str, start_pos: int, line: int, column: int,
          end_line: int, end_column: int, end_pos: int) -> Token:
    """`Token(type, value, start_pos, line, column, end_line, end_column, end_pos)`, its fields
    set directly: the public constructor is two Python calls (a check for a deprecated keyword,
    then the real one), one per token of every file. Parsing the bench effect: 41.2M
    instructions with the public constructor, 36.0M with this (bench_compile.py --instructions)."""
    t = str.__new__(Token, value)
    t.type = type
    t.value = value
    t.start_pos = start_pos
    t.line = line
    t.column = column
    t.end_line = end_line
    t.end_column = end_column
    t.end_pos = end_pos
    return t


class BoundedIndenter(PythonIndenter):
    """lark's Python indenter, then a bound on the depth of brackets and blocks (`too_deep(tok)`
    is raised past `max_nesting`), then `after` (the soft keywords' pass)."""

    def __init__(self, max_nesting: int, too_deep: Callable[[Token], Exception],
                 after: Callable[[Iterator[Token]], Iterator[Token]]):
        super().__init__()
        self._max, self._too_deep, self._after = max_nesting, too_deep, after

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        return self._after(self._bounded(super().process(stream)))

    def _bounded(self, tokens: Iterator[Token]) -> Iterator[Token]:
        for tok in tokens:
            if self.paren_level > self._max or len(self.indent_level) > self._max:
                raise self._too_deep(tok)
            yield tok


def public_parser(grammar: Path, transformer: object, indenter: BoundedIndenter) -> Lark:
    """lark's own pipeline: its lexer, `indenter`, its LALR parser calling `transformer`'s
    methods as it reduces (public API only; the grammar analysed afresh, ~1 s)."""
    return Lark.open(str(grammar), postlex=indenter, transformer=transformer, **OPTIONS)


def literals(parser: Lark) -> dict[str, str]:
    """Each literal terminal's text (`if` for IF, `:` for COLON), from lark's own parser."""
    return {t.name: t.pattern.value for t in parser.terminals if t.pattern.type == "str"}


def internals_differ() -> list[str]:
    """What about this lark the fast path can't read (empty: nothing), for the tests."""
    problems = []
    if not version_supported():
        problems.append(f"lark {VERSION} is outside the supported {SUPPORTED}")
    probe = token("NAME", "x", 0, 1, 1, 1, 2, 1)
    public = Token("NAME", "x", 0, 1, 1, 1, 2, 1)
    fields = ("type", "value", "start_pos", "line", "column", "end_line", "end_column", "end_pos")
    if probe != public or any(getattr(probe, f) != getattr(public, f) for f in fields) or \
            set(getattr(Token, "__slots__", fields)) != set(fields):
        problems.append("Token's fields differ")
    indenter = PythonIndenter()
    if not (hasattr(indenter, "paren_level") and hasattr(indenter, "indent_level")):
        problems.append("PythonIndenter's depth counters differ")
    return problems


__all__ = ["OPTIONS", "SUPPORTED", "VERSION", "BoundedIndenter", "LarkMismatch", "analyse", "internals_differ",
           "literals", "public_parser", "token", "version_supported"]
