"""Regression: two inputs with the same stem in one `compile` overwrote each other's outputs.

Found by: issue 19 item 9 (hostile use of the command line).
Bug: outputs are named after the effect (the file's stem), so `shaderkit compile a/crt.py
b/crt.py -o out` wrote both effects' files into one name space: the second effect's
`crt.reflect.json` and `crt.wgsl` replaced the first's, the first's GLSL files of entry points
the second lacks stayed, and the folder held a mixture of the two, with exit status 0.
What must hold: as `variants` does (E712), a name clash is an error naming both files, nothing
is written, exit 1. The same file named twice is not a clash (its outputs are written once).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
EFFECT = '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    return vec4({value})
'''


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "shaderkit", *args], capture_output=True, text=True,
                          env=env, cwd=REPO, timeout=120)


def test_two_effects_with_one_stem_are_refused_and_nothing_is_written(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "fx.py").write_text(EFFECT.format(value="1.0"))
    (tmp_path / "b" / "fx.py").write_text(EFFECT.format(value="0.5"))
    out = tmp_path / "out"
    r = run_cli("compile", str(tmp_path / "a" / "fx.py"), str(tmp_path / "b" / "fx.py"), "-o", str(out))
    assert r.returncode == 1, r.stderr
    assert "E712" in r.stderr and "two effects are named `fx`" in r.stderr, r.stderr
    assert str(tmp_path / "a" / "fx.py") in r.stderr and str(tmp_path / "b" / "fx.py") in r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()
    j = run_cli("compile", str(tmp_path / "a" / "fx.py"), str(tmp_path / "b" / "fx.py"), "-o", str(out), "--json")
    report = json.loads(j.stdout)
    assert j.returncode == 1 and not report["ok"] and report["files"] == []
    assert [d["code"] for d in report["diagnostics"]] == ["E712"]


def test_the_same_file_twice_is_written_once(tmp_path: Path) -> None:
    fx = tmp_path / "fx.py"
    fx.write_text(EFFECT.format(value="1.0"))
    out = tmp_path / "out"
    r = run_cli("compile", str(fx), str(fx), "-o", str(out), "--target", "wgsl", "--json")
    assert r.returncode == 0, r.stderr
    paths = [f["path"] for f in json.loads(r.stdout)["files"]]
    assert len(paths) == len(set(paths)) == 2  # fx.wgsl, fx.reflect.json
    assert sorted(p.name for p in out.iterdir()) == ["fx.reflect.json", "fx.wgsl"]
