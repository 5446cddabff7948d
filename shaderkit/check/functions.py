"""Checking expressions and function bodies into typed IR.

`ExprContext` types expressions (shared by module-level constants and function bodies);
`FunctionChecker` adds locals, statements and Python's function-wide scoping. A helper is
checked once per *specialisation*: the textures and uniform blocks bound to its parameters
(`Spec`), so no IR function takes a texture or a uniform block.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from shaderkit.check import fold as F
from shaderkit.check.builtins import BUILTINS, TEXTURE_DEFAULTS, ResolveError, resolve
from shaderkit.check.symbols import (
    BuiltinFuncSym,
    ConstSym,
    FuncSym,
    OptionSym,
    SpecialSym,
    TextureSym,
    TypeSym,
)
from shaderkit.diagnostics import Span
from shaderkit.frontend import ast
from shaderkit.frontend.modules import ModuleInfo
from shaderkit.ir import nodes as ir
from shaderkit.ir.scalars import f32
from shaderkit.ir.types import (
    BOOL,
    FLOAT,
    INT,
    TEXTURE,
    UINT,
    VOID,
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    TextureType,
    Type,
    Vector,
    VoidType,
)
from shaderkit.ir.walk import resources

SWIZZLE_SETS = ("xyzw", "rgba")
# A local may not shadow a function the backends call by name (GLSL can't call a shadowed one).
RESERVED_LOCALS = frozenset(BUILTINS) | {
    "texture", "textureLod", "texelFetch", "textureSize", "dFdx", "dFdy", "roundEven", "inverseSqrt",
    "select", "textureSample", "textureSampleLevel", "textureLoad", "textureDimensions", "main", "discard",
}
INT32_MIN, INT32_MAX, UINT32_MAX = -(1 << 31), (1 << 31) - 1, (1 << 32) - 1

_BINOPS = {
    "+": ir.BinaryOp.ADD, "-": ir.BinaryOp.SUB, "*": ir.BinaryOp.MUL, "/": ir.BinaryOp.DIV,
    "//": ir.BinaryOp.FLOOR_DIV, "%": ir.BinaryOp.FLOOR_MOD, "**": ir.BinaryOp.POW, "@": ir.BinaryOp.MATMUL,
    "&": ir.BinaryOp.BIT_AND, "|": ir.BinaryOp.BIT_OR, "^": ir.BinaryOp.BIT_XOR, "<<": ir.BinaryOp.SHL,
    ">>": ir.BinaryOp.SHR,
}
_CMPOPS = {"<": ir.BinaryOp.LT, "<=": ir.BinaryOp.LE, ">": ir.BinaryOp.GT, ">=": ir.BinaryOp.GE,
           "==": ir.BinaryOp.EQ, "!=": ir.BinaryOp.NE}
_OPWORDS = {"+": "add", "-": "subtract", "*": "multiply", "/": "divide", "//": "floor-divide",
            "%": "take the modulo of", "**": "raise", "@": "matrix-multiply", "&": "and", "|": "or", "^": "xor",
            "<<": "shift", ">>": "shift"}


class _Bail(Exception):
    """Abandons the current expression after its error was reported."""


def _short(text: str, keep: int = 24) -> str:
    """A literal as a message quotes it: a 5,000-digit number is not repeated in full."""
    return text if len(text) <= keep else f"{text[:keep // 2]}...{text[-keep // 2:]} ({len(text)} characters)"


def _is_int_literal(e: ir.Expr) -> bool:
    return isinstance(e, ir.Literal) and e.type == INT


_NOT_NUMERIC = (None, Kind.BOOL)  # what `_kind` gives for a type that is not `is_numeric`


def _kind(t: Type) -> Kind | None:
    if isinstance(t, (Scalar, Vector)):
        return t.kind
    if isinstance(t, Matrix):
        return Kind.FLOAT
    return None


def _width(t: Type) -> int:
    return t.size if isinstance(t, Vector) else 1


def _shape(kind: Kind, n: int) -> Type:
    return Scalar(kind) if n == 1 else Vector(kind, n)


def _span(e) -> Span:
    return e.span


class ExprContext:
    """Types expressions. Subclasses say what a bare name means."""

    def __init__(self, checker, module: ModuleInfo):
        self.c = checker
        self.mod = module
        # TextureRef / UniformRef / Call nodes built so far: a statement whose checking built
        # none of them reads no resource (`_use_from_ir` doesn't walk it)
        self.resource_nodes = 0

    # ---- helpers ----
    def err(self, code: str, msg: str, span: Span, hint: str | None = None) -> None:
        self.c.error(code, msg, span, hint)

    def bail(self, code: str, msg: str, span: Span, hint: str | None = None):
        self.err(code, msg, span, hint)
        raise _Bail

    def expr(self, e: ast.Expr) -> ir.Expr | None:
        """The IR of `e`, or None after its errors were reported."""
        try:
            return self.check(e)
        except _Bail:
            return None
        except F.FoldError as fe:
            self.err("E060", str(fe), e.span)
            return None

    def check(self, e: ast.Expr) -> ir.Expr:
        # the `x_<Node>` method for the node's class, looked up once per checker class
        table = self._methods
        method = table.get(e.__class__)
        if method is None:
            method = table[e.__class__] = getattr(type(self), "x_" + type(e).__name__)
        return method(self, e)

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        cls._methods = {}

    _methods: dict[type, Callable] = {}

    def coerce(self, v: ir.Expr, want: Type, span: Span, what: str = "value") -> ir.Expr | None:
        try:
            return self._coerce(v, want, span, what)
        except _Bail:
            return None

    def _coerce(self, v: ir.Expr, want: Type, span: Span, what: str = "value") -> ir.Expr:
        if v.type == want:
            return v
        if _is_int_literal(v):
            adapted = self._adapt_literal(v, want)
            if adapted is not None:
                return adapted
        hint = None
        if _kind(want) is Kind.FLOAT and _kind(v.type) in (Kind.INT, Kind.UINT) and _width(v.type) == _width(want):
            hint = f"convert explicitly: `{want}(...)`"
        elif isinstance(want, Vector) and isinstance(v.type, Scalar) and v.type.kind == want.kind:
            hint = f"make a vector: `{want}(x)`"
        elif isinstance(want, (Vector, Scalar)) and isinstance(v.type, Vector) and _width(want) < v.type.size:
            hint = f"take components with a swizzle, e.g. `.{'xyzw'[:_width(want)]}`"
        self.bail("E040", f"{what} must be `{want}`, found `{v.type}`", span, hint)
        raise AssertionError

    def _adapt_literal(self, lit: ir.Literal, want: Type) -> ir.Expr | None:
        value = int(lit.value)
        if want == FLOAT:
            return ir.Literal(f32(float(value)), FLOAT, lit.span)
        if want == UINT and 0 <= value <= UINT32_MAX:
            return ir.Literal(value, UINT, lit.span)
        return None

    def _unify_literals(self, a: ir.Expr, b: ir.Expr) -> tuple[ir.Expr, ir.Expr]:
        """An int literal next to a float/uint operand takes that operand's kind."""
        if a.__class__ is not ir.Literal and b.__class__ is not ir.Literal:
            return a, b  # (the usual case, for every operator: two calls less)
        if _is_int_literal(a):  # (then a's kind is int: b can't adapt to it)
            kb = _kind(b.type)
            if kb in (Kind.FLOAT, Kind.UINT):
                a = self._adapt_literal(a, Scalar(kb)) or a  # type: ignore[arg-type]
        elif _is_int_literal(b):
            ka = _kind(a.type)
            if ka in (Kind.FLOAT, Kind.UINT):
                b = self._adapt_literal(b, Scalar(ka)) or b  # type: ignore[arg-type]
        return a, b

    # ---- leaves ----
    def x_Number(self, e: ast.Number) -> ir.Expr:
        if e.is_float:
            f = f32(float(e.value))
            if math.isinf(f):
                self.bail("E041", f"float literal `{_short(e.text)}` is out of range for a 32-bit float", e.span)
            return ir.Literal(f, FLOAT, e.span)
        v = int(e.value)
        if v <= INT32_MAX:
            return ir.Literal(v, INT, e.span)
        if v <= UINT32_MAX:  # (-2147483648 is folded by the unary minus before it gets here)
            return ir.Literal(v, UINT, e.span)
        self.bail("E041", f"integer literal `{_short(e.text)}` does not fit in 32 bits", e.span)
        raise AssertionError

    def x_Const(self, e: ast.Const) -> ir.Expr:
        if e.value is None:
            self.bail("E042", "`None` is not a value in effects", e.span)
        return ir.Literal(bool(e.value), BOOL, e.span)

    def x_Str(self, e: ast.Str) -> ir.Expr:
        self.bail("E042", "strings are not values in effects", e.span)
        raise AssertionError

    def x_Tuple(self, e: ast.Tuple) -> ir.Expr:
        self.bail("E002", "tuples are not supported", e.span, "use a vector such as `vec3(a, b, c)`")
        raise AssertionError

    def x_List(self, e: ast.List) -> ir.Expr:
        self.bail("E002", "lists are not supported", e.span, "use a vector, or several values")
        raise AssertionError

    def x_Unsupported(self, e: ast.Unsupported) -> ir.Expr:
        self.bail("E002", f"{e.construct} is not supported in effects", e.span, e.hint)
        raise AssertionError

    def x_Name(self, e: ast.Name) -> ir.Expr:
        sym = self.c.lookup(self.mod, e.id)
        return self.symbol_value(sym, e)

    def symbol_value(self, sym, e: ast.Name) -> ir.Expr:
        if isinstance(sym, ConstSym):
            return _respan(sym.expr, e.span)
        if isinstance(sym, OptionSym):
            return _respan(sym.expr, e.span)
        if sym is None:
            self.c.unknown_name(self.mod, e.id, e.span, self.local_names())
            raise _Bail
        if isinstance(sym, TextureSym):
            self.resource_nodes += 1
            return ir.TextureRef(sym.name, TEXTURE, e.span)
        if isinstance(sym, TypeSym):
            self.bail("E043", f"`{e.id}` is a type, not a value", e.span, f"construct one: `{e.id}(...)`")
        if isinstance(sym, (FuncSym, BuiltinFuncSym)):
            self.bail("E043", f"`{e.id}` is a function, not a value", e.span, f"call it: `{e.id}(...)`")
        if isinstance(sym, SpecialSym):
            self.bail("E043", f"`{e.id}` can't be used as a value", e.span)
        self.bail("E043", f"`{e.id}` can't be used here", e.span)
        raise AssertionError

    def local_names(self) -> set[str]:
        return set()

    # ---- member access ----
    def x_Attribute(self, e: ast.Attribute) -> ir.Expr:
        base = self.check(e.value)
        return self.member(base, e.attr, e.span, e.attr_span)

    def member(self, base: ir.Expr, attr: str, span: Span, attr_span: Span) -> ir.Expr:
        t = base.type
        if isinstance(t, StructType):
            f = t.field(attr)
            if f is None:
                names = [x.name for x in t.fields]
                from shaderkit.check.checker import suggest

                self.bail("E044", f"`{t.name}` has no field `{attr}`", attr_span,
                          suggest(attr, names) or "fields: " + ", ".join(names))
            return ir.FieldAccess(base, attr, f.type, span)
        if isinstance(t, (Vector, Scalar)) and not isinstance(t, Matrix):
            comps = self.swizzle_components(t, attr, attr_span)
            n = len(comps)
            return F.fold(ir.Swizzle(base, comps, _shape(t.kind, n), span))
        if isinstance(t, Matrix):
            self.bail("E044", f"a matrix has no component `{attr}`", attr_span, "index a column: `m[0]`")
        self.bail("E044", f"`{t}` has no attribute `{attr}`", attr_span,
                  f"`{attr}(x)` is a function call, not a method" if attr in BUILTINS else None)
        raise AssertionError

    def swizzle_components(self, t: Type, attr: str, span: Span) -> tuple[int, ...]:
        n = _width(t)
        if isinstance(t, Scalar):
            self.bail("E044", f"a scalar `{t}` has no component `{attr}`", span,
                      f"make a vector first: `vec{len(attr)}(x)`" if 1 < len(attr) <= 4 else None)
        for letters in SWIZZLE_SETS:
            if not attr.strip(letters):  # every character is one of `letters`
                if not 1 <= len(attr) <= 4:
                    self.bail("E044", f"swizzle `.{attr}` has more than 4 components", span)
                idx = tuple(map(letters.index, attr))
                if max(idx) >= n:
                    bad = attr[[i >= n for i in idx].index(True)]
                    self.bail("E044", f"`{t}` has no component `{bad}`", span,
                              f"`{t}` has components {letters[:n]}")
                return idx
        if not attr.strip("xyzwrgba"):
            self.bail("E044", f"swizzle `.{attr}` mixes xyzw and rgba", span)
        self.bail("E044", f"`{t}` has no field `{attr}`", span,
                  f"components are {SWIZZLE_SETS[0][:n]} or {SWIZZLE_SETS[1][:n]}")
        raise AssertionError

    def x_Subscript(self, e: ast.Subscript) -> ir.Expr:
        base = self.check(e.value)
        idx = self.check(e.index)
        return self.index(base, idx, e)

    def index(self, base: ir.Expr, idx: ir.Expr, e: ast.Subscript) -> ir.Expr:
        t = base.type
        if isinstance(t, Vector):
            elem: Type = t.scalar
            n = t.size
        elif isinstance(t, Matrix):
            elem, n = t.column, t.size
        else:
            self.bail("E045", f"`{t}` can't be indexed", e.span)
            raise AssertionError
        if idx.type not in (INT, UINT):
            self.bail("E045", f"an index must be an int, not `{idx.type}`", e.index.span,
                      "convert with `int(...)`" if idx.type == FLOAT else None)
        cv = F.value_of(idx)
        if cv is not None and not 0 <= int(cv) < n:
            self.bail("E045", f"index {int(cv)} is out of range for `{t}` (0..{n - 1})", e.index.span)
        return F.fold(ir.Index(base, idx, elem, e.span))

    # ---- operators ----
    def x_UnaryOp(self, e: ast.UnaryOp) -> ir.Expr:
        if e.op == "-" and isinstance(e.operand, ast.Number) and not e.operand.is_float \
                and int(e.operand.value) == INT32_MAX + 1:
            return ir.Literal(INT32_MIN, INT, e.span)
        v = self.check(e.operand)
        t = v.type
        if e.op == "not":
            if t != BOOL:
                hint = "use `not any(v)` / `not all(v)` for vectors" if isinstance(t, Vector) else \
                    "compare explicitly, e.g. `x == 0.0`"
                self.bail("E046", f"`not` needs a bool, found `{t}`", e.span, hint)
            return F.fold(ir.Unary(ir.UnaryOp.NOT, v, BOOL, e.span))
        if e.op == "+":
            if not t.is_numeric:
                self.bail("E046", f"unary `+` needs a number, found `{t}`", e.span)
            return v
        if e.op == "-":
            if not t.is_numeric or _kind(t) is Kind.UINT:
                self.bail("E046", f"can't negate `{t}`", e.span)
            return F.fold(ir.Unary(ir.UnaryOp.NEG, v, t, e.span))
        if _kind(t) not in (Kind.INT, Kind.UINT) or isinstance(t, Matrix):
            self.bail("E046", f"`~` needs an int or uint, found `{t}`", e.span)
        return F.fold(ir.Unary(ir.UnaryOp.BIT_NOT, v, t, e.span))

    def x_BoolOp(self, e: ast.BoolOp) -> ir.Expr:
        op = ir.BinaryOp.AND if e.op == "and" else ir.BinaryOp.OR
        vals = [self.check(v) for v in e.values]
        for v, src in zip(vals, e.values, strict=True):
            if v.type != BOOL:
                hint = "use `any(...)`/`all(...)` on vectors" if isinstance(v.type, Vector) else \
                    "compare explicitly, e.g. `x > 0.0`"
                self.bail("E046", f"`{e.op}` needs bool operands, found `{v.type}`", src.span, hint)
        out = vals[0]
        for v in vals[1:]:
            out = F.fold(ir.Binary(op, out, v, BOOL, out.span.to(v.span)))
        return out

    def x_Compare(self, e: ast.Compare) -> ir.Expr:
        left = self.check(e.left)
        result: ir.Expr | None = None
        for op, comp, op_span in zip(e.ops, e.comparators, e.op_spans, strict=True):
            right = self.check(comp)
            if op not in _CMPOPS:
                self.bail("E002", f"`{op}` is not supported in effects", op_span,
                          "compare values with `==`" if op.startswith("is") else None)
            c = self.compare(_CMPOPS[op], left, right, op_span)
            result = c if result is None else F.fold(ir.Binary(ir.BinaryOp.AND, result, c, BOOL, e.span))
            left = right
        assert result is not None
        return result

    def compare(self, op: ir.BinaryOp, a: ir.Expr, b: ir.Expr, op_span: Span) -> ir.Expr:
        a, b = self._unify_literals(a, b)
        ta, tb = a.type, b.type
        if op in (ir.BinaryOp.EQ, ir.BinaryOp.NE):
            if ta != tb or not isinstance(ta, (Scalar, Vector)):
                self.bail("E047", f"can't compare `{ta}` with `{tb}`", op_span,
                          "convert one side explicitly" if _width(ta) == _width(tb) else None)
        else:
            if isinstance(ta, Vector) or isinstance(tb, Vector):
                self.bail("E047", f"`{op.value}` compares scalars, not `{ta}` and `{tb}`", op_span,
                          "compare components (`a.x < b.x`), or use `step(edge, x)` for a per-component mask")
            if ta != tb or not ta.is_numeric:
                hint = "convert explicitly, e.g. `float(i)`" if ta.is_numeric and tb.is_numeric else None
                self.bail("E047", f"can't compare `{ta}` with `{tb}`", op_span, hint)
        return F.fold(ir.Binary(op, a, b, BOOL, a.span.to(b.span)))

    def x_BinOp(self, e: ast.BinOp) -> ir.Expr:
        a = self.check(e.left)
        b = self.check(e.right)
        return self.binary(e.op, a, b, e.span, e.op_span)

    def binary(self, op: str, a: ir.Expr, b: ir.Expr, span: Span, op_span: Span) -> ir.Expr:
        a, b = self._unify_literals(a, b)
        ta, tb = a.type, b.type
        if op == "**":
            return self._power(a, b, span, op_span)
        if op == "@":
            return self._matmul(a, b, span, op_span)
        ka, kb = _kind(ta), _kind(tb)
        if ka in _NOT_NUMERIC or kb in _NOT_NUMERIC:  # (`is_numeric`, from the kinds needed anyway)
            bad = ta if ka in _NOT_NUMERIC else tb
            hint = "use `and` / `or` for bools" if bad == BOOL and op in "&|" else None
            self.bail("E048", f"can't {_OPWORDS[op]} `{ta}` and `{tb}`", op_span,
                      hint or (f"`{bad}` is not a number" if isinstance(bad, (Scalar, Vector)) else None))
        if ta.__class__ is Matrix or tb.__class__ is Matrix:
            return self._matrix_arith(op, a, b, span, op_span)
        if ka != kb:
            hint = "convert explicitly, e.g. `float(i)`" if Kind.FLOAT in (ka, kb) else "convert with `int()`/`uint()`"
            self.bail("E048", f"can't {_OPWORDS[op]} `{ta}` and `{tb}`", op_span, hint)
        wa, wb = _width(ta), _width(tb)
        if wa != wb and wa != 1 and wb != 1:
            self.bail("E048", f"can't {_OPWORDS[op]} `{ta}` and `{tb}`: different sizes", op_span)
        n = max(wa, wb)
        rt = ta if wa == n else tb  # the wider operand's type (one kind): no new type built
        if op in ("&", "|", "^", "<<", ">>"):
            if ka not in (Kind.INT, Kind.UINT):
                self.bail("E048", f"`{op}` needs int or uint operands, found `{ta}` and `{tb}`", op_span)
            if op in ("<<", ">>"):
                count = F.value_of(b)  # a constant count past the width: undefined in GLSL, an error in WGSL
                if count is not None and any(not 0 <= int(c) < 32 for c in (count if isinstance(count, tuple)
                                                                             else (count,))):
                    self.bail("E048", f"the shift count of `{op}` must be 0 to 31, found {count}", b.span)
            a, b = self._splat(a, rt), self._splat(b, rt)
            return F.fold(ir.Binary(_BINOPS[op], a, b, rt, span))
        if op == "/":
            if ka in (Kind.INT, Kind.UINT):
                # Python's `/` is true division: ints become floats
                ft = _shape(Kind.FLOAT, n)
                a = F.fold(ir.Convert(a, _shape(Kind.FLOAT, wa), a.span))
                b = F.fold(ir.Convert(b, _shape(Kind.FLOAT, wb), b.span))
                return F.fold(ir.Binary(ir.BinaryOp.DIV, a, b, ft, span))
            return F.fold(ir.Binary(ir.BinaryOp.DIV, a, b, rt, span))
        if op in ("//", "%"):
            a, b = self._splat(a, rt), self._splat(b, rt)
        return F.fold(ir.Binary(_BINOPS[op], a, b, rt, span))

    def _splat(self, v: ir.Expr, t: Type) -> ir.Expr:
        if v.type == t:
            return v
        return F.fold(ir.Construct(t, (v,), v.span)) if not F.is_const(v) else \
            F.to_ir(F.splat(F.value_of(v), t), t, v.span)

    def _matrix_arith(self, op: str, a: ir.Expr, b: ir.Expr, span: Span, op_span: Span) -> ir.Expr:
        ta, tb = a.type, b.type
        ma, mb = isinstance(ta, Matrix), isinstance(tb, Matrix)
        if op == "*" and (ma and (mb or isinstance(tb, Vector)) or mb and isinstance(ta, Vector)):
            self.bail("E049", f"`*` between `{ta}` and `{tb}` is component-wise in Python and ambiguous here",
                      op_span, "did you mean `@`? (the matrix product)")
        if ma and mb and ta == tb and op in "+-":
            return F.fold(ir.Binary(_BINOPS[op], a, b, ta, span))
        scalar = tb if ma else ta
        mat = ta if ma else tb
        if scalar == FLOAT and (op == "*" or (op == "/" and ma)):
            return F.fold(ir.Binary(_BINOPS[op], a, b, mat, span))
        self.bail("E049", f"can't {_OPWORDS[op]} `{ta}` and `{tb}`", op_span,
                  "matrices support +, - with a matrix of the same size, * and / by a float, and @")
        raise AssertionError

    def _matmul(self, a: ir.Expr, b: ir.Expr, span: Span, op_span: Span) -> ir.Expr:
        ta, tb = a.type, b.type
        rt: Type | None = None
        if isinstance(ta, Matrix) and isinstance(tb, Matrix) and ta == tb:
            rt = ta
        elif isinstance(ta, Matrix) and isinstance(tb, Vector) and tb.kind is Kind.FLOAT and tb.size == ta.size:
            rt = tb
        elif isinstance(tb, Matrix) and isinstance(ta, Vector) and ta.kind is Kind.FLOAT and ta.size == tb.size:
            rt = ta
        if rt is None:
            hint = "use `*` for component-wise products, `dot(a, b)` for vectors" \
                if not (isinstance(ta, Matrix) or isinstance(tb, Matrix)) else None
            self.bail("E049", f"`@` can't multiply `{ta}` by `{tb}`", op_span, hint)
        return F.fold(ir.Binary(ir.BinaryOp.MATMUL, a, b, rt, span))  # type: ignore[arg-type]

    def _power(self, a: ir.Expr, b: ir.Expr, span: Span, op_span: Span) -> ir.Expr:
        ta, tb = a.type, b.type
        bv = F.value_of(b)
        if _kind(ta) in (Kind.INT, Kind.UINT) and _kind(tb) in (Kind.INT, Kind.UINT):
            av = F.value_of(a)
            if av is not None and bv is not None and isinstance(ta, Scalar) and int(bv) >= 0:
                base, exp = int(av), int(bv)
                # refused before it is computed: `9 ** 9 ** 9` would run for many minutes
                if abs(base) > 1 and (abs(base).bit_length() - 1) * exp > 32:
                    self.bail("E041", "the constant power does not fit in 32 bits", span)
                r = base ** exp
                if r > INT32_MAX or r < -INT32_MAX - 1:
                    self.bail("E041", "the constant power does not fit in 32 bits", span)
                return ir.Literal(r, ta, span)
            self.bail("E048", f"`**` needs float operands, found `{ta}` and `{tb}`", op_span,
                      "convert with `float(...)`")
        if _kind(ta) is not Kind.FLOAT or _kind(tb) is not Kind.FLOAT or isinstance(ta, Matrix) \
                or isinstance(tb, Matrix):
            self.bail("E048", f"`**` needs float operands, found `{ta}` and `{tb}`", op_span,
                      "convert with `float(...)`" if ta.is_numeric and tb.is_numeric else None)
        if isinstance(tb, Vector) and isinstance(ta, Scalar):
            a = self._splat(a, tb)
            ta = tb
        if bv is not None and isinstance(tb, Scalar):
            k = float(bv)
            # small integer powers are products: defined for negative bases, as in Python
            if k in (0.0, 1.0, 2.0, 3.0, 4.0, -1.0, -2.0):
                n = int(abs(k))
                if n == 0:
                    return self._splat(ir.Literal(1.0, FLOAT, span), ta)
                out = a
                for _ in range(n - 1):
                    out = F.fold(ir.Binary(ir.BinaryOp.MUL, out, a, ta, span))
                if k < 0:
                    out = F.fold(ir.Binary(ir.BinaryOp.DIV, self._splat(ir.Literal(1.0, FLOAT, span), ta), out,
                                           ta, span))
                return out
        b = self._splat(b, ta)
        return F.fold(ir.Binary(ir.BinaryOp.POW, a, b, ta, span))

    def x_IfExp(self, e: ast.IfExp) -> ir.Expr:
        cond = self.check(e.test)
        if cond.type != BOOL:
            self.bail("E046", f"the condition of `if ... else` must be a bool, found `{cond.type}`", e.test.span)
        a = self.check(e.body)
        b = self.check(e.orelse)
        a, b = self._unify_literals(a, b)
        if a.type != b.type:
            self.bail("E050", f"the branches of `if ... else` differ: `{a.type}` and `{b.type}`", e.span)
        return F.fold(ir.Select(cond, a, b, a.type, e.span))

    # ---- calls ----
    def x_Call(self, e: ast.Call) -> ir.Expr:
        if isinstance(e.func, ast.Attribute):
            hint = f"call `{e.func.attr}(x, ...)`" if e.func.attr in BUILTINS else None
            self.bail("E002", "method calls are not supported", e.func.attr_span, hint)
        if not isinstance(e.func, ast.Name):
            self.bail("E051", "only named functions can be called", e.func.span)
        name = e.func.id  # type: ignore[union-attr]
        sym = self.c.lookup(self.mod, name)
        if isinstance(sym, TypeSym):
            return self.construct(sym.type, e, name)
        if isinstance(sym, BuiltinFuncSym):
            return self.builtin_call(BUILTINS[sym.name], e)
        if isinstance(sym, FuncSym):
            return self.helper_call(sym, e)
        if isinstance(sym, SpecialSym):
            where = {"discard": "`discard()` is a statement of a fragment entry point",
                     "range": "`range()` only drives a `for` loop"}.get(sym.name)
            self.bail("E051", where or f"`{name}(...)` is only allowed at module level", e.span)
        if sym is None:
            self.c.unknown_name(self.mod, name, e.func.span, self.local_names())
            raise _Bail
        self.bail("E051", f"`{name}` is not a function", e.func.span)
        raise AssertionError

    def args_of(self, e: ast.Call, allow_kw: bool = False) -> list[ir.Expr]:
        if e.keywords and not allow_kw:
            self.bail("E052", "this call takes no keyword arguments", e.keywords[0].span)
        return [self.check(a) for a in e.args]

    def construct(self, t: Type, e: ast.Call, name: str) -> ir.Expr:
        if isinstance(t, StructType):
            return self.struct_construct(t, e, name)
        if isinstance(t, TextureType):
            self.bail("E053", "`Texture2D(...)` declares a module-level texture", e.span)
        if isinstance(t, VoidType):
            self.bail("E053", "`None` can't be constructed", e.span)
        args = self.args_of(e)
        if isinstance(t, Scalar):
            if len(args) > 1:
                self.bail("E053", f"`{name}()` takes one value", e.span)
            if not args:
                return F.to_ir(F.zeros(t), t, e.span)
            v = args[0]
            if not isinstance(v.type, Scalar):
                hint = f"take a component first, e.g. `{name}(v.x)`" if isinstance(v.type, Vector) else None
                self.bail("E053", f"`{name}()` converts a scalar, not `{v.type}`", e.args[0].span, hint)
            if v.type == t:
                return v
            return F.fold(ir.Convert(v, t, e.span))
        if isinstance(t, Vector):
            return self._vector_construct(t, args, e)
        assert isinstance(t, Matrix)
        return self._matrix_construct(t, args, e)

    def _vector_construct(self, t: Vector, args: list[ir.Expr], e: ast.Call) -> ir.Expr:
        if not args:
            return F.to_ir(F.zeros(t), t, e.span)
        parts: list[ir.Expr] = []
        total = 0
        for v, src in zip(args, e.args, strict=True):
            vt = v.type
            if isinstance(vt, Matrix) or not isinstance(vt, (Scalar, Vector)):
                self.bail("E053", f"`{t}(...)` can't take a `{vt}`", src.span)
            w = _width(vt)
            if vt.kind is not t.kind:
                if _is_int_literal(v) and t.kind is Kind.FLOAT:
                    v = self._adapt_literal(v, FLOAT)  # type: ignore[assignment]
                else:
                    # constructors convert, as in GLSL: vec3(i, 0.0, 0.0) reads naturally
                    v = F.fold(ir.Convert(v, _shape(t.kind, w), v.span))
            parts.append(v)
            total += w
        if len(parts) == 1 and total == 1:
            return F.fold(ir.Construct(t, tuple(parts), e.span)) if not F.is_const(parts[0]) else \
                self._splat(parts[0], t)
        if len(parts) == 1 and total == t.size:
            return parts[0]
        if total != t.size:
            hint = f"take components with a swizzle, e.g. `.{'xyzw'[:t.size]}`" if len(parts) == 1 and total > t.size \
                else None
            self.bail("E053", f"`{t}(...)` needs {t.size} components, got {total}", e.span, hint)
        out = ir.Construct(t, tuple(parts), e.span)
        if F.is_const(out):
            return F.to_ir(F.value_of(out), t, e.span)
        return out

    def _matrix_construct(self, t: Matrix, args: list[ir.Expr], e: ast.Call) -> ir.Expr:
        n = t.size
        if not args:
            return F.to_ir(F.zeros(t), t, e.span)
        if len(args) == 1:
            v = args[0]
            if _is_int_literal(v):
                v = self._adapt_literal(v, FLOAT)  # type: ignore[assignment]
            if v.type == FLOAT:
                out = ir.Construct(t, (v,), e.span)
                return F.to_ir(F.value_of(out), t, e.span) if F.is_const(out) else out
            if isinstance(v.type, Matrix):
                if v.type == t:
                    return v
                out = ir.Construct(t, (v,), e.span)
                return F.to_ir(F.value_of(out), t, e.span) if F.is_const(out) else out
        col = t.column
        coerced = []
        for v, src in zip(args, e.args, strict=True):
            if _is_int_literal(v):
                v = self._adapt_literal(v, FLOAT)  # type: ignore[assignment]
            coerced.append((v, src))
        if len(coerced) == n and all(v.type == col for v, _ in coerced):
            parts = tuple(v for v, _ in coerced)
        elif len(coerced) == n * n and all(v.type == FLOAT for v, _ in coerced):
            parts = tuple(F.fold(ir.Construct(col, tuple(v for v, _ in coerced[c * n:(c + 1) * n]), e.span))
                          if not all(F.is_const(v) for v, _ in coerced[c * n:(c + 1) * n])
                          else F.to_ir(tuple(F.value_of(v) for v, _ in coerced[c * n:(c + 1) * n]), col, e.span)
                          for c in range(n))
        else:
            self.bail("E053", f"`{t}(...)` takes {n} `{col}` columns, {n * n} floats, one float (the diagonal) "
                      "or another matrix", e.span)
            raise AssertionError
        out = ir.Construct(t, parts, e.span)
        return F.to_ir(F.value_of(out), t, e.span) if F.is_const(out) else out

    def struct_construct(self, t: StructType, e: ast.Call, name: str) -> ir.Expr:
        if t.kind is StructKind.UNIFORMS:
            self.bail("E053", f"`{name}` is a uniform block: it comes from an entry point's parameter, "
                      "it isn't constructed", e.span)
        values: dict[str, ir.Expr] = {}
        names = [f.name for f in t.fields]
        if len(e.args) > len(names):
            self.bail("E053", f"`{name}(...)` takes {len(names)} fields, got {len(e.args)}", e.span)
        for f, a in zip(t.fields, e.args, strict=False):
            values[f.name] = self._coerce(self.check(a), f.type, a.span, f"field `{f.name}`")
        for kw in e.keywords:
            f = t.field(kw.name)
            if f is None:
                from shaderkit.check.checker import suggest

                self.bail("E044", f"`{name}` has no field `{kw.name}`", kw.span,
                          suggest(kw.name, names) or "fields: " + ", ".join(names))
                raise AssertionError
            if kw.name in values:
                self.bail("E053", f"field `{kw.name}` is given twice", kw.span)
            values[kw.name] = self._coerce(self.check(kw.value), f.type, kw.value.span, f"field `{kw.name}`")
        missing = [n for n in names if n not in values]
        if missing:
            self.bail("E053", f"`{name}(...)` is missing field{'s' if len(missing) > 1 else ''} "
                      + ", ".join(f"`{m}`" for m in missing), e.span)
        return ir.Construct(t, tuple(values[n] for n in names), e.span)

    def builtin_call(self, b, e: ast.Call) -> ir.Expr:
        args = self.args_of(e)
        if b.name in TEXTURE_DEFAULTS and len(args) == TEXTURE_DEFAULTS[b.name]:
            args.append(ir.Literal(0, INT, e.span))  # the mip level defaults to 0
        if len(args) != b.arity:
            self.bail("E054", f"`{b.name}` takes {b.arity} argument{'s' if b.arity != 1 else ''}, got {len(args)}",
                      e.span)
        if b.fragment_only:
            self.fragment_only(b.name, e.span)
        try:
            r = resolve(b, [a.type for a in args], [_is_int_literal(a) for a in args])
        except ResolveError as re:
            span = e.args[re.arg].span if re.arg is not None and re.arg < len(e.args) else e.span
            self.bail("E055", re.message, span, re.hint)
            raise AssertionError from None
        coerced = []
        for i, (a, want) in enumerate(zip(args, r.arg_types, strict=True)):
            span = e.args[i].span if i < len(e.args) else e.span
            if isinstance(want, TextureType):
                if not isinstance(a, ir.TextureRef):
                    self.bail("E055", f"`{b.name}` needs a texture", span)
                coerced.append(a)
                continue
            if a.type == want:  # the usual case: nothing to splat, adapt or convert
                coerced.append(a)
                continue
            if isinstance(want, Vector) and isinstance(a.type, Scalar) or (_is_int_literal(a) and isinstance(
                    want, Vector)):
                if _is_int_literal(a):
                    a = self._adapt_literal(a, want.scalar) or a
                a = self._splat(a, want)
            coerced.append(self._coerce(a, want, span, f"argument {i + 1} of `{b.name}`"))
        return F.fold(ir.BuiltinCall(b.name, tuple(coerced), r.return_type, e.span))

    def fragment_only(self, name: str, span: Span) -> None:
        self.bail("E056", f"`{name}` is only available in fragment code", span)

    def helper_call(self, sym: FuncSym, e: ast.Call) -> ir.Expr:
        self.bail("E051", f"`{sym.decl.name}(...)` can't be called in a constant expression", e.span)
        raise AssertionError


