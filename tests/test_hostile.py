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
from proc_tree import descendants

from shaderkit.api import load, load_source
from shaderkit.diagnostics import ShaderkitError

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
    proc = subprocess.run([sys.executable, "-m", "shaderkit", "check", str(p)], capture_output=True, text=True,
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


# =============================================================================================
# Hostile output locations, concurrent builds, interrupts, and odd indentation / encodings
# (issue 19 items 9, 10, 17, 20). These run the real command line in subprocesses: whatever the
# place, the result is a clean success or one line naming the path (exit 1), never "internal
# error" (exit 3) or a traceback, and never a half-written output or a leftover temporary.

import random  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402

FADE = str(REPO / "library" / "fade.py")


def shaderkit(*args: str, cwd: Path = REPO, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "shaderkit", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=timeout)


def _leftovers(root: Path) -> list[str]:
    """Temporaries or staging folders a failed (or finished) write left behind."""
    return sorted(str(p) for p in root.rglob(".*") if p.name.endswith((".tmp", ".staging"))
                  or ".staging-" in p.name)


def _place(tmp: Path, kind: str) -> str:
    """An output location of the given hostile kind, made under `tmp`."""
    (tmp / "file").write_text("x")
    if kind == "a file":
        return str(tmp / "file")
    if kind == "under a file":
        return str(tmp / "file" / "out")
    if kind == "a link to a file":
        (tmp / "lnk").symlink_to(tmp / "file")
        return str(tmp / "lnk")
    if kind == "a dangling link":
        (tmp / "dangling").symlink_to(tmp / "nowhere")
        return str(tmp / "dangling")
    if kind == "a link loop":
        (tmp / "l1").symlink_to(tmp / "l2")
        (tmp / "l2").symlink_to(tmp / "l1")
        return str(tmp / "l1" / "out")
    if kind == "a fifo":
        os.mkfifo(tmp / "fifo")
        return str(tmp / "fifo")
    if kind == "a device":
        return os.devnull
    if kind == "a name too long":
        return str(tmp / ("n" * 260) / "out")
    if kind == "an output name taken by a folder":
        (tmp / "out" / "fade.wgsl").mkdir(parents=True)
        (tmp / "out" / "files").write_text("not a folder")  # (variants writes files/...)
        return str(tmp / "out")
    if kind == "a newline in the name":
        return str(tmp / "new\nline")
    if kind == "a link to a folder":
        (tmp / "real").mkdir()
        (tmp / "to_real").symlink_to(tmp / "real")
        return str(tmp / "to_real")
    raise ValueError(kind)


PLACES = ["a file", "under a file", "a link to a file", "a dangling link", "a link loop", "a fifo", "a device",
          "a name too long", "an output name taken by a folder", "a newline in the name", "a link to a folder"]
OK_PLACES = {"a newline in the name", "a link to a folder"}


@pytest.mark.parametrize("kind", PLACES)
@pytest.mark.parametrize("command", ["compile", "variants", "crossval"])
def test_hostile_output_location(tmp_path: Path, kind: str, command: str) -> None:
    place = _place(tmp_path, kind)
    args = {"compile": ["compile", FADE, "-o", place],
            "variants": ["variants", FADE, "-t", "glsl330,wgsl", "--no-validate", "--no-cache", "-o", place],
            "crossval": ["crossval", FADE, "--backend", "numpy", "--size", "4", "--images", place]}[command]
    before = _contents(tmp_path)
    r = shaderkit(*args)
    assert r.returncode in (0, 1), (r.returncode, r.stderr)
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert _leftovers(tmp_path) == []
    if kind in OK_PLACES or (command == "crossval" and kind == "an output name taken by a folder"):
        assert r.returncode == 0, r.stderr  # (crossval's image names don't collide with these)
        return
    assert r.returncode == 1, r.stderr
    assert "cannot write" in r.stderr, r.stderr
    assert _contents(tmp_path) == before, "a refused output changed the folder"


def _contents(root: Path) -> dict[str, object]:
    """Every path under `root`: a file's bytes, a link's target, or "folder"."""
    out: dict[str, object] = {}
    for p in root.rglob("*"):
        if p.is_symlink():
            out[str(p)] = os.readlink(p)
        elif p.is_file():
            out[str(p)] = p.read_bytes()
        else:
            out[str(p)] = "folder" if p.is_dir() else "other"
    return out


def test_concurrent_compiles_into_one_folder_write_whole_files(tmp_path: Path) -> None:
    """Four `compile`s of different effects into one folder at once, a few rounds: every run
    succeeds, every file is exactly what a compile alone writes, nothing is left over."""
    groups = [["fade.py", "toon.py"], ["melt.py"], ["outline.py", "noise.py"], ["jelly.py", "lighting.py"]]
    reference = tmp_path / "reference"
    for g in groups:
        r = shaderkit("compile", *[str(REPO / "library" / n) for n in g], "-o", str(reference))
        assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for _ in range(3):
        procs = [subprocess.Popen([sys.executable, "-m", "shaderkit", "compile",
                                   *[str(REPO / "library" / n) for n in g], "-o", str(out)],
                                  cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for g in groups]
        errs = [p.communicate(timeout=300)[1] for p in procs]
        assert [p.returncode for p in procs] == [0] * len(groups), errs
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in reference.iterdir())
    for p in reference.iterdir():
        assert (out / p.name).read_bytes() == p.read_bytes(), p.name
    assert _leftovers(tmp_path) == []


def test_concurrent_variant_builds_into_one_folder_leave_a_consistent_manifest(tmp_path: Path) -> None:
    import json

    out = tmp_path / "out"
    narrowings = [["--option", "MASK=0"], ["--option", "MASK=1,2"], ["--option", "CURVED=false"]]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for _ in range(3):
        procs = [subprocess.Popen([sys.executable, "-m", "shaderkit", "variants", str(REPO / "library" / "crt.py"),
                                   "-t", "glsl330,wgsl", "--no-validate", "--no-cache", *n, "-o", str(out)],
                                  cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for n in narrowings]
        errs = [p.communicate(timeout=300)[1] for p in procs]
        assert [p.returncode for p in procs] == [0] * len(narrowings), errs
        m = json.loads((out / "manifest.json").read_text())
        named = {r["path"] for e in m["effects"] for v in e["variants"] for recs in v["files"].values() for r in recs}
        present = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()} - {"manifest.json"}
        assert named == present
    assert _leftovers(tmp_path) == []


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="watches the process tree through /proc")
@pytest.mark.parametrize("moment", ["check while glslang runs", "crossval after its first row",
                                    "variants while its workers validate", "variants -j 1 mid-build"])
