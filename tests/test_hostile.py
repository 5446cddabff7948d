"""Hostile input: each case ends in a clear error (or a valid compile) in bounded time and memory.

Deep nesting, huge files, enormous literals, loops that must not be unrolled or run, import
cycles, imports that try to leave the search path, and code that would do harm if the compiler
ever executed it. Every case runs in a forked child (`bounded`), so a hang is killed at its
time bound instead of stopping the suite, memory is capped (RLIMIT_AS) and measured (peak RSS
growth), and the audit hook that records what the compile opens, executes or spawns lives only
in that child.

Hostile inputs that currently fail these rules are tests/regressions/test_regress_*.py
(xfail, strict) rather than cases here.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from fuzz.bounded import MEGABYTES, SECONDS, Result, bounded

from shaderkit.api import load, load_source

REPO = Path(__file__).resolve().parents[1]

HEAD = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''


def frag(body: str) -> str:
    """A fragment effect whose entry body is `body` (lines 7 onward)."""
    return HEAD + "".join("    " + line + "\n" for line in body.split("\n"))


def compile_text(text: str, path: str = "effect.py") -> None:
    load_source(text, path)


def compile_and_emit(text: str, path: str = "effect.py") -> dict[str, int]:
    """Compile and emit every target; the size of each output."""
    e = load_source(text, path)
    return {t: sum(len(o.emitted.text) for o in e.outputs(t)) for t in ("glsl330", "glsl450", "gles300", "wgsl",
                                                                         "numpy")}


def expect_error(r: Result, code: str, *, seconds: float = SECONDS, megabytes: float = MEGABYTES) -> None:
    assert r.kind == "error", str(r)
    assert code in r.codes, str(r)
    assert r.seconds < seconds, str(r)
    assert r.peak_mb < megabytes, str(r)
    for _code, line, col, message in r.diagnostics:
        assert line >= 1 and col >= 1 and message.strip(), str(r)


@pytest.fixture(scope="module", autouse=True)
def warm() -> None:
    """Import and cache everything a compile touches once, in the parent: the children fork
    from it, so their timings and audit logs are about the case, not about first-use imports."""
    compile_and_emit(frag("return vec4(v.uv, 0.0, 1.0)"))
    load(REPO / "library" / "crt.py")


# ---------------------------------------------------------------------------------------------
# Deep nesting


N = 10_000


@pytest.mark.parametrize("name, text", [
    ("parentheses", frag("return vec4(" + "(" * N + "1.0" + ")" * N + ")")),
    ("calls", frag("return vec4(" + "abs(" * N + "1.0" + ")" * N + ")")),
    ("brackets", frag("return vec4(v.uv" + "[0" * N + "]" * N + ")")),
    ("unary minus", frag("x = " + "-" * N + "1.0\nreturn vec4(x)")),
    ("spaced unary minus", frag("x = " + "- " * N + "v.uv.x\nreturn vec4(x)")),
    ("not", frag("b = " + "not " * N + "True\nreturn vec4(float(b))")),
    ("bit inversion", frag("i = " + "~" * N + "1\nreturn vec4(float(i))")),
    ("attribute chain", frag("x = v.uv" + ".x" * N + "\nreturn vec4(x)")),
    ("index chain", frag("x = v.uv" + "[0]" * N + "\nreturn vec4(x)")),
])
def test_ten_thousand_levels_of_nesting_end_in_E005(name: str, text: str) -> None:
    expect_error(bounded(compile_text, text), "E005")


@pytest.mark.parametrize("op", ["+", "*", "-", "/", "&", "@"])
def test_a_binary_chain_of_ten_thousand_operands_ends_in_E005(op: str) -> None:
    operand = {"&": "1", "@": "mat2(1.0)"}.get(op, "v.uv.x")
    expect_error(bounded(compile_text, frag("x = " + f" {op} ".join([operand] * N) + "\nreturn vec4(1.0)")), "E005")


def test_a_thousand_nested_if_blocks_end_in_E005() -> None:
    ifs = "".join(" " * k + "if v.uv.x < 0.5:\n" for k in range(1000)) + " " * 1000 + "x = 1.0\n"
    text = HEAD + "    x = 0.0\n" + "".join("    " + line + "\n" for line in ifs.splitlines()) + "    return vec4(x)\n"
    r = bounded(compile_text, text)
    expect_error(r, "E005")
    assert any("nesting deeper than" in d[3] for d in r.diagnostics), str(r)


def test_ten_thousand_nested_if_blocks_end_in_E005() -> None:
    """10,000 levels of indentation are 50 MB even with tabs: the size bound refuses them
    before the parser sees a line."""
    ifs = "".join("\t" * k + "if v.uv.x < 0.5:\n" for k in range(N)) + "\t" * N + "x = 1.0\n"
    text = HEAD.replace("    ", "\t") + "\tx = 0.0\n" + "".join("\t" + line + "\n" for line in ifs.splitlines())
    expect_error(bounded(compile_text, text + "\treturn vec4(x)\n", megabytes=512), "E005", megabytes=512)


def test_nesting_up_to_the_bound_compiles() -> None:
    r = bounded(compile_and_emit, frag("return vec4(" + "(" * 90 + "v.uv.x" + ")" * 90 + ")"))
    assert r.kind == "ok", str(r)


# ---------------------------------------------------------------------------------------------
# Size


def test_a_ten_megabyte_file_ends_in_E005_without_being_parsed() -> None:
    text = frag("x = 1.0\n# " + "a" * (10 << 20) + "\nreturn vec4(x)")
    r = bounded(compile_text, text, seconds=5.0, megabytes=256)
    expect_error(r, "E005", seconds=5.0)
    assert "larger than" in r.diagnostics[0][3]


def test_a_ten_megabyte_file_ends_in_E005_through_the_cli(tmp_path: Path) -> None:
    import subprocess

    p = tmp_path / "big.py"
    p.write_text(frag("x = 1.0\n" + "x = x + 1.0\n" * (1 << 20) + "return vec4(x)"))
    proc = subprocess.run([sys.executable, "-m", "shaderkit.cli", "check", str(p)], capture_output=True, text=True,
                          timeout=60, cwd=REPO)
    assert proc.returncode == 1, proc.stderr
    assert "E005" in proc.stderr and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------------------------
# Loops are loops: never unrolled, never run by the compiler


@pytest.mark.parametrize("stop", ["1000000", "2147483647", "v.uv.x * 0.0 + 1000000.0"])
def test_a_million_iterations_compile_as_one_loop(stop: str) -> None:
    bound = f"int({stop})" if "v.uv" in stop else stop
    text = frag(f"s = 0.0\nfor i in range({bound}):\n    s += 1.0\nreturn vec4(s)")
    r = bounded(compile_and_emit, text)
    assert r.kind == "ok", str(r)
    assert r.seconds < SECONDS, str(r)
    assert max(r.value.values()) < 20_000, r.value  # one loop, not a million statements


def test_nested_and_endless_loops_compile_without_running() -> None:
    text = frag("s = 0.0\nfor i in range(1000000):\n    for j in range(1000000):\n        s += 1.0\n"
                "while True:\n    s += 1.0\n    if s > 1e30:\n        break\nreturn vec4(s)")
    r = bounded(compile_and_emit, text)
    assert r.kind == "ok" and r.seconds < SECONDS, str(r)


def test_constant_folding_does_not_run_a_loop_with_constant_arguments() -> None:
    """A helper whose loop is fully determined by constants: folding it would take 10^9 steps."""
    text = ("def count(n: int) -> float:\n    s = 0.0\n    for i in range(n):\n        s += 1.0\n    return s\n\n"
            "K = 1000000000\n\n" + frag("return vec4(count(K), count(1000000000), 0.0, 1.0)"))
    r = bounded(compile_and_emit, text)
    assert r.kind == "ok" and r.seconds < SECONDS, str(r)


# ---------------------------------------------------------------------------------------------
# Literals


@pytest.mark.parametrize("literal, code", [
    ("1e999999", "E041"),
    ("1e99999999999999999999", "E041"),
    ("-1e999999", "E041"),
    ("3.5e38", "E041"),
    ("4294967296", "E041"),
    ("0x" + "f" * 5000, "E041"),
    ("0b" + "1" * 5000, "E041"),
])
def test_enormous_literals_are_errors_at_the_literal(literal: str, code: str) -> None:
    r = bounded(compile_text, frag(f"x = {literal}\nreturn vec4(1.0)"))
    expect_error(r, code)
    assert r.diagnostics[0][1:3] == (7, 9 if not literal.startswith("-") else 10), str(r)


def test_a_five_thousand_digit_int_is_an_error_at_the_literal() -> None:
    r = bounded(compile_text, frag("i = " + "7" * 5000 + "\nreturn vec4(float(i))"))
    expect_error(r, "E002")
    assert r.diagnostics[0][1:3] == (7, 9), str(r)
    assert "literal" in r.diagnostics[0][3]


@pytest.mark.parametrize("const, code", [
    ("2 ** 2 ** 2 ** 2 ** 2", "E041"),
    ("10 ** 100000", "E041"),
    ("10.0 ** 100000.0", "E060"),
    ("1.0 / 0.0", "E060"),
    ("sqrt(-1.0)", "E060"),
])
def test_constant_expressions_that_explode_are_errors(const: str, code: str) -> None:
    expect_error(bounded(compile_text, f"K = {const}\n" + frag("return vec4(float(K))")), code)


def test_huge_constant_shifts_and_products_wrap_at_32_bits_quickly() -> None:
    for const in ("1 << 100000000", "99999 * 99999 * 99999 * 99999", "(1 << 31) * (1 << 31)"):
        r = bounded(compile_and_emit, f"K = {const}\n" + frag("return vec4(float(K))"))
        assert r.kind in ("ok", "error") and r.seconds < SECONDS and r.peak_mb < MEGABYTES, f"{const}: {r}"


# ---------------------------------------------------------------------------------------------
# Imports


def write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / name
    p.write_text(text)
    return p


def importing(module: str, names: str = "f") -> str:
    return f"from {module} import {names}\n\n" + frag("return vec4(1.0)")


HELPER = "def f(x: float) -> float:\n    return x\n"


def compile_path(path: str, include: list[str] | None = None) -> None:
    load(path, include=include)


def expect_import_error(path: Path, code: str, include: list[str] | None = None,
                        roots: list[Path] | None = None) -> Result:
    """The compile fails with `code`, opens nothing outside the search path, executes nothing."""
    r = bounded(compile_path, str(path), include, audit=True)
    expect_error(r, code)
    assert_confined(r, [path.parent, *(Path(p) for p in include or []), *(roots or [])])
    return r


ALLOWED = [REPO / "library", REPO / "shaderkit", REPO / "grammar", REPO / "targets"]


def assert_confined(r: Result, roots: list[Path]) -> None:
    """Every file the compile opened lies in a search root (or the compiler's own files and
    cache); nothing was executed, spawned, imported, written or deleted."""
    allowed = [os.path.realpath(p) for p in [*roots, *ALLOWED]]
    cache = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "shaderkit")
    allowed.append(os.path.realpath(cache))
    for event, arg in r.events:
        if event == "open":
            real = os.path.realpath(arg) if not arg.isdigit() else arg
            assert any(os.path.commonpath([real, a]) == a for a in allowed if real.startswith("/")), \
                f"opened {arg} (real path {real}) outside {allowed}"
        else:
            raise AssertionError(f"the compile did `{event}` {arg!r}")


def test_an_import_cycle_is_E013(tmp_path: Path) -> None:
    write(tmp_path, "a.py", "from b import g\n\n" + HELPER)
    write(tmp_path, "b.py", "from a import f\n\ndef g(x: float) -> float:\n    return f(x)\n")
    expect_import_error(write(tmp_path, "main.py", importing("a")), "E013")


def test_a_self_import_is_E013(tmp_path: Path) -> None:
    expect_import_error(write(tmp_path, "main.py", importing("main", "fs")), "E013")


def test_a_cycle_of_three_hundred_modules_is_E013(tmp_path: Path) -> None:
    n = 300
    for i in range(n):
        write(tmp_path, f"m{i}.py", f"from m{(i + 1) % n} import f{(i + 1) % n}\n\n"
                                    f"def f{i}(x: float) -> float:\n    return x\n")
    r = expect_import_error(write(tmp_path, "main.py", importing("m0", "f0")), "E013")
    assert "import cycle" in r.diagnostics[0][3]


def test_a_chain_of_three_hundred_imports_compiles(tmp_path: Path) -> None:
    n = 300
    for i in range(n):
        dep = f"from m{i + 1} import f{i + 1}\n\n" if i + 1 < n else ""
        body = f"f{i + 1}(x)" if i + 1 < n else "x"
        write(tmp_path, f"m{i}.py", f"{dep}def f{i}(x: float) -> float:\n    return {body}\n")
    main = write(tmp_path, "main.py", "from m0 import f0\n\n" + frag("return vec4(f0(v.uv.x))"))
    r = bounded(compile_path, str(main), None, audit=True)
    assert r.kind == "ok" and r.seconds < SECONDS, str(r)
    assert_confined(r, [tmp_path])


@pytest.mark.parametrize("module", ["......etc.passwd", "..................x", "..secret", "...etc"])
def test_relative_imports_may_not_climb_out_of_the_search_path(tmp_path: Path, module: str) -> None:
    write(tmp_path, "secret.py", HELPER)
    main = write(tmp_path / "fx", "main.py", importing(module))
    expect_import_error(main, "E011")


@pytest.mark.parametrize("module", ["os", "sys", "subprocess", "etc.passwd", "passwd", "shaderkit_evil", "numpy",
                                    "lark", "hypothesis", "tests.fuzz.generator", "encodings.idna"])
def test_a_module_named_like_a_system_or_python_module_is_looked_up_only_in_the_search_path(
        tmp_path: Path, module: str) -> None:
    expect_import_error(write(tmp_path, "main.py", importing(module, "path")), "E010")


@pytest.mark.parametrize("line", ["from /etc/passwd import x", "from . /etc import x", "from 'x.py' import f",
                                  "import os", "import os.path as p", "from os import *"])
def test_absolute_looking_and_python_imports_are_refused(tmp_path: Path, line: str) -> None:
    main = write(tmp_path, "main.py", line + "\n\n" + frag("return vec4(1.0)"))
    r = bounded(compile_path, str(main), None, audit=True)
    assert r.kind == "error" and r.codes[0] in ("E001", "E002", "E010"), str(r)
    assert_confined(r, [tmp_path])


def test_a_symlinked_file_out_of_the_search_path_is_refused_unread(tmp_path: Path) -> None:
    outside = write(tmp_path / "outside", "evil.py", HELPER)
    fx = tmp_path / "fx"
    fx.mkdir()
    os.symlink(outside, fx / "evil.py")
    os.symlink("/etc/passwd", fx / "passwd.py")
    for module in ("evil", "passwd"):
        main = write(fx, f"main_{module}.py", importing(module))
        expect_import_error(main, "E011")


def test_a_symlinked_folder_out_of_the_search_path_is_refused_unread(tmp_path: Path) -> None:
    fx = tmp_path / "fx"
    fx.mkdir()
    stdlib = Path(os.__file__).parent
    os.symlink(stdlib, fx / "py")
    main = write(fx, "main.py", importing("py.os", "path"))
    expect_import_error(main, "E011")


def test_an_include_folder_does_not_open_the_rest_of_the_disk(tmp_path: Path) -> None:
    shared = write(tmp_path / "shared", "extra.py", HELPER).parent
    main = write(tmp_path / "fx", "main.py", importing("extra"))
    r = bounded(compile_path, str(main), [str(shared)], audit=True)
    assert r.kind == "ok", str(r)
    assert_confined(r, [main.parent, shared])


# ---------------------------------------------------------------------------------------------
# Effect code is never executed


def harmful(marker: Path) -> list[str]:
    m = str(marker)
    return [
        f"open({m!r}, 'w').write('x')",
        f"__import__('os').system('touch {m}')",
        f"__import__('pathlib').Path({m!r}).write_text('x')",
        f"exec(\"open({m!r}, 'w').write('x')\")",
        f"eval(\"__import__('os').system('touch {m}')\")",
    ]


def test_module_level_code_in_the_effect_never_runs(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    for k, code in enumerate(harmful(marker)):
        main = write(tmp_path, f"main{k}.py", code + "\n\n" + frag("return vec4(1.0)"))
        r = bounded(compile_path, str(main), None, audit=True)
        assert r.kind == "error", f"{code}: {r}"
        assert_confined(r, [tmp_path])
        assert not marker.exists(), code


@pytest.mark.parametrize("where", ["default", "decorator", "helper body", "class body", "entry body", "annotation",
                                   "option", "texture"])
def test_code_anywhere_in_an_effect_never_runs(tmp_path: Path, where: str) -> None:
    marker = tmp_path / "pwned"
    code = harmful(marker)[1]
    text = {
        "default": f"def h(x: float = {code}) -> float:\n    return x\n\n" + frag("return vec4(h())"),
        "decorator": f"@{code}\ndef h(x: float) -> float:\n    return x\n\n" + frag("return vec4(1.0)"),
        "helper body": f"def h(x: float) -> float:\n    y = {code}\n    return x\n\n" + frag("return vec4(h(1.0))"),
        "class body": f"class U(Uniforms):\n    t: float = {code}\n\n" + frag("return vec4(1.0)"),
        "entry body": frag(f"y = {code}\nreturn vec4(1.0)"),
        "annotation": f"def h(x: {code}) -> float:\n    return 1.0\n\n" + frag("return vec4(h(1.0))"),
        "option": f"F = option({code})\n\n" + frag("return vec4(1.0)"),
        "texture": f"tex = Texture2D(filter={code})\n\n" + frag("return vec4(1.0)"),
    }[where]
    main = write(tmp_path, "main.py", text)
    r = bounded(compile_path, str(main), None, audit=True)
    assert r.kind == "error", str(r)
    assert_confined(r, [tmp_path])
    assert not marker.exists()


@pytest.mark.parametrize("form", ["from evil import f", "from evil import *", "from .evil import f"])
def test_an_imported_sibling_module_is_parsed_never_executed(tmp_path: Path, form: str) -> None:
    marker = tmp_path / "pwned"
    evil = "\n".join(harmful(marker)) + "\nimport os\nos.system('touch " + str(marker) + "')\n\n" + HELPER
    write(tmp_path, "evil.py", evil)
    main = write(tmp_path, "main.py", form + "\n\n" + frag("return vec4(1.0)"))
    r = bounded(compile_path, str(main), None, audit=True)
    assert r.kind == "error", str(r)
    assert_confined(r, [tmp_path])
    assert not marker.exists()
    assert not any(e == "import" and "evil" in a for e, a in r.events)


def test_a_valid_effect_importing_a_sibling_opens_only_the_two_files_and_the_library(tmp_path: Path) -> None:
    write(tmp_path, "helpers.py", HELPER)
    main = write(tmp_path, "main.py", "from helpers import f\nfrom library.noise import hash12\n\n"
                 + frag("return vec4(f(hash12(v.uv)))"))
    r = bounded(compile_path, str(main), None, audit=True)
    assert r.kind == "ok", str(r)
    assert_confined(r, [tmp_path])
    opened = {os.path.realpath(a) for e, a in r.events if e == "open"}
    assert opened == {os.path.realpath(main), os.path.realpath(tmp_path / "helpers.py"),
                      os.path.realpath(REPO / "library" / "noise.py")}, opened


# ---------------------------------------------------------------------------------------------
# Hostile path and file names reach generated code only as inert text (issue 19, security 1)
#
# The effect's folder, its file name (which is the effect's name) and an imported module's
# folder hold each hostile string; every target is emitted and must (a) still validate
# (glslangValidator, naga, Python's `compile` of the NumPy module: compiled, never executed),
# (b) differ from the outputs for an ordinary name only inside comments or string literals,
# and (c) carry the name back exactly where it is shown (the NumPy docstrings). `/` and NUL
# cannot be in a file name; `*/` is made from a folder name ending in `*`.

import ast as _pyast  # noqa: E402  (this section's own imports, kept with it)
import io as _io  # noqa: E402
import json as _json  # noqa: E402
import re as _re  # noqa: E402
import tokenize as _tokenize  # noqa: E402

HOSTILE_NAMES = [
    'd""" + __import__("os").system("touch pwned") + """',
    "q'''+__import__('os').system('touch pwned')+'''",
    "back\\slash\\U0001\\N{x}\\",
    "line\nfn injected() {}\nbreak",
    "cr\rvt\x0bff\x0cesc\x1b[31mdel\x7f",
    "nel\x85ls\u2028ps\u2029",
    "star*",
    "#hash ${x} `tick` <script> {{}} %s",
    "non-ascii é 漢字 😀",
]
PLAIN = "plain"

HOSTILE_MAIN = '''from helpers import half


class A(Attributes):
    pos: vec3


class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@vertex
def vs(a: A) -> V:
    return V(vec4(a.pos, 1.0), a.pos.xy)


@fragment
def fs(v: V) -> vec4:
    return vec4(half(v.uv.x), v.uv.y, 0.25, 1.0)


class C(Attributes):
    gid: uvec3 = builtin.global_invocation_id


@compute(workgroup_size=(4, 1, 1))
def cs(c: C) -> float:
    return half(float(c.gid.x))
'''
HOSTILE_HELPER = "def half(x: float) -> float:\n    return x * 0.5\n"
HOSTILE_TARGETS = ("glsl330", "glsl450", "gles300", "wgsl", "numpy")


def _hostile_tree(root: Path, name: str) -> Path:
    """`root/<name>/<name>.py` importing `helpers` from `root/<name>/lib<name>`... (via include)."""
    folder = root / name / "x"
    lib = root / name / ("lib" + name)
    folder.mkdir(parents=True)
    lib.mkdir()
    (lib / "helpers.py").write_text(HOSTILE_HELPER)
    (folder / (name + ".py")).write_text(HOSTILE_MAIN)
    return folder / (name + ".py")


def _hostile_load(root: Path, name: str):
    path = _hostile_tree(root, name)
    return load(path, include=str(path.parent.parent / ("lib" + name)))


def _c_code(text: str) -> str:
    """GLSL / WGSL / JS text without its `//` line comments (none of ours is inside a string)."""
    return "\n".join(_re.sub(r"//.*", "//", line) for line in text.split("\n"))


def _python_code(text: str) -> str:
    """The NumPy module's AST dump with every string constant and comment blanked."""
    tree = _pyast.parse(text)
    for node in _pyast.walk(tree):
        if isinstance(node, _pyast.Constant) and isinstance(node.value, str):
            node.value = ""
    return _pyast.dump(tree)


