"""Mutation fuzzing of the front end: mutated library effects never crash the compiler.

tests/fuzz/mutate.py mutates `library/*.py` at the byte level (characters, lines, raw bytes,
control characters, a BOM, lone surrogates), the token level (Python tokens deleted,
duplicated, swapped, replaced by hostile ones) and the tree level (the Python syntax tree
edited and unparsed, so the checker and the backends see the result). Every mutant must end
in one of two ways:

- a `ShaderkitError` whose diagnostics lie inside the mutated file (line 1..N+1, column
  1..len(line)+2, a non-empty message), or
- a valid compile, after which every target emits (a valid mutant reaches the backends);

never another exception, a RecursionError, or a hang (each example has a time limit).
Through the command line the same means exit status 1 and no traceback.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from fuzz.differential import check_frontend
from fuzz.mutate import Mutant, mutants, seeds
from hypothesis import HealthCheck, given, settings

REPO = Path(__file__).resolve().parents[1]
MUTANTS = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                   print_blob=True)


def check(m: Mutant) -> None:
    findings = check_frontend(m.text, m.path, timeout=20.0)
    assert not findings, "\n".join(str(f) for f in findings) + f"\n{m!r}"


@settings(MUTANTS, max_examples=300)
@given(mutants("byte"))
def test_byte_mutants_end_in_diagnostics_inside_the_file_or_compile(m: Mutant) -> None:
    check(m)


@settings(MUTANTS, max_examples=300)
@given(mutants("token"))
def test_token_mutants_end_in_diagnostics_inside_the_file_or_compile(m: Mutant) -> None:
    check(m)


@settings(MUTANTS, max_examples=300)
@given(mutants("tree"))
def test_tree_mutants_end_in_diagnostics_inside_the_file_or_compile(m: Mutant) -> None:
    check(m)


def test_the_seeds_are_the_library_and_compile() -> None:
    names = {Path(p).name for p in seeds()}
    assert {"crt.py", "noise.py", "melt.py", "jelly.py"} <= names
    for path, text in seeds().items():
        assert not check_frontend(text, path), path


CLI_MUTANTS = {
    "byte": lambda t: re.sub(r"^(def .*):$", r"\1", t, count=1, flags=re.M),  # a `def` without its colon
    "token": lambda t: t.replace("return ", "return lambda x: ", 1),
    "tree": lambda t: t.replace("vec4(", "vec4(vec4(vec4(", 1).replace("))", ")", 1),
    "control": lambda t: t[: len(t) // 2] + "\x00\ufeff\u2028" + t[len(t) // 2:],
    "bytes": None,
}


@pytest.mark.parametrize("kind", sorted(CLI_MUTANTS))
def test_a_mutant_through_the_cli_exits_1_without_a_traceback(tmp_path: Path, kind: str) -> None:
    source = (REPO / "library" / "crt.py").read_text()
    path = tmp_path / "crt_mutant.py"
    mutate = CLI_MUTANTS[kind]
    if mutate is None:
        path.write_bytes(source.encode()[:300] + b"\xff\xfe\x80" + source.encode()[300:])  # not UTF-8
    else:
        path.write_text(mutate(source))
    proc = subprocess.run([sys.executable, "-m", "shaderkit", "check", str(path)], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr, proc.stderr[-2000:]
    assert "error[E" in proc.stderr, proc.stderr[-2000:]
