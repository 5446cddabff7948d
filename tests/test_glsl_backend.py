"""The GLSL backend: golden text for hand-built IR, and every output through real glslang.

The golden files of compiled effects are tests/test_snapshots.py's (tests/in -> tests/out).

The IR programs are built by hand (no front end needed) and together hold every node kind,
every built-in of docs/conventions.md, each stage and profile, uniforms (mat2/mat3/bool
included), textures, structs, loops with break/continue, early return and discard.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.backends.glsl import PROFILES, emit_glsl, emit_glsl_all, glsl_identifier, glsl_name
from shaderkit.diagnostics import NO_SPAN, ShaderkitError, Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.layout import layout
from shaderkit.ir.nodes import BinaryOp as Op
from shaderkit.ir.nodes import Stage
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
    StructKind,
    StructType,
    Type,
    Vector,
)
from shaderkit.validate.glslang import validate_glsl


@pytest.fixture
def glslang(require_tool) -> None:
    """The real validators (skipped locally when missing, a failure in CI: see conftest)."""
    require_tool("glslangValidator")
    require_tool("spirv-val")



# ---------------------------------------------------------------------------------------------
# IR builders (terse on purpose: the programs below are long)

VEC2, VEC3, VEC4 = (Vector(Kind.FLOAT, n) for n in (2, 3, 4))
IVEC2, IVEC3 = Vector(Kind.INT, 2), Vector(Kind.INT, 3)
UVEC3 = Vector(Kind.UINT, 3)
BVEC3 = Vector(Kind.BOOL, 3)
MAT2, MAT3, MAT4 = Matrix(2), Matrix(3), Matrix(4)
FILE = "effect.py"


def sp(line: int, col: int = 5, end_col: int | None = None) -> Span:
    return Span(FILE, line, col, line, end_col if end_col is not None else col + 8)


def f(v: float) -> ir.Literal:
    return ir.Literal(float(v), FLOAT)


def i(v: int) -> ir.Literal:
    return ir.Literal(v, INT)


def u(v: int) -> ir.Literal:
    return ir.Literal(v, UINT)


def b(v: bool) -> ir.Literal:
    return ir.Literal(v, BOOL)


def L(name: str, t: Type) -> ir.Local:
    return ir.Local(name, t)


def fa(base: ir.Expr, name: str) -> ir.FieldAccess:
    st = base.type
    assert isinstance(st, StructType)
    fld = st.field(name)
    assert fld is not None, name
    return ir.FieldAccess(base, name, fld.type)


def sw(base: ir.Expr, comps: str) -> ir.Swizzle:
    kind = base.type.kind  # type: ignore[attr-defined]
    n = len(comps)
    t = (
        Vector(kind, n)
        if n > 1
        else {Kind.FLOAT: FLOAT, Kind.INT: INT, Kind.UINT: UINT, Kind.BOOL: BOOL}[kind]
    )
    return ir.Swizzle(base, tuple("xyzw".index(c) for c in comps), t)


def bn(op: Op, left: ir.Expr, right: ir.Expr, t: Type | None = None) -> ir.Binary:
    if t is None:
        if op is Op.MATMUL and (isinstance(left.type, Vector) or isinstance(right.type, Vector)):
            t = left.type if isinstance(left.type, Vector) else right.type
        elif op in ir.COMPARISONS or op in (Op.AND, Op.OR):
            t = BOOL
        elif isinstance(right.type, Vector | Matrix) and not isinstance(left.type, Vector | Matrix):
            t = right.type
        else:
            t = left.type
    return ir.Binary(op, left, right, t)


def bi(name: str, t: Type, *args: ir.Expr) -> ir.BuiltinCall:
    return ir.BuiltinCall(name, args, t)


def cons(t: Type, *args: ir.Expr) -> ir.Construct:
    return ir.Construct(t, args)


def decl(name: str, value: ir.Expr, line: int, t: Type | None = None) -> ir.Declare:
    return ir.Declare(name, t or value.type, value, sp(line))


def ret(value: ir.Expr | None, line: int) -> ir.Return:
    return ir.Return(value, sp(line))


def struct(name: str, kind: StructKind, *fields: tuple[str, Type] | tuple[str, Type, str]) -> StructType:
    return StructType(name, tuple(Field(*fl) for fl in fields), kind)


def block(name: str, instance: str, binding: int, fields: list[tuple[str, Type, object]], line: int):
    std140, size = layout([t for _, t, _ in fields], "std140")
    wgsl, wsize = layout([t for _, t, _ in fields], "wgsl")
    st = struct(name, StructKind.UNIFORMS, *((n, t) for n, t, _ in fields))
    ufs = [
        ir.UniformField(n, t, d, o, w, sp(line + 1 + k))
        for k, ((n, t, d), o, w) in enumerate(zip(fields, std140, wgsl, strict=True))
    ]
    return ir.UniformBlock(name, instance, ufs, binding, size, wsize, st, sp(line, 1, 20))


def program(structs, uniforms, textures, functions, entries, sources=None) -> ir.Program:
    return ir.Program(
        effect="effect",
        path=FILE,
        options={},
        structs=structs,
        uniforms=uniforms,
        textures=textures,
        functions=functions,
        entry_points=entries,
        render_state=ir.RenderState(),
        sources=sources or {},
    )


# ---------------------------------------------------------------------------------------------
# Program 1: the CRT effect of LANGUAGE.md, as the checker would hand it over (CURVED=True)

# LANGUAGE.md's CRT example (tests/in/crt.py, a golden input too): the hand-built program below
# carries its line numbers.
CRT_SOURCE = (Path(__file__).parent / "in" / "crt.py").read_text(encoding="utf-8")


def crt_program() -> ir.Program:
    quad = struct("Quad", StructKind.ATTRIBUTES, ("pos", VEC2))
    v2f = struct("V2F", StructKind.VARYINGS, ("position", VEC4, "position"), ("uv", VEC2))
    params = block(
        "Params",
        "params",
        0,
        [
            ("resolution", VEC2, (320.0, 240.0)),
            ("scan_strength", FLOAT, 0.35),
            ("chroma", FLOAT, 0.003),
            ("time", FLOAT, 0.0),
        ],
        10,
    )
    screen = ir.Texture("screen", "linear", "clamp", 0, 1, 1, 2, sp(16, 1, 50))

    uv, k, p = L("uv", VEC2), L("k", VEC2), L("p", VEC2)
    warp = ir.Function(
        "warp",
        [ir.Param("uv", VEC2, sp(27, 10)), ir.Param("k", VEC2, sp(27, 20))],
        VEC2,
        [
            decl("p", bn(Op.SUB, bn(Op.MUL, uv, f(2.0)), f(1.0)), 28),
            ir.Assign(
                p,
                bn(
                    Op.MUL,
                    p,
                    cons(
                        VEC2,
                        bn(Op.ADD, f(1.0), bn(Op.MUL, bn(Op.MUL, sw(p, "y"), sw(p, "y")), sw(k, "x"))),
                        bn(Op.ADD, f(1.0), bn(Op.MUL, bn(Op.MUL, sw(p, "x"), sw(p, "x")), sw(k, "y"))),
                    ),
                ),
                sp(29),
            ),
            ret(bn(Op.ADD, bn(Op.MUL, p, f(0.5)), f(0.5)), 30),
        ],
        sp(27, 1, 36),
        "warp",
    )

    a = ir.StageInput("a", quad)
    a_pos = fa(a, "pos")
    fullscreen = ir.EntryPoint(
        "fullscreen",
        Stage.VERTEX,
        a,
        v2f,
        [
            ret(
                cons(v2f, cons(VEC4, a_pos, f(0.0), f(1.0)), bn(Op.ADD, bn(Op.MUL, a_pos, f(0.5)), f(0.5))),
                34,
            )
        ],
        [],
        [],
        [],
        span=sp(33, 1, 32),
    )

    v = ir.StageInput("v", v2f)
    pr = ir.UniformRef("Params", params.type)
    tex = ir.TextureRef("screen", TEXTURE)
    uvl = L("uv", VEC2)
    chroma = cons(VEC2, fa(pr, "chroma"), f(0.0))

    def lod(coord: ir.Expr) -> ir.Expr:
        return bi("sample_lod", VEC4, tex, coord, f(0.0))

    outside = bn(
        Op.OR,
        bn(
            Op.OR,
            bn(Op.OR, bn(Op.LT, sw(uvl, "x"), f(0.0)), bn(Op.GT, sw(uvl, "x"), f(1.0))),
            bn(Op.LT, sw(uvl, "y"), f(0.0)),
        ),
        bn(Op.GT, sw(uvl, "y"), f(1.0)),
    )
    scan = bn(
        Op.SUB,
        f(1.0),
        bn(
            Op.MUL,
            fa(pr, "scan_strength"),
            bn(
                Op.SUB,
                f(0.5),
                bn(
                    Op.MUL,
                    f(0.5),
                    bi("cos", FLOAT, bn(Op.MUL, bn(Op.MUL, sw(uvl, "y"), f(240.0)), f(6.283185307179586))),
                ),
            ),
        ),
    )
    crt = ir.EntryPoint(
        "crt",
        Stage.FRAGMENT,
        v,
        VEC4,
        [
            decl("uv", ir.Call("warp", (fa(v, "uv"), cons(VEC2, f(0.031), f(0.041))), VEC2), 38),
            ir.If(outside, [ret(cons(VEC4, f(0.0), f(0.0), f(0.0), f(1.0)), 40)], [], sp(39)),
            decl("r", sw(lod(bn(Op.ADD, uvl, chroma)), "x"), 41),
            decl("g", sw(lod(uvl), "y"), 42),
            decl("b", sw(lod(bn(Op.SUB, uvl, chroma)), "z"), 43),
            decl("scan", scan, 44),
            ret(
                cons(
                    VEC4,
                    bn(Op.MUL, cons(VEC3, L("r", FLOAT), L("g", FLOAT), L("b", FLOAT)), L("scan", FLOAT)),
                    f(1.0),
                ),
                45,
            ),
        ],
        ["Params"],
        ["screen"],
        ["warp"],
        span=sp(37, 1, 36),
    )
    return program(
        [quad, v2f, params.type], [params], [screen], [warp], [fullscreen, crt], {FILE: CRT_SOURCE}
    )


CRT_VERTEX_330 = """\
#version 330 core

