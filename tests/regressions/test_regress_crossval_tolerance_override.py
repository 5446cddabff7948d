"""crossval's tolerance came only from the built-in families the entry reaches; an effect whose
author knows better (or a stricter check) had no way to say so. Now a module constant
`CROSSVAL_TOLERANCE = ATOL` (every entry) or `CROSSVAL_TOLERANCE_<entry> = ATOL` (one entry)
sets it, `--tolerance [ENTRY=]ATOL` overrides both, and the row's tolerance column says which."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.crossval.run import crossval
from shaderkit.crossval.user import UserValueError, UserValues

ROOT = Path(__file__).resolve().parents[2]

SRC = """\
from shaderkit.lang import *

CROSSVAL_TOLERANCE = 0.25
CROSSVAL_TOLERANCE_b_fs = 0.5


class V(Varyings):
    uv: vec2


@fragment
def a_fs(v: V) -> vec4:
    return vec4(sin(v.uv.x * 40.0), 0.0, 0.0, 1.0)


@fragment
def b_fs(v: V) -> vec4:
    return vec4(v.uv, 0.0, 1.0)
"""


@pytest.fixture(scope="module")
def fx(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("fx") / "tolfx.py"
    p.write_text(SRC)
    return p


def _families(rows: list) -> dict[str, str]:
    return {r.entry: r.family for r in rows if r.backend == "glsl"}


def test_effect_constants_then_command_line(fx: Path) -> None:
    rows = crossval([str(fx)], size=8, backends=["numpy", "glsl"])
    assert _families(rows) == {"a_fs": "CROSSVAL_TOLERANCE 0.25", "b_fs": "CROSSVAL_TOLERANCE 0.5"}
    rows = crossval([str(fx)], size=8, backends=["numpy", "glsl"], user=UserValues(tolerances={"a_fs": 1e-12}))
    assert _families(rows) == {"a_fs": "--tolerance 1e-12", "b_fs": "CROSSVAL_TOLERANCE 0.5"}
    assert all(r.verdict == "pass" for r in rows if r.entry == "b_fs" and r.backend == "glsl")


def test_bad_spellings_are_refused(fx: Path, tmp_path: Path) -> None:
    bad = tmp_path / "badtol.py"
    bad.write_text(SRC.replace("CROSSVAL_TOLERANCE = 0.25", "CROSSVAL_TOLERANCE = 0"))
    with pytest.raises(UserValueError, match="badtol.py:3: CROSSVAL_TOLERANCE must be a positive number"):
        crossval([str(bad)], size=4, backends=["numpy"])
    r = subprocess.run([sys.executable, "-m", "shaderkit", "crossval", str(fx), "--backend", "numpy",
                        "--tolerance", "a_fs=-1"], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 2 and "positive number" in r.stderr, r.stderr
