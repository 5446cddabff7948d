"""crossval ran only at the uniforms' defaults and its own procedural textures: a user couldn't
check the values their scene uses. Now `--uniform NAME=VALUE` (vectors as comma lists) and
`--texture NAME=FILE` (a PNG) go to every entry that reads them, and a name no entry reads is a
usage error with the closest name, before anything runs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shaderkit.crossval.run import crossval
from shaderkit.crossval.user import UserValueError, UserValues, load_png

ROOT = Path(__file__).resolve().parents[2]

SRC = """\
from shaderkit.lang import *

tex = Texture2D(filter="nearest", wrap="clamp")


class P(Uniforms):
    gain: float = 1.0
    tint: vec3 = vec3(1.0)


class V(Varyings):
    uv: vec2


@fragment
def fs(p: P, v: V) -> vec4:
    return vec4(sample(tex, v.uv).xyz * p.tint * p.gain, 1.0)
"""


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "shaderkit", "crossval", *args], capture_output=True, text=True,
                          timeout=600, cwd=ROOT)


@pytest.fixture(scope="module")
def fx(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fx")
    (d / "userfx.py").write_text(SRC)
    img = np.zeros((4, 4, 4), np.uint8)
    img[..., 3] = 255
    img[0, :, 0] = 200  # the file's top line: red (v = 1 once loaded, row 0 is the bottom)
    img[3, :, 1] = 100  # the file's bottom line: green (row 0)
    Image.fromarray(img).save(d / "pic.png")
    return d


def test_png_loads_bottom_row_first_and_exact_8_bit_steps(fx: Path) -> None:
    a = load_png(str(fx / "pic.png"))
    assert a.shape == (4, 4, 4) and a.dtype == np.float32
    assert a[0, 0, 1] == np.float32(100 / 255) and a[0, 0, 0] == 0.0
    assert a[3, 0, 0] == np.float32(200 / 255)


def test_uniforms_and_texture_reach_every_backend(fx: Path) -> None:
    pic = load_png(str(fx / "pic.png"))
    user = UserValues({"gain": "2", "tint": "1,0.5,0.25"}, {"tex": pic})
    rows = crossval([str(fx / "userfx.py")], size=8, backends=["numpy", "glsl"], user=user)
    assert [r.verdict for r in rows] == ["reference", "pass"], [(r.verdict, r.reason) for r in rows]
    r = crossval([str(fx / "userfx.py")], size=8, backends=["numpy"], user=user)[0]
    assert r.verdict == "reference"
    # the values arrived: the NumPy output of the bottom row is green 100/255 * 0.5 * 2
    from shaderkit.api import load
    from shaderkit.crossval.inputs import make_case

    e = load(fx / "userfx.py")
    ep = e.program.entry("fs")
    case = make_case(e.program, "fs", 8)
    out = e.run("fs", inputs=case.inputs, textures=user.textures_for(ep), uniforms=user.uniforms_for(e.program, ep))
    np.testing.assert_allclose(out["color"][0, 0, :3], [0.0, 100 / 255, 0.0], atol=1e-6)


def test_a_name_no_entry_reads_is_refused_with_a_suggestion(fx: Path) -> None:
    with pytest.raises(UserValueError, match=r"--uniform gian: .*did you mean 'gain'"):
        crossval([str(fx / "userfx.py")], size=4, backends=["numpy"], user=UserValues({"gian": "1"}))
    with pytest.raises(UserValueError, match=r"--uniform tint=1,2: expected 3 comma-separated values"):
        crossval([str(fx / "userfx.py")], size=4, backends=["numpy"], user=UserValues({"tint": "1,2"}))


def test_command_line(fx: Path) -> None:
    ok = _cli(str(fx / "userfx.py"), "--size", "8", "--backend", "numpy,glsl", "--uniform", "gain=0.5",
              "--uniform", "P.tint=0.2", "--texture", f"tex={fx / 'pic.png'}", "--json")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert [r["verdict"] for r in json.loads(ok.stdout)["rows"]] == ["reference", "pass"]
    bad = _cli(str(fx / "userfx.py"), "--backend", "numpy", "--texture", f"txe={fx / 'pic.png'}")
    assert bad.returncode == 2 and "did you mean 'tex'" in bad.stderr, bad.stderr
    bad = _cli(str(fx / "userfx.py"), "--backend", "numpy", "--uniform", "gain")
    assert bad.returncode == 2 and "NAME=VALUE" in bad.stderr, bad.stderr
    bad = _cli(str(fx / "userfx.py"), "--backend", "numpy", "--texture", f"tex={fx / 'missing.png'}")
    assert bad.returncode == 2 and "no file" in bad.stderr, bad.stderr
