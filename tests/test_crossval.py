"""`shaderkit crossval` on real drivers: it passes what is right and catches what is wrong.

The decisive tests corrupt one backend's emitted text (a flipped sign, a swapped operand) and
check that crossval reports a large error for that backend only.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit import crossval as cv
from shaderkit.api import load_source
from shaderkit.commands import main
from shaderkit.validate import naga

# At collection: wgpu's GL adapter would break moderngl in this process (ARCHITECTURE.md).
if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).parent))
from test_runtime_gl import PROBE  # noqa: E402

# The CRT example of the language design (LANGUAGE.md, "A whole effect"), verbatim: a golden input.
CRT = (Path(__file__).parent / "in" / "crt.py").read_text(encoding="utf-8")

NAN = '''\
from shaderkit.lang import *


class Pixel(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def bad(v: Pixel) -> vec4:
    return vec4(sqrt(v.uv.x - 2.0), v.uv, 1.0)
'''


@pytest.fixture(scope="module")
def drivers() -> None:
    from shaderkit.runtime import gl, webgpu

    for name, reason in (("OpenGL", gl.unavailable_reason()), ("WebGPU", webgpu.unavailable_reason())):
        if reason is not None:
            missing(f"no {name}: {reason}")


def write(tmp_path: Path, name: str, text: str) -> str:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def by_backend(rows: list[cv.Row], entry: str) -> dict[str, cv.Row]:
    return {r.backend: r for r in rows if r.entry == entry}


def test_families_follow_the_builtins_reached() -> None:
    e = load_source(PROBE, "probe.py").program
    assert cv.family_of(e, "vs").family == "transcendental"  # sin
    assert cv.family_of(e, "fs").family == "texture"  # sample_lod / texel_fetch, int % only
    assert cv.family_of(e, "deriv").family == "implicit-lod"  # implicit-LOD sample (and fwidth)
    assert cv.family_of(e, "at_pixel").family == "arithmetic"
    crt = load_source(CRT, str(ROOT / "crt.py"), include=[str(ROOT)]).program
    assert cv.family_of(crt, "crt").family == "transcendental"  # cos, reached in the entry itself


def test_inputs_are_deterministic_and_smooth() -> None:
    p = load_source(PROBE, "probe.py").program
    a, b = cv.make_case(p, "fs", 16), cv.make_case(p, "fs", 16)
    for k in a.inputs:
        np.testing.assert_array_equal(a.inputs[k], b.inputs[k])
    uv = a.inputs["uv"]
    assert uv.shape == (16, 16, 2) and np.allclose(uv[0, 0], [0.5 / 16, 0.5 / 16])
    w = a.inputs["w"][..., 0]
    assert np.abs(np.diff(w, axis=1)).max() < 0.5  # smooth: neighbours close
    v = cv.make_case(p, "vs", 8)
    assert v.inputs["pos"].shape == (64, 3) and np.abs(v.inputs["pos"]).max() <= 1.0
    assert cv.make_case(p, "k", 10).grid == (16, 12, 1)  # rounded up to the workgroup (8, 4, 1)
    tex = cv.procedural_texture("lin")
    assert tex.shape == (64, 64, 4) and tex.dtype == np.float32
    np.testing.assert_array_equal(tex, cv.procedural_texture("lin"))


def test_probe_passes_on_every_backend(drivers, tmp_path: Path) -> None:
    rows = cv.crossval([write(tmp_path, "probe.py", PROBE)], size=16)
    for entry in ("vs", "fs", "deriv", "at_pixel", "k"):
        got = by_backend(rows, entry)
        assert got["numpy"].verdict == "reference"
        assert got["wgsl"].verdict == "pass", got["wgsl"]
        assert got["glsl"].verdict == ("skip" if entry == "k" else "pass"), got["glsl"]
        assert got["wgsl"].driver.startswith("WebGPU: ") and got["glsl"].driver.startswith("OpenGL: ")
    assert "no compute stage" in by_backend(rows, "k")["glsl"].reason
    assert by_backend(rows, "fs")["glsl"].outputs["discarded"]["differ"] == 0


def _flip_scan(text: str) -> str:
    """`1.0 - p.scan_strength * ...` -> `1.0 + ...`: a sign flip in the CRT's scanline line."""
    assert "1.0 - params.scan_strength" in text or "1.0 - p.scan_strength" in text, text
    return text.replace("1.0 - params.scan_strength", "1.0 + params.scan_strength").replace(
        "1.0 - p.scan_strength", "1.0 + p.scan_strength")


