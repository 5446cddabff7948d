"""Loop-invariant code motion (an IR pass): move what a loop iteration computes the same way
every time out of the loop.

A NumPy module pays for every array operation at every loop iteration (there is no register
allocator or compiler below it to hoist anything), so this is worth much more here than on a
GPU; the GLSL and WGSL writers never see it (the NumPy backend runs it through
`shaderkit.ir.passes.optimise`, after `inline_loops`).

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
  iteration before the outer loop, into a table (`k_hoisted`) the inner loop then walks
  (the result is plain IR and a side table, `LoopTables`: which `for` fills a table, which
  reads one);
- the expression is made of operations that cannot raise and do not depend on where lanes are
  (arithmetic, conversions, constructors, swizzles, math built-ins): no helper calls (they may
  take the mask), no texture reads, no derivatives, no indexing by a computed index. Moving a
  value before a loop that runs no iteration computes it once for nothing, which is all it can
  cost (float errors are silent in a NumPy invocation, as on a GPU).


Texture coordinates built from separate components (`(vec2(col, row) + 0.5) / res`) are split
into their components (`vec2((col + 0.5) / res.x, (row + 0.5) / res.y)`, the same operation
per component), so that an x coordinate invariant in a loop can move even where y does not;
the backend then passes the two to the sampler separately (`sk.sample_lod(t, (u, v), ...)`),
which computes each axis' texel indices and weights once per coordinate array.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from shaderkit.ir import nodes as ir
from shaderkit.ir.passes.rewrite import (
    assigned,
    fresh,
    is_plain,
    locals_in,
    locals_in_body,
    map_expr,
    names_of,
    rebuild_children,
    rename_stmts,
    target_name,
    written,
)
from shaderkit.ir.types import Scalar, Vector
from shaderkit.ir.walk import body_expressions, children, expressions, statements

__all__ = ["Hoisted", "LoopTables", "Table", "hoist_loops"]

_COORD_BUILTINS = frozenset({"sample_lod"})
# built-ins a value may contain and still move: pure, cannot raise, lane position does not matter
_NOT_HOISTABLE_BUILTINS = frozenset({
    "sample", "sample_lod", "texel_fetch", "texture_size", "dpdx", "dpdy", "fwidth",
})  # fmt: skip


@dataclass(eq=False)
class Table:
    """One list of per-iteration values: `name` is the local holding it, `names` the locals
    each iteration's tuple binds (in order)."""

    name: str
    names: list[str] = field(default_factory=list)


class LoopTables:
    """The side table of `hoist_loops`: which `ir.ForRange` statements fill a `Table` (their
    body is declarations only; each iteration's values of `Table.names` are appended to it)
    and which walk one (an inner loop whose declarations of `Table.names` moved into the
    filling loop: each iteration binds them from the table instead of computing them).

    Keyed by statement identity, not equality (two loops may be equal as values); the table
    keeps the statements it names, so their ids stay theirs."""

    def __init__(self) -> None:
        self._fills: dict[int, tuple[ir.ForRange, Table]] = {}
        self._reads: dict[int, tuple[ir.ForRange, Table]] = {}

    def fills(self, s: ir.Stmt) -> Table | None:
        got = self._fills.get(id(s))
        return got[1] if got is not None and got[0] is s else None

    def reads(self, s: ir.Stmt) -> Table | None:
        got = self._reads.get(id(s))
        return got[1] if got is not None and got[0] is s else None

    def add_fill(self, s: ir.ForRange, t: Table) -> ir.ForRange:
        self._fills[id(s)] = (s, t)
        return s

    def add_read(self, s: ir.ForRange, t: Table) -> ir.ForRange:
        self._reads[id(s)] = (s, t)
        return s

    def with_body(self, s: ir.ForRange, body: list[ir.Stmt]) -> ir.ForRange:
        """`s` with another body, keeping its place in the table."""
        new = ir.ForRange(s.var, s.start, s.stop, s.step, body, s.span)
        if (t := self.fills(s)) is not None:
            self.add_fill(new, t)
        if (t := self.reads(s)) is not None:
            self.add_read(new, t)
        return new

    def written(self, s: ir.ForRange) -> set[str]:
        """What changes from one iteration of `s` to the next: its variable, what its body
        declares or assigns, and the values a table-reading loop binds from its table."""
        out = written(s.body) | {s.var}
        if (t := self.reads(s)) is not None:
            out |= set(t.names)
        for x in statements(s.body):
            if (t := self.reads(x)) is not None:
                out |= set(t.names)
        return out


