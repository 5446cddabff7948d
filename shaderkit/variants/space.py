"""The variant space of an effect: its options, its `requires(...)` constraints, and the
reachable combinations.

Constraints are evaluated here, over the effect's syntax tree, never executed: each one is
compiled once into a closure that evaluates with three-valued logic on a *partial*
assignment (an option not assigned yet is `UNKNOWN`). The enumerator is a backtracking
search that assigns one option at a time and, after each assignment, evaluates the
constraints that mention that option; a constraint that is already false prunes the whole
subtree. `not RELIEF or STEPS >= 16` is decided as soon as `RELIEF` is False, so spaces of
millions of combinations with a few thousand reachable ones enumerate in milliseconds.

Diagnostic codes (documented in docs/variants.md):
E701 unknown name in a constraint, E702 unsupported construct, E703 type mismatch,
E704 malformed `requires(...)`, E705 no reachable combination, E706 value outside an
option's choices, E707 unknown option on the command line, E708 arithmetic error.
"""

from __future__ import annotations

import difflib
import math
import operator
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.frontend import ast
from shaderkit.ir.types import Scalar

if TYPE_CHECKING:
    from shaderkit.check.checker import OptionDecl
    from shaderkit.frontend.modules import ModuleSet

__all__ = [
    "UNKNOWN",
    "Constraint",
    "EnumerationStats",
    "OptionDomain",
    "VariantSpace",
    "compile_constraint",
    "format_value",
    "parse_expression",
    "space_of",
]


class _Unknown:
    """The third truth value: an option that is not assigned yet."""

    _instance: _Unknown | None = None

    def __new__(cls) -> _Unknown:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "UNKNOWN"

    def __bool__(self) -> bool:  # a bug if it is ever tested like a bool
        raise TypeError("UNKNOWN has no truth value; test `is UNKNOWN` first")


UNKNOWN = _Unknown()

Env = Mapping[str, object]
Evaluator = Callable[[Env], object]


def format_value(v: object) -> str:
    """An option value as a user writes it: `true`/`false`, `16`, `0.1` (float32 shortest)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return _short_float(v)
    return str(v)


def _short_float(v: float) -> str:
    # option floats are float32 values widened to Python floats (0.1 -> 0.10000000149...)
    text = np.format_float_positional(np.float32(v), unique=True, trim="-")
    return text


def display_value(v: object) -> object:
    """The JSON value for manifests: floats as their shortest float32 spelling (0.1, not 0.1000000015)."""
    if isinstance(v, float) and not isinstance(v, bool) and math.isfinite(v):
        return float(_short_float(v))
    return v


def _f32(v: float) -> float:
    return float(np.float32(v))


# ---- option domains --------------------------------------------------------------------------


@dataclass(frozen=True)
class OptionDomain:
    """One option and the values the enumeration gives it (choices, both bools, or the default)."""

    name: str
    kind: str  # "bool" | "int" | "uint" | "float"
    values: tuple[object, ...]
    default: object
    choices: tuple[object, ...] | None
    span: Span

    def canonical(self, value: object) -> object | None:
        """`value` as one of this option's own values (float choices compare as float32), or None."""
        for v in self.values if self.choices is None else self.choices:
            if _same_value(v, value, self.kind):
                return v
        return None


def _same_value(a: object, b: object, kind: str) -> bool:
    if kind == "bool":
        return isinstance(b, bool) and a is b
    if isinstance(b, bool):
        return False
    if kind == "float":
        return isinstance(a, int | float) and isinstance(b, int | float) and _f32(a) == _f32(b)
    return isinstance(b, int) and a == b


# ---- constraints -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Constraint:
    """A compiled `requires(...)` (or `--where`): `evaluate(env)` is True, False or UNKNOWN."""

    text: str  # as written, for messages and the manifest
    names: frozenset[str]  # the options it reads
    span: Span
    evaluate: Evaluator = field(compare=False, repr=False)
    origin: str = "requires"  # "requires" | "--where"


@dataclass
class _Typed:
    fn: Evaluator
    kind: str  # "bool" | "num" | "tuple"
    names: frozenset[str]
    const: bool  # no option involved: folded already


