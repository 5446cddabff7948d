"""Inlining (an IR pass): a call, inside a loop, of a helper with one `return` (its last
statement) and at most `INLINE_MAX` statements becomes the helper's body.

Parameters become locals (or the argument itself, where it is a plain value or read once
outside a loop), the helper's locals keep their names unless taken (then `scanline_total` ...),
and the result is a local `<helper>_result`. The values are the same: a call evaluated its
arguments once and the body on them, for the caller's lanes, and so does the inlined body.
Inlining also lets a uniformity analysis see uniform arguments (a helper's parameters count as
per-lane). The NumPy backend runs it (through `shaderkit.ir.passes.optimise`) before hoisting.
"""

from __future__ import annotations

from typing import Any

from shaderkit.ir import nodes as ir
from shaderkit.ir.passes.rewrite import (
    fresh,
    is_plain,
    locals_in,
    locals_in_body,
    map_expr,
    names_of,
    rename_stmts,
    written,
)
from shaderkit.ir.walk import body_expressions, statements

__all__ = ["INLINE_MAX", "inline_loops"]

INLINE_MAX = 32  # statements (nested ones included) of a helper inlined into a loop


def inline_loops(program: ir.Program) -> ir.Program:
    """`program` with small helpers called in loops inlined into their callers (new statement
    lists; the expression nodes are shared, they are immutable)."""
    functions: dict[str, ir.Function] = {}
    out_functions: list[ir.Function] = []
    for f in program.functions:  # callees before callers: callees are inlined already
        body = _Inliner(functions, names_of(f.body, [p.name for p in f.params])).body(f.body)
        functions[f.name] = ir.Function(f.name, f.params, f.return_type, body, f.span, f.source_name)
        out_functions.append(functions[f.name])
    entries = []
    for e in program.entry_points:
        params = [e.input.name] if e.input is not None else []
        body = _Inliner(functions, names_of(e.body, params)).body(e.body)
        entries.append(
            ir.EntryPoint(
                e.name, e.stage, e.input, e.return_type, body, e.uniforms, e.textures, e.functions,
                e.workgroup_size, e.span,
            )
        )  # fmt: skip
    return ir.Program(
        program.effect, program.path, program.options, program.structs, program.uniforms, program.textures,
        out_functions, entries, program.render_state, program.sources,
    )  # fmt: skip


def _inlinable(f: ir.Function) -> bool:
    body = f.body
    if not body or not isinstance(body[-1], ir.Return) or body[-1].value is None:
        return False
    stmts = list(statements(body))
    if len(stmts) > INLINE_MAX:
        return False
    returns = [s for s in stmts if isinstance(s, (ir.Return, ir.Discard))]
    return len(returns) == 1

class _Inliner:
    def __init__(self, functions: dict[str, ir.Function], names: set[str]) -> None:
        self.functions = functions
        self.names = names

    def body(self, stmts: list[ir.Stmt], in_loop: bool = False) -> list[ir.Stmt]:
        out: list[ir.Stmt] = []
        for s in stmts:
            match s:
                case ir.Declare() if s.value is not None and in_loop:
                    pre, v = self.extract(s.value)
                    out += pre + [ir.Declare(s.name, s.type, v, s.span)]
                case ir.Assign() if in_loop:
                    pre, v = self.extract(s.value)
                    out += pre + [ir.Assign(s.target, v, s.span)]
                case ir.Return() if s.value is not None and in_loop:
                    pre, v = self.extract(s.value)
                    out += pre + [ir.Return(v, s.span)]
                case ir.If():
                    pre, c = self.extract(s.cond) if in_loop else ([], s.cond)
                    out += pre + [ir.If(c, self.body(s.then, in_loop), self.body(s.orelse, in_loop), s.span)]
                case ir.ForRange():
                    out.append(ir.ForRange(s.var, s.start, s.stop, s.step, self.body(s.body, True), s.span))
                case ir.While():
                    out.append(ir.While(s.cond, self.body(s.body, True), s.span))
                case _:
                    out.append(s)
        return out

    def extract(self, e: Any) -> tuple[list[ir.Stmt], Any]:
        """Statements computing the inlinable calls in `e` (innermost first), and `e` reading
        their results."""
        pre: list[ir.Stmt] = []

        def visit(x: Any) -> Any:
            if isinstance(x, ir.Call):
                f = self.functions.get(x.function)
                if f is not None and _inlinable(f):
                    return self.inline(f, x, pre)
            return x

        return pre, map_expr(e, visit)

    def inline(self, f: ir.Function, call: ir.Call, pre: list[ir.Stmt]) -> ir.Local:
        helper = f.source_name or f.name
        params = {p.name for p in f.params}
        assigned = written(f.body)
        rename: dict[str, str] = {}
        for n in sorted(names_of(f.body, []) - params):
            rename[n] = fresh(self.names, n, f"{helper}_{n}")
        subst: dict[str, Any] = {}
        for p, a in zip(f.params, call.args, strict=True):
            reads = [x for x in body_expressions(f.body) if isinstance(x, ir.Local) and x.name == p.name]
            once_straight = len(reads) == 1 and not _read_in_loop(f.body, p.name)
            if p.name not in assigned and (is_plain(a) or once_straight or not reads):
                subst[p.name] = a
            else:
                rename[p.name] = fresh(self.names, p.name, f"{helper}_{p.name}")
                pre.append(ir.Declare(rename[p.name], p.type, a, p.span))

        def local(x: Any) -> Any:
            if isinstance(x, ir.Local):
                if x.name in subst:
                    return subst[x.name]
                if x.name in rename:
                    return ir.Local(rename[x.name], x.type, x.span)
            return x

        body = rename_stmts(f.body, local, rename)
        ret = body.pop()
        assert isinstance(ret, ir.Return) and ret.value is not None
        result = fresh(self.names, f"{helper}_result")
        pre += body
        pre.append(ir.Declare(result, f.return_type, ret.value, ret.span))
        return ir.Local(result, f.return_type, call.span)

def _read_in_loop(body: list[ir.Stmt], name: str) -> bool:
    for s in statements(body):
        if isinstance(s, (ir.ForRange, ir.While)):
            if name in locals_in_body(s.body):
                return True
            if isinstance(s, ir.While) and name in locals_in(s.cond):
                return True
    return False
