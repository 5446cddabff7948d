"""Regression: a constraint `(-8) ** 0.5 > 1` exits 3 ("internal error").

Found by: issue 19, item 19.
Bug: constraints evaluate with Python's operators; `(-8) ** 0.5` is a complex number in Python,
and comparing it with `>` raised a TypeError the constraint compiler did not catch.
What must hold: E708 at the power (a negative number to a fractional power has no real value),
exit status 1, nothing written; the same in `--where`.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EFFECT = '''from shaderkit.lang import *

MODE = option(0, choices=[0, 1])
requires((-8) ** 0.5 > 1)

@fragment
def fs() -> vec4:
    return vec4(1.0)
'''


def shaderkit(*args: str) -> tuple[int, str]:
    p = subprocess.run([sys.executable, "-m", "shaderkit", *args],
                       capture_output=True, text=True, timeout=60)
    return p.returncode, p.stderr


def test_complex_power_in_requires_is_E708(tmp_path: Path) -> None:
    f = tmp_path / "cplx.py"
    f.write_text(EFFECT)
    rc, err = shaderkit("variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache")
    assert rc == 1, err
    assert "cplx.py:4:11: error[E708]: `**` fails in a constraint: a negative number to a fractional power" in err
    assert not (tmp_path / "out").exists()


def test_complex_power_in_where_is_E708(tmp_path: Path) -> None:
    f = tmp_path / "cplx.py"
    f.write_text(EFFECT.replace("requires((-8) ** 0.5 > 1)\n", ""))
    rc, err = shaderkit("variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache",
                        "--where", "MODE ** 0.5 > -1 and (-8) ** 0.5 > 1")
    assert rc == 1 and "error[E708]: `**` fails in --where: a negative number" in err, err
