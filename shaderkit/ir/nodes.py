"""The typed IR: what the checker produces for one variant and every backend consumes.

Shape (after naga): expressions are pure, typed trees; statements form a structured tree (no
goto, no SSA), which is what GLSL, WGSL and a masked NumPy writer all want. Everything here is
already resolved: names are unique within their scope, overloads are chosen, constants and
options are folded, Python operator meaning is explicit (`FloorDiv`, `FloorMod`, `MatMul`
nodes, not `/`), integer literals in float context are float literals, and helper functions
that take textures or uniform blocks have been specialised so no function takes either.

A backend needs nothing but this module and `types.py`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from shaderkit.diagnostics import NO_SPAN, Span
from shaderkit.ir.types import StructType, Type

# ---------------------------------------------------------------------------------------------
# Expressions
#
# Expressions, types (`types.py`), spans and built-ins are values: equal and hashed by their
# fields (`unsafe_hash=True`), and never assigned to once made, by convention. They are plain
# (not frozen) dataclasses because a frozen class's `__init__` stores each field with
# `object.__setattr__`, a call per field: 67.3M -> 77.0M instructions per compile of the bench
# effect (+14%, bench/bench_compile.py --instructions). tests/test_value_classes.py holds the
# semantics: the same in the tests and in use.


@dataclass(unsafe_hash=True)
class Literal:
    """A scalar constant: bool, int (also used for uint) or float; `type` says which."""

    value: bool | int | float
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Local:
    """A local variable or a function parameter."""

    name: str
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class UniformRef:
    """The (single) instance of a uniform block; `p.time` is `FieldAccess(UniformRef, "time")`."""

    block: str  # the UniformBlock's name
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class TextureRef:
    """A module-level texture (with its sampler); only appears as a texture built-in's argument."""

    name: str
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class StageInput:
    """The entry point's stage-input struct (Attributes / Varyings / compute builtins)."""

    name: str  # the parameter's name in the DSL
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class FieldAccess:
    base: Expr
    field: str
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Swizzle:
    """`v.xzy`: components as indices 0..3; a single component yields a scalar."""

    base: Expr
    components: tuple[int, ...]
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Index:
    """`v[i]` (a component) or `m[i]` (a column); `index` is any int/uint expression."""

    base: Expr
    index: Expr
    type: Type
    span: Span = NO_SPAN


class UnaryOp(Enum):
    NEG = "-"
    NOT = "not"  # bool scalars
    BIT_NOT = "~"  # int / uint


@dataclass(unsafe_hash=True)
class Unary:
    op: UnaryOp
    operand: Expr
    type: Type
    span: Span = NO_SPAN


class BinaryOp(Enum):
    ADD = "+"
    SUB = "-"
    MUL = "*"  # component-wise, also scalar*vector, scalar*matrix
    DIV = "/"  # float division only: int operands were converted by the checker
    FLOOR_DIV = "//"  # Python floor division on int, uint or float
    FLOOR_MOD = "%"  # Python modulo: the result takes the divisor's sign
    POW = "**"  # float only (int ** const folded/expanded by the checker)
    MATMUL = "@"  # matrix @ matrix, matrix @ vector, vector @ matrix
    BIT_AND = "&"
    BIT_OR = "|"
    BIT_XOR = "^"
    SHL = "<<"
    SHR = ">>"
    LT = "<"
    LE = "<="
    GT = ">"
    GE = ">="
    EQ = "=="  # on vectors: true when all components are equal (a scalar bool)
    NE = "!="  # on vectors: true when any component differs
    AND = "and"  # bool scalars
    OR = "or"


COMPARISONS = frozenset({BinaryOp.LT, BinaryOp.LE, BinaryOp.GT, BinaryOp.GE, BinaryOp.EQ, BinaryOp.NE})