def _truth(v: object) -> object:
    return v if v is UNKNOWN else bool(v)


def _err(code: str, message: str, span: Span, hint: str | None = None) -> ShaderkitError:
    return ShaderkitError([Diagnostic(code, message, span, hint)])


# Option values are 32-bit; an integer past 64 bits in a constraint is a mistake, and refusing
# it keeps every operation small (`9 ** 9 ** 9` would otherwise compute for many minutes).
INT_BITS = 64


def _bounded(v: Any) -> Any:
    if isinstance(v, complex):  # `(-8) ** 0.5`: Python's answer is complex; constraints are real
        raise ValueError("a negative number to a fractional power has no real value")
    if isinstance(v, int) and v.bit_length() > INT_BITS:
        raise OverflowError(f"the integer result is over {INT_BITS} bits")
    return v


def _bounded_pow(x: Any, y: Any) -> Any:
    """`x ** y`, refused before it is computed when an integer result would pass INT_BITS."""
    if isinstance(x, int) and isinstance(y, int) and y > 0 and abs(x) > 1 \
            and (abs(x).bit_length() - 1) * y > INT_BITS:
        raise OverflowError(f"the integer result is over {INT_BITS} bits")
    return x ** y


class _Compiler:
    """AST -> closure, with the static checks that make mistakes errors instead of surprises."""

    def __init__(self, options: Mapping[str, OptionDomain], constants: Mapping[str, object], what: str):
        self.options = options
        self.constants = constants
        self.what = what  # "a constraint" / "--where"

    def compile(self, e: ast.Expr) -> _Typed:
        method = getattr(self, f"_{type(e).__name__.lower()}", None)
        if method is None or isinstance(e, ast.Unsupported):  # (`_unsupported` is no node compiler)
            raise self._unsupported(e)
        return method(e)

    def _unsupported(self, e: ast.Expr) -> ShaderkitError:
        names = {
            ast.Call: "a function call", ast.Attribute: "attribute access", ast.Subscript: "indexing",
            ast.Str: "a string", ast.List: "a list outside `in [...]`",
            ast.Tuple: "a tuple outside `in (...)`",
        }
        if isinstance(e, ast.Unsupported):
            what = e.construct
        else:
            what = names.get(type(e), type(e).__name__)
        return _err("E702", f"{what} is not supported in {self.what}", e.span,
                    "constraints use option names, literals, `and`/`or`/`not`, comparisons, `in (...)`, "
                    "arithmetic and `a if c else b`")

    @staticmethod
    def _lit(value: object, kind: str) -> _Typed:
        return _Typed(lambda env, v=value: v, kind, frozenset(), True)

    @staticmethod
    def _kind_of(value: object) -> str:
        return "bool" if isinstance(value, bool) else "num"

    def _fold(self, t: _Typed) -> _Typed:
        """Evaluate option-free subtrees once, at compile time."""
        if t.const or t.names:
            return t
        return self._lit(t.fn({}), t.kind)

    # -- leaves
    def _name(self, e: ast.Name) -> _Typed:
        if e.id in self.options:
            d = self.options[e.id]
            return _Typed(lambda env, n=e.id: env.get(n, UNKNOWN), "bool" if d.kind == "bool" else "num",
                          frozenset([e.id]), False)
        if e.id in self.constants:
            v = self.constants[e.id]
            return self._lit(v, self._kind_of(v))
        close = difflib.get_close_matches(e.id, list(self.options), n=1, cutoff=0.6)
        opts = ", ".join(self.options) or "none"
        hint = f"did you mean `{close[0]}`?" if close else f"this effect's options: {opts}"
        raise _err("E701", f"unknown option `{e.id}` in {self.what}", e.span, hint)

    def _number(self, e: ast.Number) -> _Typed:
        # option floats are float32: compare literals the same way (0.1 == option 0.1)
        v = _f32(e.value) if e.is_float else e.value
        if e.is_float and not math.isfinite(v):  # `1e999`: refused in effects too
            raise _err("E702", f"a float literal past float32's range is not supported in {self.what}", e.span)
        return self._lit(v, "num")

    def _const(self, e: ast.Const) -> _Typed:
        if e.value is None:
            raise _err("E702", f"`None` is not supported in {self.what}", e.span)
        return self._lit(e.value, "bool")

    # -- operators
    def _unaryop(self, e: ast.UnaryOp) -> _Typed:
        x = self.compile(e.operand)
        if e.op == "not":
            def f_not(env: Env, x: Evaluator = x.fn) -> object:
                v = x(env)
                return v if v is UNKNOWN else not v
            return self._fold(_Typed(f_not, "bool", x.names, False))
        if e.op in ("-", "+"):
            self._need_num(x, e.operand, f"unary `{e.op}`")
            sign = -1 if e.op == "-" else 1

            def f_neg(env: Env, x: Evaluator = x.fn) -> Any:
                v: Any = x(env)
                return v if v is UNKNOWN else sign * v
            return self._fold(_Typed(f_neg, "num", x.names, False))
        raise _err("E702", f"`{e.op}` is not supported in {self.what}", e.span)

    def _boolop(self, e: ast.BoolOp) -> _Typed:
        parts = [self.compile(v) for v in e.values]
        fns = tuple(p.fn for p in parts)
        names = frozenset().union(*(p.names for p in parts))
        if e.op == "and":
            def f_and(env: Env) -> object:
                unknown = False
                for fn in fns:
                    v = fn(env)
                    if v is UNKNOWN:
                        unknown = True
                    elif not v:
                        return False  # one false operand decides, whatever the unknowns are
                return UNKNOWN if unknown else True
            return self._fold(_Typed(f_and, "bool", names, False))

        def f_or(env: Env) -> object:
            unknown = False
            for fn in fns:
                v = fn(env)
                if v is UNKNOWN:
                    unknown = True
                elif v:
                    return True
            return UNKNOWN if unknown else False
        return self._fold(_Typed(f_or, "bool", names, False))

    _ARITH: dict[str, Callable[[Any, Any], Any]] = {
        "+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv,
        "//": operator.floordiv, "%": operator.mod, "**": _bounded_pow,
    }

    def _binop(self, e: ast.BinOp) -> _Typed:
        op = self._ARITH.get(e.op)
        if op is None:
            raise _err("E702", f"the operator `{e.op}` is not supported in {self.what}", e.op_span)
        a, b = self.compile(e.left), self.compile(e.right)
        self._need_num(a, e.left, f"`{e.op}`")
        self._need_num(b, e.right, f"`{e.op}`")
        span, symbol = e.span, e.op

        def f_arith(env: Env, a: Evaluator = a.fn, b: Evaluator = b.fn) -> object:
            x, y = a(env), b(env)
            if x is UNKNOWN or y is UNKNOWN:
                return UNKNOWN
            try:
                return _bounded(op(x, y))
            except (ZeroDivisionError, OverflowError, ValueError) as exc:
                assignment = ", ".join(f"{k}={format_value(v)}" for k, v in env.items())
                raise _err("E708", f"`{symbol}` fails in {self.what}: {exc}", span,
                           f"with {assignment}" if assignment else None) from None
        return self._fold(_Typed(f_arith, "num", a.names | b.names, False))

    _CMP: dict[str, Callable[[Any, Any], Any]] = {
        "==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
        ">": operator.gt, ">=": operator.ge,
    }

    def _compare(self, e: ast.Compare) -> _Typed:
        operands = [e.left, *e.comparators]
        links: list[Evaluator] = []
        names: frozenset[str] = frozenset()
        for i, opname in enumerate(e.ops):
            left_node, right_node = operands[i], operands[i + 1]
            if opname in ("in", "not in"):
                fn, read = self._membership(left_node, right_node, opname == "not in")
                links.append(fn)
                names |= read
                continue
            cmp = self._CMP.get(opname)
            if cmp is None:
                raise _err("E702", f"`{opname}` is not supported in {self.what}", e.op_spans[i],
                           "compare option values with `==` / `!=`")
            a, b = self.compile(left_node), self.compile(right_node)
            if a.kind != b.kind:
                raise _err("E703", f"`{opname}` compares a {_kind_word(a.kind)} with a {_kind_word(b.kind)}",
                           e.op_spans[i], "a bool option is tested directly (`SHADOW`, `not SHADOW`) "
                           "or compared with True/False")
            if a.kind == "bool" and opname not in ("==", "!="):
                raise _err("E703", f"`{opname}` orders bools", e.op_spans[i], "use `==`, `!=`, `and`, `or`")
            names |= a.names | b.names

            def link(env: Env, a: Evaluator = a.fn, b: Evaluator = b.fn, cmp=cmp) -> object:
                x, y = a(env), b(env)
                if x is UNKNOWN or y is UNKNOWN:
                    return UNKNOWN
                return cmp(x, y)
            links.append(link)
        chain = tuple(links)

        def f_chain(env: Env) -> object:
            # `a < b < c` is `a < b and b < c`: false as soon as one link is
            unknown = False
            for link in chain:
                v = link(env)
                if v is UNKNOWN:
                    unknown = True
                elif not v:
                    return False
            return UNKNOWN if unknown else True
        return self._fold(_Typed(f_chain, "bool", names, False))

    def _membership(self, left: ast.Expr, right: ast.Expr, negate: bool) -> tuple[Evaluator, frozenset[str]]:
        if not isinstance(right, ast.Tuple | ast.List):
            raise _err("E702", f"`in` needs a literal tuple or list in {self.what}", right.span,
                       "write `MODE in (2, 3)`")
        x = self.compile(left)
        items = [self._fold(self.compile(el)) for el in right.elts]
        for el, it in zip(right.elts, items, strict=True):
            if not it.const:
                raise _err("E702", f"the items of `in (...)` must be constants in {self.what}", el.span)
            if it.kind != x.kind:
                raise _err("E703", f"`in` looks for a {_kind_word(x.kind)} among {_kind_word(it.kind)}s",
                           el.span)
        values = tuple(it.fn({}) for it in items)

        def f_in(env: Env, x: Evaluator = x.fn) -> object:
            v = x(env)
            if v is UNKNOWN:
                return UNKNOWN
            return (v not in values) if negate else (v in values)
        return f_in, x.names

    def _ifexp(self, e: ast.IfExp) -> _Typed:
        c, a, b = self.compile(e.test), self.compile(e.body), self.compile(e.orelse)
        if a.kind != b.kind:
            raise _err("E703", f"the branches of `a if c else b` are a {_kind_word(a.kind)} and a "
                       f"{_kind_word(b.kind)}", e.span)

        def f_if(env: Env, c: Evaluator = c.fn, a: Evaluator = a.fn, b: Evaluator = b.fn) -> object:
            t = c(env)
            if t is UNKNOWN:
                # undecided test: still known when both branches agree
                x, y = a(env), b(env)
                return x if x is not UNKNOWN and y is not UNKNOWN and x == y else UNKNOWN
            return a(env) if t else b(env)
        return self._fold(_Typed(f_if, a.kind, c.names | a.names | b.names, False))

    def _need_num(self, t: _Typed, node: ast.Expr, what: str) -> None:
        if t.kind != "num":
            raise _err("E703", f"{what} needs a number, not a bool", node.span,
                       "bool options combine with `and`, `or`, `not`")


