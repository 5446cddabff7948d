"""The WebGPU runtime on a real adapter (wgpu-py; lavapipe through Vulkan here), against NumPy.

No mocks: without an adapter every test is skipped with the reason (a failure under
SHADERKIT_REQUIRE_ALL=1). The probe effect is the GL tests' one (every stage and feature); the
wgpu GL adapter, which must not share a process with moderngl, runs in a child process.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import missing
from test_runtime_gl import PROBE, TEXTURES, assert_agree, fragment_inputs, numpy_of, probe, textures_of, vertex_inputs

from shaderkit.diagnostics import ShaderkitError
from shaderkit.runtime.numpy_runner import run_numpy
from shaderkit.validate import naga

# At collection, before any adapter request: wgpu's GL adapter would break moderngl in this
# process. SHADERKIT_WGPU_BACKENDS (a child process testing the GL adapter) takes precedence.
if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wg():
    from shaderkit.runtime import webgpu

    wanted = os.environ.get("SHADERKIT_WGPU_BACKENDS", "").lower().split(",")
    if "gl" in [w.strip() for w in wanted]:
        pytest.skip("SHADERKIT_WGPU_BACKENDS=GL: that adapter runs in its own process (test_gl_adapter_*)")
    reason = webgpu.unavailable_reason()
    if reason is not None:
        missing(f"no WebGPU adapter: {reason}")
    return webgpu


def test_describe_names_the_adapter(wg) -> None:
    text = wg.describe()
    assert text.startswith("WebGPU: ") and " via " in text and "textures rgba" in text


def test_vertex_stage_runs_as_compute_without_the_clip_flip(wg) -> None:
    e = probe()
    inp = vertex_inputs()
    ref = run_numpy(numpy_of(e), "vs", inp)
    got = wg.run_webgpu(e, "vs", inp)
    assert_agree(ref, got)  # `position` in the language's GL convention: y not flipped, z in [-1, 1]


@pytest.mark.parametrize("entry", ["fs", "deriv", "at_pixel"])
def test_fragment_stage_matches_numpy(wg, entry: str) -> None:
    e = probe()
    inp = fragment_inputs()
    ref = run_numpy(numpy_of(e), entry, inp, textures=textures_of(e, entry))
    got = wg.run_webgpu(e.program, entry, inp, textures=textures_of(e, entry))
    tol = 1e-5 if wg.texture_format() == "rgba32float" else 2e-3
    assert_agree(ref, got, atol=tol)


def test_fragment_position_follows_the_conventions(wg) -> None:
    got = wg.run_webgpu(probe(), "at_pixel", fragment_inputs(4, 6))["color"]
    np.testing.assert_array_equal(got[2, 5], [5.5, 2.5, 0.5, 1.0])  # row 2 = target row 2 (+0.5)


def test_compute_stage_matches_numpy(wg) -> None:
    e = probe()
    tex = {"lin": TEXTURES["lin"]}
    ref = run_numpy(numpy_of(e), "k", textures=tex, grid=(16, 8, 2))
    got = wg.run_webgpu(e, "k", textures=tex, grid=(16, 8, 2))
    assert got["value"].shape == (2, 8, 16, 4)
    assert_agree(ref, got)


def test_uniform_overrides_mat2_mat3_bool(wg) -> None:
    """Same math-matrix rule as GL; mat2 packs in 16 bytes under the WGSL rule (32 in std140)."""
    e = probe()
    m2 = np.array([[0.0, -1.0], [2.0, 0.5]], np.float32)
    m3 = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, -1.0], [0.5, 0.0, 1.0]], np.float32)
    inp = vertex_inputs(50)
    got = wg.run_webgpu(e, "vs", inp, uniforms={"m2": m2, "m3": m3, "count": 5})
    q = inp["pos"] @ m3.T
    np.testing.assert_allclose(got["n"], q, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(got["position"][:, :2], q[:, :2] @ m2.T, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(got["id"], inp["id"] * 2 - 5)
    frag = fragment_inputs(8, 8)
    on = wg.run_webgpu(e, "fs", frag, uniforms={"flag": True}, textures=textures_of(e, "fs"))["color"]
    off = wg.run_webgpu(e, "fs", frag, uniforms={"flag": False}, textures=textures_of(e, "fs"))["color"]
    alive = on[..., 3] != 0
    bump = np.broadcast_to((frag["tag"] % 5).astype(np.float32) * 0.01, on[..., :3].shape)
    np.testing.assert_allclose((on - off)[..., :3][alive], bump[alive], atol=1e-6)


def test_a_naga_rejection_points_at_the_dsl_line(wg, monkeypatch) -> None:
    from shaderkit.runtime import webgpu as wmod

    e = probe()
    real = wmod.emit_wgsl_harness

    def broken(program, entry, explicit=False, **kw):
        h = real(program, entry, explicit, **kw)
        text = h.emitted.text.replace("textureSampleLevel(lin,", "textureSampleLevel(no_such_texture,", 1)
        return dataclasses.replace(h, emitted=dataclasses.replace(h.emitted, text=text))

    monkeypatch.setattr(wmod, "emit_wgsl_harness", broken)
    with pytest.raises(ShaderkitError) as info:
        wg.run_webgpu(e, "fs", fragment_inputs(), textures=textures_of(e, "fs"))
    d = info.value.diagnostics[0]
    assert d.code == "E901" and d.span.file == "probe.py"
    assert PROBE.splitlines()[d.span.line - 1].strip().startswith("c = sample_lod(lin")


_CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    from test_runtime_gl import fragment_inputs, numpy_of, probe, textures_of, vertex_inputs
    from shaderkit.runtime import webgpu
    from shaderkit.runtime.numpy_runner import run_numpy
    reason = webgpu.unavailable_reason()
    if reason:
        print(json.dumps({"skip": reason}))
        sys.exit(0)
    e = probe()
    errs = {}
    for entry, inp in (("vs", vertex_inputs()), ("fs", fragment_inputs()), ("deriv", fragment_inputs())):
        tex = textures_of(e, entry)
        ref = run_numpy(numpy_of(e), entry, inp, textures=tex)
        got = webgpu.run_webgpu(e, entry, inp, textures=tex)
        keep = ~ref["discarded"] if "discarded" in ref else slice(None)
        errs[entry] = max(float(np.abs(got[k][keep].astype(float) - ref[k][keep]).max())
                          for k in ref if k != "discarded")
        if "discarded" in ref:
            errs[entry + ".discarded"] = int((got["discarded"] != ref["discarded"]).sum())
    print(json.dumps({"describe": webgpu.describe(), "errors": errs}))
""")