@dataclass
class Hoisted:
    """`hoist_loops`' result: the program (new statement lists, shared expression nodes) and
    the loops that fill and read tables."""

    program: ir.Program
    tables: LoopTables


def hoist_loops(program: ir.Program) -> Hoisted:
    """`program` with loop invariants moved out of its `for` loops (see the module docstring)."""
    tables = LoopTables()
    out_functions = []
    for f in program.functions:
        names = names_of(f.body, [p.name for p in f.params])
        out_functions.append(
            ir.Function(f.name, f.params, f.return_type, _Hoister(names, tables).body(f.body), f.span, f.source_name)
        )
    out_entries = []
    for e in program.entry_points:
        params = [e.input.name] if e.input is not None else []
        hoisted = _Hoister(names_of(e.body, params), tables).body(e.body)
        out_entries.append(
            ir.EntryPoint(
                e.name, e.stage, e.input, e.return_type, hoisted, e.uniforms, e.textures, e.functions,
                e.workgroup_size, e.span,
            )
        )  # fmt: skip
    out = ir.Program(
        program.effect, program.path, program.options, program.structs, program.uniforms, program.textures,
        out_functions, out_entries, program.render_state, program.sources,
    )  # fmt: skip
    return Hoisted(out, tables)


# ---------------------------------------------------------------------------------------------
# Texture coordinates by component


def _component(e: Any, i: int) -> Any | None:
    """Component i of vector `e` as a scalar expression, where that is free (None if not)."""
    if isinstance(e.type, Scalar):
        return e if is_plain(e) else None
    if isinstance(e, ir.Construct) and isinstance(e.type, Vector):
        if len(e.args) == e.type.size and all(isinstance(a.type, Scalar) for a in e.args):
            return e.args[i]
        if len(e.args) == 1 and isinstance(e.args[0], ir.Literal):
            return e.args[0]
        return None
    if is_plain(e) and isinstance(e.type, Vector):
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

    return map_expr(e, visit)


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
    if is_plain(e) or isinstance(e, ir.Literal):
        return False
    return any(isinstance(x, (ir.Local, ir.StageInput)) for x in expressions(e))

def _exits(body: list[ir.Stmt]) -> bool:
    """A break / continue / return / discard anywhere in `body`."""
    return any(isinstance(s, (ir.Break, ir.Continue, ir.Return, ir.Discard)) for s in statements(body))

def _literal_range(s: ir.ForRange) -> bool:
    return isinstance(s.start, ir.Literal) and isinstance(s.stop, ir.Literal)


@dataclass
class _Pending:
    """A table being filled while one loop is scanned: the inner loop it tabulates, and the
    declarations its filling loop will hold."""

    loop: ir.ForRange
    table: Table
    body: list[ir.Stmt] = field(default_factory=list)


@dataclass
class _Found:
    """What leaves one loop: values before it, and one table per inner loop."""

    before: list[ir.Stmt] = field(default_factory=list)
    tables: dict[int, _Pending] = field(default_factory=dict)  # id(inner loop) -> its table


