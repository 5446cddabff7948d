"""Text -> typed AST with spans (LALR, building the AST while it parses); syntax errors
become diagnostics.

The grammar is grammar/shaderkit.lark. lark analyses it once (its LALR table, kept as data in
the cache folder: `grammar_table`); our lexer and our loop over that table parse, calling the
AST builder directly. Where lark's internals differ from the pinned versions (`lark_adapter`),
lark's own public pipeline parses instead, to the same trees. Parsed modules are cached in
memory by content, so recompiling an unchanged file is cheap.
"""

from __future__ import annotations

import ast as pyast
import re
import threading
from collections.abc import Callable, Iterable, Iterator
from functools import cache, partial
from operator import itemgetter
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken
from lark.indenter import DedentError

from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.frontend import ast, grammar_table, lark_adapter
from shaderkit.frontend.grammar_table import GrammarTable, Rule
from shaderkit.frontend.lexer import InconsistentTabs, Lexer, TooDeep

GRAMMAR_PATH = Path(__file__).resolve().parent.parent.parent / "grammar" / "shaderkit.lark"

# Bounds that keep hostile input (deep nesting, huge files) inside a clear error, not a crash.
MAX_SOURCE_BYTES = 1 << 20
MAX_NESTING = 100  # open brackets, or indentation levels
MAX_CHAIN = 2000  # operands in one flat operator chain such as 1 + 1 + ... + 1


_LINE_STARTS = frozenset({"_NEWLINE", "_INDENT", "_DEDENT"})
# After `match`/`case`, a token that begins a pattern or subject and can't continue an
# expression: the line is a match statement or a case clause whatever follows.
_STARTS_SUBJECT = frozenset({"NAME", "NUMBER", "STRING", "IMAG_NUMBER", "NONE", "TRUE", "FALSE", "NOT",
                             "LAMBDA", "AWAIT", "UNARY_OP", "ELLIPSIS", "LBRACE"})
# ... and tokens that begin a subject but could also continue `match` / `case` as a name
# (`match (x):` vs `match(x)`, `case -1:` vs `case - 1`): a statement only with a `:` outside brackets.
_AMBIGUOUS = frozenset({"LPAR", "LSQB", "ADD_OP", "STAR"})
_OPEN = frozenset({"LPAR", "LSQB", "LBRACE"})
_CLOSE = frozenset({"RPAR", "RSQB", "RBRACE"})


def _soft_keywords(stream: Iterator[Token]) -> Iterator[Token]:
    """Python's soft keywords: `match` / `case` retyped as MATCH / CASE where they begin a match
    statement or a case clause (decided on the whole logical line), names everywhere else."""
    at_start = True
    for tok in stream:
        if at_start and tok.type == "NAME" and (tok == "match" or tok == "case"):
            line = [tok]
            for t in stream:
                line.append(t)
                if t.type == "_NEWLINE":
                    break
            if _is_keyword(line):
                line[0] = Token.new_borrow_pos(str(tok).upper(), str(tok), tok)
            yield from line
            at_start = True
            continue
        yield tok
        at_start = tok.type in _LINE_STARTS


def _is_keyword(line: list[Token]) -> bool:
    nxt = line[1].type if len(line) > 1 else "_NEWLINE"
    if nxt in _STARTS_SUBJECT:
        return True
    if nxt not in _AMBIGUOUS:
        return False
    depth = 0
    for i, t in enumerate(line[1:], 1):
        if t.type in _OPEN:
            depth += 1
        elif t.type in _CLOSE:
            depth -= 1
        elif t.type == "COLON" and depth == 0:
            # `match` heads a block: its `:` ends the line (`match[0]: float = x` is a name)
            return line[0] == "case" or i + 1 == len(line) or line[i + 1].type == "_NEWLINE"
    return False


# One builder, whose `path` `parse_module` sets while it holds the lock (the parser calls the
# builder during the parse).
_LOCK = threading.Lock()


@cache
def _grammar() -> GrammarTable | None:
    """The grammar's table (from the cache folder, or lark's analysis); None where this lark's
    internals differ."""
    try:
        return grammar_table.load(GRAMMAR_PATH, lark_adapter.VERSION, lark_adapter.analyse)
    except lark_adapter.LarkMismatch:
        return None


