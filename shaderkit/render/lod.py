"""Which textures an effect samples at a level other than 0 (and so needs a mip chain for)."""

from __future__ import annotations

from collections.abc import Iterable

from shaderkit.ir import nodes as ir
from shaderkit.ir.walk import body_expressions

__all__ = ["textures_needing_mips"]


def _lod_zero(e: ir.Expr) -> bool:
    return isinstance(e, ir.Literal) and float(e.value) == 0.0


def textures_needing_mips(program: ir.Program, entries: Iterable[str]) -> set[str]:
    """Textures read by `sample` (implicit LOD) or `sample_lod` with an LOD that is not the
    constant 0, anywhere the given entry points reach."""
    out: set[str] = set()
    bodies: list[list[ir.Stmt]] = []
    for name in entries:
        e = program.entry(name)
        bodies.append(e.body)
        bodies += [program.function(f).body for f in e.functions]
    for body in bodies:
        for x in body_expressions(body):
            if not isinstance(x, ir.BuiltinCall) or not x.args or not isinstance(x.args[0], ir.TextureRef):
                continue
            if x.name == "sample" or (x.name == "sample_lod" and not _lod_zero(x.args[2])):
                out.add(x.args[0].name)
    return out