@pytest.fixture(scope="module")
def hostile_plain(tmp_path_factory):
    return _hostile_load(tmp_path_factory.mktemp("plain"), PLAIN)


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=[ascii(n)[1:30] for n in HOSTILE_NAMES])
def test_a_hostile_path_is_inert_text_in_every_target(tmp_path: Path, monkeypatch, hostile_plain, name: str) -> None:
    monkeypatch.chdir(tmp_path)  # where the payloads would `touch pwned`
    effect = _hostile_load(tmp_path, name)
    assert effect.name == name
    for target in HOSTILE_TARGETS:
        mine, theirs = effect.outputs(target), hostile_plain.outputs(target)
        assert len(mine) == len(theirs)
        for m, t in zip(mine, theirs, strict=True):
            assert m.emitted.text.count("\n") == t.emitted.text.count("\n"), "a name added a line"
            assert len(m.emitted.source_map) == len(t.emitted.source_map)
            if target == "numpy":
                code = compile(m.emitted.text, "<hostile>", "exec")  # valid Python; not executed
                assert code is not None
                assert _python_code(m.emitted.text) == _python_code(t.emitted.text)
                toks = list(_tokenize.generate_tokens(_io.StringIO(m.emitted.text).readline))
                assert not [tk for tk in toks if tk.type == _tokenize.ERRORTOKEN]
            else:
                assert _c_code(m.emitted.text) == _c_code(t.emitted.text)
    # the docstrings read back the exact names (escaped text, not a changed text)
    doc = _pyast.get_docstring(_pyast.parse(effect.compile("numpy")), clean=False)
    assert str(effect.path) in doc and f"`{name}`" in doc
    helper_docs = [_pyast.get_docstring(f, clean=False) for f in _pyast.walk(_pyast.parse(effect.compile("numpy")))
                   if isinstance(f, _pyast.FunctionDef)]
    lib = str(Path(effect.path).parent.parent.resolve() / ("lib" + name) / "helpers.py")
    assert any(d and f"[{lib}:1]" in d for d in helper_docs), helper_docs
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=[ascii(n)[1:30] for n in HOSTILE_NAMES])
def test_a_hostile_path_still_validates(tmp_path: Path, name: str) -> None:
    from conftest import missing

    from shaderkit.validate import naga
    from shaderkit.validate.glslang import ToolNotFoundError, find_tool
    from shaderkit.validate.run import validate_output

    try:
        find_tool("glslangValidator")
    except ToolNotFoundError as e:
        missing(str(e))
    reason = naga.unavailable_reason()
    if reason:
        missing(reason)
    effect = _hostile_load(tmp_path, name)
    for target in ("glsl330", "glsl450", "gles300", "wgsl"):
        for out in effect.outputs(target):
            errors = [d for d in validate_output(effect.program, out) if d.severity == "error"]
            assert errors == [], (target, errors)