def _kind_word(kind: str) -> str:
    return {"bool": "bool", "num": "number"}.get(kind, kind)


def _offset(text: str, line: int, col: int) -> int:
    lines = text.splitlines(keepends=True)
    return sum(len(x) for x in lines[: line - 1]) + col - 1


def _call_arguments(text: str, func: Span) -> str:
    """The argument text of the call whose callee spans `func`, read up to its matching `)`.

    (Expression spans stop before a closing parenthesis that ends them, so the text is scanned
    rather than cut at a span.)
    """
    i = text.find("(", _offset(text, func.end_line, func.end_col))
    if i < 0:
        return ""
    depth, j, out = 0, i, []
    while j < len(text):
        ch = text[j]
        if ch == "#":  # a comment inside a call split over lines
            j = text.find("\n", j)
            if j < 0:
                break
            continue
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
            if depth == 0:
                return " ".join("".join(out[1:]).split())
        out.append(ch)
        j += 1
    return ""


def span_text(text: str, span: Span) -> str:
    """The source text a span covers (columns count from 1, the end is exclusive)."""
    lines = text.splitlines()
    if not (1 <= span.line <= len(lines)) or span.end_line < span.line:
        return ""
    if span.line == span.end_line:
        return lines[span.line - 1][span.col - 1 : span.end_col - 1]
    parts = [lines[span.line - 1][span.col - 1 :]]
    parts += lines[span.line : span.end_line - 1]
    if span.end_line <= len(lines):
        parts.append(lines[span.end_line - 1][: span.end_col - 1])
    return " ".join(p.strip() for p in parts)