def _respan(e: ir.Expr, span: Span) -> ir.Expr:
    """A constant's folded value, re-located at the place that names it."""
    if isinstance(e, ir.Literal):
        return ir.Literal(e.value, e.type, span)
    if isinstance(e, ir.Construct):
        return ir.Construct(e.type, tuple(_respan(a, span) for a in e.args), span)
    return e


class ConstContext(ExprContext):
    """Module-level constants and defaults: only module symbols, constructors and built-ins."""


# ---------------------------------------------------------------------------------------------
# Function bodies


@dataclass
class Spec:
    """One specialisation of a helper: its bindings for texture / uniform-block parameters."""

    sym: FuncSym
    bindings: dict[str, ir.Expr]
    name: str
    function: ir.Function | None = None
    reached: bool = False
    uniforms: list[str] = field(default_factory=list)
    textures: list[str] = field(default_factory=list)
    calls: list[Spec] = field(default_factory=list)
    struct_types: list[Type] = field(default_factory=list)
    fragment_only_span: Span | None = None
    fragment_only_name: str = ""
    discard_span: Span | None = None
    in_progress: bool = False


@dataclass
class _Var:
    type: Type | None
    name: str  # the IR name
    declare: ir.Declare | None = None
    is_loop_var: bool = False
    readonly: str | None = None  # why it can't be assigned
    direct: bool = False  # `declare` is filled in by the declaring assignment itself
    poisoned: bool = False  # its assignment had an error: don't cascade "used before assigned"


