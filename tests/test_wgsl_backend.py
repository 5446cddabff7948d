"""The WGSL backend: hand-built IR programs covering every node kind, checked by real naga.

Each program is emitted, compared to golden text where the exact spelling matters, and run
through `validate_wgsl` (naga via wgpu: no mocks). A few compute entries are also executed on
the wgpu device and compared with Python's semantics, because a rewrite that validates can
still be wrong (floor division, swizzle stores, uniform offsets).

Golden files of the hand-built programs live in tests/golden/wgsl/ (`SHADERKIT_UPDATE_GOLDEN=1 pytest ...`
rewrites them); those of compiled effects are tests/test_snapshots.py's (tests/in -> tests/out/wgsl).
"""

from __future__ import annotations

import itertools
import math
import os
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from shaderkit.backends.common import Emitted
from shaderkit.backends.wgsl import emit_wgsl
from shaderkit.diagnostics import Span
from shaderkit.ir.layout import layout
from shaderkit.ir.nodes import (
    COMPARISONS,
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
    Param,
    Program,
    RenderState,
    Return,
    Select,
    Stage,
    StageInput,
    Stmt,
    Swizzle,
    Texture,
    TextureRef,
    Unary,
    UnaryOp,
    UniformBlock,
    UniformField,
    UniformRef,
    While,
)
from shaderkit.ir.types import (
    BOOL,
    FLOAT,
    INT,
    TEXTURE,
    UINT,
    VOID,
    Field,
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    Type,
    Vector,
)
from shaderkit.validate import naga

GOLDEN = Path(__file__).parent / "golden" / "wgsl"
UPDATE = os.environ.get("SHADERKIT_UPDATE_GOLDEN") == "1"

V2, V3, V4 = (Vector(Kind.FLOAT, n) for n in (2, 3, 4))
IV2, IV3, IV4 = (Vector(Kind.INT, n) for n in (2, 3, 4))
UV2, UV3, UV4 = (Vector(Kind.UINT, n) for n in (2, 3, 4))
BV2, BV3 = Vector(Kind.BOOL, 2), Vector(Kind.BOOL, 3)
M2, M3, M4 = Matrix(2), Matrix(3), Matrix(4)


def needs_naga() -> None:
    reason = naga.unavailable_reason()
    if reason is not None:
        pytest.skip(f"naga unavailable: {reason}")


# ---------------------------------------------------------------------------------------------
# A terse IR builder (types are inferred the way the checker would type these nodes)


class B:
    """Builds nodes whose spans say which line of an imaginary effect file they came from."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.line = 1

    def sp(self, line: int | None = None) -> Span:
        n = self.line if line is None else line
        return Span(self.path, n, 5, n, 40)

    def at(self, line: int) -> B:
        self.line = line
        return self


def lit(v: bool | int | float, t: Type | None = None) -> Literal:
    if t is None:
        t = BOOL if isinstance(v, bool) else INT if isinstance(v, int) else FLOAT
    return Literal(v, t)


def f(v: float) -> Literal:
    return Literal(float(v), FLOAT)


def u(v: int) -> Literal:
    return Literal(v, UINT)


def loc(name: str, t: Type) -> Local:
    return Local(name, t)


def fa(base: Expr, name: str) -> FieldAccess:
    st = base.type
    assert isinstance(st, StructType)
    fld = st.field(name)
    assert fld is not None, name
    return FieldAccess(base, name, fld.type)


def sw(base: Expr, letters: str) -> Swizzle:
    comps = tuple("xyzw".index(c) for c in letters)
    t = base.type
    kind = t.kind if isinstance(t, (Scalar, Vector)) else Kind.FLOAT
    return Swizzle(base, comps, Scalar(kind) if len(comps) == 1 else Vector(kind, len(comps)))


def ix(base: Expr, i: Expr | int) -> Index:
    idx = lit(i) if isinstance(i, int) else i
    t = base.type
    elem: Type = t.column if isinstance(t, Matrix) else Scalar(t.kind)  # type: ignore[union-attr]
    return Index(base, idx, elem)


def _shape_of(a: Type, b: Type) -> Type:
    return b if isinstance(a, Scalar) else a


def bin_(op: BinaryOp, a: Expr, b: Expr, t: Type | None = None) -> Binary:
    if t is None:
        if op in (BinaryOp.EQ, BinaryOp.NE, BinaryOp.AND, BinaryOp.OR):
            t = BOOL
        elif op in COMPARISONS:
            s = _shape_of(a.type, b.type)
            t = Vector(Kind.BOOL, s.size) if isinstance(s, Vector) else BOOL
        elif op is BinaryOp.MATMUL:
            if isinstance(a.type, Matrix) and isinstance(b.type, Matrix):
                t = a.type
            else:
                t = b.type if isinstance(a.type, Matrix) else a.type
        else:
            t = _shape_of(a.type, b.type) if not isinstance(a.type, Matrix) else a.type
    return Binary(op, a, b, t)


O = BinaryOp


def add(a: Expr, b: Expr) -> Binary:
    return bin_(O.ADD, a, b)


def mul(a: Expr, b: Expr) -> Binary:
    return bin_(O.MUL, a, b)


def bi(name: str, *args: Expr, t: Type | None = None) -> BuiltinCall:
    return BuiltinCall(name, tuple(args), args[0].type if t is None else t)


def con(t: Type, *args: Expr) -> Construct:
    return Construct(t, tuple(args))


def cvt(e: Expr, t: Type) -> Convert:
    return Convert(e, t)


def uniform_block(
    name: str, instance: str, fields: list[tuple[str, Type, object]], binding: int, b: B, line: int
):
    types = [t for _, t, _ in fields]
    wgsl_off, wgsl_size = layout(types, "wgsl")
    std_off, std_size = layout(types, "std140")
    st = StructType(name, tuple(Field(n, t) for n, t, _ in fields), StructKind.UNIFORMS)
    ufields = [
        UniformField(n, t, d, std_off[i], wgsl_off[i], b.sp(line + 1 + i))
        for i, (n, t, d) in enumerate(fields)
    ]
    return UniformBlock(name, instance, ufields, binding, std_size, wgsl_size, st, b.sp(line)), st


def program(name: str, structs, uniforms, textures, functions, entries, options=None) -> Program:
    return Program(
        name,
        f"{name}.py",
        options or {},
        structs,
        uniforms,
        textures,
        functions,
        entries,
        RenderState(),
        {f"{name}.py": ""},
    )


def validate(e: Emitted) -> list:
    needs_naga()
    return naga.validate_wgsl(e)


def assert_valid(e: Emitted) -> None:
    diags = validate(e)
    listing = "\n".join(f"{i + 1:4} {line}" for i, line in enumerate(e.text.splitlines()))
    assert not diags, "\n".join(f"{d.message} {d.notes}" for d in diags) + "\n" + listing


def check_golden(name: str, text: str) -> None:
    path = GOLDEN / f"{name}.wgsl"
    if not UPDATE and not path.exists():  # never written unasked: a skip here would hide a lost file
        pytest.fail(f"missing golden file {path}; run with SHADERKIT_UPDATE_GOLDEN=1 to create it")
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    assert text == path.read_text(encoding="utf-8"), f"{path} differs (SHADERKIT_UPDATE_GOLDEN=1 to accept)"


# ---------------------------------------------------------------------------------------------
# Programs


def crt_program() -> Program:
    """The CRT example of LANGUAGE.md, built by hand."""
    b = B("crt.py")
    ub, params = uniform_block(
        "Params",
        "params",
        [
            ("resolution", V2, (320.0, 240.0)),
            ("scan_strength", FLOAT, 0.35),
            ("chroma", FLOAT, 0.003),
            ("time", FLOAT, 0.0),
        ],
        0,
        b,
        8,
    )
    tex = Texture("screen", "linear", "clamp", 0, 1, 1, 2, b.sp(14))
    quad = StructType("Quad", (Field("pos", V2),), StructKind.ATTRIBUTES)
    v2f = StructType("V2F", (Field("position", V4, "position"), Field("uv", V2)), StructKind.VARYINGS)
    uv, k, p = loc("uv", V2), loc("k", V2), loc("p", V2)

    def bend(a: str, c: str) -> Expr:
        return add(f(1.0), mul(mul(sw(p, a), sw(p, a)), sw(k, c)))

    warp = Function(
        "warp",
        [Param("uv", V2), Param("k", V2)],
        V2,
        [
            Declare("p", V2, bin_(O.SUB, mul(uv, f(2.0)), f(1.0)), b.sp(24)),
            Assign(p, mul(p, con(V2, bend("y", "x"), bend("x", "y"))), b.sp(25)),
            Return(add(mul(p, f(0.5)), f(0.5)), b.sp(26)),
        ],
        b.sp(23),
        "warp",
    )
    a = StageInput("a", quad)
    vert = EntryPoint(
        "fullscreen",
        Stage.VERTEX,
        a,
        v2f,
        [
            Return(
                con(v2f, con(V4, fa(a, "pos"), f(0.0), f(1.0)), add(mul(fa(a, "pos"), f(0.5)), f(0.5))),
                b.sp(30),
            ),
        ],
        [],
        [],
        [],
        span=b.sp(29),
    )
    v, P, T = StageInput("v", v2f), UniformRef("Params", params), TextureRef("screen", TEXTURE)
    uvl = loc("uv", V2)

    def cmp(op: BinaryOp, c: str, x: float) -> Expr:
        return bin_(op, sw(uvl, c), f(x))

    def shifted(op: BinaryOp) -> Expr:
        return bin_(op, uvl, con(V2, fa(P, "chroma"), f(0.0)))

    outside = bin_(
        O.OR,
        bin_(O.OR, bin_(O.OR, cmp(O.LT, "x", 0.0), cmp(O.GT, "x", 1.0)), cmp(O.LT, "y", 0.0)),
        cmp(O.GT, "y", 1.0),
    )
    wave = bi("cos", mul(mul(sw(uvl, "y"), f(240.0)), f(math.tau)))
    frag = EntryPoint(
        "crt",
        Stage.FRAGMENT,
        v,
        V4,
        [
            Declare("uv", V2, Call("warp", (fa(v, "uv"), con(V2, f(0.031), f(0.041))), V2), b.sp(34)),
            If(outside, [Return(con(V4, f(0.0), f(0.0), f(0.0), f(1.0)), b.sp(36))], [], b.sp(35)),
            Declare("r", FLOAT, sw(bi("sample_lod", T, shifted(O.ADD), f(0.0), t=V4), "x"), b.sp(37)),
            Declare("g", FLOAT, sw(bi("sample_lod", T, uvl, f(0.0), t=V4), "y"), b.sp(38)),
            Declare("b", FLOAT, sw(bi("sample_lod", T, shifted(O.SUB), f(0.0), t=V4), "z"), b.sp(39)),
            Declare(
                "scan",
                FLOAT,
                bin_(O.SUB, f(1.0), mul(fa(P, "scan_strength"), bin_(O.SUB, f(0.5), mul(f(0.5), wave)))),
                b.sp(40),
            ),
            Return(
                con(
                    V4,
                    mul(con(V3, loc("r", FLOAT), loc("g", FLOAT), loc("b", FLOAT)), loc("scan", FLOAT)),
                    f(1.0),
                ),
                b.sp(41),
            ),
        ],
        ["Params"],
        ["screen"],
        ["warp"],
        span=b.sp(33),
    )
    return program("crt", [quad, v2f], [ub], [tex], [warp], [vert, frag], {"CURVED": True, "TAPS": 3})


CRT_WGSL = """\
// Generated by shaderkit from crt.py (effect 'crt'); do not edit.
struct Quad {
    @location(0) pos: vec2<f32>,
}

