"""The third round of NumPy-backend speed-ups (issue 3, the POM kernel) gives the same bits as
the code it replaces, and takes the path it is meant to:

- `sample_lod(..., mask=)` inside a compacted masked loop reads only the active lanes once at
  most `_MASKED_SHARE` of them are active (the other lanes read 0, a value nobody sees);
- `_lod_groups` groups lanes by one stable sort instead of a pass per level pair;
- `dpdx` computes each component's quad differences as 1-D rows;
- `vadd` ... take a strided view's equal-shaped arithmetic column by column, and a helper's
  vector parameters go through them (they may be lane-uniform at a call site).
"""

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
from shaderkit.testing import value_noise

ROOT = Path(__file__).resolve().parent.parent
F32 = np.float32
N = 6000  # more than `sk._COLUMNS_MIN`


def _bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def _tex(c: int, filt: str = "linear", wrap: str = "repeat") -> sk.Texture:
    return sk.Texture(np.random.default_rng(c).random((64, 48, c), dtype=F32), filt, wrap)


def _coords(rng: np.random.Generator, n: int = N) -> tuple[np.ndarray, np.ndarray]:
    uv = (rng.random((n, 2), dtype=F32) * 3 - 1).astype(F32)
    lod = np.sort(rng.random(n, dtype=F32) * 7 - 1)  # sorted: several long runs per level pair
    lod[::17] = np.floor(lod[::17])  # whole LODs read one level
    lod[3], lod[4] = np.nan, np.inf
    return uv, lod


@pytest.mark.parametrize("filt", ["linear", "nearest"])
@pytest.mark.parametrize(("channels", "swizzle"), [(1, "r"), (4, "rgb"), (3, None)])
@pytest.mark.parametrize("lod_kind", ["per-lane", "one", "per-lane-one-pair"])
@pytest.mark.parametrize("coords", ["array", "pair", "strided"])
def test_a_masked_read_is_the_full_read_in_the_active_lanes(
    filt: str, channels: int, swizzle: str | None, lod_kind: str, coords: str
) -> None:
    rng = np.random.default_rng(11)
    tex = _tex(channels, filt)
    uv, lod = _coords(rng)
    if lod_kind == "one":
        lod = np.float32(1.3)
    elif lod_kind == "per-lane-one-pair":
        lod = np.full(N, 2.25, F32)  # one group covering every lane (idx None)
    arg: object = uv
    if coords == "pair":
        arg = (uv[:, 0].copy(), uv[:, 1].copy())
    elif coords == "strided":
        arg = np.concatenate([uv, uv[:, :1]], axis=1)[:, :2]  # `found.xy` of a vec3
    mask = rng.random(N) < 0.6
    with sk.invocation(None):
        full = sk.sample_lod(tex, arg, lod, swizzle=swizzle)
        got = sk.sample_lod(tex, arg, lod, swizzle=swizzle, mask=mask)
    assert got.shape == full.shape and got.dtype == full.dtype
    assert _bits(got[mask], full[mask])
    left_out = got[~mask] if got.ndim == 1 else got[~mask][:, :channels]  # (a missing alpha reads 1)
    assert not left_out.any()  # the lanes left out read 0 (they are merged away)


def test_a_mostly_active_mask_reads_every_lane() -> None:
    rng = np.random.default_rng(2)
    tex = _tex(1)
    uv, lod = _coords(rng)
    mask = np.ones(N, bool)
    mask[: int(N * (1 - sk._MASKED_SHARE)) - 5] = False  # just over the share is active
    with sk.invocation(None):
        full = sk.sample_lod(tex, uv, lod, swizzle="r")
        got = sk.sample_lod(tex, uv, lod, swizzle="r", mask=mask)
        tiny = sk.sample_lod(tex, uv[:100], lod[:100], swizzle="r", mask=mask[:100] & False)
    assert _bits(got, full)  # every lane read, inactive ones included
    assert _bits(tiny, sk.sample_lod(tex, uv[:100], lod[:100], swizzle="r"))  # few lanes: no selection
    assert _bits(sk.sample_lod(tex, uv, lod, swizzle="r", mask=np.True_), full)


def test_masked_groups_keep_each_lanes_weights() -> None:
    rng = np.random.default_rng(4)
    _, lod = _coords(rng)
    groups = sk._lod_groups(lod, 6, "linear")
    mask = rng.random(N) < 0.5
    sub = sk._masked_groups(groups, mask)
    got = np.full(N, -1.0, F32)
    for g in sub:
        assert g.idx is not None and mask[g.idx].all() and np.all(np.diff(g.idx) > 0)
        if g.f is not None:
            got[g.idx] = g.f
            assert _bits(g.g, F32(1.0) - g.f)
    want = np.full(N, -1.0, F32)
    for g in groups:
        if g.f is not None:
            idx = np.arange(N) if g.idx is None else g.idx
            want[idx[mask[idx]]] = g.f if g.idx is None else g.f[mask[g.idx]]
    assert _bits(got, want)
    assert sum(g.idx.size for g in sub) == int(mask.sum())