def _child(env: dict[str, str]) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, str(Path(__file__).parent)], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT), **env}, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_rgba16float_fallback_in_its_own_process() -> None:
    """Where the device can't filter rgba32float, textures go up as rgba16float: the documented
    half-float tolerance (2e-3) holds, and describe() says which format ran."""
    res = _child({"SHADERKIT_WGPU_BACKENDS": "Vulkan", "SHADERKIT_WGPU_TEXTURES": "rgba16float"})
    if "skip" in res:
        missing(f"no WebGPU adapter: {res['skip']}")
    assert "textures rgba16float" in res["describe"]
    assert res["errors"]["vs"] < 1e-5 and res["errors"]["fs.discarded"] == 0
    assert 1e-5 < res["errors"]["fs"] < 2e-3, res  # the quantisation shows, within the tolerance


@pytest.mark.skipif(os.environ.get("SHADERKIT_SKIP_GL") == "1", reason="SHADERKIT_SKIP_GL=1")
def test_gl_adapter_in_its_own_process() -> None:
    """wgpu's OpenGL adapter (EGL) runs the same harnesses; it lacks float32-filterable here,
    so this is also the rgba16float path on a real adapter."""
    res = _child({"SHADERKIT_WGPU_BACKENDS": "GL"})
    if "skip" in res:
        missing(f"no wgpu GL adapter: {res['skip']}")
    assert "via OpenGL" in res["describe"], res
    tol = 1e-5 if "rgba32float" in res["describe"] else 2e-3
    assert res["errors"]["vs"] < 1e-5 and res["errors"]["fs.discarded"] == 0, res
    assert res["errors"]["fs"] < tol and res["errors"]["deriv"] < max(tol, 2e-3), res
