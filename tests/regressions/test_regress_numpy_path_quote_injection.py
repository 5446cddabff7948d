"""Regression: a folder name became code in the NumPy module that `Effect.run` executes.

Found by: issue 19 (security 1), a hostile folder name.
Bug: the NumPy backend wrote the effect's path into the module docstring and each imported
module's path into its functions' docstrings as raw text, so a folder named
`d` + three double quotes + ` + __import__("os").system("...") + ` + three more closed the
docstring and ran the command when `Effect.run(backend="numpy")` (and `crossval`) executed the module.
What must hold: the path is inert text inside the docstrings (escaped by
`backends.text_safety.docstring_text`), the marker command never runs, and the effect gives the
same numbers as from an ordinary folder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shaderkit.api import load

HELPER = "def half(x: float) -> float:\n    return x * 0.5\n"
MAIN = '''from helpers import half


class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def fs(v: V) -> vec4:
    return vec4(half(v.uv.x), v.uv.y, 0.25, 1.0)
'''


def _hostile_folder(tmp_path: Path, monkeypatch) -> Path:
    # a file name cannot hold `/`: the payload touches `pwned` in the working folder, tmp_path
    monkeypatch.chdir(tmp_path)
    code = '__import__("os").system("touch pwned")'
    folder = tmp_path / f'd""" + {code} + """'
    folder.mkdir()
    (folder / "helpers.py").write_text(HELPER)
    (folder / "main.py").write_text(MAIN)
    return folder


def test_a_quote_in_a_folder_name_does_not_run_as_code(tmp_path: Path, monkeypatch) -> None:
    marker = tmp_path / "pwned"
    folder = _hostile_folder(tmp_path, monkeypatch)
    effect = load(folder / "main.py")
    text = effect.numpy_source()
    compile(text, "<check>", "exec")  # valid Python (compiled here, not executed)
    uv = np.array([[0.5, 0.25], [1.0, 0.75]], np.float32)
    out = effect.run("fs", inputs={"uv": uv})
    assert not marker.exists(), "the folder name ran as code"
    np.testing.assert_array_equal(out["color"], [[0.25, 0.25, 0.25, 1.0], [0.5, 0.75, 0.25, 1.0]])


def test_the_path_reads_back_exactly_from_the_docstrings(tmp_path: Path, monkeypatch) -> None:
    marker = tmp_path / "pwned"
    folder = _hostile_folder(tmp_path, monkeypatch)
    effect = load(folder / "main.py")
    mod = effect.numpy_module()
    assert not marker.exists()
    assert str(folder / "main.py") in mod.__doc__
    docs = [f.__doc__ for f in vars(mod).values() if callable(f) and f.__doc__]
    assert any(f"[{folder / 'helpers.py'}:1]" in d for d in docs), docs
