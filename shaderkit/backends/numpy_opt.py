"""Loop-invariant code motion for the NumPy backend: inline small helpers called in loops, then
move what a loop iteration computes the same way every time out of the loop.

A NumPy module pays for every array operation at every loop iteration (there is no register
allocator or compiler below it to hoist anything), so this is worth much more here than on a
GPU; the GLSL and WGSL writers never see it.

The rule for a value to move (`_Hoister`), chosen so that it is computed from the same inputs
by the same float32 operations in the same order (so its bits are the same) and for the same
lanes, only fewer times:

- it leaves `for ... in range(...)` loops only, and only loops with no `break`, `continue`,
  `return` or `discard` anywhere in them: every lane that enters such a loop runs every
  iteration, so the running lanes (the mask) where the value is computed are the same before
  the loop as in it; nothing is moved out of an `if` (uniform or not) or out of a `while`;
- it is a declaration's whole value (`x = e`, `x` declared once, never assigned, only read
  after its declaration in the same block) or a subexpression of one statement's value, that
  depends only on values the loop does not write (and on values moved with it);
- one level further in: a value in the body of an inner `for` loop with constant bounds that
  depends on that inner loop's variable but not on the outer loop is computed once per inner
  iteration before the outer loop, into a table (`k_hoisted`) the inner loop then walks;
- the expression is made of operations that cannot raise and do not depend on where lanes are
  (arithmetic, conversions, constructors, swizzles, math built-ins): no helper calls (they may
  take the mask), no texture reads, no derivatives, no indexing by a computed index. Moving a
  value before a loop that runs no iteration computes it once for nothing, which is all it can
  cost (float errors are silent in a NumPy invocation, as on a GPU).

Inlining (`_Inliner`) replaces a call, inside a loop, of a helper with one `return` (its last
statement) and at most `_INLINE_MAX` statements by the helper's body: parameters become locals
(or the argument itself, where it is a plain value or read once outside a loop), the helper's
locals keep their names unless taken (then `scanline_total` ...), and the result is a local
`<helper>_result`. The values are the same: a call evaluated its arguments once and the body
on them, for the caller's lanes, and so does the inlined body. Inlining also lets the
backend's uniformity analysis see uniform arguments (a helper's parameters count as per-lane).

Texture coordinates built from separate components (`(vec2(col, row) + 0.5) / res`) are split
into their components (`vec2((col + 0.5) / res.x, (row + 0.5) / res.y)`, the same operation
per component), so that an x coordinate invariant in a loop can move even where y does not;
the backend then passes the two to the sampler separately (`sk.sample_lod(t, (u, v), ...)`),
which computes each axis' texel indices and weights once per coordinate array.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Scalar, Vector
from shaderkit.ir.walk import body_expressions, children, expressions, statements

__all__ = ["TabledFor", "Tabulate", "optimise"]

_INLINE_MAX = 32  # statements (nested ones included) of a helper inlined into a loop
_COORD_BUILTINS = frozenset({"sample_lod"})
# built-ins a value may contain and still move: pure, cannot raise, lane position does not matter
_NOT_HOISTABLE_BUILTINS = frozenset({
    "sample", "sample_lod", "texel_fetch", "texture_size", "dpdx", "dpdy", "fwidth",
})  # fmt: skip


@dataclass
class Tabulate(ir.ForRange):
    """`for var in range(...)` computing values an outer loop would otherwise recompute: the
    body is declarations only, and each iteration's values of `names` are kept in `table`."""

    table: str = ""
    names: list[str] = field(default_factory=list)


@dataclass
class TabledFor(ir.ForRange):
    """The inner loop whose declarations of `source.names` moved into `source`: each iteration
    binds them from its table (the same loop range) instead of computing them."""

    source: Tabulate | None = None