class _Ref(NamedTuple):
    """One occurrence of a local name, in program order (a list of them per name)."""

    path: tuple
    index: int  # the statement's index in its innermost block
    write: bool
    stmt: ast.Stmt


class _Scan:
    """Finds, for each local name, where Python's function scoping wants it declared."""

    def __init__(self) -> None:
        self.refs: dict[str, list[_Ref]] = {}
        self.written: set[str] = set()  # the names with a write among their references
        self.loop_vars: dict[str, list[tuple]] = {}

    def block(self, stmts: list[ast.Stmt], path: tuple) -> None:
        for i, s in enumerate(stmts):
            self.stmt(s, path, i)

    def _reads(self, e: ast.Expr | None, ref: _Ref) -> None:
        """Note `ref` for every name `e` reads, in source order (an explicit stack: this visits
        every name and operator of every function)."""
        stack = [e]
        while stack:
            x = stack.pop()
            if x.__class__ is ast.Name:
                self.refs.setdefault(x.id, []).append(ref)  # type: ignore[union-attr]
                continue
            kids = _AST_CHILDREN_LAST_FIRST.get(x.__class__)
            if kids is not None:  # (None, and leaves such as numbers, have none)
                stack += kids(x)

    def _writes(self, t: ast.Expr, ref: _Ref, read: _Ref) -> None:
        if t.__class__ is ast.Name:
            self.refs.setdefault(t.id, []).append(ref)  # type: ignore[attr-defined]
            self.written.add(t.id)  # type: ignore[attr-defined]
        elif t.__class__ is ast.Tuple:
            for el in t.elts:  # type: ignore[attr-defined]
                self._writes(el, ref, read)
        else:
            # `v.x = 1` reads and writes v; it can't be the declaring assignment
            self._reads(t, read)

    def stmt(self, s: ast.Stmt, path: tuple, i: int) -> None:
        read = _Ref(path, i, False, s)  # shared by every name the statement reads
        if isinstance(s, ast.Assign):
            self._reads(s.value, read)
            write = _Ref(path, i, True, s)
            for t in s.targets:
                self._writes(t, write, read)
        elif isinstance(s, ast.AnnAssign):
            self._reads(s.value, read)
            self._writes(s.target, _Ref(path, i, True, s), read)
        elif isinstance(s, ast.AugAssign):
            self._reads(s.value, read)
            self._reads(s.target, read)
        elif isinstance(s, (ast.ExprStmt, ast.Return)):
            self._reads(s.value, read)
        elif isinstance(s, ast.If):
            self._reads(s.test, read)
            self.block(s.body, (*path, (i, "then")))
            self.block(s.orelse, (*path, (i, "else")))
        elif isinstance(s, ast.While):
            self._reads(s.test, read)
            self.block(s.body, (*path, (i, "body")))
        elif isinstance(s, ast.For):
            self._reads(s.iter, read)
            if isinstance(s.target, ast.Name):
                self.loop_vars.setdefault(s.target.id, []).append((*path, (i, "body")))
            self.block(s.body, (*path, (i, "body")))