def test_interrupt_at_a_moment(tmp_path: Path, moment: str, require_tool) -> None:
    require_tool("glslangValidator")
    parallax = str(REPO / "library" / "parallax.py")
    args = {"check while glslang runs": ["check", parallax],
            "crossval after its first row": ["crossval", parallax, "--backend", "numpy", "--size", "32"],
            "variants while its workers validate": ["variants", parallax, "-t", "glsl330,wgsl", "--no-cache", "-j",
                                                    "2", "-o", str(tmp_path / "out")],
            "variants -j 1 mid-build": ["variants", parallax, "-t", "glsl330", "--no-cache", "-j", "1", "-o",
                                        str(tmp_path / "out")]}[moment]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    if moment == "variants -j 1 mid-build":  # validation in this process, glslang as processes: a child to see
        env["SHADERKIT_GLSLANG"] = "process"
    p = subprocess.Popen([sys.executable, "-m", "shaderkit", *args], cwd=REPO, env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(p.stdout.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while p.poll() is None and time.monotonic() < deadline:
        if moment.startswith("crossval") and any(line.startswith("parallax") for line in lines):
            break  # (a row: past the header, in the runs)
        if not moment.startswith("crossval") and descendants(p.pid) >= 1:
            break
        time.sleep(0.02)
    time.sleep(0.2)
    assert p.poll() is None, "it finished before the interrupt"
    os.killpg(p.pid, signal.SIGINT)
    p.wait(timeout=120)
    reader.join(10)
    err = p.stderr.read()
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1] == "shaderkit: interrupted", err
    assert not (tmp_path / "out").exists()


def _reindent(text: str, rng: random.Random, mix: bool) -> str:
    """`text` with each 4-space indentation unit written as a tab or 4 spaces: one choice for
    the whole file (`mix` False: Python accepts it) or a choice per line (often a TabError)."""
    whole = rng.choice(["\t", "    "])
    out = []
    for line in text.split("\n"):
        stripped = line.lstrip(" ")
        units, rest = divmod(len(line) - len(stripped), 4)
        unit = rng.choice(["\t", "    ", " \t", "\t    "[: rng.randint(1, 5)]]) if mix else whole
        out.append(unit * units + " " * rest + stripped)
    return "\n".join(out)


@pytest.mark.parametrize("seed", range(3))
def test_reindented_library_effects_are_judged_as_python_judges_them(seed: int) -> None:
    """Every library effect with its indentation rewritten in tabs, or in a random mix of tabs
    and spaces: accepted exactly when Python accepts it; a TabError is E001 at Python's line."""
    from shaderkit.diagnostics import ShaderkitError
    from shaderkit.frontend.parser import parse_module

    rng = random.Random(seed)
    for path in sorted((REPO / "library").glob("*.py")):
        for mix in (False, True):
            text = _reindent(path.read_text(), rng, mix)
            try:
                compile(text, str(path), "exec")
                python = None
            except SyntaxError as e:
                python = e
            try:
                parse_module(text, str(path))
                ours = None
            except ShaderkitError as e:
                ours = e.diagnostics[0]
            assert (python is None) == (ours is None), (path.name, mix, python, ours)
            if isinstance(python, TabError):
                assert "tabs and spaces" in ours.message and ours.span.line == python.lineno, (path.name, ours)


def test_every_library_effect_with_a_bom_gives_the_same_outputs() -> None:
    for path in sorted((REPO / "library").glob("*.py")):
        text = path.read_text()
        plain, bom = load_source(text, str(path)), load_source("\ufeff" + text, str(path))
        for t in ("glsl330", "wgsl", "numpy"):
            assert [o.emitted.text for o in plain.outputs(t)] == [o.emitted.text for o in bom.outputs(t)], path


# =============================================================================================
# Hostile `Effect.run` arguments (issue 19, items 6, 7, 14, 21): every argument x each bad
# shape, on every backend, ends in `ShaderInputError` naming the argument, before anything
# runs or is allocated; never a raw TypeError / ValueError / OverflowError, a MemoryError, a
# driver error, a silent wrap of an integer or a silent truncation of a float size.

import numpy as np  # noqa: E402

from shaderkit.runtime.npshader import ShaderInputError  # noqa: E402

RUN_EFFECT = '''class U(Uniforms):
    gain: float = 1.0
    k: int = 1
    u: uint = uint(1)

tex = Texture2D(filter="nearest", wrap="clamp")

class VI(Attributes):
    x: float
    i: int
    t: uint

class VO(Varyings):
    position: vec4 = builtin.position
    x: float
    i: int
    t: uint

@vertex
def vs(p: U, a: VI) -> VO:
    return VO(position=vec4(a.x, 0.0, 0.0, 1.0), x=a.x * p.gain, i=a.i + p.k, t=a.t + p.u)

class FI(Varyings):
    position: vec4 = builtin.position
    x: float

@fragment
def fs(p: U, v: FI) -> vec4:
    return vec4(v.x * p.gain, v.position.x, sample_lod(tex, vec2(v.x, 0.5), 0.0).r, float(p.k) + float(p.u))

class FP(Varyings):
    position: vec4 = builtin.position

@fragment
def fp(v: FP) -> vec4:
    return vec4(v.position.x * 0.001, v.position.y * 0.001, 0.25, 1.0)

class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id

@compute(workgroup_size=(4, 1, 1))
def k(p: U, c: CS) -> vec4:
    return vec4(float(c.gid.x), float(c.gid.y), float(p.k), float(p.u))
'''

_X = np.zeros((4, 1), np.float32)
_TEX = {"tex": np.ones((4, 4, 4), np.float32)}
_VERT = {"x": _X, "i": np.zeros((4, 1), np.int32), "t": np.zeros((4, 1), np.uint32)}
_RAGGED = [[1.0], [1.0, 2.0]]


def _fs(**kw: object) -> dict:
    return {"entry": "fs", "inputs": {"x": _X}, "textures": _TEX, **kw}


# (case, run() keyword arguments, what the message must name)
BAD_RUN_ARGS: list[tuple[str, dict, str]] = [
    ("entry int", {"entry": 3}, "entry"),
    ("entry list", {"entry": ["fs"]}, "entry"),
    ("entry None", {"entry": None}, "entry"),
    ("entry unknown", {"entry": "nope"}, "entry point 'nope'"),
    ("backend int", _fs(backend=3), "backend"),
    ("backend list", _fs(backend=["glsl"]), "backend"),
    ("backend None", _fs(backend=None), "backend"),
    ("backend unknown", _fs(backend="vulkan"), "backend"),
    ("inputs list", _fs(inputs=[1, 2]), "inputs"),
    ("inputs str", _fs(inputs="abc"), "inputs"),
    ("inputs int", _fs(inputs=3), "inputs"),
    ("inputs array", _fs(inputs=_X), "inputs"),
    ("inputs int key", _fs(inputs={1: _X}), "inputs"),
    ("inputs unknown field", _fs(inputs={"x": _X, "nope": _X}), "'nope'"),
    ("input missing", _fs(inputs={}), "'x'"),
    ("input None", _fs(inputs={"x": None}), "stage input 'x'"),
    ("input ragged", _fs(inputs={"x": _RAGGED}), "stage input 'x'"),
    ("input str", _fs(inputs={"x": "abc"}), "stage input 'x'"),
    ("input dict", _fs(inputs={"x": {"a": 1}}), "stage input 'x'"),
    ("input scalar", _fs(inputs={"x": np.float32(1)}), "stage input 'x'"),
    ("input 4-D", _fs(inputs={"x": np.zeros((2, 2, 2, 1), np.float32)}), "stage input 'x'"),
    ("input wrong kind", _fs(inputs={"x": np.zeros((4, 1), np.int32)}), "stage input 'x'"),
    ("input bool for float", _fs(inputs={"x": np.zeros((4, 1), bool)}), "stage input 'x'"),
    ("int input over int32", {"entry": "vs", "inputs": {**_VERT, "i": np.full((4, 1), 2**33 + 1)}}, "stage input 'i'"),
    ("int input under int32", {"entry": "vs", "inputs": {**_VERT, "i": np.full((4, 1), -(2**31) - 1)}},
     "stage input 'i'"),
    ("uint input over uint32", {"entry": "vs", "inputs": {**_VERT, "t": np.full((4, 1), 2**33, np.uint64)}},
     "stage input 't'"),
    ("input lanes disagree", {"entry": "vs", "inputs": {**_VERT, "i": np.zeros((5, 1), np.int32)}},
     "stage input 'i'"),
    ("uniforms list", _fs(uniforms=[1]), "uniforms"),
    ("uniforms str", _fs(uniforms="gain"), "uniforms"),
    ("uniforms int key", _fs(uniforms={1: 2.0}), "uniforms"),
    ("uniform unknown", _fs(uniforms={"nope": 1.0}), "'nope'"),
    ("uniform None", _fs(uniforms={"gain": None}), "uniform 'gain'"),
    ("uniform str", _fs(uniforms={"gain": "1"}), "uniform 'gain'"),
    ("uniform ragged", _fs(uniforms={"gain": _RAGGED}), "uniform 'gain'"),
    ("uniform per lane", _fs(uniforms={"gain": np.ones(4, np.float32)}), "uniform 'gain'"),
    ("uniform bool for int", _fs(uniforms={"k": True}), "uniform 'k'"),
    ("uniform float for int", _fs(uniforms={"k": 2.5}), "uniform 'k'"),
    ("uniform 2**40 for int", _fs(uniforms={"k": 2**40}), "uniform 'k'"),
    ("uniform 2**70 for int", _fs(uniforms={"k": 2**70}), "uniform 'k'"),
    ("uniform -1 for uint", _fs(uniforms={"u": -1}), "uniform 'u'"),
    ("uniform uint64 2**33", _fs(uniforms={"u": np.uint64(2**33)}), "uniform 'u'"),
    ("uniform 2**32 for uint", _fs(uniforms={"u": 2**32}), "uniform 'u'"),
    ("uniform block not a dict", _fs(uniforms={"U": 3}), "'U'"),
    ("uniform block bad field", _fs(uniforms={"U": {"nope": 1}}), "'nope'"),
    ("uniform block int key", _fs(uniforms={"U": {1: 1}}), "uniforms['U']"),
    ("textures list", _fs(textures=[1]), "textures"),
    ("textures str", _fs(textures="tex"), "textures"),
    ("texture unknown", _fs(textures={**_TEX, "nope": _TEX["tex"]}), "'nope'"),
    ("texture unbound", _fs(textures={}), "'tex'"),
    ("texture None", _fs(textures={"tex": None}), "texture 'tex'"),
    ("texture 0 rows", _fs(textures={"tex": np.zeros((0, 4, 4), np.float32)}), "texture 'tex'"),
    ("texture 0 columns", _fs(textures={"tex": np.zeros((4, 0, 4), np.float32)}), "texture 'tex'"),
    ("texture ragged", _fs(textures={"tex": [_RAGGED]}), "texture 'tex'"),
    ("texture 2-D", _fs(textures={"tex": np.zeros((4, 4), np.float32)}), "texture 'tex'"),
    ("texture 5 channels", _fs(textures={"tex": np.zeros((4, 4, 5), np.float32)}), "texture 'tex'"),
    ("texture ints", _fs(textures={"tex": np.zeros((4, 4, 4), np.int32)}), "texture 'tex'"),
    ("grid negative", {"entry": "fp", "grid": (-2, 3)}, "grid"),
    ("grid float", {"entry": "fp", "grid": (2.5, 3)}, "grid"),
    ("grid whole float", {"entry": "fp", "grid": (2.0, 3)}, "grid"),
    ("grid float array", {"entry": "fp", "grid": np.array([2.0, 3.0])}, "grid"),
    ("grid NaN", {"entry": "fp", "grid": (float("nan"), 3)}, "grid"),
    ("grid inf", {"entry": "fp", "grid": (float("inf"), 3)}, "grid"),
    ("grid int", {"entry": "fp", "grid": 4}, "grid"),
    ("grid str", {"entry": "fp", "grid": "ab"}, "grid"),
    ("grid bool", {"entry": "fp", "grid": (True, 2)}, "grid"),
    ("grid None size", {"entry": "fp", "grid": (None, 2)}, "grid"),
    ("grid 2**40", {"entry": "fp", "grid": (2**40, 1)}, "grid"),
    ("grid 4-D", {"entry": "fp", "grid": (2, 3, 4, 5)}, "grid"),
    ("grid missing", {"entry": "fp"}, "grid"),
    ("grid over memory", {"entry": "fp", "grid": (100000, 100000)}, "grid (100000, 100000)"),
    ("grid mismatches inputs", _fs(grid=(3, 3)), "grid"),
    ("compute grid missing", {"entry": "k"}, "grid"),
    ("compute grid float", {"entry": "k", "grid": (4.0, 1, 1)}, "grid"),
    ("compute grid negative", {"entry": "k", "grid": (-4, 1, 1)}, "grid"),
    ("compute grid 2-D", {"entry": "k", "grid": (4, 1)}, "grid"),
    ("compute grid not a multiple", {"entry": "k", "grid": (3, 1, 1)}, "grid"),
    ("compute grid over memory", {"entry": "k", "grid": (400000, 100000, 1)}, "grid (400000, 100000, 1)"),
]


@pytest.fixture(scope="module")
def run_effect():
    return load_source(RUN_EFFECT, "hostile_run.py")


def _backend_or_skip(backend: str) -> None:
    from conftest import missing

    if backend == "glsl":
        from shaderkit.runtime import gl

        if (reason := gl.unavailable_reason()) is not None:
            missing(f"no OpenGL: {reason}")
    elif backend == "wgsl":
        from shaderkit.runtime import webgpu
        from shaderkit.validate import naga

        if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
            naga.configure_backends(["Vulkan"])  # wgpu's GL adapter would break moderngl here
        if (reason := webgpu.unavailable_reason()) is not None:
            missing(f"no WebGPU adapter: {reason}")


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
@pytest.mark.parametrize(("case", "kwargs", "names"), BAD_RUN_ARGS, ids=[c[0] for c in BAD_RUN_ARGS])
def test_a_bad_run_argument_is_a_shader_input_error_naming_it(run_effect, backend: str, case: str, kwargs: dict,
                                                              names: str) -> None:
    kw = {"backend": backend, **kwargs}
    if case.startswith("backend"):
        kw["backend"] = kwargs["backend"]
    else:
        _backend_or_skip(backend)
    with pytest.raises(ShaderInputError) as info:
        run_effect.run(**kw)
    assert names in str(info.value), f"{case}: {info.value}"


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
def test_the_valid_neighbours_of_the_bad_arguments_run(run_effect, backend: str) -> None:
    """What the table refuses is refused for its shape, not because nothing runs: the same
    calls with good values run, and a Python int for a uint (19.21) is accepted."""
    _backend_or_skip(backend)
    out = run_effect.run("fs", backend, inputs={"x": _X}, textures=_TEX, uniforms={"k": 2, "u": 7, "gain": 2})
    assert np.allclose(out["color"][:, 3], 9.0)
    grid = run_effect.run("fp", backend, grid=[3, np.int64(5)])["color"]
    assert grid.shape == (3, 5, 4)
    big = run_effect.run("vs", backend, inputs={**_VERT, "i": np.full((4, 1), 2**31 - 2),
                                                "t": np.full((4, 1), 2**32 - 2, np.uint64)},
                         uniforms={"u": np.uint64(1)})
    assert big["i"].max() == 2**31 - 1 and big["t"].max() == 2**32 - 1


# Siblings of the table: seeded random mixes of good and bad values for every argument at once
# (so a check that only fires when the others are valid, or one that crashes on a combination,
# shows up). Each call either runs or raises `ShaderInputError`; nothing else escapes.

_POOL: dict[str, list[object]] = {
    "entry": ["fs", "fp", "vs", "k", "nope", 3, None, ["fs"]],
    "inputs": [None, {"x": _X}, _VERT, {}, [1], "x", {"x": None}, {"x": _RAGGED}, {1: _X},
               {"x": np.zeros((4, 2), np.float32)}, {**_VERT, "i": np.full((4, 1), 2**40)},
               {"x": np.zeros((2, 3, 1), np.float32)}],
    "uniforms": [None, {}, {"k": 3, "u": 7}, {"U": {"gain": 2.0}}, {"k": 2**33}, {"u": -2}, {"gain": "a"},
                 {"U": 1}, {"U": {"k": True}}, [("k", 1)], {"gain": _RAGGED}],
    "textures": [None, _TEX, {}, {"tex": None}, {"tex": np.zeros((0, 1, 4), np.float32)}, {"tex": _RAGGED},
                 {"tex": np.ones((2, 2, 4))}, {"tex": np.ones((2, 2, 4), np.int64)}, "tex"],
    "grid": [None, (4,), (2, 2), (4, 1, 1), (8, 2, 1), (2.0, 2), (-1, 2), (float("nan"),), 7, "22",
             (True, 1), [2, 2], (100000, 100000)],
}


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
def test_random_mixes_of_run_arguments_raise_only_shader_input_errors(run_effect, backend: str) -> None:
    _backend_or_skip(backend)
    rng = np.random.default_rng(19)
    ran = refused = 0
    for _ in range(150 if backend == "numpy" else 60):
        kw = {k: pool[int(rng.integers(len(pool)))] for k, pool in _POOL.items()}
        try:
            run_effect.run(backend=backend, **kw)
            ran += 1
        except ShaderInputError as exc:
            assert str(exc).strip(), kw
            refused += 1
        except Exception as exc:  # noqa: BLE001  (the property: nothing else escapes)
            if backend == "glsl" and kw["entry"] == "k" and type(exc).__name__ == "GlUnavailable":
                continue  # a valid compute call on GL: no compute stage there (documented)
            raise AssertionError(f"{type(exc).__name__}: {exc} for {kw}") from exc
    assert refused > 0


# ---------------------------------------------------------------------------------------------
# Runtimes: empty runs (issue 19 item 12). Every library entry point with a 0 in its lead gets
# NumPy's empty outputs from GL. WebGPU's 0-invocation runs (which aborted the process) are
# tested in a child process: tests/regressions/test_regress_empty_runs.py.


def _zero_cases():
    from shaderkit.crossval import make_case

    for path in sorted((REPO / "library").glob("*.py")):
        effect = load(path)
        for e in effect.program.entry_points:
            if e.stage.value == "compute":
                continue
            case = make_case(effect.program, e.name, 4)
            inputs = {k: v[:0] for k, v in case.inputs.items()}  # (0, ...) vertex, (0, 4, k) fragment
            grid = (0, 4) if case.grid is not None else None
            yield effect, e.name, inputs, case.textures, grid


def test_every_library_entry_point_runs_empty_on_numpy_and_gl() -> None:
    from shaderkit.runtime import gl
    from shaderkit.runtime.numpy_runner import run_numpy

    if gl.unavailable_reason() is not None:
        pytest.skip(f"no OpenGL: {gl.unavailable_reason()}")
    seen = 0
    for effect, entry, inputs, textures, grid in _zero_cases():
        ref = run_numpy(effect.numpy_module(), entry, inputs, textures=textures, grid=grid)
        got = gl.run_gl(effect.program, entry, inputs, textures=textures, grid=grid)
        assert {k: (v.shape, v.dtype) for k, v in got.items()} == {k: (v.shape, v.dtype) for k, v in ref.items()}
        assert all(0 in v.shape for v in ref.values()), (effect.name, entry)
        seen += 1
    assert seen >= 12


# ---------------------------------------------------------------------------------------------
# Huge constant expressions: folding is bounded (issue 19.13)
#
# An integer power of constants is refused before it is computed when it can't fit 32 bits
# (E041); constraints (`requires(...)`, `--where`) refuse integers past 64 bits and complex
# results (E708). Each case ends within the time bound whatever the numbers.


@pytest.mark.parametrize("expr", ["9 ** 9 ** 9", "2 ** 2 ** 40", "(-7) ** 99999999", "99999 ** 99999",
                                  "2 ** 31", "(-3) ** 21", "(2 ** 16) ** (2 ** 16)", "-(9 ** 9 ** 9)"])
def test_huge_integer_powers_are_E041_at_once(expr: str) -> None:
    expect_error(bounded(compile_text, frag(f"x = {expr}\nreturn vec4(1.0)")), "E041", seconds=2)


@pytest.mark.parametrize("expr", ["9.0 ** 9.0 ** 9.0", "3.0e38 * 10.0", "2.0 ** 999999.0"])
def test_huge_float_constants_are_errors_at_once(expr: str) -> None:
    r = bounded(compile_text, frag(f"x = {expr}\nreturn vec4(x)"))
    assert r.kind == "error" and r.seconds < 2, str(r)


@pytest.mark.parametrize("where", ["module constant", "option default", "uniform default", "parameter default"])
def test_huge_powers_anywhere_constant_are_E041(where: str) -> None:
    text = {
        "module constant": "X = 9 ** 9 ** 9\n\n" + frag("return vec4(float(X))"),
        "option default": "X = option(9 ** 9 ** 9)\n\n" + frag("return vec4(1.0)"),
        "uniform default": "class U(Uniforms):\n    n: int = 9 ** 9 ** 9\n\n" + frag("return vec4(1.0)"),
        "parameter default": "def h(n: int = 9 ** 9 ** 9) -> int:\n    return n\n\n" + frag("return vec4(1.0)"),
    }[where]
    expect_error(bounded(compile_text, text), "E041", seconds=2)


def constraint_space(requires: str, where: str | None = None) -> int:
    """The reachable variants of a two-option effect with these constraints."""
    from shaderkit.compiler import load_modules
    from shaderkit.variants.space import parse_expression, space_of

    text = f"MODE = option(0, choices=[0, 1, 2])\nFLAG = option(False)\n{requires}\n\n" + frag("return vec4(1.0)")
    space = space_of(load_modules(text, "c.py"))
    if where is not None:
        space = space.where(parse_expression(where, "<command line>"), where)
    return len(list(space.enumerate()))


CONSTRAINTS = ["MODE < 9 ** 9 ** 9", "MODE ** (9 ** 9) > 1", "(2 ** 62) * (2 ** 62) > MODE", "(-8) ** 0.5 > 1",
               "2.0 ** 99999 > MODE", "MODE < (-2) ** 0.5", "10 ** 10 ** 10 // 3 > 1",
               "MODE + 99999999999999999999999 * 99999999999999999999999 > 0"]


@pytest.mark.parametrize("expr", CONSTRAINTS)
def test_huge_constraints_are_E708_at_once(expr: str) -> None:
    expect_error(bounded(constraint_space, f"requires({expr})"), "E708", seconds=2)
    expect_error(bounded(constraint_space, "", expr), "E708", seconds=2)


@pytest.mark.parametrize("expr", ["MODE < " + "9" * 5000, "MODE < (1, 2)[0, 1]", "MODE < 1e999999"])
def test_unsupported_literals_in_constraints_are_E702(expr: str) -> None:
    r = bounded(constraint_space, f"requires({expr})")
    assert r.kind == "error" and r.seconds < 2, str(r)
    expect_error(bounded(constraint_space, "", expr), r.codes[0], seconds=2)


# ---------------------------------------------------------------------------------------------
# Hostile scene, texture and mesh files (issue 19.4, 19.7, 19.8, 19.11, 19.18)
#
# Every case is an E805 at the scene key (or at the scene), within the time and memory
# bounds, opens no file outside the scene's folder, and quotes nothing of a file that is not
# the scene.

SECRET = "TOPSECRET-CONTENT"
SCENE_HEAD = '[render]\nsize = [16, 16]\n\n[[objects]]\n'


@pytest.fixture(scope="module")
def warm_scenes(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Load a scene with an OBJ and PNG texture once, so that the children's audit logs hold
    the case's own file opens, not Pillow's plugin imports."""
    from PIL import Image

    from shaderkit.render.scene import load_scene

    d = tmp_path_factory.mktemp("warm")
    (d / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    Image.new("RGB", (2, 2)).save(d / "t.png")
    Image.new("RGB", (2, 2)).save(d / "t.jpg")
    (d / "s.toml").write_text(SCENE_HEAD + 'obj = "m.obj"\neffect = "library/standard.py"\n'
                              'textures = { albedo_map = "t.png" }\n\n[[objects]]\nmesh = "cube"\n'
                              'effect = "library/parallax.py"\n'
                              'textures = { height_map = "t.jpg", color_map = "t.png" }\n')
    load_scene(d / "s.toml")


def load_scene_reporting(path: str) -> str:
    """Load a scene; the rendered diagnostics (what the user reads), or "" when it loads."""
    from shaderkit.render.scene import load_scene

    try:
        load_scene(path)
    except ShaderkitError as e:
        return e.render()
    return ""


def png_bytes(w: int, h: int, depth: int = 8, ctype: int = 0, idat: bytes | None = None) -> bytes:
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    if idat is None:
        idat = zlib.compress((b"\0" + bytes(w * {0: 1, 2: 3, 4: 2, 6: 4}[ctype] * depth // 8)) * min(h, 64))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0))
            + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


def hostile_texture(kind: str, d: Path) -> str:
    """Make the file `kind` in folder `d`; the texture path the scene names."""
    if kind == "text file":
        (d / "t.png").write_text(SECRET + "\n")
    elif kind == "empty file":
        (d / "t.png").write_bytes(b"")
    elif kind == "bomb 20000x20000":
        (d / "t.png").write_bytes(png_bytes(20000, 20000))
    elif kind == "17000 wide":
        (d / "t.png").write_bytes(png_bytes(17000, 1))
    elif kind == "0x0":
        (d / "t.png").write_bytes(png_bytes(0, 0))
    elif kind == "truncated data":
        (d / "t.png").write_bytes(png_bytes(64, 64)[:60])
    elif kind == "16-bit damaged zlib":
        (d / "t.png").write_bytes(png_bytes(8, 8, 16, 6, idat=b"\x78\x9c" + SECRET.encode()))
    elif kind == "16-bit short data":
        (d / "t.png").write_bytes(png_bytes(8, 8, 16, 2, idat=__import__("zlib").compress(b"\0" * 10)))
    elif kind == "16-bit bad filter":
        (d / "t.png").write_bytes(png_bytes(2, 1, 16, 6, idat=__import__("zlib").compress(b"\x09" + bytes(16))))
    elif kind == "16-bit interlaced":
        data = bytearray(png_bytes(2, 2, 16, 6))
        data[28] = 1  # the interlace byte (the CRC is not checked before the refusal)
        (d / "t.png").write_bytes(bytes(data))
    elif kind == "fifo":
        os.mkfifo(d / "t.png")  # opening it would block forever
    elif kind == "directory":
        (d / "t.png").mkdir()
    elif kind == "absolute":
        return "/etc/hostname"
    elif kind == "escape":
        return "../../../../../../etc/hostname"
    elif kind == "symlink out":
        (d / "t.png").symlink_to("/etc/hostname")
    elif kind == "NUL in name":
        return "t\\u0000.png"
    return "t.png"


TEXTURE_CASES = ["text file", "empty file", "bomb 20000x20000", "17000 wide", "0x0", "truncated data",
                 "16-bit damaged zlib", "16-bit short data", "16-bit bad filter", "16-bit interlaced", "fifo",
                 "directory", "absolute", "escape", "symlink out", "NUL in name"]


def expect_refused(r: Result, d: Path) -> None:
    assert r.kind == "ok" and r.seconds < SECONDS and r.peak_mb < MEGABYTES, str(r)
    text = r.value
    assert "error[E805]" in text and SECRET not in text and "Traceback" not in text, text
    for event, arg in r.events:  # data files opened: only in the scene's folder
        if event == "open" and not arg.endswith((".py", ".pyc")) and arg.startswith("/") \
                and "/shaderkit" not in arg and "site-packages" not in arg and "/proc/" not in arg:
            assert os.path.realpath(arg).startswith(os.path.realpath(d)), f"opened {arg}"


@pytest.mark.parametrize("kind", TEXTURE_CASES)
def test_hostile_texture_files_are_E805(tmp_path: Path, warm_scenes: None, kind: str) -> None:
    d = tmp_path / "scene"
    d.mkdir()
    name = hostile_texture(kind, d)
    (d / "s.toml").write_text(SCENE_HEAD + f'mesh = "cube"\neffect = "library/standard.py"\n'
                              f'textures = {{ albedo_map = "{name}" }}\n')
    expect_refused(bounded(load_scene_reporting, str(d / "s.toml"), audit=True), d)


OBJ_CASES = {
    "index 0": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
    "2-component normal": "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 1\nf 1//1 2//1 3//1\n",
    "negative past the start": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -9 -2 -1\n",
    "index past the end": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
    "nan": "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "inf": "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "two corners": "v 0 0 0\nv 1 0 0\nf 1 2\n",
    "no faces": "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
    "content in a number": f"v {SECRET} 0 0\n",
    "content in an index": f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {SECRET}\n",
    "binary": None,
    "empty": "",
}


@pytest.mark.parametrize("kind", list(OBJ_CASES))
def test_hostile_obj_files_are_E805(tmp_path: Path, warm_scenes: None, kind: str) -> None:
    d = tmp_path / "scene"
    d.mkdir()
    text = OBJ_CASES[kind]
    if text is None:
        (d / "m.obj").write_bytes(b"v 0 0 0\n" + bytes(range(256)) + SECRET.encode())
    else:
        (d / "m.obj").write_text(text)
    (d / "s.toml").write_text(SCENE_HEAD + 'obj = "m.obj"\neffect = "library/standard.py"\n')
    expect_refused(bounded(load_scene_reporting, str(d / "s.toml"), audit=True), d)


@pytest.mark.parametrize("kind", ["utf-16", "binary", "latin-1", "huge", "directory", "fifo"])
def test_hostile_scene_files_are_E805(tmp_path: Path, warm_scenes: None, kind: str) -> None:
    f = tmp_path / "s.toml"
    text = SCENE_HEAD + 'mesh = "cube"\neffect = "library/standard.py"\n'
    if kind == "utf-16":
        f.write_bytes(text.encode("utf-16"))
    elif kind == "binary":
        f.write_bytes(bytes(range(256)) * 64)
    elif kind == "latin-1":
        f.write_bytes(text.encode() + b"name = \"\xe9\"\n")
    elif kind == "huge":
        f.write_bytes(b"# " + b"x" * (17 << 20) + b"\n")
    elif kind == "directory":
        f.mkdir()
    else:
        os.mkfifo(f)
    r = bounded(load_scene_reporting, str(f))
    assert r.kind == "ok" and r.seconds < SECONDS, str(r)
    assert "error[E805]: cannot read scene" in r.value and "Traceback" not in r.value, r.value


@pytest.mark.parametrize("effect", ["/etc/hostname", "../outside.py", "notes.txt"])
def test_a_scene_never_compiles_a_file_that_is_not_its_effect(tmp_path: Path, warm_scenes: None,
                                                              effect: str) -> None:
    d = tmp_path / "scene"
    d.mkdir()
    (tmp_path / "outside.py").write_text(SECRET + "\n")
    (d / "notes.txt").write_text(SECRET + "\n")
    (d / "s.toml").write_text(SCENE_HEAD + f'mesh = "cube"\neffect = "{effect}"\n')
    r = bounded(load_scene_reporting, str(d / "s.toml"), audit=True)
    expect_refused(r, d)
    assert not any(e == "open" and ("outside.py" in a or "notes.txt" in a or "hostname" in a) for e, a in r.events)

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
