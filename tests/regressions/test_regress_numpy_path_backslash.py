"""Regression: a backslash in the effect's path made the NumPy module a SyntaxError.

Found by: issue 19 (security 1), a Windows-looking folder name (`C:\\Users\\...`).
Bug: the path went raw into the module docstring, where `\\U` starts a unicode escape: the
module did not compile, so `Effect.run(backend="numpy")` and `crossval` failed on any such path.
What must hold: the module compiles, the docstring reads back the exact path, and the effect runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shaderkit.api import load

MAIN = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def fs(v: V) -> vec4:
    return vec4(v.uv, 0.5, 1.0)
'''


def test_a_backslash_in_the_path_keeps_the_numpy_module_valid(tmp_path: Path) -> None:
    folder = tmp_path / "C:\\Users\\me\\N{x}\\x"
    folder.mkdir()
    (folder / "main.py").write_text(MAIN)
    effect = load(folder / "main.py")
    compile(effect.numpy_source(), "<check>", "exec")
    assert str(folder / "main.py") in effect.numpy_module().__doc__
    out = effect.run("fs", inputs={"uv": np.array([[0.25, 0.75]], np.float32)})
    np.testing.assert_array_equal(out["color"], [[0.25, 0.75, 0.5, 1.0]])
