"""Pins the checker's shortcuts to what they stand for.

- `_use_from_ir` walks only the statements whose checking built a texture, uniform-block or
  call node: the resources it finds must be those of a walk over every statement.
- `_resolve_numeric` reads the arguments in one pass: every rule keeps its message and order.
- `f32` tests the float32 range once before packing: the same results as rounding through
  `struct` with NaN, infinities and the overflow threshold handled first.
- `Scan._reads` keeps each node's children last-first and pushes them as they are: the names
  must come out in the order of a plain walk over the fields.
"""

from __future__ import annotations

import itertools
import math
import struct
from pathlib import Path

import pytest

from shaderkit.compiler import compile_file, compile_source
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.ir.scalars import F32_MAX, f32
from shaderkit.ir.walk import resources

ROOT = Path(__file__).resolve().parent.parent
EFFECTS = sorted([*(ROOT / "library").glob("*.py"), ROOT / "examples" / "crt.py",
                  *(ROOT / "bench" / "effects").glob("*.py")])


def _full_walk(program: ir.Program, entry: ir.EntryPoint) -> tuple[list[str], list[str]]:
    """The entry's uniform blocks and textures from a walk over every statement of it and
    of the helpers it reaches, merged in the order the checker merges them."""
    bodies = {f.name: f.body for f in program.functions}
    blocks, textures, _ = resources(entry.body)
    for name in entry.functions:
        b, t, _ = resources(bodies[name])
        blocks += [x for x in b if x not in blocks]
        textures += [x for x in t if x not in textures]
    return blocks, textures


def _assert_resources_complete(program: ir.Program) -> None:
    for e in program.entry_points:
        assert (e.uniforms, e.textures) == _full_walk(program, e), e.name
    called = {c.function for body in [*(f.body for f in program.functions), *(e.body for e in program.entry_points)]
              for c in _calls(body)}
    assert called <= {f.name for f in program.functions}
    for e in program.entry_points:
        assert {c.function for c in _calls(e.body)} <= set(e.functions)


def _calls(body: list[ir.Stmt]) -> list[ir.Call]:
    from shaderkit.ir.walk import body_expressions

    return [x for x in body_expressions(body) if isinstance(x, ir.Call)]


@pytest.mark.parametrize("path", EFFECTS, ids=lambda p: p.stem)
def test_resources_match_a_full_walk(path: Path) -> None:
    if not path.read_text().count("@"):  # a module of helpers only has no entry point
        pytest.skip("no entry points")
    _assert_resources_complete(compile_file(path))


def test_resources_match_a_full_walk_in_every_variant_of_the_bench_effect() -> None:
    path = ROOT / "bench" / "effects" / "lit_parallax150.py"
    for shadows, fog, tonemap in itertools.product((True, False), (True, False), (0, 1, 2)):
        program = compile_file(path, {"SHADOWS": shadows, "FOG": fog, "TONEMAP": tonemap})
        _assert_resources_complete(program)
        fs = program.entry("fs")
        assert ("soft_shadow_height_map" in fs.functions) == shadows


SRC = '''
from shaderkit.lang import *

USE_B = option(False)


class P(Uniforms):
    k: float = 1.0


class Q(Uniforms):
    j: float = 2.0


a_map = Texture2D()
b_map = Texture2D()


def tap(t: Texture2D, uv: vec2) -> float:
    x = 0.5
    return sample_lod(t, uv * x, 0.0).r


@fragment
def fs(p: P, q: Q) -> vec4:
    x = 0.25
    y = x * 2.0
    for i in range(3):
        y += 1.0
        if y > 2.0:
            x = tap(a_map, vec2(y)) + p.k
    if USE_B:
        x = sample(b_map, vec2(x)).r + q.j
    return vec4(x, y, 0.0, 1.0)
'''


@pytest.mark.parametrize("use_b", [False, True])
def test_a_resource_read_deep_in_a_statement_or_only_in_a_pruned_branch(use_b: bool) -> None:
    program = compile_source(SRC, "t.py", {"USE_B": use_b})
    fs = program.entry("fs")
    assert fs.uniforms == (["P", "Q"] if use_b else ["P"])
    assert fs.textures == (["b_map", "a_map"] if use_b else ["a_map"])  # its own reads, then its helpers'
    assert fs.functions == ["tap_a_map"]
    _assert_resources_complete(program)


def _f32_reference(x: float) -> float:
    if math.isnan(x) or math.isinf(x):
        return x
    if abs(x) > F32_MAX * (1 + 2**-25):
        return math.copysign(math.inf, x)
    return struct.unpack("<f", struct.pack("<f", x))[0]


@pytest.mark.parametrize("x", [
    0.0, -0.0, 0.1, -0.1, 1.0, 1e-46, -1e-46, 1.4e-45, 3.0e38, F32_MAX, -F32_MAX,
    F32_MAX * (1 + 2**-25), -F32_MAX * (1 + 2**-25), math.nextafter(F32_MAX * (1 + 2**-25), math.inf),
    math.nextafter(-F32_MAX * (1 + 2**-25), -math.inf), 3.5e38, -3.5e38, 1e300, -1e300,
    math.inf, -math.inf, 7, -(1 << 200),
])
def test_f32_is_float32_rounding(x: float) -> None:
    got, want = f32(x), _f32_reference(x)
    assert got == want and math.copysign(1, got) == math.copysign(1, want)


def test_f32_keeps_nan() -> None:
    assert math.isnan(f32(math.nan))