def compile_constraint(expr: ast.Expr, options: Mapping[str, OptionDomain], *, text: str,
                       requirement: ast.Expr | None = None, constants: Mapping[str, object] | None = None,
                       origin: str = "requires") -> Constraint:
    """`expr` (or, with `requirement`, "when `expr`, then `requirement`") as a Constraint."""
    what = "a constraint" if origin == "requires" else origin
    c = _Compiler(options, constants or {}, what)
    cond = c.compile(expr)
    if requirement is None:
        fn, names = cond.fn, cond.names
    else:
        req = c.compile(requirement)

        def implies(env: Env, a: Evaluator = cond.fn, b: Evaluator = req.fn) -> object:
            x = a(env)
            if x is not UNKNOWN and not x:
                return True  # the condition is false: nothing is required
            y = b(env)
            if y is not UNKNOWN and y:
                return True
            if x is UNKNOWN or y is UNKNOWN:
                return UNKNOWN
            return False
        fn, names = implies, cond.names | req.names
    span = expr.span if requirement is None else expr.span.to(requirement.span)

    def evaluate(env: Env, fn: Evaluator = fn) -> object:
        return _truth(fn(env))
    return Constraint(text, names, span, evaluate, origin)


def parse_expression(text: str, origin: str, line: int = 1) -> ast.Expr:
    """Parse one expression written on the command line (`--where`), spans in file `origin`."""
    from shaderkit.frontend.parser import parse_module

    if "\n" in text.strip():
        raise _err("E702", f"{origin} takes a single-line expression", Span(origin, line, 1, line, 2))
    module = parse_module("\n" * (line - 1) + text.strip() + "\n", origin)
    body = [s for s in module.body if not isinstance(s, ast.Pass)]
    if len(body) != 1 or not isinstance(body[0], ast.ExprStmt):
        raise _err("E702", f"{origin} takes one expression, not a statement", Span(origin, line, 1, line,
                                                                                  len(text) + 1))
    return body[0].value