struct Quad {
    vec2 pos;
};

struct V2F {
    vec4 position;
    vec2 uv;
};

layout(location = 0) in vec2 pos;
out vec2 v_uv;

V2F fullscreen(Quad a) {
    return V2F(vec4(a.pos, 0.0, 1.0), a.pos * 0.5 + 0.5);
}

void main() {
    V2F result = fullscreen(Quad(pos));
    gl_Position = result.position;
    v_uv = result.uv;
}
"""

CRT_FRAGMENT_330 = """\
#version 330 core

struct V2F {
    vec4 position;
    vec2 uv;
};

layout(std140) uniform Params {
    vec2 resolution;
    float scan_strength;
    float chroma;
    float time;
} params;

uniform sampler2D screen;

in vec2 v_uv;
layout(location = 0) out vec4 out_color;

vec2 warp(vec2 uv, vec2 k) {
    vec2 p = uv * 2.0 - 1.0;
    p *= vec2(1.0 + p.y * p.y * k.x, 1.0 + p.x * p.x * k.y);
    return p * 0.5 + 0.5;
}

vec4 crt(V2F v) {
    vec2 uv = warp(v.uv, vec2(0.031, 0.041));
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0) {
        return vec4(0.0, 0.0, 0.0, 1.0);
    }
    float r = textureLod(screen, uv + vec2(params.chroma, 0.0), 0.0).x;
    float g = textureLod(screen, uv, 0.0).y;
    float b = textureLod(screen, uv - vec2(params.chroma, 0.0), 0.0).z;
    float scan = 1.0 - params.scan_strength * (0.5 - 0.5 * cos(uv.y * 240.0 * 6.2831855));
    return vec4(vec3(r, g, b) * scan, 1.0);
}

