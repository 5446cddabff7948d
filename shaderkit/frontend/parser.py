"""Text -> syntax tree (lark, LALR) -> typed AST with spans; syntax errors become diagnostics.

The lark grammar analysis is cached on disk (it costs ~0.7 s to build, ~40 ms to load), and
parsed modules are cached in memory by content, so recompiling an unchanged file is cheap.
"""

from __future__ import annotations

import ast as pyast
import hashlib
import os
from collections.abc import Iterator
from functools import cache
from pathlib import Path

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError
from lark.indenter import DedentError, PythonIndenter

from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.frontend import ast

GRAMMAR_PATH = Path(__file__).resolve().parent.parent.parent / "grammar" / "shaderkit.lark"

# Bounds that keep hostile input (deep nesting, huge files) inside a clear error, not a crash.
MAX_SOURCE_BYTES = 1 << 20
MAX_NESTING = 100  # open brackets, or indentation levels
MAX_CHAIN = 2000  # operands in one flat operator chain such as 1 + 1 + ... + 1


class _Indenter(PythonIndenter):
    """Python's indenter, plus a bound on bracket and indentation depth."""

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        for tok in super().process(stream):
            if self.paren_level > MAX_NESTING or len(self.indent_level) > MAX_NESTING:
                raise _TooDeep(tok)
            yield tok


class _TooDeep(Exception):
    def __init__(self, tok: Token):
        self.tok = tok


def _cache_path() -> str | bool:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    digest = hashlib.sha256(GRAMMAR_PATH.read_bytes()).hexdigest()[:16]
    path = os.path.join(base, "shaderkit", f"grammar-{digest}-v2.lark-cache")
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        return path
    except OSError:
        return False


@cache
def _parser() -> Lark:
    kwargs = dict(
        parser="lalr",
        postlex=_Indenter(),
        start="file_input",
        propagate_positions=False,  # spans come from tokens in the builder: 3x faster parsing
        maybe_placeholders=True,
    )
    try:
        return Lark.open(str(GRAMMAR_PATH), cache=_cache_path(), **kwargs)
    except OSError:  # an unwritable cache must not stop a compile
        return Lark.open(str(GRAMMAR_PATH), **kwargs)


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


