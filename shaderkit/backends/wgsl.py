"""The WGSL backend: one module holding every entry point of a `Program`.

The writer walks the typed IR and spells it through `targets/wgsl.toml`. What WGSL cannot say
directly is rewritten here, each rewrite next to the node it serves:
- no swizzle stores: `v.xz = w` becomes a whole-vector store `v = vec3<f32>(w.x, v.y, w.y)`;
- Python's `//` and `%`, and GLSL's `mod`, go through small helpers (WGSL `%` truncates);
- `m + s`, `-m`, `m / s`, `select` on matrices/structs are spelled column- or field-wise;
- shift amounts are `u32`, scalars are splatted where WGSL wants equal shapes, vector `==` is
  reduced with `all`/`any`;
- `bool` uniforms are `u32` and `mat2` uniforms are two `vec2` members (same bytes; naga's
  GLSL output misplaces a uniform mat2), and signed `%` is never emitted (undefined for
  negative operands once naga has translated it to GLSL, or to SPIR-V on some drivers);
- parameters are immutable in WGSL, so an assigned parameter is copied into a `var`;
- WGSL's block scoping is stricter than Python's: a local read outside the block that
  declared it is hoisted to the top of the function.

Layout of the module: structs, resources, generated helpers, user helpers, entry bodies
(`<entry>_body`), then the `@vertex`/`@fragment`/`@compute` wrappers named as the entries.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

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
from shaderkit.backends.namer import NamePolicy, Namer, suffix_underscores
from shaderkit.backends.text_safety import comment_text
from shaderkit.diagnostics import NO_SPAN, Span
from shaderkit.ir.layout import wgsl_align_size
from shaderkit.ir.nodes import (
    Assign,
    Binary,
    BinaryOp,
    Break,
    BuiltinCall,
    Call,
    Construct,
    Continue,
    Convert,
    Declare,
    Discard,
    EntryPoint,
    Expr,
    FieldAccess,
    ForRange,
    Function,
    If,
    Index,
    Literal,
    Local,
    Program,
    Return,
    Select,
    Stage,
    StageInput,
    Stmt,
    Swizzle,
    TextureRef,
    Unary,
    UnaryOp,
    UniformBlock,
    UniformRef,
    While,
)
from shaderkit.ir.scalars import f32  # pure Python: no NumPy import to emit WGSL
from shaderkit.ir.types import (
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    TextureType,
    Type,
    Vector,
    VoidType,
    width,
)
from shaderkit.ir.walk import BodyFacts, expressions, lvalue_root, statements
from shaderkit.targets import load_table

__all__ = ["emit_wgsl", "wgsl_interface_names", "wgsl_name_is_free", "wgsl_type"]

_LETTERS = "xyzw"

# Precedence levels of the WGSL expression grammar (`common.parenthesise`: higher binds tighter).
P_LOGIC, P_BIT, P_REL, P_SHIFT, P_ADD, P_MUL, P_UNARY, P_PRIMARY = range(8)
# A comparison with `<`/`>` inside an argument list can be read as a template list
# (`vec2<bool>(a < b, c > d)` parses as `a<b, c>`), so those are parenthesised there.
_ANGLE_OPS = frozenset({"<", "<=", ">", ">="})
# Operators `binary` writes its own way: as calls (pow, the floor helpers), and vector equality.
_CALL_OPS = (BinaryOp.FLOOR_DIV, BinaryOp.FLOOR_MOD, BinaryOp.POW)
_EQUALITY_OPS = (BinaryOp.EQ, BinaryOp.NE)


@cache
def _table() -> dict:
    return load_table("wgsl")


@cache
def _binary_spellings() -> dict[str, tuple[str, str, bool]]:
    """The table's binary operators: IR op name -> (WGSL spelling, precedence class, whether
    WGSL wants both operands of one shape)."""
    mixed = _table()["capabilities"]["mixed_scalar_vector"]
    out = {}
    for op, entry in _table()["binary"].items():
        spelled, cls = entry["op"], entry["class"]
        out[op] = (spelled, cls, spelled not in mixed or cls in ("shift", "bit", "logic", "rel"))
    return out


@cache
def _reserved() -> frozenset[str]:
    names = _table()["reserved"]
    return frozenset(names["keywords"]) | frozenset(names["reserved"])


@cache
def _taboo() -> frozenset[str]:
    """Names a user variable or function must not take (reserved + what we emit)."""
    return _reserved() | frozenset(_table()["reserved"]["predeclared"])


def wgsl_name_is_free(name: str) -> bool:
    """True when `name` can be used as a WGSL variable or function name unchanged."""
    return Namer(_module_names()).is_free(name)


def _legalise(name: str) -> str:
    """WGSL reserves a leading double underscore, and `_` alone is not a name."""
    if name.startswith("__"):
        return "u" + name
    return "_v" if name == "_" else name


@cache
def _module_names() -> NamePolicy:
    """Module-scope and local names: no keyword, reserved word, or predeclared name."""
    return NamePolicy(_taboo(), _legalise, suffix_underscores)


@cache
def _field_names() -> NamePolicy:
    """Struct members: only keywords and reserved words are out (members have their own scope)."""
    return NamePolicy(_reserved(), _legalise, suffix_underscores)


# ---------------------------------------------------------------------------------------------
# Types and literals


def _scalar_name(kind: Kind) -> str:
    return _table()["types"][kind.value]


def wgsl_type(t: Type, *, uniform: bool = False) -> str:
    """The WGSL spelling of `t`; `uniform=True` spells bools as they are stored in a buffer."""
    ty = _table()["types"]
    if isinstance(t, Scalar):
        if uniform and t.kind is Kind.BOOL:
            return ty["uniform_bool"]
        return _scalar_name(t.kind)
    if isinstance(t, Vector):
        scalar = ty["uniform_bool"] if uniform and t.kind is Kind.BOOL else _scalar_name(t.kind)
        return ty["vector"].format(n=t.size, scalar=scalar)
    if isinstance(t, Matrix):
        return ty["matrix"].format(n=t.size)
    if isinstance(t, StructType):
        return t.name  # replaced by the module's (possibly renamed) struct name
    if isinstance(t, TextureType):
        return ty["texture"]
    raise TypeError(f"{t} has no WGSL spelling")


def _type_tag(t: Type) -> str:
    tag = _table()["types"]["tag"]
    if isinstance(t, Scalar):
        return tag[t.kind.value]
    if isinstance(t, Vector):
        return tag["vector"].format(n=t.size, s=t.kind.value[0])
    if isinstance(t, Matrix):
        return tag["matrix"].format(n=t.size)
    raise TypeError(f"{t} has no helper tag")


def _float_text(value: float) -> str:
    """The shortest decimal that reads back (through f64, as naga does) as the same f32."""
    x = f32(float(value))  # beyond f32's range rounds to infinity, as WGSL would
    if math.isfinite(x):
        # repr() of the shortest double spells it as Python would: 240.0, 0.031, 1e-05, 1e+20
        return repr(float(shortest_float32(x)[1]))
    lit = _table()["literals"]
    if math.isnan(x):
        return lit["nan"]
    return lit["inf"] if x > 0 else lit["neg_inf"]


def _int_text(value: int, kind: Kind) -> str:
    lit = _table()["literals"]
    if kind is Kind.UINT:
        return lit["uint"].format(value % 2**32)
    v = (value + 2**31) % 2**32 - 2**31  # integers wrap at 32 bits
    if v == -(2**31):
        return lit["int_min"]
    return lit["int"].format(v)


def _scalar_literal(value: bool | int | float, kind: Kind) -> str:
    if kind is Kind.BOOL:
        return _table()["literals"]["true" if value else "false"]
    if kind is Kind.FLOAT:
        return _float_text(float(value))
    return _int_text(int(value), kind)


# ---------------------------------------------------------------------------------------------
# Names


# ---------------------------------------------------------------------------------------------
# Expressions as text


class _E(NamedTuple):
    text: str
    prec: int
    op: str = ""  # the top-level operator spelling, for chaining and template safety


def _wrap(e: _E, min_prec: int) -> str:
    return parenthesise(e.text, e.prec, min_prec)


def _arg(e: _E) -> str:
    return f"({e.text})" if e.op in _ANGLE_OPS else e.text


def _primary(text: str) -> _E:
    return _E(text, P_PRIMARY)


def _call(fn: str, args: list[_E]) -> _E:
    return _primary(f"{fn}({', '.join([_arg(a) for a in args])})")


def _is_simple(e: Expr) -> bool:
    """Cheap, side-effect-free reads that may be written more than once."""
    if isinstance(e, (Literal, Local, UniformRef, StageInput)):
        return True
    if isinstance(e, (FieldAccess, Swizzle)):
        return _is_simple(e.base)
    if isinstance(e, Index):
        return _is_simple(e.base) and isinstance(e.index, (Literal, Local))
    return False


def _locals_in(e: Expr) -> Iterator[str]:
    """Every Local name read by `e`."""
    return (x.name for x in expressions(e) if isinstance(x, Local))


def _assigned_in(body: list[Stmt]) -> set[str]:
    """Roots of every assignment in `body` (nested blocks included)."""
    out: set[str] = set()
    for s in statements(body):
        if isinstance(s, Assign):
            root = lvalue_root(s.target)
            if root is not None:
                out.add(root)
    return out


def _ends_with_return(body: list[Stmt]) -> bool:
    if not body:
        return False
    last = body[-1]
    if isinstance(last, Return):
        return True
    if isinstance(last, If):
        return _ends_with_return(last.then) and _ends_with_return(last.orelse)
    return False


# ---------------------------------------------------------------------------------------------
# Scope analysis: which Declares become `let`, `var`, or plain assignments to a hoisted `var`


@dataclass
class _Scopes:
    mode: dict[int, str]  # id(Declare) -> "let" | "var" | "assign"
    hoisted: dict[str, Type]  # names declared once at the top of the function
    assigned: set[str]  # every assigned root (params included)


def _analyze(body: list[Stmt], params: list[str], facts: BodyFacts) -> _Scopes:
    declared_types = facts.declared_types
    assigned = set(facts.assigned)
    hoisted: set[str] = set()
    redeclared: set[int] = set()
    decls: list[Declare] = []
    visible = set(params)  # the names the enclosing blocks have declared so far

    def block(stmts: list[Stmt], loop_var: str | None = None) -> None:
        opened = [loop_var] if loop_var is not None and loop_var not in visible else []
        visible.update(opened)
        for s in stmts:
            for name in facts.local_reads[id(s)]:
                if name in declared_types and name not in visible:
                    hoisted.add(name)  # read outside the block that declared it
            if isinstance(s, Declare):
                decls.append(s)
                if s.name in visible:
                    # Python has one variable per name per function: a second declaration
                    # is an assignment, not a WGSL shadowing declaration.
                    redeclared.add(id(s))
                    assigned.add(s.name)
                else:
                    visible.add(s.name)
                    opened.append(s.name)
            elif isinstance(s, If):
                block(s.then)
                block(s.orelse)
            elif isinstance(s, ForRange):
                block(s.body, s.var)
            elif isinstance(s, While):
                block(s.body)
        visible.difference_update(opened)  # out of scope again

    block(body)
    mode: dict[int, str] = {}
    for d in decls:
        if d.name in hoisted or id(d) in redeclared:
            mode[id(d)] = "assign"
        elif d.name in assigned or d.value is None:
            mode[id(d)] = "var"
        else:
            mode[id(d)] = "let"
    return _Scopes(mode, {n: declared_types[n] for n in sorted(hoisted)}, assigned)


# ---------------------------------------------------------------------------------------------
# The module writer


class _Module:
    def __init__(self, program: Program, analyses: Analyses) -> None:
        self.p = program
        self.a = analyses
        self.table = _table()
        self.names = Namer(_module_names())
        self.struct_names: dict[str, str] = {}
        self.field_names: dict[tuple[str, str], str] = {}
        # uniform mat2 fields stored as two vec2 members (see targets/wgsl.toml)
        self.columns: dict[tuple[str, str], list[str]] = {}
        self.uniform_structs: set[str] = {u.type.name for u in program.uniforms} | {
            u.name for u in program.uniforms
        }
        self.instances: dict[str, str] = {}  # UniformBlock.name -> WGSL instance name
        self.textures: dict[str, tuple[str, str]] = {}  # texture -> (var, sampler var)
        self.functions: dict[str, str] = {}
        self.bodies: dict[str, str] = {}
        self.entries: dict[str, str] = {}
        self.out_data: dict[str, str] = {}  # WGSL element type -> storage variable
        self.helpers: dict[str, tuple[str, Emitted]] = {}  # key -> (name, text)
        self.type_names: dict[Type, str] = {}  # `wgsl_type`, once per type: asked for ~every node
        self.float_text = FloatTexts(_float_text)  # the module's float literals, spelled once each
        self._claim_names()

    # -- naming -------------------------------------------------------------------------------
    def _claim_names(self) -> None:
        p, iface = self.p, self.table["interface"]
        # Interface names first (engines bind by these), then user declarations.
        for e in p.entry_points:
            self.entries[e.name] = self.names.claim(e.name)
        for u in p.uniforms:
            self.struct_names[u.type.name] = self.struct_names[u.name] = self.names.claim(u.name)
            self.instances[u.name] = self.names.claim(u.instance)
        for t in p.textures:
            var = self.names.claim(t.name)
            self.textures[t.name] = (var, self.names.claim(iface["texture_sampler"].format(name=var)))
        for e in p.entry_points:
            if e.stage is Stage.COMPUTE:
                elem = wgsl_type(e.return_type)
                if elem not in self.out_data:
                    base = iface["compute_output"]
                    want = base if not self.out_data else f"{base}_{_type_tag(e.return_type)}"
                    self.out_data[elem] = self.names.claim(want)
        for s in p.structs:
            if s.name not in self.struct_names:
                self.struct_names[s.name] = self.names.claim(s.name)
        for e in p.entry_points:
            self.bodies[e.name] = self.names.claim(iface["entry_body"].format(name=self.entries[e.name]))
        for f in p.functions:
            self.functions[f.name] = self.names.claim(f.name)
        split = self.table["capabilities"]["uniform_mat2_as_columns"]
        for s in self._all_structs():
            names = Namer(_field_names())
            fields = names.claim_all([f.name for f in s.fields])
            for f in s.fields:
                self.field_names[(s.name, f.name)] = fields[f.name]
            if split and s.name in self.uniform_structs:
                for f in s.fields:
                    if isinstance(f.type, Matrix) and f.type.size == 2:
                        base = fields[f.name]
                        self.columns[(s.name, f.name)] = [names.claim(f"{base}_col{c}") for c in range(2)]

    def _all_structs(self) -> list[StructType]:
        seen: dict[str, StructType] = {}
        for u in self.p.uniforms:
            seen.setdefault(u.type.name, u.type)
        for s in self.p.structs:
            seen.setdefault(s.name, s)
        return list(seen.values())

    def type(self, t: Type, *, uniform: bool = False) -> str:
        if isinstance(t, StructType):
            return self.struct_names.get(t.name, t.name)
        if uniform:
            return wgsl_type(t, uniform=True)
        spelled = self.type_names.get(t)
        if spelled is None:
            spelled = self.type_names[t] = wgsl_type(t)
        return spelled

    def field(self, struct: Type, name: str) -> str:
        if isinstance(struct, StructType):
            return self.field_names.get((struct.name, name), name)
        return name

    def stored_as(self, struct: Type, field: str, t: Type) -> str | None:
        """How a uniform field differs from its value type in memory: "u32", "columns" or None."""
        if not self.is_uniform_struct(struct):
            return None
        if _has_bool(t):
            return "u32"
        if isinstance(struct, StructType) and (struct.name, field) in self.columns:
            return "columns"
        return None

    def is_uniform_struct(self, t: Type) -> bool:
        return isinstance(t, StructType) and (t.kind is StructKind.UNIFORMS or t.name in self.uniform_structs)

    def zero(self, t: Type) -> str:
        """The zero value of `t`, spelled so it needs no inference."""
        if isinstance(t, Scalar):
            return _scalar_literal(False if t.kind is Kind.BOOL else 0, t.kind)
        return f"{self.type(t)}()"

    def zero_u(self, t: Type) -> str:
        """The zero a stored-as-u32 bool (or bvecN) uniform field compares against."""
        return self.zero(_uint_shape(t))

    def splat(self, value: str, t: Type) -> str:
        return value if isinstance(t, Scalar) else f"{self.type(t)}({value})"

    # -- generated helpers --------------------------------------------------------------------
    def helper(self, kind: str, t: Type, *extra: Type) -> str:
        """The name of generated helper `kind` for type `t`, emitting it on first use."""
        key = "/".join([kind, str(t), *map(str, extra)])
        if key in self.helpers:
            return self.helpers[key][0]
        prefix = self.table["interface"]["helper_prefix"]
        tag = _type_tag(t) if not extra else f"{_type_tag(extra[0])}_to_{_type_tag(t)}"
        name = self.names.claim(f"{prefix}{kind}_{tag}")
        w = Writer()
        getattr(self, f"_helper_{kind}")(w, name, t, *extra)
        w.line()
        self.helpers[key] = (name, w.finish())
        return name

    def _helper_floor_div(self, w: Writer, name: str, t: Type) -> None:
        ty, z = self.type(t), self.zero(t)
        w.line("// Python floor division: the truncating quotient, less one when the signs differ")
        w.line(f"fn {name}(a: {ty}, b: {ty}) -> {ty} {{")
        w.indent()
        w.line(f"let q: {ty} = a / b;")
        w.line(f"let r: {ty} = a - b * q;  // a % b; see the note in _helper_floor_mod")
        w.line(f"return select(q, q - {_int_text(1, Kind.INT)}, (r != {z}) & ((r < {z}) != (b < {z})));")
        w.dedent()
        w.line("}")

    def _helper_floor_mod(self, w: Writer, name: str, t: Type) -> None:
        ty = self.type(t)
        kind = t.kind if isinstance(t, (Scalar, Vector)) else Kind.FLOAT
        if kind is Kind.FLOAT:
            w.line("// floor modulo (Python %, GLSL mod): WGSL's float % truncates")
            w.line(f"fn {name}(a: {ty}, b: {ty}) -> {ty} {{")
            w.indent()
            w.line("return a - b * floor(a / b);")
        else:
            z = self.zero(t)
            # Signed `%` is spelled out: naga's GLSL output passes `%` through (undefined for
            # negative operands in GLSL) and OpSRem is undefined for them on Vulkan without
            # VK_KHR_maintenance8 (gfx-rs/wgpu#8191, #9687). `/` truncates everywhere.
            w.line("// Python modulo: the result takes the divisor's sign")
            w.line(f"fn {name}(a: {ty}, b: {ty}) -> {ty} {{")
            w.indent()
            w.line(f"let r: {ty} = a - b * (a / b);")
            w.line(f"return select(r, r + b, (r != {z}) & ((r < {z}) != (b < {z})));")
        w.dedent()
        w.line("}")

    def _helper_diag(self, w: Writer, name: str, t: Type) -> None:
        assert isinstance(t, Matrix)
        ty, n = self.type(t), t.size
        zero = _float_text(0.0)
        cols = [
            f"{self.type(t.column)}({', '.join('s' if r == c else zero for r in range(n))})" for c in range(n)
        ]
        w.line(f"fn {name}(s: f32) -> {ty} {{")
        w.indent()
        w.line(f"return {ty}({', '.join(cols)});")
        w.dedent()
        w.line("}")

    def _helper_resize(self, w: Writer, name: str, t: Type, src: Type) -> None:
        # GLSL's matN(matM): the top-left block, extended with the identity.
        assert isinstance(t, Matrix) and isinstance(src, Matrix)
        n, m = t.size, src.size
        cols = []
        for c in range(n):
            parts: list[str] = []
            if c < m:
                parts.append(f"m[{c}]" if m == n else (f"m[{c}].{_LETTERS[:n]}" if m > n else f"m[{c}]"))
                parts += [_float_text(0.0)] * max(0, n - m)
            else:
                parts = [_float_text(1.0 if r == c else 0.0) for r in range(n)]
            cols.append(
                parts[0] if len(parts) == 1 and m >= n else f"{self.type(t.column)}({', '.join(parts)})"
            )
        w.line(f"fn {name}(m: {self.type(src)}) -> {self.type(t)} {{")
        w.indent()
        w.line(f"return {self.type(t)}({', '.join(cols)});")
        w.dedent()
        w.line("}")

    # -- module sections ----------------------------------------------------------------------
    def emit(self) -> Emitted:
        p = self.p
        parts: list[Emitted] = []
        head = Writer()
        # no option values or folders here: variants with the same code must emit the same text
        # (they dedupe by content); the options are in the reflection and the manifest
        # (the file and effect names are outside text: comment_text keeps them inside the comment)
        source, effect = comment_text(Path(p.path).name), comment_text(p.effect)
        head.line(f"// Generated by shaderkit from {source} (effect '{effect}'); do not edit.")
        parts.append(head.finish())
        for s in p.structs:
            if s.name not in self.uniform_structs:
                parts.append(self._struct(s))
        for u in p.uniforms:
            parts.append(self._uniform_block(u))
        res = Writer()
        for t in p.textures:
            var, smp = self.textures[t.name]
            res.line(
                f"@group(0) @binding({t.wgsl_texture_binding}) var {var}: {self.table['types']['texture']};",
                t.span,
            )
            res.line(
                f"@group(0) @binding({t.wgsl_sampler_binding}) var {smp}: {self.table['types']['sampler']};",
                t.span,
            )
        if self.out_data:
            binding = self._out_binding()
            for elem, var in self.out_data.items():
                res.line(f"@group(0) @binding({binding}) var<storage, read_write> {var}: array<{elem}>;")
        if p.textures or self.out_data:
            res.line()
            parts.append(res.finish())
        code: list[Emitted] = []
        for f in p.functions:
            code.append(self._function(f))
        for e in p.entry_points:
            code.append(self._entry_body(e))
        for e in p.entry_points:
            code.append(self._wrapper(e))
        # helpers are known only once the code is written; they go before it
        parts += [h for _, h in self.helpers.values()]
        parts += code
        return _join(parts)

    def _out_binding(self) -> int:
        binding = len(self.p.uniforms) + 2 * len(self.p.textures)
        used = {u.binding for u in self.p.uniforms}
        for t in self.p.textures:
            used |= {t.wgsl_texture_binding, t.wgsl_sampler_binding}
        if binding in used:
            raise ValueError(
                f"out_data binding {binding} (len(uniforms) + 2 * len(textures)) is already used"
            )
        return binding

    def _struct(self, s: StructType) -> Emitted:
        w = Writer()
        w.line(f"struct {self.struct_names[s.name]} {{")
        w.indent()
        location = 0
        io_builtins = self.table["io_builtins"]
        for i, f in enumerate(s.fields):
            attrs = ""
            if f.builtin is not None:
                attrs = f"@builtin({io_builtins.get(f.builtin, f.builtin)}) "
            elif s.kind is StructKind.ATTRIBUTES:
                # vertex inputs: location = field index (docs/conventions.md)
                attrs = f"@location({i}) "
            elif s.kind is StructKind.VARYINGS:
                attrs = f"@location({location}) "
                location += 1
                if isinstance(f.type, (Scalar, Vector)) and f.type.kind in (Kind.INT, Kind.UINT):
                    attrs += self.table["interface"]["flat_attribute"] + " "
            w.line(f"{attrs}{self.field_names[(s.name, f.name)]}: {self.type(f.type)},")
        w.dedent()
        w.line("}")
        w.line()
        return w.finish()

    def _uniform_block(self, u: UniformBlock) -> Emitted:
        w = Writer()
        name = self.struct_names[u.name]
        w.line(f"struct {name} {{", u.span)
        w.indent()
        # Natural WGSL layout, checked against the IR's offsets. Where they differ, explicit u32
        # members pad the gap: they land at the same offsets in std140 too, where `@size` is
        # dropped by naga's GLSL output (the wgpu GL adapter).
        members: list[tuple[str, Span]] = []  # one line per WGSL member
        taken = {self.field_names.get((u.type.name, f.name), f.name) for f in u.fields}
        pads = 0
        pos = 0
        for f in u.fields:
            align, size = wgsl_align_size(f.type)
            natural = -(-pos // align) * align
            if f.wgsl_offset != natural:
                if f.wgsl_offset < natural or f.wgsl_offset % align or (f.wgsl_offset - pos) % 4:
                    raise ValueError(
                        f"uniform {u.name}.{f.name}: offset {f.wgsl_offset} is not reachable in WGSL"
                    )
                for _ in range(pos, f.wgsl_offset, 4):
                    pad = f"_pad{pads}"
                    while pad in taken:
                        pad += "_"
                    taken.add(pad)
                    pads += 1
                    members.append((f"{pad}: u32,  // padding to the IR's offset", u.span))
            fname = self.field_names.get((u.type.name, f.name), f.name)
            cols = self.columns.get((u.type.name, f.name))
            if cols is not None:
                # same bytes as mat2x2<f32> (two 8-aligned vec2), but naga's GLSL output lays
                # a uniform mat2 out with std140's 16-byte column stride (gfx-rs/wgpu#4371)
                col_t = self.type(Vector(Kind.FLOAT, 2))
                members.append((f"{cols[0]}: {col_t},  // {fname}: mat2x2<f32>, by columns", f.span))
                members.append((f"{cols[1]}: {col_t},", f.span))
            else:
                note = "  // bool, read as != 0u" if _has_bool(f.type) else ""
                members.append((f"{fname}: {self.type(f.type, uniform=True)},{note}", f.span))
            pos = f.wgsl_offset + size
        for text, span in members:
            w.line(text, span)
        w.dedent()
        w.line("}", u.span)
        w.line(f"@group(0) @binding({u.binding}) var<uniform> {self.instances[u.name]}: {name};", u.span)
        w.line()
        return w.finish()

    def _function(self, f: Function) -> Emitted:
        fw = _FnWriter(self, [(p.name, p.type, p.span) for p in f.params], f.body, f.return_type)
        ret = "" if isinstance(f.return_type, VoidType) else f" -> {self.type(f.return_type)}"
        return fw.emit(self.functions[f.name], ret, f.span)

    def _entry_body(self, e: EntryPoint) -> Emitted:
        params = [] if e.input is None else [(e.input.name, e.input.type, e.input.span)]
        fw = _FnWriter(self, params, e.body, e.return_type)
        ret = "" if isinstance(e.return_type, VoidType) else f" -> {self.type(e.return_type)}"
        return fw.emit(self.bodies[e.name], ret, e.span)

    def _wrapper(self, e: EntryPoint) -> Emitted:
        w = Writer()
        name, body = self.entries[e.name], self.bodies[e.name]
        local = self.names.child()  # wrapper locals must not shadow what it calls
        args: list[str] = []
        params: list[str] = []
        if e.input is not None:
            pin = local.claim("input")
            params.append(f"{pin}: {self.type(e.input.type)}")
            args.append(pin)
        call = f"{body}({', '.join(args)})"
        sp = e.span
        if e.stage is Stage.VERTEX:
            w.line("@vertex", sp)
            ret_t = self.type(e.return_type)
            w.line(f"fn {name}({', '.join(params)}) -> {ret_t} {{", sp)
            w.indent()
            pos = _position_field(e.return_type)
            if pos is None:
                w.line(f"return {call};", sp)
            else:
                out, p = local.claim("output"), local.claim("p")
                fld = self.field(e.return_type, pos)
                w.line(f"var {out}: {ret_t} = {call};", sp)
                # GL clip space -> WebGPU: y down the target's rows, z from [-1, 1] to [0, 1]
                w.line(f"let {p}: vec4<f32> = {out}.{fld};", sp)
                w.line(f"{out}.{fld} = vec4<f32>({p}.x, -{p}.y, ({p}.z + {p}.w) / 2.0, {p}.w);", sp)
                w.line(f"return {out};", sp)
        elif e.stage is Stage.FRAGMENT:
            w.line("@fragment", sp)
            loc = self.table["interface"]["fragment_output_location"]
            w.line(f"fn {name}({', '.join(params)}) -> @location({loc}) {self.type(e.return_type)} {{", sp)
            w.indent()
            w.line(f"return {call};", sp)
        else:
            self._compute_wrapper(w, e, local, params, call)
        w.dedent()
        w.line("}", sp)
        w.line()
        return w.finish()

    def _compute_wrapper(self, w: Writer, e: EntryPoint, local: Namer, params: list[str], call: str) -> None:
        sp = e.span
        x, y, z = e.workgroup_size
        uvec3 = self.type(Vector(Kind.UINT, 3))
        builtins = {}
        if e.input is not None and isinstance(e.input.type, StructType):
            pin = params[0].split(":")[0]
            builtins = {
                f.builtin: f"{pin}.{self.field(e.input.type, f.name)}"
                for f in e.input.type.fields
                if f.builtin
            }
        # The linear index needs these two; take them from the user's struct when it has them
        # (WGSL forbids the same builtin twice on one entry point).
        for b in ("global_invocation_id", "num_workgroups"):
            if b not in builtins:
                v = local.claim(b)
                params.append(f"@builtin({b}) {v}: {uvec3}")
                builtins[b] = v
        w.line(f"@compute @workgroup_size({x}, {y}, {z})", sp)
        w.line(f"fn {self.entries[e.name]}({', '.join(params)}) {{", sp)
        w.indent()
        size, gid = local.claim("size"), local.claim("gid")
        wg = ", ".join(_int_text(v, Kind.UINT) for v in (x, y, z))
        w.line(f"let {size}: {uvec3} = {builtins['num_workgroups']} * {uvec3}({wg});", sp)
        w.line(f"let {gid}: {uvec3} = {builtins['global_invocation_id']};", sp)
        out = self.out_data[wgsl_type(e.return_type)]
        index = f"{gid}.x + {gid}.y * {size}.x + {gid}.z * {size}.x * {size}.y"
        w.line(f"{out}[{index}] = {call};", sp)


def _uint_shape(t: Type) -> Type:
    return Scalar(Kind.UINT) if isinstance(t, Scalar) else Vector(Kind.UINT, width(t))


def _has_bool(t: Type) -> bool:
    return isinstance(t, (Scalar, Vector)) and t.kind is Kind.BOOL


def _position_field(t: Type) -> str | None:
    if isinstance(t, StructType):
        for f in t.fields:
            if f.builtin == "position":
                return f.name
    return None


def _join(parts: list[Emitted]) -> Emitted:
    lines: list[str] = []
    spans: list[Span | None] = []
    for part in parts:
        text = part.text[:-1] if part.text.endswith("\n") else part.text
        lines += text.split("\n")
        spans += part.source_map
    # no trailing blank line
    while lines and lines[-1] == "":
        lines.pop()
        spans.pop()
    return Emitted("\n".join(lines) + "\n", spans)


# ---------------------------------------------------------------------------------------------
# Functions: statements and expressions


class _FnWriter:
    def __init__(
        self,
        mod: _Module,
        params: list[tuple[str, Type, Span]],
        body: list[Stmt],
        return_type: Type,
    ) -> None:
        self.m = mod
        self.body = body
        self.return_type = return_type
        self.w = Writer()
        facts = mod.a.facts(body)
        self.scopes = _analyze(body, [p[0] for p in params], facts)
        self.names = mod.names.child()
        self.params: list[tuple[str, str, Type, Span]] = []  # (wgsl param, local, type, span)
        self.local = self.names.claim_all(list(dict.fromkeys([p[0] for p in params] + facts.declared)))
        for name, t, span in params:
            mapped = self.local[name]
            pname = self.names.claim(f"{mapped}_in") if name in self.scopes.assigned else mapped
            self.params.append((pname, mapped, t, span))

    def emit(self, name: str, ret: str, span: Span) -> Emitted:
        w, m = self.w, self.m
        sig = ", ".join(f"{pn}: {m.type(t)}" for pn, _, t, _ in self.params)
        w.line(f"fn {name}({sig}){ret} {{", span)
        w.indent()
        for pname, local, t, pspan in self.params:
            if pname != local:  # WGSL parameters are immutable: copy the assigned ones
                w.line(f"var {local}: {m.type(t)} = {pname};", pspan)
        for n, t in self.scopes.hoisted.items():
            w.line(f"var {self.local[n]}: {m.type(t)};", span)
        self.block(self.body)
        if not isinstance(self.return_type, VoidType) and not _ends_with_return(self.body):
            # WGSL wants a return on every path it can see; the checker has proved the rest.
            w.line(f"return {m.zero(self.return_type)};", span)
        w.dedent()
        w.line("}", span)
        w.line()
        return w.finish()

    # -- statements ---------------------------------------------------------------------------
    def block(self, stmts: list[Stmt]) -> None:
        for s in stmts:
            self.stmt(s)

    def stmt(self, s: Stmt) -> None:
        w, m = self.w, self.m
        if isinstance(s, Declare):
            name, mode = self.local[s.name], self.scopes.mode[id(s)]
            if mode == "assign":
                value = self.expr(s.value).text if s.value is not None else m.zero(s.type)
                self.store(Local(s.name, s.type), value, s.span)
            elif s.value is None:
                w.line(f"var {name}: {m.type(s.type)};", s.span)  # WGSL zero-initialises
            else:
                w.line(f"{mode} {name}: {m.type(s.type)} = {self.expr(s.value).text};", s.span)
        elif isinstance(s, Assign):
            self.assign(s.target, s.value, s.span)
        elif isinstance(s, If):
            self.if_chain(s)
        elif isinstance(s, ForRange):
            self.for_range(s)
        elif isinstance(s, While):
            if isinstance(s.cond, Literal) and s.cond.value is True:
                w.line("loop {", s.span)
            else:
                w.line(f"while {self.expr(s.cond).text} {{", s.span)
            w.indent()
            self.block(s.body)
            w.dedent()
            w.line("}", s.span)
        elif isinstance(s, Break):
            w.line("break;", s.span)
        elif isinstance(s, Continue):
            w.line("continue;", s.span)
        elif isinstance(s, Return):
            w.line("return;" if s.value is None else f"return {self.expr(s.value).text};", s.span)
        elif isinstance(s, Discard):
            w.line("discard;", s.span)
        else:
            raise TypeError(f"unknown statement {s!r}")

    def if_chain(self, s: If) -> None:
        """`if`, then `} else if c {` for each `elif` (one line, as elif reads), then `else`;
        the closing lines carry the span of the last `if` of the chain."""
        w = self.w
        head = "if"
        while True:
            w.line(f"{head} {self.expr(s.cond).text} {{", s.span)
            w.indent()
            self.block(s.then)
            w.dedent()
            if not (len(s.orelse) == 1 and isinstance(s.orelse[0], If)):
                break
            s, head = s.orelse[0], "} else if"
        if s.orelse:
            w.line("} else {", s.span)
            w.indent()
            self.block(s.orelse)
            w.dedent()
        w.line("}", s.span)

    def for_range(self, s: ForRange) -> None:
        w = self.w
        i = self.local[s.var]
        stop = self.expr(s.stop)
        # Python evaluates `stop` once; keep it inline only when the body cannot change it.
        if not self._invariant(s.stop, s.body):
            hoisted = self.names.claim(f"{i}_stop")
            w.line(f"let {hoisted}: i32 = {stop.text};", s.span)
            stop = _primary(hoisted)
        cmp = "<" if s.step > 0 else ">"
        step = f"{'+' if s.step > 0 else '-'}= {_int_text(abs(s.step), Kind.INT)}"
        start = self.expr(s.start).text
        w.line(f"for (var {i}: i32 = {start}; {i} {cmp} {_wrap(stop, P_ADD)}; {i} {step}) {{", s.span)
        w.indent()
        self.block(s.body)
        w.dedent()
        w.line("}", s.span)

    def _invariant(self, e: Expr, body: list[Stmt]) -> bool:
        if isinstance(e, Literal):
            return True
        if not _is_simple(e):
            return False
        return not (set(_locals_in(e)) & _assigned_in(body))

    # -- assignment ---------------------------------------------------------------------------
    def assign(self, target: Expr, value: Expr, span: Span) -> None:
        if isinstance(target, Swizzle):
            self.swizzle_store(target, value, span)
        else:
            self.store(target, self.expr(value).text, span)

    def store(self, target: Expr, value: str, span: Span) -> None:
        special = self._stored_field(target)
        if special is None:
            self.w.line(f"{self.lvalue(target)} = {value};", span)
            return
        # A local copy of a uniform block keeps the buffer's representation (bools as u32,
        # mat2 as columns). A store into such a field goes through a temporary of its value type.
        m = self.m
        if special is not target:
            tmp = self.names.claim("field")
            self.w.line(f"var {tmp}: {m.type(special.type)} = {self.expr(special).text};", span)
            self.store(_replace(target, special, _Text(tmp, special.type)), value, span)
            self.store(special, tmp, span)
            return
        base = self.lvalue(special.base)
        if m.stored_as(special.base.type, special.field, special.type) == "u32":
            one = m.splat(_int_text(1, Kind.UINT), _uint_shape(special.type))
            field = m.field(special.base.type, special.field)
            self.w.line(f"{base}.{field} = select({m.zero_u(special.type)}, {one}, {value});", span)
            return
        cols = m.columns[(special.base.type.name, special.field)]  # type: ignore[union-attr]
        if not re.fullmatch(r"\w+", value):
            tmp = self.names.claim("matrix")
            self.w.line(f"let {tmp}: {m.type(special.type)} = {value};", span)
            value = tmp
        for c, col in enumerate(cols):
            self.w.line(f"{base}.{col} = {value}[{c}];", span)

    def _stored_field(self, t: Expr) -> FieldAccess | None:
        """The outermost field on the lvalue chain whose buffer form differs from its value."""
        found, above = None, None
        while isinstance(t, (FieldAccess, Swizzle, Index, _Component)):
            if isinstance(t, FieldAccess) and self.m.stored_as(t.base.type, t.field, t.type):
                # a constant column of a by-columns mat2 is a plain member
                if not (isinstance(above, Index) and self._column_member(above) is not None):
                    found = t
            above, t = t, t.base
        return found

    def swizzle_store(self, target: Swizzle, value: Expr, span: Span) -> None:
        base, comps = target.base, target.components
        while isinstance(base, Swizzle):  # `v.xz.y = s` stores to v.z
            comps = tuple(base.components[c] for c in comps)
            base = base.base
        if len(comps) == 1:
            self.store(_Component(base, comps[0]), self.expr(value).text, span)
            return
        # WGSL has no swizzle stores: rebuild the whole vector. Every read happens before the
        # store, so `v.xy = v.yx` and an indexed base (`m[i].xz = w`) stay correct.
        parts = self._components(value, len(comps))
        if parts is None:
            tmp = self.names.claim("swizzled")
            self.w.line(f"let {tmp}: {self.m.type(value.type)} = {self.expr(value).text};", span)
            scalar = isinstance(value.type, Scalar)  # `v.xy = s` splats
            parts = [tmp if scalar else f"{tmp}.{_LETTERS[k]}" for k in range(len(comps))]
        old = _wrap(self.expr(base), P_PRIMARY)
        rebuilt = [
            parts[comps.index(i)] if i in comps else f"{old}.{_LETTERS[i]}" for i in range(width(base.type))
        ]
        self.store(base, f"{self.m.type(base.type)}({', '.join(rebuilt)})", span)

    def _components(self, value: Expr, n: int) -> list[str] | None:
        """Per-component texts of `value` when they are cheap to write separately."""
        if (
            isinstance(value, Construct)
            and len(value.args) == n
            and all(isinstance(a.type, Scalar) for a in value.args)
        ):
            if all(_is_simple(a) for a in value.args):
                return [_arg(self.expr(a)) for a in value.args]
        if _is_simple(value):
            return [self.expr(_ComponentOf(value, k)).text for k in range(n)]
        return None

    def lvalue(self, t: Expr) -> str:
        if isinstance(t, _Text):
            return t.text
        if isinstance(t, _Component):
            return f"{self.lvalue(t.base)}.{_LETTERS[t.index]}"
        if isinstance(t, (Local, StageInput)):
            return self.local.get(t.name, t.name)
        if isinstance(t, FieldAccess):
            return f"{self.lvalue(t.base)}.{self.m.field(t.base.type, t.field)}"
        if isinstance(t, Index):
            col = self._column_member(t)
            if col is not None:
                return f"{self.lvalue(t.base.base)}.{col}"  # type: ignore[union-attr]
            return f"{self.lvalue(t.base)}[{self.index(t.index)}]"
        raise TypeError(f"{t!r} is not assignable")

    # -- expressions --------------------------------------------------------------------------
    def expr(self, e: Expr) -> _E:
        """`e` as WGSL text, by the writer for its class (a table, not a chain of isinstance
        checks: this runs for every node of every function)."""
        return _EXPR_WRITERS[e.__class__](self, e)

    def component_of(self, e: _ComponentOf) -> _E:
        return self.swizzle(Swizzle(e.base, (e.index,), Scalar(_kind(e.base.type))))

    def literal(self, e: Literal) -> _E:
        assert isinstance(e.type, Scalar), "literals are scalars"
        kind = e.type.kind
        text = self.m.float_text(float(e.value)) if kind is Kind.FLOAT else _scalar_literal(e.value, kind)
        return _E(text, P_UNARY if text.startswith("-") else P_PRIMARY)

    def local_ref(self, e: Local | StageInput) -> _E:
        return _primary(self.local.get(e.name, e.name))

    def uniform_ref(self, e: UniformRef) -> _E:
        return _primary(self.m.instances.get(e.block, e.block))

    def texture_ref(self, e: TextureRef) -> _E:
        return _primary(self.m.textures[e.name][0])

    def field(self, e: FieldAccess) -> _E:
        m = self.m
        base = _wrap(self.expr(e.base), P_PRIMARY)
        stored = m.stored_as(e.base.type, e.field, e.type)
        if stored == "columns":
            cols = m.columns[(e.base.type.name, e.field)]  # type: ignore[union-attr]
            return _call(m.type(e.type), [_primary(f"{base}.{c}") for c in cols])
        text = f"{base}.{m.field(e.base.type, e.field)}"
        if stored == "u32":
            return _E(f"{text} != {m.zero_u(e.type)}", P_REL, "!=")
        return _primary(text)

    def text(self, e: _Text) -> _E:
        return _primary(e.text)

    def index_expr(self, e: Index) -> _E:
        col = self._column_member(e)
        if col is not None:  # blk.m2[1] reads the member that holds column 1
            return _primary(f"{_wrap(self.expr(e.base.base), P_PRIMARY)}.{col}")  # type: ignore[union-attr]
        return _primary(f"{_wrap(self.expr(e.base), P_PRIMARY)}[{self.index(e.index)}]")

    def select_expr(self, e: Select) -> _E:
        return self.select(e.cond, self.expr(e.if_true), self.expr(e.if_false), e.type)

    def helper_call(self, e: Call) -> _E:
        return _call(self.m.functions[e.function], [self.expr(a) for a in e.args])

    def _column_member(self, e: Index) -> str | None:
        """For `u.m2[k]` with a constant k and m2 stored by columns: the member's name."""
        b = e.base
        if isinstance(b, FieldAccess) and isinstance(e.index, Literal):
            if self.m.stored_as(b.base.type, b.field, b.type) == "columns":
                cols = self.m.columns[(b.base.type.name, b.field)]  # type: ignore[union-attr]
                k = int(e.index.value)
                if 0 <= k < len(cols):
                    return cols[k]
        return None

    def index(self, i: Expr) -> str:
        # a constant index reads best bare (`m[1]`); WGSL takes the abstract int as it is
        if isinstance(i, Literal) and not isinstance(i.value, bool) and 0 <= int(i.value) < 2**31:
            return str(int(i.value))
        return self.expr(i).text

    def swizzle(self, e: Swizzle) -> _E:
        comps = e.components
        inner = e.base
        while isinstance(inner, Swizzle) and not isinstance(inner.base.type, Scalar):
            comps = tuple(inner.components[c] for c in comps)  # v.xy.x is v.x
            inner = inner.base
        base = self.expr(inner)
        letters = "".join(_LETTERS[c] for c in comps)
        if isinstance(inner.type, Scalar):  # `f.xxx`: WGSL cannot swizzle a scalar
            return base if len(letters) == 1 else _call(self.m.type(e.type), [base])
        return _primary(f"{_wrap(base, P_PRIMARY)}.{letters}")

    def unary(self, e: Unary) -> _E:
        m, t = self.m, e.type
        operand = self.expr(e.operand)
        if e.op is UnaryOp.NEG:
            if isinstance(t, Matrix):  # WGSL has no matrix negation
                return _E(f"{_wrap(operand, P_MUL)} * {_float_text(-1.0)}", P_MUL, "*")
            if isinstance(t, (Scalar, Vector)) and t.kind is Kind.UINT:  # nor unsigned negation
                return _E(f"{m.zero(t)} - {_wrap(operand, P_MUL)}", P_ADD, "-")
        spelled = self.m.table["unary"][e.op.name]
        inner = _wrap(operand, P_UNARY)
        if inner.startswith(spelled) and spelled == "-":
            inner = f"({inner})"  # `--x` would read as a decrement
        return _E(f"{spelled}{inner}", P_UNARY)

    def binary(self, e: Binary) -> _E:
        op = e.op
        lt, rt = e.left.type, e.right.type
        left, right = self.expr(e.left), self.expr(e.right)
        if op in _CALL_OPS:  # (rare: one test for the three)
            if op is BinaryOp.FLOOR_DIV:
                return self.floor_div(e, left, right)
            if op is BinaryOp.FLOOR_MOD:
                return self.floor_mod(e.type, e.left.type, e.right.type, left, right)
            return _call("pow", [self._fit(left, lt, e.type), self._fit(right, rt, e.type)])
        if op in _EQUALITY_OPS and (
            isinstance(lt, (Vector, Matrix)) or isinstance(rt, (Vector, Matrix))
        ):
            return self.vector_equality(op, left, right, lt, rt)
        if isinstance(lt, Matrix) or isinstance(rt, Matrix):
            special = self.matrix_arith(op, left, right, lt, rt, e.type)
            if special is not None:
                return special
        spelled, cls, equal_shapes = _binary_spellings()[op.name]
        if equal_shapes:  # splat a scalar next to a vector
            shape = lt if isinstance(lt, Vector) else rt
            left, right = self._fit(left, lt, shape), self._fit(right, rt, shape)
        if cls == "shift":
            right = self._as_u32(e.right, right, rt)
        return _binary_text(spelled, cls, left, right)

    def _fit(self, e: _E, t: Type, shape: Type) -> _E:
        """Splat scalar `e` (of type `t`) to a vector `shape` of the same kind."""
        if isinstance(t, Scalar) and isinstance(shape, Vector):
            return _call(self.m.type(Vector(t.kind, shape.size)), [e])
        return e

    def _as_u32(self, node: Expr, e: _E, t: Type) -> _E:
        if isinstance(t, (Scalar, Vector)) and t.kind is Kind.UINT:
            return e
        if isinstance(node, Literal):
            return _primary(_int_text(int(node.value), Kind.UINT))
        if isinstance(node, Construct) and all(isinstance(a, Literal) for a in node.args):
            # a constant vector of shift amounts: spell it unsigned directly
            lits = ", ".join(_int_text(int(a.value), Kind.UINT) for a in node.args)  # type: ignore[union-attr]
            return _primary(f"{self.m.type(Vector(Kind.UINT, width(t)))}({lits})")
        target = Scalar(Kind.UINT) if isinstance(t, Scalar) else Vector(Kind.UINT, width(t))
        return _call(self.m.type(target), [e])

    def floor_div(self, e: Binary, left: _E, right: _E) -> _E:
        t = e.type
        kind = t.kind if isinstance(t, (Scalar, Vector)) else Kind.FLOAT
        if kind is Kind.FLOAT:
            return _call("floor", [_binary_text("/", "mul", left, right)])
        if kind is Kind.UINT:
            return _binary_text("/", "mul", left, right)
        name = self.m.helper("floor_div", t)
        return _call(name, [self._fit(left, e.left.type, t), self._fit(right, e.right.type, t)])

    def floor_mod(self, t: Type, lt: Type, rt: Type, left: _E, right: _E) -> _E:
        kind = t.kind if isinstance(t, (Scalar, Vector)) else Kind.FLOAT
        if kind is Kind.UINT:
            return _binary_text("%", "mul", left, right)
        name = self.m.helper("floor_mod", t)
        return _call(name, [self._fit(left, lt, t), self._fit(right, rt, t)])

    def vector_equality(self, op: BinaryOp, left: _E, right: _E, lt: Type, rt: Type) -> _E:
        # The language's vector ==/!= yields one bool; WGSL's is component-wise.
        reduce, spelled = ("all", "==") if op is BinaryOp.EQ else ("any", "!=")
        if isinstance(lt, Matrix):
            cols = [
                _call(
                    reduce,
                    [
                        _binary_text(
                            spelled,
                            "rel",
                            _primary(f"{_wrap(left, P_PRIMARY)}[{c}]"),
                            _primary(f"{_wrap(right, P_PRIMARY)}[{c}]"),
                        )
                    ],
                )
                for c in range(lt.size)
            ]
            joined = cols[0]
            for c in cols[1:]:
                joined = _binary_text("&&" if op is BinaryOp.EQ else "||", "logic", joined, c)
            return joined
        shape = lt if isinstance(lt, Vector) else rt
        left, right = self._fit(left, lt, shape), self._fit(right, rt, shape)
        return _call(reduce, [_binary_text(spelled, "rel", left, right)])

    def matrix_arith(self, op: BinaryOp, left: _E, right: _E, lt: Type, rt: Type, t: Type) -> _E | None:
        if op is BinaryOp.MATMUL:
            return None
        both = isinstance(lt, Matrix) and isinstance(rt, Matrix)
        if op in (BinaryOp.ADD, BinaryOp.SUB) and both:
            return None
        if op is BinaryOp.MUL and not both:
            return None  # scalar * matrix is native
        if op is BinaryOp.DIV and isinstance(lt, Matrix) and isinstance(rt, Scalar):
            recip = _binary_text("/", "mul", _primary(_float_text(1.0)), right)
            return _binary_text("*", "mul", left, recip)
        # Column by column: m + s, s - m, s / m, and component-wise m * n / m / n.
        assert isinstance(t, Matrix)
        entry = self.m.table["binary"][op.name]
        spelled, cls = entry["op"], entry["class"]
        cols = []
        for c in range(t.size):
            lc = _primary(f"{_wrap(left, P_PRIMARY)}[{c}]") if isinstance(lt, Matrix) else left
            rc = _primary(f"{_wrap(right, P_PRIMARY)}[{c}]") if isinstance(rt, Matrix) else right
            cols.append(_binary_text(spelled, cls, lc, rc))
        return _call(self.m.type(t), cols)

    def select(self, cond: Expr, t: _E, f: _E, ty: Type) -> _E:
        c = self.expr(cond)
        if isinstance(ty, Matrix):  # WGSL select takes scalars and vectors only
            cols = [
                self._select_text(_primary(f"{_wrap(f, P_PRIMARY)}[{i}]"), _primary(f"{_wrap(t, P_PRIMARY)}[{i}]"), c)
                for i in range(ty.size)
            ]
            return _call(self.m.type(ty), cols)
        if isinstance(ty, StructType):
            fields = []
            for fld in ty.fields:
                name = self.m.field(ty, fld.name)
                tf, ff = _primary(f"{_wrap(t, P_PRIMARY)}.{name}"), _primary(f"{_wrap(f, P_PRIMARY)}.{name}")
                fields.append(self._select_struct_field(cond, tf, ff, fld.type))
            return _call(self.m.type(ty), fields)
        return self._select_text(f, t, c)

    def _select_struct_field(self, cond: Expr, t: _E, f: _E, ty: Type) -> _E:
        return self.select(cond, t, f, ty)

    @staticmethod
    def _select_text(f: _E, t: _E, c: _E) -> _E:
        return _call("select", [f, t, c])  # select(false_value, true_value, condition)

    def builtin(self, e: BuiltinCall) -> _E:
        m = self.m
        spec = m.table["builtins"].get(e.name)
        if spec is None:
            raise ValueError(f"built-in {e.name!r} has no WGSL spelling in targets/wgsl.toml")
        args = [self.expr(a) for a in e.args]
        if spec.startswith("@"):
            if spec == "@floor_mod":
                return self.floor_mod(e.type, e.args[0].type, e.args[1].type, args[0], args[1])
            raise ValueError(f"unknown helper {spec}")
        if "{" not in spec:
            return _call(spec, args)
        fields: dict[str, str] = {}
        for i, (node, a) in enumerate(zip(e.args, args, strict=True)):
            fields[str(i)] = _arg(a)
            if isinstance(node, TextureRef):
                fields[f"s{i}"] = m.textures[node.name][1]
            if f"{{u{i}}}" in spec:  # (only texture_size's level is converted)
                fields[f"u{i}"] = (
                    _arg(self._as_u32(node, a, node.type)) if isinstance(node.type, (Scalar, Vector)) else ""
                )
        return _primary(spec.format(*[fields[str(i)] for i in range(len(args))], **fields))

    def construct(self, e: Construct) -> _E:
        m, t = self.m, e.type
        args = [self.expr(a) for a in e.args]
        if isinstance(t, Matrix) and len(e.args) == 1:
            src = e.args[0].type
            if isinstance(src, Scalar):  # a scalar on the diagonal
                if _is_simple(e.args[0]):
                    zero = _float_text(0.0)
                    s = _arg(args[0])
                    cols = [
                        f"{m.type(t.column)}({', '.join(s if r == c else zero for r in range(t.size))})"
                        for c in range(t.size)
                    ]
                    return _primary(f"{m.type(t)}({', '.join(cols)})")
                return _call(m.helper("diag", t), args)
            if isinstance(src, Matrix):
                if src.size == t.size:
                    return args[0]
                return _call(m.helper("resize", t, src), args)
        return _call(m.type(t), args)

    def convert(self, e: Convert) -> _E:
        m, t, src = self.m, e.type, e.operand.type
        operand = self.expr(e.operand)
        dst_kind = t.kind if isinstance(t, (Scalar, Vector)) else None
        src_kind = src.kind if isinstance(src, (Scalar, Vector)) else None
        if dst_kind == src_kind:
            return operand
        if dst_kind is Kind.BOOL:  # anything -> bool is `!= 0`
            return _E(f"{_wrap(operand, P_SHIFT)} != {m.zero(src)}", P_REL, "!=")
        if src_kind is Kind.BOOL:  # bool -> number is 0 / 1
            assert dst_kind is not None
            zero = _scalar_literal(0, dst_kind)
            one = _scalar_literal(1, dst_kind)
            return _call("select", [_primary(m.splat(zero, t)), _primary(m.splat(one, t)), operand])
        return _call(m.type(t), [operand])