void main() {
    out_color = crt(V2F(gl_FragCoord, v_uv));
}
"""


def test_crt_vertex_golden_glsl330():
    assert emit_glsl(crt_program(), "fullscreen", "glsl330").text == CRT_VERTEX_330


def test_crt_fragment_golden_glsl330():
    assert emit_glsl(crt_program(), "crt", "glsl330").text == CRT_FRAGMENT_330


def test_crt_profiles_headers_and_bindings():
    prog = crt_program()
    es = emit_glsl(prog, "crt", "gles300").text
    assert es.startswith(
        "#version 300 es\nprecision highp float;\nprecision highp int;\nprecision highp sampler2D;\n\n"
    )
    vk = emit_glsl(prog, "crt", "glsl450").text
    assert vk.startswith("#version 450\n")
    assert "layout(std140, set = 0, binding = 0) uniform Params {" in vk
    assert "layout(set = 0, binding = 1) uniform sampler2D screen;" in vk
    assert "layout(location = 0) in vec2 v_uv;" in vk
    vs = emit_glsl(prog, "fullscreen", "glsl450").text
    assert "layout(location = 0) out vec2 v_uv;" in vs
    # A vertex shader reaches no uniforms, textures or helpers here.
    assert "Params" not in vs and "sampler2D" not in vs and "warp" not in vs


def test_crt_source_map_points_at_statements():
    prog = crt_program()
    em = emit_glsl(prog, "crt", "glsl330")
    lines = em.text.splitlines()
    assert len(em.source_map) == len(lines)
    for n, text in enumerate(lines, 1):
        if text.strip().startswith("float scan ="):
            assert em.span_of_line(n) == sp(44)
        if text.strip().startswith("return vec4(0.0"):
            assert em.span_of_line(n) == sp(40)
        if text.startswith("vec2 warp("):
            assert em.span_of_line(n) == sp(27, 1, 36)
        if text.startswith("void main"):
            assert em.span_of_line(n) is None
    # every line of a function body maps to user code
    start = lines.index("vec4 crt(V2F v) {")
    end = lines.index("}", start)
    assert all(em.source_map[k] is not None for k in range(start, end + 1))


# ---------------------------------------------------------------------------------------------
# Program 2: everything else in one effect


MAT = struct("Material", StructKind.STRUCT, ("color", VEC3), ("rough", FLOAT), ("layers", INT))
LIGHT = struct("Light", StructKind.STRUCT, ("dir", VEC3), ("mat", MAT), ("input", FLOAT))
ATTRS = struct(
    "Vertex", StructKind.ATTRIBUTES, ("pos", VEC3), ("id", INT), ("mask", UINT), ("vid", INT, "vertex_index")
)
VARY = struct(
    "Vary",
    StructKind.VARYINGS,
    ("uv", VEC2),
    ("position", VEC4, "position"),
    ("id", INT),
    ("mask", UINT),
    ("n", VEC3),
)
BUILTIN_NAMES = [
    "abs", "sign", "floor", "ceil", "fract", "round", "trunc", "mod", "min", "max", "clamp", "saturate",
    "mix", "step", "smoothstep", "sqrt", "inversesqrt", "exp", "exp2", "log", "log2", "sin", "cos", "tan",
    "asin", "acos", "atan", "radians", "degrees", "pow", "atan2", "length", "distance", "dot", "cross",
    "normalize", "reflect", "refract", "faceforward", "transpose", "determinant", "any", "all", "sample",
    "sample_lod", "texel_fetch", "texture_size", "dpdx", "dpdy", "fwidth",
]  # fmt: skip


def sink_program() -> ir.Program:
    glob = block(
        "Globals",
        "globals",
        0,
        [
            ("time", FLOAT, 0.0),
            ("m2", MAT2, ((1.0, 0.0), (0.0, 1.0))),
            ("m3", MAT3, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))),
            ("flag", BOOL, True),
            ("m4", MAT4, tuple(tuple(float(r == c) for r in range(4)) for c in range(4))),
            ("count", INT, 4),
            ("bits", UINT, 5),
            ("tint", VEC3, (1.0, 1.0, 1.0)),
            ("sample", VEC2, (0.0, 0.0)),  # a reserved word as a uniform member
        ],
        10,
    )
    unused = block("Unused", "unused", 1, [("zzz", FLOAT, 0.0)], 30)
    albedo = ir.Texture("albedo", "linear", "repeat", 0, 2, 2, 3, sp(40, 1, 40))
    lut = ir.Texture("lut", "nearest", "clamp", 1, 3, 4, 5, sp(41, 1, 40))
    never = ir.Texture("never_sampled", "linear", "clamp", 2, 4, 6, 7, sp(42, 1, 40))
    G = ir.UniformRef("Globals", glob.type)

    # -- helpers: reserved-word names everywhere
    inp, smp = L("input", VEC3), L("sample", FLOAT)
    out, tx, clampv = L("output", VEC3), L("texture", VEC3), L("clamp", FLOAT)
    shade = ir.Function(
        "shade",
        [ir.Param("input", VEC3, sp(50, 11)), ir.Param("sample", FLOAT, sp(50, 24))],
        VEC3,
        [
            decl("output", bn(Op.MUL, inp, smp), 51),
            decl("clamp", f(0.25), 52),
            decl("texture", bi("saturate", VEC3, bn(Op.ADD, out, clampv)), 53),
            decl("filter", cons(VEC3, f(0.5)), 54),
            ret(bn(Op.MUL, tx, L("filter", VEC3)), 55),
        ],
        sp(50, 1, 40),
    )
    a, bb = L("a", INT), L("b", INT)
    ifloor = ir.Function(
        "ifloor",
        [ir.Param("a", INT), ir.Param("b", INT)],
        INT,
        [ret(bn(Op.ADD, bn(Op.FLOOR_DIV, a, bb), bn(Op.FLOOR_MOD, a, bb)), 61)],
        sp(60, 1, 30),
    )
    iv = L("v", IVEC3)
    vfloor = ir.Function(
        "vfloor",
        [ir.Param("v", IVEC3), ir.Param("d", INT)],
        IVEC3,
        [
            decl("q", bn(Op.FLOOR_DIV, iv, L("d", INT)), 66),
            ret(bn(Op.FLOOR_MOD, L("q", IVEC3), cons(IVEC3, i(3), i(-3), i(7))), 67),
        ],
        sp(65, 1, 30),
    )
    n, acc = L("n", INT), L("acc", FLOAT)
    iv_i, iv_j, kk = L("i", INT), L("j", INT), L("k", INT)
    loops = ir.Function(
        "loops",
        [ir.Param("n", INT)],
        FLOAT,
        [
            decl("acc", f(0.0), 71),
            ir.ForRange(
                "i",
                i(0),
                bn(Op.MUL, n, i(2)),
                1,
                [
                    ir.If(bn(Op.EQ, iv_i, i(3)), [ir.Continue(sp(74, 13))], [], sp(73, 9)),
                    ir.If(bn(Op.GT, iv_i, i(10)), [ir.Break(sp(76, 13))], [], sp(75, 9)),
                    ir.Assign(acc, bn(Op.ADD, acc, ir.Convert(iv_i, FLOAT)), sp(77, 9)),
                ],
                sp(72),
            ),
            ir.ForRange(
                "j",
                i(10),
                i(0),
                -2,
                [
                    ir.Assign(acc, bn(Op.SUB, acc, ir.Convert(iv_j, FLOAT)), sp(79, 9)),
                ],
                sp(78),
            ),
            ir.ForRange(
                "i",
                i(0),
                n,
                1,
                [  # `n` shrinks in the body: the bound is hoisted
                    ir.Assign(n, bn(Op.SUB, n, i(1)), sp(81, 9)),
                ],
                sp(80),
            ),
            ir.ForRange(
                "j",
                i(0),
                fa(G, "count"),
                1,
                [  # a uniform bound stays inline
                    ir.Assign(acc, bn(Op.ADD, acc, f(1.0)), sp(83, 9)),
                ],
                sp(82),
            ),
            decl("k", i(0), 84),
            ir.While(
                bn(Op.LT, kk, n),
                [
                    ir.Assign(kk, bn(Op.ADD, kk, i(1)), sp(86, 9)),
                    ir.If(bn(Op.EQ, kk, i(5)), [ir.Break(sp(88, 13))], [], sp(87, 9)),
                ],
                sp(85),
            ),
            ir.Declare("bare", FLOAT, None, sp(89)),
            ir.Declare("bare_m", MAT3, None, sp(90)),
            ir.Declare("bare_s", MAT, None, sp(91)),
            ret(
                bn(
                    Op.ADD,
                    acc,
                    bn(Op.ADD, L("bare", FLOAT), sw(ir.Index(L("bare_m", MAT3), i(0), VEC3), "x")),
                ),
                92,
            ),
        ],
        sp(70, 1, 30),
    )
    x = L("x", FLOAT)
    early = ir.Function(
        "early",
        [ir.Param("x", FLOAT)],
        FLOAT,
        [
            ir.If(
                bn(Op.LT, x, f(0.0)),
                [ret(ir.Unary(ir.UnaryOp.NEG, x, FLOAT), 96)],
                [
                    ir.If(
                        bn(Op.GT, x, f(1.0)),
                        [ret(f(1.0), 98)],
                        [ir.Assign(x, bn(Op.MUL, x, f(2.0)), sp(100, 9))],
                        sp(97),
                    )
                ],
                sp(95),
            ),
            ret(x, 101),
        ],
        sp(94, 1, 30),
    )
    # A helper named with a reserved word, and one nobody calls.
    active = ir.Function(
        "active", [ir.Param("common", VEC2)], FLOAT, [ret(sw(L("common", VEC2), "y"), 104)], sp(103, 1, 30)
    )
    never_called = ir.Function("never_called", [], VOID, [ret(None, 107)], sp(106, 1, 30))

    # -- every component-wise / geometric / matrix / logical built-in in one helper
    X, Y, s = L("x", VEC3), L("y", VEC3), L("s", FLOAT)
    mm = L("m", MAT3)
    uses = [
        bi("abs", VEC3, X), bi("sign", VEC3, X), bi("floor", VEC3, X), bi("ceil", VEC3, X),
        bi("fract", VEC3, X), bi("round", VEC3, X), bi("trunc", VEC3, X), bi("mod", VEC3, X, Y),
        bi("min", VEC3, X, Y), bi("max", VEC3, X, Y), bi("clamp", VEC3, X, Y, cons(VEC3, f(2.0))),
        bi("saturate", VEC3, X), bi("mix", VEC3, X, Y, cons(VEC3, s)), bi("step", VEC3, X, Y),
        bi("smoothstep", VEC3, X, Y, cons(VEC3, s)), bi("sqrt", VEC3, X), bi("inversesqrt", VEC3, X),
        bi("exp", VEC3, X), bi("exp2", VEC3, X), bi("log", VEC3, X), bi("log2", VEC3, X), bi("sin", VEC3, X),
        bi("cos", VEC3, X), bi("tan", VEC3, X), bi("asin", VEC3, X), bi("acos", VEC3, X), bi("atan", VEC3, X),
        bi("radians", VEC3, X), bi("degrees", VEC3, X), bi("pow", VEC3, X, Y), bi("atan2", VEC3, Y, X),
        cons(VEC3, bi("length", FLOAT, X)), cons(VEC3, bi("distance", FLOAT, X, Y)),
        cons(VEC3, bi("dot", FLOAT, X, Y)), bi("cross", VEC3, X, Y), bi("normalize", VEC3, X),
        bi("reflect", VEC3, X, Y), bi("refract", VEC3, X, Y, s), bi("faceforward", VEC3, X, Y, X),
        bn(Op.MATMUL, bi("transpose", MAT3, mm), X), cons(VEC3, bi("determinant", FLOAT, mm)),
        cons(VEC3, ir.Select(bi("any", BOOL, bn(Op.LT, X, Y, BVEC3)), f(1.0), f(0.0), FLOAT)),
        cons(VEC3, ir.Select(bi("all", BOOL, cons(BVEC3, b(True), b(False), bn(Op.GE, s, f(0.5)))),
                             f(1.0), f(0.0), FLOAT)),
        bn(Op.POW, X, Y), bn(Op.FLOOR_DIV, X, Y), bn(Op.FLOOR_MOD, X, s), bn(Op.FLOOR_MOD, s, X, VEC3),
        cons(VEC3, bn(Op.FLOOR_DIV, s, f(0.5))),
    ]  # fmt: skip
    body: list[ir.Stmt] = [decl("total", cons(VEC3, f(0.0)), 111)]
    tot = L("total", VEC3)
    for k_, e in enumerate(uses):
        body.append(ir.Assign(tot, bn(Op.ADD, tot, e), sp(112 + k_, 9)))
    body.append(ret(tot, 170))
    every = ir.Function(
        "every",
        [ir.Param("x", VEC3), ir.Param("y", VEC3), ir.Param("s", FLOAT), ir.Param("m", MAT3)],
        VEC3,
        body,
        sp(110, 1, 40),
    )

    # -- the fragment entry: texture built-ins, matrices, swizzles, bits, conversions, discard
    V = ir.StageInput("input", VARY)
    alb, lt = ir.TextureRef("albedo", TEXTURE), ir.TextureRef("lut", TEXTURE)
    c, m, mc = L("c", VEC3), L("m", MAT2), L("mc", MAT2)
    iv2, uu, bits = L("ij", IVEC2), L("uu", UINT), L("bits", INT)
    li, ok = L("light", LIGHT), L("ok", BOOL)
    uvv = fa(V, "uv")
    frag_body: list[ir.Stmt] = [
        ir.If(bn(Op.LT, sw(uvv, "x"), f(0.0)), [ir.Discard(sp(201, 9))], [], sp(200)),
        decl("base", bi("sample", VEC4, alb, uvv), 202),
        decl("lod", bi("sample_lod", VEC4, lt, uvv, f(1.5)), 203),
        decl("ij", bi("texture_size", IVEC2, lt, i(0)), 204),
        decl("texel", bi("texel_fetch", VEC4, lt, bn(Op.SUB, iv2, cons(IVEC2, i(1))), i(0)), 205),
        decl("dd", bn(Op.ADD, bn(Op.ADD, bi("dpdx", VEC2, uvv), bi("dpdy", VEC2, uvv)),
                      bi("fwidth", VEC2, uvv)), 206),
        decl("c", sw(L("base", VEC4), "xyz"), 207),
        ir.Assign(sw(c, "xz"), cons(VEC2, f(0.5), sw(L("dd", VEC2), "y")), sp(208)),
        ir.Assign(sw(c, "xy"), bn(Op.ADD, sw(c, "xy"), sw(L("lod", VEC4), "zw")), sp(209)),
        ir.Assign(ir.Index(c, fa(V, "id"), FLOAT), f(1e-07), sp(210)),
        ir.Assign(c, bn(Op.MATMUL, fa(G, "m3"), c), sp(211)),
        ir.Assign(c, bn(Op.MATMUL, c, fa(G, "m3")), sp(212)),
        decl("m", bn(Op.MATMUL, fa(G, "m2"), fa(G, "m2")), 213),
        decl("mc", bn(Op.MUL, m, m), 214),
        ir.Assign(mc, bn(Op.ADD, bn(Op.SUB, bn(Op.DIV, mc, m), m), bn(Op.MUL, f(2.0), m)), sp(215)),
        ir.Assign(ir.Index(ir.Index(mc, i(1), VEC2), i(0), FLOAT), f(3.0e20), sp(216)),
        decl("m3", cons(MAT3, fa(G, "m4")), 217),
        decl("m2b", cons(MAT2, f(1.0), f(2.0), f(3.0), f(4.0)), 218),
        decl("m3c", cons(MAT3, c, c, cons(VEC3, f(0.0), f(0.0), f(1.0))), 219),
        decl("m4d", cons(MAT4, f(1.0)), 220),
        decl("pos4", bn(Op.MATMUL, L("m4d", MAT4), cons(VEC4, c, f(1.0))), 221),
        decl("light", cons(LIGHT, c, cons(MAT, fa(G, "tint"), fa(G, "time"), i(2)), f(0.1)), 222),
        ir.Assign(fa(fa(li, "mat"), "rough"), bn(Op.MUL, fa(fa(li, "mat"), "rough"), f(0.5)), sp(223)),
        ir.Assign(fa(li, "input"), bi("abs", FLOAT, fa(li, "input")), sp(224)),
        # integers: floor ops, bits, shifts, literals at the edges, conversions
        decl("bits", bn(Op.BIT_XOR, bn(Op.BIT_OR, bn(Op.BIT_AND, fa(V, "id"), i(12)), i(1)),
                        bn(Op.SHL, i(1), i(4))), 225),
        ir.Assign(bits, bn(Op.SHR, ir.Unary(ir.UnaryOp.BIT_NOT, bits, INT), i(1)), sp(226)),
        ir.Assign(bits, bn(Op.ADD, bits, ir.Call("ifloor", (bits, i(-7)), INT)), sp(227)),
        ir.Assign(bits, bn(Op.SUB, bits, i(-2147483648)), sp(228)),
        decl("uu", bn(Op.FLOOR_DIV, fa(V, "mask"), u(3)), 229),
        ir.Assign(uu, bn(Op.FLOOR_MOD, uu, u(4294967295)), sp(230)),
        ir.Assign(uu, bn(Op.BIT_AND, uu, fa(G, "bits")), sp(231)),
        decl("iv", ir.Call("vfloor", (cons(IVEC3, bits, ir.Convert(uu, INT), i(-9)), i(4)), IVEC3), 232),
        decl("ok", bn(Op.AND, bn(Op.OR, fa(G, "flag"), bn(Op.EQ, c, cons(VEC3, f(0.0)))),
                      ir.Unary(ir.UnaryOp.NOT, bn(Op.NE, L("iv", IVEC3), cons(IVEC3, i(0))), BOOL)), 233),
        ir.Assign(ok, bn(Op.EQ, ir.Convert(fa(fa(li, "mat"), "layers"), BOOL), ok), sp(234)),
        decl("neg", ir.Unary(ir.UnaryOp.NEG, ir.Unary(ir.UnaryOp.NEG, fa(G, "time"), FLOAT), FLOAT), 235),
        decl("negl", ir.Unary(ir.UnaryOp.NEG, f(-2.0), FLOAT), 236),
        decl("sel", ir.Select(ok, bn(Op.ADD, L("neg", FLOAT), f(1.0)), L("negl", FLOAT), FLOAT), 237),
        decl("fd", bn(Op.MUL, bn(Op.ADD, L("sel", FLOAT), f(1.0)), bn(Op.SUB, f(2.0), L("sel", FLOAT))), 238),
        ir.If(bn(Op.GT, ir.Call("early", (L("fd", FLOAT),), FLOAT), f(0.5)),
              [ret(cons(VEC4, ir.Call("shade", (c, f(2.0)), VEC3), f(1.0)), 240)], [], sp(239)),
        decl("e", ir.Call("every", (c, sw(L("texel", VEC4), "xyz"), ir.Call("loops", (fa(V, "id"),), FLOAT),
                                    L("m3", MAT3)), VEC3), 241),
        ret(cons(VEC4, bn(Op.ADD, L("e", VEC3),
                          cons(VEC3, ir.Call("active", (sw(L("pos4", VEC4), "xy"),), FLOAT))),
                 ir.Convert(sw(L("iv", IVEC3), "x"), FLOAT)), 242),
    ]  # fmt: skip
    surface = ir.EntryPoint(
        "surface",
        Stage.FRAGMENT,
        V,
        VEC4,
        frag_body,
        ["Globals"],
        ["albedo", "lut"],
        ["shade", "ifloor", "vfloor", "loops", "early", "active", "every"],
        span=sp(199, 1, 40),
    )

    # -- a vertex entry with int/uint varyings and a built-in input
    A = ir.StageInput("a", ATTRS)
    lift = ir.EntryPoint(
        "lift", Stage.VERTEX, A, VARY,
        [
            decl("p", cons(VEC4, bn(Op.MATMUL, fa(G, "m3"), fa(A, "pos")), f(1.0)), 251),
            ret(cons(VARY, sw(fa(A, "pos"), "xy"), L("p", VEC4), bn(Op.ADD, fa(A, "id"), fa(A, "vid")),
                     fa(A, "mask"), fa(A, "pos")), 252),
        ],
        ["Globals"], [], [], span=sp(250, 1, 40),
    )  # fmt: skip
    return program(
        [MAT, LIGHT, ATTRS, VARY, glob.type, unused.type],
        [glob, unused],
        [albedo, lut, never],
        [shade, ifloor, vfloor, loops, early, active, never_called, every],
        [surface, lift],
    )


def test_sink_uses_every_builtin():
    """Keep the coverage claim honest: every built-in of the conventions is in the sink."""
    prog = sink_program()
    seen = set()

    def walk(e):
        if isinstance(e, ir.BuiltinCall):
            seen.add(e.name)
        for fld in ("args", "base", "index", "operand", "left", "right", "cond", "if_true", "if_false"):
            v = getattr(e, fld, None)
            for c in v if isinstance(v, tuple) else [v] if v is not None else []:
                if not isinstance(c, Type):
                    walk(c)

    def stmts(body):
        for s in body:
            for fld in ("value", "target", "cond", "start", "stop"):
                v = getattr(s, fld, None)
                if v is not None:
                    walk(v)
            for fld in ("then", "orelse", "body"):
                stmts(getattr(s, fld, []))

    for fn in prog.functions:
        stmts(fn.body)
    for e in prog.entry_points:
        stmts(e.body)
    assert seen == set(BUILTIN_NAMES)


def _lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines()]


def test_sink_fragment_spellings():
    t = emit_glsl(sink_program(), "surface", "glsl330").text
    lines = _lines(t)
    # built-in spellings
    for needle in [
        "roundEven(x)", "clamp(x, 0.0, 1.0)", "atan(y, x)", "inversesqrt(x)", "texture(albedo, input_.uv)",
        "textureLod(lut, input_.uv, 1.5)", "texelFetch(lut, ij - ivec2(1), 0)", "textureSize(lut, 0)",
        "dFdx(input_.uv) + dFdy(input_.uv) + fwidth(input_.uv)", "any(lessThan(x, y))",
        "all(bvec3(true, false, s >= 0.5))", "transpose(m) * x", "determinant(m)", "pow(x, y)",
        "floor(x / y)", "mod(x, s)", "mod(vec3(s), x)", "floor(s / 0.5)",
    ]:  # fmt: skip
        assert needle in t, needle
    # floor helpers only for the int types used, scalar first
    assert "int sk_floor_div(int a, int b) {" in lines
    assert "ivec3 sk_floor_div(ivec3 a, ivec3 b) {" in lines
    assert "int sk_floor_mod(int a, int b) {" in lines
    assert "ivec3 sk_floor_mod(ivec3 a, ivec3 b) {" in lines
    assert "ivec2 sk_floor_div" not in t
    assert "ivec3 q = sk_floor_div(v, ivec3(d));" in lines
    assert "return sk_floor_mod(q, ivec3(3, -3, 7));" in lines
    assert "return sk_floor_div(a, b) + sk_floor_mod(a, b);" in lines
    # uint floor ops are plain operators; compound forms where the IR expanded one
    assert "uint uu = input_.mask / 3u;" in lines
    assert "uu %= 4294967295u;" in lines
    assert "uu &= globals.bits;" in lines
    # matrices: `@` is `*`, component-wise `*` of two matrices is matrixCompMult
    assert "c = globals.m3 * c;" in lines
    assert "c *= globals.m3;" in lines
    assert "mat2 mc = matrixCompMult(m, m);" in lines
    assert "mc = mc / m - m + 2.0 * m;" in lines
    assert "mc[1][0] = 3e+20;" in lines
    assert "mat3 m3 = mat3(globals.m4);" in lines
    # swizzle and index assignment
    assert "c.xz = vec2(0.5, dd.y);" in lines
    assert "c.xy += lod.zw;" in lines
    assert "c[input_.id] = 1e-07;" in lines
    # literals, unary minus, precedence
    assert "bits -= (-2147483647 - 1);" in lines
    assert "int bits = (input_.id & 12 | 1) ^ 1 << 4;" in lines
    assert "bits = ~bits >> 1;" in lines
    assert "float neg = -(-globals.time);" in lines
    assert "float negl = -(-2.0);" in lines
    assert "float fd = (sel + 1.0) * (2.0 - sel);" in lines
    assert "bool ok = (globals.flag || c == vec3(0.0)) && !(iv != ivec3(0));" in lines
    assert "ok = bool(light.mat.layers) == ok;" in lines
    assert "float sel = ok ? neg + 1.0 : negl;" in lines
    assert "light.mat.rough *= 0.5;" in lines
    # structs: nested, constructed, a reserved-word field renamed
    assert "Light light = Light(c, Material(globals.tint, globals.time, 2), 0.1);" in lines
    assert "light.input_ = abs(light.input_);" in lines
    assert "vec2 sample_;" in lines  # the uniform member
    # discard and early return
    assert "discard;" in lines
    assert "return vec4(shade(c, 2.0), 1.0);" in lines


def test_sink_loops():
    lines = _lines(emit_glsl(sink_program(), "surface", "glsl330").text)
    assert "int i_end = n * 2;" in lines
    assert "for (int i = 0; i < i_end; i += 1) {" in lines
    assert "continue;" in lines and "break;" in lines
    assert "for (int j = 10; j > 0; j -= 2) {" in lines
    assert "int i_end_1 = n;" in lines  # `n` changes in the body; a second hoist gets a fresh name
    assert "for (int i = 0; i < i_end_1; i += 1) {" in lines
    assert "for (int j = 0; j < globals.count; j += 1) {" in lines
    assert "while (k < n) {" in lines
    assert "float bare = 0.0;" in lines
    assert "mat3 bare_m = mat3(0.0);" in lines
    assert "Material bare_s = Material(vec3(0.0), 0.0, 0);" in lines
    assert "} else if (x > 1.0) {" in lines
    assert "} else {" in lines


def test_sink_reserved_names():
    t = emit_glsl(sink_program(), "surface", "glsl330").text
    lines = _lines(t)
    assert "vec3 shade(vec3 input_, float sample_) {" in lines
    assert "vec3 output_ = input_ * sample_;" in lines
    # `saturate` becomes `clamp(...)`: no local may hide a GLSL built-in function
    assert "float clamp_ = 0.25;" in lines
    assert "vec3 texture_ = clamp(output_ + clamp_, 0.0, 1.0);" in lines
    assert "vec3 filter_ = vec3(0.5);" in lines
    assert "float active_(vec2 common_) {" in lines
    assert "vec4 surface(Vary input_) {" in lines
    assert "out_color = surface(Vary(v_uv, gl_FragCoord, v_id, v_mask, v_n));" in lines


def test_only_reached_resources():
    t = emit_glsl(sink_program(), "surface", "glsl450").text
    assert "never_called" not in t
    assert "never_sampled" not in t
    assert "Unused" not in t and "zzz" not in t
    assert "struct Vertex" not in t  # the vertex entry's Attributes
    v = emit_glsl(sink_program(), "lift", "glsl450").text
    for absent in ("albedo", "lut", "shade", "sk_floor", "struct Light", "struct Material"):
        assert absent not in v, absent


def test_vertex_interface_and_flat_varyings():
    prog = sink_program()
    v330 = _lines(emit_glsl(prog, "lift", "glsl330").text)
    assert "layout(location = 0) in vec3 pos;" in v330
    assert "layout(location = 1) in int id;" in v330
    assert "layout(location = 2) in uint mask;" in v330
    assert "flat out int v_id;" in v330 and "flat out uint v_mask;" in v330
    assert "Vary result = lift(Vertex(pos, id, mask, gl_VertexID));" in v330
    assert "gl_Position = result.position;" in v330
    v450 = _lines(emit_glsl(prog, "lift", "glsl450").text)
    assert "layout(location = 1) flat out int v_id;" in v450
    assert "layout(location = 3) out vec3 v_n;" in v450
    assert "Vary result = lift(Vertex(pos, id, mask, gl_VertexIndex));" in v450
    f450 = _lines(emit_glsl(prog, "surface", "glsl450").text)
    assert "layout(location = 2) flat in uint v_mask;" in f450
    assert "layout(location = 0) out vec4 out_color;" in f450
    es = _lines(emit_glsl(prog, "surface", "gles300").text)
    assert "flat in int v_id;" in es


# ---------------------------------------------------------------------------------------------
# Program 3: compute


CS = struct(
    "CS",
    StructKind.ATTRIBUTES,
    ("gid", UVEC3, "global_invocation_id"),
    ("lid", UVEC3, "local_invocation_id"),
    ("wid", UVEC3, "workgroup_id"),
    ("index", UINT, "local_invocation_index"),
)


def compute_program() -> ir.Program:
    glob = block("K", "k", 0, [("scale", FLOAT, 1.0), ("flag", BOOL, False)], 3)
    tex = ir.Texture("src", "nearest", "clamp", 0, 1, 1, 2, sp(6, 1, 30))
    c = ir.StageInput("c", CS)
    gid = fa(c, "gid")
    kref = ir.UniformRef("K", glob.type)
    texel = bi("texel_fetch", VEC4, ir.TextureRef("src", TEXTURE), ir.Convert(sw(gid, "xy"), IVEC2), i(0))
    body: list[ir.Stmt] = [
        decl("t", bn(Op.MUL, texel, fa(kref, "scale")), 11),
        ir.If(fa(kref, "flag"), [ret(cons(VEC4, ir.Convert(fa(c, "index"), FLOAT)), 13)], [], sp(12)),
        ret(bn(Op.ADD, L("t", VEC4),
               cons(VEC4, ir.Convert(bn(Op.ADD, fa(c, "lid"), fa(c, "wid")), VEC3), f(0.0))),
            14),
    ]  # fmt: skip
    k = ir.EntryPoint("blur", Stage.COMPUTE, c, VEC4, body, ["K"], ["src"], [], (8, 4, 1), sp(9, 1, 40))
    counter = ir.EntryPoint(
        "count",
        Stage.COMPUTE,
        c,
        UINT,
        [ret(bn(Op.BIT_XOR, sw(gid, "x"), sw(gid, "y")), 17)],
        [],
        [],
        [],
        (64, 1, 1),
        sp(16, 1, 40),
    )
    return program([CS, glob.type], [glob], [tex], [], [k, counter])


COMPUTE_450 = """\
#version 450
layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