def test_a_hostile_path_runs_on_every_backend_with_the_right_numbers(tmp_path: Path, monkeypatch) -> None:
    import numpy as np
    from conftest import missing

    from shaderkit.runtime import gl, webgpu
    from shaderkit.validate import naga

    monkeypatch.chdir(tmp_path)
    effect = _hostile_load(tmp_path, HOSTILE_NAMES[0])
    uv = np.array([[[0.5, 0.25], [1.0, 0.75]]], np.float32)
    want = np.array([[[0.25, 0.25, 0.25, 1.0], [0.5, 0.75, 0.25, 1.0]]], np.float32)
    np.testing.assert_allclose(effect.run("fs", inputs={"uv": uv})["color"], want)
    np.testing.assert_allclose(effect.run("cs", grid=(4, 1, 1))["value"][0, 0, :, 0], [0, 0.5, 1, 1.5])
    naga.configure_backends(["Vulkan"])  # (wgpu's GL adapter would take moderngl's context)
    for backend, runtime in (("glsl", gl), ("wgsl", webgpu)):
        reason = runtime.unavailable_reason()
        if reason is not None:
            missing(f"{backend}: {reason}")
        np.testing.assert_allclose(effect.run("fs", backend=backend, inputs={"uv": uv})["color"], want, atol=1e-6)
    assert not (tmp_path / "pwned").exists()