@cache
def _parser() -> Lark:
    """lark's public pipeline over the grammar, calling the same builder: the fallback, and the
    reference the tests hold our lexer and loop to."""
    indenter = lark_adapter.BoundedIndenter(MAX_NESTING, TooDeep, _soft_keywords)
    return lark_adapter.public_parser(GRAMMAR_PATH, _BUILDER, indenter)


def _callback(rule: Rule, builder: object) -> Callable:
    """What lark's tree builder does for `rule`, as one call: its child filter (`rule.picks`)
    as an `itemgetter` or a loop, a lone child handed up (`rule.expand1`), then the builder's
    method; a `_rule` (lark's generated repetitions such as `__suite_plus_15`, only ever spliced
    into the rule that uses them) gives its list of children. The same children reach the same
    `_Builder` methods."""
    build = getattr(builder, rule.callback, None)
    if build is None:  # (lark: a Tree; for a `_rule`, a Tree whose children are spliced)
        build = _spliced if rule.callback.startswith("_") else partial(Tree, rule.callback)
    if rule.expand1:
        inner = build

        def build(c: list) -> object:
            return c[0] if len(c) == 1 else inner(c)
    picks, trailing = rule.picks, rule.trailing
    if picks is None:
        return build
    if trailing or any(expand or nones for _, expand, nones in picks):
        if not trailing and len(picks) == 2 and picks[0] == (0, True, 0) and not any(picks[1][1:]):
            last = picks[1][0]

            def append(c: list) -> object:  # a left-recursive repetition: `items item`
                items = c[0]
                items.append(c[last])
                return build(items)
            return append
        if not trailing and [pick[1:] for pick in picks] == [(False, 0), (True, 0)]:
            first, rest = picks[0][0], picks[1][0]
            return lambda c: build([c[first], *c[rest]])  # an item, then a repetition's: `x ("," x)*`

        def filtered(c: list) -> object:
            out: list = []
            for i, expand, nones in picks:
                if nones:
                    out += [None] * nones
                if not expand:
                    out.append(c[i])
                elif out:
                    out += c[i]
                else:  # (lark's filter does the same: the spliced list is the child's own)
                    out = c[i]
            if trailing:
                out += [None] * trailing
            return build(out)
        return filtered
    if not picks:
        return lambda c: build([])
    if len(picks) == 1:
        only = picks[0][0]
        return lambda c: build([c[only]])
    get = itemgetter(*(i for i, _, _ in picks))
    return lambda c: build([*get(c)])


def _spliced(children: list) -> list:
    return children


class _HandUps(dict):
    """A run of reductions that only hand their one child up (`?rule`s: ~40% of the parser's
    steps on effects) changes the state alone, each to where the state below goes on the rule;
    the state below stays. So the run is one step: per state below, the state it ends in, found
    on the first need (a terminal and a rule have one: the grammar has ~20,000 such entries in
    all, a file meets a few hundred)."""

    def __init__(self, states: list[dict], term: str, rule: str):
        super().__init__()
        self.states, self.term, self.rule = states, term, rule

    def __missing__(self, below: int) -> int:
        gotos = self.states[below]
        end = gotos[self.rule]
        while type(nxt := self.states[end].get(self.term)) is tuple and nxt[2] is None:
            end = gotos[nxt[1].rule]
        self[below] = end
        return end