def _binary_text(spelled: str, cls: str, left: _E, right: _E) -> _E:
    """Join two operands under WGSL's grammar, adding only the parentheses it needs."""
    if cls == "mul":
        return _E(f"{_wrap(left, P_MUL)} {spelled} {_wrap(right, P_UNARY)}", P_MUL, spelled)
    if cls == "add":
        return _E(f"{_wrap(left, P_ADD)} {spelled} {_wrap(right, P_MUL)}", P_ADD, spelled)
    if cls == "shift":
        return _E(f"{_wrap(left, P_UNARY)} {spelled} {_wrap(right, P_UNARY)}", P_SHIFT, spelled)
    if cls == "rel":
        # operands are additive expressions; a shift beside `<`/`>` would confuse the
        # template-list scan, so shifts are parenthesised too
        return _E(f"{_wrap(left, P_ADD)} {spelled} {_wrap(right, P_ADD)}", P_REL, spelled)
    if cls == "bit":
        ltext = left.text if left.op == spelled and left.prec == P_BIT else _wrap(left, P_UNARY)
        return _E(f"{ltext} {spelled} {_wrap(right, P_UNARY)}", P_BIT, spelled)
    if cls == "logic":
        ltext = left.text if left.op == spelled and left.prec == P_LOGIC else _wrap(left, P_REL)
        return _E(f"{ltext} {spelled} {_wrap(right, P_REL)}", P_LOGIC, spelled)
    raise ValueError(cls)