def optimise(program: ir.Program) -> ir.Program:
    """`program` with helpers inlined into loops and loop invariants moved out (new statement
    lists; the expression nodes are shared, they are immutable)."""
    functions: dict[str, ir.Function] = {}
    new_functions: list[ir.Function] = []
    for f in program.functions:  # callees before callers: callees are inlined already
        body = _Inliner(functions, _names_of(f.body, [p.name for p in f.params])).body(f.body)
        functions[f.name] = ir.Function(f.name, f.params, f.return_type, body, f.span, f.source_name)
        new_functions.append(functions[f.name])
    entries = []
    for e in program.entry_points:
        params = [e.input.name] if e.input is not None else []
        body = _Inliner(functions, _names_of(e.body, params)).body(e.body)
        entries.append((e, body, params))
    out_functions = []
    for f in new_functions:
        names = _names_of(f.body, [p.name for p in f.params])
        out_functions.append(
            ir.Function(f.name, f.params, f.return_type, _Hoister(names).body(f.body), f.span, f.source_name)
        )
    out_entries = []
    for e, body, params in entries:
        hoisted = _Hoister(_names_of(body, params)).body(body)
        out_entries.append(
            ir.EntryPoint(
                e.name, e.stage, e.input, e.return_type, hoisted, e.uniforms, e.textures, e.functions,
                e.workgroup_size, e.span,
            )
        )  # fmt: skip
    return ir.Program(
        program.effect, program.path, program.options, program.structs, program.uniforms, program.textures,
        out_functions, out_entries, program.render_state, program.sources,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Small IR helpers


def _names_of(body: list[ir.Stmt], params: list[str]) -> set[str]:
    names = set(params)
    for s in statements(body):
        if isinstance(s, ir.Declare):
            names.add(s.name)
        elif isinstance(s, ir.ForRange):
            names.add(s.var)
    return names


def _fresh(names: set[str], *wants: str) -> str:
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


def _map_expr(e: Any, f: Callable[[Any], Any]) -> Any:
    """`e` rebuilt bottom-up with `f` applied to every node (children first)."""
    return f(_rebuild_children(e, lambda c: _map_expr(c, f)))


def _locals_in(e: Any) -> set[str]:
    return {x.name for x in expressions(e) if isinstance(x, ir.Local)}


def _is_plain(e: Any) -> bool:
    """A value that costs nothing to repeat: a name, literal, or field / constant swizzle of one."""
    while isinstance(e, (ir.FieldAccess, ir.Swizzle)) or (isinstance(e, ir.Index) and isinstance(e.index, ir.Literal)):
        e = e.base
    return isinstance(e, (ir.Local, ir.Literal, ir.UniformRef, ir.StageInput))


def _written(body: list[ir.Stmt]) -> set[str]:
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


def _rename_stmts(body: list[ir.Stmt], f: Callable[[Any], Any], names: dict[str, str]) -> list[ir.Stmt]:
    """A copy of `body` with expressions mapped by `f` and declared names renamed by `names`."""
    out: list[ir.Stmt] = []
    for s in body:
        match s:
            case ir.Declare():
                v = _map_expr(s.value, f) if s.value is not None else None
                out.append(ir.Declare(names.get(s.name, s.name), s.type, v, s.span))
            case ir.Assign():
                out.append(ir.Assign(_map_expr(s.target, f), _map_expr(s.value, f), s.span))
            case ir.If():
                out.append(ir.If(_map_expr(s.cond, f), _rename_stmts(s.then, f, names),
                                 _rename_stmts(s.orelse, f, names), s.span))  # fmt: skip
            case ir.ForRange():
                out.append(ir.ForRange(names.get(s.var, s.var), _map_expr(s.start, f), _map_expr(s.stop, f), s.step,
                                       _rename_stmts(s.body, f, names), s.span))  # fmt: skip
            case ir.While():
                out.append(ir.While(_map_expr(s.cond, f), _rename_stmts(s.body, f, names), s.span))
            case ir.Return():
                out.append(ir.Return(_map_expr(s.value, f) if s.value is not None else None, s.span))
            case _:
                out.append(s)
    return out


# ---------------------------------------------------------------------------------------------
# Inlining


def _inlinable(f: ir.Function) -> bool:
    body = f.body
    if not body or not isinstance(body[-1], ir.Return) or body[-1].value is None:
        return False
    stmts = list(statements(body))
    if len(stmts) > _INLINE_MAX:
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

        return pre, _map_expr(e, visit)

    def inline(self, f: ir.Function, call: ir.Call, pre: list[ir.Stmt]) -> ir.Local:
        helper = f.source_name or f.name
        params = {p.name for p in f.params}
        assigned = _written(f.body)
        rename: dict[str, str] = {}
        for n in sorted(_names_of(f.body, []) - params):
            rename[n] = _fresh(self.names, n, f"{helper}_{n}")
        subst: dict[str, Any] = {}
        for p, a in zip(f.params, call.args, strict=True):
            reads = [x for x in body_expressions(f.body) if isinstance(x, ir.Local) and x.name == p.name]
            once_straight = len(reads) == 1 and not _read_in_loop(f.body, p.name)
            if p.name not in assigned and (_is_plain(a) or once_straight or not reads):
                subst[p.name] = a
            else:
                rename[p.name] = _fresh(self.names, p.name, f"{helper}_{p.name}")
                pre.append(ir.Declare(rename[p.name], p.type, a, p.span))

        def local(x: Any) -> Any:
            if isinstance(x, ir.Local):
                if x.name in subst:
                    return subst[x.name]
                if x.name in rename:
                    return ir.Local(rename[x.name], x.type, x.span)
            return x

        body = _rename_stmts(f.body, local, rename)
        ret = body.pop()
        assert isinstance(ret, ir.Return) and ret.value is not None
        result = _fresh(self.names, f"{helper}_result")
        pre += body
        pre.append(ir.Declare(result, f.return_type, ret.value, ret.span))
        return ir.Local(result, f.return_type, call.span)


def _locals_in_body(body: list[ir.Stmt]) -> set[str]:
    return {x.name for x in body_expressions(body) if isinstance(x, ir.Local)}


def _read_in_loop(body: list[ir.Stmt], name: str) -> bool:
    for s in statements(body):
        if isinstance(s, (ir.ForRange, ir.While)):
            if name in _locals_in_body(s.body):
                return True
            if isinstance(s, ir.While) and name in _locals_in(s.cond):
                return True
    return False


# ---------------------------------------------------------------------------------------------
# Texture coordinates by component


def _component(e: Any, i: int) -> Any | None:
    """Component i of vector `e` as a scalar expression, where that is free (None if not)."""
    if isinstance(e.type, Scalar):
        return e if _is_plain(e) else None
    if isinstance(e, ir.Construct) and isinstance(e.type, Vector):
        if len(e.args) == e.type.size and all(isinstance(a.type, Scalar) for a in e.args):
            return e.args[i]
        if len(e.args) == 1 and isinstance(e.args[0], ir.Literal):
            return e.args[0]
        return None
    if _is_plain(e) and isinstance(e.type, Vector):
        return ir.Swizzle(e, (i,), Scalar(e.type.kind), e.span)
    return None


def _split_coordinate(e: Any) -> Any:
    """`e` (a vec2) as `vec2(x, y)` where its component-wise operations allow (see the module
    docstring), else `e` unchanged."""
    if not isinstance(e.type, Vector):
        return e
    if isinstance(e, ir.Binary) and e.op in (ir.BinaryOp.ADD, ir.BinaryOp.SUB, ir.BinaryOp.MUL, ir.BinaryOp.DIV):
        left, right = _split_coordinate(e.left), _split_coordinate(e.right)
        split = [isinstance(x, ir.Construct) and isinstance(x.type, Vector) for x in (left, right)]
        if any(split):
            comps = []
            for i in range(e.type.size):
                a, b = _component(left, i), _component(right, i)
                if a is None or b is None:
                    return e
                comps.append(ir.Binary(e.op, a, b, Scalar(e.type.kind), e.span))
            return ir.Construct(e.type, tuple(comps), e.span)
    if isinstance(e, ir.Construct) and len(e.args) == e.type.size and all(isinstance(a.type, Scalar) for a in e.args):
        return e
    return e


def _split_coordinates(e: Any) -> Any:
    def visit(x: Any) -> Any:
        if isinstance(x, ir.BuiltinCall) and x.name in _COORD_BUILTINS and len(x.args) >= 2:
            uv = _split_coordinate(x.args[1])
            if uv is not x.args[1]:
                return ir.BuiltinCall(x.name, (x.args[0], uv, *x.args[2:]), x.type, x.span)
        return x

    return _map_expr(e, visit)


# ---------------------------------------------------------------------------------------------
# Loop-invariant code motion


def _hoistable(e: Any) -> bool:
    for x in expressions(e):
        if isinstance(x, ir.Call):
            return False
        if isinstance(x, ir.BuiltinCall) and x.name in _NOT_HOISTABLE_BUILTINS:
            return False
        if isinstance(x, ir.Index) and not isinstance(x.index, ir.Literal):
            return False
    return True


def _worth_hoisting(e: Any) -> bool:
    """Does `e` do work per lane (an operation on a local or a stage input)?"""
    if _is_plain(e) or isinstance(e, ir.Literal):
        return False
    return any(isinstance(x, (ir.Local, ir.StageInput)) for x in expressions(e))


def _exits(body: list[ir.Stmt]) -> bool:
    """A break / continue / return / discard anywhere in `body`."""
    return any(isinstance(s, (ir.Break, ir.Continue, ir.Return, ir.Discard)) for s in statements(body))


def _literal_range(s: ir.ForRange) -> bool:
    return isinstance(s.start, ir.Literal) and isinstance(s.stop, ir.Literal)


@dataclass
class _Found:
    """What leaves one loop: values before it, and one table per inner loop."""

    before: list[ir.Stmt] = field(default_factory=list)
    tables: dict[int, Tabulate] = field(default_factory=dict)  # id(inner loop) -> its table


class _Hoister:
    def __init__(self, names: set[str]) -> None:
        self.names = names

    def body(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        # counts of declarations of each name in the whole function (a moved one is declared once)
        self.decl_count: dict[str, int] = {}
        for s in statements(stmts):
            if isinstance(s, ir.Declare):
                self.decl_count[s.name] = self.decl_count.get(s.name, 0) + 1
        stmts = self.common(self.coordinates(stmts))
        self.reads: dict[str, int] = {}
        for x in body_expressions(stmts):
            if isinstance(x, ir.Local):
                self.reads[x.name] = self.reads.get(x.name, 0) + 1
        self.assigned = _assigned(stmts)
        return self.block(stmts)

    def coordinates(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        return _rename_stmts(stmts, lambda x: _split_coordinates(x) if isinstance(x, ir.BuiltinCall) else x, {})

    def common(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        """Each statement's repeated subexpressions (`dot(dpdx(t), dpdx(t))`) computed once,
        into a local just before it: the same operations on the same inputs at the same point
        (so for the same lanes), once instead of twice."""
        out: list[ir.Stmt] = []
        for s in stmts:
            match s:
                case ir.Declare() if s.value is not None:
                    out += self.common_value(s.value, s.name, lambda v, s=s: ir.Declare(s.name, s.type, v, s.span))
                case ir.Assign():
                    t = _target_name(s.target)
                    out += self.common_value(s.value, t, lambda v, s=s: ir.Assign(s.target, v, s.span))
                case ir.Return() if s.value is not None:
                    out += self.common_value(s.value, "value", lambda v, s=s: ir.Return(v, s.span))
                case ir.If():
                    out.append(ir.If(s.cond, self.common(s.then), self.common(s.orelse), s.span))
                case ir.ForRange():
                    out.append(_with_body(s, self.common(s.body)))
                case ir.While():
                    out.append(ir.While(s.cond, self.common(s.body), s.span))
                case _:
                    out.append(s)
        return out

    def common_value(self, e: Any, target: str, make: Callable[[Any], ir.Stmt]) -> list[ir.Stmt]:
        keys: dict[int, tuple] = {}
        counts: dict[tuple, int] = {}
        for x in expressions(e):
            k = _key(x, keys)
            counts[k] = counts.get(k, 0) + 1
        pre: list[ir.Stmt] = []
        bound: dict[tuple, ir.Local] = {}

        def rebuild(x: Any) -> Any:
            k = keys[id(x)]
            if k in bound:
                return bound[k]
            if counts[k] > 1 and _worth_hoisting(x):
                inner = _rebuild_children(x, rebuild)  # its own repeated parts first
                used = sorted(_locals_in(x))
                head = x.name if isinstance(x, ir.BuiltinCall) else target
                name = _fresh(self.names, f"{head}_{used[0]}" if used else f"{head}_part")
                pre.append(ir.Declare(name, x.type, inner, x.span))
                bound[k] = ir.Local(name, x.type, x.span)
                return bound[k]
            return _rebuild_children(x, rebuild)

        return pre + [make(rebuild(e))]

    def block(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        out: list[ir.Stmt] = []
        for s in stmts:
            match s:
                case Tabulate():
                    out += self.loop(s, keep_decls=True)
                case ir.ForRange() if not _exits(s.body):
                    out += self.loop(s)
                case ir.ForRange():
                    out.append(_with_body(s, self.block(s.body)))
                case ir.If():
                    out.append(ir.If(s.cond, self.block(s.then), self.block(s.orelse), s.span))
                case ir.While():
                    out.append(ir.While(s.cond, self.block(s.body), s.span))
                case _:
                    out.append(s)
        return out

    def loop(self, s: ir.ForRange, keep_decls: bool = False) -> list[ir.Stmt]:
        """`s` with its invariants moved out: [values, tables, the loop]. `keep_decls`: a
        table's loop, whose declarations all stay (only their subexpressions may move)."""
        written = _loop_written(s)
        found = _Found()
        moved: set[str] = set()  # names moved before the loop (invariant)
        body = self.scan(s.body, written, moved, found, None, keep_decls)
        for x in statements(body):  # a table keeps what its loop reads, not what it was made from
            if isinstance(x, TabledFor) and x.source is not None:
                read = _locals_in_body(x.body)
                x.source.names[:] = [n for n in x.source.names if n in read] or x.source.names[:1]
        tables: list[ir.Stmt] = list(found.tables.values())
        return found.before + self.block(tables) + [_with_body(s, self.block(body))]

    def scan(
        self,
        body: list[ir.Stmt],
        written: set[str],
        moved: set[str],
        found: _Found,
        inner: tuple[ir.ForRange, set[str]] | None,
        keep_decls: bool,
    ) -> list[ir.Stmt]:
        """`body` (of the loop, or of an inner loop: `inner` = (that loop, the names it
        tabulates)) without what moves out; what moves is added to `found`."""
        out: list[ir.Stmt] = []
        for i, s in enumerate(body):
            rest = body[i + 1 :]
            if (
                isinstance(s, ir.ForRange)
                and not isinstance(s, (Tabulate, TabledFor))
                and inner is None
                and not keep_decls
                and _literal_range(s)
                and not _exits(s.body)
            ):
                new_body = self.scan(s.body, written, moved, found, (s, set()), False)
                t = found.tables.get(id(s))
                if t is None:
                    out.append(_with_body(s, new_body))
                else:
                    out.append(TabledFor(s.var, s.start, s.stop, s.step, new_body, s.span, t))
                continue
            if isinstance(s, ir.Declare) and not keep_decls and self.movable_decl(s, rest):
                deps = _locals_in(s.value)
                if inner is None or not (deps & (inner[1] | {inner[0].var})):
                    if self.invariant(deps, written, moved, inner, tabled=False):
                        found.before.append(s)
                        moved.add(s.name)
                        continue
                elif self.invariant(deps, written, moved, inner, tabled=True):
                    self.tabulate(found, inner[0]).names.append(s.name)
                    self.tabulate(found, inner[0]).body.append(s)
                    inner[1].add(s.name)
                    continue
            out.append(self.subexpressions(s, written, moved, found, inner))
        return out

    def tabulate(self, found: _Found, loop: ir.ForRange) -> Tabulate:
        t = found.tables.get(id(loop))
        if t is None:
            table = _fresh(self.names, f"{loop.var}_hoisted".lstrip("_"))
            t = found.tables[id(loop)] = Tabulate(loop.var, loop.start, loop.stop, loop.step, [], loop.span, table, [])
        return t

    def movable_decl(self, s: ir.Declare, rest: list[ir.Stmt]) -> bool:
        """Declared once, never assigned, and read only after it in its own block: then every
        read sees this value, wherever it is computed."""
        if s.value is None or self.decl_count.get(s.name, 0) != 1 or s.name in self.assigned:
            return False
        if not _hoistable(s.value):
            return False
        after = sum(1 for x in body_expressions(rest) if isinstance(x, ir.Local) and x.name == s.name)
        return after == self.reads.get(s.name, 0)

    @staticmethod
    def invariant(deps: set[str], written: set[str], moved: set[str], inner: Any, tabled: bool) -> bool:
        for d in deps:
            if d in moved:
                continue
            if tabled and (d == inner[0].var or d in inner[1]):
                continue
            if d in written:
                return False
        return True

    def subexpressions(self, s: ir.Stmt, written: set[str], moved: set[str], found: _Found, inner: Any) -> ir.Stmt:
        """`s` with its maximal invariant subexpressions (worth it) moved out as new locals."""
        if not isinstance(s, (ir.Declare, ir.Assign, ir.Return)) or getattr(s, "value", None) is None:
            return s
        if isinstance(s, ir.Return):
            target = "value"
        else:
            target = s.name if isinstance(s, ir.Declare) else _target_name(s.target)
        cache: dict[int, tuple[bool, bool]] = {}

        def inv(x: Any) -> tuple[bool, bool]:
            """(invariant, needs the inner table) of `x`."""
            got = cache.get(id(x))
            if got is not None:
                return got
            if not _hoistable(x):
                r = (False, False)
            elif isinstance(x, ir.Local):
                if x.name in moved:
                    r = (True, False)
                elif inner is not None and (x.name == inner[0].var or x.name in inner[1]):
                    r = (True, True)
                else:
                    r = (x.name not in written, False)
            else:
                kids = [inv(c) for c in children(x)]
                r = (all(k[0] for k in kids), any(k[1] for k in kids))
            cache[id(x)] = r
            return r

        def rebuild(x: Any) -> Any:
            ok, tab = inv(x)
            if ok and _worth_hoisting(x):
                used = sorted(_locals_in(x) - ({inner[0].var} if inner else set()))
                name = _fresh(self.names, f"{target}_{used[0]}" if used else f"{target}_part")
                d = ir.Declare(name, x.type, x, x.span)
                if tab:
                    t = self.tabulate(found, inner[0])
                    t.names.append(name)
                    t.body.append(d)
                    inner[1].add(name)
                else:
                    found.before.append(d)
                    moved.add(name)
                return ir.Local(name, x.type, x.span)
            return _rebuild_children(x, rebuild)

        if isinstance(s, ir.Declare):
            return ir.Declare(s.name, s.type, rebuild(s.value), s.span)
        if isinstance(s, ir.Assign):
            return ir.Assign(s.target, rebuild(s.value), s.span)
        return ir.Return(rebuild(s.value), s.span)


def _key(e: Any, memo: dict[int, tuple]) -> tuple:
    """A structural key of expression `e` (spans left out), memoised by node identity."""
    got = memo.get(id(e))
    if got is not None:
        return got
    kids = tuple(_key(c, memo) for c in children(e))
    match e:
        case ir.Literal():
            k: tuple = ("lit", type(e.value).__name__, repr(e.value), e.type)
        case ir.Local():
            k = ("local", e.name)
        case ir.UniformRef():
            k = ("uniform", e.block)
        case ir.TextureRef():
            k = ("texture", e.name)
        case ir.StageInput():
            k = ("input", e.name)
        case ir.FieldAccess():
            k = ("field", e.field)
        case ir.Swizzle():
            k = ("swizzle", e.components)
        case ir.Unary() | ir.Binary():
            k = (type(e).__name__, e.op)
        case ir.Call() | ir.BuiltinCall():
            k = (type(e).__name__, e.function if isinstance(e, ir.Call) else e.name)
        case _:
            k = (type(e).__name__,)
    k = (*k, e.type, kids)
    memo[id(e)] = k
    return k


def _target_name(t: Any) -> str:
    while not isinstance(t, ir.Local):
        t = t.base
    return t.name


def _assigned(body: list[ir.Stmt]) -> set[str]:
    return {_target_name(s.target) for s in statements(body) if isinstance(s, ir.Assign)}


def _rebuild_children(x: Any, f: Callable[[Any], Any]) -> Any:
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


def _loop_written(s: ir.ForRange) -> set[str]:
    """What changes from one iteration of `s` to the next: its variable, what its body
    declares or assigns, and the values a tabled loop reads from its table."""
    out = _written(s.body) | {s.var}
    if isinstance(s, TabledFor) and s.source is not None:
        out |= set(s.source.names)
    for x in statements(s.body):
        if isinstance(x, TabledFor) and x.source is not None:
            out |= set(x.source.names)
    return out


def _with_body(s: ir.ForRange, body: list[ir.Stmt]) -> ir.ForRange:
    if isinstance(s, TabledFor):
        return TabledFor(s.var, s.start, s.stop, s.step, body, s.span, s.source)
    if isinstance(s, Tabulate):
        return Tabulate(s.var, s.start, s.stop, s.step, body, s.span, s.table, s.names)
    return ir.ForRange(s.var, s.start, s.stop, s.step, body, s.span)