class _Table:
    """The grammar's LALR table (`GrammarTable`, lark's analysis), in the form one loop reads
    fastest: per state (a list index), a terminal or rule name maps to the state to shift to (an
    int) or to a reduction (its length, the name it reduces to, its `_callback`), or
    to a run of reductions that only hand a child up (1, the state it ends in per state below, None)."""

    def __init__(self, grammar: GrammarTable, builder: object):
        self.start, self.end = grammar.start, grammar.end
        reductions: list[tuple] = []
        for rule in grammar.rules:
            if rule.size == 1 and rule.expand1 and rule.picks is None and rule.origin != "file_input":
                callback = None  # a `?rule` with one child hands it up: no call, no end
            else:
                callback = _callback(rule, builder)
            reductions.append((rule.size, rule.origin, callback))
        hand_ups: dict[tuple[str, str], tuple] = {}
        self.states: list[dict[str, int | tuple]] = [{} for _ in grammar.states]
        for row, actions in zip(self.states, grammar.states, strict=True):
            for term, act in actions.items():
                if act >= 0:
                    row[term] = act
                    continue
                r = reductions[-1 - act]
                if r[2] is None:  # where the run ends depends on the terminal, not on the state
                    key = (term, r[1])
                    if key not in hand_ups:
                        hand_ups[key] = (1, _HandUps(self.states, term, r[1]), None)
                    r = hand_ups[key]
                row[term] = r

    def parse(self, tokens: Iterable[Token]):
        """lark's LALR loop (`lalr_parser_state.feed_token`) over our table, with the same
        results; `tokens` ends with `$END`."""
        state = self.start
        below: list[int] = []  # the states under `state`: one per value on the stack
        values: list = []
        for tok in tokens:
            typ = tok.type
            while True:
                try:
                    act = self.states[state][typ]
                except KeyError:
                    raise self._unexpected(state, tok) from None
                if type(act) is int:
                    below.append(state)
                    values.append(tok)
                    state = act
                    break
                size, origin, callback = act
                if callback is None:  # a run of hand-ups: only the state changes (`_HandUps`)
                    state = origin[below[-1]]
                    continue
                if size:
                    children = values[-size:]
                    del values[-size:]
                    if size > 1:
                        del below[1 - size:]
                    values.append(callback(children))
                else:
                    values.append(callback([]))
                    below.append(state)
                state = self.states[below[-1]][origin]
                if state == self.end:
                    return values[-1]
        raise AssertionError("the token stream ended without `$END`")

    def _unexpected(self, state: int, tok: Token) -> Exception:
        if isinstance(tok, _LexerError):
            return tok.error
        return UnexpectedToken(tok, {s for s in self.states[state] if s.isupper()})


@cache
def _fast() -> tuple[Lexer, _Table] | None:
    """Our lexer and LALR loop over the grammar's table: ~2.5x faster than `Lark.parse` (lark
    makes four generator steps and a line-counter call per token, and its loop reads attributes
    per reduction). None where this lark's internals differ: lark parses itself."""
    grammar = _grammar()
    if grammar is None:
        return None
    try:
        return Lexer(grammar.terminals, grammar.ignore, MAX_NESTING), _Table(grammar, _BUILDER)
    except (re.error, KeyError, IndexError, ValueError):  # a table that verified but doesn't build
        return None


class _LexerError:
    """Where the lexer stopped: the parser raises `error` when it reaches this place, after the
    tokens before it, as it would have pulling tokens from the lexer one by one."""

    type = "<lexer error>"  # in no state's row

    def __init__(self, error: Exception):
        self.error = error


def _parse(src: str):
    fast = _fast()
    if fast is None:
        return _parser().parse(src)  # lark's public pipeline, the same builder
    lexer, table = fast
    # All tokens first, then the parse: 1 ms faster for 150 lines than the parser pulling each
    # token from the lexer's generator (measured; two deep loops interleaved run slower)
    return table.parse(_lexed(lexer, src))


def _lexed(lexer: Lexer, src: str) -> list:
    """What the parser reads: every token through `$END`, or the tokens before the lexer's first
    error and then a `_LexerError` for it."""
    if "match" in src or "case" in src:  # (the soft keywords' pass costs a step per token)
        tokens: list = []
        try:  # the pass reads a line ahead: a lexer error there comes before the tokens it holds
            tokens.extend(_soft_keywords(lexer.tokens(src)))
        except (UnexpectedCharacters, DedentError, TooDeep, InconsistentTabs) as e:
            tokens.append(_LexerError(e))
        return tokens
    tokens, error = lexer.lex(src)
    if error is not None:
        tokens.append(_LexerError(error))
    return tokens


def _string_value(literal: str) -> str:
    """What a string literal means. A plain one (no prefix, escapes or carriage returns; most
    are docstrings) is its text between the quotes; others go through Python's own reading."""
    if "\\" not in literal and "\r" not in literal and literal[0] in "\"'":
        quotes = 3 if literal[:3] in ('"""', "'''") and len(literal) >= 6 else 1
        return literal[quotes:-quotes]
    return str(pyast.literal_eval(literal))


