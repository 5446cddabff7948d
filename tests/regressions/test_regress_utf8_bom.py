"""Regression: an effect file starting with a UTF-8 BOM was refused.

Found by: issue 19 item 10 (odd encodings; editors on Windows write the BOM).
Bug: the file is read as UTF-8, which keeps the BOM as U+FEFF, and the lexer had no token for
it: "E001 syntax error" at 1:1, though Python accepts the file (its tokenizer skips the BOM).
What must hold: a BOM at the start is accepted, everywhere a file is read (the file given,
an imported module, source text through the API); the outputs are the same bytes as without
it; diagnostics keep their columns (counted after the BOM, as Python does) and the line shown
under them has no BOM in front.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.api import load, load_source
from shaderkit.diagnostics import ShaderkitError

REPO = Path(__file__).resolve().parents[2]
BOM = "\ufeff"
HELPER = "def half(x: float) -> float:\n    return x * 0.5\n"
MAIN = '''from helper import half

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    return vec4(half(v.uv.x))
'''


def texts(effect) -> list[str]:
    return [o.emitted.text for t in ("glsl330", "wgsl", "numpy") for o in effect.outputs(t)]


def test_a_bom_in_the_file_and_in_an_imported_module_is_accepted(tmp_path: Path) -> None:
    plain, bom = tmp_path / "plain", tmp_path / "bom"
    for folder, prefix in ((plain, ""), (bom, BOM)):
        folder.mkdir()
        (folder / "helper.py").write_text(prefix + HELPER, encoding="utf-8")
        (folder / "fx.py").write_text(prefix + MAIN, encoding="utf-8")
    assert (bom / "fx.py").read_bytes().startswith(b"\xef\xbb\xbf")
    compile((bom / "fx.py").read_bytes(), "fx.py", "exec")  # Python accepts it
    a, b = load(plain / "fx.py"), load(bom / "fx.py")
    assert [t.replace(str(bom), str(plain)) for t in texts(b)] == texts(a)  # (outputs name their source)
    r = subprocess.run([sys.executable, "-m", "shaderkit", "compile", str(bom / "fx.py"), "-o",
                        str(tmp_path / "out"), "-t", "wgsl"], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(("line", "col"), [(1, 10), (2, 11)])
def test_columns_after_a_bom_are_python_s(line: int, col: int) -> None:
    bad = ["x = 1.0", "y = 1.0"]
    bad[line - 1] = "x = 1.0 +" if line == 1 else "y = 1.0 + * 2.0"
    src = BOM + "\n".join(bad) + "\n"
    try:
        compile(src.encode("utf-8"), "fx.py", "exec")
    except SyntaxError as e:
        assert e.lineno == line
    with pytest.raises(ShaderkitError) as e:
        load_source(src, "fx.py")
    d = e.value.diagnostics[0]
    assert (d.code, d.span.line) == ("E001", line)
    assert d.span.col == col, d
    shown = e.value.render({"fx.py": src})
    assert BOM not in shown
    source_line, caret = [s for s in shown.splitlines() if "|" in s][1:3]
    assert source_line.split("| ", 1)[1] == bad[line - 1]
    assert caret.index("^") - caret.index("|") - 2 == col - 1
