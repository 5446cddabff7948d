"""A dissolve failed crossval whenever a driver's float32 rounding put one lane on the other side
of the threshold: every discard mismatch was a failure. Now the comparison that decided a discard
(or the branch that chose a returned value) is re-computed per lane on NumPy (an IR probe of its
operands), and a mismatch within the tolerance of the threshold is a counted "boundary" lane, not
a failure; a wrong comparison still fails."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shaderkit.api import load
from shaderkit.crossval.boundary import boundary_lanes
from shaderkit.crossval.comparison import compare
from shaderkit.crossval.inputs import make_case
from shaderkit.crossval.run import crossval
from shaderkit.crossval.tolerance import family_of
from shaderkit.crossval.user import UserValues

DISSOLVE = """\
from shaderkit.lang import *


class P(Uniforms):
    amount: float = 0.5
    scale: float = 300.0


class V(Varyings):
    uv: vec2


def hash21(p: vec2) -> float:
    return fract(sin(dot(p, vec2(12.9898, 78.233))) * 43758.5453)


@fragment
def dissolve_fs(p: P, v: V) -> vec4:
    n = hash21(floor(v.uv * p.scale))
    if n < p.amount:
        discard()
    return vec4(n, v.uv, 1.0)


@fragment
def pick_fs(p: P, v: V) -> vec4:
    n = hash21(floor(v.uv * p.scale))
    if n < p.amount:
        return vec4(1.0, 0.0, 0.0, 1.0)
    return vec4(0.0, 1.0, 0.0, 1.0)
"""

SIZE = 64


@pytest.fixture(scope="module")
def fx(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, float]:
    """The dissolve, and a threshold exactly between NumPy's and OpenGL's value of the lane where
    they differ most: that lane is decided one way on each (a real boundary lane)."""
    path = tmp_path_factory.mktemp("fx") / "dissolve.py"
    path.write_text(DISSOLVE)
    e = load(path)
    case = make_case(e.program, "dissolve_fs", SIZE)
    a = e.run("dissolve_fs", "numpy", inputs=case.inputs, uniforms={"amount": -1.0})["color"][..., 0]
    b = e.run("dissolve_fs", "glsl", inputs=case.inputs, uniforms={"amount": -1.0})["color"][..., 0]
    k = np.unravel_index(np.argmax(np.abs(a - b)), a.shape)
    assert a[k] != b[k], "the drivers agree bit for bit here: no boundary lane to test"
    return path, (float(a[k]) + float(b[k])) / 2


def test_threshold_lanes_are_boundary_not_failures(fx: tuple[Path, float]) -> None:
    path, mid = fx
    rows = crossval([str(path)], SIZE, ["numpy", "glsl"], user=UserValues({"amount": repr(mid)}))
    gl = {r.entry: r for r in rows if r.backend == "glsl"}
    assert gl["dissolve_fs"].verdict == "pass", gl["dissolve_fs"].reason
    assert gl["dissolve_fs"].outputs["discarded"]["boundary"] >= 1
    assert gl["dissolve_fs"].boundary >= 1 and "boundary lanes" in gl["dissolve_fs"].reason
    # the branch that chose a returned value: the colour differs by 1 there, tolerated
    assert gl["pick_fs"].verdict == "pass", gl["pick_fs"].reason
    assert gl["pick_fs"].outputs["color"]["boundary"] >= 1


def test_a_wrong_comparison_still_fails(fx: tuple[Path, float]) -> None:
    path, mid = fx
    good = load(path)
    bugged = path.with_name("dissolve_bug.py")
    bugged.write_text(DISSOLVE.replace("if n < p.amount:\n        discard()",
                                       "if n < p.amount + 0.05:\n        discard()"))
    bad = load(bugged)
    case = make_case(good.program, "dissolve_fs", SIZE)
    kw = {"inputs": case.inputs, "textures": {}, "grid": case.grid, "uniforms": {"amount": mid}}
    ref = good.run("dissolve_fs", "numpy", **kw)
    out = bad.run("dissolve_fs", "glsl", **kw)
    tol = family_of(good.program, "dissolve_fs")
    near = boundary_lanes(good.program, "dissolve_fs", kw, tol.atol)
    assert near is not None and near.any()
    verdict, stats = compare(ref, out, tol, 2, near)
    assert verdict == "FAIL"
    assert stats["discarded"]["differ"] > 10  # the lanes 0.05 below the threshold: far from it


def test_images_show_the_boundary_lanes(fx: tuple[Path, float], tmp_path: Path) -> None:
    from PIL import Image

    path, mid = fx
    crossval([str(path)], SIZE, ["numpy", "glsl"], user=UserValues({"amount": repr(mid)}), images=str(tmp_path))
    heat = np.asarray(Image.open(tmp_path / "dissolve.default.dissolve_fs.glsl.discarded.diff.png"))
    blue = (heat[..., 2] > 200) & (heat[..., 0] < 50)
    assert blue.any()