def test_a_corrupted_glsl_emission_is_caught(drivers, tmp_path: Path, monkeypatch) -> None:
    from shaderkit.runtime import gl

    real = gl.emit_fragment_harness

    def corrupt(program, entry, explicit=False, **kw):
        h = real(program, entry, explicit, **kw)
        return dataclasses.replace(h, emitted=dataclasses.replace(h.emitted, text=_flip_scan(h.emitted.text)))

    monkeypatch.setattr(gl, "emit_fragment_harness", corrupt)
    path = write(tmp_path, "crt.py", CRT)
    rows = cv.crossval([path], size=32, include=[str(ROOT)], options={"CURVED": "False", "TAPS": "1"})
    got = by_backend(rows, "crt")
    assert got["glsl"].verdict == "FAIL" and got["glsl"].max_abs > 0.05, got["glsl"]
    assert got["wgsl"].verdict == "pass"  # only the corrupted backend is blamed


def test_a_corrupted_vertex_shader_is_caught(drivers, tmp_path: Path, monkeypatch) -> None:
    """An operand swap in the unchanged-vertex-shader path (transform feedback)."""
    from shaderkit.runtime import gl

    real = gl.emit_glsl

    def corrupt(program, entry, profile):
        em = real(program, entry, profile)
        assert "a.pos * 0.5 + 0.5" in em.text, em.text
        return dataclasses.replace(em, text=em.text.replace("a.pos * 0.5 + 0.5", "a.pos * 0.5 - 0.5"))

    monkeypatch.setattr(gl, "emit_glsl", corrupt)
    rows = cv.crossval([write(tmp_path, "crt.py", CRT)], size=16, include=[str(ROOT)],
                       options={"CURVED": "True", "TAPS": "3"}, backends=["numpy", "glsl"])
    row = by_backend(rows, "fullscreen")["glsl"]
    assert row.verdict == "FAIL" and row.outputs["uv"]["max_abs"] > 0.5 and row.outputs["position"]["max_abs"] == 0


def test_a_corrupted_wgsl_emission_is_caught(drivers, tmp_path: Path, monkeypatch) -> None:
    from shaderkit.runtime import webgpu

    real = webgpu.emit_wgsl_harness

    def corrupt(program, entry, explicit=False, **kw):
        h = real(program, entry, explicit, **kw)
        return dataclasses.replace(h, emitted=dataclasses.replace(h.emitted, text=_flip_scan(h.emitted.text)))

    monkeypatch.setattr(webgpu, "emit_wgsl_harness", corrupt)
    rows = cv.crossval([write(tmp_path, "crt.py", CRT)], size=32, include=[str(ROOT)],
                       options={"CURVED": "True", "TAPS": "5"})
    got = by_backend(rows, "crt")
    assert got["wgsl"].verdict == "FAIL" and got["wgsl"].max_abs > 0.05, got["wgsl"]
    assert got["glsl"].verdict == "pass"


