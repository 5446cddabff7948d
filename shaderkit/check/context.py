"""The checker's shared state, typed: what checking a body needs from the module-level checker
(`CheckContext`), the record of one helper specialisation (`Spec`), and what checking an entry
point returns (`CheckedEntry`).

The function-level checkers (`exprs`, `statements`, `functions`) see the module-level checker
only through `CheckContext`, so none of them imports `checker.py`: the arrows point one way
(checker -> functions -> statements -> exprs -> context).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from shaderkit.check.symbols import FuncSym, Symbol
from shaderkit.diagnostics import DiagnosticSink, Span
from shaderkit.frontend import ast
from shaderkit.frontend.modules import ModuleInfo
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Type


class Namer:
    """Hands out program-wide unique names (functions, structs, textures, uniform instances)."""

    def __init__(self) -> None:
        self.taken: set[str] = set()

    def take(self, want: str) -> str:
        name, i = want, 2
        while name in self.taken:
            name = f"{want}_{i}"
            i += 1
        self.taken.add(name)
        return name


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
    in_progress: bool = False


@dataclass
class CheckedEntry:
    """An entry point as checking returns it: the IR, and the struct types its body and the
    helpers it reaches use (for the program's struct list; not a field of the IR node, which
    backends get the structs of from `Program.structs`)."""

    entry: ir.EntryPoint
    struct_types: list[Type]


class CheckContext(Protocol):
    """What the function-level checkers use of the module-level checker (`checker.Checker`)."""

    sink: DiagnosticSink
    namer: Namer
    # the helpers checked so far, by (module, name, bindings), and in the order they finished
    specs: dict[tuple, Spec]
    spec_order: list[Spec]

    def error(self, code: str, message: str, span: Span, hint: str | None = None) -> None: ...

    def lookup(self, mod: ModuleInfo, name: str) -> Symbol | None: ...

    def unknown_name(self, mod: ModuleInfo, name: str, span: Span, extra: set[str] = ...,
                     field_of: str | None = ...) -> None: ...

    def const_expr(self, mod: ModuleInfo, e: ast.Expr, want: Type | None = None,
                   what: str = "value") -> ir.Expr | None: ...

    def type_of(self, mod: ModuleInfo, e: ast.Expr | None, allow_texture: bool = False,
                allow_none: bool = False) -> Type | None: ...

    def specialise(self, sym: FuncSym, bindings: dict[str, ir.Expr], span: Span) -> Spec | None:
        """The specialisation of helper `sym` for `bindings`, checked on first use; None after
        an error (recursion)."""
        ...