struct CS {
    uvec3 gid;
    uvec3 lid;
    uvec3 wid;
    uint index;
};

layout(std430, set = 0, binding = 2) buffer OutData {
    uint data[];
} out_data;

uint count(CS c) {
    return c.gid.x ^ c.gid.y;
}

void main() {
    uvec3 size = gl_NumWorkGroups * gl_WorkGroupSize;
    uvec3 gid = gl_GlobalInvocationID;
    out_data.data[gid.x + gid.y * size.x + gid.z * size.x * size.y] = count(CS(gl_GlobalInvocationID, \
gl_LocalInvocationID, gl_WorkGroupID, gl_LocalInvocationIndex));
}
"""


def test_compute_golden_glsl450():
    assert emit_glsl(compute_program(), "count", "glsl450").text == COMPUTE_450


def test_compute_bindings():
    t = emit_glsl(compute_program(), "blur", "glsl450").text
    assert "layout(local_size_x = 8, local_size_y = 4, local_size_z = 1) in;" in t
    assert "layout(std140, set = 0, binding = 0) uniform K {" in t
    assert "layout(set = 0, binding = 1) uniform sampler2D src;" in t
    assert "layout(std430, set = 0, binding = 2) buffer OutData {" in t
    assert "    vec4 data[];" in t


@pytest.mark.parametrize("profile", ["glsl330", "gles300"])
def test_compute_refused_without_compute_stage(profile):
    prog = compute_program()
    with pytest.raises(ShaderkitError) as exc:
        emit_glsl(prog, "blur", profile)
    (d,) = exc.value.diagnostics
    assert d.code == "E090"
    assert d.span == prog.entry("blur").span
    assert profile in d.message
    assert set(emit_glsl_all(prog, profile)) == set()
    assert set(emit_glsl_all(prog, "glsl450")) == {"blur", "count"}


# ---------------------------------------------------------------------------------------------
# Names, literals and small cases


def test_identifier_rules():
    kw = {"input", "sample"}
    assert glsl_identifier("input", kw) == "input_"
    assert glsl_identifier("a__b") == "a_b"
    assert glsl_identifier("gl_thing") == "_gl_thing"
    assert glsl_identifier("café") == "cafu00e9"
    assert glsl_identifier("plain", kw) == "plain"
    for word in ("input", "output", "sample", "texture2D", "filter", "active", "common", "partition",
                 "smooth", "flat", "main", "length", "mix"):  # fmt: skip
        assert glsl_name(word) == word + "_"
    assert glsl_name("uv") == "uv"
    assert glsl_name("mix", member=True) == "mix" and glsl_name("length", member=True) == "length_"
    assert glsl_name("sample", member=True) == "sample_"


def _tiny(body: list[ir.Stmt], name: str = "main") -> ir.Program:
    """A fragment entry `name` with no input and the given body."""
    e = ir.EntryPoint(name, Stage.FRAGMENT, None, VEC4, body, [], [], [], span=sp(1, 1, 20))
    return program([], [], [], [], [e])


def test_entry_named_main_and_colliding_locals():
    body = [
        decl("main", f(1.0), 2),
        decl("out_color", f(2.0), 3),  # the wrapper's output is not visible in the body
        decl("gl_x", f(3.0), 4),
        decl("a__b", f(4.0), 5),
        decl("a_b", f(5.0), 6),
        ret(cons(VEC4, L("main", FLOAT), L("out_color", FLOAT), L("gl_x", FLOAT),
                 bn(Op.ADD, L("a__b", FLOAT), L("a_b", FLOAT))), 7),
    ]  # fmt: skip
    lines = _lines(emit_glsl(_tiny(body), "main", "glsl330").text)
    assert "vec4 main_() {" in lines
    assert "float main_1 = 1.0;" in lines  # `main_` is the function now
    assert "float out_color = 2.0;" in lines
    assert "float _gl_x = 3.0;" in lines
    assert "float a_b_1 = 4.0;" in lines and "float a_b = 5.0;" in lines  # the user's `a_b` keeps its name
    assert "out_color = main_();" in lines


def test_global_name_collisions(glslang):
    """Interface names keep the user's spelling; helpers and resources that collide move aside."""
    attrs = struct("In", StructKind.ATTRIBUTES, ("pos", VEC2), ("normal", VEC3))
    vary = struct("Out", StructKind.VARYINGS, ("position", VEC4, "position"), ("uv", VEC2))
    tex = ir.Texture("normal", "linear", "clamp", 0, 0, 0, 1, sp(3, 1, 30))
    xx = L("x", FLOAT)
    helper_pos = ir.Function("pos", [ir.Param("x", FLOAT)], FLOAT, [ret(xx, 5)], sp(4, 1, 20))
    helper_vuv = ir.Function("v_uv", [ir.Param("x", FLOAT)], FLOAT, [ret(xx, 7)], sp(6, 1, 20))
    a = ir.StageInput("a", attrs)
    texel = bi("sample_lod", VEC4, ir.TextureRef("normal", TEXTURE), fa(a, "pos"), f(0.0))
    y = ir.Call("v_uv", (ir.Call("pos", (sw(texel, "x"),), FLOAT),), FLOAT)
    body = [ret(cons(vary, cons(VEC4, fa(a, "pos"), y, f(1.0)), sw(fa(a, "normal"), "xy")), 9)]
    e = ir.EntryPoint("vs", Stage.VERTEX, a, vary, body, [], ["normal"], ["pos", "v_uv"], span=sp(8, 1, 20))
    prog = program([attrs, vary], [], [tex], [helper_pos, helper_vuv], [e])
    for profile in PROFILES:
        em = emit_glsl(prog, "vs", profile)
        lines = _lines(em.text)
        assert any(line.endswith("in vec3 normal;") for line in lines)
        assert any(line.endswith("uniform sampler2D normal_1;") for line in lines)
        assert any(line.endswith("out vec2 v_uv;") for line in lines)
        assert "float pos_1(float x) {" in lines and "float v_uv_1(float x) {" in lines
        want = "return Out(vec4(a.pos, v_uv_1(pos_1(textureLod(normal_1, a.pos, 0.0).x)), 1.0), a.normal.xy);"
        assert want in lines
        assert validate_glsl(em, Stage.VERTEX, profile, entry_span=e.span) == []


