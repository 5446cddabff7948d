"""Regression: `x = 9 ** 9 ** 9` keeps the compiler busy for over ten minutes.

Found by: issue 19, item 13 (an adversarial user's effect file and `--where`).
Bug: the checker folded an int `**` of constants as Python's `int(a) ** int(b)` and only then
compared the result with INT32_MAX; `9 ** 387420489` is a 370-million-digit number. Constraints
(`requires(...)`, `--where`) evaluated Python's unbounded `operator.pow` the same way.
What must hold: each of the three ends within seconds in a diagnostic at the power, exit
status 1: E041 in an effect (an int power must fit 32 bits), E708 in a constraint.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

EFFECT = '''from shaderkit.lang import *

MODE = option(0, choices=[0, 1])
{requires}

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    {body}
    return vec4(v.uv, 0.0, 1.0)
'''


def shaderkit(*args: str) -> tuple[int, str, float]:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "shaderkit", *args],
                       capture_output=True, text=True, timeout=60)
    return p.returncode, p.stderr, time.perf_counter() - t0


def write(tmp_path: Path, requires: str = "", body: str = "pass") -> Path:
    f = tmp_path / "power.py"
    f.write_text(EFFECT.format(requires=requires, body=body))
    return f


def test_power_in_an_effect_is_E041_at_once(tmp_path: Path) -> None:
    f = write(tmp_path, body="x = 9 ** 9 ** 9")
    rc, err, seconds = shaderkit("compile", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"))
    assert rc == 1 and "power.py:12:9: error[E041]: the constant power does not fit in 32 bits" in err, err
    assert seconds < 20 and not (tmp_path / "out").exists()


def test_power_in_requires_is_E708_at_once(tmp_path: Path) -> None:
    f = write(tmp_path, requires="requires(MODE < 9 ** 9 ** 9)")
    rc, err, seconds = shaderkit("variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache")
    assert rc == 1 and "power.py:4:17: error[E708]" in err and "over 64 bits" in err, err
    assert seconds < 20


def test_power_in_where_is_E708_at_once(tmp_path: Path) -> None:
    f = write(tmp_path)
    rc, err, seconds = shaderkit("variants", str(f), "-t", "glsl330", "-o", str(tmp_path / "out"), "--no-cache",
                                 "--where", "MODE < 9 ** 9 ** 9")
    assert rc == 1 and "error[E708]: `**` fails in --where" in err and "over 64 bits" in err, err
    assert seconds < 20
