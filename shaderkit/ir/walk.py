"""Walking the IR: every expression of a body, children before nothing else needs them."""

from __future__ import annotations

from collections.abc import Iterator

from shaderkit.ir import nodes as ir


def children(e: ir.Expr) -> tuple[ir.Expr, ...]:
    match e:
        case ir.FieldAccess() | ir.Swizzle():
            return (e.base,)
        case ir.Index():
            return (e.base, e.index)
        case ir.Unary():
            return (e.operand,)
        case ir.Binary():
            return (e.left, e.right)
        case ir.Select():
            return (e.cond, e.if_true, e.if_false)
        case ir.Call() | ir.BuiltinCall() | ir.Construct():
            return e.args
        case ir.Convert():
            return (e.operand,)
    return ()


def expressions(e: ir.Expr) -> Iterator[ir.Expr]:
    """`e` and everything under it, in source order (pre-order, left to right)."""
    stack = [e]
    while stack:
        x = stack.pop()
        yield x
        stack.extend(reversed(children(x)))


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


def statement_expressions(s: ir.Stmt) -> tuple[ir.Expr, ...]:
    match s:
        case ir.Declare():
            return (s.value,) if s.value is not None else ()
        case ir.Assign():
            return (s.target, s.value)
        case ir.If():
            return (s.cond,)
        case ir.While():
            return (s.cond,)
        case ir.ForRange():
            return (s.start, s.stop)
        case ir.Return():
            return (s.value,) if s.value is not None else ()
    return ()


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
