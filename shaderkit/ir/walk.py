"""Walking the IR: every expression of a body, children before nothing else needs them."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TypeVar

from shaderkit.ir import nodes as ir

_F = TypeVar("_F", bound=Callable)

# A dict from node class to its children, not a `match`: a leaf went through every case (ten
# isinstance checks), and every backend and the checker walk every expression. A class not in
# the table (a leaf, or a backend's subclass of a node) is looked up along its bases once.
_CHILDREN: dict[type, Callable[[ir.Expr], tuple[ir.Expr, ...]]] = {
    ir.FieldAccess: lambda e: (e.base,),
    ir.Swizzle: lambda e: (e.base,),
    ir.Index: lambda e: (e.base, e.index),
    ir.Unary: lambda e: (e.operand,),
    ir.Binary: lambda e: (e.left, e.right),
    ir.Select: lambda e: (e.cond, e.if_true, e.if_false),
    ir.Call: lambda e: e.args,
    ir.BuiltinCall: lambda e: e.args,
    ir.Construct: lambda e: e.args,
    ir.Convert: lambda e: (e.operand,),
}


def _none(_: object) -> tuple:
    return ()


def by_class(table: dict[type, _F], cls: type, default: _F | None = None) -> _F:
    """`table`'s entry for `cls`, else for its nearest base, else `default` (TypeError without
    one), kept in `table` for `cls`: the slow path of the per-class dispatch tables of the
    walkers and writers (`table.get(x.__class__) or by_class(table, x.__class__)`)."""
    f = next((table[b] for b in cls.__mro__ if b in table), default)
    if f is None:
        raise TypeError(f"not an IR node this table knows: {cls.__name__}")
    table[cls] = f
    return f


def children(e: ir.Expr) -> tuple[ir.Expr, ...]:
    return (_CHILDREN.get(e.__class__) or by_class(_CHILDREN, e.__class__, _none))(e)


def expressions(e: ir.Expr) -> Iterator[ir.Expr]:
    """`e` and everything under it, in source order (pre-order, left to right)."""
    stack = [e]
    pop, push, table = stack.pop, stack.extend, _CHILDREN
    while stack:
        x = pop()
        yield x
        kids = (table.get(x.__class__) or by_class(table, x.__class__, _none))(x)
        if kids:  # (most nodes are leaves)
            push(reversed(kids))


def statements(body: list[ir.Stmt]) -> Iterator[ir.Stmt]:
    """Every statement of `body`, nested ones included."""
    stack = list(reversed(body))
    while stack:
        s = stack.pop()
        yield s
        if isinstance(s, ir.If):
            stack.extend(reversed(s.orelse))
            stack.extend(reversed(s.then))
        elif isinstance(s, (ir.While, ir.ForRange)):
            stack.extend(reversed(s.body))


_STATEMENT_EXPRESSIONS: dict[type, Callable[[ir.Stmt], tuple[ir.Expr, ...]]] = {
    ir.Declare: lambda s: (s.value,) if s.value is not None else (),
    ir.Assign: lambda s: (s.target, s.value),
    ir.If: lambda s: (s.cond,),
    ir.While: lambda s: (s.cond,),
    ir.ForRange: lambda s: (s.start, s.stop),
    ir.Return: lambda s: (s.value,) if s.value is not None else (),
}


def statement_expressions(s: ir.Stmt) -> tuple[ir.Expr, ...]:
    return (_STATEMENT_EXPRESSIONS.get(s.__class__) or by_class(_STATEMENT_EXPRESSIONS, s.__class__, _none))(s)


def body_expressions(body: list[ir.Stmt]) -> Iterator[ir.Expr]:
    for s in statements(body):
        for root in statement_expressions(s):
            yield from expressions(root)


def resources(body: list[ir.Stmt]) -> tuple[list[str], list[str], list[str]]:
    """(uniform blocks, textures, helper functions) a body reads directly, in first-use order."""
    blocks: list[str] = []
    textures: list[str] = []
    calls: list[str] = []
    for e in body_expressions(body):
        if isinstance(e, ir.UniformRef) and e.block not in blocks:
            blocks.append(e.block)
        elif isinstance(e, ir.TextureRef) and e.name not in textures:
            textures.append(e.name)
        elif isinstance(e, ir.Call) and e.function not in calls:
            calls.append(e.function)
    return blocks, textures, calls
