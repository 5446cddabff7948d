"""Walking the IR: every expression of a body, children before nothing else needs them."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from operator import attrgetter
from typing import TypeVar

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, StructType, Type, kind_of

_F = TypeVar("_F", bound=Callable)

# A dict from node class to its children, not a `match`: a leaf went through every case (ten
# isinstance checks), and every backend and the checker walk every expression. A class not in
# the table (a leaf, or a backend's subclass of a node) is looked up along its bases once.
# `attrgetter` where it gives the tuple itself: a C call, not a Python frame per node.
_CHILDREN: dict[type, Callable[[ir.Expr], tuple[ir.Expr, ...]]] = {
    ir.FieldAccess: lambda e: (e.base,),
    ir.Swizzle: lambda e: (e.base,),
    ir.Index: attrgetter("base", "index"),
    ir.Unary: lambda e: (e.operand,),
    ir.Binary: attrgetter("left", "right"),
    ir.Select: attrgetter("cond", "if_true", "if_false"),
    ir.Call: attrgetter("args"),
    ir.BuiltinCall: attrgetter("args"),
    ir.Construct: attrgetter("args"),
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


def lvalue_root(target: ir.Expr) -> str | None:
    """The variable an assignment to `target` changes: the Local or StageInput under its
    fields, swizzles and indices (None for anything else)."""
    while isinstance(target, (ir.FieldAccess, ir.Swizzle, ir.Index)):
        target = target.base
    return target.name if isinstance(target, (ir.Local, ir.StageInput)) else None


_FLOOR_OPS = (ir.BinaryOp.FLOOR_DIV, ir.BinaryOp.FLOOR_MOD)


@dataclass(frozen=True, eq=False)
class BodyFacts:
    """What the GLSL and WGSL writers ask of one function body, gathered in one walk of it
    (`body_facts`): each used to walk the whole body again per analysis, entry and target."""

    declared: list[str]  # Declare names and ForRange variables, in statement order, repeats kept
    declared_types: dict[str, Type]  # a Declare'd name -> its type at its first Declare
    reads: list[str]  # Local and StageInput names in `body_expressions` order, each once
    local_reads: dict[int, list[str]]  # id(statement) -> Local names read by its own expressions
    assigned: set[str]  # `lvalue_root` of every Assign target
    structs: list[StructType]  # the Declares' struct types, then the expressions', each once
    int_floor_ops: set[tuple[ir.BinaryOp, Type]]  # (FLOOR_DIV or FLOOR_MOD, type) on ints


def body_facts(body: list[ir.Stmt]) -> BodyFacts:
    """`BodyFacts` of `body`: its statements once, and each statement's expressions once."""
    declared: list[str] = []
    declared_types: dict[str, Type] = {}
    reads: dict[str, None] = {}
    local_reads: dict[int, list[str]] = {}
    assigned: set[str] = set()
    declared_structs: dict[str, StructType] = {}
    used_structs: dict[str, StructType] = {}
    floor_ops: set[tuple[ir.BinaryOp, Type]] = set()
    names: list[str] = []  # the Local reads of the statement being walked
    table, local, stage_input, binary, literal = _CHILDREN, ir.Local, ir.StageInput, ir.Binary, ir.Literal  # (cells)

    def visit(x: ir.Expr) -> None:  # pre-order, as `expressions` (recursion is the faster here)
        cls, t = x.__class__, x.type  # (the IR's node and type classes have no subclasses)
        if t.__class__ is StructType and t.name not in used_structs:
            used_structs[t.name] = t
        if cls is local:
            names.append(x.name)
            reads[x.name] = None
            return
        if cls is stage_input:
            reads[x.name] = None
            return
        if cls is literal:  # (the commonest leaf after Local: no children to look up)
            return
        if cls is binary and x.op in _FLOOR_OPS and kind_of(t) is Kind.INT:
            floor_ops.add((x.op, t))
        for kid in (table.get(cls) or by_class(table, cls, _none))(x):
            visit(kid)

    for s in statements(body):
        if isinstance(s, ir.Declare):
            declared.append(s.name)
            declared_types.setdefault(s.name, s.type)
            if isinstance(s.type, StructType):
                declared_structs.setdefault(s.type.name, s.type)
        elif isinstance(s, ir.ForRange):
            declared.append(s.var)
        elif isinstance(s, ir.Assign):
            root = lvalue_root(s.target)
            if root is not None:
                assigned.add(root)
        local_reads[id(s)] = names = []
        for root in statement_expressions(s):
            visit(root)
    for name, t in used_structs.items():
        declared_structs.setdefault(name, t)
    return BodyFacts(
        declared=declared,
        declared_types=declared_types,
        reads=list(reads),
        local_reads=local_reads,
        assigned=assigned,
        structs=list(declared_structs.values()),
        int_floor_ops=floor_ops,
    )
