"""Regression: a constant shift count past 31 compiles, to code WGSL rejects or GLSL leaves undefined.

Found by: checking issue 19.13's "shift counts" in constant folding.
Bug: `1 << 40` folded to `1 << (40 & 31)` = 256 without a word, and `i << 40` with a
non-constant `i` was emitted as WGSL `i << 40u`, which naga rejects ("Shift amount exceeds
the bit width": E901, reported as a shaderkit bug); in GLSL the result is undefined.
What must hold: a constant shift count outside 0..31 (negative included, any component of a
vector count) is E048 at the count, exit status 1; counts in range still fold.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main

EFFECT = '''from shaderkit.lang import *

class V(Varyings):
    pos: vec4 = builtin.position

@fragment
def fs(v: V) -> vec4:
    i = int(v.pos.x)
    x = {expr}
    return vec4(float(x))
'''


@pytest.mark.parametrize("expr, col", [("1 << 40", 14), ("i << 40", 14), ("i >> 32", 14), ("i << -1", 14),
                                        ("ivec2(i) << ivec2(1, 33)", 21)])
def test_shift_count_out_of_range_is_E048(tmp_path: Path, capsys, expr: str, col: int) -> None:
    f = tmp_path / "sh.py"
    f.write_text(EFFECT.format(expr=expr))
    assert main(["compile", str(f), "-t", "wgsl", "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert f"sh.py:9:{col}: error[E048]: the shift count of" in err and "must be 0 to 31" in err, err


def test_shift_counts_in_range_fold(tmp_path: Path, capsys) -> None:
    f = tmp_path / "sh.py"
    f.write_text("from shaderkit.lang import *\n\nclass V(Varyings):\n    pos: vec4 = builtin.position\n\n"
                 "@fragment\ndef fs(v: V) -> vec4:\n    x = (1 << 31) >> 31\n    y = int(v.pos.x) << 31\n"
                 "    return vec4(float(x + y))\n")
    assert main(["compile", str(f), "-t", "wgsl", "-o", str(tmp_path / "out")]) == 0