def _tok_span(path: str, t: Token) -> Span:
    end_line = t.end_line if t.end_line is not None else t.line
    end_col = t.end_column if t.end_column is not None else t.column + len(t)
    return Span(path, t.line, t.column, end_line, end_col)


_UNSUPPORTED_STMT_HINTS = {
    "import_name": ("`import` statement", "import effect modules with `from library.x import name`"),
    "raise_stmt": ("`raise` statement", None),
    "global_stmt": ("`global` statement", "module constants are read-only; pass values as parameters"),
    "nonlocal_stmt": ("`nonlocal` statement", None),
    "assert_stmt": ("`assert` statement", None),
    "del_stmt": ("`del` statement", None),
    "try_stmt": ("`try` statement", "shaders have no exceptions"),
    "with_stmt": ("`with` statement", None),
    "async_stmt": ("`async` code", None),
    "match_stmt": ("`match` statement", "use `if`/`elif`"),
}

_UNSUPPORTED_EXPR = {
    "lambda_expr": ("`lambda`", "define a helper with `def`"),
    "walrus": ("assignment expression `:=`", "assign on its own line"),
    "yield_expr": ("`yield`", None),
    "await_expr": ("`await`", None),
    "starred": ("starred expression `*x`", None),
    "double_starred": ("`**kwargs` argument", None),
    "genexp": ("generator expression", None),
    "listcomp": ("list comprehension", None),
    "setcomp": ("comprehension", None),
    "dict_expr": ("dict/set literal", None),
    "empty_dict": ("dict literal", None),
    "ellipsis": ("`...`", None),
    "imag": ("complex number literal", None),
    "slice": ("slice", "index one component or use a swizzle such as `v.xy`"),
}


# Sub-rules that only occur inside a construct rejected as a whole.
_PARTS_OF_UNSUPPORTED = {"lambda_params", "dict_items", "comp_for", "except_clause", "with_item", "case_clause"}


# Python's binary operators from `|` up: one flat chain in the grammar, ordered here.
_PRECEDENCE = {"|": 1, "^": 2, "&": 3, "<<": 4, ">>": 4, "+": 5, "-": 5,
               "*": 6, "/": 6, "//": 6, "%": 6, "@": 6}


def _start(items: list | tuple) -> tuple[int, int] | None:
    """Where the first positioned thing in `items` starts: a token, a node with a span, a span,
    or (searched in turn) a list or tuple of them. One call walks the sequence: a call per child
    cost more than the reads."""
    for c in items:
        kind = type(c)
        if kind is Token:
            if c.line is not None:
                return c.line, c.column
            continue
        span = getattr(c, "span", None)
        if type(span) is Span:
            return span.line, span.col
        if kind is Span:
            return c.line, c.col
        if isinstance(c, (list, tuple)):
            r = _start(c)
            if r is not None:
                return r
        elif isinstance(c, Token) and c.line is not None:
            return c.line, c.column
    return None


def _end(items: list | tuple) -> tuple[int, int] | None:
    """Where the last positioned thing in `items` ends (as `_start`, from the end)."""
    for c in reversed(items):
        kind = type(c)
        if kind is Token:
            if c.line is not None:
                return _token_end(c)
            continue
        span = getattr(c, "span", None)
        if type(span) is Span:
            return span.end_line, span.end_col
        if kind is Span:
            return c.end_line, c.end_col
        if isinstance(c, (list, tuple)):
            r = _end(c)
            if r is not None:
                return r
        elif isinstance(c, Token) and c.line is not None:
            return _token_end(c)
    return None


def _token_end(t: Token) -> tuple[int, int]:
    return (t.end_line if t.end_line is not None else t.line,
            t.end_column if t.end_column is not None else t.column + len(t))


