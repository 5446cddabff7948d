"""The OpenGL runtime on a real driver (moderngl through EGL; llvmpipe here), against NumPy.

No mocks: without a GL context every test is skipped with the reason (a failure under
SHADERKIT_REQUIRE_ALL=1). The probe effect covers every stage, the three wrap modes, nearest
and linear filtering, explicit and implicit LODs, texel fetches, derivatives, discard, int and
uint varyings, and mat2 / mat3 / bool / int uniforms.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import Effect, load, load_source
from shaderkit.diagnostics import ShaderkitError
from shaderkit.runtime.npshader import ShaderInputError
from shaderkit.runtime.numpy_runner import load_module, run_numpy
from shaderkit.testing import checker, value_noise
from shaderkit.validate import naga

# At collection, before any adapter request: wgpu's GL adapter would break moderngl in this
# process. SHADERKIT_WGPU_BACKENDS (a child process testing the GL adapter) takes precedence.
if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

ROOT = Path(__file__).resolve().parent.parent

PROBE = '''\
"""Runtime probe: every stage, textures, uniforms, discard, int varyings."""
from shaderkit.lang import *


class P(Uniforms):
    m2: mat2 = mat2(1.0, 2.0, 3.0, 4.0)
    m3: mat3 = mat3(1.0, 0.5, 0.0, -0.5, 1.0, 0.25, 0.0, 0.0, 2.0)
    flag: bool = True
    gain: float = 1.5
    offs: vec3 = vec3(0.1, 0.2, 0.3)
    count: int = 3


lin = Texture2D(filter="linear", wrap="repeat")
near = Texture2D(filter="nearest", wrap="clamp")
mir = Texture2D(filter="linear", wrap="mirror")


class Vin(Attributes):
    pos: vec3
    id: int
    tag: uint


class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    n: vec3
    id: int
    tag: uint
    w: float


@vertex
def vs(p: P, a: Vin) -> V2F:
    q = p.m3 @ a.pos
    return V2F(position=vec4(p.m2 @ q.xy, q.z, 1.0), uv=a.pos.xy * 0.5 + 0.5, n=q,
               id=a.id * 2 - p.count, tag=a.tag + uint(7), w=sin(a.pos.x))


@fragment
def fs(p: P, v: V2F) -> vec4:
    if v.id % 7 == 3:
        discard()
    c = sample_lod(lin, v.uv * 3.0, 1.5) * p.gain
    d = sample_lod(near, v.uv * 1.3 - 0.1, 0.0)
    e = sample_lod(mir, v.uv * 2.5 - 0.7, 0.0)
    f = texel_fetch(near, ivec2(int(v.uv.x * 10.0), 3), 1)
    x = c.rgb + d.rgb * 0.5 + e.rgb * 0.25 + f.rgb * 0.125 + p.offs
    if p.flag:
        x = x + vec3(float(v.tag % uint(5)) * 0.01)
    return vec4(x + p.m3 @ v.n * 0.01, v.w)


@fragment
def deriv(v: V2F) -> vec4:
    s = sample(lin, v.uv)
    return vec4(s.rgb, fwidth(v.uv.x * 4.0) + dpdx(v.n.y) + dpdy(v.w))


@fragment
def at_pixel(v: V2F) -> vec4:
    return vec4(v.position.xy, v.position.z, v.position.w)


class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id
    lid: uint = builtin.local_invocation_index


@compute(workgroup_size=(8, 4, 1))
def k(p: P, c: CS) -> vec4:
    f = vec2(float(c.gid.x), float(c.gid.y))
    return vec4(p.m2 @ f, float(c.lid), sample_lod(lin, f / 16.0, 0.0).r)
'''

TEXTURES = {"lin": value_noise(64, 64, 1), "near": checker(16, 16, 4), "mir": value_noise(32, 32, 2, channels=3)}


def probe() -> Effect:
    return load_source(PROBE, "probe.py")


def numpy_of(effect: Effect):
    return load_module(effect.outputs("numpy")[0].emitted, f"{effect.name}_np_ref")


def vertex_inputs(n: int = 300, seed: int = 1) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"pos": rng.uniform(-1, 1, (n, 3)).astype(np.float32),
            "id": rng.integers(-50, 50, (n, 1)).astype(np.int32),
            "tag": rng.integers(0, 100, (n, 1)).astype(np.uint32)}


def fragment_inputs(h: int = 16, w: int = 24) -> dict[str, np.ndarray]:
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    return {
        "uv": np.stack([(xs + 0.5) / w, (ys + 0.5) / h], -1),
        "n": np.stack([np.sin(xs * 0.3), np.cos(ys * 0.2), xs * ys * 0.01], -1).astype(np.float32),
        "id": xs.astype(np.int32)[..., None] + 3 * ys.astype(np.int32)[..., None],
        "tag": xs.astype(np.uint32)[..., None] * 3,
        "w": (0.1 * xs + 0.05 * ys * ys)[..., None].astype(np.float32),
    }


def textures_of(effect: Effect, entry: str) -> dict[str, np.ndarray]:
    return {t: TEXTURES[t] for t in effect.program.entry(entry).textures}


def assert_agree(ref: dict[str, np.ndarray], got: dict[str, np.ndarray], atol: float = 1e-5) -> None:
    assert set(got) == set(ref)
    for k, e in ref.items():
        a = got[k]
        assert a.shape == e.shape and a.dtype == e.dtype, (k, a.shape, a.dtype, e.shape, e.dtype)
        if e.dtype.kind in "biu":
            np.testing.assert_array_equal(a, e, err_msg=k)
        else:
            keep = ~ref["discarded"] if "discarded" in ref else np.ones(e.shape[:2], bool)
            np.testing.assert_allclose(a[keep], e[keep], atol=atol, rtol=1e-5, err_msg=k)


@pytest.fixture(scope="module")
def gl():
    from shaderkit.runtime import gl

    reason = gl.unavailable_reason()
    if reason is not None:
        missing(f"no OpenGL context: {reason}")
    return gl


def test_describe_names_the_driver(gl) -> None:
    text = gl.describe()
    assert text.startswith("OpenGL: ") and " / " in text


def test_vertex_stage_matches_numpy(gl) -> None:
    e = probe()
    inp = vertex_inputs()
    ref = run_numpy(numpy_of(e), "vs", inp)
    got = gl.run_gl(e, "vs", inp)
    assert_agree(ref, got)
    assert got["id"].dtype == np.int32 and got["tag"].dtype == np.uint32 and got["position"].shape == (300, 4)


@pytest.mark.parametrize("entry", ["fs", "deriv", "at_pixel"])
def test_fragment_stage_matches_numpy(gl, entry: str) -> None:
    e = probe()
    inp = fragment_inputs()
    ref = run_numpy(numpy_of(e), entry, inp, textures=textures_of(e, entry))
    got = gl.run_gl(e.program, entry, inp, textures=textures_of(e, entry))
    assert_agree(ref, got)
    if entry == "fs":
        assert got["discarded"].any() and not got["discarded"].all()
        assert (got["color"][got["discarded"]] == 0).all()  # a discarded pixel keeps the clear


def test_fragment_position_follows_the_conventions(gl) -> None:
    got = gl.run_gl(probe(), "at_pixel", fragment_inputs(4, 6))["color"]
    assert got.shape == (4, 6, 4)
    np.testing.assert_array_equal(got[2, 5], [5.5, 2.5, 0.5, 1.0])  # row 2 = window y 2 (+0.5)


def test_uniform_overrides_mat2_mat3_bool(gl) -> None:
    """A matrix uniform given by the caller is a math matrix (row r, column c)."""
    e = probe()
    m2 = np.array([[0.0, -1.0], [2.0, 0.5]], np.float32)
    m3 = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, -1.0], [0.5, 0.0, 1.0]], np.float32)
    inp = vertex_inputs(50)
    got = gl.run_gl(e, "vs", inp, uniforms={"m2": m2, "m3": m3, "count": 5})
    q = inp["pos"] @ m3.T
    np.testing.assert_allclose(got["n"], q, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(got["position"][:, :2], q[:, :2] @ m2.T, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(got["id"], inp["id"] * 2 - 5)
    assert_agree(run_numpy(numpy_of(e), "vs", inp, uniforms={"m2": m2, "m3": m3, "count": 5}), got)
    cols = gl.run_gl(e, "vs", inp, uniforms={"m2": ((0.0, 2.0), (-1.0, 0.5))})  # a tuple: columns, IR form
    np.testing.assert_array_equal(cols["position"], gl.run_gl(e, "vs", inp, uniforms={"m2": m2})["position"])
    frag = fragment_inputs(8, 8)
    on = gl.run_gl(e, "fs", frag, uniforms={"P": {"flag": True}}, textures=textures_of(e, "fs"))["color"]
    off = gl.run_gl(e, "fs", frag, uniforms={"P": {"flag": False}}, textures=textures_of(e, "fs"))["color"]
    bump = (frag["tag"] % 5).astype(np.float32) * 0.01
    alive = on[..., 3] != 0
    np.testing.assert_allclose((on - off)[..., :3][alive], np.broadcast_to(bump, on[..., :3].shape)[alive], atol=1e-6)


def test_compute_is_not_on_glsl330(gl) -> None:
    with pytest.raises(gl.GlUnavailable, match="no compute stage"):
        gl.run_gl(probe(), "k", textures={"lin": TEXTURES["lin"]}, grid=(16, 8, 1))


def test_flat_lanes_and_inputs_are_checked_like_numpy(gl) -> None:
    e = probe()
    inp = {k: v.reshape(-1, v.shape[-1]) for k, v in fragment_inputs(4, 6).items()}
    got = gl.run_gl(e, "at_pixel", inp)
    assert got["color"].shape == (24, 4)  # flat lanes come back flat: one row of 24 pixels
    with pytest.raises(ShaderInputError, match="missing stage input 'pos'"):
        gl.run_gl(e, "vs", {"id": np.zeros((4, 1), np.int32)})
    with pytest.raises(ShaderInputError, match="no texture 'nope'"):
        gl.run_gl(e, "deriv", fragment_inputs(), textures={"nope": TEXTURES["lin"]})
    with pytest.raises(ShaderInputError, match="reads no uniform"):
        gl.run_gl(e, "vs", vertex_inputs(4), uniforms={"gian": 1.0})


def test_crt_example_from_the_language_reference(gl) -> None:
    CRT = (Path(__file__).parent / "in" / "crt.py").read_text(encoding="utf-8")  # LANGUAGE.md's example

    base = load_source(CRT, str(ROOT / "crt_example.py"), include=[str(ROOT)])
    ys, xs = np.mgrid[0:32, 0:32].astype(np.float32)
    uv = np.stack([(xs + 0.5) / 32, (ys + 0.5) / 32], -1)
    for values in base.option_space():
        e = base.variant(**values)
        tex = {"screen": value_noise(64, 64, 3)}
        assert_agree(run_numpy(numpy_of(e), "crt", {"uv": uv}, textures=tex), gl.run_gl(e, "crt", {"uv": uv},
                                                                                        textures=tex), atol=2e-5)
        pos = np.stack([xs * 2 - 1, ys * 2 - 1], -1).reshape(-1, 2) / 32
        assert_agree(run_numpy(numpy_of(e), "fullscreen", {"pos": pos}), gl.run_gl(e, "fullscreen", {"pos": pos}))


def test_a_driver_rejection_points_at_the_dsl_line(gl, monkeypatch) -> None:
    """A line the driver rejects is reported at the DSL line it was emitted from."""
    from shaderkit.runtime import gl as glmod

    e = probe()
    real = glmod.emit_fragment_harness

    def broken(program, entry, explicit=False, **kw):
        h = real(program, entry, explicit, **kw)
        lines = h.emitted.text.splitlines()
        i = next(n for n, line in enumerate(lines) if "sample_lod" not in line and "textureLod(lin" in line)
        lines[i] = lines[i].replace("textureLod(lin", "textureLod(no_such_sampler")
        return dataclasses.replace(h, emitted=dataclasses.replace(h.emitted, text="\n".join(lines) + "\n"))

    monkeypatch.setattr(glmod, "emit_fragment_harness", broken)
    with pytest.raises(ShaderkitError) as info:
        gl.run_gl(e, "fs", fragment_inputs(), textures=textures_of(e, "fs"))
    d = info.value.diagnostics[0]
    assert d.code == "E903" and "no_such_sampler" in d.message
    assert d.span.file == "probe.py" and PROBE.splitlines()[d.span.line - 1].strip().startswith("c = sample_lod(lin")


def test_repeated_runs_reuse_the_context(gl) -> None:
    import time

    e = probe()
    inp = fragment_inputs(64, 64)
    tex = textures_of(e, "fs")
    gl.run_gl(e, "fs", inp, textures=tex)
    t0 = time.perf_counter()
    for _ in range(3):
        gl.run_gl(e, "fs", inp, textures=tex)
    assert (time.perf_counter() - t0) / 3 < 0.25  # compile once; a run is uploads, a draw, a read


def test_library_effect_with_every_variant(gl) -> None:
    base = load(ROOT / "library" / "standard.py")
    for values in base.option_space():
        e = base.variant(**values)
        ys, xs = np.mgrid[0:16, 0:16].astype(np.float32)
        frag = {"world_pos": np.stack([xs, ys, xs * 0 + 1], -1) / 16, "uv": np.stack([xs, ys], -1) / 16,
                "normal": np.broadcast_to(np.array([0, 0, 1], np.float32), (16, 16, 3)).copy()}
        tex = {t: value_noise(32, 32, 5) for t in e.program.entry("standard_fs").textures}
        ref = run_numpy(numpy_of(e), "standard_fs", frag, textures=tex)
        assert_agree(ref, gl.run_gl(e, "standard_fs", frag, textures=tex), atol=1e-4)


def test_another_moderngl_context_in_the_process(gl) -> None:
    """Creating (or using) another context makes it current; the runtime makes its own current
    around each run and gives the other one back afterwards."""
    import moderngl

    e = probe()
    inp, tex = fragment_inputs(8, 8), textures_of(e, "fs")
    before = gl.run_gl(e, "fs", inp, textures=tex)
    other = moderngl.create_context(standalone=True, backend="egl")
    try:
        after = gl.run_gl(e, "fs", inp, textures=tex)
        np.testing.assert_array_equal(before["color"], after["color"])
        other.buffer(b"1234")  # still current for its owner
        assert other.error == "GL_NO_ERROR"
    finally:
        other.release()


def test_odd_sizes_pad_the_target_like_a_gpu(gl) -> None:
    """A 2x2 quad at an odd last row / column gets helper pixels: the runtime pads the target
    to even sizes with linearly extrapolated inputs, so derivatives there match NumPy's rule."""
    e = probe()
    inp = fragment_inputs(7, 9)
    ref = run_numpy(numpy_of(e), "deriv", inp, textures=textures_of(e, "deriv"))
    got = gl.run_gl(e, "deriv", inp, textures=textures_of(e, "deriv"))
    assert got["color"].shape == (7, 9, 4)
    np.testing.assert_allclose(got["color"][..., 3], ref["color"][..., 3], atol=1e-5)  # fwidth + dpdx + dpdy