# A node's children last to first, by the node's class (this runs for every name and operator of
# every function): pushed on `_reads`'s stack as they are, they pop in source order.
_AST_CHILDREN_LAST_FIRST: dict[type, Callable[[Any], list[ast.Expr]]] = {
    ast.Attribute: lambda e: [e.value],
    ast.Subscript: lambda e: [e.index, e.value],
    # (the callee is a global name; keywords come after the arguments in source order)
    ast.Call: lambda e: [*[k.value for k in reversed(e.keywords)], *reversed(e.args)] if e.keywords else e.args[::-1],
    ast.BinOp: lambda e: [e.right, e.left],
    ast.UnaryOp: lambda e: [e.operand],
    ast.BoolOp: lambda e: e.values[::-1],
    ast.Compare: lambda e: [*reversed(e.comparators), e.left],
    ast.IfExp: lambda e: [e.orelse, e.body, e.test],
    ast.Tuple: lambda e: e.elts[::-1],
    ast.List: lambda e: e.elts[::-1],
}


def _common_prefix(paths: list[tuple]) -> tuple:
    first = paths[0]
    n = len(first)
    for p in paths[1:]:
        n = min(n, len(p))
        for k in range(n):
            if p[k] != first[k]:
                n = k
                break
    return first[:n]


class FunctionChecker(ExprContext):
    def __init__(self, checker, spec: Spec | None, sym: FuncSym, stage: ir.Stage | None,
                 entry_input: tuple[str, StructType] | None = None):
        super().__init__(checker, sym.module)
        self.spec = spec or Spec(sym, {}, sym.ir_name)
        self.sym = sym
        self.stage = stage  # the entry's stage, None for helpers
        self.vars: dict[str, _Var] = {}
        self.loop_depth = 0
        self.return_type = sym.return_type
        self.entry_input = entry_input
        self.local_taken: set[str] = set()
        self._decl_points: dict[tuple, list[tuple[str, bool]]] = {}
        self.had_errors = False  # a statement was dropped: don't also claim a missing return
        self.quiet_unknown = False
        self.reading: set[int] = set()  # ids of the top-level IR statements that built resource nodes

    # ---- names ----
    def local_names(self) -> set[str]:
        return set(self.vars)

    def fresh_local(self, want: str) -> str:
        name, i = want, 2
        while name in self.local_taken or name in self.c.namer.taken or name in RESERVED_LOCALS:
            name = f"{want}_{i}" if i > 2 or want.endswith("_") else f"{want}_"
            i += 1
        self.local_taken.add(name)
        return name

    def x_Name(self, e: ast.Name) -> ir.Expr:
        v = self.vars.get(e.id)
        if v is not None:
            if v.type is None:
                if v.poisoned:
                    raise _Bail
                self.bail("E057", f"`{e.id}` is used before it is assigned", e.span)
            if isinstance(v.type, TextureType) or v.readonly == "binding":
                bound = self.spec.bindings.get(e.id)
                assert bound is not None
                self.resource_nodes += 1
                return _respan(bound, e.span) if not isinstance(bound, ir.TextureRef) else \
                    ir.TextureRef(bound.name, TEXTURE, e.span)
            if v.readonly == "stage":
                return ir.StageInput(v.name, v.type, e.span)
            return ir.Local(v.name, v.type, e.span)
        if e.id in self.pending_loop_vars:
            self.bail("E057", f"loop variable `{e.id}` is not visible outside its loop", e.span,
                      "copy it into another variable inside the loop")
        sym = self.c.lookup(self.mod, e.id)
        if sym is None and self.quiet_unknown:
            raise _Bail
        return self.symbol_value(sym, e)

    pending_loop_vars: set[str] = set()

    def use_struct(self, t: Type) -> None:
        if isinstance(t, StructType) and t not in self.spec.struct_types:
            self.spec.struct_types.append(t)

    def fragment_only(self, name: str, span: Span) -> None:
        if self.stage is None:
            if self.spec.fragment_only_span is None:
                self.spec.fragment_only_span, self.spec.fragment_only_name = span, name
            return
        if self.stage is not ir.Stage.FRAGMENT:
            self.bail("E056", f"`{name}` is only available in fragment entry points, not in @{self.stage.value}",
                      span, "use `sample_lod(t, uv, 0.0)` outside fragment code" if name == "sample" else None)

    # ---- calls of helpers ----
    def helper_call(self, sym: FuncSym, e: ast.Call) -> ir.Expr:
        if sym.stage is not None:
            self.bail("E058", f"`{sym.decl.name}` is an entry point and can't be called", e.span,
                      "move the shared code into a helper function")
        params = sym.params
        given: dict[str, tuple[ast.Expr, Span]] = {}
        if len(e.args) > len(params):
            self.bail("E054", f"`{sym.decl.name}` takes {len(params)} argument{'s' if len(params) != 1 else ''}, "
                      f"got {len(e.args)}", e.span)
        for (pname, _, _, _), a in zip(params, e.args, strict=False):
            given[pname] = (a, a.span)
        pnames = [p[0] for p in params]
        for kw in e.keywords:
            if kw.name not in pnames:
                from shaderkit.check.checker import suggest

                self.bail("E052", f"`{sym.decl.name}` has no parameter `{kw.name}`", kw.span,
                          suggest(kw.name, pnames))
            if kw.name in given:
                self.bail("E052", f"parameter `{kw.name}` is given twice", kw.span)
            given[kw.name] = (kw.value, kw.value.span)
        bindings: dict[str, ir.Expr] = {}
        values: list[ir.Expr] = []
        for pname, ptype, default, _ in params:
            if pname not in given:
                if default is None:
                    self.bail("E054", f"`{sym.decl.name}` is missing argument `{pname}`", e.span)
                v = self.c.const_expr(sym.module, default, ptype, f"the default of `{pname}`")
                if v is None:
                    raise _Bail
                values.append(v)
                continue
            a, span = given[pname]
            v = self.check(a)
            if isinstance(ptype, TextureType):
                if not isinstance(v, ir.TextureRef):
                    self.bail("E040", f"argument `{pname}` must be a Texture2D, found `{v.type}`", span)
                bindings[pname] = v
                continue
            if isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS:
                if not isinstance(v, ir.UniformRef) or v.block != ptype.name:
                    self.bail("E040", f"argument `{pname}` must be the `{ptype.name}` uniform block", span)
                bindings[pname] = v
                continue
            values.append(self._coerce(v, ptype, span, f"argument `{pname}`"))
        callee = specialise(self.c, sym, bindings, e.span)
        if callee is None:
            raise _Bail
        if callee not in self.spec.calls:
            self.spec.calls.append(callee)
        self.use_struct(sym.return_type)
        self.resource_nodes += 1
        return ir.Call(callee.name, tuple(values), sym.return_type, e.span)

    # ---- statements ----
    def body(self, stmts: list[ast.Stmt]) -> list[ir.Stmt]:
        scan = _Scan()
        scan.block(stmts, ())
        self.pending_loop_vars = set(scan.loop_vars)
        for name, refs in scan.refs.items():
            if name in self.vars:  # parameters are declared already
                continue
            if name not in scan.written:
                continue
            if name in scan.loop_vars:
                loops = scan.loop_vars[name]
                outside = [r for r in refs if r.write and not any(r.path[:len(lp)] == lp for lp in loops)]
                if outside:
                    self.err("E059", f"`{name}` is both a loop variable and assigned elsewhere", outside[0].stmt.span,
                             "use another name for one of them")
                continue  # writes inside its loop are reported by the assignment itself
            first = refs[0]
            if not first.write:
                # read before any assignment in program order: Python's UnboundLocalError
                self.vars[name] = _Var(None, name)
                continue
            lca = _common_prefix([r.path for r in refs])
            if first.path == lca:
                key, direct = (lca, first.index), isinstance(first.stmt, (ast.Assign, ast.AnnAssign))
            else:
                key, direct = (lca, first.path[len(lca)][0]), False
            self._decl_points.setdefault(key, []).append((name, direct))
            self.vars[name] = _Var(None, self.fresh_local(name))
        return self.block(stmts, ())

    def block(self, stmts: list[ast.Stmt], path: tuple) -> list[ir.Stmt]:
        out: list[ir.Stmt] = []
        points = self._decl_points
        placeholders = False  # a Declare of this block may be left without a type (then dropped)
        for i, s in enumerate(stmts):
            pending = []
            for name, direct in points.get((path, i), ()):
                var = self.vars[name]
                if direct and self._is_plain_assign(s, name):
                    var.declare = ir.Declare(var.name, VOID, None, s.span)  # the statement fills it in
                    var.direct = True
                    continue
                d = ir.Declare(var.name, VOID, None, s.span)
                var.declare = d
                out.append(d)
                pending.append((var, d))
                placeholders = True
            before = self.resource_nodes
            produced = self.stmt(s, path, i)
            if not path and self.resource_nodes != before:
                self.reading.update(map(id, produced))
            out.extend(produced)
            for var, d in pending:
                if var.type is not None:
                    d.type = var.type
                    self.use_struct(var.type)
        if not placeholders:  # (the statements' own Declares have their types)
            return out
        return [s for s in out if not (isinstance(s, ir.Declare) and isinstance(s.type, VoidType))]

    @staticmethod
    def _is_plain_assign(s: ast.Stmt, name: str) -> bool:
        if isinstance(s, ast.Assign):
            return len(s.targets) == 1 and isinstance(s.targets[0], ast.Name) and s.targets[0].id == name
        return isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name) and s.target.id == name

    def stmt(self, s: ast.Stmt, path: tuple, i: int) -> list[ir.Stmt]:
        # the `s_<Node>` method, kept in the table of `check` (no syntax class is both a
        # statement and an expression)
        table = self._methods
        method = table.get(s.__class__)
        if method is None:
            method = table[s.__class__] = getattr(type(self), "s_" + type(s).__name__)
        try:
            return method(self, s, path, i)
        except _Bail:
            self.had_errors = True
            return []
        except F.FoldError as fe:
            self.err("E060", str(fe), s.span)
            self.had_errors = True
            return []

    def s_Pass(self, s, path, i):
        return []

    def s_ExprStmt(self, s: ast.ExprStmt, path, i):
        v = s.value
        if isinstance(v, ast.Str):
            return []  # a docstring or a string used as a comment
        if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and isinstance(
                self.c.lookup(self.mod, v.func.id), SpecialSym) and v.func.id == "discard" \
                and v.func.id not in self.vars:
            if v.args or v.keywords:
                self.bail("E054", "`discard()` takes no arguments", v.span)
            if self.stage is None:
                self.bail("E061", "`discard()` is only allowed in a fragment entry point, not in a helper",
                          v.span, "return a flag from the helper and discard in the entry point")
            if self.stage is not ir.Stage.FRAGMENT:
                self.bail("E061", f"`discard()` is only allowed in fragment entry points, not @{self.stage.value}",
                          v.span)
            return [ir.Discard(s.span)]
        if isinstance(v, ast.Unsupported):
            self.check(v)
        self.check(v)
        self.bail("E062", "this expression's value is unused", s.span,
                  "functions have no side effects; assign the result" if isinstance(v, ast.Call) else None)
        return []

    def s_UnsupportedStmt(self, s: ast.UnsupportedStmt, path, i):
        self.quiet_unknown = True  # names it would have bound are unknown now; one error is enough
        self.bail("E002", f"{s.construct} is not supported in effects", s.span, s.hint)

    def s_FunctionDef(self, s: ast.FunctionDef, path, i):
        self.bail("E002", "nested functions are not supported", s.name_span, "define helpers at module level")

    def s_ClassDef(self, s: ast.ClassDef, path, i):
        self.bail("E002", "classes inside functions are not supported", s.name_span)

    def s_ImportFrom(self, s: ast.ImportFrom, path, i):
        self.bail("E002", "imports inside functions are not supported", s.span, "import at module level")

    def s_Return(self, s: ast.Return, path, i):
        rt = self.return_type
        if s.value is None:
            if not isinstance(rt, VoidType):
                self.bail("E063", f"`return` needs a `{rt}` value", s.span)
            return [ir.Return(None, s.span)]
        v = self.check(s.value)
        if isinstance(rt, VoidType):
            self.bail("E063", "this function returns nothing (`-> None`)", s.value.span)
        return [ir.Return(self._coerce(v, rt, s.value.span, "the return value"), s.span)]

    def s_Break(self, s, path, i):
        if self.loop_depth == 0:
            self.bail("E064", "`break` outside a loop", s.span)
        return [ir.Break(s.span)]

    def s_Continue(self, s, path, i):
        if self.loop_depth == 0:
            self.bail("E064", "`continue` outside a loop", s.span)
        return [ir.Continue(s.span)]

    def cond(self, e: ast.Expr, what: str) -> ir.Expr:
        c = self.check(e)
        if c.type != BOOL:
            hint = "use `any(...)` or `all(...)` on a bool vector" if isinstance(c.type, Vector) else \
                "compare explicitly, e.g. `x != 0.0`" if c.type.is_numeric else None
            self.bail("E046", f"the condition of `{what}` must be a bool, found `{c.type}`", e.span, hint)
        return c

    def s_If(self, s: ast.If, path, i):
        c = self.cond(s.test, "if")
        then = self.block(s.body, (*path, (i, "then")))
        orelse = self.block(s.orelse, (*path, (i, "else")))
        cv = F.value_of(c)
        if cv is not None:  # options and constants: keep only the branch this variant takes
            return then if bool(cv) else orelse
        return [ir.If(c, then, orelse, s.span)]

    def s_While(self, s: ast.While, path, i):
        if s.orelse:
            self.err("E002", "`while ... else` is not supported", s.orelse[0].span)
        c = self.cond(s.test, "while")
        self.loop_depth += 1
        try:
            body = self.block(s.body, (*path, (i, "body")))
        finally:
            self.loop_depth -= 1
        cv = F.value_of(c)
        if cv is not None and not bool(cv):
            return []
        return [ir.While(c, body, s.span)]

    def s_For(self, s: ast.For, path, i):
        if s.orelse:
            self.err("E002", "`for ... else` is not supported", s.orelse[0].span)
        it = s.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"):
            self.bail("E065", "only `for i in range(...)` loops are supported", it.span,
                      "loop over an index: `for i in range(n):`")
        if not isinstance(s.target, ast.Name):
            self.bail("E065", "the loop variable must be a single name", s.target.span)
        if not 1 <= len(it.args) <= 3 or it.keywords:
            self.bail("E065", "`range` takes 1 to 3 int arguments", it.span)
        args = []
        for a in it.args:
            v = self.check(a)
            if v.type != INT:
                self.bail("E065", f"`range` takes int arguments, found `{v.type}`", a.span,
                          "convert with `int(...)`" if v.type == FLOAT else None)
            args.append(v)
        if len(args) == 1:
            start, stop, step = ir.Literal(0, INT, it.span), args[0], 1
        else:
            start, stop = args[0], args[1]
            step = 1
            if len(args) == 3:
                sv = F.value_of(args[2])
                if sv is None or int(sv) == 0:
                    self.bail("E065", "the step of `range` must be a nonzero constant", it.args[2].span)
                step = int(sv)
        name = s.target.id
        if name in self.vars and not self.vars[name].is_loop_var:
            self.bail("E059", f"`{name}` is both a loop variable and assigned elsewhere", s.target.span)
        outer = self.vars.get(name)
        if outer is not None and outer.is_loop_var:
            self.bail("E059", f"loop variable `{name}` is already used by an enclosing loop", s.target.span)
        var = _Var(INT, self.fresh_local(name) if name in self.local_taken else name, is_loop_var=True,
                   readonly="loop")
        self.local_taken.add(var.name)
        self.vars[name] = var
        self.loop_depth += 1
        try:
            body = self.block(s.body, (*path, (i, "body")))
        finally:
            self.loop_depth -= 1
            del self.vars[name]
        sv, ev = F.value_of(start), F.value_of(stop)
        if sv is not None and ev is not None and (int(ev) - int(sv)) * step <= 0:
            return []  # an empty range
        return [ir.ForRange(var.name, start, stop, step, body, s.span)]

    # ---- assignment ----
    def s_Assign(self, s: ast.Assign, path, i):
        try:
            value = self.check(s.value)
        except _Bail:
            for t in s.targets:
                for n in (t.elts if isinstance(t, ast.Tuple) else [t]):
                    if isinstance(n, ast.Name) and n.id in self.vars:
                        self.vars[n.id].poisoned = True
            raise
        out: list[ir.Stmt] = []
        for t in reversed(s.targets):
            out.extend(self.assign_to(t, value, s))
        return out

    def s_AnnAssign(self, s: ast.AnnAssign, path, i):
        if not isinstance(s.target, ast.Name):
            self.bail("E066", "only a plain name can be annotated", s.target.span)
        t = self.c.type_of(self.mod, s.annotation)
        if t is None:
            raise _Bail
        var = self.vars[s.target.id]
        if var.type is not None and var.type != t:
            self.bail("E067", f"`{s.target.id}` is `{var.type}`, it can't be re-declared as `{t}`", s.annotation.span)
        if s.value is None:
            if var.type is None:
                var.type = t
                self.use_struct(t)
                d = var.declare
                if var.direct and d is not None and isinstance(d.type, VoidType):
                    d.type = t
                    return [d]  # `x: float` alone declares a zero
            return []
        try:
            value = self._coerce(self.check(s.value), t, s.value.span, f"the value of `{s.target.id}`")
        except _Bail:
            var.poisoned = True
            raise
        if var.type is None:
            var.type = t
        return self.assign_to(s.target, value, s)

    def s_AugAssign(self, s: ast.AugAssign, path, i):
        target = self.check(s.target)
        value = self.check(s.value)
        if s.op not in _BINOPS:
            self.bail("E048", f"`{s.op}=` is not supported", s.span)
        new = self.binary(s.op, target, value, s.span, s.span)
        return self.assign_to(s.target, new, s)

    def assign_to(self, t: ast.Expr, value: ir.Expr, s) -> list[ir.Stmt]:
        if isinstance(t, ast.Name):
            var = self.vars.get(t.id)
            if var is None:
                self.bail("E068", f"can't assign to `{t.id}`", t.span)
            assert var is not None
            if var.readonly == "loop":
                self.bail("E068", f"can't assign to loop variable `{t.id}`", t.span,
                          "use a `while` loop to change the index yourself")
            if var.readonly is not None:
                self.bail("E068", f"`{t.id}` is read-only", t.span, "copy it into a new variable first")
            if var.type is None:
                if isinstance(value.type, (TextureType, VoidType)):
                    self.bail("E068", f"`{t.id}` can't hold a `{value.type}`", t.span)
                if isinstance(value.type, StructType) and value.type.kind is StructKind.UNIFORMS:
                    self.bail("E068", "a uniform block can't be copied into a variable", t.span,
                              "read its fields directly")
                var.type = value.type
                self.use_struct(value.type)
            if value.type != var.type:  # (else there is nothing to coerce)
                value_span = s.value.span if getattr(s, "value", None) is not None else t.span
                if not (_is_int_literal(value) and self._adapt_literal(value, var.type)):
                    self.bail("E067", f"`{t.id}` is a `{var.type}`; it can't be assigned a `{value.type}`",
                              value_span, "a variable keeps the type of its first assignment: use a new name")
                value = self._coerce(value, var.type, value_span, f"`{t.id}`")
            d = var.declare
            if var.direct and d is not None and isinstance(d.type, VoidType) and self._is_plain_assign(s, t.id):
                d.type, d.value, d.span = var.type, value, s.span
                return [d]
            return [ir.Assign(ir.Local(var.name, var.type, t.span), value, s.span)]
        target = self.lvalue(t)
        value = self._coerce(value, target.type, t.span, "the assigned value")
        return [ir.Assign(target, value, s.span)]

    def lvalue(self, t: ast.Expr) -> ir.Expr:
        if isinstance(t, ast.Name):
            var = self.vars.get(t.id)
            if var is None or var.type is None:
                if var is None and self.c.lookup(self.mod, t.id) is not None:
                    self.bail("E068", f"`{t.id}` is a module-level name and can't be assigned", t.span)
                self.bail("E057", f"`{t.id}` is used before it is assigned", t.span)
            assert var is not None
            if var.readonly == "stage":
                self.bail("E068", f"the stage input `{t.id}` is read-only", t.span,
                          f"copy it first: `w = {t.id}`")
            if var.readonly == "binding":
                self.bail("E068", f"uniforms are read-only: `{t.id}` can't be assigned", t.span,
                          "copy the value into a local first")
            if var.readonly is not None:
                self.bail("E068", f"`{t.id}` is read-only", t.span)
            return ir.Local(var.name, var.type, t.span)  # type: ignore[arg-type]
        if isinstance(t, ast.Attribute):
            base = self.lvalue(t.value)
            if isinstance(base.type, (Vector, Scalar)):
                comps = self.swizzle_components(base.type, t.attr, t.attr_span)
                if len(set(comps)) != len(comps):
                    self.bail("E069", f"swizzle `.{t.attr}` repeats a component and can't be assigned", t.attr_span)
            return self.member(base, t.attr, t.span, t.attr_span)
        if isinstance(t, ast.Subscript):
            base = self.lvalue(t.value)
            return self.index(base, self.check(t.index), t)
        if isinstance(t, ast.Tuple):
            self.bail("E002", "tuple assignment is not supported", t.span, "assign each value on its own line")
        self.bail("E068", "can't assign to this expression", t.span)
        raise AssertionError


