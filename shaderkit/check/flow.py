"""Reachability in checked bodies: what terminates, what breaks, dead statements dropped."""

from __future__ import annotations

from shaderkit.check import fold as F
from shaderkit.ir import nodes as ir


def terminates(stmts: list[ir.Stmt]) -> bool:
    """Every path through `stmts` ends in return/discard (Python's implicit `return None` aside)."""
    for s in stmts:
        if isinstance(s, (ir.Return, ir.Discard)):
            return True
        if isinstance(s, ir.If) and terminates(s.then) and terminates(s.orelse):
            return True
        if isinstance(s, ir.While) and F.value_of(s.cond) is not None and not _breaks(s.body):
            return True
    return False


def _breaks(stmts: list[ir.Stmt]) -> bool:
    for s in stmts:
        if isinstance(s, ir.Break):
            return True
        if isinstance(s, ir.If) and (_breaks(s.then) or _breaks(s.orelse)):
            return True
    return False


def drop_dead(stmts: list[ir.Stmt]) -> list[ir.Stmt]:
    """Statements after a return/break/continue/discard in the same block never run."""
    out: list[ir.Stmt] = []
    for s in stmts:
        if isinstance(s, ir.If):
            s.then, s.orelse = drop_dead(s.then), drop_dead(s.orelse)
        elif isinstance(s, (ir.While, ir.ForRange)):
            s.body = drop_dead(s.body)
        out.append(s)
        if isinstance(s, (ir.Return, ir.Break, ir.Continue)) or (
                isinstance(s, ir.If) and terminates(s.then) and terminates(s.orelse)):
            break
    return out
