"""Constant folding over IR expressions, in the GPU's arithmetic (float32, wrapping int32/uint32).

`value_of(expr)` gives a NumPy value for an expression built only from literals (shape `()`
for scalars, `(n,)` for vectors, `(n, n)` for matrices stored column by column), or None.
`to_ir(value, type)` turns a value back into `Literal`/`Construct` nodes. The checker calls
`fold(expr)` on every node it builds, so constants and options disappear before any backend.
"""

from __future__ import annotations

import math

import numpy as np

from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import BOOL, Kind, Matrix, Scalar, Type, Vector

_DTYPES = {Kind.FLOAT: np.float32, Kind.INT: np.int32, Kind.UINT: np.uint32, Kind.BOOL: np.bool_}


class FoldError(Exception):
    """A constant expression has no value (division by zero, a domain error)."""


def dtype_of(t: Type):
    if isinstance(t, Matrix):
        return np.float32
    return _DTYPES[t.kind]  # type: ignore[attr-defined]


def value_of(e: ir.Expr):
    """The constant value of `e`, or None when it is not constant."""
    if isinstance(e, ir.Literal):
        return np.array(e.value, dtype=dtype_of(e.type))
    if isinstance(e, ir.Construct) and isinstance(e.type, (Vector, Matrix)):
        parts = [value_of(a) for a in e.args]
        if any(p is None for p in parts):
            return None
        return _construct(e.type, parts)
    return None


def is_const(e: ir.Expr) -> bool:
    if isinstance(e, ir.Literal):
        return True
    if isinstance(e, ir.Construct) and isinstance(e.type, (Vector, Matrix)):
        return all(is_const(a) for a in e.args)
    return False


def _construct(t: Type, parts: list[np.ndarray]) -> np.ndarray:
    dt = dtype_of(t)
    if isinstance(t, Vector):
        if len(parts) == 1 and parts[0].ndim == 0:
            return np.full(t.size, parts[0], dtype=dt)
        return np.concatenate([np.atleast_1d(p).astype(dt) for p in parts])
    assert isinstance(t, Matrix)
    n = t.size
    if len(parts) == 1 and parts[0].ndim == 0:
        return (np.eye(n, dtype=np.float32) * parts[0]).astype(np.float32)
    if len(parts) == 1 and parts[0].ndim == 2:
        src = parts[0]
        out = np.eye(n, dtype=np.float32)
        k = min(n, src.shape[0])
        out[:k, :k] = src[:k, :k]
        return out
    flat = np.concatenate([np.atleast_1d(p).astype(np.float32) for p in parts])
    return flat.reshape(n, n)


def _f32(x: float) -> float:
    return float(np.float32(x))


def to_ir(v: np.ndarray, t: Type, span: Span) -> ir.Expr:
    """Literal / Construct nodes for value `v` of type `t`."""
    if isinstance(t, Scalar):
        if t.kind is Kind.FLOAT:
            f = float(v)
            if not math.isfinite(f):
                raise FoldError("the constant expression overflows or is not a number")
            return ir.Literal(f, t, span)
        if t.kind is Kind.BOOL:
            return ir.Literal(bool(v), t, span)
        return ir.Literal(int(v), t, span)
    if isinstance(t, Vector):
        s = t.scalar
        return ir.Construct(t, tuple(to_ir(v[i], s, span) for i in range(t.size)), span)
    assert isinstance(t, Matrix)
    return ir.Construct(t, tuple(to_ir(v[c], t.column, span) for c in range(t.size)), span)


# ---------------------------------------------------------------------------------------------


