"""Regression: an undefined name in a parameter default passes `compile` and `check` when no
call uses the default.

Found by: issue 19, item 19.
Bug: a helper's parameter defaults were checked only at a call that omits the argument (the
default is compiled there), so a default no call needs was never looked at.
What must hold: E020 at the default's line and column from `compile` and `check`, exit status
1, reported once even when a call does use the default.
"""

from __future__ import annotations

from pathlib import Path

from shaderkit.commands import main

EFFECT = '''from shaderkit.lang import *

def helper(x: float, y: float = undefined_name) -> float:
    return x

@fragment
def fs() -> vec4:
    return vec4({call})
'''


def test_unused_default_is_reported(tmp_path: Path, capsys) -> None:
    f = tmp_path / "dflt.py"
    f.write_text(EFFECT.format(call="1.0"))
    assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "dflt.py:3:33: error[E020]: unknown name `undefined_name`" in err, err
    assert not (tmp_path / "out").exists()
    assert main(["check", str(f), "-t", "glsl330"]) == 1
    assert "dflt.py:3:33: error[E020]" in capsys.readouterr().err


def test_used_default_is_reported_once(tmp_path: Path, capsys) -> None:
    f = tmp_path / "dflt.py"
    f.write_text(EFFECT.format(call="helper(1.0)"))
    assert main(["compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("error[E020]") == 1 and "dflt.py:3:33:" in err, err