class _Builder(Transformer):
    """Turns lark's tree into `ast` nodes; every method gets (meta, children)."""

    def __init__(self, path: str):
        super().__init__(visit_tokens=False)
        self.path = path

    def _span(self, meta, children=()) -> Span:
        """From the first positioned child to the last: tokens carry positions, AST nodes spans.

        (lark's propagate_positions would do this for every rule, inlined ones included, and
        triples the parse time; rules whose span starts with a keyword keep it with `!`.)"""
        first = last = None
        for c in children:
            lo, hi = self._bounds(c)
            if lo is not None:
                first = first or lo
                last = hi
        if first is None:
            return Span(self.path, 1, 1, 1, 1)
        return first.to(last)

    def _bounds(self, c) -> tuple[Span | None, Span | None]:
        if isinstance(c, Token):
            if c.line is None:
                return None, None
            s = _tok_span(self.path, c)
            return s, s
        if isinstance(c, Span):
            return c, c
        span = getattr(c, "span", None)
        if isinstance(span, Span):
            return span, span
        if isinstance(c, (list, tuple)):
            lo = hi = None
            for x in c:
                a, b = self._bounds(x)
                if a is not None:
                    lo = lo or a
                    hi = b
            return lo, hi
        return None, None

    def __default__(self, data, children, meta):
        span = self._span(meta, children)
        if data in _UNSUPPORTED_STMT_HINTS:
            what, hint = _UNSUPPORTED_STMT_HINTS[data]
            return ast.UnsupportedStmt(what, span, hint)
        if data in _UNSUPPORTED_EXPR:
            what, hint = _UNSUPPORTED_EXPR[data]
            return ast.Unsupported(what, span, hint)
        if data in _PARTS_OF_UNSUPPORTED:
            return list(children)  # only the enclosing construct's span needs them
        raise AssertionError(f"grammar rule without a builder: {data}")

    # ---- module and statements ----
    @v_args(meta=True)
    def file_input(self, meta, children):
        return [s for c in children for s in (c if isinstance(c, list) else [c])]

    @v_args(meta=True)
    def simple_stmt(self, meta, children):
        return [c for c in children if c is not None]

    @v_args(meta=True)
    def suite(self, meta, children):
        return [s for c in children for s in (c if isinstance(c, list) else [c])]

    @v_args(meta=True)
    def bare_expr(self, meta, c):
        return ast.ExprStmt(c[0], self._span(meta, c))

    @v_args(meta=True)
    def annassign(self, meta, c):
        return ast.AnnAssign(c[0], c[1], c[2], self._span(meta, c))

    @v_args(meta=True)
    def augassign(self, meta, c):
        return ast.AugAssign(c[0], str(c[1])[:-1], c[2], self._span(meta, c))

    @v_args(meta=True)
    def assign(self, meta, c):
        return ast.Assign(list(c[:-1]), c[-1], self._span(meta, c))

    @v_args(meta=True)
    def pass_stmt(self, meta, c):
        return ast.Pass(self._span(meta, c))

    @v_args(meta=True)
    def break_stmt(self, meta, c):
        return ast.Break(self._span(meta, c))

    @v_args(meta=True)
    def continue_stmt(self, meta, c):
        return ast.Continue(self._span(meta, c))

    @v_args(meta=True)
    def return_stmt(self, meta, c):
        value = c[1] if len(c) > 1 else None  # c[0] is the kept `return` keyword
        return ast.Return(value, self._span(meta, c))

    @v_args(meta=True)
    def import_from(self, meta, c):
        level, module, module_span = c[0]
        targets = c[1]
        star = targets == "*"
        return ast.ImportFrom(module, level, [] if star else targets, star, self._span(meta, c), module_span)

    @v_args(meta=True)
    def relative_module(self, meta, c):
        level = sum(len(str(t)) for t in c if isinstance(t, Token))
        names = [x for x in c if isinstance(x, tuple)]
        module = names[0][0] if names else ""
        return level, module, self._span(meta, c)

    @v_args(meta=True)
    def dotted_name(self, meta, c):
        return ".".join(str(t) for t in c), self._span(meta, c)

    @v_args(meta=True)
    def import_star(self, meta, c):
        return "*"

    @v_args(meta=True)
    def import_targets(self, meta, c):
        return c[0]

    @v_args(meta=True)
    def import_as_names(self, meta, c):
        return list(c)

    @v_args(meta=True)
    def import_as_name(self, meta, c):
        return ast.ImportAlias(str(c[0]), str(c[1]) if c[1] is not None else None, self._span(meta, c))

    @v_args(meta=True)
    def dotted_as_name(self, meta, c):
        return None

    @v_args(meta=True)
    def if_stmt(self, meta, c):
        test, body = c[0], c[1]
        elifs = [x for x in c[2:-1]]
        orelse = c[-1] or []
        for e_test, e_body, e_span in reversed(elifs):
            orelse = [ast.If(e_test, e_body, orelse, e_span)]
        return ast.If(test, body, orelse, self._span(meta, c))

    @v_args(meta=True)
    def elif_clause(self, meta, c):
        return c[0], c[1], self._span(meta, c)

    @v_args(meta=True)
    def while_stmt(self, meta, c):
        return ast.While(c[0], c[1], c[2] or [], self._span(meta, c))

    @v_args(meta=True)
    def for_stmt(self, meta, c):
        return ast.For(c[0], c[1], c[2], c[3] or [], self._span(meta, c))

    @v_args(meta=True)
    def funcdef(self, meta, c):
        name, params, returns, body = c
        return ast.FunctionDef(
            str(name), params or [], returns, body, [], self._span(meta, c), _tok_span(self.path, name)
        )

    @v_args(meta=True)
    def parameters(self, meta, c):
        return list(c)

    @v_args(meta=True)
    def param(self, meta, c):
        return ast.Param(str(c[0]), c[1], c[2], self._span(meta, c))

    @v_args(meta=True)
    def star_param(self, meta, c):
        return ast.Param("*", None, None, self._span(meta, c))

    @v_args(meta=True)
    def classdef(self, meta, c):
        name, arguments, body = c
        args, kws = arguments if arguments is not None else ([], [])
        return ast.ClassDef(str(name), args, kws, body, [], self._span(meta, c), _tok_span(self.path, name))

    @v_args(meta=True)
    def decorated(self, meta, c):
        target = c[-1]
        if isinstance(target, (ast.FunctionDef, ast.ClassDef)):
            target.decorators = list(c[:-1])
            target.span = self._span(meta, c)
        return target

    @v_args(meta=True)
    def decorator(self, meta, c):
        return c[0]

    # ---- expressions ----
    @v_args(meta=True)
    def tuple(self, meta, c):
        return ast.Tuple(list(c), self._span(meta, c))

    @v_args(meta=True)
    def empty_tuple(self, meta, c):
        return ast.Tuple([], self._span(meta, c))

    @v_args(meta=True)
    def paren(self, meta, c):
        inner = c[0]
        if isinstance(inner, ast.Tuple):
            inner.span = self._span(meta, c)
        return inner

    @v_args(meta=True)
    def ternary(self, meta, c):
        return ast.IfExp(c[1], c[0], c[2], self._span(meta, c))

    @v_args(meta=True)
    def or_op(self, meta, c):
        if len(c) > MAX_CHAIN:
            raise _ChainTooLong(self._span(meta, c))
        return ast.BoolOp("or", list(c), self._span(meta, c))

    @v_args(meta=True)
    def and_op(self, meta, c):
        if len(c) > MAX_CHAIN:
            raise _ChainTooLong(self._span(meta, c))
        return ast.BoolOp("and", list(c), self._span(meta, c))

    @v_args(meta=True)
    def not_op(self, meta, c):
        return ast.UnaryOp("not", c[-1], self._span(meta, c))

    @v_args(meta=True)
    def comparison(self, meta, c):
        if len(c) > 2 * MAX_CHAIN:
            raise _ChainTooLong(self._span(meta, c))
        left = c[0]
        ops: list[str] = []
        op_spans: list[Span] = []
        comps = []
        for toks, operand in zip(c[1::2], c[2::2], strict=True):
            ops.append(" ".join(str(t) for t in toks))
            op_spans.append(_tok_span(self.path, toks[0]).to(_tok_span(self.path, toks[-1])))
            comps.append(operand)
        return ast.Compare(left, ops, comps, self._span(meta, c), op_spans)

    @v_args(meta=True)
    def comp_op(self, meta, c):
        return [t for t in c if isinstance(t, Token)]

    @v_args(meta=True)
    def binchain(self, meta, c):
        if len(c) > 2 * MAX_CHAIN:
            raise _ChainTooLong(self._span(meta, c))
        left = c[0]
        for op, right in zip(c[1::2], c[2::2], strict=True):
            left = ast.BinOp(str(op), left, right, left.span.to(right.span), _tok_span(self.path, op))
        return left

    @v_args(meta=True)
    def unary(self, meta, c):
        return ast.UnaryOp(str(c[0]), c[1], self._span(meta, c))

    @v_args(meta=True)
    def power(self, meta, c):
        base, _, exp = c
        op_span = Span(self.path, base.span.end_line, base.span.end_col, exp.span.line, exp.span.col)
        return ast.BinOp("**", base, exp, self._span(meta, c), op_span)

    @v_args(meta=True)
    def call(self, meta, c):
        func, arguments = c
        args, kws = arguments if arguments is not None else ([], [])
        return ast.Call(func, args, kws, self._span(meta, c))

    @v_args(meta=True)
    def arguments(self, meta, c):
        args = [a for a in c if not isinstance(a, ast.Keyword)]
        kws = [a for a in c if isinstance(a, ast.Keyword)]
        return args, kws

    @v_args(meta=True)
    def kwarg(self, meta, c):
        return ast.Keyword(str(c[0]), c[1], self._span(meta, c))

    @v_args(meta=True)
    def getitem(self, meta, c):
        span = self._span(meta, c)
        if len(c) > 2:
            return ast.Unsupported("multi-dimensional index `a[i, j]`", span, "write `a[i][j]`")
        return ast.Subscript(c[0], c[1], span)

    @v_args(meta=True)
    def index(self, meta, c):
        return c[0]

    @v_args(meta=True)
    def getattr(self, meta, c):
        return ast.Attribute(c[0], str(c[1]), self._span(meta, c), _tok_span(self.path, c[1]))

    @v_args(meta=True)
    def name(self, meta, c):
        return ast.Name(str(c[0]), _tok_span(self.path, c[0]))

    @v_args(meta=True)
    def number(self, meta, c):
        tok = c[0]
        text = str(tok).replace("_", "")
        span = _tok_span(self.path, tok)
        low = text.lower()
        try:
            if low.startswith(("0x", "0o", "0b")):
                return ast.Number(int(low, 0), False, str(tok), span)
            if any(ch in low for ch in ".e"):
                return ast.Number(float(text), True, str(tok), span)
            return ast.Number(int(text), False, str(tok), span)
        except ValueError:  # e.g. more digits than Python converts
            return ast.Unsupported("numeric literal this long", span)

    @v_args(meta=True)
    def string(self, meta, c):
        text = "".join(str(t) for t in c)
        try:
            value = "".join(str(pyast.literal_eval(str(t))) for t in c)
        except (ValueError, SyntaxError):
            value = text
        return ast.Str(value, self._span(meta, c))

    @v_args(meta=True)
    def empty_list(self, meta, c):
        return ast.List([], self._span(meta, c))

    @v_args(meta=True)
    def list_expr(self, meta, c):
        return ast.List([x for x in c if x is not None and not isinstance(x, Token)], self._span(meta, c))

    @v_args(meta=True)
    def none(self, meta, c):
        return ast.Const(None, self._span(meta, c))

    @v_args(meta=True)
    def true(self, meta, c):
        return ast.Const(True, self._span(meta, c))

    @v_args(meta=True)
    def false(self, meta, c):
        return ast.Const(False, self._span(meta, c))