def _floor_div(a, b, kind: Kind):
    if kind is Kind.FLOAT:
        return np.floor(a / b).astype(np.float32)
    if np.any(b == 0):
        raise FoldError("integer division by zero in a constant expression")
    return (a // b).astype(a.dtype)


def _floor_mod(a, b, kind: Kind):
    if kind is Kind.FLOAT:
        return (a - b * np.floor(a / b)).astype(np.float32)
    if np.any(b == 0):
        raise FoldError("integer modulo by zero in a constant expression")
    return (a % b).astype(a.dtype)


def _matmul(a, b, ta: Type, tb: Type):
    # matrices are stored column by column: value[c] is column c, so M (math) = value.T
    if isinstance(ta, Matrix) and isinstance(tb, Matrix):
        return (a.T @ b.T).T.astype(np.float32)
    if isinstance(ta, Matrix):
        return (a.T @ b).astype(np.float32)
    return (a @ b.T).astype(np.float32)


def fold_binary(e: ir.Binary) -> ir.Expr:
    a, b = value_of(e.left), value_of(e.right)
    if a is None or b is None:
        return e
    op, kind = e.op, _kind(e.left.type)
    O = ir.BinaryOp
    with np.errstate(all="ignore"):
        if op is O.ADD:
            r = a + b
        elif op is O.SUB:
            r = a - b
        elif op is O.MUL:
            r = a * b
        elif op is O.DIV:
            if np.any(b == 0):
                raise FoldError("division by zero in a constant expression")
            r = a / b
        elif op is O.FLOOR_DIV:
            if kind is Kind.FLOAT and np.any(b == 0):
                raise FoldError("division by zero in a constant expression")
            r = _floor_div(a, b, kind)
        elif op is O.FLOOR_MOD:
            if kind is Kind.FLOAT and np.any(b == 0):
                raise FoldError("modulo by zero in a constant expression")
            r = _floor_mod(a, b, kind)
        elif op is O.POW:
            if np.any(a < 0):
                raise FoldError("`**` of a negative base is undefined on GPUs")
            r = np.power(a, b)
        elif op is O.MATMUL:
            r = _matmul(a, b, e.left.type, e.right.type)
        elif op is O.BIT_AND:
            r = a & b
        elif op is O.BIT_OR:
            r = a | b
        elif op is O.BIT_XOR:
            r = a ^ b
        elif op is O.SHL:
            r = a << (b & 31)
        elif op is O.SHR:
            r = a >> (b & 31)
        elif op is O.LT:
            r = a < b
        elif op is O.LE:
            r = a <= b
        elif op is O.GT:
            r = a > b
        elif op is O.GE:
            r = a >= b
        elif op is O.EQ:
            r = np.all(a == b)
        elif op is O.NE:
            r = np.any(a != b)
        elif op is O.AND:
            r = a & b
        elif op is O.OR:
            r = a | b
        else:  # pragma: no cover
            return e
    r = np.asarray(r).astype(dtype_of(e.type))
    return to_ir(r, e.type, e.span)


def _kind(t: Type) -> Kind:
    return Kind.FLOAT if isinstance(t, Matrix) else t.kind  # type: ignore[attr-defined]


def fold_unary(e: ir.Unary) -> ir.Expr:
    a = value_of(e.operand)
    if a is None:
        return e
    with np.errstate(all="ignore"):
        if e.op is ir.UnaryOp.NEG:
            r = -a
        elif e.op is ir.UnaryOp.NOT:
            r = ~a
        else:
            r = ~a
    return to_ir(np.asarray(r).astype(dtype_of(e.type)), e.type, e.span)


def fold_convert(e: ir.Convert) -> ir.Expr:
    a = value_of(e.operand)
    if a is None:
        return e
    dt = dtype_of(e.type)
    with np.errstate(all="ignore"):
        if dt is np.bool_:
            r = a != 0
        elif a.dtype == np.float32 and dt in (np.int32, np.uint32):
            t = np.trunc(a)
            info = np.iinfo(dt)
            if np.any(t < info.min) or np.any(t > info.max):
                raise FoldError(f"the constant {a} does not fit in `{e.type}`")
            r = t.astype(dt)
        else:
            r = a.astype(dt)
    return to_ir(np.asarray(r), e.type, e.span)


def fold_swizzle(e: ir.Swizzle) -> ir.Expr:
    a = value_of(e.base)
    if a is None:
        return e
    return to_ir(a[list(e.components)] if len(e.components) > 1 else a[e.components[0]], e.type, e.span)


def fold_index(e: ir.Index) -> ir.Expr:
    a, i = value_of(e.base), value_of(e.index)
    if a is None or i is None:
        return e
    return to_ir(a[int(i)], e.type, e.span)


def fold_select(e: ir.Select) -> ir.Expr:
    c = value_of(e.cond)
    if c is None:
        return e
    return e.if_true if bool(c) else e.if_false


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0, 1)
    return t * t * (3 - 2 * t)