def test_literal_spellings():
    vals = [f(1.0), f(0.1), f(1e-7), f(1.5e20), f(-0.0), f(3), f(0.3499999940395355), f(1234567.0),
            f(12345678.0),
            f(-2147483648.0), f(0.0001), f(6.283185307179586), i(0), i(-5), i(2**31 - 1), i(-(2**31)), u(0),
            u(2**32 - 1), b(True), b(False)]  # fmt: skip
    body: list[ir.Stmt] = [decl(f"l{k}", v, 2 + k) for k, v in enumerate(vals)]
    body.append(ret(cons(VEC4, f(0.0)), 30))
    lines = _lines(emit_glsl(_tiny(body, "lits"), "lits", "glsl330").text)
    got = [line.split(" = ", 1)[1].rstrip(";") for line in lines if re.match(r"\w+ l\d+ = ", line)]
    assert got == ["1.0", "0.1", "1e-07", "1.5e+20", "-0.0", "3.0", "0.35", "1234567.0", "1.2345678e+07",
                   "-2.1474836e+09", "0.0001", "6.2831855", "0", "-5", "2147483647",
                   "(-2147483647 - 1)", "0u", "4294967295u", "true", "false"]  # fmt: skip


def test_nonfinite_literal_rejected():
    with pytest.raises(ValueError, match="non-finite"):
        emit_glsl(_tiny([ret(cons(VEC4, f(float("inf"))), 2)], "x"), "x", "glsl330")


