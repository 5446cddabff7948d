"""Loop-invariant code motion, inlining and common subexpressions in the NumPy backend
(the IR passes in `shaderkit/ir/passes/`): what moves gives the same bits, what must stay stays,
and the generated source shows the hoist where expected."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import shaderkit
from shaderkit.backends.numpy import emit_numpy
from shaderkit.compiler import compile_source
from shaderkit.runtime import npshader as sk
from shaderkit.runtime.numpy_runner import load_module, run_numpy
from shaderkit.testing import uv_grid, value_noise

ROOT = Path(__file__).resolve().parent.parent
F32 = np.float32


def _modules(program):
    return (load_module(emit_numpy(program, hoist=False), "plain"),
            load_module(emit_numpy(program, hoist=True), "hoisted"))  # fmt: skip


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def _body(text: str, fn: str) -> str:
    m = re.search(rf"^def {fn}\(.*?(?=^def |\Z)", text, re.S | re.M)
    assert m, fn
    return m.group(0)


def test_crt_scanline_weights_and_x_coordinates_leave_the_row_loop() -> None:
    text = emit_numpy(shaderkit.load(ROOT / "library" / "crt.py").program).text
    body = _body(text, "crt_fs_body")
    # scanline and fetch are inlined into the row loop; what does not depend on the row is
    # computed once per column, before it, into a table the column loop then walks
    table = body.index("k_hoisted = []")
    rows = body.index("for j in sk.irange(-1, 2, 1):")
    assert table < rows
    assert re.search(r"\n\s+w = np\.exp2\(crt\.hard_pix", body[table:rows])
    assert re.search(r"\n\s+c_col = \(col \+ 0\.5\) / crt\.resolution\[\.\.\., 0\]", body[table:rows])
    assert "for k, (w, c_col) in zip(sk.irange(-2, 3, 1), k_hoisted):" in body
    # the row's y coordinate is computed once per row, before the column loop
    inner = body.index("for k, (w, c_col)")
    assert rows < body.index("c_row = (row + 0.5) / crt.resolution[..., 1]") < inner
    assert 'sk.sample_lod(screen, (c_col, c_row), 0.0, swizzle="rgb")' in body[inner:]
    # floor(pos.x) / floor(pos.y) once, not per column / row
    assert body.count("np.floor(pos[..., 0])") == 1 and body.count("np.floor(pos[..., 1])") == 1
    assert "k_hoisted.append((w, c_col))" in body  # a table keeps only what its loop reads
    # the helpers stay in the module (its API): one function per DSL function
    assert "\ndef scanline(" in text and "\ndef fetch(" in text


@pytest.mark.parametrize("effect, options, entry", [
    ("crt.py", {}, "crt_fs"),
    ("crt.py", {"MASK": 1, "CURVED": False}, "crt_fs"),
    ("parallax.py", {"METHOD": 2, "LAYERS": 32}, "parallax_fs"),
    ("parallax.py", {"METHOD": 3}, "parallax_fs"),
    ("noise.py", {}, None),
])  # fmt: skip
def test_hoisted_modules_give_the_same_bits(effect: str, options: dict, entry: str | None) -> None:
    eff = shaderkit.load(ROOT / "library" / effect, options)
    plain, hoisted = _modules(eff.program)
    assert plain.__emitted__.text != hoisted.__emitted__.text
    entries = [entry] if entry else [n for n, m in plain.ENTRY_POINTS.items() if m["stage"] == "fragment"]
    rng = np.random.default_rng(5)
    h, w = 72, 80  # 5760 lanes: past LoopLanes.MIN_LANES, so masked loops compact
    for name in entries:
        meta = plain.ENTRY_POINTS[name]
        inputs = {}
        for k, spec in meta["inputs"].items():
            if spec.get("builtin") or spec.get("computed"):
                continue
            shape = (h, w) + tuple(spec["shape"])
            inputs[k] = uv_grid(h, w) if k == "uv" else rng.uniform(-1.0, 1.0, shape).astype(F32)
        textures = {t: value_noise(61, 47, seed=i, channels=4) for i, t in enumerate(meta["textures"])}
        grid = None if inputs else (h, w)
        ra = run_numpy(plain, name, inputs=inputs, textures=textures, grid=grid)
        rb = run_numpy(hoisted, name, inputs=inputs, textures=textures, grid=grid)
        for k in ra:
            assert _bits_equal(np.asarray(ra[k]), np.asarray(rb[k])), (effect, name, k)


LOOPS = '''
from shaderkit.lang import *

class P(Uniforms):
    gain: float = 1.5
    n: int = 3

tex = Texture2D(filter="linear", wrap="repeat")

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(p: P, v: V) -> vec4:
    acc = 0.0
    for i in range(4):
        inv = v.uv.x * p.gain + 1.0
        if v.uv.y > 0.5:
            guarded = sqrt(v.uv.x) * 3.0
            acc += guarded
        s = sample_lod(tex, v.uv * 0.5, 0.0).r
        per = v.uv.y * float(i)
        acc += inv + per + s
    for j in range(p.n):
        before = acc * 2.0
        if before > 100.0:
            break
        acc += v.uv.x * 0.25
    return vec4(acc, 0.0, 0.0, 1.0)
'''


def test_what_must_stay_in_the_loop_stays() -> None:
    program = compile_source(LOOPS, "loops.py", None)
    plain, hoisted = _modules(program)
    body = _body(hoisted.__emitted__.text, "fs_body")
    loop = body.index("for i in sk.irange(0, 4, 1):")
    # moved: a declaration on values the loop does not write
    assert body.index("inv = v.uv[..., 0] * p.gain + 1.0") < loop
    # kept: under an `if` (even a pure value: it would run for lanes, or iterations, that skip it),
    # a texture read, what depends on the loop variable
    for kept in ("guarded = ", "s = sk.sample_lod(", "per = v.uv[..., 1] * i.astype(np.float32)"):
        assert body.index(kept) > loop, kept
    # a loop that can break moves nothing (lanes leave at different iterations)
    second = body.index("for j in sk.irange(0, p.n, 1):")
    assert body.index("before = acc * 2.0") > second
    assert body.index("acc + v.uv[..., 0] * 0.25") > second
    # what moves from the first loop: `inv`, and the texture coordinate (not the read)
    assert body[loop - 60 : loop].count("s_part = v.uv * 0.5") == 1
    rng = np.random.default_rng(2)
    uv = rng.uniform(0.0, 1.0, (6000, 2)).astype(F32)
    texture = value_noise(33, 21, seed=4, channels=4)
    ra = run_numpy(plain, "fs", inputs={"uv": uv}, textures={"tex": texture}, uniforms={"n": 40})
    rb = run_numpy(hoisted, "fs", inputs={"uv": uv}, textures={"tex": texture}, uniforms={"n": 40})
    assert _bits_equal(ra["color"], rb["color"])


def test_an_assignment_read_before_it_in_the_loop_stays_in_the_loop() -> None:
    src = '''
from shaderkit.lang import *

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    acc = 0.0
    t = 0.0
    for i in range(3):
        acc += t
        t = v.uv.x * 2.0
    return vec4(acc, t, 0.0, 1.0)
'''
    plain, hoisted = _modules(compile_source(src, "carry.py", None))
    body = _body(hoisted.__emitted__.text, "fs_body")
    # the value is the same each iteration and is computed once, before the loop; the
    # assignment stays (the first iteration reads the 0.0 from before the loop)
    loop = body.index("for i in")
    assert body.index("t_part = v.uv[..., 0] * 2.0") < loop < body.index("        t = t_part")
    uv = np.random.default_rng(1).uniform(0.0, 1.0, (50, 2)).astype(F32)
    assert _bits_equal(run_numpy(plain, "fs", inputs={"uv": uv})["color"],
                       run_numpy(hoisted, "fs", inputs={"uv": uv})["color"])  # fmt: skip


def test_repeated_subexpressions_are_computed_once() -> None:
    text = emit_numpy(shaderkit.load(ROOT / "library" / "parallax.py", {"METHOD": 2}).program).text
    body = _body(text, "common_mip_level")
    assert body.count("sk.dpdx(") == 1 and body.count("sk.dpdy(") == 1
    assert "sk.dot(dpdx_t, dpdx_t)" in body


def test_select_of_whole_rows_is_np_where() -> None:
    rng = np.random.default_rng(0)
    n = 999
    m = rng.random(n) < 0.5
    for shape in [(n, 2), (n, 3), (n, 4), (n, 3, 3), (n, 1)]:
        for dt in (np.float32, np.int32, np.uint32, np.bool_):
            a = (rng.random(shape) * 10).astype(dt)
            b = (rng.random(shape) * 10).astype(dt)
            if dt is np.float32:
                a.flat[0], b.flat[1] = np.nan, -0.0
            want = np.where(m.reshape((n,) + (1,) * (len(shape) - 1)), a, b)
            assert _bits_equal(sk.select(m, a, b), want), (shape, dt)
    # not contiguous, or a lane-uniform side: the broadcasting path
    a = rng.random((n, 4), dtype=F32)[:, ::2]
    b = rng.random((1, 2), dtype=F32)
    assert _bits_equal(sk.select(m, a, b), np.where(m[:, None], a, b))


@pytest.mark.parametrize("filt, wrap", [("linear", "clamp"), ("linear", "repeat"), ("nearest", "mirror")])
def test_sample_lod_with_a_coordinate_pair_is_the_stacked_sample(filt: str, wrap: str) -> None:
    rng = np.random.default_rng(7)
    tex = sk.Texture(rng.random((19, 23, 4), dtype=F32), filt, wrap)
    u = rng.uniform(-0.5, 1.5, 700).astype(F32)
    v = rng.uniform(-0.5, 1.5, 700).astype(F32)
    lod = rng.uniform(0.0, 3.0, 700).astype(F32)
    with sk.invocation():
        for lv in (F32(0.0), F32(1.3), lod):
            want = sk.sample_lod(tex, np.stack([u, v], axis=-1), lv, swizzle="rgb")
            for _ in range(2):  # the second read of (u, v) uses the cached axes
                assert _bits_equal(sk.sample_lod(tex, (u, v), lv, swizzle="rgb"), want)
            # one side lane-uniform
            want1 = sk.sample_lod(tex, np.stack([u, np.full_like(u, 0.25)], axis=-1), lv, swizzle="g")
            assert _bits_equal(sk.sample_lod(tex, (u, np.float32(0.25)), lv, swizzle="g"), want1)