struct V2F {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

struct Params {
    resolution: vec2<f32>,
    scan_strength: f32,
    chroma: f32,
    time: f32,
}
@group(0) @binding(0) var<uniform> params: Params;

@group(0) @binding(1) var screen: texture_2d<f32>;
@group(0) @binding(2) var screen_sampler: sampler;

fn warp(uv: vec2<f32>, k: vec2<f32>) -> vec2<f32> {
    var p: vec2<f32> = uv * 2.0 - 1.0;
    p = p * vec2<f32>(1.0 + p.y * p.y * k.x, 1.0 + p.x * p.x * k.y);
    return p * 0.5 + 0.5;
}

fn fullscreen_body(a: Quad) -> V2F {
    return V2F(vec4<f32>(a.pos, 0.0, 1.0), a.pos * 0.5 + 0.5);
}

fn crt_body(v: V2F) -> vec4<f32> {
    let uv: vec2<f32> = warp(v.uv, vec2<f32>(0.031, 0.041));
    if uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let r: f32 = textureSampleLevel(screen, screen_sampler, uv + vec2<f32>(params.chroma, 0.0), 0.0).x;
    let g: f32 = textureSampleLevel(screen, screen_sampler, uv, 0.0).y;
    let b: f32 = textureSampleLevel(screen, screen_sampler, uv - vec2<f32>(params.chroma, 0.0), 0.0).z;
    let scan: f32 = 1.0 - params.scan_strength * (0.5 - 0.5 * cos(uv.y * 240.0 * 6.2831855));
    return vec4<f32>(vec3<f32>(r, g, b) * scan, 1.0);
}

@vertex
fn fullscreen(input: Quad) -> V2F {
    var output: V2F = fullscreen_body(input);
    let p: vec4<f32> = output.position;
    output.position = vec4<f32>(p.x, -p.y, (p.z + p.w) / 2.0, p.w);
    return output;
}

@fragment
fn crt(input: V2F) -> @location(0) vec4<f32> {
    return crt_body(input);
}
"""


def kitchen_program() -> Program:
    """A vertex + fragment pair touching every expression node and every built-in."""
    b = B("kitchen.py")
    attrs = StructType("Vin", (Field("pos", V3), Field("id", INT), Field("tint", V4)), StructKind.ATTRIBUTES)
    v2f = StructType(
        "Frag",
        (
            Field("position", V4, "position"),
            Field("uv", V2),
            Field("index", INT),
            Field("mask", UINT),
            Field("color", V4),
        ),
        StructKind.VARYINGS,
    )
    inner = StructType("Inner", (Field("v", V3), Field("ref", FLOAT)))
    outer = StructType("Outer", (Field("inner", inner), Field("m", M3), Field("type", INT)))
    ub, ut = uniform_block(
        "K",
        "k",
        [("scale", FLOAT, 1.0), ("m4", M4, None), ("on", BOOL, True), ("bits", BV2, (True, False))],
        0,
        b,
        3,
    )
    tex = Texture("albedo", "linear", "repeat", 0, 1, 1, 2, b.sp(9))
    T = TextureRef("albedo", TEXTURE)
    K = UniformRef("K", ut)

    # vertex: reads every attribute, writes every varying (int ones flat)
    a = StageInput("a", attrs)
    vbody: list[Stmt] = [
        Declare("o", v2f, None, b.sp(20)),
        Assign(
            fa(loc("o", v2f), "position"),
            bin_(O.MATMUL, fa(K, "m4"), con(V4, fa(a, "pos"), f(1.0))),
            b.sp(21),
        ),
        Assign(fa(loc("o", v2f), "uv"), sw(fa(a, "pos"), "xy"), b.sp(22)),
        Assign(fa(loc("o", v2f), "index"), fa(a, "id"), b.sp(23)),
        Assign(fa(loc("o", v2f), "mask"), cvt(fa(a, "id"), UINT), b.sp(24)),
        Assign(fa(loc("o", v2f), "color"), fa(a, "tint"), b.sp(25)),
        Return(loc("o", v2f), b.sp(26)),
    ]
    vert = EntryPoint("vs", Stage.VERTEX, a, v2f, vbody, ["K"], [], [], span=b.sp(19))

    # a helper with a reserved-word name and a parameter it assigns
    hx, hn = loc("x", FLOAT), loc("loop", INT)
    helper = Function(
        "select",
        [Param("x", FLOAT), Param("loop", INT)],
        FLOAT,
        [
            Assign(hx, mul(hx, f(2.0)), b.sp(31)),
            Assign(hn, add(hn, lit(1)), b.sp(32)),
            Return(add(hx, cvt(hn, FLOAT)), b.sp(33)),
        ],
        b.sp(30),
        "select",
    )

    v = StageInput("v", v2f)
    x, i, n = loc("x", FLOAT), loc("i", INT), loc("n", UINT)
    c3, u2, iv, uv3 = loc("c3", V3), loc("u2", V2), loc("iv", IV3), loc("uv3", UV3)
    m3, m2, bb = loc("m3", M3), loc("m2", M2), loc("bb", BOOL)
    s = loc("s", outer)
    acc = loc("acc", V4)
    body: list[Stmt] = []
    line = 40

    def decl(name: str, value: Expr) -> Local:
        nonlocal line
        body.append(Declare(name, value.type, value, b.sp(line)))
        line += 1
        return loc(name, value.type)

    def use(e: Expr) -> None:
        """Fold a value into `acc` so nothing is dead."""
        nonlocal line
        t = e.type
        if isinstance(t, Scalar) and t.kind is not Kind.FLOAT:
            e = cvt(e, FLOAT)
        elif isinstance(t, Vector) and (t.kind is not Kind.FLOAT or t.size != 4):
            if t.kind is not Kind.FLOAT:
                e = cvt(e, Vector(Kind.FLOAT, t.size))
            e = con(V4, *([e] + [f(0.0)] * (4 - t.size)))
        elif isinstance(t, Matrix):
            e = con(V4, ix(e, 0), *([f(0.0)] * (4 - t.size))) if t.size < 4 else ix(e, 0)
        body.append(Assign(acc, add(acc, e), b.sp(line)))
        line += 1

    decl("acc", con(V4, f(0.0)))
    decl("x", sw(fa(v, "uv"), "x"))
    decl("i", fa(v, "index"))
    decl("n", fa(v, "mask"))
    decl("c3", con(V3, fa(v, "uv"), f(0.5)))
    decl("u2", fa(v, "uv"))
    decl("iv", con(IV3, i, lit(2), lit(-3)))
    decl("uv3", con(UV3, n))
    decl("m3", con(M3, c3, sw(c3, "zxy"), sw(c3, "yzx")))
    decl("m2", con(M2, f(1.0), f(2.0), f(3.0), x))
    decl("bb", bin_(O.GT, x, f(0.5)))
    # component-wise and geometric built-ins
    for name in (
        "abs sign floor ceil fract round trunc sqrt inversesqrt exp exp2 log log2 sin cos tan asin "
        "acos atan radians degrees saturate normalize dpdx dpdy fwidth"
    ).split():
        use(bi(name, c3))
    for name in ("mod", "min", "max", "pow", "atan2", "step"):
        use(bi(name, c3, sw(c3, "zyx")))
    use(bi("mod", x, f(0.25)))
    for name in ("clamp", "mix", "smoothstep"):
        use(bi(name, c3, con(V3, f(0.1)), con(V3, f(0.9))))
    for name in ("abs", "sign"):
        use(bi(name, i))
        use(bi(name, iv))
    for name in ("min", "max"):
        use(bi(name, i, lit(4)))
        use(bi(name, n, u(7)))
        use(bi(name, uv3, con(UV3, u(1))))
    use(bi("clamp", i, lit(-1), lit(1)))
    use(bi("clamp", n, u(1), u(9)))
    use(bi("length", c3, t=FLOAT))
    use(bi("distance", c3, sw(c3, "yzx"), t=FLOAT))
    use(bi("dot", c3, c3, t=FLOAT))
    use(bi("cross", c3, sw(c3, "zxy")))
    use(bi("reflect", c3, bi("normalize", c3)))
    use(bi("refract", c3, bi("normalize", c3), x))
    use(bi("faceforward", c3, c3, sw(c3, "zyx")))
    use(bi("transpose", m3))
    use(bi("determinant", m3, t=FLOAT))
    use(cvt(bi("any", bin_(O.LT, c3, con(V3, f(0.5))), t=BOOL), FLOAT))
    use(cvt(bi("all", bin_(O.GE, iv, con(IV3, lit(0))), t=BOOL), FLOAT))
    use(bi("sample", T, u2, t=V4))
    use(bi("sample_lod", T, u2, x, t=V4))
    use(bi("texel_fetch", T, con(IV2, i), lit(0), t=V4))
    use(bi("texture_size", T, i, t=IV2))
    use(bi("texture_size", T, lit(1), t=IV2))
    # unary
    use(Unary(UnaryOp.NEG, x, FLOAT))
    use(Unary(UnaryOp.NEG, Unary(UnaryOp.NEG, i, INT), INT))
    use(Unary(UnaryOp.NEG, n, UINT))
    use(Unary(UnaryOp.NEG, m3, M3))
    use(Unary(UnaryOp.NOT, bb, BOOL))
    use(Unary(UnaryOp.BIT_NOT, i, INT))
    use(Unary(UnaryOp.BIT_NOT, uv3, UV3))
    use(Unary(UnaryOp.NEG, f(-2.0), FLOAT))
    # binary: arithmetic on every kind, scalar/vector mixes
    for op in (O.ADD, O.SUB, O.MUL, O.DIV, O.POW):
        use(bin_(op, c3, x))
        use(bin_(op, x, c3) if op is not O.POW else bin_(op, c3, c3))
    for op in (O.ADD, O.SUB, O.MUL):
        use(bin_(op, i, lit(3)))
        use(bin_(op, iv, i))
        use(bin_(op, n, u(3)))
    for op in (O.FLOOR_DIV, O.FLOOR_MOD):
        use(bin_(op, x, f(0.3)))
        use(bin_(op, c3, x))
        use(bin_(op, i, lit(-3)))
        use(bin_(op, iv, lit(2)))
        use(bin_(op, n, u(5)))
        use(bin_(op, uv3, n))
    for op in (O.BIT_AND, O.BIT_OR, O.BIT_XOR):
        use(bin_(op, bin_(op, i, lit(6)), lit(3)))
        use(bin_(op, iv, i))
        use(bin_(op, n, u(12)))
    use(bin_(O.SHL, i, lit(2)))
    use(bin_(O.SHR, i, add(i, lit(1))))
    use(bin_(O.SHL, n, u(3)))
    use(bin_(O.SHR, iv, con(IV3, lit(1))))
    use(bin_(O.SHL, uv3, n))
    use(add(bin_(O.SHL, i, lit(1)), bin_(O.SHR, i, lit(1))))
    # matrices
    use(bin_(O.MATMUL, m3, c3))
    use(bin_(O.MATMUL, c3, m3))
    use(bin_(O.MATMUL, m3, m3))
    use(add(m3, m3))
    use(add(m3, x))
    use(bin_(O.SUB, x, m2))
    use(mul(x, m3))
    use(mul(m3, x))
    use(bin_(O.DIV, m3, x))
    use(bin_(O.DIV, x, m2))
    # comparisons and logic (vector ==/!= reduce to one bool)
    for op in (O.LT, O.LE, O.GT, O.GE, O.EQ, O.NE):
        use(Select(bin_(op, x, f(0.5)), f(1.0), f(0.0), FLOAT))
        use(
            cvt(bin_(op, iv, i), Vector(Kind.FLOAT, 3))
            if op not in (O.EQ, O.NE)
            else cvt(bin_(op, iv, iv), FLOAT)
        )
    use(cvt(bin_(O.EQ, m3, m3), FLOAT))
    use(cvt(bin_(O.NE, m2, m2), FLOAT))
    use(cvt(bin_(O.NE, c3, x), FLOAT))
    use(
        cvt(bin_(O.OR, bin_(O.AND, bb, bin_(O.LT, x, f(0.2))), bin_(O.AND, bin_(O.NE, i, lit(0)), bb)), FLOAT)
    )
    use(cvt(bin_(O.AND, bin_(O.AND, bb, bb), bin_(O.OR, bb, bin_(O.EQ, bb, bin_(O.GT, x, f(1.0))))), FLOAT))
    use(cvt(con(BV2, bin_(O.LT, x, f(0.1)), bin_(O.GT, x, f(0.9))), V2))  # `a < b, c > d` in arguments
    # select on every shape
    use(Select(bb, c3, sw(c3, "zyx"), V3))
    use(Select(bb, m3, bi("transpose", m3), M3))
    inner_v = con(inner, c3, x)
    other = con(inner, sw(c3, "zzz"), f(2.0))
    use(fa(Select(bb, inner_v, other, inner), "v"))
    # conversions
    use(cvt(x, INT))
    use(cvt(i, FLOAT))
    use(cvt(n, INT))
    use(cvt(i, UINT))
    use(cvt(x, BOOL))
    use(cvt(bb, FLOAT))
    use(cvt(bb, INT))
    use(cvt(iv, V3))
    use(cvt(c3, BV3))
    use(cvt(cvt(c3, BV3), V3))
    use(cvt(cvt(iv, BV3), UV3))
    # constructors
    use(con(V4, u2, x, f(1.0)))
    use(con(M3, x))
    use(con(M3, mul(x, f(2.0))))
    use(con(M3, fa(K, "m4")))
    use(con(M4, m3))
    use(con(M2, m3))
    use(con(M3, m2))
    use(con(M3, m3))
    use(con(M3, *[f(float(k)) for k in range(9)]))
    # literals WGSL has no plain spelling for, and the ends of the integer ranges
    for value in (math.inf, -math.inf, math.nan, -0.0, 1e-30, 3.4e38, 1e39, 0.1, 16777217.0):
        use(mul(f(value), x))
    for value in (-(2**31), 2**31 - 1, 2**31, -(2**31) - 1):
        use(add(lit(value), i))
    use(add(u(2**32 - 1), n))
    # indexing, swizzles, uniform reads (the bools are stored as u32)
    use(ix(c3, i))
    use(ix(m3, i))
    use(ix(ix(m3, 1), 2))
    use(ix(ix(fa(K, "m4"), i), n))
    use(sw(x, "xxx"))
    use(sw(sw(c3, "zyx"), "xy"))
    use(sw(add(c3, c3), "x"))
    use(cvt(fa(K, "on"), FLOAT))
    use(cvt(fa(K, "bits"), V2))
    use(cvt(ix(fa(K, "bits"), 1), FLOAT))
    use(mul(fa(K, "scale"), sw(fa(v, "position"), "xy")))
    use(fa(v, "color"))
    # struct values, nested field stores and swizzle stores through them
    decl("s", con(outer, con(inner, c3, x), m3, i))
    for tgt, value in (
        (sw(fa(fa(s, "inner"), "v"), "xz"), con(V2, f(1.0), f(2.0))),
        (sw(fa(fa(s, "inner"), "v"), "yx"), sw(fa(fa(s, "inner"), "v"), "xy")),  # reads the target
        (sw(ix(fa(s, "m"), i), "zx"), add(u2, x)),  # a dynamically indexed column, non-trivial value
        (sw(fa(fa(s, "inner"), "v"), "y"), x),
        (sw(c3, "zyx"), c3),  # a full permutation
        (sw(sw(c3, "xz"), "y"), f(4.0)),  # a swizzle of a swizzle
        (ix(c3, i), f(3.0)),
        (ix(fa(s, "m"), 2), c3),
        (fa(fa(s, "inner"), "ref"), x),
    ):
        body.append(Assign(tgt, value, b.sp(line)))
        line += 1
    use(fa(fa(s, "inner"), "v"))
    use(ix(fa(s, "m"), 0))
    use(cvt(fa(s, "type"), FLOAT))
    use(Call("select", (x, i), FLOAT))
    # control flow: discard, early return, loops
    body.append(If(bin_(O.LT, x, f(-10.0)), [Discard(b.sp(line))], [], b.sp(line)))
    line += 1
    body.append(
        If(
            bin_(O.GT, x, f(10.0)),
            [Return(con(V4, f(1.0)), b.sp(line))],
            [If(bb, [Assign(x, add(x, f(1.0)), b.sp(line))], [Assign(x, f(0.0), b.sp(line))], b.sp(line))],
            b.sp(line),
        )
    )
    line += 1
    body.append(
        ForRange(
            "k",
            lit(0),
            add(i, lit(3)),
            1,
            [
                If(bin_(O.EQ, loc("k", INT), lit(1)), [Continue(b.sp(line))], [], b.sp(line)),
                Assign(i, add(i, lit(1)), b.sp(line)),  # the stop was evaluated once: must be hoisted
                If(bin_(O.GT, loc("k", INT), lit(5)), [Break(b.sp(line))], [], b.sp(line)),
            ],
            b.sp(line),
        )
    )
    line += 1
    body.append(
        ForRange(
            "j", lit(10), lit(0), -3, [Assign(x, add(x, cvt(loc("j", INT), FLOAT)), b.sp(line))], b.sp(line)
        )
    )
    line += 1
    body.append(While(bin_(O.LT, x, f(100.0)), [Assign(x, mul(x, f(2.0)), b.sp(line))], b.sp(line)))
    line += 1
    use(x)
    body.append(Return(acc, b.sp(line)))
    frag = EntryPoint("fs", Stage.FRAGMENT, v, V4, body, ["K"], ["albedo"], ["select"], span=b.sp(39))
    return program("kitchen", [attrs, v2f, inner, outer], [ub], [tex], [helper], [vert, frag])


def uniforms_program() -> tuple[Program, UniformBlock]:
    """Every uniform shape, dumped row by row by a compute entry (checked at run time)."""
    b = B("uniforms.py")
    ub, ut = uniform_block(
        "Block",
        "blk",
        [
            ("a", FLOAT, 1.5),
            ("m2", M2, None),
            ("v3", V3, None),
            ("f", FLOAT, 0.25),
            ("m3", M3, None),
            ("flag", BOOL, True),
            ("n", INT, -7),
            ("w", UINT, 9),
            ("v2", V2, None),
            ("flag2", BOOL, False),
            ("v4", V4, None),
            ("bits", BV2, (True, False)),
        ],
        0,
        b,
        2,
    )
    cs = StructType("CS", (Field("gid", UV3, "global_invocation_id"),), StructKind.ATTRIBUTES)
    c = StageInput("c", cs)
    U = UniformRef("Block", ut)
    row = loc("row", UINT)

    def flt(e: Expr) -> Expr:
        return cvt(e, FLOAT)

    rows = [
        con(V4, fa(U, "a"), flt(fa(U, "flag")), flt(fa(U, "n")), flt(fa(U, "w"))),
        con(V4, ix(fa(U, "m2"), 0), ix(fa(U, "m2"), 1)),
        con(V4, fa(U, "v3"), fa(U, "f")),
        con(V4, ix(fa(U, "m3"), 0), sw(ix(fa(U, "m3"), 1), "x")),
        con(V4, sw(ix(fa(U, "m3"), 1), "yz"), sw(ix(fa(U, "m3"), 2), "xy")),
        con(V4, sw(ix(fa(U, "m3"), 2), "z"), fa(U, "v2"), flt(fa(U, "flag2"))),
        fa(U, "v4"),
        con(V4, cvt(fa(U, "bits"), V2), flt(ix(fa(U, "bits"), 1)), f(0.0)),
    ]
    body: list[Stmt] = [Declare("row", UINT, sw(fa(c, "gid"), "x"), b.sp(20))]
    for k, r in enumerate(rows):
        body.append(If(bin_(O.EQ, row, u(k)), [Return(r, b.sp(21 + k))], [], b.sp(21 + k)))
    body.append(Return(con(V4, f(-1.0)), b.sp(30)))
    entry = EntryPoint("dump", Stage.COMPUTE, c, V4, body, ["Block"], [], [], (8, 1, 1), b.sp(19))
    # a local copy of the block keeps the buffer's representation: stores go through temporaries
    q = loc("q", ut)
    cbody: list[Stmt] = [
        Declare("row", UINT, sw(fa(c, "gid"), "x"), b.sp(41)),
        Declare("q", ut, U, b.sp(42)),
        Assign(fa(q, "flag"), lit(False), b.sp(43)),
        Assign(ix(fa(q, "m2"), 1), con(V2, f(30.0), f(40.0)), b.sp(44)),
        Assign(sw(ix(fa(q, "m2"), 0), "y"), f(20.5), b.sp(45)),
        Assign(ix(fa(q, "bits"), 0), lit(False), b.sp(46)),
        Assign(sw(fa(q, "bits"), "y"), lit(True), b.sp(47)),
        Assign(sw(fa(q, "v3"), "zx"), con(V2, f(1.0), f(2.0)), b.sp(48)),
        Declare("k", INT, bin_(O.SUB, cvt(row, INT), cvt(row, INT)), b.sp(49)),
        Assign(sw(ix(fa(q, "m2"), loc("k", INT)), "x"), f(7.5), b.sp(49)),  # a dynamic column
        Assign(fa(q, "flag2"), bin_(O.GT, fa(q, "a"), f(1.0)), b.sp(49)),
        If(
            bin_(O.EQ, row, u(0)),
            [Return(con(V4, flt(fa(q, "flag")), sw(ix(fa(q, "m2"), 0), "y"), ix(fa(q, "m2"), 1)), b.sp(50))],
            [],
            b.sp(50),
        ),
        If(
            bin_(O.EQ, row, u(1)),
            [Return(con(V4, cvt(fa(q, "bits"), V2), sw(fa(q, "v3"), "xz")), b.sp(51))],
            [],
            b.sp(51),
        ),
        Return(con(V4, sw(ix(fa(q, "m2"), 0), "x"), flt(fa(q, "flag2")), fa(q, "a"), f(0.0)), b.sp(52)),
    ]
    copy = EntryPoint("copy", Stage.COMPUTE, c, V4, cbody, ["Block"], [], [], (8, 1, 1), b.sp(40))
    return program("uniforms", [cs], [ub], [], [], [entry, copy]), ub


UNIFORM_STRUCT = """\
struct Block {
    a: f32,
    m2_col0: vec2<f32>,  // m2: mat2x2<f32>, by columns
    m2_col1: vec2<f32>,
    v3: vec3<f32>,
    f: f32,
    m3: mat3x3<f32>,
    flag: u32,  // bool, read as != 0u
    n: i32,
    w: u32,
    v2: vec2<f32>,
    flag2: u32,  // bool, read as != 0u
    v4: vec4<f32>,
    bits: vec2<u32>,  // bool, read as != 0u
}
@group(0) @binding(0) var<uniform> blk: Block;
"""


def semantics_program() -> Program:
    """Compute entries whose results Python can predict: floor division/modulo, loops, swizzle stores."""
    b = B("semantics.py")
    cs = StructType(
        "CS",
        (Field("gid", UV3, "global_invocation_id"), Field("lid", UINT, "local_invocation_index")),
        StructKind.ATTRIBUTES,
    )
    c = StageInput("c", cs)
    x = loc("x", INT)
    gx = cvt(sw(fa(c, "gid"), "x"), INT)
    ints = EntryPoint(
        "ints",
        Stage.COMPUTE,
        c,
        IV4,
        [
            Declare("x", INT, bin_(O.SUB, gx, lit(8)), b.sp(3)),
            Return(
                con(
                    IV4,
                    bin_(O.FLOOR_DIV, x, lit(3)),
                    bin_(O.FLOOR_MOD, x, lit(3)),
                    bin_(O.FLOOR_DIV, x, lit(-3)),
                    bin_(O.FLOOR_MOD, x, lit(-3)),
                ),
                b.sp(4),
            ),
        ],
        [],
        [],
        [],
        (4, 1, 1),
        b.sp(2),
    )
    ivecs = EntryPoint(
        "ivecs",
        Stage.COMPUTE,
        c,
        IV4,
        [
            Declare("x", INT, bin_(O.SUB, gx, lit(8)), b.sp(7)),
            Return(
                add(
                    bin_(O.FLOOR_MOD, con(IV4, x, x, x, x), con(IV4, lit(5), lit(-5), lit(2), lit(-2))),
                    bin_(O.FLOOR_DIV, con(IV4, x), lit(4)),
                ),
                b.sp(8),
            ),
        ],
        [],
        [],
        [],
        (4, 1, 1),
        b.sp(6),
    )
    fx = loc("fx", FLOAT)
    floats = EntryPoint(
        "floats",
        Stage.COMPUTE,
        c,
        V4,
        [
            Declare("fx", FLOAT, mul(cvt(bin_(O.SUB, gx, lit(8)), FLOAT), f(0.75)), b.sp(11)),
            Return(
                con(
                    V4,
                    bin_(O.FLOOR_MOD, fx, f(2.0)),
                    bin_(O.FLOOR_DIV, fx, f(2.0)),
                    bi("mod", fx, f(-2.0)),
                    bin_(O.FLOOR_MOD, fx, f(-1.5)),
                ),
                b.sp(12),
            ),
        ],
        [],
        [],
        [],
        (4, 1, 1),
        b.sp(10),
    )
    # loops: for with a negative step and a stop the body changes; while with continue/break; early return
    acc, k, lim, y = loc("acc", INT), loc("k", INT), loc("lim", INT), loc("y", INT)
    loops = EntryPoint(
        "loops",
        Stage.COMPUTE,
        c,
        IV4,
        [
            Declare("x", INT, bin_(O.SUB, gx, lit(8)), b.sp(15)),
            Declare("acc", INT, lit(0), b.sp(16)),
            Declare("lim", INT, lit(10), b.sp(17)),
            ForRange(
                "k",
                x,
                lim,
                3,
                [
                    If(bin_(O.EQ, k, lit(4)), [Continue(b.sp(19))], [], b.sp(19)),
                    If(bin_(O.GT, k, lit(8)), [Break(b.sp(20))], [], b.sp(20)),
                    Assign(lim, add(lim, lit(1)), b.sp(21)),
                    Assign(acc, add(acc, k), b.sp(22)),
                ],
                b.sp(18),
            ),
            Declare("y", INT, lit(0), b.sp(23)),
            ForRange("k", lit(5), x, -2, [Assign(y, add(y, k), b.sp(25))], b.sp(24)),
            Declare("w", INT, x, b.sp(26)),
            While(
                lit(True),
                [
                    Assign(loc("w", INT), add(loc("w", INT), lit(1)), b.sp(28)),
                    If(
                        bin_(O.EQ, bin_(O.FLOOR_MOD, loc("w", INT), lit(2)), lit(0)),
                        [Continue(b.sp(29))],
                        [],
                        b.sp(29),
                    ),
                    If(bin_(O.GT, loc("w", INT), lit(6)), [Break(b.sp(30))], [], b.sp(30)),
                ],
                b.sp(27),
            ),
            If(bin_(O.EQ, x, lit(0)), [Return(con(IV4, lit(-100)), b.sp(31))], [], b.sp(31)),
            Return(con(IV4, acc, y, loc("w", INT), lim), b.sp(32)),
        ],
        [],
        [],
        [],
        (4, 1, 1),
        b.sp(14),
    )
    # swizzle stores through struct fields and matrix columns, and a parameter the helper assigns
    inner = StructType("Inner", (Field("v", V3), Field("w", FLOAT)))
    holder = StructType("Holder", (Field("inner", inner), Field("m", M3)))
    s = loc("s", holder)
    sv = fa(fa(s, "inner"), "v")
    p = loc("p", V4)
    bump = Function(
        "bump",
        [Param("p", V4), Param("by", FLOAT)],
        V4,
        [
            Assign(sw(p, "wy"), add(sw(p, "yw"), loc("by", FLOAT)), b.sp(41)),
            Return(p, b.sp(42)),
        ],
        b.sp(40),
        "bump",
    )
    fxs = cvt(bin_(O.SUB, gx, lit(8)), FLOAT)
    col = loc("col", INT)
    swz = EntryPoint(
        "swizzles",
        Stage.COMPUTE,
        c,
        V4,
        [
            Declare("fx", FLOAT, fxs, b.sp(45)),
            Declare(
                "s",
                holder,
                con(holder, con(inner, con(V3, f(1.0), f(2.0), f(3.0)), f(0.0)), con(M3, f(1.0))),
                b.sp(46),
            ),
            Assign(sw(sv, "zx"), con(V2, fx, mul(fx, f(2.0))), b.sp(47)),
            Assign(sw(sv, "xy"), sw(sv, "yx"), b.sp(48)),
            Declare("col", INT, bin_(O.FLOOR_MOD, cvt(fx, INT), lit(3)), b.sp(49)),
            Assign(sw(ix(fa(s, "m"), col), "zy"), con(V2, fx, f(7.0)), b.sp(50)),
            Assign(fa(fa(s, "inner"), "w"), bi("determinant", fa(s, "m"), t=FLOAT), b.sp(51)),
            Return(
                add(
                    Call("bump", (con(V4, sv, fa(fa(s, "inner"), "w")), f(0.5)), V4),
                    con(V4, ix(ix(fa(s, "m"), col), 2), f(0.0), f(0.0), f(0.0)),
                ),
                b.sp(52),
            ),
        ],
        [],
        [],
        ["bump"],
        (4, 1, 1),
        b.sp(44),
    )
    return program("semantics", [cs, inner, holder], [], [], [bump], [ints, ivecs, floats, loops, swz])


def _py_floordiv_mod(x: int, d: int) -> tuple[int, int]:
    return x // d, x % d


def expected_semantics(entry: str, gid: int) -> tuple[float, ...]:
    x = gid - 8
    if entry == "ints":
        return (x // 3, x % 3, x // -3, x % -3)
    if entry == "ivecs":
        return (x % 5 + x // 4, x % -5 + x // 4, x % 2 + x // 4, x % -2 + x // 4)
    if entry == "floats":
        fx = float(np.float32(x * 0.75))
        return (
            fx - 2.0 * math.floor(fx / 2.0),
            math.floor(fx / 2.0),
            fx - -2.0 * math.floor(fx / -2.0),
            fx - -1.5 * math.floor(fx / -1.5),
        )
    if entry == "loops":
        acc, lim, k = 0, 10, x
        stop = lim
        while k < stop:
            if k != 4:
                if k > 8:
                    break
                lim += 1
                acc += k
            k += 3
        y = sum(range(5, x, -2))
        w = x
        while True:
            w += 1
            if w % 2 == 0:
                continue
            if w > 6:
                break
        if x == 0:
            return (-100,) * 4
        return (acc, y, w, lim)
    if entry == "swizzles":
        fx = float(x)
        v = [1.0, 2.0, 3.0]
        v[2], v[0] = fx, fx * 2.0
        v[0], v[1] = v[1], v[0]
        m = np.eye(3)  # columns m[c]
        col = int(fx) % 3
        m[col][2], m[col][1] = fx, 7.0
        det = float(np.linalg.det(m.T))
        p = [v[0], v[1], v[2], det]
        p[3], p[1] = p[1] + 0.5, p[3] + 0.5
        return (p[0] + m[col][2], p[1], p[2], p[3])
    raise KeyError(entry)


def names_program() -> Program:
    """User names that collide with WGSL keywords, reserved words, built-ins and our own names."""
    b = B("names.py")
    st = StructType(
        "ref", (Field("loop", FLOAT), Field("type", FLOAT), Field("type_", FLOAT), Field("min", FLOAT))
    )
    cs = StructType("CS", (Field("gid", UV3, "global_invocation_id"),), StructKind.ATTRIBUTES)
    c = StageInput("var", cs)
    fn_ = Function(
        "fn",
        [Param("let", FLOAT), Param("_", FLOAT)],
        FLOAT,
        [
            Declare("select", FLOAT, add(loc("let", FLOAT), loc("_", FLOAT)), b.sp(3)),
            Declare(
                "__x", FLOAT, Select(bin_(O.GT, loc("select", FLOAT), f(0.0)), f(1.0), f(2.0), FLOAT), b.sp(4)
            ),
            Return(mul(loc("select", FLOAT), loc("__x", FLOAT)), b.sp(5)),
        ],
        b.sp(2),
        "fn",
    )
    clash = Function(
        "k_body", [Param("x", FLOAT)], FLOAT, [Return(loc("x", FLOAT), b.sp(7))], b.sp(6), "k_body"
    )
    r = loc("mod", st)
    entry = EntryPoint(
        "k",
        Stage.COMPUTE,
        c,
        FLOAT,
        [
            Declare("mod", st, con(st, f(1.0), f(2.0), f(3.0), f(4.0)), b.sp(9)),
            Declare("f32", FLOAT, Call("fn", (fa(r, "loop"), fa(r, "type")), FLOAT), b.sp(10)),
            Declare("out_data", FLOAT, add(fa(r, "type_"), fa(r, "min")), b.sp(11)),
            Declare("input", FLOAT, Call("k_body", (loc("f32", FLOAT),), FLOAT), b.sp(12)),
            Return(
                add(
                    add(loc("f32", FLOAT), loc("out_data", FLOAT)),
                    add(loc("input", FLOAT), cvt(sw(fa(c, "gid"), "x"), FLOAT)),
                ),
                b.sp(13),
            ),
        ],
        [],
        [],
        ["fn", "k_body"],
        (1, 1, 1),
        b.sp(8),
    )
    return program("names", [st, cs], [], [], [fn_, clash], [entry])


def scoping_program() -> Program:
    """IR that leans on Python's function scoping: WGSL's blocks need hoisting and re-declarations."""
    b = B("scoping.py")
    v2f = StructType("VOut", (Field("pos", V4, "position"), Field("t", FLOAT)), StructKind.VARYINGS)
    a = StructType("VIn", (Field("p", V2), Field("k", UINT)), StructKind.ATTRIBUTES)
    ai = StageInput("a", a)
    y = loc("y", FLOAT)
    vert = EntryPoint(
        "v",
        Stage.VERTEX,
        ai,
        v2f,
        [
            If(
                bin_(O.GT, sw(fa(ai, "p"), "x"), f(0.0)),
                [Declare("y", FLOAT, f(1.0), b.sp(3))],
                [Declare("y", FLOAT, f(2.0), b.sp(4))],
                b.sp(2),
            ),  # declared in both branches ...
            Declare("z", FLOAT, None, b.sp(5)),
            ForRange(
                "i",
                lit(0),
                lit(3),
                1,
                [
                    Declare(
                        "z", FLOAT, add(loc("z", FLOAT), y), b.sp(7)
                    ),  # ... a re-declaration is an assignment
                ],
                b.sp(6),
            ),
            Return(
                con(v2f, con(V4, fa(ai, "p"), f(0.0), f(1.0)), add(y, loc("z", FLOAT))), b.sp(8)
            ),  # read after
        ],
        [],
        [],
        [],
        span=b.sp(1),
    )
    return program("scoping", [v2f, a], [], [], [], [vert])


# ---------------------------------------------------------------------------------------------
# Tests: text


def test_crt_golden_text() -> None:
    e = emit_wgsl(crt_program())
    assert e.text == CRT_WGSL


def test_crt_source_map_points_at_dsl_lines() -> None:
    e = emit_wgsl(crt_program())
    lines = e.text.splitlines()
    assert len(e.source_map) == len(lines)

    def line_of(fragment: str) -> int:
        return next(i for i, t in enumerate(lines, 1) if fragment in t)

    assert e.span_of_line(line_of("let scan: f32")).line == 40
    assert e.span_of_line(line_of("p = p * vec2<f32>")).line == 25
    assert e.span_of_line(line_of("fn warp(")).line == 23
    assert e.span_of_line(line_of("var<uniform> params")).line == 8
    assert e.span_of_line(line_of("scan_strength: f32")).line == 10
    assert e.span_of_line(line_of("fn fullscreen(input")).line == 29  # the wrapper blames the entry
    assert e.span_of_line(1) is None


def test_uniform_struct_text() -> None:
    prog, _ = uniforms_program()
    assert UNIFORM_STRUCT in emit_wgsl(prog).text


def test_uniform_layout_padding_when_offsets_differ() -> None:
    prog, ub = uniforms_program()
    assert [fld.wgsl_offset for fld in ub.fields[:3]] == [0, 8, 32]
    ub.fields[1].wgsl_offset = 16  # pretend the IR wants m2 further out (v3 stays at 32): `a` is padded
    for fld in ub.fields[2:]:  # and everything from v3 on 16 bytes further
        fld.wgsl_offset += 16
    ub.wgsl_size += 16
    e = emit_wgsl(prog)
    assert "    a: f32,\n    _pad0: u32,  // padding to the IR's offset\n    _pad1: u32," in e.text
    assert "    m2_col1: vec2<f32>,\n    _pad3: u32,  // padding to the IR's offset\n" in e.text
    assert "_pad6: u32," in e.text and "_pad7" not in e.text  # 12 + 16 bytes of padding
    assert_valid(e)
    got = run_compute(e, "dump", 8, "f", {0: _pack_uniforms(ub, UNIFORM_VALUES)})
    np.testing.assert_array_equal(got, np.array(UNIFORM_ROWS, dtype=np.float32))


def test_names_are_renamed_deterministically() -> None:
    text = emit_wgsl(names_program()).text
    assert "struct ref_ {" in text
    # the user's own `type_` keeps its spelling; the reserved `type` yields to it
    assert "loop_: f32," in text and "type_: f32," in text and "type__: f32," in text and "min: f32," in text
    assert "mod_.type__" in text and "mod_.type_" in text
    assert "fn fn_(let_: f32, _v: f32) -> f32 {" in text
    assert "let select_: f32" in text and "let u__x: f32" in text
    assert "fn k_body(" in text and "fn k_body_(" in text  # the entry body owns `k_body`
    assert "let f32_: f32" in text and "let out_data_: f32" in text
    assert emit_wgsl(names_program()).text == text  # deterministic


def test_interface_names() -> None:
    from shaderkit.backends.wgsl import wgsl_interface_names

    names = wgsl_interface_names(kitchen_program())
    assert names["entries"] == {"vs": "vs", "fs": "fs"}
    assert names["bodies"] == {"vs": "vs_body", "fs": "fs_body"}
    assert names["textures"] == {"albedo": "albedo"} and names["samplers"] == {"albedo": "albedo_sampler"}
    assert names["uniform_instances"] == {"K": "k"}
    semantics = wgsl_interface_names(semantics_program())["out_data"]
    assert semantics == {"vec4<i32>": "out_data", "vec4<f32>": "out_data_vec4f"}
    assert wgsl_interface_names(uniforms_program()[0])["uniform_columns"] == {"Block.m2": "m2_col0,m2_col1"}


def test_helpers_only_when_used() -> None:
    crt = emit_wgsl(crt_program()).text
    assert "sk_" not in crt
    kitchen = emit_wgsl(kitchen_program()).text
    for helper in (
        "sk_floor_div_i32",
        "sk_floor_div_vec3i",
        "sk_floor_mod_f32",
        "sk_floor_mod_vec3f",
        "sk_floor_mod_i32",
        "sk_diag_mat3",
        "sk_resize_mat4_to_mat3",
        "sk_resize_mat3_to_mat4",
    ):
        assert re.search(rf"^fn {helper}\(", kitchen, re.M), helper
        assert kitchen.count(f"fn {helper}(") == 1
    assert "floor(x / 0.3)" in kitchen  # float floor division is inline


@pytest.mark.parametrize(
    "needle",
    [
        "@location(1) @interpolate(flat) index: i32,",  # varyings count non-builtin fields
        "@location(2) @interpolate(flat) mask: u32,",
        "@location(1) id: i32,",  # vertex inputs: location = field index, no interpolation
        "select(0.0, 1.0, bb)",
        "select(c3.zyx, c3, bb)",
        "all(iv == iv)",
        "any(m2[0] != m2[0]) || any(m2[1] != m2[1])",
        "vec2<bool>((x < 0.1), (x > 0.9))",
        "i32(-2147483648)",
        "2147483647i",
        "4294967295u",
        "bitcast<f32>(0x7f800000u)",
        "bitcast<f32>(0xff800000u)",
        "bitcast<f32>(0x7fc00000u)",
        "-0.0 * x",
        "1e-30 * x",
        "select(0.0, 1.0, k.on != 0u)",
        "(k.bits != vec2<u32>())",
        "textureSample(albedo, albedo_sampler, u2)",
        "textureLoad(albedo, vec2<i32>(i), 0i)",
        "vec2<i32>(textureDimensions(albedo, u32(i)))",
        "vec2<i32>(textureDimensions(albedo, 1u))",
        "inverseSqrt(c3)",
        "faceForward(c3, c3, c3.zyx)",
        "m3 * -1.0",
        "0u - n",
        "-(-i)",
        "m3 * (1.0 / x)",
        "i << 2u",
        "i >> u32(i + 1i)",
        "iv >> vec3<u32>(1u)",
        "(i << 1u) + (i >> 1u)",
        "i & 6i & 3i",
        "iv & vec3<i32>(i)",
        "vec3<f32>(x)",  # the scalar swizzle x.xxx
        "c3.z",  # swizzle of swizzle folded
        "k.m4[i][n]",
        "(bb && x < 0.2) || (i != 0i && bb)",  # WGSL wants parentheses between && and ||
        "bb && bb && (bb || bb == (x > 1.0))",
    ],
)
def test_kitchen_spellings(needle: str) -> None:
    assert needle in emit_wgsl(kitchen_program()).text


def test_swizzle_store_rewrites() -> None:
    text = emit_wgsl(kitchen_program()).text
    assert "s.inner.v = vec3<f32>(1.0, s.inner.v.y, 2.0);" in text
    assert "s.inner.v = vec3<f32>(s.inner.v.y, s.inner.v.x, s.inner.v.z);" in text  # reads before the store
    assert "let swizzled: vec2<f32> = u2 + x;" in text
    assert "s.m[i] = vec3<f32>(swizzled.y, s.m[i].y, swizzled.x);" in text
    assert "c3.z = 4.0;" in text  # c3.xz.y
    assert "s.inner.v.y = x;" in text  # one component: a plain store
    assert "c3 = vec3<f32>(c3.z, c3.y, c3.x);" in text
    assert "c3[i] = 3.0;" in text


def test_scoping_hoists_and_merges_declarations() -> None:
    text = emit_wgsl(scoping_program()).text
    assert (
        "    var y: f32;\n    if a.p.x > 0.0 {\n        y = 1.0;\n    } else {\n        y = 2.0;\n    }"
        in text
    )
    assert (
        "    for (var i: i32 = 0i; i < 3i; i += 1i) {\n        z = z + y;" in text
    )  # not a shadowing `var z` inside the loop
    assert "for (var i: i32 = 0i; i < 3i; i += 1i) {" in text


def test_for_loops_hoist_a_changing_stop() -> None:
    text = emit_wgsl(kitchen_program()).text
    # `k` is the uniform block's instance at module scope, so the loop variable becomes `k_`
    assert "let k__stop: i32 = i + 3i;" in text
    assert "for (var k_: i32 = 0i; k_ < k__stop; k_ += 1i) {" in text
    assert "for (var j: i32 = 10i; j > 0i; j -= 3i) {" in text
    assert "while x < 100.0 {" in text
    sem = emit_wgsl(semantics_program()).text
    assert "loop {" in sem  # while True


def test_parameters_that_are_assigned_are_copied() -> None:
    text = emit_wgsl(kitchen_program()).text
    assert (
        "fn select_(x_in: f32, loop__in: i32) -> f32 {\n"
        "    var x: f32 = x_in;\n"
        "    var loop_: i32 = loop__in;" in text
    )


def test_compute_wrapper_and_output_buffers() -> None:
    text = emit_wgsl(semantics_program()).text
    assert "@group(0) @binding(0) var<storage, read_write> out_data: array<vec4<i32>>;" in text
    assert "@group(0) @binding(0) var<storage, read_write> out_data_vec4f: array<vec4<f32>>;" in text
    assert (
        "@compute @workgroup_size(4, 1, 1)\n"
        "fn ints(input: CS, @builtin(num_workgroups) num_workgroups: vec3<u32>) {" in text
    )
    assert "out_data[gid.x + gid.y * size.x + gid.z * size.x * size.y] = ints_body(input);" in text
    prog, _ = uniforms_program()
    assert (
        "@group(0) @binding(1) var<storage, read_write> out_data: array<vec4<f32>>;" in emit_wgsl(prog).text
    )


def test_float_literals_round_trip_as_f32() -> None:
    from shaderkit.backends.wgsl import _float_text

    for value in (
        0.1,
        1 / 3,
        math.pi,
        1e-30,
        3.4028234663852886e38,
        1.401298464324817e-45,
        16777217.0,
        123456.789,
    ):
        text = _float_text(value)
        assert float(np.float32(float(text))) == float(np.float32(value)), (value, text)
    assert _float_text(2.0) == "2.0" and _float_text(240.0) == "240.0" and _float_text(0.5) == "0.5"


# ---------------------------------------------------------------------------------------------
# Tests: naga


ALL_PROGRAMS = {
    "crt": crt_program,
    "kitchen": kitchen_program,
    "uniforms": lambda: uniforms_program()[0],
    "semantics": semantics_program,
    "names": names_program,
    "scoping": scoping_program,
}


@pytest.mark.parametrize("name", sorted(ALL_PROGRAMS))
def test_programs_validate_with_naga(name: str) -> None:
    assert_valid(emit_wgsl(ALL_PROGRAMS[name]()))


@pytest.mark.parametrize("name", sorted(ALL_PROGRAMS))
def test_programs_golden(name: str) -> None:
    check_golden(f"ir_{name}", emit_wgsl(ALL_PROGRAMS[name]()).text)


def test_entry_spans_cover_every_wrapper_line() -> None:
    e = emit_wgsl(kitchen_program())
    lines = e.text.splitlines()
    start = next(i for i, t in enumerate(lines) if t == "@fragment")
    for i in range(start, start + 4):
        assert e.source_map[i] is not None and e.source_map[i].line == 39


# ---------------------------------------------------------------------------------------------
# Tests: running compute entries (the rewrites must mean what the IR means)


def run_compute(e: Emitted, entry: str, count: int, elem: str, uniforms: dict[int, bytes] | None = None):
    needs_naga()
    import wgpu

    device = naga.get_device()
    module = device.create_shader_module(code=e.text)
    pipeline = device.create_compute_pipeline(layout="auto", compute={"module": module, "entry_point": entry})
    binding = int(re.search(r"@binding\((\d+)\) var<storage", e.text).group(1))
    out = device.create_buffer(size=count * 16, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    entries = [{"binding": binding, "resource": {"buffer": out, "offset": 0, "size": out.size}}]
    for b, data in (uniforms or {}).items():
        buf = device.create_buffer_with_data(data=data, usage=wgpu.BufferUsage.UNIFORM)
        entries.append({"binding": b, "resource": {"buffer": buf, "offset": 0, "size": buf.size}})
    group = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=entries)
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    size = int(re.search(rf"@workgroup_size\((\d+), 1, 1\)\nfn {entry}\(", e.text).group(1))
    cp.dispatch_workgroups(count // size, 1, 1)
    cp.end()
    device.queue.submit([enc.finish()])
    raw = device.queue.read_buffer(out)
    return np.frombuffer(raw, dtype={"f": np.float32, "i": np.int32}[elem]).reshape(count, 4)


@pytest.mark.parametrize("entry", ["ints", "ivecs", "floats", "loops", "swizzles"])
def test_semantics_at_run_time(entry: str) -> None:
    e = emit_wgsl(semantics_program())
    elem = "f" if entry in ("floats", "swizzles") else "i"
    got = run_compute(e, entry, 16, elem)
    for gid in range(16):
        want = expected_semantics(entry, gid)
        np.testing.assert_allclose(got[gid], want, rtol=1e-6, atol=1e-5, err_msg=f"{entry} gid={gid}")


UNIFORM_VALUES: dict[str, object] = {
    "a": 1.5,
    "m2": ((1.0, 2.0), (3.0, 4.0)),
    "v3": (5.0, 6.0, 7.0),
    "f": 8.0,
    "m3": ((9.0, 10.0, 11.0), (12.0, 13.0, 14.0), (15.0, 16.0, 17.0)),
    "flag": 1,
    "n": -7,
    "w": 9,
    "v2": (18.0, 19.0),
    "flag2": 0,
    "v4": (20.0, 21.0, 22.0, 23.0),
    "bits": (1, 0),
}

UNIFORM_ROWS = [
    (1.5, 1.0, -7.0, 9.0),
    (1.0, 2.0, 3.0, 4.0),
    (5.0, 6.0, 7.0, 8.0),
    (9.0, 10.0, 11.0, 12.0),
    (13.0, 14.0, 15.0, 16.0),
    (17.0, 18.0, 19.0, 0.0),
    (20.0, 21.0, 22.0, 23.0),
    (1.0, 0.0, 0.0, 0.0),
]


def _pack_uniforms(ub: UniformBlock, values: dict[str, object]) -> bytes:
    buf = bytearray(ub.wgsl_size)
    for fld in ub.fields:
        v = values[fld.name]
        t = fld.type
        if isinstance(t, Matrix):
            col_stride = 8 if t.size == 2 else 16
            for c, column in enumerate(v):  # type: ignore[arg-type]
                struct.pack_into(f"<{t.size}f", buf, fld.wgsl_offset + c * col_stride, *column)
        elif isinstance(t, Vector):
            code = "f" if t.kind is Kind.FLOAT else "I"  # bvecN is stored as vecN<u32>
            struct.pack_into(f"<{t.size}{code}", buf, fld.wgsl_offset, *v)  # type: ignore[misc]
        else:
            code = {Kind.FLOAT: "f", Kind.INT: "i", Kind.UINT: "I", Kind.BOOL: "I"}[t.kind]  # type: ignore[union-attr]
            struct.pack_into(f"<{code}", buf, fld.wgsl_offset, v)
    return bytes(buf)


def test_uniform_layout_at_run_time() -> None:
    prog, ub = uniforms_program()
    values = UNIFORM_VALUES
    e = emit_wgsl(prog)
    got = run_compute(e, "dump", 8, "f", {0: _pack_uniforms(ub, values)})
    want = UNIFORM_ROWS
    np.testing.assert_array_equal(got, np.array(want, dtype=np.float32))
    # stores into a local copy: bools and mat2 columns round-trip through their buffer form
    got = run_compute(e, "copy", 8, "f", {0: _pack_uniforms(ub, values)})
    np.testing.assert_array_equal(got[0], [0.0, 20.5, 30.0, 40.0])
    np.testing.assert_array_equal(got[1], [0.0, 1.0, 2.0, 1.0])
    np.testing.assert_array_equal(got[2], [7.5, 1.0, 1.5, 0.0])


def test_uniform_copy_stores_go_through_temporaries() -> None:
    text = emit_wgsl(uniforms_program()[0]).text
    assert "    q.flag = select(0u, 1u, false);" in text
    assert "    q.m2_col1 = vec2<f32>(30.0, 40.0);\n    q.m2_col0.y = 20.5;" in text  # constant columns
    assert "    var field: vec2<bool> = q.bits != vec2<u32>();\n    field[0] = false;" in text
    assert "    q.bits = select(vec2<u32>(), vec2<u32>(1u), field);" in text
    assert (
        "    var field__: mat2x2<f32> = mat2x2<f32>(q.m2_col0, q.m2_col1);\n"
        "    field__[k].x = 7.5;\n"
        "    q.m2_col0 = field__[0];\n"
        "    q.m2_col1 = field__[1];\n"
    ) in text


# ---------------------------------------------------------------------------------------------
# Tests: effects compiled from source by the front end (when it is there)


def _compile_source():
    try:
        from shaderkit.compiler import compile_source
    except ImportError:
        pytest.skip("shaderkit.compiler is not there yet")
    return compile_source


IN = Path(__file__).parent / "in"  # golden inputs: their WGSL is tests/test_snapshots.py's


def _input(name: str) -> str:
    return (IN / f"{name}.py").read_text(encoding="utf-8")


def test_compiled_compute_runs_with_python_semantics() -> None:
    compile_source = _compile_source()
    e = emit_wgsl(compile_source(_input("compute"), "compute.py", {}))
    needs_naga()
    import wgpu

    device = naga.get_device()
    module = device.create_shader_module(code=e.text)
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": module, "entry_point": "grid"}
    )
    out = device.create_buffer(size=8 * 8 * 8, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[{"binding": 0, "resource": {"buffer": out, "offset": 0, "size": out.size}}],
    )
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    cp.dispatch_workgroups(1, 1, 1)
    cp.end()
    device.queue.submit([enc.finish()])
    got = np.frombuffer(device.queue.read_buffer(out), dtype=np.int32).reshape(8, 8, 2)  # (y, x, k)
    for x in range(8):
        assert tuple(got[0, x]) == ((x - 4) // 3, (x - 4) % -3), x


def _library_variants() -> list[tuple[str, dict]]:
    try:
        from shaderkit.compiler import load_modules, option_decls
    except ImportError:
        return []
    out = []
    for path in sorted((Path(__file__).resolve().parent.parent / "library").glob("*.py")):
        try:
            decls = option_decls(load_modules(path.read_text(encoding="utf-8"), str(path)))
        except Exception:
            out.append((str(path), {}))  # compile_source will report it
            continue
        choices = []
        for d in decls.values():
            default = getattr(d, "default", None)
            ch = getattr(d, "choices", None) or ([False, True] if isinstance(default, bool) else [default])
            choices.append(list(ch))
        names = list(decls)
        for combo in itertools.product(*choices):
            out.append((str(path), dict(zip(names, combo, strict=True))))
    return out


@pytest.mark.parametrize(
    ("path", "options"),
    _library_variants() or [pytest.param("", {}, marks=pytest.mark.skip(reason="no front end or library"))],
    ids=lambda v: Path(v).stem if isinstance(v, str) else ",".join(f"{k}={x}" for k, x in v.items()),
)
def test_library_effects_validate(path: str, options: dict) -> None:
    compile_source = _compile_source()
    prog = compile_source(Path(path).read_text(encoding="utf-8"), path, options)
    assert_valid(emit_wgsl(prog))


def test_compiled_crt_maps_lines_back_to_the_source() -> None:
    compile_source = _compile_source()
    src = _input("crt")
    e = emit_wgsl(compile_source(src, "crt.py", {}))
    lines = e.text.splitlines()
    src_lines = src.splitlines()
    i = next(n for n, t in enumerate(lines) if t.strip().startswith("let scan"))
    span = e.source_map[i]
    assert span is not None and span.file == "crt.py"
    assert src_lines[span.line - 1].strip().startswith("scan = ")


def test_void_helpers_and_bare_declarations() -> None:
    b = B("void.py")
    t = loc("t", V3)
    fn = Function(
        "noop",
        [Param("a", FLOAT)],
        VOID,
        [
            Declare("t", V3, None, b.sp(2)),
            Assign(sw(t, "x"), loc("a", FLOAT), b.sp(3)),
            Return(None, b.sp(4)),
        ],
        b.sp(1),
    )
    frag = EntryPoint(
        "f", Stage.FRAGMENT, None, V4, [Return(con(V4, f(1.0)), b.sp(6))], [], [], [], span=b.sp(5)
    )
    e = emit_wgsl(program("void", [], [], [], [fn], [frag]))
    assert "fn noop(a: f32) {\n    var t: vec3<f32>;\n    t.x = a;\n    return;\n}" in e.text
    assert "fn f_body() -> vec4<f32> {" in e.text and "fn f() -> @location(0) vec4<f32> {" in e.text
    assert_valid(e)