class _Builder:
    """Turns the parser's reductions into `ast` nodes: lark calls one method per rule, with the
    rule's children, while it parses (no syntax tree is built first). A token's text is read as
    its `value`, the plain `str` the lexer matched (`str(tok)` builds a copy of it)."""

    def __init__(self, path: str):
        self.path = path

    def _span(self, children) -> Span:
        """From the first positioned child to the last: tokens carry positions, AST nodes spans.

        (lark's propagate_positions would do this for every rule, inlined ones included, and
        triples the parse time; rules whose span starts with a keyword keep it with `!`.)"""
        start = _start(children)
        if start is None:
            return Span(self.path, 1, 1, 1, 1)
        end = _end(children)
        return Span(self.path, start[0], start[1], end[0], end[1])

    # ---- module and statements ----
    def file_input(self, children):
        return [s for c in children for s in (c if isinstance(c, list) else [c])]

    def simple_stmt(self, children):
        return [c for c in children if c is not None]

    def suite(self, children):
        return [s for c in children for s in (c if isinstance(c, list) else [c])]

    def bare_expr(self, c):
        return ast.ExprStmt(c[0], self._span(c))

    def annassign(self, c):
        return ast.AnnAssign(c[0], c[1], c[2], self._span(c))

    def augassign(self, c):
        return ast.AugAssign(c[0], str(c[1])[:-1], c[2], self._span(c))

    def assign(self, c):
        return ast.Assign(list(c[:-1]), c[-1], self._span(c))

    def pass_stmt(self, c):
        return ast.Pass(self._span(c))

    def break_stmt(self, c):
        return ast.Break(self._span(c))

    def continue_stmt(self, c):
        return ast.Continue(self._span(c))

    def return_stmt(self, c):
        value = c[1] if len(c) > 1 else None  # c[0] is the kept `return` keyword
        return ast.Return(value, self._span(c))

    def import_from(self, c):
        level, module, module_span = c[0]
        targets = c[1]
        star = targets == "*"
        return ast.ImportFrom(module, level, [] if star else targets, star, self._span(c), module_span)

    def relative_module(self, c):
        level = sum(len(str(t)) for t in c if isinstance(t, Token))
        names = [x for x in c if isinstance(x, tuple)]
        module = names[0][0] if names else ""
        return level, module, self._span(c)

    def dotted_name(self, c):
        return ".".join(str(t) for t in c), self._span(c)

    def import_star(self, c):
        return "*"

    def import_targets(self, c):
        return c[0]

    def import_as_names(self, c):
        return list(c)

    def import_as_name(self, c):
        return ast.ImportAlias(str(c[0]), str(c[1]) if c[1] is not None else None, self._span(c))

    def dotted_as_name(self, c):
        return None

    def if_stmt(self, c):
        test, body = c[0], c[1]
        elifs = [x for x in c[2:-1]]
        orelse = c[-1] or []
        for e_test, e_body, e_span in reversed(elifs):
            orelse = [ast.If(e_test, e_body, orelse, e_span)]
        return ast.If(test, body, orelse, self._span(c))

    def elif_clause(self, c):
        return c[0], c[1], self._span(c)

    def while_stmt(self, c):
        return ast.While(c[0], c[1], c[2] or [], self._span(c))

    def for_stmt(self, c):
        return ast.For(c[0], c[1], c[2], c[3] or [], self._span(c))

    def funcdef(self, c):
        name, params, returns, body = c
        return ast.FunctionDef(name.value, params or [], returns, body, [], self._span(c), _tok_span(self.path, name))

    def parameters(self, c):
        return list(c)

    def param(self, c):
        return ast.Param(c[0].value, c[1], c[2], self._span(c))

    def star_param(self, c):
        return ast.Param("*", None, None, self._span(c))

    def classdef(self, c):
        name, arguments, body = c
        args, kws = arguments if arguments is not None else ([], [])
        return ast.ClassDef(name.value, args, kws, body, [], self._span(c), _tok_span(self.path, name))

    def decorated(self, c):
        target = c[-1]
        if isinstance(target, (ast.FunctionDef, ast.ClassDef)):
            target.decorators = list(c[:-1])
            target.span = self._span(c)
        return target

    def decorator(self, c):
        return c[0]

    # ---- expressions ----
    def tuple(self, c):
        return ast.Tuple(list(c), self._span(c))

    def empty_tuple(self, c):
        return ast.Tuple([], self._span(c))

    def paren(self, c):
        inner = c[0]
        if isinstance(inner, ast.Tuple):
            inner.span = self._span(c)
        return inner

    def ternary(self, c):
        return ast.IfExp(c[1], c[0], c[2], self._span(c))

    def or_op(self, c):
        if len(c) > MAX_CHAIN:
            raise _ChainTooLong(self._span(c))
        return ast.BoolOp("or", list(c), self._span(c))

    def and_op(self, c):
        if len(c) > MAX_CHAIN:
            raise _ChainTooLong(self._span(c))
        return ast.BoolOp("and", list(c), self._span(c))

    def not_op(self, c):
        return ast.UnaryOp("not", c[-1], self._span(c))

    def comparison(self, c):
        if len(c) > 2 * MAX_CHAIN:
            raise _ChainTooLong(self._span(c))
        left = c[0]
        ops: list[str] = []
        op_spans: list[Span] = []
        comps = []
        for toks, operand in zip(c[1::2], c[2::2], strict=True):
            ops.append(" ".join(str(t) for t in toks))
            op_spans.append(_tok_span(self.path, toks[0]).to(_tok_span(self.path, toks[-1])))
            comps.append(operand)
        return ast.Compare(left, ops, comps, self._span(c), op_spans)

    def comp_op(self, c):
        return [t for t in c if isinstance(t, Token)]

    def binchain(self, c):
        """`a op b op c ...` with every operator from `|` to `*`: Python's precedence, left to
        right within a level. A run of one level longer than MAX_CHAIN operands is E005, as
        when each level was its own rule (it is reported where that rule would have been)."""
        operands = [c[0]]
        runs = [(0, 1)]  # per operand: (level of the run it is the top of, operands in it)
        ops: list[Token] = []

        def reduce() -> None:
            op = ops.pop()
            right = operands.pop()
            right_run = runs.pop()
            left = operands.pop()
            level_l, count_l = runs.pop()
            level = _PRECEDENCE[op.value]
            if right_run[1] > MAX_CHAIN:  # the right operand's run is complete
                raise _ChainTooLong(right.span)
            operands.append(ast.BinOp(op.value, left, right, left.span.to(right.span), _tok_span(self.path, op)))
            runs.append((level, count_l + 1 if level_l == level else 2))

        for i in range(1, len(c), 2):
            op = c[i]
            level = _PRECEDENCE[op.value]  # (a token as the key would compare with `Token.__eq__`, in Python)
            while ops and _PRECEDENCE[ops[-1].value] >= level:
                reduce()
            level_l, count_l = runs[-1]
            if level_l != level and count_l > MAX_CHAIN:  # the left operand's run is complete
                raise _ChainTooLong(operands[-1].span)
            ops.append(op)
            operands.append(c[i + 1])
            runs.append((0, 1))
        while ops:
            reduce()
        if runs[-1][1] > MAX_CHAIN:
            raise _ChainTooLong(operands[-1].span)
        return operands[-1]

    def unary(self, c):
        return ast.UnaryOp(c[0].value, c[1], self._span(c))

    def power(self, c):
        base, _, exp = c
        op_span = Span(self.path, base.span.end_line, base.span.end_col, exp.span.line, exp.span.col)
        return ast.BinOp("**", base, exp, self._span(c), op_span)

    def call(self, c):
        func, arguments = c
        args, kws = arguments if arguments is not None else ([], [])
        return ast.Call(func, args, kws, self._span(c))

    def arguments(self, c):
        args = [a for a in c if not isinstance(a, ast.Keyword)]
        kws = [a for a in c if isinstance(a, ast.Keyword)]
        return args, kws

    def kwarg(self, c):
        return ast.Keyword(c[0].value, c[1], self._span(c))

    def getitem(self, c):
        span = self._span(c)
        if len(c) > 2:
            return ast.Unsupported("multi-dimensional index `a[i, j]`", span, "write `a[i][j]`")
        return ast.Subscript(c[0], c[1], span)

    def index(self, c):
        return c[0]

    def getattr(self, c):
        return ast.Attribute(c[0], c[1].value, self._span(c), _tok_span(self.path, c[1]))

    def name(self, c):
        return ast.Name(c[0].value, _tok_span(self.path, c[0]))

    def number(self, c):
        tok = c[0]
        written = tok.value
        text = written.replace("_", "") if "_" in written else written
        span = _tok_span(self.path, tok)
        try:
            if text[:2].lower() in ("0x", "0o", "0b"):
                return ast.Number(int(text, 0), False, written, span)
            if "." in text or "e" in text or "E" in text:
                return ast.Number(float(text), True, written, span)
            return ast.Number(int(text), False, written, span)
        except ValueError:  # e.g. more digits than Python converts
            return ast.Unsupported("numeric literal this long", span)

    def string(self, c):
        text = "".join(str(t) for t in c)
        try:
            value = "".join(_string_value(str(t)) for t in c)
        except (ValueError, SyntaxError):
            value = text
        return ast.Str(value, self._span(c))

    def empty_list(self, c):
        return ast.List([], self._span(c))

    def list_expr(self, c):
        return ast.List([x for x in c if x is not None and not isinstance(x, Token)], self._span(c))

    def none(self, c):
        return ast.Const(None, self._span(c))

    def true(self, c):
        return ast.Const(True, self._span(c))

    def false(self, c):
        return ast.Const(False, self._span(c))