def test_unknown_profile():
    with pytest.raises(ValueError, match="glsl330"):
        emit_glsl(crt_program(), "crt", "glsl120")


def test_precedence_minimal_parentheses():
    x, y, z = L("x", FLOAT), L("y", FLOAT), L("z", FLOAT)
    ia, ib = L("ia", INT), L("ib", INT)
    cases = [
        (bn(Op.SUB, x, bn(Op.SUB, y, z)), "x - (y - z)"),
        (bn(Op.SUB, bn(Op.SUB, x, y), z), "x - y - z"),
        (bn(Op.MUL, bn(Op.ADD, x, y), z), "(x + y) * z"),
        (bn(Op.ADD, x, bn(Op.MUL, y, z)), "x + y * z"),
        (bn(Op.DIV, x, bn(Op.MUL, y, z)), "x / (y * z)"),
        (bn(Op.SUB, x, f(-1.0)), "x - -1.0"),
        (ir.Unary(ir.UnaryOp.NEG, bn(Op.ADD, x, y), FLOAT), "-(x + y)"),
        (ir.Swizzle(bn(Op.ADD, L("v", VEC2), L("w", VEC2)), (1, 0), VEC2), "(v + w).yx"),
        (ir.Select(bn(Op.LT, x, y), x, ir.Select(bn(Op.GT, x, z), y, z, FLOAT), FLOAT),
         "x < y ? x : x > z ? y : z"),
        (ir.Select(bn(Op.LT, x, y), ir.Select(bn(Op.GT, x, z), y, z, FLOAT), x, FLOAT),
         "x < y ? (x > z ? y : z) : x"),
        (bn(Op.ADD, ir.Select(b(True), x, y, FLOAT), z), "(true ? x : y) + z"),
        (ir.Convert(bn(Op.EQ, bn(Op.BIT_AND, ia, ib), i(0)), FLOAT), "float((ia & ib) == 0)"),
        (ir.Convert(bn(Op.SHL, bn(Op.ADD, ia, ib), i(1)), FLOAT), "float(ia + ib << 1)"),
        (ir.Convert(bn(Op.OR, bn(Op.AND, b(True), b(False)), b(True)), FLOAT),
         "float(true && false || true)"),
        (ir.Convert(bn(Op.AND, bn(Op.OR, b(True), b(False)), b(True)), FLOAT),
         "float((true || false) && true)"),
    ]  # fmt: skip
    for k, (e, want) in enumerate(cases):
        body = [
            ir.Declare(n, t, None, sp(2)) for n, t in (("x", FLOAT), ("y", FLOAT), ("z", FLOAT), ("ia", INT),
                                                       ("ib", INT), ("v", VEC2), ("w", VEC2))
        ] + [decl("r", e, 3), ret(cons(VEC4, f(0.0)), 4)]  # fmt: skip
        lines = _lines(emit_glsl(_tiny(body, "p"), "p", "glsl330").text)
        got = next(line for line in lines if " r = " in line)
        assert got.split(" = ", 1)[1] == want + ";", (k, got)