# ---------------------------------------------------------------------------------------------


def _terminates(stmts: list[ir.Stmt]) -> bool:
    """Every path through `stmts` ends in return/discard (Python's implicit `return None` aside)."""
    for s in stmts:
        if isinstance(s, (ir.Return, ir.Discard)):
            return True
        if isinstance(s, ir.If) and _terminates(s.then) and _terminates(s.orelse):
            return True
        if isinstance(s, ir.While) and F.value_of(s.cond) is not None and not _breaks(s.body):
            return True
    return False


def _breaks(stmts: list[ir.Stmt]) -> bool:
    for s in stmts:
        if isinstance(s, ir.Break):
            return True
        if isinstance(s, ir.If) and (_breaks(s.then) or _breaks(s.orelse)):
            return True
    return False


def _drop_dead(stmts: list[ir.Stmt]) -> list[ir.Stmt]:
    """Statements after a return/break/continue/discard in the same block never run."""
    out: list[ir.Stmt] = []
    for s in stmts:
        if isinstance(s, ir.If):
            s.then, s.orelse = _drop_dead(s.then), _drop_dead(s.orelse)
        elif isinstance(s, (ir.While, ir.ForRange)):
            s.body = _drop_dead(s.body)
        out.append(s)
        if isinstance(s, (ir.Return, ir.Break, ir.Continue)) or (
                isinstance(s, ir.If) and _terminates(s.then) and _terminates(s.orelse)):
            break
    return out


