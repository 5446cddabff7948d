"""Python's function-wide scoping: where each local is declared (`Scan`), and a local's state."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

from shaderkit.frontend import ast
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Type


@dataclass
class Var:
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


class Scan:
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


def common_prefix(paths: list[tuple]) -> tuple:
    first = paths[0]
    n = len(first)
    for p in paths[1:]:
        n = min(n, len(p))
        for k in range(n):
            if p[k] != first[k]:
                n = k
                break
    return first[:n]