# ---- the space -------------------------------------------------------------------------------


@dataclass
class EnumerationStats:
    """What the last enumeration did: nodes = partial assignments tried (the pruning at work)."""

    nodes: int = 0
    checks: int = 0
    found: int = 0
    seconds: float = 0.0


@dataclass
class VariantSpace:
    """An effect's options (each with the values to enumerate) and its constraints."""

    path: str
    options: dict[str, OptionDomain]
    constraints: list[Constraint]
    constants: dict[str, object] = field(default_factory=dict)
    stats: EnumerationStats = field(default_factory=EnumerationStats)

    @property
    def size(self) -> int:
        """Combinations before constraints (the full product; never built)."""
        return math.prod(len(d.values) for d in self.options.values())

    def narrow(self, name: str, values: Sequence[object], span: Span,
               value_spans: Sequence[Span] | None = None) -> VariantSpace:
        """Restrict option `name` to `values` (strings as on the command line, or Python values);
        errors point at `span` (the name), or at the value's own span when given."""
        from shaderkit.check.options import coerce_option_value
        from shaderkit.ir.types import Kind, Scalar

        d = self.options.get(name)
        if d is None:
            raise _err("E707", f"unknown option `{name}`", span, option_hint(name, self.options))
        t = Scalar(Kind(d.kind))
        picked: list[object] = []
        shown = ", ".join(format_value(v) for v in (d.choices or d.values))
        for i, raw in enumerate(values):
            at = value_spans[i] if value_spans is not None and i < len(value_spans) else span
            try:
                v = coerce_option_value(raw, t, None)
            except ValueError as e:
                hint = f"`{name}` is a {d.kind}" + (f" with choices {shown}" if d.choices else "")
                raise _err("E706", f"option `{name}`: {e}", at, hint) from None
            if d.choices is not None or d.kind == "bool":
                canon = d.canonical(v)
                if canon is None:
                    raise _err("E706", f"option `{name}`: {format_value(v)} is not among its choices {shown}",
                               at, f"`{name}` takes {shown}")
                v = canon
            if not any(_same_value(p, v, d.kind) for p in picked):
                picked.append(v)
        if not picked:
            raise _err("E706", f"option `{name}`: no value given", span, f"`{name}` takes {shown}")
        return replace(self, options={**self.options, name: replace(d, values=tuple(picked))},
                       stats=EnumerationStats())

    def where(self, expr: ast.Expr, text: str, origin: str = "--where") -> VariantSpace:
        c = compile_constraint(expr, self.options, text=text, constants=self.constants, origin=origin)
        return replace(self, constraints=[*self.constraints, c], stats=EnumerationStats())

    # -- enumeration
    def _order(self) -> list[str]:
        """Assign options that share constraints next to each other, so each constraint is
        decided (and prunes) as early as possible; unconstrained options go last."""
        remaining = list(self.options)
        pending = [set(c.names) for c in self.constraints if c.names]
        order: list[str] = []
        while remaining:
            # the option that completes the most of the constraints still open (ties: declaration order)
            scores = {n: sum(1.0 / len(c) for c in pending if n in c) for n in remaining}
            best = min(remaining, key=lambda n: (-scores[n], remaining.index(n)))
            order.append(best)
            remaining.remove(best)
            for c in pending:
                c.discard(best)
            pending = [c for c in pending if c]
        return order

    def enumerate(self, limit: int | None = None, *, check_empty: bool = True) -> list[dict[str, object]]:
        """Every reachable combination, in declaration order (the first option varies slowest).

        Raises E705 when the constraints exclude everything (unless `check_empty` is False).
        """
        t0 = time.perf_counter()
        stats = EnumerationStats()
        decl = list(self.options)
        for c in self.constraints:
            if not c.names:
                stats.checks += 1
                if c.evaluate({}) is False:
                    return self._finish([], stats, t0, check_empty, limit)
        order = self._order()
        domains = [self.options[n].values for n in order]
        # constraints to check once option order[d] is assigned: those that read it
        by_depth: list[tuple[Constraint, ...]] = [
            tuple(c for c in self.constraints if n in c.names) for n in order
        ]
        env: dict[str, object] = {}
        found: list[tuple[int, ...]] = []
        index = [0] * len(order)
        depth_n = len(order)
        rank = {n: i for i, n in enumerate(decl)}
        pos_in_decl = [rank[n] for n in order]

        def search(d: int) -> bool:
            """False to stop (limit reached)."""
            if d == depth_n:
                key = [0] * depth_n
                for i in range(depth_n):
                    key[pos_in_decl[i]] = index[i]
                found.append(tuple(key))
                return limit is None or len(found) < limit
            name = order[d]
            checks = by_depth[d]
            for i, v in enumerate(domains[d]):
                stats.nodes += 1
                env[name] = v
                index[d] = i
                ok = True
                for c in checks:
                    stats.checks += 1
                    if c.evaluate(env) is False:
                        ok = False
                        break
                if ok and not search(d + 1):
                    del env[name]
                    return False
            env.pop(name, None)
            return True

        search(0)
        found.sort()  # declaration order, whatever order the search assigned options in
        decl_domains = [self.options[n].values for n in decl]
        combos = [{n: decl_domains[i][k[i]] for i, n in enumerate(decl)} for k in found]
        return self._finish(combos, stats, t0, check_empty, limit)

    def _finish(self, combos: list[dict[str, object]], stats: EnumerationStats, t0: float, check_empty: bool,
                limit: int | None) -> list[dict[str, object]]:
        stats.found = len(combos)
        stats.seconds = time.perf_counter() - t0
        self.stats = stats
        if not combos and check_empty:
            raise ShaderkitError([self._empty_diagnostic()])
        return combos

    def _empty_diagnostic(self) -> Diagnostic:
        """E705 with the constraints to blame: those unsatisfiable on their own, else all of them."""
        alone = []
        for c in self.constraints:
            solo = replace(self, constraints=[c], stats=EnumerationStats())
            if not solo.enumerate(limit=1, check_empty=False):
                alone.append(c)
        blamed = alone or self.constraints
        narrowed = [f"{n}={','.join(format_value(v) for v in d.values)}" for n, d in self.options.items()
                    if (d.choices is not None and len(d.values) < len(d.choices))
                    or (d.kind == "bool" and len(d.values) < 2)]
        notes = [f"{c.origin}({c.text}) at {c.span}" if c.origin == "requires" else f"--where {c.text}"
                 for c in blamed]
        if narrowed:
            notes.append("options narrowed to " + " ".join(narrowed))
        msg = ("no variant satisfies " + ("this constraint" if len(alone) == 1 else "these constraints")
               if alone else "the constraints together exclude every combination")
        d = Diagnostic("E705", f"{msg} ({self.size} combinations before constraints)", blamed[0].span
                       if blamed else Span(self.path, 1, 1, 1, 1),
                       "relax a `requires(...)`, or widen `--option` / `--where`")
        d.notes = notes
        return d


