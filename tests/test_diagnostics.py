"""Diagnostics: each user mistake gets one error at its exact line and column, with its message.

Every case is a small effect with one mistake; the table says the error code, line, column,
message and hint the compiler must report. The first 11 lines of each case are a valid
vertex stage (`HEAD`), so most mistakes sit on line 14, the fragment body's first line.
"""

import subprocess
import sys

import pytest

from shaderkit.compiler import compile_source
from shaderkit.diagnostics import ShaderkitError, render

HEAD = '''class U(Uniforms):
    t: float = 0.0
    m: mat3 = mat3(1.0)
class A(Attributes):
    pos: vec2
class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2
@vertex
def vs(a: A) -> V:
    return V(position=vec4(a.pos, 0.0, 1.0), uv=a.pos)
'''
def frag(body):
    return HEAD + "@fragment\ndef fs(u: U, v: V) -> vec4:\n" + "".join("    " + l + "\n" for l in body.split("\n"))
CASES = {
 "matrix_star": frag("x = u.m * vec3(1.0)\nreturn vec4(x, 1.0)"),
 "near_miss_type": frag("x = vec(1.0)\nreturn vec4(1.0)"),
 "near_miss_name": frag("x = saturat(1.0)\nreturn vec4(x)"),
 "int_float_mix": frag("i = 3\nx = u.t + i\nreturn vec4(x)"),
 "lambda": frag("f = lambda q: q\nreturn vec4(1.0)"),
 "import_os": "import os\n" + frag("return vec4(1.0)"),
 "class_method": "class S(Struct):\n    a: float\n    def get(self) -> float:\n        return self.a\n" + frag("return vec4(1.0)"),
 "try": frag("try:\n    x = 1.0\nexcept:\n    x = 2.0\nreturn vec4(x)"),
 "global": frag("global G\nreturn vec4(1.0)"),
 "recursion": "def f(x: float) -> float:\n    return f(x - 1.0)\n" + frag("return vec4(f(1.0))"),
 "unknown_field": frag("return vec4(v.uvw, 0.0, 1.0)"),
 "swizzle_oob": frag("return vec4(v.uv.z)"),
 "swizzle_mix": frag("return vec4(v.uv.xg, 0.0, 1.0)"),
 "wrong_return": frag("return vec3(1.0)"),
 "missing_return": frag("x = 1.0"),
 "type_change": frag("x = 1.0\nx = vec2(1.0)\nreturn vec4(x)"),
 "vec_ctor_count": frag("return vec4(1.0, 2.0)"),
 "cond_not_bool": frag("if u.t:\n    return vec4(1.0)\nreturn vec4(0.0)"),
 "vector_lt": frag("if v.uv < vec2(0.5):\n    return vec4(1.0)\nreturn vec4(0.0)"),
 "break_outside": frag("break\nreturn vec4(0.0)"),
 "for_non_range": frag("for x in v.uv:\n    pass\nreturn vec4(0.0)"),
 "range_float": frag("for i in range(2.0):\n    pass\nreturn vec4(0.0)"),
 "assign_loop_var": frag("for i in range(4):\n    i = 2\nreturn vec4(0.0)"),
 "assign_uniform": frag("u.t = 1.0\nreturn vec4(0.0)"),
 "assign_stage_input": frag("v.uv = vec2(0.0)\nreturn vec4(0.0)"),
 "discard_in_vertex": HEAD.replace("    return V(", "    discard()\n    return V(") + "@fragment\ndef fs(v: V) -> vec4:\n    return vec4(1.0)\n",
 "discard_in_helper": "def h(x: float) -> float:\n    discard()\n    return x\n" + frag("return vec4(h(1.0))"),
 "sample_in_vertex": "tex = Texture2D()\n" + HEAD.replace("uv=a.pos)", "uv=sample(tex, a.pos).xy)") + "@fragment\ndef fs(v: V) -> vec4:\n    return vec4(1.0)\n",
 "builtin_arity": frag("return vec4(clamp(u.t, 0.0))"),
 "builtin_kind": frag("i = 2\nreturn vec4(sqrt(i))"),
 "pow_int": frag("i = 2\nj = i ** i\nreturn vec4(1.0)"),
 "unused_expr": frag("u.t + 1.0\nreturn vec4(1.0)"),
 "tuple_assign": frag("a, b = 1.0, 2.0\nreturn vec4(a)"),
 "unknown_option": "X = option(True, choices=[True, False, 3])\n" + frag("return vec4(1.0)"),
 "texture_bad_filter": "tex = Texture2D(filter=\"bilinear\")\n" + frag("return sample(tex, v.uv)"),
 "missing_annotation": "def h(x) -> float:\n    return x\n" + frag("return vec4(h(1.0))"),
 "unknown_type": "def h(x: flaot) -> float:\n    return x\n" + frag("return vec4(1.0)"),
 "used_before": frag("y = x + 1.0\nx = 2.0\nreturn vec4(y)"),
 "struct_missing_field": frag("s = V(uv=v.uv)\nreturn vec4(1.0)"),
 "index_oob": frag("return vec4(v.uv[2])"),
 "syntax_colon": frag("if u.t > 0.0\n    return vec4(1.0)\nreturn vec4(0.0)"),
 "dict_literal": frag("d = {1: 2}\nreturn vec4(1.0)"),
 "is_operator": frag("if u.t is 0.0:\n    return vec4(1.0)\nreturn vec4(0.0)"),
 "float_int_index": frag("return vec4(v.uv[0.0])"),
 "helper_module_error": "def h(x: float) -> float:\n    return x + vec2(1.0)\n",
 "call_entry": HEAD + "@fragment\ndef fs(v: V) -> vec4:\n    w = vs(A(pos=v.uv))\n    return vec4(1.0)\n",
 "method_call": frag("return vec4(v.uv.normalize(), 0.0, 1.0)"),
 "not_vector": frag("if not v.uv:\n    return vec4(1.0)\nreturn vec4(0.0)"),
 "bool_arith": frag("b = True + 1\nreturn vec4(1.0)"),
 "matrix_vec_mismatch": frag("x = u.m @ vec4(1.0)\nreturn vec4(1.0)"),
 "dup_module": "X = 1.0\nX = 2.0\n" + frag("return vec4(X)"),
 "big_int": frag("i = 99999999999\nreturn vec4(1.0)"),
 "print": frag("print(u.t)\nreturn vec4(1.0)"),
 "while_else": frag("while u.t > 0.0:\n    break\nelse:\n    pass\nreturn vec4(1.0)"),
 "const_div_zero": "K = 1.0 / 0.0\n" + frag("return vec4(K)"),
 "nonconst_module": "K = sin(TIME)\n" + frag("return vec4(K)"),
}


