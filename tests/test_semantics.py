"""Python's operator meaning, as the checker builds it: the IR nodes chosen and the constants folded.

Run-time agreement of the emitted code with these meanings is checked per backend (NumPy,
GLSL, WGSL) by the backend and cross-validation tests; here the front half is pinned down.
"""

import math

from hypothesis import given
from hypothesis import strategies as st

from shaderkit.check.checker import Checker
from shaderkit.check.fold import python_value
from shaderkit.compiler import compile_source, load_modules
from shaderkit.diagnostics import DiagnosticSink
from shaderkit.frontend.parser import parse_module
from shaderkit.ir import nodes as ir

I32 = st.integers(-(2**31), 2**31 - 1)


def const(expr: str):
    """The folded value of a module-level constant expression."""
    modules = load_modules(f"K = {expr}\n", "k.py")
    checker = Checker(modules, None, DiagnosticSink())
    stmt = parse_module(f"K = {expr}\n", "k.py").body[0]
    value = checker.const_expr(modules.root, stmt.value)
    assert value is not None, checker.sink.items
    return python_value(value)


def body_ir(lines: str, params: str = "x: float, i: int, v: vec3, m: mat3"):
    """The IR statements of a helper `f` whose body is `lines`."""
    src = (
        f"def f({params}) -> float:\n" + "".join(f"    {ln}\n" for ln in lines.splitlines()) +
        "class A(Attributes):\n    p: vec3\n"
        "class V(Varyings):\n    position: vec4 = builtin.position\n"
        "@vertex\ndef vs(a: A) -> V:\n"
        "    return V(position=vec4(f(a.p.x, 1, a.p, mat3(1.0)), 0.0, 0.0, 1.0))\n"
    )
    return compile_source(src, "t.py").function("f").body


@given(I32, I32.filter(lambda b: b != 0))
def test_int_floor_division_and_modulo_are_pythons(a, b):
    q, r = a // b, a % b
    if -(2**31) <= q < 2**31:  # only INT_MIN // -1 overflows, and wraps as on GPUs
        assert const(f"{a} // {b}") == q
    assert const(f"{a} % {b}") == r


@given(st.floats(-1e4, 1e4, width=32), st.floats(-1e4, 1e4, width=32).filter(lambda b: abs(b) > 1e-3))
def test_float_modulo_takes_the_divisors_sign(a, b):
    got = const(f"{a!r} % {b!r}")
    assert got == 0.0 or math.copysign(1.0, got) == math.copysign(1.0, b)
    assert abs(got) <= abs(b) * (1 + 1e-6)


def test_int_arithmetic_wraps_at_32_bits():
    assert const("2147483647 + 1") == -(2**31)
    assert const("-2147483648") == -(2**31)
    assert const("65536 * 65536") == 0


def test_true_division_of_ints_is_float():
    assert const("7 / 2") == 3.5
    assert const("7 // 2") == 3
    assert const("-7 // 2") == -4


def test_powers_chained_comparisons_and_logic():
    assert const("2 ** 10") == 1024
    assert const("2.0 ** 0.5") == float(__import__("numpy").float32(2**0.5))
    assert const("1 < 2 < 3") is True
    assert const("1 < 3 < 2") is False
    assert const("not (1 < 2) or 2 == 2") is True
    assert const("3.0 if 1 > 2 else 4.0") == 4.0
    assert const("-2 ** 2") == -4  # binds as -(2 ** 2), as in Python


def test_vector_and_matrix_constants():
    assert const("vec3(1.0, 2.0, 3.0).zyx") == (3.0, 2.0, 1.0)
    assert const("vec2(1, 2) * 2") == (2.0, 4.0)
    assert const("mat2(1.0, 2.0, 3.0, 4.0) @ vec2(1.0, 0.0)") == (1.0, 2.0)  # column 0
    assert const("vec2(1.0, 0.0) @ mat2(1.0, 2.0, 3.0, 4.0)") == (1.0, 3.0)  # row vector
    assert const("vec3(1.0) == vec3(1.0)") is True
    assert const("vec3(1.0) != vec3(1.0, 1.0, 2.0)") is True
    assert const("PI") == float(__import__("numpy").float32(math.pi))


def test_floor_ops_stay_explicit_nodes_at_run_time():
    (ret,) = body_ir("return float(i // 3) + x % 2.0")
    add = ret.value
    assert isinstance(add, ir.Binary) and add.op is ir.BinaryOp.ADD
    assert add.left.operand.op is ir.BinaryOp.FLOOR_DIV
    assert add.right.op is ir.BinaryOp.FLOOR_MOD