def option_hint(name: str, options: Iterable[str]) -> str:
    opts = list(options)
    close = difflib.get_close_matches(name, opts, n=1, cutoff=0.6)
    listed = ", ".join(opts) or "none"
    return (f"did you mean `{close[0]}`? " if close else "") + f"this effect's options: {listed}"


def _literal(e: ast.Expr) -> object | None:
    """A module constant usable in constraints: a plain literal (`MAX_STEPS = 32`)."""
    if isinstance(e, ast.Number):
        return _f32(e.value) if e.is_float else e.value
    if isinstance(e, ast.Const) and isinstance(e.value, bool):
        return e.value
    if isinstance(e, ast.UnaryOp) and e.op == "-" and isinstance(e.operand, ast.Number):
        return -(_f32(e.operand.value) if e.operand.is_float else e.operand.value)
    return None


def space_of(modules: ModuleSet, decls: Mapping[str, OptionDecl] | None = None) -> VariantSpace:
    """The variant space of the effect whose modules are `modules`."""
    from shaderkit.compiler import option_decls

    root = modules.root
    decls = option_decls(modules) if decls is None else decls
    options: dict[str, OptionDomain] = {}
    for name, d in decls.items():
        kind = d.type.kind.value if isinstance(d.type, Scalar) else "float"
        if d.choices is not None:
            values: tuple[object, ...] = tuple(d.choices)
        elif kind == "bool":
            values = (False, True)
        else:
            values = (d.default,)
        choices = tuple(d.choices) if d.choices is not None else None
        options[name] = OptionDomain(name, kind, values, d.default, choices, d.span)
    constants: dict[str, object] = {}
    for name, stmt in root.decls.items():
        value = getattr(stmt, "value", None)
        if name not in options and isinstance(stmt, ast.Assign | ast.AnnAssign) and value is not None:
            lit = _literal(value)
            if lit is not None:
                constants[name] = lit
    constraints: list[Constraint] = []
    errors: list[Diagnostic] = []
    for call in root.requires:
        try:
            constraints.append(_requires(call, options, constants, root.text))
        except ShaderkitError as e:
            errors.extend(e.diagnostics)
    if errors:
        raise ShaderkitError(errors)
    return VariantSpace(root.path, options, constraints, constants)


def _requires(call: ast.Call, options: Mapping[str, OptionDomain], constants: Mapping[str, object],
              text: str) -> Constraint:
    if call.keywords:
        raise _err("E704", "`requires` takes no keyword arguments", call.keywords[0].span,
                   "write `requires(EXPR)` or `requires(CONDITION, REQUIREMENT)`")
    if len(call.args) not in (1, 2):
        raise _err("E704", f"`requires` takes one or two arguments, not {len(call.args)}", call.span,
                   "`requires(EXPR)`: EXPR must hold; `requires(CONDITION, REQUIREMENT)`: when CONDITION "
                   "holds, REQUIREMENT must")
    first = call.args[0]
    second = call.args[1] if len(call.args) == 2 else None
    shown = _call_arguments(text, call.func.span) or span_text(text, first.span)
    return compile_constraint(first, options, text=shown, requirement=second, constants=constants)
