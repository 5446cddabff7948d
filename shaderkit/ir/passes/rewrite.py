"""Small rewriting helpers the IR passes share: names a body uses, fresh names, and rebuilding
expressions and statement lists (the IR is never changed in place: a pass builds new nodes)."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

from shaderkit.ir import nodes as ir
from shaderkit.ir.walk import body_expressions, expressions, statements

__all__ = [
    "assigned",
    "fresh",
    "is_plain",
    "locals_in",
    "locals_in_body",
    "map_expr",
    "names_of",
    "rebuild_children",
    "rename_stmts",
    "target_name",
    "written",
]

def names_of(body: list[ir.Stmt], params: list[str]) -> set[str]:
    names = set(params)
    for s in statements(body):
        if isinstance(s, ir.Declare):
            names.add(s.name)
        elif isinstance(s, ir.ForRange):
            names.add(s.var)
    return names

def fresh(names: set[str], *wants: str) -> str:
    for w in wants:
        if w not in names:
            names.add(w)
            return w
    base = wants[-1]
    for i in itertools.count(2):
        if f"{base}_{i}" not in names:
            names.add(f"{base}_{i}")
            return f"{base}_{i}"
    raise AssertionError  # pragma: no cover

def map_expr(e: Any, f: Callable[[Any], Any]) -> Any:
    """`e` rebuilt bottom-up with `f` applied to every node (children first)."""
    return f(rebuild_children(e, lambda c: map_expr(c, f)))

def locals_in(e: Any) -> set[str]:
    return {x.name for x in expressions(e) if isinstance(x, ir.Local)}

def locals_in_body(body: list[ir.Stmt]) -> set[str]:
    return {x.name for x in body_expressions(body) if isinstance(x, ir.Local)}

def is_plain(e: Any) -> bool:
    """A value that costs nothing to repeat: a name, literal, or field / constant swizzle of one."""
    while isinstance(e, (ir.FieldAccess, ir.Swizzle)) or (isinstance(e, ir.Index) and isinstance(e.index, ir.Literal)):
        e = e.base
    return isinstance(e, (ir.Local, ir.Literal, ir.UniformRef, ir.StageInput))

def written(body: list[ir.Stmt]) -> set[str]:
    """Locals a block declares or assigns (loop variables included)."""
    out: set[str] = set()
    for s in statements(body):
        if isinstance(s, ir.Declare):
            out.add(s.name)
        elif isinstance(s, ir.Assign):
            t: Any = s.target
            while not isinstance(t, ir.Local):
                t = t.base
            out.add(t.name)
        elif isinstance(s, ir.ForRange):
            out.add(s.var)
    return out

def target_name(t: Any) -> str:
    while not isinstance(t, ir.Local):
        t = t.base
    return t.name

def assigned(body: list[ir.Stmt]) -> set[str]:
    return {target_name(s.target) for s in statements(body) if isinstance(s, ir.Assign)}

def rename_stmts(body: list[ir.Stmt], f: Callable[[Any], Any], names: dict[str, str]) -> list[ir.Stmt]:
    """A copy of `body` with expressions mapped by `f` and declared names renamed by `names`."""
    out: list[ir.Stmt] = []
    for s in body:
        match s:
            case ir.Declare():
                v = map_expr(s.value, f) if s.value is not None else None
                out.append(ir.Declare(names.get(s.name, s.name), s.type, v, s.span))
            case ir.Assign():
                out.append(ir.Assign(map_expr(s.target, f), map_expr(s.value, f), s.span))
            case ir.If():
                out.append(ir.If(map_expr(s.cond, f), rename_stmts(s.then, f, names),
                                 rename_stmts(s.orelse, f, names), s.span))  # fmt: skip
            case ir.ForRange():
                out.append(ir.ForRange(names.get(s.var, s.var), map_expr(s.start, f), map_expr(s.stop, f), s.step,
                                       rename_stmts(s.body, f, names), s.span))  # fmt: skip
            case ir.While():
                out.append(ir.While(map_expr(s.cond, f), rename_stmts(s.body, f, names), s.span))
            case ir.Return():
                out.append(ir.Return(map_expr(s.value, f) if s.value is not None else None, s.span))
            case _:
                out.append(s)
    return out

def rebuild_children(x: Any, f: Callable[[Any], Any]) -> Any:
    """`x` with `f` applied to each direct child (not recursively)."""
    match x:
        case ir.FieldAccess():
            return ir.FieldAccess(f(x.base), x.field, x.type, x.span)
        case ir.Swizzle():
            return ir.Swizzle(f(x.base), x.components, x.type, x.span)
        case ir.Index():
            return ir.Index(f(x.base), f(x.index), x.type, x.span)
        case ir.Unary():
            return ir.Unary(x.op, f(x.operand), x.type, x.span)
        case ir.Binary():
            return ir.Binary(x.op, f(x.left), f(x.right), x.type, x.span)
        case ir.Select():
            return ir.Select(f(x.cond), f(x.if_true), f(x.if_false), x.type, x.span)
        case ir.Call():
            return ir.Call(x.function, tuple(f(a) for a in x.args), x.type, x.span)
        case ir.BuiltinCall():
            return ir.BuiltinCall(x.name, tuple(f(a) for a in x.args), x.type, x.span)
        case ir.Construct():
            return ir.Construct(x.type, tuple(f(a) for a in x.args), x.span)
        case ir.Convert():
            return ir.Convert(f(x.operand), x.type, x.span)
    return x
