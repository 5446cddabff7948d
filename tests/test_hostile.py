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


def _children(root: int) -> int:
    kids: dict[int, list[int]] = {}
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/stat") as f:
                    kids.setdefault(int(f.read().rsplit(")", 1)[1].split()[1]), []).append(int(p))
            except (OSError, ValueError, IndexError):
                continue
    n, todo = 0, list(kids.get(root, []))
    while todo:
        q = todo.pop()
        n += 1
        todo.extend(kids.get(q, []))
    return n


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
    p = subprocess.Popen([sys.executable, "-m", "shaderkit", *args], cwd=REPO, env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(p.stdout.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while p.poll() is None and time.monotonic() < deadline:
        if moment.startswith("crossval") and any(line.startswith("parallax") for line in lines):
            break  # (a row: past the header, in the runs)
        if not moment.startswith("crossval") and _children(p.pid) >= 1:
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