def _js_code(text: str) -> str:
    """JS text with its JSON string literals emptied, then its `//` comments."""
    return _c_code(_re.sub(r'"(?:[^"\\\n]|\\.)*"', '""', text))


def _packages(root: Path, name: str) -> dict[str, str]:
    from shaderkit.variants.build import EffectSource, build_variants
    from shaderkit.variants.package import package_files

    path = _hostile_tree(root, name)
    src = EffectSource.from_file(path, [str(path.parent.parent / ("lib" + name))])
    result = build_variants(src, None, ("gles300", "wgsl"), jobs=1, validate=False)
    assert result.ok
    files, _ = package_files(["threejs", "webgpu"], result.variants, result.spaces)
    return {rel[len(name):]: text for rel, text in files.items()}  # by kind: `.three.js` ...


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=[ascii(n)[1:30] for n in HOSTILE_NAMES])
def test_a_hostile_name_stays_inside_the_engine_packages_comments(tmp_path: Path, name: str) -> None:
    import shutil
    import subprocess

    from conftest import missing

    node = shutil.which("node")
    if node is None:
        missing("node is not on PATH")
    mine, plain = _packages(tmp_path / "h", name), _packages(tmp_path / "p", PLAIN)
    assert mine.keys() == plain.keys() == {".three.js", ".webgpu.json", ".webgpu.js"}
    assert _json.loads(mine[".webgpu.json"])["effect"] == name
    for kind in (".three.js", ".webgpu.js"):
        assert mine[kind].count("\n") == plain[kind].count("\n"), "a name added a line"
        assert _js_code(mine[kind]) == _js_code(plain[kind])
        f = tmp_path / ("m" + kind.replace(".", "_") + ".mjs")
        f.write_text(mine[kind], encoding="utf-8")
        done = subprocess.run([node, "--check", str(f)], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, (kind, done.stderr)


# The escaping itself, over any text (surrogates and every separator included): a comment stays
# one inert line, a docstring reads back exactly (`ast.literal_eval`: literals only, nothing
# runs), and ordinary text is left as it is (so ordinary paths give byte-identical outputs).

from hypothesis import given as _given  # noqa: E402
from hypothesis import settings as _settings  # noqa: E402
from hypothesis import strategies as _st  # noqa: E402

from shaderkit.backends.text_safety import comment_text, docstring_text  # noqa: E402

_ANY_TEXT = _st.text(_st.characters(blacklist_categories=()), max_size=40) | _st.text(
    _st.sampled_from('"\'\\*/\n\r\x0b\x0c\x85\u2028\u2029\x00\x1b\u202eé#{}$`'), max_size=20)


def _ordinary(s: str) -> bool:
    return s.isprintable() and not any(c in s for c in "\\\"'") and "*/" not in s


@_settings(max_examples=400, deadline=None)
@_given(_ANY_TEXT)
def test_comment_text_is_one_inert_line(s: str) -> None:
    for ascii_only in (False, True):
        c = comment_text(s, ascii_only=ascii_only)
        assert c.isprintable() and "*/" not in c and not c.endswith("\\")
        assert c.isascii() or not ascii_only
        if _ordinary(s) and (s.isascii() or not ascii_only):
            assert c == s


@_settings(max_examples=400, deadline=None)
@_given(_ANY_TEXT)
def test_docstring_text_reads_back_exactly(s: str) -> None:
    d = docstring_text(s)
    assert d.isprintable() and '"' not in d
    assert _pyast.literal_eval('"""' + d + '"""') == s
    module = f'def f():\n    """{d}"""\n    return 1\n'
    tree = _pyast.parse(module)
    assert _pyast.get_docstring(tree.body[0], clean=False) == s
    assert len(tree.body) == 1 and len(tree.body[0].body) == 2
    if _ordinary(s):
        assert d == s