def _lod_groups_by_pair(lod_l: np.ndarray, q: int, filt: str) -> list[tuple]:
    """The grouping as it was: one compare and flatnonzero per present level pair."""
    k0, k1, f = sk._mip_weights(lod_l, q, filt)
    key = k0 * (q + 1) + k1
    out = []
    for c in np.unique(key):
        idx = np.flatnonzero(key == c)
        a, b = divmod(int(c), q + 1)
        out.append((a, b, None if idx.size == lod_l.size else idx, None if a == b else f[idx]))
    return out


@pytest.mark.parametrize("filt", ["linear", "nearest"])
@pytest.mark.parametrize("case", ["random", "sorted", "one-level", "one-pair", "nan"])
def test_lod_groups_by_one_sort_are_the_groups_by_pair(filt: str, case: str) -> None:
    rng = np.random.default_rng(9)
    q = 6
    lod = {
        "random": rng.random(N, dtype=F32) * 9 - 2,
        "sorted": np.sort(rng.random(N, dtype=F32) * 9 - 2),
        "one-level": np.full(N, 3.0, F32),
        "one-pair": (3.0 + rng.random(N, dtype=F32) * 0.9).astype(F32),
        "nan": np.array([np.nan, np.inf, -np.inf, 2.5] * (N // 4), F32),
    }[case]
    got = sk._lod_groups(lod, q, filt)
    want = _lod_groups_by_pair(lod, q, filt)
    assert [(g.k0, g.k1) for g in got] == [(a, b) for a, b, _, _ in want]
    for g, (_, _, idx, f) in zip(got, want, strict=True):
        assert (g.idx is None) == (idx is None)
        if idx is not None:
            assert np.array_equal(g.idx, idx)
        assert (g.f is None) == (f is None)
        if f is not None:
            assert _bits(np.asarray(g.f), f) and _bits(np.asarray(g.g), F32(1.0) - f)


def _ddx_as_it_was(a: np.ndarray) -> np.ndarray:
    w = a.shape[1]
    out = np.zeros_like(a)
    if w >= 2:
        w2 = w - w % 2
        d = a[:, 1:w2:2] - a[:, 0:w2:2]
        out[:, 0:w2:2] = d
        out[:, 1:w2:2] = d
        if w % 2:
            out[:, w - 1] = a[:, w - 1] - a[:, w - 2]
    return out


@pytest.mark.parametrize("trailing", [(), (2,), (3,), (4,), (3, 3), (2, 2)])
@pytest.mark.parametrize(("h", "w"), [(6, 8), (5, 7), (4, 1), (3, 2)])
def test_dpdx_by_rows_of_quads_is_the_quad_difference(trailing: tuple[int, ...], h: int, w: int) -> None:
    rng = np.random.default_rng(h * w)
    a = rng.standard_normal((h, w) + trailing).astype(F32)
    assert _bits(sk._ddx_grid(a), _ddx_as_it_was(a))
    strided = np.concatenate([a, a], axis=-1)[..., : a.shape[-1]] if trailing else a[:, ::-1]
    assert _bits(sk._ddx_grid(strided), _ddx_as_it_was(strided))
    with sk.invocation((h, w)):
        flat = a.reshape((h * w,) + trailing)
        assert _bits(sk.dpdx(flat), _ddx_as_it_was(a).reshape(flat.shape))


def test_equal_shaped_strided_vectors_go_by_columns() -> None:
    rng = np.random.default_rng(1)
    v3 = rng.standard_normal((N, 3)).astype(F32)
    xy = v3[:, :2]  # a strided (N, 2) view
    b = rng.standard_normal((N, 2)).astype(F32)
    calls: list[bool] = []

    def add(x: np.ndarray, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        calls.append(out is not None)  # a column at a time writes into `out`
        return np.add(x, y, out=out)

    assert _bits(sk._by_columns(add, xy, b), xy + b) and calls == [True, True]
    calls.clear()
    assert _bits(sk._by_columns(add, xy.copy(), b), xy + b) and calls == [False]  # contiguous: one call
    assert _bits(sk.vsub(b, xy), b - xy) and _bits(sk.vmul(xy, b), xy * b) and _bits(sk.vdiv(xy, b), xy / b)


LOOP = '''
from shaderkit.lang import *

class P(Uniforms):
    steps: int = 24
    rate: float = 0.07

tex = Texture2D(filter="linear", wrap="repeat")

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

def scaled(a: vec2, b: vec2) -> vec2:
    return a * b

@fragment
def fs(p: P, v: V) -> vec4:
    cur = v.uv
    depth = 0.0
    lod = v.uv.x * 4.0
    for i in range(p.steps):
        h = sample_lod(tex, cur, lod).r
        if depth >= h:
            break
        if h > 0.7:
            cur = cur + vec2(sample_lod(tex, cur * 2.0, lod).g * 0.01, 0.0)
        cur = cur - vec2(p.rate * 0.1, p.rate * 0.05)
        depth += p.rate
    wiggle = 0.0
    for j in range(p.steps):
        g = dpdx(cur.x) * 100.0 + sample_lod(tex, cur, 0.0).r
        if wiggle > g:
            break
        wiggle += 0.1
    return vec4(scaled(cur, vec2(texture_size(tex, 0))) * 0.01, depth, wiggle)
'''


def _fs_body(text: str) -> str:
    m = re.search(r"^def fs_body\(.*?(?=^def |\Z)", text, re.S | re.M)
    assert m
    return m.group(0)


def test_reads_in_a_compacted_loop_take_its_mask_and_give_the_same_bits(monkeypatch: pytest.MonkeyPatch) -> None:
    program = compile_source(LOOP, "loop.py", None)
    emitted = emit_numpy(program)
    text = emitted.text
    body = _fs_body(text)
    first, second = body.index("for i in"), body.index("for j in")
    # the derivative-free loop reads under its masks (the loop's, and the `if`'s inside it) ...
    assert re.search(r'sk\.sample_lod\(tex, cur, lod, swizzle="r", mask=_loop\d+\)', body[first:second])
    assert re.search(r"swizzle=\"g\", mask=_then\d+\)", body[first:second])
    # ... the loop taking a derivative reads every lane (its neighbours are seen)
    assert "mask=" not in body[second:]
    # a helper's vector parameters go through the column form
    assert "sk.vmul(a, b)" in text
    mod = load_module(emitted, "masked")
    h, w = 64, 96  # 6144 lanes: past LoopLanes.MIN_LANES and sk._COLUMNS_MIN
    y, x = np.mgrid[0:h, 0:w]
    uv = np.stack([(x + 0.5) / w, (y + 0.5) / h], -1).astype(F32)
    textures = {"tex": value_noise(40, 56, seed=3, channels=4)}
    calls: list[int] = []
    orig = sk._masked_groups

    def counting(groups: list, m: np.ndarray) -> list:
        calls.append(int(m.sum()))
        return orig(groups, m)

    monkeypatch.setattr(sk, "_masked_groups", counting)
    got = run_numpy(mod, "fs", inputs={"uv": uv}, textures=textures, grid=(h, w))["color"]
    assert calls  # some reads took the active lanes only
    monkeypatch.setattr(sk, "_MASKED_SHARE", 0.0)  # never select: every read reads every lane
    calls.clear()
    want = run_numpy(mod, "fs", inputs={"uv": uv}, textures=textures, grid=(h, w))["color"]
    assert not calls
    assert _bits(np.asarray(got), np.asarray(want))


def test_the_pom_kernel_reads_its_march_under_the_loop_mask() -> None:
    text = shaderkit.load(ROOT / "library" / "parallax.py", {"METHOD": 2, "LAYERS": 32}).numpy_source()
    assert 'sk.sample_lod(height_map, cur, lod, swizzle="r", mask=_loop1)' in text
    assert "t = sk.vmul(uv, size)" in text  # mip_level's uv * size, size lane-uniform at the call


@pytest.mark.parametrize(
    ("trailing", "dtype"),
    [((), F32), ((2,), F32), ((3,), F32), ((4,), F32), ((3, 3), F32), ((2,), np.int32), ((3,), np.bool_)],
)
def test_lane_gathers_and_scatters_move_whole_lanes(trailing: tuple[int, ...], dtype: type) -> None:
    rng = np.random.default_rng(len(trailing))
    a = (rng.standard_normal((N,) + trailing) * 3).astype(dtype)
    idx = np.flatnonzero(rng.random(N) < 0.4)
    assert _bits(sk._take_lanes(a, idx), a[idx])
    assert _bits(sk._gather(a, idx, N), a[idx])
    if trailing:  # one item per lane: a 1-D view of the same bytes
        items = sk._lane_items(a)
        assert items is not None and items.shape == (N,) and np.shares_memory(items, a)
        strided = np.concatenate([a, a], axis=-1)[..., : trailing[-1]]
        assert sk._lane_items(strided) is None and _bits(sk._take_lanes(strided, idx), strided[idx])
    v = (rng.standard_normal((idx.size,) + trailing) * 3).astype(dtype)
    want, got, got2 = a.copy(), a.copy(), a.copy()
    want[idx] = v
    sk._put_lanes(got, idx, v)
    sk._scatter(got2, idx, v)
    assert _bits(got, want) and _bits(got2, want)
    uniform = np.ones((1,) + trailing, dtype)  # a lane-uniform value broadcasts as before
    want[idx] = uniform
    sk._put_lanes(got, idx, uniform)
    assert _bits(got, want)
