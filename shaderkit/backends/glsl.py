"""The GLSL backend: one shader per entry point, for `glsl330`, `glsl450` and `gles300`.

A small writer over the IR; every dialect choice (type names, operator and built-in spellings,
headers, capabilities, reserved words) lives in `targets/glsl.toml`. The output follows
`docs/conventions.md`: the entry body becomes an ordinary function named after the entry and a
thin `void main()` builds its input from the stage inputs, calls it and writes the outputs.
User names are kept unless GLSL forbids them (see `glsl_identifier`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, fields, is_dataclass
from enum import Enum
from functools import cache, cached_property

from shaderkit.backends.common import (
    Analyses,
    Emitted,
    ExprWriters,
    FloatTexts,
    Writer,
    analyses_for,
    parenthesise,
    shortest_float32,
)
from shaderkit.backends.namer import NamePolicy, Namer, suffix_number
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.layout import layout
from shaderkit.ir.types import (
    INT,
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    Type,
    Vector,
    kind_of,
)
from shaderkit.ir.walk import BodyFacts, statements
from shaderkit.targets import load_table

__all__ = ["PROFILES", "emit_glsl", "emit_glsl_all", "glsl_identifier", "glsl_name"]

PROFILES: tuple[str, ...] = tuple(load_table("glsl")["profiles"])  # glsl330, glsl450, gles300

# Precedence levels the table's binary operators sit between (C's; `common.parenthesise`: higher
# binds tighter).
PRIMARY = 17  # calls, constructors, `.field`, `.xyz`, `[i]`, names, positive literals
UNARY = 16
TERNARY = 4

_COMPONENTS = "xyzw"

# ---------------------------------------------------------------------------------------------
# The dialect table


@dataclass(frozen=True)
class Profile:
    name: str
    version: str
    precision: tuple[str, ...]
    compute: bool
    binding_layout: bool  # layout(set = 0, binding = N) on blocks and samplers
    varying_locations: bool  # layout(location = i) on varyings too
    vertex_index: str
    instance_index: str


@dataclass(frozen=True, eq=False)
class Dialect:
    profile: Profile
    types: dict[str, str]
    binary: dict[str, tuple[str, int]]
    vector_compare: dict[str, str]
    unary: dict[str, str]
    helpers: dict[str, str]
    builtins: dict[str, str]
    stage_builtins: dict[str, dict[str, tuple[str, str]]]
    stage_outputs: dict[str, dict[str, str]]
    vulkan_clip: bool
    keywords: frozenset[str]
    functions: frozenset[str]
    field_words: frozenset[str]
    module_reserved: frozenset[str]  # keywords | functions: what no user name may be
    field_reserved: frozenset[str]  # keywords | field_words: what no struct field may be
    module_names: NamePolicy  # globals and locals: over module_reserved
    field_names: NamePolicy  # struct and block members: over field_reserved

    @cached_property  # (part of every key of the shared text)
    def body_key(self) -> tuple[int, ...]:
        """Equal for dialects that name and spell everything inside a function alike (the three
        profiles share these tables): their function text is the same, so it is written once."""
        return (id(self.types), id(self.binary), id(self.vector_compare), id(self.unary), id(self.helpers),
                id(self.builtins), id(self.keywords), id(self.functions), id(self.field_words))


@cache
def dialect(profile: str) -> Dialect:
    """The parsed table for one profile."""
    if profile not in PROFILES:
        raise ValueError(f"unknown GLSL profile {profile!r}; expected one of {', '.join(PROFILES)}")
    t = load_table("glsl")
    p = t["profiles"][profile]
    prof = Profile(
        name=profile,
        version=p["version"],
        precision=tuple(p["precision"]),
        compute=p["compute"],
        binding_layout=p["binding_layout"],
        varying_locations=p["varying_locations"],
        vertex_index=p["vertex_index"],
        instance_index=p["instance_index"],
    )
    stage_builtins: dict[str, dict[str, tuple[str, str]]] = {}
    for stage, table in t["stage_builtins"].items():
        entries: dict[str, tuple[str, str]] = {}
        for key, (var, ty) in table.items():
            if var.startswith("@"):  # a per-profile spelling (gl_VertexID vs gl_VertexIndex)
                var = p[var[1:]]
            entries[key] = (var, ty)
        stage_builtins[stage] = entries
    return Dialect(
        profile=prof,
        stage_builtins=stage_builtins,
        stage_outputs={k: dict(v) for k, v in t["stage_outputs"].items()},
        vulkan_clip=bool(p.get("vulkan_clip", False)),
        **_shared_tables(),
    )


@cache
def _shared_tables() -> dict[str, object]:
    """The tables every profile reads the same way (one set of objects: see `Dialect.body_key`)."""
    t = load_table("glsl")
    keywords, functions = frozenset(t["reserved"]["keywords"]), frozenset(t["reserved"]["functions"])
    field_words = frozenset(t["reserved"]["fields"])
    return dict(
        types=dict(t["types"]),
        binary={k: (v["op"], v["prec"]) for k, v in t["binary"].items()},
        vector_compare=dict(t["vector_compare"]),
        unary=dict(t["unary"]),
        helpers=dict(t["helpers"]),
        builtins=dict(t["builtins"]),
        keywords=keywords,
        functions=functions,
        field_words=field_words,
        module_reserved=keywords | functions,
        field_reserved=keywords | field_words,
        module_names=_policy(keywords | functions),
        field_names=_policy(keywords | field_words),
    )


def _policy(reserved: frozenset[str]) -> NamePolicy:
    return NamePolicy(reserved, lambda n: glsl_identifier(n, reserved), suffix_number)


# ---------------------------------------------------------------------------------------------
# Names

_NON_IDENT = re.compile(r"[^A-Za-z0-9_]")
_UNDERSCORES = re.compile(r"__+")


def glsl_identifier(name: str, reserved: Collection[str] = ()) -> str:
    """A user name made legal in GLSL, before uniquing: non-ASCII characters spelled `uXXXX`,
    runs of underscores collapsed (`__` is reserved), a `gl_` prefix escaped as `_gl_`, and
    `_` appended when the result is in `reserved`."""
    if name.isascii() and name.isidentifier() and "__" not in name and not name.startswith("gl_"):
        return name + "_" if name in reserved else name  # the common case, without the regexes
    s = _NON_IDENT.sub(lambda m: f"u{ord(m.group()):04x}", name)
    s = _UNDERSCORES.sub("_", s)
    if s.startswith("gl_"):
        s = "_" + s
    if s in reserved:
        s += "_"
    return s


def glsl_name(name: str, *, member: bool = False) -> str:
    """How an interface name is spelled in the emitted GLSL when nothing else in the file claims
    it (the rule the runtime binds by): an attribute, uniform block, instance or texture, or
    with `member=True` a uniform-block member."""
    d = dialect("glsl450")
    return glsl_identifier(name, d.field_reserved if member else d.module_reserved)


# ---------------------------------------------------------------------------------------------
# IR walking


def _span(s: Span | None) -> Span | None:
    return None if s is None or s.line <= 0 else s  # (NO_SPAN's line is 0)


def _local_names(params: Iterable[str], facts: BodyFacts) -> list[str]:
    return [*params, *facts.declared, *facts.reads]


def _root_local(target: ir.Expr) -> str | None:
    while isinstance(target, (ir.FieldAccess, ir.Swizzle, ir.Index)):
        target = target.base
    return target.name if isinstance(target, ir.Local) else None


def _key(x: object) -> object:
    """Structural identity ignoring spans (to spot `x = x + y` and write `x += y`)."""
    if isinstance(x, Type | Enum):
        return x
    if is_dataclass(x):
        return (type(x).__name__, *(_key(getattr(x, f.name)) for f in fields(x) if f.name != "span"))
    if isinstance(x, tuple):
        return tuple(_key(v) for v in x)
    return (type(x).__name__, x)  # keep 1 and 1.0 and True apart


def _is_matrix(t: Type) -> bool:
    return isinstance(t, Matrix)


# ---------------------------------------------------------------------------------------------
# What one output needs


@dataclass
class _Reach:
    structs: list[StructType]  # dependencies first
    floor_helpers: list[tuple[str, Type]]  # ("floor_div" | "floor_mod", int type), emission order


def _collect_struct(t: Type, seen: set[str], out: list[StructType]) -> None:
    if isinstance(t, StructType) and t.name not in seen:
        seen.add(t.name)
        for f in t.fields:
            _collect_struct(f.type, seen, out)
        out.append(t)  # after its field types: dependencies first


def _reach(program: ir.Program, entry: ir.EntryPoint, analyses: Analyses) -> _Reach:
    funcs = [program.function(n) for n in entry.functions]
    bodies = [f.body for f in funcs] + [entry.body]
    used: dict[str, StructType] = {}
    helpers: set[tuple[str, Type]] = set()

    def use(t: Type) -> None:
        if not isinstance(t, StructType) or t.name in used:
            return
        found: list[StructType] = []
        _collect_struct(t, set(used), found)
        for s in found:
            used.setdefault(s.name, s)

    for f in funcs:
        use(f.return_type)
        for p in f.params:
            use(p.type)
    if entry.input is not None:
        use(entry.input.type)
    use(entry.return_type)
    for body in bodies:
        facts = analyses.facts(body)
        for t in facts.structs:
            use(t)
        for op, t in facts.int_floor_ops:
            name = "floor_div" if op is ir.BinaryOp.FLOOR_DIV else "floor_mod"
            helpers.add((name, t))
            helpers.add((name, INT))  # vector overloads call the scalar one
    # Program order (dependencies first), then any the program's list lacks. A uniform block's
    # struct is never declared: the block itself is its type, and GLSL rejects both names.
    order: list[StructType] = []
    seen: set[str] = set()
    for s in [*program.structs, *used.values()]:
        if s.name in used:
            _collect_struct(used[s.name], seen, order)
    order = [s for s in order if s.kind is not StructKind.UNIFORMS]
    floor = sorted(helpers, key=lambda h: (h[0], getattr(h[1], "size", 1)))
    return _Reach(order, floor)


# ---------------------------------------------------------------------------------------------
# Global names of one output


@dataclass
class _Globals:
    structs: dict[str, str]
    fields: dict[str, dict[str, str]]  # struct (or uniform block type) name -> field -> GLSL
    functions: dict[str, str]  # helpers and the entry function
    blocks: dict[str, str]
    instances: dict[str, str]  # uniform block name -> its instance variable
    textures: dict[str, str]
    io: dict[str, str]  # stage interface: "in:<field>", "out:<field>", "out_color", "out_data"...
    helpers: dict[str, str]  # "floor_div" -> sk_floor_div

    def visible(self) -> set[str]:
        """Names a function body may refer to (the stage interface is only used by main)."""
        return {
            *self.structs.values(),
            *self.functions.values(),
            *self.blocks.values(),
            *self.instances.values(),
            *self.textures.values(),
            *self.helpers.values(),
        }

    def all(self) -> set[str]:
        return self.visible() | set(self.io.values())


def _name_globals(
    d: Dialect, program: ir.Program, entry: ir.EntryPoint, reach: _Reach, wrapper: dict[str, str]
) -> _Globals:
    helpers = dict(d.helpers)
    io_fixed = dict(wrapper)  # generated interface names (out_color, out_data, OutData)
    taken = Namer(d.module_names, [*helpers.values(), *io_fixed.values()])

    # The stage interface names follow the user's fields and resources (engines bind by them).
    io_user: list[tuple[str, str]] = []
    if entry.input is not None and isinstance(entry.input.type, StructType):
        for f in entry.input.type.fields:
            if f.builtin is None:
                prefix = "" if entry.stage is ir.Stage.VERTEX else "v_"
                io_user.append((f"in:{f.name}", prefix + f.name))
    if entry.stage is ir.Stage.VERTEX and isinstance(entry.return_type, StructType):
        for f in entry.return_type.fields:
            if f.builtin is None:
                io_user.append((f"out:{f.name}", "v_" + f.name))
    blocks = [program.uniform_block(n) for n in entry.uniforms]
    textures = [program.texture(n) for n in entry.textures]
    resource_names = (
        [(f"block:{b.name}", b.name) for b in blocks]
        + [(f"instance:{b.name}", b.instance) for b in blocks]
        + [(f"texture:{t.name}", t.name) for t in textures]
    )
    named = taken.claim_keyed(io_user + resource_names)
    io = io_fixed | {k: named[k] for k, _ in io_user}
    res = {k: named[k] for k, _ in resource_names}

    structs = taken.claim_all([s.name for s in reach.structs])
    functions = taken.claim_all([*entry.functions, entry.name])

    field_maps: dict[str, dict[str, str]] = {}
    for s in [*reach.structs, *(b.type for b in blocks)]:
        field_maps[s.name] = Namer(d.field_names).claim_all([f.name for f in s.fields])
    return _Globals(
        structs=structs,
        fields=field_maps,
        functions=functions,
        blocks={b.name: res[f"block:{b.name}"] for b in blocks},
        instances={b.name: res[f"instance:{b.name}"] for b in blocks},
        textures={t.name: res[f"texture:{t.name}"] for t in textures},
        io=io,
        helpers=helpers,
    )


# ---------------------------------------------------------------------------------------------
# Literals


def _float_literal(v: float) -> str:
    """The shortest decimal that reads back as the same float32 (GLSL's `float`): positional for
    exponents -4..6, else `1.5e+20` (as numpy prints a float32: past 7 digits a positional form
    would show zeros the value does not have)."""
    try:
        _, sci = shortest_float32(v)
    except ValueError as exc:
        raise ValueError(f"{exc}: it reached the GLSL backend") from None
    mantissa, exp_text = sci.split("e")
    exp = int(exp_text)
    if not -4 <= exp < 7:
        return f"{mantissa}e{exp:+03d}"
    sign = "-" if mantissa.startswith("-") else ""
    ds = mantissa.lstrip("-").replace(".", "")
    if exp >= 0:
        whole, frac = ds[: exp + 1].ljust(exp + 1, "0"), ds[exp + 1 :]
    else:
        whole, frac = "0", "0" * (-exp - 1) + ds
    return f"{sign}{whole}.{frac or '0'}"


def _literal(lit: ir.Literal, spell_float: Callable[[float], str]) -> tuple[str, int]:
    k = kind_of(lit.type)
    if k is Kind.FLOAT:
        s = spell_float(float(lit.value))
    elif k is Kind.BOOL:
        return ("true" if lit.value else "false"), PRIMARY
    elif k is Kind.UINT:
        return f"{int(lit.value) & 0xFFFFFFFF}u", PRIMARY
    elif k is Kind.INT:
        v = (int(lit.value) + 2**31) % 2**32 - 2**31  # int arithmetic wraps at 32 bits
        if v == -(2**31):
            return "(-2147483647 - 1)", PRIMARY  # 2147483648 is not an int literal
        s = str(v)
    else:
        raise ValueError(f"literal of type {lit.type} reached the GLSL backend")
    return s, (UNARY if s.startswith("-") else PRIMARY)


# ---------------------------------------------------------------------------------------------
# Function bodies

# The operators `binary` spells as calls (pow, the floor helpers) rather than from the table.
_CALL_OPS = (ir.BinaryOp.FLOOR_DIV, ir.BinaryOp.FLOOR_MOD, ir.BinaryOp.POW)


class _BodyWriter:
    """Writes one function's statements and expressions with a fixed local-name map."""

    def __init__(
        self, d: Dialect, g: _Globals, locals_: dict[str, str], w: Writer, taken: Namer, floats: FloatTexts
    ):
        self.d = d
        self.g = g
        self.locals = locals_
        self.w = w
        self.taken = taken  # for names the writer invents (hoisted loop bounds)
        self.floats = floats  # the program's float literals, spelled once each

    # -- types and values

    def type(self, t: Type) -> str:
        if isinstance(t, StructType):
            if t.kind is StructKind.UNIFORMS:
                raise ValueError(f"uniform block {t.name} used as a value: GLSL can not copy a block")
            return self.g.structs[t.name]
        return self.d.types[t.name]

    def zero(self, t: Type) -> str:
        match t:
            case Scalar(kind=Kind.FLOAT):
                return "0.0"
            case Scalar(kind=Kind.INT):
                return "0"
            case Scalar(kind=Kind.UINT):
                return "0u"
            case Scalar(kind=Kind.BOOL):
                return "false"
            case Vector() | Matrix():
                comp = self.zero(Scalar(kind_of(t) or Kind.FLOAT))
                return self.call(self.type(t), [comp])
            case StructType():
                return self.call(self.type(t), [self.zero(f.type) for f in t.fields])
        raise ValueError(f"no zero value for {t}")

    def call(self, name: str, args: Iterable[str]) -> str:
        return f"{name}({', '.join(args)})"

    # -- expressions

    def text(self, e: ir.Expr) -> str:
        return _EXPR_WRITERS[e.__class__](self, e)[0]

    def operand(self, e: ir.Expr, min_prec: int) -> str:
        s, p = _EXPR_WRITERS[e.__class__](self, e)
        return parenthesise(s, p, min_prec)

    def splat(self, e: ir.Expr, to: Type) -> str:
        """`e` widened to the vector type `to` when it is a scalar (for helpers and `mod`)."""
        if isinstance(to, Vector) and isinstance(e.type, Scalar):
            return self.call(self.type(to), [self.text(e)])
        return self.text(e)

    def expr(self, e: ir.Expr) -> tuple[str, int]:
        """`e`'s text and precedence, by the writer for its class (a table, not a chain of
        isinstance checks: this runs for every node of every function)."""
        return _EXPR_WRITERS[e.__class__](self, e)

    def _leaf_local(self, e: ir.Local | ir.StageInput) -> tuple[str, int]:
        return self.locals[e.name], PRIMARY

    def _leaf_uniform(self, e: ir.UniformRef) -> tuple[str, int]:
        return self.g.instances[e.block], PRIMARY

    def _leaf_texture(self, e: ir.TextureRef) -> tuple[str, int]:
        return self.g.textures[e.name], PRIMARY

    def field(self, e: ir.FieldAccess) -> tuple[str, int]:
        base_t = e.base.type
        assert isinstance(base_t, StructType), f"field access on {base_t}"
        return f"{self.operand(e.base, PRIMARY)}.{self.g.fields[base_t.name][e.field]}", PRIMARY

    def swizzle(self, e: ir.Swizzle) -> tuple[str, int]:
        comps = "".join(_COMPONENTS[i] for i in e.components)
        return f"{self.operand(e.base, PRIMARY)}.{comps}", PRIMARY

    def select(self, e: ir.Select) -> tuple[str, int]:
        cond = self.operand(e.cond, TERNARY + 1)
        a = self.operand(e.if_true, TERNARY + 1)  # `c ? (d ? x : y) : z` reads better
        b = self.operand(e.if_false, TERNARY)
        return f"{cond} ? {a} : {b}", TERNARY

    def helper_call(self, e: ir.Call) -> tuple[str, int]:
        return self.call(self.g.functions[e.function], map(self.text, e.args)), PRIMARY

    def builtin_call(self, e: ir.BuiltinCall) -> tuple[str, int]:
        return self.builtin(e), PRIMARY

    def construct(self, e: ir.Construct | ir.Convert) -> tuple[str, int]:
        args = e.args if isinstance(e, ir.Construct) else (e.operand,)
        return self.call(self.type(e.type), map(self.text, args)), PRIMARY

    def index(self, e: ir.Index) -> tuple[str, int]:
        """`v[i]`, never as an index of a swizzle: Mesa (22.3 llvmpipe) drops the swizzle of
        `u.member.zyx[0]` on uniform storage and reads `u.member[0]`
        (tests/regressions/test_regress_glsl_index_of_uniform_swizzle.py). A constant index into
        a swizzle is its component (`.z`); a computed index into a swizzle indexes the swizzled
        vector through a constant vector of component numbers; an index into a per-component
        conversion is taken before converting (so it meets the swizzle under it)."""
        base, i = e.base, e.index
        if isinstance(base.type, Vector):
            k = i.value if isinstance(i, ir.Literal) and isinstance(i.value, int) else None
            if isinstance(base, ir.Swizzle):
                if k is not None and 0 <= k < len(base.components):
                    return f"{self.operand(base.base, PRIMARY)}.{_COMPONENTS[base.components[k]]}", PRIMARY
                picks = ", ".join(str(c) for c in base.components)
                table = self.d.types[Vector(Kind.INT, len(base.components)).name]
                return f"{self.operand(base.base, PRIMARY)}[{table}({picks})[{self.text(i)}]]", PRIMARY
            if isinstance(base, ir.Convert) and isinstance(base.operand.type, Vector):
                inner = ir.Index(base.operand, i, Scalar(base.operand.type.kind), e.span)
                return self.call(self.type(e.type), [self.text(inner)]), PRIMARY
        return f"{self.operand(base, PRIMARY)}[{self.text(i)}]", PRIMARY

    def unary(self, e: ir.Unary) -> tuple[str, int]:
        if e.op is ir.UnaryOp.NOT and isinstance(e.type, Vector):
            return self.call("not", [self.text(e.operand)]), PRIMARY
        x = self.operand(e.operand, UNARY)
        if e.op is ir.UnaryOp.NEG and x.startswith("-"):
            x = f"({x})"  # `--x` would be a decrement
        return f"{self.d.unary[e.op.name]}{x}", UNARY

    def binary(self, e: ir.Binary) -> tuple[str, int]:
        op = e.op
        if op in _CALL_OPS:  # (rare: one test for the floor operators and pow)
            if op is ir.BinaryOp.POW:
                return self.call("pow", [self.text(e.left), self.text(e.right)]), PRIMARY
            kind = kind_of(e.left.type)
            if kind is Kind.FLOAT:
                if op is ir.BinaryOp.FLOOR_DIV:
                    quotient = ir.Binary(ir.BinaryOp.DIV, e.left, e.right, e.type)
                    return self.call("floor", [self.text(quotient)]), PRIMARY
                return self.call("mod", [self.splat(e.left, e.type), self.text(e.right)]), PRIMARY
            if kind is Kind.INT:
                name = self.g.helpers["floor_div" if op is ir.BinaryOp.FLOOR_DIV else "floor_mod"]
                return self.call(name, [self.splat(e.left, e.type), self.splat(e.right, e.type)]), PRIMARY
        if op is ir.BinaryOp.MUL and _is_matrix(e.left.type) and _is_matrix(e.right.type):
            # `*` on two GLSL matrices is the matrix product; the IR's MUL is component-wise.
            return self.call("matrixCompMult", [self.text(e.left), self.text(e.right)]), PRIMARY
        if isinstance(e.type, Vector) and op in ir.COMPARISONS:
            fn = self.d.vector_compare[op.name]
            return self.call(fn, [self.text(e.left), self.text(e.right)]), PRIMARY
        spelled, prec = self.d.binary[op.name]  # (uint `//` and `%` are the plain operators)
        left = self.operand(e.left, prec)
        right = self.operand(e.right, prec + 1)  # left-associative
        return f"{left} {spelled} {right}", prec

    def builtin(self, e: ir.BuiltinCall) -> str:
        spelling = self.d.builtins.get(e.name)
        if spelling is None:
            raise ValueError(f"built-in {e.name!r} has no GLSL spelling in targets/glsl.toml")
        args = [self.text(a) for a in e.args]
        if "{" not in spelling:
            return self.call(spelling, args)
        return spelling.format(*args)

    def compound(self, s: ir.Assign) -> str | None:
        """`x = x op y` as `x op= y` when `op` is a plain GLSL infix operator."""
        v = s.value
        if not isinstance(v, ir.Binary):
            return None
        if v.op in (ir.BinaryOp.FLOOR_DIV, ir.BinaryOp.FLOOR_MOD) and kind_of(v.left.type) is not Kind.UINT:
            return None
        if v.op in ir.COMPARISONS or v.op in (ir.BinaryOp.POW, ir.BinaryOp.AND, ir.BinaryOp.OR):
            return None
        if v.op is ir.BinaryOp.MUL and _is_matrix(v.left.type) and _is_matrix(v.right.type):
            return None
        if v.type != s.target.type or _key(v.left) != _key(s.target):  # (the structural key last)
            return None
        spelled = self.d.binary[v.op.name][0]
        return f"{self.text(s.target)} {spelled}= {self.text(v.right)};"

    # -- statements

    def block(self, body: list[ir.Stmt]) -> None:
        self.w.indent()
        for s in body:
            self.stmt(s)
        self.w.dedent()

    def stmt(self, s: ir.Stmt) -> None:
        sp = _span(s.span)
        match s:
            case ir.Declare():
                value = self.text(s.value) if s.value is not None else self.zero(s.type)
                self.w.line(f"{self.type(s.type)} {self.locals[s.name]} = {value};", sp)
            case ir.Assign():
                line = self.compound(s) or f"{self.text(s.target)} = {self.text(s.value)};"
                self.w.line(line, sp)
            case ir.If():
                self.if_chain(s)
            case ir.ForRange():
                self.for_range(s)
            case ir.While():
                self.w.line(f"while ({self.text(s.cond)}) {{", sp)
                self.block(s.body)
                self.w.line("}", sp)
            case ir.Break():
                self.w.line("break;", sp)
            case ir.Continue():
                self.w.line("continue;", sp)
            case ir.Return():
                self.w.line("return;" if s.value is None else f"return {self.text(s.value)};", sp)
            case ir.Discard():
                self.w.line("discard;", sp)
            case _:
                raise TypeError(f"not an IR statement: {s!r}")

    def if_chain(self, s: ir.If) -> None:
        self.w.line(f"if ({self.text(s.cond)}) {{", _span(s.span))
        self.block(s.then)
        while len(s.orelse) == 1 and isinstance(s.orelse[0], ir.If):  # elif
            s = s.orelse[0]
            self.w.line(f"}} else if ({self.text(s.cond)}) {{", _span(s.span))
            self.block(s.then)
        if s.orelse:
            self.w.line("} else {", _span(s.span))
            self.block(s.orelse)
        self.w.line("}", _span(s.span))

    def for_range(self, s: ir.ForRange) -> None:
        sp = _span(s.span)
        var = self.locals[s.var]
        stop = self.text(s.stop)
        if not self.stable(s.stop, s.body):
            # Python evaluates range()'s bound once; GLSL re-tests the condition every pass.
            bound = self.taken.fresh(f"{var}_end")
            self.w.line(f"int {bound} = {stop};", sp)
            stop = bound
        cmp, step = ("<", f"+= {s.step}") if s.step > 0 else (">", f"-= {-s.step}")
        start = self.text(s.start)
        self.w.line(f"for (int {var} = {start}; {var} {cmp} {stop}; {var} {step}) {{", sp)
        self.block(s.body)
        self.w.line("}", sp)

    def stable(self, e: ir.Expr, body: list[ir.Stmt]) -> bool:
        """Whether re-evaluating `e` each iteration gives the same value: a literal, a uniform,
        or a local the loop never assigns."""
        if isinstance(e, ir.Literal):
            return True
        if isinstance(e, ir.Local):
            assigned = {_root_local(a.target) for a in statements(body) if isinstance(a, ir.Assign)}
            return e.name not in assigned
        if isinstance(e, ir.FieldAccess | ir.Swizzle):
            return self.stable(e.base, body)
        return isinstance(e, ir.UniformRef)


# ---------------------------------------------------------------------------------------------
# The file


_EXPR_WRITERS: ExprWriters[Callable[[_BodyWriter, ir.Expr], tuple[str, int]]] = ExprWriters({
    ir.Literal: lambda w, e: _literal(e, w.floats),
    ir.Local: _BodyWriter._leaf_local,
    ir.StageInput: _BodyWriter._leaf_local,
    ir.UniformRef: _BodyWriter._leaf_uniform,
    ir.TextureRef: _BodyWriter._leaf_texture,
    ir.FieldAccess: _BodyWriter.field,
    ir.Swizzle: _BodyWriter.swizzle,
    ir.Index: _BodyWriter.index,
    ir.Unary: _BodyWriter.unary,
    ir.Binary: _BodyWriter.binary,
    ir.Select: _BodyWriter.select,
    ir.Call: _BodyWriter.helper_call,
    ir.BuiltinCall: _BodyWriter.builtin_call,
    ir.Construct: _BodyWriter.construct,
    ir.Convert: _BodyWriter.construct,
})


@dataclass
class _Fn:
    name: str  # GLSL name
    ret: Type
    params: list[tuple[str, Type]]  # IR names
    body: list[ir.Stmt]
    span: Span | None


class _GlslWriter:
    def __init__(self, program: ir.Program, entry: ir.EntryPoint, d: Dialect, analyses: Analyses):
        self.p = program
        self.a = analyses
        self.e = entry
        self.d = d
        self.reach = analyses.get(("reach", entry.name), lambda: _reach(program, entry, analyses))
        wrapper = {"out_color": "out_color"} if entry.stage is ir.Stage.FRAGMENT else {}
        if entry.stage is ir.Stage.COMPUTE:
            wrapper = {"out_data": "out_data", "OutData": "OutData"}
        self.g = analyses.get(("globals", entry.name, d.body_key),
                            lambda: _name_globals(d, program, entry, self.reach, wrapper))
        self.w = Writer()

    def type(self, t: Type) -> str:
        return self.g.structs[t.name] if isinstance(t, StructType) else self.d.types[t.name]

    def emit(self) -> Emitted:
        w, d = self.w, self.d
        w.line(d.profile.version)
        for line in d.profile.precision:
            w.line(line)
        if self.e.stage is ir.Stage.COMPUTE:
            x, y, z = self.e.workgroup_size
            sizes = f"local_size_x = {x}, local_size_y = {y}, local_size_z = {z}"
            w.line(f"layout({sizes}) in;", _span(self.e.span))
        self.shared(("structs", self.e.name, self.d.body_key), self.structs)
        self.resources()
        self.interface()
        for kind, t in self.reach.floor_helpers:
            self.floor_helper(kind, t)
        for name in self.e.functions:
            f = self.p.function(name)
            params = [(p.name, p.type) for p in f.params]
            self.function(_Fn(self.g.functions[name], f.return_type, params, f.body, _span(f.span)))
        params = [] if self.e.input is None else [(self.e.input.name, self.e.input.type)]
        name = self.g.functions[self.e.name]
        self.function(_Fn(name, self.e.return_type, params, self.e.body, _span(self.e.span)))
        self.main()
        return w.finish()

    # -- declarations

    def structs(self) -> None:
        for s in self.reach.structs:
            self.struct(s)

    def struct(self, s: StructType) -> None:
        # StructType carries no span, so struct lines map to no user code.
        self.w.line()
        self.w.line(f"struct {self.g.structs[s.name]} {{")
        self.w.indent()
        for f in s.fields:
            self.w.line(f"{self.type(f.type)} {self.g.fields[s.name][f.name]};")
        self.w.dedent()
        self.w.line("};")

    def resources(self) -> None:
        prof = self.d.profile
        for name in self.e.uniforms:
            b = self.p.uniform_block(name)
            offsets, _ = self.a.get(("std140", b.name),
                                   lambda b=b: layout([f.type for f in b.fields], "std140"))
            if offsets != [f.std140_offset for f in b.fields]:
                raise ValueError(f"uniform block {b.name}: IR std140 offsets disagree with GLSL's std140")
            qual = f"std140, set = 0, binding = {b.binding}" if prof.binding_layout else "std140"
            sp = _span(b.span)
            self.w.line()
            self.w.line(f"layout({qual}) uniform {self.g.blocks[b.name]} {{", sp)
            self.shared(("block members", self.e.name, b.name, self.d.body_key), lambda b=b: self.members(b))
            self.w.line(f"}} {self.g.instances[b.name]};", sp)
        if self.e.textures:
            self.w.line()
        for name in self.e.textures:
            t = self.p.texture(name)
            qual = f"layout(set = 0, binding = {t.vk_binding}) " if prof.binding_layout else ""
            self.w.line(f"{qual}uniform sampler2D {self.g.textures[t.name]};", _span(t.span))

    def members(self, b: ir.UniformBlock) -> None:
        """A uniform block's member declarations, indented as inside its braces."""
        sp, fmap = _span(b.span), self.g.fields[b.type.name]
        self.w.indent()
        for f in b.fields:
            self.w.line(f"{self.type(f.type)} {fmap[f.name]};", _span(f.span) or sp)
        self.w.dedent()

    def interface(self) -> None:
        """Stage inputs and outputs (declarations only; `main` reads and writes them)."""
        stage, prof, lines = self.e.stage, self.d.profile, []
        inp = self.e.input.type if self.e.input is not None else None
        if stage is ir.Stage.VERTEX and isinstance(inp, StructType):
            for i, f in enumerate(inp.fields):
                if f.builtin is None:
                    name = self.g.io["in:" + f.name]
                    lines.append(f"layout(location = {i}) in {self.type(f.type)} {name};")
        if stage is ir.Stage.FRAGMENT and isinstance(inp, StructType):
            lines += self.varyings(inp, "in", "in:")
        if stage is ir.Stage.VERTEX and isinstance(self.e.return_type, StructType):
            lines += self.varyings(self.e.return_type, "out", "out:")
        if stage is ir.Stage.FRAGMENT:
            lines.append(f"layout(location = 0) out vec4 {self.g.io['out_color']};")
        if stage is ir.Stage.COMPUTE:
            binding = len(self.p.uniforms) + len(self.p.textures)  # the next free one
            qual = f"std430, set = 0, binding = {binding}" if prof.binding_layout else "std430"
            lines += [
                f"layout({qual}) buffer {self.g.io['OutData']} {{",
                f"    {self.type(self.e.return_type)} data[];",
                f"}} {self.g.io['out_data']};",
            ]
        if lines:
            self.w.line()
        for line in lines:
            self.w.line(line)

    def varyings(self, s: StructType, storage: str, key: str) -> list[str]:
        out, loc = [], 0
        for f in s.fields:
            if f.builtin is not None:
                continue
            k = kind_of(f.type)
            if k is Kind.BOOL or not isinstance(f.type, Scalar | Vector | Matrix):
                raise ValueError(f"varying {s.name}.{f.name}: {f.type} can not cross a stage boundary")
            qual = f"layout(location = {loc}) " if self.d.profile.varying_locations else ""
            interp = "flat " if k in (Kind.INT, Kind.UINT) else ""  # integers are never interpolated
            out.append(f"{qual}{interp}{storage} {self.type(f.type)} {self.g.io[key + f.name]};")
            loc += 1 if not isinstance(f.type, Matrix) else f.type.size
        return out

    def floor_helper(self, kind: str, t: Type) -> None:
        name, ty = self.g.helpers[kind], self.type(t)
        w = self.w
        w.line()
        w.line(f"{ty} {name}({ty} a, {ty} b) {{")
        w.indent()
        if isinstance(t, Vector):
            comps = ", ".join(f"{name}(a.{c}, b.{c})" for c in _COMPONENTS[: t.size])
            w.line(f"return {ty}({comps});")
        elif kind == "floor_div":
            w.line("int q = a / b;  // GLSL truncates toward zero; Python floors")
            w.line("int r = a - q * b;")
            w.line("return (r != 0 && (r < 0) != (b < 0)) ? q - 1 : q;")
        else:
            w.line("int r = a - a / b * b;  // GLSL's % is undefined for negative operands")
            w.line("return (r != 0 && (r < 0) != (b < 0)) ? r + b : r;")
        w.dedent()
        w.line("}")

    # -- functions

    def shared(self, key: tuple, write: Callable[[], None]) -> None:
        """The lines `write` writes, written for the first profile and the same lines for the
        others: `key` holds the dialect's `body_key` (what the text depends on)."""
        self.w.extend(self.a.get(key, lambda: self._lines_of(write)))

    def _lines_of(self, write: Callable[[], None]) -> tuple[list[str], list[Span | None]]:
        w, self.w = self.w, Writer()
        try:
            write()
            return self.w.lines()
        finally:
            self.w = w

    def function(self, fn: _Fn) -> None:
        key = ("function", self.e.name, fn.name, id(fn.body), self.d.body_key)
        self.shared(key, lambda: self._write_function(fn))

    def _write_function(self, fn: _Fn) -> None:
        # A local must not hide a module-level name the body may use, nor a GLSL built-in
        # function (the writer itself calls some the user never wrote: `clamp` for `saturate`).
        names = _local_names([n for n, _ in fn.params], self.a.facts(fn.body))
        taken = Namer(self.d.module_names, self.g.visible())
        locals_ = taken.claim_all(names)
        floats = self.a.get(("float literals",), lambda: FloatTexts(_float_literal))
        body = _BodyWriter(self.d, self.g, locals_, self.w, taken, floats)
        params = ", ".join(f"{self.type(t)} {locals_[n]}" for n, t in fn.params)
        self.w.line()
        self.w.line(f"{self.type(fn.ret)} {fn.name}({params}) {{", fn.span)
        body.block(fn.body)
        self.w.line("}", fn.span)

    def main(self) -> None:
        stage, e, w, g = self.e.stage, self.e, self.w, self.g
        taken = Namer(self.d.module_names, g.all())
        entry_fn = g.functions[e.name]
        arg = self.stage_input()
        call = f"{entry_fn}({arg})" if arg is not None else f"{entry_fn}()"
        w.line()
        w.line("void main() {")
        w.indent()
        if stage is ir.Stage.FRAGMENT:
            w.line(f"{g.io['out_color']} = {call};")
        elif stage is ir.Stage.VERTEX:
            ret = e.return_type
            if isinstance(ret, StructType):
                out = taken.fresh("result")
                w.line(f"{self.type(ret)} {out} = {call};")
                fmap = g.fields[ret.name]
                for f in ret.fields:
                    if f.builtin is None:
                        target = g.io["out:" + f.name]
                    else:
                        target = self.d.stage_outputs["vertex"].get(f.builtin, "")
                        if not target:
                            raise ValueError(f"vertex output built-in {f.builtin!r} is not supported")
                    w.line(f"{target} = {out}.{fmap[f.name]};")
                if self.d.vulkan_clip:
                    # Vulkan's clip space is WebGPU's: the same conversion as the WGSL wrapper
                    # keeps the picture identical (see docs/conventions.md)
                    p = "gl_Position"
                    w.line(f"{p} = vec4({p}.x, -{p}.y, ({p}.z + {p}.w) * 0.5, {p}.w);")
            else:
                w.line(f"{call};")
        else:
            size, gid = taken.fresh("size"), taken.fresh("gid")
            w.line(f"uvec3 {size} = gl_NumWorkGroups * gl_WorkGroupSize;")
            w.line(f"uvec3 {gid} = gl_GlobalInvocationID;")
            index = f"{gid}.x + {gid}.y * {size}.x + {gid}.z * {size}.x * {size}.y"
            w.line(f"{g.io['out_data']}.data[{index}] = {call};")
        w.dedent()
        w.line("}")

    def stage_input(self) -> str | None:
        """The constructor of the entry's input struct from the stage's inputs."""
        if self.e.input is None:
            return None
        t = self.e.input.type
        if not isinstance(t, StructType):
            raise ValueError(f"entry {self.e.name}: stage input of type {t} is not a struct")
        builtins = self.d.stage_builtins[self.e.stage.value]
        args = []
        for f in t.fields:
            if f.builtin is None:
                if self.e.stage is ir.Stage.COMPUTE:
                    raise ValueError(f"compute input {t.name}.{f.name} is not a built-in")
                args.append(self.g.io["in:" + f.name])
                continue
            if f.builtin not in builtins:
                raise ValueError(f"built-in {f.builtin!r} is not a {self.e.stage.value} input in GLSL")
            var, var_type = builtins[f.builtin]
            # convert where the language's type differs (gl_VertexID is an int, say)
            args.append(var if self.type(f.type) == var_type else f"{self.type(f.type)}({var})")
        return f"{self.type(t)}({', '.join(args)})"


# ---------------------------------------------------------------------------------------------
# Entry points


def emit_glsl(program: ir.Program, entry: str, profile: str, analyses: Analyses | None = None) -> Emitted:
    """GLSL for one entry point of `program` under `profile` (`glsl330`, `glsl450`, `gles300`);
    `analyses`: the compile's shared analyses (see `common.Analyses`), or None for fresh ones.

    Raises `ShaderkitError` (`E090`) for a compute entry on a profile without compute shaders.
    """
    d = dialect(profile)
    ep = program.entry(entry)
    if ep.stage is ir.Stage.COMPUTE and not d.profile.compute:
        raise ShaderkitError(
            [
                Diagnostic(
                    "E090",
                    f"compute entry point '{ep.name}' can not be compiled for {profile}: "
                    f"{profile} has no compute shaders",
                    ep.span,
                    hint="compile compute entry points for glsl450 or wgsl",
                )
            ]
        )
    return _GlslWriter(program, ep, d, analyses_for(program, analyses)).emit()


def emit_glsl_all(program: ir.Program, profile: str, analyses: Analyses | None = None) -> dict[str, Emitted]:
    """Every entry point the profile can compile, by entry name (compute skipped where absent)."""
    d, analyses = dialect(profile), analyses_for(program, analyses)
    return {
        e.name: emit_glsl(program, e.name, profile, analyses)
        for e in program.entry_points
        if e.stage is not ir.Stage.COMPUTE or d.profile.compute
    }
