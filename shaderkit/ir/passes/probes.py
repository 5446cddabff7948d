"""Decision probes: for each top-level `if` of a fragment entry that discards or returns, a copy
of the program whose entry stops just before that `if` and returns the operands of a scalar
comparison in its condition as `vec4(left, right, 0, 0)`.

Run on the NumPy backend (which computes every lane), a probe gives, per lane, how far the
comparison that decided a discard or a returned value was from its threshold; crossval uses it
to tell a mismatch at the threshold (a "boundary" lane, where float32 rounding on another driver
may flip the decision) from a wrong comparison. Only the entry's own top-level `if`s are probed
(helpers can't discard; a decision inside a loop has no single operand value per lane).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import FLOAT, Kind, Scalar, Vector

__all__ = ["Probe", "decision_probes"]

MAX_PROBES = 16  # comparisons probed per entry: one NumPy run each
_ORDERED = (ir.BinaryOp.LT, ir.BinaryOp.LE, ir.BinaryOp.GT, ir.BinaryOp.GE, ir.BinaryOp.EQ, ir.BinaryOp.NE)


@dataclass(frozen=True)
class Probe:
    kind: str  # "discard" | "branch" (an `if` that returns)
    op: str  # the comparison, as written (`<`)
    line: int  # the `if`'s line in the effect
    program: ir.Program  # the entry returns vec4(left, right, 0, 0) just before the `if`


def _decides(body: list[ir.Stmt]) -> str | None:
    found = None
    for s in body:
        if isinstance(s, ir.Discard):
            return "discard"
        if isinstance(s, ir.Return):
            found = "branch"
        elif isinstance(s, ir.If):
            inner = _decides(s.then) or _decides(s.orelse)
            if inner == "discard":
                return inner
            found = found or inner
    return found


def _comparisons(cond: ir.Expr) -> Iterator[ir.Binary]:
    """Scalar comparisons of numbers in `cond`, through `not`, `and`, `or`."""
    if isinstance(cond, ir.Unary):
        yield from _comparisons(cond.operand)
    elif isinstance(cond, ir.Binary) and cond.op in (ir.BinaryOp.AND, ir.BinaryOp.OR):
        yield from _comparisons(cond.left)
        yield from _comparisons(cond.right)
    elif (isinstance(cond, ir.Binary) and cond.op in _ORDERED and isinstance(cond.left.type, Scalar)
          and cond.left.type.kind is not Kind.BOOL):
        yield cond


def _as_float(e: ir.Expr) -> ir.Expr:
    return e if e.type == FLOAT else ir.Convert(e, FLOAT, e.span)


def decision_probes(program: ir.Program, entry: str) -> list[Probe]:
    """One probe per scalar comparison deciding a top-level discard or return of `entry` (a
    fragment entry returning vec4; none otherwise), at most MAX_PROBES."""
    e = program.entry(entry)
    if e.stage is not ir.Stage.FRAGMENT or e.return_type != Vector(Kind.FLOAT, 4):
        return []
    probes: list[Probe] = []
    zero = ir.Literal(0.0, FLOAT)
    for i, s in enumerate(e.body):
        if not isinstance(s, ir.If):
            continue
        kind = _decides(s.then) or _decides(s.orelse)
        if kind is None:
            continue
        for c in _comparisons(s.cond):
            value = ir.Construct(Vector(Kind.FLOAT, 4), (_as_float(c.left), _as_float(c.right), zero, zero), c.span)
            body = [*e.body[:i], ir.Return(value, s.span)]
            probe_entry = replace(e, body=body)
            entries = [probe_entry if x.name == entry else x for x in program.entry_points]
            probes.append(Probe(kind, c.op.value, s.span.line, replace(program, entry_points=entries)))
            if len(probes) >= MAX_PROBES:
                return probes
    return probes