EXPECTED = [
    ('matrix_star', 'E049', 14, 13, '`*` between `mat3` and `vec3` is component-wise in Python and ambiguous here', 'did you mean `@`? (the matrix product)'),
    ('near_miss_type', 'E020', 14, 9, 'unknown name `vec`', 'did you mean `vec4`?'),
    ('near_miss_name', 'E020', 14, 9, 'unknown name `saturat`', 'did you mean `saturate`?'),
    ('int_float_mix', 'E048', 15, 13, "can't add `float` and `int`", 'convert explicitly, e.g. `float(i)`'),
    ('lambda', 'E002', 14, 9, '`lambda` is not supported in effects', 'define a helper with `def`'),
    ('import_os', 'E002', 1, 1, '`import` statement is not supported in effects', 'import effect modules with `from library.x import name`'),
    ('class_method', 'E002', 3, 9, 'classes with methods are not supported (`S.get`)', 'write a module-level helper function that takes the struct'),
    ('try', 'E002', 14, 5, '`try` statement is not supported in effects', 'shaders have no exceptions'),
    ('global', 'E002', 14, 5, '`global` statement is not supported in effects', 'module constants are read-only; pass values as parameters'),
    ('recursion', 'E071', 2, 12, '`f` calls itself (recursion is not supported on GPUs)', 'rewrite it as a loop'),
    ('unknown_field', 'E044', 14, 19, '`V` has no field `uvw`', 'did you mean `uv`?'),
    ('swizzle_oob', 'E044', 14, 22, '`vec2` has no component `z`', '`vec2` has components xy'),
    ('swizzle_mix', 'E044', 14, 22, 'swizzle `.xg` mixes xyzw and rgba', None),
    ('wrong_return', 'E040', 14, 12, 'the return value must be `vec4`, found `vec3`', None),
    ('missing_return', 'E070', 13, 5, '`fs` can reach its end without returning a `vec4`', 'add a `return` at the end'),
    ('type_change', 'E067', 15, 9, "`x` is a `float`; it can't be assigned a `vec2`", 'a variable keeps the type of its first assignment: use a new name'),
    ('vec_ctor_count', 'E053', 14, 12, '`vec4(...)` needs 4 components, got 2', None),
    ('cond_not_bool', 'E046', 14, 8, 'the condition of `if` must be a bool, found `float`', 'compare explicitly, e.g. `x != 0.0`'),
    ('vector_lt', 'E047', 14, 13, '`<` compares scalars, not `vec2` and `vec2`', 'compare components (`a.x < b.x`), or use `step(edge, x)` for a per-component mask'),
    ('break_outside', 'E064', 14, 5, '`break` outside a loop', None),
    ('for_non_range', 'E065', 14, 14, 'only `for i in range(...)` loops are supported', 'loop over an index: `for i in range(n):`'),
    ('range_float', 'E065', 14, 20, '`range` takes int arguments, found `float`', 'convert with `int(...)`'),
    ('assign_loop_var', 'E068', 15, 9, "can't assign to loop variable `i`", 'use a `while` loop to change the index yourself'),
    ('assign_uniform', 'E068', 14, 5, "uniforms are read-only: `u` can't be assigned", 'copy the value into a local first'),
    ('assign_stage_input', 'E068', 14, 5, 'the stage input `v` is read-only', 'copy it first: `w = v`'),
    ('discard_in_vertex', 'E061', 11, 5, '`discard()` is only allowed in fragment entry points, not @vertex', None),
    ('discard_in_helper', 'E061', 2, 5, '`discard()` is only allowed in a fragment entry point, not in a helper', 'return a flag from the helper and discard in the entry point'),
    ('sample_in_vertex', 'E056', 12, 49, '`sample` is only available in fragment entry points, not in @vertex', 'use `sample_lod(t, uv, 0.0)` outside fragment code'),
    ('builtin_arity', 'E054', 14, 17, '`clamp` takes 3 arguments, got 2', None),
    ('builtin_kind', 'E055', 15, 22, '`sqrt` takes float values, not `int`', 'convert with `float(...)`'),
    ('pow_int', 'E048', 15, 10, '`**` needs float operands, found `int` and `int`', 'convert with `float(...)`'),
    ('unused_expr', 'E062', 14, 5, "this expression's value is unused", None),
    ('tuple_assign', 'E002', 14, 12, 'tuples are not supported', 'use a vector such as `vec3(a, b, c)`'),
    ('unknown_option', 'E040', 1, 40, 'a choice of option `X` must be `bool`, found `int`', None),
    ('texture_bad_filter', 'E023', 1, 24, '`filter` must be one of "linear", "nearest", not "bilinear"', 'did you mean `linear`?'),
    ('missing_annotation', 'E035', 1, 7, 'parameter `x` of `h` needs a type annotation', 'e.g. `x: float`'),
    ('unknown_type', 'E027', 1, 10, 'unknown type `flaot`', 'did you mean `float`?'),
    ('used_before', 'E057', 14, 9, '`x` is used before it is assigned', None),
    ('struct_missing_field', 'E053', 14, 9, '`V(...)` is missing field `position`', None),
    ('index_oob', 'E045', 14, 22, 'index 2 is out of range for `vec2` (0..1)', None),
    ('syntax_colon', 'E001', 14, 17, 'syntax error: unexpected end of line; expected `:`', 'a block statement (`if`, `for`, `def` ...) ends with `:`'),
    ('dict_literal', 'E002', 14, 9, 'dict/set literal is not supported in effects', None),
    ('is_operator', 'E002', 14, 12, '`is` is not supported in effects', 'compare values with `==`'),
    ('float_int_index', 'E045', 14, 22, 'an index must be an int, not `float`', 'convert with `int(...)`'),
    ('helper_module_error', 'E040', 2, 12, 'the return value must be `float`, found `vec2`', 'take components with a swizzle, e.g. `.x`'),
    ('call_entry', 'E058', 14, 9, "`vs` is an entry point and can't be called", 'move the shared code into a helper function'),
    ('method_call', 'E002', 14, 22, 'method calls are not supported', 'call `normalize(x, ...)`'),
    ('not_vector', 'E046', 14, 8, '`not` needs a bool, found `vec2`', 'use `not any(v)` / `not all(v)` for vectors'),
    ('bool_arith', 'E048', 14, 14, "can't add `bool` and `int`", '`bool` is not a number'),
    ('matrix_vec_mismatch', 'E049', 14, 13, "`@` can't multiply `mat3` by `vec4`", None),
    ('dup_module', 'E014', 2, 1, '`X` is defined twice at module level (first defined at line 1)', None),
    ('big_int', 'E041', 14, 9, 'integer literal `99999999999` does not fit in 32 bits', None),
    ('print', 'E020', 14, 5, 'unknown name `print`', "shaders can't print; return the value and inspect it with `Effect.run`"),
    ('while_else', 'E002', 17, 9, '`while ... else` is not supported', None),
    ('const_div_zero', 'E060', 1, 5, 'division by zero in a constant expression', None),
    ('nonconst_module', 'E020', 1, 9, 'unknown name `TIME`', None),

]