# Overload resolution of the built-ins (`builtins._resolve_numeric`, one pass over the
# arguments): each rule's message, in the order the rules apply.
RESOLVE_ERRORS = [
    ("max(i, 2.0)", "`max` arguments mix float and int", "convert explicitly, e.g. `float(i)`", 9),
    ("max(f, i)", "`max` arguments mix float and int", "convert explicitly, e.g. `float(i)`", 9),
    ("mix(v3, v2, 0.5)", "`mix` arguments have different widths: `vec3`, `vec2`, `float`", None, 9),
    ("step(v3, 0.5)", "argument 2 of `step` must be a `vec3`, not `float`", None, 18),
    ("sqrt(i)", "`sqrt` takes float values, not `int`", "convert with `float(...)`", 14),
    ("abs(u)", "`abs` takes float/int values, not `uint`", "convert with `float(...)`", 13),
    ("length(m)", "`length` does not take a matrix", "use `@` for matrix products", 16),
    ("dot(1.0, 2.0)", "`dot` takes vectors", "for scalars write `a * b`", 13),
    ("cross(v3, v2)", "`cross` takes two vec3, not `vec2`", None, 19),
    ("refract(v3, v2, 1.0)", "`refract` takes I and N of one type, got `vec3` and `vec2`", None, 21),
    ("refract(v3, v3, v2)", "`refract`'s eta is a float", None, 25),
    ("mod(i, i)", "`mod` takes float values, not `int`", "convert with `float(...)`", 13),
    ("min(b, b)", "`min` takes float/int/uint values, not `bool`", None, 13),
    ("max(m, i)", "`max` does not take a matrix", "use `@` for matrix products", 13),
]


def _helper(expr: str) -> str:
    """Helper `g` computes `x = expr` from locals of each kind; an entry point calls it."""
    return f"""from shaderkit.lang import *
def g(p: vec4) -> vec4:
    i = int(p.x)
    u = uint(i)
    f = p.x
    b = f > 0.0
    v2 = p.xy
    v3 = p.xyz
    m = mat3(1.0)
    x = {expr}
    return vec4(0.0)
class A(Attributes):
    p: vec4
class V(Varyings):
    position: vec4 = builtin.position
@vertex
def vs(a: A) -> V:
    return V(position=g(a.p))
"""


@pytest.mark.parametrize(("expr", "message", "hint", "col"), RESOLVE_ERRORS, ids=[c[0] for c in RESOLVE_ERRORS])
def test_builtin_resolution_errors(expr: str, message: str, hint: str | None, col: int) -> None:
    with pytest.raises(ShaderkitError) as info:
        compile_source(_helper(expr), "t.py")
    [d] = info.value.diagnostics
    assert (d.code, d.message, d.hint, d.span.line, d.span.col) == ("E055", message, hint, 10, col)


@pytest.mark.parametrize(("expr", "type_name"), [
    ("max(1.0, 2)", "float"), ("min(v3, 1.0)", "vec3"), ("clamp(v3, 0.0, 1.0)", "vec3"), ("max(0, 1)", "int"),
    ("sqrt(4)", "float"), ("max(v3, 2)", "vec3"), ("pow(v2, 2)", "vec2"), ("dot(v3, v3)", "float"),
    ("cross(v3, v3)", "vec3"), ("refract(v2, v2, 1.0)", "vec2"), ("max(u, 1)", "uint"), ("abs(i)", "int"),
])
def test_builtin_resolution_types(expr: str, type_name: str) -> None:
    g = compile_source(_helper(expr), "t.py").function("g")
    [x] = [s for s in g.body if isinstance(s, ir.Declare) and s.name == "x"]
    assert str(x.type) == type_name



def _names_in_field_order(e) -> list[str]:
    """Every name `e` reads, by a plain recursion over each node's children in field order."""
    from shaderkit.frontend import ast

    if isinstance(e, ast.Name):
        return [e.id]
    if isinstance(e, ast.Call):  # the callee is a global name
        return [n for a in [*e.args, *[k.value for k in e.keywords]] for n in _names_in_field_order(a)]
    fields = {ast.Attribute: ("value",), ast.Subscript: ("value", "index"), ast.BinOp: ("left", "right"),
              ast.UnaryOp: ("operand",), ast.BoolOp: ("values",), ast.Compare: ("left", "comparators"),
              ast.IfExp: ("test", "body", "orelse"), ast.Tuple: ("elts",), ast.List: ("elts",)}.get(type(e), ())
    out: list[str] = []
    for name in fields:
        v = getattr(e, name)
        for x in v if isinstance(v, list) else [v]:
            out += _names_in_field_order(x)
    return out


def test_the_name_scan_notes_reads_in_order() -> None:
    """`Scan._reads` pushes each node's children last-first: they must pop first-first."""
    from shaderkit.check.scope import Scan
    from shaderkit.frontend.parser import parse_module

    src = ("def f(a: float) -> float:\n"
           "    return g(a, b[c].x, -d, e and f2 or g2, h < i <= j, k if l else m, n @ o, w=p, z=q + r)\n")
    ret = parse_module(src, "t.py").body[0].body[0]
    scan = Scan()
    scan.block([ret], ())
    assert list(scan.refs) == _names_in_field_order(ret.value) == [  # (dicts keep first insertion order)
        "a", "b", "c", "d", "e", "f2", "g2", "h", "i", "j", "l", "k", "m", "n", "o", "p", "q", "r"]
