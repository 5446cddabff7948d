"""Constant folding over IR expressions, in the GPU's arithmetic (float32, wrapping int32/uint32).

Pure Python on purpose: `shaderkit compile` in a cold process must not pay for importing NumPy.
A constant value is a Python scalar (floats already rounded to float32), a tuple for a vector,
or a tuple of column tuples for a matrix. `value_of(expr)` gives it for an expression built
only from literals (None otherwise); `to_ir(value, type)` turns it back into IR nodes. The
checker calls `fold(expr)` on every node it builds, so constants and options disappear
before any backend runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.scalars import f32, wrap_int
from shaderkit.ir.types import BOOL, Kind, Matrix, Scalar, Type, Vector


class FoldError(Exception):
    """A constant expression has no value (division by zero, a domain error)."""




def _kind(t: Type) -> Kind:
    return Kind.FLOAT if isinstance(t, Matrix) else t.kind  # type: ignore[attr-defined]


def _norm(v, kind: Kind):
    """A scalar made exact for `kind`: float32 rounding, 32-bit wrap, bool."""
    if kind is Kind.FLOAT:
        return f32(float(v))
    if kind is Kind.BOOL:
        return bool(v)
    return wrap_int(int(v), kind)


# ---- values <-> IR ----------------------------------------------------------------------------


def value_of(e: ir.Expr):
    """The constant value of `e`, or None when it is not constant."""
    # by exact class: the checker builds the IR's own classes, and this runs for every operand
    cls = e.__class__
    if cls is ir.Literal:
        return e.value  # type: ignore[attr-defined]
    if cls is ir.Construct and e.type.__class__ in (Vector, Matrix):
        if _exact_parts(e):  # (every default and folded constant goes through here)
            return tuple(a.value if isinstance(a, ir.Literal) else value_of(a) for a in e.args)
        parts = [value_of(a) for a in e.args]
        if any(p is None for p in parts):
            return None
        return _construct(e.type, parts, [a.type for a in e.args])
    return None


def _exact_parts(e: ir.Construct) -> bool:
    """One argument per component (per column for a matrix), each already of that component's
    (column's) exact type: the value is the arguments' values as they are (literals hold values
    rounded to float32 / wrapped to 32 bits already), with nothing to convert or flatten."""
    t, args = e.type, e.args
    if len(args) != t.size:
        return False
    if isinstance(t, Vector):
        return all(isinstance(a, ir.Literal) and isinstance(a.type, Scalar) and a.type.kind is t.kind for a in args)
    col = t.column  # (a new Vector each time it's read)
    return all(isinstance(a, ir.Construct) and a.type == col and _exact_parts(a) for a in args)


def is_const(e: ir.Expr) -> bool:
    cls = e.__class__
    if cls is ir.Literal:
        return True
    if cls is ir.Construct and e.type.__class__ in (Vector, Matrix):
        for a in e.args:  # (a loop, not all() over a generator: most constructs are not constant)
            if not is_const(a):
                return False
        return True
    return False


def _flat(v) -> list:
    if isinstance(v, tuple):
        return [x for part in v for x in _flat(part)]
    return [v]


def _construct(t: Type, parts: list, types: list[Type]):
    if isinstance(t, Vector):
        if len(parts) == 1 and not isinstance(parts[0], tuple):
            return tuple([_norm(parts[0], t.kind)] * t.size)
        return tuple(_norm(x, t.kind) for x in _flat(tuple(parts)))
    assert isinstance(t, Matrix)
    n = t.size
    if len(parts) == 1 and not isinstance(parts[0], tuple):
        d = f32(float(parts[0]))
        return tuple(tuple(d if r == c else 0.0 for r in range(n)) for c in range(n))
    if len(parts) == 1 and isinstance(types[0], Matrix):
        src = parts[0]
        k = len(src)
        return tuple(tuple(src[c][r] if c < k and r < k else (1.0 if r == c else 0.0) for r in range(n))
                     for c in range(n))
    flat = [f32(float(x)) for x in _flat(tuple(parts))]
    return tuple(tuple(flat[c * n:(c + 1) * n]) for c in range(n))


def to_ir(v, t: Type, span: Span) -> ir.Expr:
    """Literal / Construct nodes for value `v` of type `t`."""
    if isinstance(t, Scalar):
        if t.kind is Kind.FLOAT:
            f = f32(float(v))
            if not math.isfinite(f):
                raise FoldError("the constant expression overflows or is not a number")
            return ir.Literal(f, t, span)
        return ir.Literal(_norm(v, t.kind), t, span)
    if isinstance(t, Vector):
        s = t.scalar
        return ir.Construct(t, tuple([to_ir(v[i], s, span) for i in range(t.size)]), span)
    assert isinstance(t, Matrix)
    col = t.column
    return ir.Construct(t, tuple([to_ir(v[c], col, span) for c in range(t.size)]), span)


def splat(v, t: Type):
    """A scalar constant as a vector of type `t` (or itself for a scalar type)."""
    if isinstance(t, Vector) and not isinstance(v, tuple):
        return tuple([v] * t.size)
    return v


# ---- component-wise machinery ----------------------------------------------------------------


def _zip(fn, *vals):
    """Apply `fn` component by component; scalars broadcast against vectors."""
    n = max((len(v) for v in vals if isinstance(v, tuple)), default=0)
    if n == 0:
        return fn(*vals)
    cols = [v if isinstance(v, tuple) else (v,) * n for v in vals]
    return tuple(fn(*xs) for xs in zip(*cols, strict=True))


def _zip_matrix(fn, a, b):
    if isinstance(a, tuple) and a and isinstance(a[0], tuple):
        return tuple(_zip(fn, ca, cb if isinstance(b, tuple) else b) for ca, cb in
                     zip(a, b if isinstance(b, tuple) else (b,) * len(a), strict=True))
    return tuple(_zip(fn, a, cb) for cb in b)


def _is_matrix_value(v) -> bool:
    return isinstance(v, tuple) and bool(v) and isinstance(v[0], tuple)


def _floor_div(a, b, kind: Kind):
    if kind is Kind.FLOAT:
        if b == 0:
            raise FoldError("division by zero in a constant expression")
        return f32(math.floor(a / b))
    if b == 0:
        raise FoldError("integer division by zero in a constant expression")
    return wrap_int(a // b, kind)


def _floor_mod(a, b, kind: Kind):
    if kind is Kind.FLOAT:
        if b == 0:
            raise FoldError("modulo by zero in a constant expression")
        return f32(a - b * math.floor(a / b))
    if b == 0:
        raise FoldError("integer modulo by zero in a constant expression")
    return wrap_int(a % b, kind)


def _div(a, b, kind: Kind):
    if b == 0:
        raise FoldError("division by zero in a constant expression")
    return f32(a / b)


def _pow(a, b, kind: Kind):
    if a < 0:
        raise FoldError("`**` of a negative base is undefined on GPUs")
    try:
        return f32(a ** b)
    except (OverflowError, ZeroDivisionError):
        raise FoldError("the constant power overflows or divides by zero") from None


def _matmul(a, b, ta: Type, tb: Type):
    # a matrix value is a tuple of columns: M[r][c] (math) = value[c][r]
    if isinstance(ta, Matrix) and isinstance(tb, Matrix):
        n = ta.size
        return tuple(tuple(f32(sum(a[k][r] * b[c][k] for k in range(n))) for r in range(n)) for c in range(n))
    if isinstance(ta, Matrix):
        n = ta.size
        return tuple(f32(sum(a[k][r] * b[k] for k in range(n))) for r in range(n))
    n = tb.size  # type: ignore[attr-defined]
    return tuple(f32(sum(a[k] * b[c][k] for k in range(n))) for c in range(n))


_ARITH = {
    ir.BinaryOp.ADD: lambda a, b, k: a + b,
    ir.BinaryOp.SUB: lambda a, b, k: a - b,
    ir.BinaryOp.MUL: lambda a, b, k: a * b,
    ir.BinaryOp.DIV: _div,
    ir.BinaryOp.FLOOR_DIV: _floor_div,
    ir.BinaryOp.FLOOR_MOD: _floor_mod,
    ir.BinaryOp.POW: _pow,
    ir.BinaryOp.BIT_AND: lambda a, b, k: a & b,
    ir.BinaryOp.BIT_OR: lambda a, b, k: a | b,
    ir.BinaryOp.BIT_XOR: lambda a, b, k: a ^ b,
    ir.BinaryOp.SHL: lambda a, b, k: a << (b & 31),
    ir.BinaryOp.SHR: lambda a, b, k: (a >> (b & 31)),
}
_COMPARE = {
    ir.BinaryOp.LT: lambda a, b: a < b,
    ir.BinaryOp.LE: lambda a, b: a <= b,
    ir.BinaryOp.GT: lambda a, b: a > b,
    ir.BinaryOp.GE: lambda a, b: a >= b,
}


def fold_binary(e: ir.Binary) -> ir.Expr:
    a = value_of(e.left)
    if a is None:  # (the usual case: the right operand's value isn't needed)
        return e
    b = value_of(e.right)
    if b is None:
        return e
    op = e.op
    O = ir.BinaryOp
    if op in (O.AND, O.OR):
        r = (a and b) if op is O.AND else (a or b)
    elif op in _COMPARE:
        r = _COMPARE[op](a, b)
    elif op is O.EQ:
        r = a == b
    elif op is O.NE:
        r = a != b
    elif op is O.MATMUL:
        r = _matmul(a, b, e.left.type, e.right.type)
    else:
        kind = _kind(e.type)
        fn = _ARITH[op]

        def comp(x, y):
            return _norm(fn(x, y, kind), kind)

        if _is_matrix_value(a) or _is_matrix_value(b):
            r = _zip_matrix(comp, a, b)
        else:
            r = _zip(comp, a, b)
    return to_ir(r, e.type, e.span)


def fold_unary(e: ir.Unary) -> ir.Expr:
    a = value_of(e.operand)
    if a is None:
        return e
    kind = _kind(e.type)
    if e.op is ir.UnaryOp.NOT:
        return to_ir(not a, e.type, e.span)
    neg = e.op is ir.UnaryOp.NEG

    def fn(x):
        return _norm(-x if neg else ~x, kind)

    r = tuple(_zip(fn, c) for c in a) if _is_matrix_value(a) else _zip(fn, a)
    return to_ir(r, e.type, e.span)


def _convert(x, src: Kind, dst: Kind):
    if dst is Kind.BOOL:
        return x != 0
    if dst is Kind.FLOAT:
        return f32(float(x))
    if src is Kind.FLOAT:
        t = math.trunc(x)
        lo, hi = (0, 0xFFFFFFFF) if dst is Kind.UINT else (-(1 << 31), (1 << 31) - 1)
        if not lo <= t <= hi:
            raise FoldError(f"the constant {x} does not fit in a {dst.value}")
        return t
    return wrap_int(int(x), dst)


def fold_convert(e: ir.Convert) -> ir.Expr:
    a = value_of(e.operand)
    if a is None:
        return e
    src, dst = _kind(e.operand.type), _kind(e.type)
    return to_ir(_zip(lambda x: _convert(x, src, dst), a), e.type, e.span)


def fold_swizzle(e: ir.Swizzle) -> ir.Expr:
    a = value_of(e.base)
    if a is None:
        return e
    comps = e.components
    if not isinstance(a, tuple):
        a = (a,)
    r = tuple(a[i] for i in comps) if len(comps) > 1 else a[comps[0]]
    return to_ir(r, e.type, e.span)


def fold_index(e: ir.Index) -> ir.Expr:
    a = value_of(e.base)
    if a is None:
        return e
    i = value_of(e.index)
    if i is None:
        return e
    return to_ir(a[int(i)], e.type, e.span)


def fold_select(e: ir.Select) -> ir.Expr:
    c = value_of(e.cond)
    if c is None:
        return e
    return e.if_true if c else e.if_false


def _sign(x):
    return (x > 0) - (x < 0)


def _smoothstep(e0, e1, x):
    t = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def _round_even(x):
    return float(round(x))  # Python's round is half to even


_COMPONENTWISE = {
    "abs": abs, "sign": _sign, "floor": math.floor, "ceil": math.ceil, "fract": lambda x: x - math.floor(x),
    "round": _round_even, "trunc": math.trunc, "mod": lambda x, y: x - y * math.floor(x / y),
    "min": min, "max": max, "clamp": lambda x, lo, hi: min(max(x, lo), hi),
    "saturate": lambda x: min(max(x, 0.0), 1.0), "mix": lambda x, y, a: x * (1 - a) + y * a,
    "step": lambda e, x: 0.0 if x < e else 1.0, "smoothstep": _smoothstep, "sqrt": math.sqrt,
    "inversesqrt": lambda x: 1 / math.sqrt(x), "pow": lambda x, y: x ** y, "exp": math.exp,
    "exp2": lambda x: 2.0 ** x, "log": math.log, "log2": math.log2, "sin": math.sin, "cos": math.cos,
    "tan": math.tan, "asin": math.asin, "acos": math.acos, "atan": math.atan, "atan2": math.atan2,
    "radians": math.radians, "degrees": math.degrees,
}

# Domains outside which a target's result is undefined: folding refuses rather than guess.
_DOMAIN = {
    "sqrt": lambda x: x >= 0, "inversesqrt": lambda x: x > 0, "log": lambda x: x > 0, "log2": lambda x: x > 0,
    "pow": lambda x, y: x >= 0 and not (x == 0 and y <= 0), "asin": lambda x: abs(x) <= 1,
    "acos": lambda x: abs(x) <= 1, "clamp": lambda x, lo, hi: lo <= hi, "smoothstep": lambda a, b, x: a < b,
    "mod": lambda x, y: y != 0, "atan2": lambda y, x: x != 0 or y != 0,
}


def _dot(a, b):
    return f32(sum(x * y for x, y in zip(a, b, strict=True)))


def fold_builtin(e: ir.BuiltinCall) -> ir.Expr:
    vals = []
    for a in e.args:  # (a texture has no value either)
        v = value_of(a)
        if v is None:
            return e  # the usual case: stop at the first argument that isn't constant
        vals.append(v)
    name = e.name
    try:
        if name in _COMPONENTWISE:
            dom = _DOMAIN.get(name)
            if dom is not None and not all(_flat(_zip(lambda *xs: dom(*xs), *vals))):
                raise FoldError(f"`{name}` of these constants is outside its domain (undefined on GPUs)")
            kind = _kind(e.type)
            r = _zip(lambda *xs: _norm(_COMPONENTWISE[name](*xs), kind), *vals)
        elif name == "dot":
            r = _dot(vals[0], vals[1])
        elif name == "length":
            v = vals[0]
            r = f32(math.sqrt(_dot(v, v) if isinstance(v, tuple) else v * v))
        elif name == "distance":
            d = _zip(lambda x, y: x - y, vals[0], vals[1])
            r = f32(math.sqrt(_dot(d, d) if isinstance(d, tuple) else d * d))
        elif name == "normalize":
            v = vals[0]
            n = math.sqrt(_dot(v, v)) if isinstance(v, tuple) else abs(v)
            if n == 0:
                raise FoldError("`normalize` of a zero vector is undefined")
            r = _zip(lambda x: f32(x / n), v)
        elif name == "cross":
            a, b = vals
            r = (f32(a[1] * b[2] - a[2] * b[1]), f32(a[2] * b[0] - a[0] * b[2]), f32(a[0] * b[1] - a[1] * b[0]))
        elif name in ("any", "all"):
            r = (any if name == "any" else all)(vals[0])
        elif name == "transpose":
            m = vals[0]
            r = tuple(tuple(m[c][r_] for c in range(len(m))) for r_ in range(len(m)))
        else:
            return e
    except (ValueError, OverflowError, ZeroDivisionError):
        raise FoldError(f"`{name}` of these constants is outside its domain (undefined on GPUs)") from None
    return to_ir(r, e.type, e.span)


_FOLDERS: dict[type, Callable[[Any], ir.Expr]] = {
    ir.Binary: fold_binary, ir.Unary: fold_unary, ir.Convert: fold_convert, ir.Swizzle: fold_swizzle,
    ir.Index: fold_index, ir.Select: fold_select, ir.BuiltinCall: fold_builtin,
}


def fold(e: ir.Expr) -> ir.Expr:
    """`e` with its top node folded when all its operands are constants."""
    f = _FOLDERS.get(e.__class__)  # one look-up, not an isinstance per kind of node
    return f(e) if f is not None else e


def zeros(t: Type):
    """The zero value of a scalar, vector or matrix type."""
    if isinstance(t, Scalar):
        return _norm(0, t.kind)
    if isinstance(t, Vector):
        return tuple([_norm(0, t.kind)] * t.size)
    assert isinstance(t, Matrix)
    return tuple(tuple([0.0] * t.size) for _ in range(t.size))


def python_value(e: ir.Expr):
    """A constant as plain Python data (for manifests): number, bool or nested tuples."""
    return value_of(e)


__all__ = ["fold", "value_of", "to_ir", "is_const", "FoldError", "python_value", "splat", "zeros", "BOOL"]
