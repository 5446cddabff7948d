"""The syntax tree: one typed node per grammar rule that the language keeps, each with its span.

Constructs that Python has and the language refuses (lambda, try, comprehensions ...) become
`Unsupported` nodes, so the checker can report every one of them with the construct's name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shaderkit.diagnostics import Span

# ---- expressions -------------------------------------------------------------------------------


@dataclass
class Name:
    id: str
    span: Span


@dataclass
class Number:
    value: int | float
    is_float: bool
    text: str
    span: Span


@dataclass
class Str:
    value: str
    span: Span


@dataclass
class Const:
    """`True`, `False` or `None`."""

    value: bool | None
    span: Span


@dataclass
class Attribute:
    value: Expr
    attr: str
    span: Span
    attr_span: Span


@dataclass
class Subscript:
    value: Expr
    index: Expr
    span: Span


@dataclass
class Keyword:
    name: str
    value: Expr
    span: Span


@dataclass
class Call:
    func: Expr
    args: list[Expr]
    keywords: list[Keyword]
    span: Span


@dataclass
class BinOp:
    op: str  # the Python spelling: "+", "//", "@", "**", "<<" ...
    left: Expr
    right: Expr
    span: Span
    op_span: Span


@dataclass
class UnaryOp:
    op: str  # "-", "+", "~", "not"
    operand: Expr
    span: Span


@dataclass
class BoolOp:
    op: str  # "and" | "or"
    values: list[Expr]
    span: Span


@dataclass
class Compare:
    left: Expr
    ops: list[str]
    comparators: list[Expr]
    span: Span
    op_spans: list[Span]


@dataclass
class IfExp:
    test: Expr
    body: Expr
    orelse: Expr
    span: Span


@dataclass
class Tuple:
    elts: list[Expr]
    span: Span


@dataclass
class List:
    elts: list[Expr]
    span: Span


@dataclass
class Unsupported:
    """A Python construct outside the language; `construct` names it for the message."""

    construct: str
    span: Span
    hint: str | None = None


Expr = (
    Name | Number | Str | Const | Attribute | Subscript | Call | BinOp | UnaryOp | BoolOp |
    Compare | IfExp | Tuple | List | Unsupported
)

# ---- statements --------------------------------------------------------------------------------


@dataclass
class Assign:
    targets: list[Expr]  # `a = b = c` has two targets
    value: Expr
    span: Span


@dataclass
class AnnAssign:
    target: Expr
    annotation: Expr
    value: Expr | None
    span: Span


@dataclass
class AugAssign:
    target: Expr
    op: str  # without the "=": "+", "//" ...
    value: Expr
    span: Span


@dataclass
class ExprStmt:
    value: Expr
    span: Span


@dataclass
class Pass:
    span: Span


@dataclass
class Break:
    span: Span


@dataclass
class Continue:
    span: Span


@dataclass
class Return:
    value: Expr | None
    span: Span


@dataclass
class If:
    test: Expr
    body: list[Stmt]
    orelse: list[Stmt]
    span: Span


@dataclass
class While:
    test: Expr
    body: list[Stmt]
    orelse: list[Stmt]
    span: Span


@dataclass
class For:
    target: Expr
    iter: Expr
    body: list[Stmt]
    orelse: list[Stmt]
    span: Span


@dataclass
class Param:
    name: str
    annotation: Expr | None
    default: Expr | None
    span: Span


@dataclass
class FunctionDef:
    name: str
    params: list[Param]
    returns: Expr | None
    body: list[Stmt]
    decorators: list[Expr]
    span: Span
    name_span: Span


@dataclass
class ClassDef:
    name: str
    bases: list[Expr]
    keywords: list[Keyword]
    body: list[Stmt]
    decorators: list[Expr]
    span: Span
    name_span: Span


@dataclass
class ImportAlias:
    name: str
    asname: str | None
    span: Span


@dataclass
class ImportFrom:
    module: str  # dotted, "" for `from . import x`
    level: int  # number of leading dots
    names: list[ImportAlias]  # empty for `*`
    star: bool
    span: Span
    module_span: Span


@dataclass
class UnsupportedStmt:
    construct: str
    span: Span
    hint: str | None = None


Stmt = (
    Assign | AnnAssign | AugAssign | ExprStmt | Pass | Break | Continue | Return | If | While |
    For | FunctionDef | ClassDef | ImportFrom | UnsupportedStmt
)


@dataclass
class Module:
    path: str
    body: list[Stmt] = field(default_factory=list)
