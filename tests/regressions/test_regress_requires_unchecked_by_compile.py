"""Regression: a call inside `requires(...)` passes `compile` and `check` silently.

Found by: issue 19, item 19.
Bug: constraints were compiled only by `shaderkit variants` (`space_of`); `compile` and `check`
never looked at `requires(...)`, so a constraint `variants` refuses (E702) compiled clean.
What must hold: `compile` and `check` report the constraint's diagnostic at its line and
column, exit status 1, and write nothing; a good constraint still compiles.
"""

from __future__ import annotations

from pathlib import Path

from shaderkit.commands import main

EFFECT = '''from shaderkit.lang import *

MODE = option(0, choices=[0, 1, 2])
requires({expr})

@fragment
def fs() -> vec4:
    return vec4(1.0)
'''


def test_call_in_requires_is_E702(tmp_path: Path, capsys) -> None:
    f = tmp_path / "req.py"
    f.write_text(EFFECT.format(expr="foo(MODE)"))
    assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "req.py:4:10: error[E702]: a function call is not supported in a constraint" in err, err
    assert not (tmp_path / "out").exists()
    assert main(["check", str(f), "-t", "glsl330"]) == 1
    assert "req.py:4:10: error[E702]" in capsys.readouterr().err


def test_unknown_name_in_requires_is_E701(tmp_path: Path, capsys) -> None:
    f = tmp_path / "req.py"
    f.write_text(EFFECT.format(expr="MODEE > 0"))
    assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out")]) == 1
    assert "req.py:4:10: error[E701]: unknown option `MODEE`" in capsys.readouterr().err


def test_good_requires_compiles(tmp_path: Path) -> None:
    f = tmp_path / "req.py"
    f.write_text(EFFECT.format(expr="MODE < 2"))
    assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out")]) == 0