def _unsupported_stmt(what: str, hint: str | None):
    def build(self, c):
        return ast.UnsupportedStmt(what, self._span(c), hint)
    return build


def _unsupported_expr(what: str, hint: str | None):
    def build(self, c):
        return ast.Unsupported(what, self._span(c), hint)
    return build


def _part(self, c):
    return list(c)  # only the enclosing construct's span needs them


for _rule, (_what, _hint) in _UNSUPPORTED_STMT_HINTS.items():
    setattr(_Builder, _rule, _unsupported_stmt(_what, _hint))
for _rule, (_what, _hint) in _UNSUPPORTED_EXPR.items():
    setattr(_Builder, _rule, _unsupported_expr(_what, _hint))
for _rule in _PARTS_OF_UNSUPPORTED:
    setattr(_Builder, _rule, _part)


_BUILDER = _Builder("<effect>")


class _ChainTooLong(Exception):
    def __init__(self, span: Span):
        self.span = span


_EXPRESSION_STARTERS = {"NAME", "NUMBER", "LPAR"}


def _describe_expected(expected: set[str]) -> str:
    if _EXPRESSION_STARTERS <= expected:
        return "an expression"
    names = {"_NEWLINE": "a new line", "_INDENT": "an indented block", "_DEDENT": "the end of the block",
             "NAME": "a name", "NUMBER": "a number", "STRING": "a string", "$END": "the end of the file",
             "CASE": "`case`", "MATCH": "`match`"}
    hidden = {"UNARY_OP"}  # operator groups are not listed (`+`/`-` are ADD_OP, `//`/`%` MUL_OP)
    if "MUL_OP" in expected:  # a binary operator may follow: `*`, `/` and `@` are in its group
        hidden |= {"STAR", "SLASH", "AT"}
    if "ELLIPSIS" in expected:  # the dots of a relative import, not the `...` literal
        hidden |= {"DOT", "ELLIPSIS"}
    shown = set()
    for e in expected:
        if e in names:
            shown.add(names[e])
            continue
        if e in hidden:
            continue
        literal = _literals().get(e)
        if literal is not None:
            shown.add(f"`{literal}`")
    items = sorted(shown)
    if len(items) > 6:
        return ", ".join(items[:6]) + " or another token"
    if len(items) > 1:
        return ", ".join(items[:-1]) + " or " + items[-1]
    return items[0] if items else "something else"