def _finish_body(fc: FunctionChecker, body: list[ir.Stmt], name: str, span: Span, errors_before: int) -> list[ir.Stmt]:
    body = _drop_dead(body)
    # a dropped, broken statement may have been the return
    clean = len(fc.c.sink.items) == errors_before and not fc.had_errors
    if clean and not isinstance(fc.return_type, VoidType) and not _terminates(body):
        fc.err("E070", f"`{name}` can reach its end without returning a `{fc.return_type}`", span,
               "add a `return` at the end")
    return body


def specialise(c, sym: FuncSym, bindings: dict[str, ir.Expr], span: Span) -> Spec | None:
    key = (sym.module.real_path, sym.decl.name, tuple(sorted(
        (k, v.name if isinstance(v, ir.TextureRef) else v.block) for k, v in bindings.items())))  # type: ignore
    spec = c.specs.get(key)
    if spec is not None:
        if spec.in_progress:
            c.error("E071", f"`{sym.decl.name}` calls itself (recursion is not supported on GPUs)", span,
                    "rewrite it as a loop")
            return None
        return spec
    tex = [v.name for v in bindings.values() if isinstance(v, ir.TextureRef)]
    name = sym.ir_name if not tex else c.namer.take(sym.ir_name + "_" + "_".join(tex))
    spec = Spec(sym, bindings, name)
    c.specs[key] = spec
    spec.in_progress = True
    try:
        _check_helper(c, spec)
    finally:
        spec.in_progress = False
    c.spec_order.append(spec)
    return spec


