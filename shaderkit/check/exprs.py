"""Typing expressions into IR.

`ExprContext` types expressions (shared by module-level constants and function bodies);
`ConstContext` is the module-level one: only module symbols, constructors and built-ins.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from shaderkit.check import fold as F
from shaderkit.check.builtins import BUILTINS, TEXTURE_DEFAULTS, ResolveError, resolve
from shaderkit.check.context import CheckContext
from shaderkit.check.symbols import BuiltinFuncSym, ConstSym, FuncSym, OptionSym, SpecialSym, TextureSym, TypeSym
from shaderkit.diagnostics import Span, suggest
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

SWIZZLE_SETS = ("xyzw", "rgba")
# A local may not shadow a function the backends call by name (GLSL can't call a shadowed one).
RESERVED_LOCALS = frozenset(BUILTINS) | {
    "texture", "textureLod", "texelFetch", "textureSize", "dFdx", "dFdy", "roundEven", "inverseSqrt",
    "select", "textureSample", "textureSampleLevel", "textureLoad", "textureDimensions", "main", "discard",
}
INT32_MIN, INT32_MAX, UINT32_MAX = -(1 << 31), (1 << 31) - 1, (1 << 32) - 1

BINOPS = {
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


class Bail(Exception):
    """Abandons the current expression after its error was reported."""


def _short(text: str, keep: int = 24) -> str:
    """A literal as a message quotes it: a 5,000-digit number is not repeated in full."""
    return text if len(text) <= keep else f"{text[:keep // 2]}...{text[-keep // 2:]} ({len(text)} characters)"


def is_int_literal(e: ir.Expr) -> bool:
    return isinstance(e, ir.Literal) and e.type == INT


_NOT_NUMERIC = (None, Kind.BOOL)  # what `kind_of` gives for a type that is not `is_numeric`


def kind_of(t: Type) -> Kind | None:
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

    def __init__(self, checker: CheckContext, module: ModuleInfo):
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
        raise Bail

    def expr(self, e: ast.Expr) -> ir.Expr | None:
        """The IR of `e`, or None after its errors were reported."""
        try:
            return self.check(e)
        except Bail:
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
        except Bail:
            return None

    def _coerce(self, v: ir.Expr, want: Type, span: Span, what: str = "value") -> ir.Expr:
        if v.type == want:
            return v
        if is_int_literal(v):
            adapted = self._adapt_literal(v, want)
            if adapted is not None:
                return adapted
        hint = None
        if kind_of(want) is Kind.FLOAT and kind_of(v.type) in (Kind.INT, Kind.UINT) and _width(v.type) == _width(want):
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
        if is_int_literal(a):  # (then a's kind is int: b can't adapt to it)
            kb = kind_of(b.type)
            if kb in (Kind.FLOAT, Kind.UINT):
                a = self._adapt_literal(a, Scalar(kb)) or a  # type: ignore[arg-type]
        elif is_int_literal(b):
            ka = kind_of(a.type)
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
            return respan(sym.expr, e.span)
        if isinstance(sym, OptionSym):
            return respan(sym.expr, e.span)
        if sym is None:
            self.c.unknown_name(self.mod, e.id, e.span, self.local_names(), self.field_owner(e.id))
            raise Bail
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

    def field_owner(self, name: str) -> str | None:
        """The local (a parameter: uniform block, stage input, struct) with a field `name`."""
        return None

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
            if not t.is_numeric or kind_of(t) is Kind.UINT:
                self.bail("E046", f"can't negate `{t}`", e.span)
            return F.fold(ir.Unary(ir.UnaryOp.NEG, v, t, e.span))
        if kind_of(t) not in (Kind.INT, Kind.UINT) or isinstance(t, Matrix):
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
        ka, kb = kind_of(ta), kind_of(tb)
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
            return F.fold(ir.Binary(BINOPS[op], a, b, rt, span))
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
        return F.fold(ir.Binary(BINOPS[op], a, b, rt, span))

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
            return F.fold(ir.Binary(BINOPS[op], a, b, ta, span))
        scalar = tb if ma else ta
        mat = ta if ma else tb
        if scalar == FLOAT and (op == "*" or (op == "/" and ma)):
            return F.fold(ir.Binary(BINOPS[op], a, b, mat, span))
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
        if kind_of(ta) in (Kind.INT, Kind.UINT) and kind_of(tb) in (Kind.INT, Kind.UINT):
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
        if kind_of(ta) is not Kind.FLOAT or kind_of(tb) is not Kind.FLOAT or isinstance(ta, Matrix) \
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
            for a in e.args:  # `sum([x for ...])`: the comprehension is the construct to rewrite
                if isinstance(a, ast.Unsupported):
                    self.check(a)
            raise Bail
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
                if is_int_literal(v) and t.kind is Kind.FLOAT:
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
            if is_int_literal(v):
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
            if is_int_literal(v):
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
            r = resolve(b, [a.type for a in args], [is_int_literal(a) for a in args])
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
            if isinstance(want, Vector) and isinstance(a.type, Scalar) or (is_int_literal(a) and isinstance(
                    want, Vector)):
                if is_int_literal(a):
                    a = self._adapt_literal(a, want.scalar) or a
                a = self._splat(a, want)
            coerced.append(self._coerce(a, want, span, f"argument {i + 1} of `{b.name}`"))
        return F.fold(ir.BuiltinCall(b.name, tuple(coerced), r.return_type, e.span))

    def fragment_only(self, name: str, span: Span) -> None:
        self.bail("E056", f"`{name}` is only available in fragment code", span)

    def helper_call(self, sym: FuncSym, e: ast.Call) -> ir.Expr:
        self.bail("E051", f"`{sym.decl.name}(...)` can't be called in a constant expression", e.span)
        raise AssertionError


def respan(e: ir.Expr, span: Span) -> ir.Expr:
    """A constant's folded value, re-located at the place that names it."""
    if isinstance(e, ir.Literal):
        return ir.Literal(e.value, e.type, span)
    if isinstance(e, ir.Construct):
        return ir.Construct(e.type, tuple(respan(a, span) for a in e.args), span)
    return e


class ConstContext(ExprContext):
    """Module-level constants and defaults: only module symbols, constructors and built-ins."""