class _ChainTooLong(Exception):
    def __init__(self, span: Span):
        self.span = span


_EXPRESSION_STARTERS = {"NAME", "NUMBER", "LPAR"}


def _describe_expected(expected: set[str]) -> str:
    if _EXPRESSION_STARTERS <= expected:
        return "an expression"
    names = {"_NEWLINE": "a new line", "_INDENT": "an indented block", "_DEDENT": "the end of the block",
             "NAME": "a name", "NUMBER": "a number", "STRING": "a string", "$END": "the end of the file"}
    shown = set()
    for e in expected:
        if e in names:
            shown.add(names[e])
            continue
        try:
            pattern = _parser().get_terminal(e).pattern
        except KeyError:
            continue
        if pattern.type == "str":
            shown.add(f"`{pattern.value}`")
    items = sorted(shown)
    if len(items) > 6:
        return ", ".join(items[:6]) + " or another token"
    if len(items) > 1:
        return ", ".join(items[:-1]) + " or " + items[-1]
    return items[0] if items else "something else"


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


_MODULE_CACHE: dict[tuple[str, str], ast.Module] = {}


def parse_module(text: str, path: str) -> ast.Module:
    """Parse one effect file. Raises `ShaderkitError` (E001/E005) for syntax errors."""
    key = (path, hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest())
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
        tree = _parser().parse(src)
        body = _Builder(path).transform(tree)
    except UnexpectedInput as e:
        raise ShaderkitError([_syntax_diag(path, e, src)]) from None
    except _TooDeep as e:
        raise ShaderkitError(
            [Diagnostic("E005", f"nesting deeper than {MAX_NESTING} levels", _tok_span(path, e.tok))]
        ) from None
    except DedentError as e:
        line = _dedent_line(src, str(e))
        raise ShaderkitError(
            [Diagnostic("E001", "syntax error: unindent does not match any outer indentation level",
                        Span(path, line, 1, line, 2))]
        ) from None
    except VisitError as e:
        if isinstance(e.orig_exc, _ChainTooLong):
            raise ShaderkitError(
                [Diagnostic("E005", f"operator chain longer than {MAX_CHAIN} operands", e.orig_exc.span)]
            ) from None
        if isinstance(e.orig_exc, RecursionError):  # e.g. 2 ** 2 ** ... nests without brackets
            raise ShaderkitError([Diagnostic("E005", "program nested too deeply", Span(path, 1, 1, 1, 1))]) from None
        raise
    except RecursionError:
        raise ShaderkitError([Diagnostic("E005", "program nested too deeply", Span(path, 1, 1, 1, 1))]) from None
    module = ast.Module(path, body)
    if len(_MODULE_CACHE) > 256:
        _MODULE_CACHE.clear()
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


__all__ = ["parse_module", "Tree"]