class _Hoister:
    def __init__(self, names: set[str], tables: LoopTables) -> None:
        self.names = names
        self.tables = tables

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
        self.assigned = assigned(stmts)
        return self.block(stmts)

    def coordinates(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        return rename_stmts(stmts, lambda x: _split_coordinates(x) if isinstance(x, ir.BuiltinCall) else x, {})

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
                    t = target_name(s.target)
                    out += self.common_value(s.value, t, lambda v, s=s: ir.Assign(s.target, v, s.span))
                case ir.Return() if s.value is not None:
                    out += self.common_value(s.value, "value", lambda v, s=s: ir.Return(v, s.span))
                case ir.If():
                    out.append(ir.If(s.cond, self.common(s.then), self.common(s.orelse), s.span))
                case ir.ForRange():
                    out.append(self.tables.with_body(s, self.common(s.body)))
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
                inner = rebuild_children(x, rebuild)  # its own repeated parts first
                used = sorted(locals_in(x))
                head = x.name if isinstance(x, ir.BuiltinCall) else target
                name = fresh(self.names, f"{head}_{used[0]}" if used else f"{head}_part")
                pre.append(ir.Declare(name, x.type, inner, x.span))
                bound[k] = ir.Local(name, x.type, x.span)
                return bound[k]
            return rebuild_children(x, rebuild)

        return pre + [make(rebuild(e))]

    def block(self, stmts: list[ir.Stmt]) -> list[ir.Stmt]:
        out: list[ir.Stmt] = []
        for s in stmts:
            match s:
                case ir.ForRange() if self.tables.fills(s) is not None:
                    out += self.loop(s, keep_decls=True)
                case ir.ForRange() if not _exits(s.body):
                    out += self.loop(s)
                case ir.ForRange():
                    out.append(self.tables.with_body(s, self.block(s.body)))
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
        written = self.tables.written(s)
        found = _Found()
        moved: set[str] = set()  # names moved before the loop (invariant)
        body = self.scan(s.body, written, moved, found, None, keep_decls)
        for x in statements(body):  # a table keeps what its loop reads, not what it was made from
            if (t := self.tables.reads(x)) is not None:
                read = locals_in_body(x.body)
                t.names[:] = [n for n in t.names if n in read] or t.names[:1]
        tables: list[ir.Stmt] = [
            self.tables.add_fill(ir.ForRange(p.loop.var, p.loop.start, p.loop.stop, p.loop.step, p.body, p.loop.span),
                                 p.table)
            for p in found.tables.values()
        ]  # fmt: skip
        return found.before + self.block(tables) + [self.tables.with_body(s, self.block(body))]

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
                and self.tables.fills(s) is None
                and self.tables.reads(s) is None
                and inner is None
                and not keep_decls
                and _literal_range(s)
                and not _exits(s.body)
            ):
                new_body = self.scan(s.body, written, moved, found, (s, set()), False)
                p = found.tables.get(id(s))
                new = ir.ForRange(s.var, s.start, s.stop, s.step, new_body, s.span)
                out.append(new if p is None else self.tables.add_read(new, p.table))
                continue
            if isinstance(s, ir.Declare) and not keep_decls and self.movable_decl(s, rest):
                deps = locals_in(s.value)
                if inner is None or not (deps & (inner[1] | {inner[0].var})):
                    if self.invariant(deps, written, moved, inner, tabled=False):
                        found.before.append(s)
                        moved.add(s.name)
                        continue
                elif self.invariant(deps, written, moved, inner, tabled=True):
                    self.tabulate(found, inner[0]).table.names.append(s.name)
                    self.tabulate(found, inner[0]).body.append(s)
                    inner[1].add(s.name)
                    continue
            out.append(self.subexpressions(s, written, moved, found, inner))
        return out

    def tabulate(self, found: _Found, loop: ir.ForRange) -> _Pending:
        p = found.tables.get(id(loop))
        if p is None:
            table = fresh(self.names, f"{loop.var}_hoisted".lstrip("_"))
            p = found.tables[id(loop)] = _Pending(loop, Table(table))
        return p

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
            target = s.name if isinstance(s, ir.Declare) else target_name(s.target)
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
                used = sorted(locals_in(x) - ({inner[0].var} if inner else set()))
                name = fresh(self.names, f"{target}_{used[0]}" if used else f"{target}_part")
                d = ir.Declare(name, x.type, x, x.span)
                if tab:
                    p = self.tabulate(found, inner[0])
                    p.table.names.append(name)
                    p.body.append(d)
                    inner[1].add(name)
                else:
                    found.before.append(d)
                    moved.add(name)
                return ir.Local(name, x.type, x.span)
            return rebuild_children(x, rebuild)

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