def test_cli_json_and_images_for_a_failure(drivers, tmp_path: Path, monkeypatch, capsys) -> None:
    from shaderkit.runtime import gl

    real = gl.emit_fragment_harness

    def corrupt(program, entry, explicit=False, **kw):
        h = real(program, entry, explicit, **kw)
        return dataclasses.replace(h, emitted=dataclasses.replace(h.emitted, text=_flip_scan(h.emitted.text)))

    monkeypatch.setattr(gl, "emit_fragment_harness", corrupt)
    images = tmp_path / "img"
    path = write(tmp_path, "crt.py", CRT)
    code = main(["crossval", path, "-I", str(ROOT), "--size", "16", "--json", "--images", str(images),
                 "--option", "CURVED=false", "--option", "TAPS=1", "--backend", "numpy,glsl"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["ok"] is False and out["size"] == 16
    fail = [r for r in out["rows"] if r["verdict"] == "FAIL"]
    assert [r["entry"] for r in fail] == ["crt"] and fail[0]["backend"] == "glsl"
    assert fail[0]["outputs"]["color"]["max_abs"] > 0.05 and "OpenGL" in fail[0]["driver"]
    names = sorted(p.name for p in images.iterdir())
    stem = "crt.CURVED-False_TAPS-1"
    assert f"{stem}.crt.glsl.color.png" in names and f"{stem}.crt.glsl.color.diff.png" in names
    assert f"{stem}.crt.numpy.color.png" in names and f"{stem}.fullscreen.glsl.uv.png" in names
    assert not any(n.startswith(f"{stem}.fullscreen") and n.endswith(".diff.png") for n in names)  # passed


def test_cli_table_passes_and_exits_0(drivers, tmp_path: Path, capsys) -> None:
    code = main(["crossval", write(tmp_path, "probe.py", PROBE), "--size", "8"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert text.splitlines()[0].split()[:4] == ["effect", "entry", "variant", "backend"]
    assert "llvmpipe" in text or "OpenGL" in text
    assert "0 failed" in text


def test_nan_is_reported_never_compared(drivers, tmp_path: Path) -> None:
    rows = cv.crossval([write(tmp_path, "nan.py", NAN)], size=8)
    got = by_backend(rows, "bad")
    assert got["numpy"].verdict == "NaN" and "NaN/Inf" in got["numpy"].reason
    for b in ("glsl", "wgsl"):
        assert got[b].verdict == "NaN" and got[b].outputs["color"]["nonfinite_backend"] > 0
        assert got[b].max_abs is None  # not a number to compare


def test_a_backend_that_cannot_start_is_skipped_or_fails_under_require_all(tmp_path: Path) -> None:
    """A real missing adapter (wgpu asked for Metal here): skip with the reason; CI fails."""
    path = write(tmp_path, "probe.py", PROBE)
    cmd = [sys.executable, "-m", "shaderkit", "crossval", path, "--size", "4", "--backend", "numpy,wgsl"]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SHADERKIT_WGPU_BACKENDS": "Metal"}
    env.pop("SHADERKIT_REQUIRE_ALL", None)
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "skip: " in out.stdout and "adapter" in out.stdout
    out = subprocess.run(cmd, capture_output=True, text=True, env={**env, "SHADERKIT_REQUIRE_ALL": "1"}, timeout=300)
    assert out.returncode == 1, out.stdout + out.stderr


def test_bad_command_lines() -> None:
    assert main(["crossval", "x.py", "--backend", "vulkan"]) == 2
    assert main(["crossval", "x.py", "--size", "1"]) == 2
    assert main(["crossval", "x.py", "--tolerance-scale", "0"]) == 2


def test_tolerance_scale_loosens_every_family() -> None:
    t = cv.TOLERANCES["texture"].scaled(4.0)
    assert t.atol == 4 * cv.TOLERANCES["texture"].atol and t.family == "texture"
    assert list(cv.TOLERANCES) == sorted(cv.TOLERANCES, key=lambda k: cv.TOLERANCES[k].atol)  # loosest last


def test_library_effects_every_variant(drivers) -> None:
    files = sorted(str(p) for p in (ROOT / "library").glob("*.py"))
    rows = cv.crossval(files, size=16)
    bad = [(r.effect, r.entry, r.variant, r.backend, r.verdict, r.max_abs, r.reason[:200]) for r in rows if r.failed]
    assert not bad, bad
    assert {r.effect for r in rows} >= {"crt", "melt", "parallax", "noise", "jelly"}
    assert sum(r.verdict == "pass" for r in rows) > 100