@cache
def _literals() -> dict[str, str]:
    """Each literal terminal's text (`:` for COLON), for the expected tokens of a syntax error."""
    grammar = _grammar()
    if grammar is not None:
        return {t.name: t.value for t in grammar.terminals if t.kind == "str"}
    return lark_adapter.literals(_parser())


def _token_text(tok: Token) -> str:
    return {"_NEWLINE": "end of line", "_INDENT": "indent", "_DEDENT": "dedent", "$END": "end of file"}.get(
        tok.type, f"`{tok}`"
    )


def _syntax_diag(path: str, err: UnexpectedInput, text: str) -> Diagnostic:
    if isinstance(err, UnexpectedToken):
        tok = err.token
        line = tok.line if tok.line is not None else text.count("\n") + 1
        col = tok.column if tok.column is not None else 1
        if tok.type in ("_INDENT", "_DEDENT") and tok.end_line is not None:
            # the indenter borrows the position of the newline before the indented line
            line, col = tok.end_line, tok.end_column
        elif tok.type == "$END":  # lark puts it at the last token, or at 1:1: show where the text ends
            lines = text.rstrip("\n").split("\n")
            line, col = len(lines), len(lines[-1]) + 1
        width = 1 if tok.type in ("_NEWLINE", "_INDENT", "_DEDENT", "$END") else max(1, len(str(tok)))
        span = Span(path, line, col, line, col + width)
        hint = None
        if tok.type == "_NEWLINE" and "COLON" in err.expected:
            hint = "a block statement (`if`, `for`, `def` ...) ends with `:`"
        return Diagnostic(
            "E001",
            f"syntax error: unexpected {_token_text(tok)}; expected {_describe_expected(err.expected)}",
            span,
            hint,
        )
    if isinstance(err, UnexpectedCharacters):
        ch = text[err.pos_in_stream] if err.pos_in_stream < len(text) else "?"
        span = Span(path, err.line, err.column, err.line, err.column + 1)
        return Diagnostic("E001", f"syntax error: unexpected character `{ch}`", span)
    if isinstance(err, UnexpectedEOF):
        last = text.count("\n") + 1
        return Diagnostic("E001", "syntax error: unexpected end of file", Span(path, last, 1, last, 1))
    return Diagnostic("E001", f"syntax error: {err}", Span(path, 1, 1, 1, 1))