def test_no_span_lines_map_to_none():
    prog = _tiny([ir.Return(cons(VEC4, f(0.0)), NO_SPAN)], "x")
    em = emit_glsl(prog, "x", "glsl330")
    assert all(s is None or s.line > 0 for s in em.source_map)


def test_every_function_line_maps_to_user_code():
    """Validators map errors through the source map: each line of a user function (the hand-built
    IR gives every statement a span) must map to a DSL span; wrapper and helper lines to None."""
    for build in (crt_program, sink_program, compute_program):
        prog = build()
        for e in prog.entry_points:
            for profile in PROFILES:
                if e.stage is Stage.COMPUTE and profile != "glsl450":
                    continue
                em = emit_glsl(prog, e.name, profile)
                inside = None
                for n, line in enumerate(em.text.splitlines(), 1):
                    if inside is None and line.endswith(") {") and not line.startswith(" "):
                        inside = line
                    user = inside is not None and not inside.startswith(("void main", "int sk_", "ivec3 sk_"))
                    if user:
                        assert em.span_of_line(n) is not None, (e.name, profile, n, line)
                    elif inside is not None:
                        assert em.span_of_line(n) is None, (e.name, profile, n, line)
                    if line == "}":
                        inside = None


# ---------------------------------------------------------------------------------------------
# Everything through glslang