def test_small_integer_powers_become_products():
    (ret,) = body_ir("return x ** 2")
    assert ret.value.op is ir.BinaryOp.MUL  # defined for negative x, unlike pow(x, 2.0)
    (ret,) = body_ir("return x ** 2.5")
    assert ret.value.op is ir.BinaryOp.POW


def test_int_true_division_converts_both_sides():
    (ret,) = body_ir("return i / 2")
    div = ret.value
    assert div.op is ir.BinaryOp.DIV and div.type.name == "float"
    assert isinstance(div.left, ir.Convert)


def test_chained_comparison_is_a_conjunction():
    (ret,) = body_ir("return 1.0 if 0.0 <= x < 1.0 else 0.0")
    cond = ret.value.cond
    assert cond.op is ir.BinaryOp.AND
    assert (cond.left.op, cond.right.op) == (ir.BinaryOp.LE, ir.BinaryOp.LT)


def test_matmul_and_literal_adaptation():
    (ret,) = body_ir("return (m @ v).x * 2")
    mul = ret.value
    assert mul.right.type.name == "float" and mul.right.value == 2.0
    assert mul.left.base.op is ir.BinaryOp.MATMUL


def test_option_branches_fold_away():
    src = (
        "FAST = option(True)\n"
        "class A(Attributes):\n    p: vec3\n"
        "class V(Varyings):\n    position: vec4 = builtin.position\n"
        "@vertex\ndef vs(a: A) -> V:\n"
        "    if FAST:\n        q = a.p\n    else:\n        q = normalize(a.p)\n"
        "    return V(position=vec4(q, 1.0))\n"
    )
    fast = compile_source(src, "t.py").entry("vs").body
    slow = compile_source(src, "t.py", {"FAST": False}).entry("vs").body
    assert not any(isinstance(s, ir.If) for s in fast + slow)
    assert isinstance(slow[1].value, ir.BuiltinCall) and slow[1].value.name == "normalize"


def test_python_scoping_declares_before_the_branch():
    body = body_ir("if x > 0.0:\n    y = 1.0\nelse:\n    y = 2.0\nreturn y")
    assert isinstance(body[0], ir.Declare) and body[0].name == "y" and body[0].value is None
    assert isinstance(body[1], ir.If)


def test_a_texture_only_a_pruned_branch_samples_is_not_bound():
    src = (
        "T = option(False)\n"
        "tex = Texture2D()\n"
        "class V(Varyings):\n    position: vec4 = builtin.position\n    uv: vec2\n"
        "@fragment\ndef fs(v: V) -> vec4:\n    return sample(tex, v.uv) if T else vec4(1.0)\n"
    )
    off = compile_source(src, "t.py", {"T": False})
    on = compile_source(src, "t.py", {"T": True})
    assert (off.textures, off.entry("fs").textures) == ([], [])
    assert [t.name for t in on.textures] == on.entry("fs").textures == ["tex"]


def test_render_state_may_follow_an_option():
    src = (
        "OUTER = option(False)\n"
        "state = RenderState(blend=\"alpha\" if OUTER else \"opaque\", depth_write=False if OUTER else True)\n"
        "class V(Varyings):\n    position: vec4 = builtin.position\n"
        "@fragment\ndef fs(v: V) -> vec4:\n    return vec4(1.0)\n"
    )
    inner = compile_source(src, "t.py").render_state
    outer = compile_source(src, "t.py", {"OUTER": True}).render_state
    assert (inner.blend, inner.depth_write, inner.queue) == ("opaque", True, "geometry")
    assert (outer.blend, outer.depth_write, outer.queue) == ("alpha", False, "transparent")


def test_a_module_of_helpers_only_is_checked_without_entry_points():
    p = compile_source("def h(x: float) -> float:\n    return x * 2.0\n", "lib.py")
    assert p.entry_points == [] and p.functions == []


def test_a_float_option_is_chosen_by_the_value_as_written():
    src = (
        "LOD = option(0.1, choices=[0.1, 0.5])\n"
        "class V(Varyings):\n    position: vec4 = builtin.position\n"
        "@fragment\ndef fs(v: V) -> vec4:\n    return vec4(LOD)\n"
    )
    assert compile_source(src, "t.py", {"LOD": "0.1"}).options["LOD"] == compile_source(src, "t.py").options["LOD"]
    assert compile_source(src, "t.py", {"LOD": 0.5}).options["LOD"] == 0.5