@dataclass(unsafe_hash=True)
class Binary:
    """Both operands have the same shape, except scalar-with-vector/matrix for arithmetic,
    and the shapes `MATMUL` allows. The checker has made the component kinds equal."""

    op: BinaryOp
    left: Expr
    right: Expr
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Select:
    """`a if cond else b`; `cond` is a scalar bool."""

    cond: Expr
    if_true: Expr
    if_false: Expr
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Call:
    """A call of a helper `Function` of the same `Program`, by its unique name."""

    function: str
    args: tuple[Expr, ...]
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class BuiltinCall:
    """A built-in from `shaderkit.check.builtins` with its overload resolved.

    `name` is the language's name (`mix`, `atan2`, `sample_lod`, `dpdx` ...). Texture built-ins
    take a `TextureRef` first. `saturate(x)` stays `saturate`; a target without it spells it
    as a clamp through its table.
    """

    name: str
    args: tuple[Expr, ...]
    type: Type
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Construct:
    """A vector, matrix or struct value.

    Vectors: `args` are scalars/vectors whose widths add up to the size, or one scalar (splat).
    Matrices: `size` column vectors, or `size*size` scalars (column-major), or one scalar
    (that value on the diagonal), or one matrix of another size (top-left block / identity-extended).
    Structs: one argument per field, in field order.
    All arguments already have the target component kind (conversions are explicit).
    """

    type: Type
    args: tuple[Expr, ...]
    span: Span = NO_SPAN


@dataclass(unsafe_hash=True)
class Convert:
    """A component-kind conversion of a scalar or vector: `float(i)`, `ivec3(v)`, `bool(x)`.

    float -> int truncates toward zero (as GLSL, WGSL and `astype` do); to bool is `!= 0`.
    """

    operand: Expr
    type: Type
    span: Span = NO_SPAN


Expr = (
    Literal | Local | UniformRef | TextureRef | StageInput | FieldAccess | Swizzle | Index |
    Unary | Binary | Select | Call | BuiltinCall | Construct | Convert
)

# An assignable place: a Local, or a FieldAccess / Swizzle / Index over one.
LValue = Local | FieldAccess | Swizzle | Index

# ---------------------------------------------------------------------------------------------
# Statements


@dataclass
class Declare:
    """A new local. `value` is None only for a bare annotation (`x: float`), which zero-initialises."""

    name: str
    type: Type
    value: Expr | None
    span: Span = NO_SPAN


@dataclass
class Assign:
    """`target = value` (compound `+=` has been expanded to `target = target + value`).

    A swizzle target has distinct components (`v.xz = w`), checked by the checker.
    """

    target: LValue
    value: Expr
    span: Span = NO_SPAN


@dataclass
class If:
    cond: Expr
    then: list[Stmt]
    orelse: list[Stmt] = field(default_factory=list)
    span: Span = NO_SPAN


@dataclass
class ForRange:
    """`for var in range(start, stop, step)`: `step` is a nonzero constant (its sign picks
    `<` or `>`); `var` is an int declared by the loop and must not be assigned in `body`.
    `stop` is evaluated once before the loop, as Python does."""

    var: str
    start: Expr
    stop: Expr
    step: int
    body: list[Stmt]
    span: Span = NO_SPAN


@dataclass
class While:
    cond: Expr
    body: list[Stmt]
    span: Span = NO_SPAN


@dataclass
class Break:
    span: Span = NO_SPAN


@dataclass
class Continue:
    span: Span = NO_SPAN


@dataclass
class Return:
    value: Expr | None
    span: Span = NO_SPAN


@dataclass
class Discard:
    """Fragment entry points only (never inside a helper)."""

    span: Span = NO_SPAN


Stmt = Declare | Assign | If | ForRange | While | Break | Continue | Return | Discard

# ---------------------------------------------------------------------------------------------
# Module level


@dataclass
class Param:
    name: str
    type: Type
    span: Span = NO_SPAN


@dataclass
class Function:
    """A helper: value parameters only (no textures, no uniform blocks), never recursive."""

    name: str  # unique within the Program (imported helpers are mangled: `noise_hash12`)
    params: list[Param]
    return_type: Type
    body: list[Stmt]
    span: Span = NO_SPAN
    source_name: str = ""  # the name the user wrote


