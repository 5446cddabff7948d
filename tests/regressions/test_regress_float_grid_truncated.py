"""Regression: a float grid size was silently truncated.

Found by: issue 19 item 21.
Bug: `check_call` turned each grid size into `int(g)`, so `grid=(2.5, 3)` ran a 2 x 3 target
and `grid=(4.9, 1, 1)` a 4-wide dispatch, with no error, on every backend (and `True` ran as 1).
What must hold: a grid size that isn't an integer (a float, even a whole one, or a bool) is a
`ShaderInputError` naming the grid; NumPy integers are accepted.
"""

from __future__ import annotations

import numpy as np
import pytest

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''class FP(Varyings):
    position: vec4 = builtin.position

@fragment
def fp(v: FP) -> vec4:
    return vec4(v.position.xy, 0.0, 1.0)

class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id

@compute(workgroup_size=(1, 1, 1))
def k(c: CS) -> vec4:
    return vec4(float(c.gid.x))
'''


@pytest.mark.parametrize(("entry", "grid"), [("fp", (2.5, 3)), ("fp", (2.0, 3)), ("fp", (True, 3)),
                                             ("k", (4.9, 1, 1)), ("k", (4, 1.0, 1))])
def test_a_float_or_bool_grid_size_is_refused(entry: str, grid: tuple) -> None:
    e = load_source(SOURCE, "g.py")
    with pytest.raises(ShaderInputError, match=r"grid .*whole numbers"):
        e.run(entry, "numpy", grid=grid)


def test_numpy_integer_sizes_are_sizes() -> None:
    e = load_source(SOURCE, "g.py")
    assert e.run("fp", "numpy", grid=(np.int64(2), np.uint8(3)))["color"].shape == (2, 3, 4)
    assert e.run("k", "numpy", grid=np.array([4, 1, 1]))["value"].shape == (1, 1, 4, 4)