def _check_helper(c, spec: Spec) -> None:
    sym = spec.sym
    fc = FunctionChecker(c, spec, sym, None)
    params: list[ir.Param] = []
    for pname, ptype, _, pspan in sym.params:
        if pname in spec.bindings:
            fc.vars[pname] = _Var(ptype, pname, readonly="binding")
            continue
        if isinstance(ptype, TextureType) or (isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS):
            # checked without a binding (a helper nobody calls): bind a stand-in
            placeholder = ir.TextureRef(pname, TEXTURE, pspan) if isinstance(ptype, TextureType) else \
                ir.UniformRef(ptype.name, ptype, pspan)
            spec.bindings[pname] = placeholder
            fc.vars[pname] = _Var(ptype, pname, readonly="binding")
            continue
        local = fc.fresh_local(pname)
        fc.vars[pname] = _Var(ptype, local)
        fc.use_struct(ptype)
        params.append(ir.Param(local, ptype, pspan))
    fc.use_struct(sym.return_type)
    errors_before = len(c.sink.items)
    body = fc.body(sym.decl.body)
    body = _finish_body(fc, body, sym.decl.name, sym.decl.name_span, errors_before)
    _use_from_ir(spec, body, fc)
    if isinstance(sym.return_type, VoidType):
        c.error("E063", f"helper `{sym.decl.name}` returns nothing: helpers have no side effects, so it would do "
                "nothing", sym.decl.name_span, "return a value")
    spec.function = ir.Function(spec.name, params, sym.return_type, body, sym.decl.span, sym.decl.name)


