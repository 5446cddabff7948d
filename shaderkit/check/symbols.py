"""What a module-level name means once checked: a constant, an option, a type, a texture ..."""

from __future__ import annotations

from dataclasses import dataclass, field

from shaderkit.diagnostics import Span
from shaderkit.frontend import ast
from shaderkit.frontend.modules import ModuleInfo
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import StructType, Type


@dataclass
class ConstSym:
    expr: ir.Expr  # folded: Literal or Construct of Literals
    span: Span


@dataclass
class OptionSym:
    name: str
    default: object
    choices: list[object] | None
    type: Type
    expr: ir.Expr  # the value this variant uses
    span: Span


@dataclass
class TypeSym:
    type: Type
    span: Span | None = None
    defaults: dict[str, ir.Expr] = field(default_factory=dict)  # Uniforms field defaults
    field_spans: dict[str, Span] = field(default_factory=dict)


@dataclass
class TextureSym:
    name: str  # unique global name in the program
    filter: str
    wrap: str
    span: Span


@dataclass
class RenderStateSym:
    state: ir.RenderState
    span: Span


@dataclass
class FuncSym:
    module: ModuleInfo
    decl: ast.FunctionDef
    ir_name: str
    params: list[tuple[str, Type, ast.Expr | None, Span]]
    return_type: Type
    stage: ir.Stage | None = None
    workgroup_size: tuple[int, int, int] = (1, 1, 1)


@dataclass
class BuiltinFuncSym:
    name: str


@dataclass
class SpecialSym:
    """A name with compile-time meaning only: option, Texture2D, vertex, builtin, Uniforms ..."""

    name: str


Symbol = ConstSym | OptionSym | TypeSym | TextureSym | RenderStateSym | FuncSym | BuiltinFuncSym | SpecialSym

SPECIAL_NAMES = {
    "option", "Texture2D", "RenderState", "requires", "discard", "range", "builtin",
    "vertex", "fragment", "compute", "Uniforms", "Struct", "Attributes", "Varyings",
}

STRUCT_BASES = {"Uniforms", "Struct", "Attributes", "Varyings"}

STAGE_BUILTINS = {
    "position": "vec4",
    "global_invocation_id": "uvec3",
    "local_invocation_id": "uvec3",
    "workgroup_id": "uvec3",
    "local_invocation_index": "uint",
}


def struct_of(sym: Symbol | None) -> StructType | None:
    if isinstance(sym, TypeSym) and isinstance(sym.type, StructType):
        return sym.type
    return None