def _all_outputs():
    for pname, build in (("crt", crt_program), ("sink", sink_program), ("compute", compute_program)):
        prog = build()
        for e in prog.entry_points:
            for profile in PROFILES:
                if e.stage is Stage.COMPUTE and profile != "glsl450":
                    continue
                yield pytest.param(build, e.name, profile, id=f"{pname}-{e.name}-{profile}")


@pytest.mark.parametrize("build, entry, profile", list(_all_outputs()))
def test_glslang_accepts(glslang, build, entry, profile):
    prog = build()
    ep = prog.entry(entry)
    em = emit_glsl(prog, entry, profile)
    diags = validate_glsl(em, ep.stage, profile, entry_span=ep.span)
    assert diags == [], "\n".join(f"{d.message} {d.notes}" for d in diags) + "\n" + _numbered(em)


def _numbered(em: Emitted) -> str:
    return "\n".join(f"{n:4} {line}" for n, line in enumerate(em.text.splitlines(), 1))


@pytest.mark.parametrize("profile", PROFILES)
def test_broken_output_maps_to_dsl_span(glslang, profile):
    prog = crt_program()
    em = emit_glsl(prog, "crt", profile)
    # break the call on the `uv = warp(...)` line (DSL line 38)
    broken = Emitted(em.text.replace("= warp(v.uv", "= warp_undefined(v.uv"), em.source_map)
    assert broken.text != em.text
    diags = validate_glsl(broken, Stage.FRAGMENT, profile, entry_span=prog.entry("crt").span)
    assert diags, "glslang accepted a call of an undefined function"
    d = diags[0]
    assert d.code == "E900" and d.message.startswith("glslang: ")
    assert "warp_undefined" in d.message
    assert d.span == sp(38)
    assert any("vec2 uv = warp_undefined(v.uv" in n for n in d.notes)


# ---------------------------------------------------------------------------------------------
# Through the front end. The golden text of compiled effects (tests/in/*.py, to every profile,
# each through glslang) is tests/test_snapshots.py's; what is left here is behaviour.


def test_compiled_compute_refused_without_compute_stage():
    """tests/in/kernel.py's compute entry: glsl450 only (its golden is tests/out/glsl450/)."""
    from shaderkit.compiler import compile_source

    path = Path(__file__).parent / "in" / "kernel.py"
    prog = compile_source(path.read_text(encoding="utf-8"), "kernel.py")
    (e,) = prog.entry_points
    assert e.stage is Stage.COMPUTE
    assert emit_glsl(prog, e.name, "glsl450").text.startswith("#version 450\n")
    for profile in ("glsl330", "gles300"):
        with pytest.raises(ShaderkitError, match="E090"):
            emit_glsl(prog, e.name, profile)


LIBRARY = sorted((Path(__file__).parent.parent / "library").glob("*.py"))


@pytest.mark.parametrize("path", LIBRARY, ids=[p.stem for p in LIBRARY])
def test_library_effects_valid(glslang, path: Path):
    """Every shipped effect's every entry point passes glslang in every profile (no goldens:
    the library changes; its text is pinned by the effects' own tests)."""
    try:
        from shaderkit.compiler import compile_file  # type: ignore[import-not-found]
    except ImportError:
        pytest.skip("shaderkit.compiler does not exist yet")
    prog = compile_file(path)
    for e in prog.entry_points:
        for profile in PROFILES:
            if e.stage is Stage.COMPUTE and profile != "glsl450":
                continue
            em = emit_glsl(prog, e.name, profile)
            diags = validate_glsl(em, e.stage, profile, entry_span=e.span)
            assert diags == [], (e.name, profile, [(d.message, str(d.span)) for d in diags])