def _use_from_ir(spec: Spec, body: list[ir.Stmt], fc: FunctionChecker) -> None:
    """What the finished body reads. Taken from the IR, after dead branches of options are
    gone, so a texture only a pruned branch sampled is not bound or reflected; only the
    statements whose checking built a texture, uniform-block or call node are walked (folding
    and pruning only ever drop nodes, so the others read nothing)."""
    blocks, textures, called = resources([s for s in body if id(s) in fc.reading])
    spec.uniforms = blocks
    spec.textures = textures
    spec.calls = [c for c in spec.calls if c.name in called]


def _reach(spec: Spec, seen: list[Spec]) -> None:
    if spec in seen:
        return
    for callee in spec.calls:
        _reach(callee, seen)
    seen.append(spec)


def check_entry(c, sym: FuncSym) -> ir.EntryPoint | None:
    stage = sym.stage
    assert stage is not None
    spec = Spec(sym, {}, sym.ir_name)
    fc = FunctionChecker(c, spec, sym, stage)
    stage_input: ir.StageInput | None = None
    want_input = {ir.Stage.VERTEX: StructKind.ATTRIBUTES, ir.Stage.FRAGMENT: StructKind.VARYINGS,
                  ir.Stage.COMPUTE: StructKind.ATTRIBUTES}[stage]
    ok = True
    for pname, ptype, default, pspan in sym.params:
        if default is not None:
            c.error("E072", "entry-point parameters have no defaults", pspan)
        if isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS:
            ref = ir.UniformRef(ptype.name, ptype, pspan)
            spec.bindings[pname] = ref
            fc.vars[pname] = _Var(ptype, pname, readonly="binding")
            if ptype.name not in spec.uniforms:
                spec.uniforms.append(ptype.name)
            continue
        if isinstance(ptype, StructType) and ptype.kind is want_input and stage_input is None:
            if stage is ir.Stage.COMPUTE and any(f.builtin is None for f in ptype.fields):
                c.error("E072", "compute inputs are builtins only (`builtin.global_invocation_id` ...)", pspan)
                ok = False
            if stage is ir.Stage.VERTEX and any(f.builtin is not None for f in ptype.fields):
                c.error("E072", "vertex Attributes can't hold builtins", pspan)
                ok = False
            stage_input = ir.StageInput(pname, ptype, pspan)
            fc.vars[pname] = _Var(ptype, pname, readonly="stage")
            fc.local_taken.add(pname)
            continue
        what = {StructKind.ATTRIBUTES: "an Attributes struct", StructKind.VARYINGS: "a Varyings struct"}[want_input]
        c.error("E072", f"a @{stage.value} entry point takes {what} and Uniforms blocks; `{pname}` is `{ptype}`",
                pspan)
        ok = False
    rt = sym.return_type
    if stage is ir.Stage.VERTEX:
        if not (isinstance(rt, StructType) and rt.kind is StructKind.VARYINGS
                and any(f.builtin == "position" for f in rt.fields)):
            c.error("E073", "a @vertex entry point returns a Varyings struct with a `builtin.position` field",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    elif stage is ir.Stage.FRAGMENT:
        if rt != Vector(Kind.FLOAT, 4):
            c.error("E073", f"a @fragment entry point returns `vec4`, not `{rt}`",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    else:
        if not isinstance(rt, (Scalar, Vector)) or _kind(rt) is Kind.BOOL:
            c.error("E073", f"a @compute entry point returns a number or a numeric vector, not `{rt}`",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    if not ok:
        return None
    errors_before = len(c.sink.items)
    body = fc.body(sym.decl.body)
    body = _finish_body(fc, body, sym.decl.name, sym.decl.name_span, errors_before)
    _use_from_ir(spec, body, fc)
    reached: list[Spec] = []
    for callee in spec.calls:
        _reach(callee, reached)
    uniforms = list(spec.uniforms)
    textures = list(spec.textures)
    struct_types = list(spec.struct_types)
    for r in reached:
        r.reached = True
        uniforms += [u for u in r.uniforms if u not in uniforms]
        textures += [t for t in r.textures if t not in textures]
        if r.fragment_only_span is not None and stage is not ir.Stage.FRAGMENT:
            c.error("E056", f"`{r.fragment_only_name}` is only available in fragment code, but "
                    f"`{r.sym.decl.name}` is called from @{stage.value} `{sym.decl.name}`", r.fragment_only_span)
    entry = ir.EntryPoint(
        name=sym.decl.name,
        stage=stage,
        input=stage_input,
        return_type=rt,
        body=body,
        uniforms=uniforms,
        textures=textures,
        functions=[r.name for r in reached],
        workgroup_size=sym.workgroup_size,
        span=sym.decl.span,
    )
    entry._struct_types = struct_types  # type: ignore[attr-defined]
    return entry


def check_unreached_helpers(c) -> None:
    """Helpers of the effect that no entry point calls are still checked, so their errors show."""
    for name in c.root.decls:
        sym = c._symbols.get((c.root.real_path, name))
        if isinstance(sym, FuncSym) and sym.stage is None:
            has_resources = any(isinstance(t, TextureType) or (isinstance(t, StructType) and t.kind is
                                                               StructKind.UNIFORMS) for _, t, _, _ in sym.params)
            if has_resources and any(s.sym is sym for s in c.spec_order):
                continue
            specialise(c, sym, {}, sym.decl.name_span)


__all__ = ["check_entry", "check_unreached_helpers", "ConstContext", "Spec", "FLOAT", "UINT"]
