"""`shaderkit compile`: which files it writes and how, what `--json` says, and that a failing
effect writes nothing at all."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit.commands import main

ROOT = Path(__file__).resolve().parents[1]
CRT = ROOT / "examples" / "crt.py"
GLSL = {"glsl330": "#version 330 core", "glsl450": "#version 450", "gles300": "#version 300 es"}
STAGES = {"fullscreen": "vert", "crt": "frag"}  # examples/crt.py's entry points


def expected_files() -> set[str]:
    names = {f"crt.{entry}.{target}.{ext}" for target in GLSL for entry, ext in STAGES.items()}
    return names | {"crt.wgsl", "crt.reflect.json", "crt.numpy.py"}


def test_compile_writes_every_target_under_predictable_names(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    assert main(["compile", str(CRT), "--target", "all,numpy", "-o", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == expected_files()
    for target, version in GLSL.items():
        for entry, ext in STAGES.items():
            assert (out / f"crt.{entry}.{target}.{ext}").read_text().splitlines()[0] == version
    assert "@fragment" in (out / "crt.wgsl").read_text() and "@vertex" in (out / "crt.wgsl").read_text()
    reflection = json.loads((out / "crt.reflect.json").read_text())
    assert {e["name"] for e in reflection["entry_points"]} == set(STAGES)
    printed = capsys.readouterr().out.splitlines()
    assert sorted(printed) == sorted(f"wrote {out / name}" for name in expected_files())


def test_outputs_are_ordinary_files_others_can_read(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        assert main(["compile", str(CRT), "--target", "glsl330,wgsl", "-o", str(tmp_path)]) == 0
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in tmp_path.iterdir()}
    assert modes and set(modes.values()) == {0o644}, modes
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_json_lists_every_file_with_its_target_entry_and_stage(tmp_path: Path, capsys) -> None:
    assert main(["compile", str(CRT), "--target", "glsl450,wgsl", "-o", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is True and report["diagnostics"] == []
    rows = {(f["target"], f["file"], f["entry"], f["stage"]) for f in report["files"]}
    assert rows == {
        ("glsl450", "crt.fullscreen.glsl450.vert", "fullscreen", "vertex"),
        ("glsl450", "crt.crt.glsl450.frag", "crt", "fragment"),
        ("wgsl", "crt.wgsl", None, None),
        ("reflection", "crt.reflect.json", None, None),
    }
    assert all(Path(f["path"]).is_file() for f in report["files"])


def test_an_option_changes_the_output(tmp_path: Path) -> None:
    curved, flat = tmp_path / "curved", tmp_path / "flat"
    assert main(["compile", str(CRT), "--target", "glsl330", "-o", str(curved)]) == 0
    assert main(["compile", str(CRT), "--target", "glsl330", "-o", str(flat), "--option", "CURVED=False"]) == 0
    name = "crt.crt.glsl330.frag"
    assert "warp" in (curved / name).read_text() and "warp" not in (flat / name).read_text()


def test_one_broken_effect_writes_nothing_and_reports_its_line(tmp_path: Path, capsys) -> None:
    broken = tmp_path / "broken.py"
    broken.write_text(CRT.read_text().replace("return vec4(", "return vec5(", 1))
    line = next(i for i, text in enumerate(broken.read_text().splitlines(), 1) if "vec5(" in text)
    out = tmp_path / "out"
    assert main(["compile", str(CRT), str(broken), "--target", "all", "-o", str(out), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is False and report["files"] == []
    assert [(d["code"], d["file"], d["line"]) for d in report["diagnostics"]] == [("E020", str(broken), line)]
    assert not out.exists()  # not even the effect that compiled


def test_a_closed_pipe_is_not_an_internal_error(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "shaderkit", "compile", str(CRT), "--target", "all", "-o", str(tmp_path),
           "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)
    proc.stdout.close()  # the reader goes away, as `| head -c 10` does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) in (0, 141)
    assert "internal error" not in err and "Traceback" not in err


@pytest.mark.parametrize("bad", [["--target", "glsl999"], ["--option", "CURVED"]])
def test_bad_arguments_are_usage_errors(tmp_path: Path, bad: list[str], capsys) -> None:
    assert main(["compile", str(CRT), "-o", str(tmp_path / "o"), *bad]) == 2
    assert "shaderkit: error:" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