_MATH = {
    "abs": np.abs, "sign": np.sign, "floor": np.floor, "ceil": np.ceil,
    "fract": lambda x: x - np.floor(x), "round": np.rint, "trunc": np.trunc,
    "mod": lambda x, y: x - y * np.floor(x / y), "min": np.minimum, "max": np.maximum,
    "clamp": lambda x, lo, hi: np.minimum(np.maximum(x, lo), hi), "saturate": lambda x: np.clip(x, 0, 1),
    "mix": lambda x, y, a: x * (1 - a) + y * a, "step": lambda e, x: np.where(x < e, 0.0, 1.0),
    "smoothstep": _smoothstep, "sqrt": np.sqrt, "inversesqrt": lambda x: 1 / np.sqrt(x), "pow": np.power,
    "exp": np.exp, "exp2": np.exp2, "log": np.log, "log2": np.log2, "sin": np.sin, "cos": np.cos,
    "tan": np.tan, "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan, "atan2": np.arctan2,
    "radians": np.radians, "degrees": np.degrees,
    "length": lambda x: np.sqrt(np.sum(x * x)), "distance": lambda a, b: np.sqrt(np.sum((a - b) ** 2)),
    "dot": lambda a, b: np.sum(a * b), "cross": np.cross, "normalize": lambda x: x / np.sqrt(np.sum(x * x)),
}

# Domains outside which a target's result is undefined: folding refuses rather than guess.
_DOMAIN = {
    "sqrt": lambda x: np.all(x >= 0), "inversesqrt": lambda x: np.all(x > 0), "log": lambda x: np.all(x > 0),
    "log2": lambda x: np.all(x > 0), "pow": lambda x, y: np.all(x >= 0),
    "asin": lambda x: np.all(np.abs(x) <= 1), "acos": lambda x: np.all(np.abs(x) <= 1),
    "clamp": lambda x, lo, hi: np.all(lo <= hi), "smoothstep": lambda a, b, x: np.all(a < b),
    "normalize": lambda x: np.any(x != 0),
}


def fold_builtin(e: ir.BuiltinCall) -> ir.Expr:
    fn = _MATH.get(e.name)
    if fn is None:
        return e
    vals = [value_of(a) for a in e.args]
    if any(v is None for v in vals):
        return e
    dom = _DOMAIN.get(e.name)
    if dom is not None and not dom(*vals):
        raise FoldError(f"`{e.name}` of these constants is outside its domain (undefined on GPUs)")
    with np.errstate(all="ignore"):
        r = np.asarray(fn(*vals)).astype(dtype_of(e.type))
    return to_ir(r, e.type, e.span)


def fold(e: ir.Expr) -> ir.Expr:
    """`e` with its top node folded when all its operands are constants."""
    if isinstance(e, ir.Binary):
        return fold_binary(e)
    if isinstance(e, ir.Unary):
        return fold_unary(e)
    if isinstance(e, ir.Convert):
        return fold_convert(e)
    if isinstance(e, ir.Swizzle):
        return fold_swizzle(e)
    if isinstance(e, ir.Index):
        return fold_index(e)
    if isinstance(e, ir.Select):
        return fold_select(e)
    if isinstance(e, ir.BuiltinCall):
        return fold_builtin(e)
    return e


def python_value(e: ir.Expr):
    """A constant as plain Python data (for manifests): number, bool or nested tuples."""
    v = value_of(e)
    if v is None:
        return None
    if v.ndim == 0:
        return v.item()
    return tuple(np.asarray(v).tolist()) if v.ndim == 1 else tuple(tuple(c) for c in v.tolist())


__all__ = ["fold", "value_of", "to_ir", "is_const", "FoldError", "python_value", "BOOL"]
