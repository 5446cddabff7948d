"""What checking a helper once per specialisation records: `Spec`."""

from __future__ import annotations

from dataclasses import dataclass, field

from shaderkit.check.symbols import (
    FuncSym,
)
from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import (
    Type,
)


@dataclass
class Spec:
    """One specialisation of a helper: its bindings for texture / uniform-block parameters."""

    sym: FuncSym
    bindings: dict[str, ir.Expr]
    name: str
    function: ir.Function | None = None
    reached: bool = False
    uniforms: list[str] = field(default_factory=list)
    textures: list[str] = field(default_factory=list)
    calls: list[Spec] = field(default_factory=list)
    struct_types: list[Type] = field(default_factory=list)
    fragment_only_span: Span | None = None
    fragment_only_name: str = ""
    discard_span: Span | None = None
    in_progress: bool = False
