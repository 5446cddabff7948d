"""The IR's expressions, the types, spans and built-ins are plain dataclasses used as values:
equal and hashed by their fields, copied with `dataclasses.replace`; the same classes in the
tests and in use (no cache of generated methods, no environment switch); and no shaderkit
module reaches into a private name of the standard library."""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.check.builtins import Builtin
from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Matrix, Scalar, Vector

ROOT = Path(__file__).resolve().parent.parent
F32 = Scalar(Kind.FLOAT)
SPAN = Span("a.py", 1, 2, 1, 5)


@pytest.mark.parametrize("make", [
    lambda: Span("a.py", 1, 2, 3, 4),
    lambda: Vector(Kind.FLOAT, 3),
    lambda: Matrix(4),
    lambda: ir.Literal(1.0, F32, SPAN),
    lambda: ir.Binary(ir.BinaryOp.ADD, ir.Local("x", F32), ir.Literal(2.0, F32), F32, SPAN),
    lambda: Builtin("sin", "unary", 1),
])
def test_values_are_equal_and_hashed_by_their_fields(make) -> None:
    one, two = make(), make()
    assert one == two and one is not two and hash(one) == hash(two)
    assert len({one, two}) == 1
    first = dataclasses.fields(one)[0].name
    other = dataclasses.replace(one, **{first: getattr(one, first)})
    assert other == one and other is not one


def test_a_value_changed_field_is_a_different_value() -> None:
    assert ir.Literal(1.0, F32, SPAN) != ir.Literal(2.0, F32, SPAN)
    assert Vector(Kind.FLOAT, 3) != Vector(Kind.INT, 3)
    assert Span("a.py", 1, 2, 1, 5) != Span("b.py", 1, 2, 1, 5)


def test_the_classes_are_the_standard_librarys_in_every_process() -> None:
    """What the tests see is what a user's process sees: a fresh interpreter with none of the
    test suite's environment builds the same generated methods (plain `dataclasses`)."""
    code = ("import dataclasses, sys; from shaderkit.ir import nodes as ir; "
            "from shaderkit.diagnostics import Span; "
            "p = ir.Literal.__dataclass_params__; s = Span.__dataclass_params__; "
            "print(p.frozen, p.eq, p.unsafe_hash, s.frozen, s.unsafe_hash, 'shaderkit.dataclass_cache' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""})
    params = ir.Literal.__dataclass_params__
    assert run.stdout.split() == [str(params.frozen), "True", "True", "False", "True", "False"]
    assert not (ROOT / "shaderkit" / "dataclass_cache.py").exists()


def _private_stdlib_uses(path: Path) -> list[str]:
    """`from re import _parser`, `import re._parser`, `dataclasses._create_fn` and the like."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    stdlib = sys.stdlib_module_names
    aliases: dict[str, str] = {}  # local name -> stdlib module
    found = []

    def private(dotted: str) -> bool:
        return any(part.startswith("_") and not part.startswith("__") for part in dotted.split("."))

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in stdlib:
                    if private(a.name):
                        found.append(f"{path.name}:{node.lineno} import {a.name}")
                    aliases[a.asname or a.name.split(".")[0]] = a.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] in stdlib and node.module != "__future__":
                if private(node.module):
                    found.append(f"{path.name}:{node.lineno} from {node.module}")
                for a in node.names:
                    if private(a.name):
                        found.append(f"{path.name}:{node.lineno} from {node.module} import {a.name}")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and private(node.attr)):
            found.append(f"{path.name}:{node.lineno} {node.value.id}.{node.attr}")
    return found


# every module and package of shaderkit (issue 17: no module imports a private name of the standard library)
AREA = sorted(p.name for p in (ROOT / "shaderkit").iterdir() if p.suffix == ".py" or (p / "__init__.py").is_file())


@pytest.mark.parametrize("part", AREA)
def test_no_private_name_of_the_standard_library(part: str) -> None:
    base = ROOT / "shaderkit" / part
    files = [base] if base.is_file() else sorted(base.rglob("*.py"))
    assert files
    assert [use for f in files for use in _private_stdlib_uses(f)] == []


def test_the_private_name_scan_finds_what_it_looks_for(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("import dataclasses\nfrom re import _parser\nimport re._compiler\n"
                   "dataclasses._create_fn = None\nfrom os import path\n")
    assert [u.split(" ", 1)[1] for u in _private_stdlib_uses(bad)] == [
        "from re import _parser", "import re._compiler", "dataclasses._create_fn"]