# keyed by (path, text): a str's hash is computed once and kept, and equality is checked in C
_MODULE_CACHE: dict[tuple[str, str], ast.Module] = {}
_CACHE_TEXT_CHARS = 1 << 18


def parse_module(text: str, path: str) -> ast.Module:
    """Parse one effect file. Raises `ShaderkitError` (E001/E005) for syntax errors."""
    key = (path, text)
    hit = _MODULE_CACHE.get(key)
    if hit is not None:
        return hit
    if len(text.encode("utf-8", "surrogatepass")) > MAX_SOURCE_BYTES:
        raise ShaderkitError(
            [Diagnostic("E005", f"effect file is larger than {MAX_SOURCE_BYTES // 1024} KiB",
                        Span(path, 1, 1, 1, 1))]
        )
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        span = Span(path, line, 1, line, 2)
        raise ShaderkitError([Diagnostic("E001", "syntax error: NUL character in source", span)])
    src = text if text.endswith("\n") else text + "\n"
    try:
        with _LOCK:
            _BUILDER.path = path
            body = _parse(src)
    except UnexpectedInput as e:
        raise ShaderkitError([_syntax_diag(path, e, src)]) from None
    except TooDeep as e:
        raise ShaderkitError(
            [Diagnostic("E005", f"nesting deeper than {MAX_NESTING} levels", _tok_span(path, e.tok))]
        ) from None
    except InconsistentTabs as e:  # Python's TabError; the line is the one the newline token ends on
        line = e.tok.end_line
        raise ShaderkitError(
            [Diagnostic("E001", "inconsistent use of tabs and spaces in indentation", Span(path, line, 1, line, 2),
                        "indent with spaces only (or tabs only): Python rejects this mix (TabError)")]
        ) from None
    except DedentError as e:
        line = _dedent_line(src, str(e))
        raise ShaderkitError(
            [Diagnostic("E001", "syntax error: unindent does not match any outer indentation level",
                        Span(path, line, 1, line, 2))]
        ) from None
    except _ChainTooLong as e:
        raise ShaderkitError(
            [Diagnostic("E005", f"operator chain longer than {MAX_CHAIN} operands", e.span)]
        ) from None
    except RecursionError:
        raise ShaderkitError([Diagnostic("E005", "program nested too deeply", Span(path, 1, 1, 1, 1))]) from None
    module = ast.Module(path, body)
    if len(_MODULE_CACHE) > 256:
        _MODULE_CACHE.clear()
    if len(text) <= _CACHE_TEXT_CHARS:
        _MODULE_CACHE[key] = module
    return module


def _dedent_line(src: str, message: str) -> int:
    """lark's DedentError carries no position: find the first line whose indent matches no level."""
    levels = [0]
    for i, raw in enumerate(src.splitlines(), 1):
        stripped = raw.lstrip(" \t")
        if not stripped or stripped.startswith("#"):
            continue
        indent = len(raw) - len(stripped)
        if indent > levels[-1]:
            levels.append(indent)
        else:
            while indent < levels[-1]:
                levels.pop()
            if indent != levels[-1]:
                return i
    return 1


__all__ = ["parse_module"]