@pytest.mark.parametrize("name,code,line,col,message,hint", EXPECTED, ids=[r[0] for r in EXPECTED])
def test_mistake_is_reported_at_its_line(name, code, line, col, message, hint):
    with pytest.raises(ShaderkitError) as info:
        compile_source(CASES[name], "t.py")
    d = info.value.diagnostics[0]
    assert (d.code, d.span.line, d.span.col, d.message, d.hint) == (code, line, col, message, hint)
    assert len(info.value.diagnostics) == 1, [x.message for x in info.value.diagnostics]


def test_every_case_is_covered():
    assert {r[0] for r in EXPECTED} == set(CASES)
    assert len({r[1] for r in EXPECTED}) >= 30 or len(EXPECTED) >= 30


def test_rendering_shows_source_line_and_caret():
    with pytest.raises(ShaderkitError) as info:
        compile_source(CASES["matrix_star"], "t.py")
    text = render(info.value.diagnostics[0], {"t.py": CASES["matrix_star"]})
    assert text.splitlines() == [
        "t.py:14:13: error[E049]: `*` between `mat3` and `vec3` is component-wise in Python and ambiguous here",
        "   |",
        "14 |     x = u.m * vec3(1.0)",
        "   |             ^",
        "  = help: did you mean `@`? (the matrix product)",
    ]


def test_independent_errors_are_all_reported_in_one_run():
    src = frag("a = undefined_one\nb = vec3(1.0) @ vec3(2.0)\nc = saturat(1.0)\nreturn vec4(1.0)")
    with pytest.raises(ShaderkitError) as info:
        compile_source(src, "t.py")
    got = [(d.code, d.span.line) for d in info.value.diagnostics]
    assert got == [("E020", 14), ("E049", 15), ("E020", 16)]


def test_cli_prints_diagnostic_and_exits_1_without_traceback(tmp_path):
    f = tmp_path / "bad.py"
    f.write_text(CASES["near_miss_type"])
    r = subprocess.run([sys.executable, "-m", "shaderkit", "compile", str(f), "-o", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert f"{f}:14:9: error[E020]: unknown name `vec`" in r.stderr
    assert "did you mean `vec4`?" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