class Stage(Enum):
    VERTEX = "vertex"
    FRAGMENT = "fragment"
    COMPUTE = "compute"

    @property
    def extension(self) -> str:
        return {"vertex": "vert", "fragment": "frag", "compute": "comp"}[self.value]


@dataclass
class EntryPoint:
    """An entry point, its body written like a helper whose one value parameter is the stage input.

    vertex:   input = the Attributes struct; returns the Varyings struct (one field is
              `builtin="position"`).
    fragment: input = the Varyings struct (its position field reads the fragment's window
              position: pixel centre, y counting from the render target's row 0); returns vec4.
    compute:  input = a struct of builtins (`global_invocation_id` ...); the returned value is
              written to the output buffer at the invocation's linear index.
    Uniform blocks and textures are module resources, read through `UniformRef`/`TextureRef`.
    """

    name: str
    stage: Stage
    input: StageInput | None
    return_type: Type
    body: list[Stmt]
    uniforms: list[str]  # names of the UniformBlocks this entry reads (incl. via helpers)
    textures: list[str]  # names of the Textures it samples (incl. via helpers)
    functions: list[str]  # helpers it reaches, callees before callers
    workgroup_size: tuple[int, int, int] = (1, 1, 1)
    span: Span = NO_SPAN


@dataclass
class UniformField:
    name: str
    type: Type
    default: object  # float | int | bool | tuple (vector) | tuple of column tuples (matrix)
    std140_offset: int
    wgsl_offset: int
    span: Span = NO_SPAN


@dataclass
class UniformBlock:
    name: str  # the class name, also the GLSL block name and the WGSL struct name
    instance: str  # the variable the backends read through (`params`)
    fields: list[UniformField]
    binding: int  # GLSL binding point / set-0 binding; WGSL binding in group 0
    std140_size: int
    wgsl_size: int
    type: StructType
    span: Span = NO_SPAN


@dataclass
class Texture:
    name: str
    filter: str  # "linear" | "nearest"
    wrap: str  # "repeat" | "clamp" | "mirror"
    unit: int  # GL texture unit (glsl330/gles300: the sampler uniform is set to it)
    vk_binding: int  # glsl450 `layout(set=0, binding=)` of the combined image sampler
    wgsl_texture_binding: int  # WGSL @group(0) @binding() of `texture_2d<f32>` named `name`
    wgsl_sampler_binding: int  # ... of the `sampler` named `<name>_sampler`
    # The runtime always uploads a full mip chain (2x2 box filter, see runtime/textures.py);
    # mipmap filtering follows `filter` (linear -> trilinear, nearest -> nearest level).
    span: Span = NO_SPAN


@dataclass
class RenderState:
    blend: str = "opaque"  # opaque | alpha | additive | premultiplied
    depth_test: bool = True
    depth_write: bool = True
    cull: str = "back"  # none | back | front
    queue: str = "geometry"  # background | geometry | transparent | overlay


@dataclass
class Program:
    """One variant of one effect, ready for any backend."""

    effect: str  # the effect's name (file stem)
    path: str
    options: dict[str, object]  # the option values this variant was built with
    structs: list[StructType]  # every struct the code uses, dependencies first
    uniforms: list[UniformBlock]
    textures: list[Texture]
    functions: list[Function]  # callees before callers
    entry_points: list[EntryPoint]
    render_state: RenderState
    sources: dict[str, str]  # path -> text of every file the program came from

    def entry(self, name: str) -> EntryPoint:
        for e in self.entry_points:
            if e.name == name:
                return e
        raise KeyError(name)

    def function(self, name: str) -> Function:
        for f in self.functions:
            if f.name == name:
                return f
        raise KeyError(name)

    def uniform_block(self, name: str) -> UniformBlock:
        for u in self.uniforms:
            if u.name == name:
                return u
        raise KeyError(name)

    def texture(self, name: str) -> Texture:
        for t in self.textures:
            if t.name == name:
                return t
        raise KeyError(name)