@dataclass(frozen=True)
class _Component:
    """An internal lvalue: one component of a vector place."""

    base: Expr
    index: int


@dataclass(frozen=True)
class _Text:
    """An internal expression or place: already-written WGSL of a known type."""

    text: str
    type: Type
    span: Span = NO_SPAN


def _replace(t: Expr, old: Expr, new: Expr) -> Expr:
    """`t` (an lvalue chain) with the node `old` replaced by `new`."""
    if t is old:
        return new
    if isinstance(t, (FieldAccess, Swizzle, Index, _Component)):
        return replace(t, base=_replace(t.base, old, new))
    return t


@dataclass(frozen=True)
class _ComponentOf:
    """An internal expression: component `index` of vector expression `base`."""

    base: Expr
    index: int
    span: Span = NO_SPAN


def _kind(t: Type) -> Kind:
    return t.kind if isinstance(t, (Scalar, Vector)) else Kind.FLOAT


# ---------------------------------------------------------------------------------------------


_EXPR_WRITERS: ExprWriters[Callable[[_FnWriter, Any], _E]] = ExprWriters({
    _ComponentOf: _FnWriter.component_of,
    Literal: _FnWriter.literal,
    Local: _FnWriter.local_ref,
    StageInput: _FnWriter.local_ref,
    UniformRef: _FnWriter.uniform_ref,
    TextureRef: _FnWriter.texture_ref,
    FieldAccess: _FnWriter.field,
    _Text: _FnWriter.text,
    Swizzle: _FnWriter.swizzle,
    Index: _FnWriter.index_expr,
    Unary: _FnWriter.unary,
    Binary: _FnWriter.binary,
    Select: _FnWriter.select_expr,
    Call: _FnWriter.helper_call,
    BuiltinCall: _FnWriter.builtin,
    Construct: _FnWriter.construct,
    Convert: _FnWriter.convert,
})


def emit_wgsl(program: Program, analyses: Analyses | None = None) -> Emitted:
    """One WGSL module with every entry point of `program`, with a per-line source map;
    `analyses`: the compile's shared analyses (see `common.Analyses`), or None for fresh ones."""
    return _Module(program, analyses_for(program, analyses)).emit()


def wgsl_interface_names(program: Program) -> dict[str, dict[str, str]]:
    """The WGSL names of everything a runtime or engine binds, keyed by the IR's names.

    They equal the IR's names unless one collides with a WGSL keyword or reserved word
    (`type` -> `type_`); reflection should read them from here rather than assume.
    """
    m = _Module(program, Analyses(program))
    return {
        "entries": dict(m.entries),
        "bodies": dict(m.bodies),
        "textures": {t: v for t, (v, _) in m.textures.items()},
        "samplers": {t: smp for t, (_, smp) in m.textures.items()},
        "uniform_instances": dict(m.instances),
        "uniform_structs": {u.name: m.struct_names[u.name] for u in program.uniforms},
        "out_data": dict(m.out_data),  # WGSL element type -> storage variable
        "uniform_columns": {f"{s}.{f}": ",".join(c) for (s, f), c in m.columns.items()},
    }
