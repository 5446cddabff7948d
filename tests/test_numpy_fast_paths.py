"""The NumPy backend's fast paths give exactly what the plain code gives.

Each speed-up of the generated code and its runtime (issue 3) is checked bit for bit against
the straightforward computation it replaces: column-by-column broadcasting arithmetic
(`sk.vadd` ...), the per-invocation LOD plan of `sample_lod` (lanes grouped by level pair,
cached by LOD array), plane-by-plane multi-channel texture reads, splat constant vectors
emitted as scalars, and a `return` leaving a loop that `LoopLanes` compacts.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest

from shaderkit.runtime import npshader as sk

F32 = np.float32
N = 5000  # more than `sk._COLUMNS_MIN` and `sk.LoopLanes.MIN_LANES`


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


@pytest.mark.parametrize(("sa", "sb"), [
    ((N, 3), (1, 3)), ((1, 3), (N, 3)), ((N, 1), (1, 3)), ((1, 4), (N, 1)), ((N, 1), (N, 2)),
    ((N, 3), (N, 1)), ((N, 3), (N, 3)), ((1, 3), (1, 3)), ((7, 3), (1, 3)), ((N,), (N,)),
])  # fmt: skip
def test_column_arithmetic_is_the_plain_operator(sa: tuple[int, ...], sb: tuple[int, ...]) -> None:
    rng = np.random.default_rng(3)
    a = (rng.standard_normal(sa) * 4).astype(F32)
    b = (rng.standard_normal(sb) * 4).astype(F32)
    b.flat[::5] = 0.0  # division by zero: inf and nan as NumPy makes them
    with np.errstate(all="ignore"):
        for fast, plain in ((sk.vadd, np.add), (sk.vsub, np.subtract), (sk.vmul, np.multiply),
                            (sk.vdiv, np.true_divide)):
            assert _same(fast(a, b), plain(a, b)), fast.__name__


def _texture(c: int, filt: str, wrap: str, hw: tuple[int, int] = (37, 64)) -> sk.Texture:
    rng = np.random.default_rng(c)
    return sk.Texture(rng.random(hw + (c,), dtype=F32), filt, wrap)


def _trilinear_by_hand(tex: sk.Texture, uv: np.ndarray, lod: np.ndarray, chans: tuple[int, ...]) -> np.ndarray:
    """Every lane on its own: s0 * (1 - f) + s1 * f at its clamped LOD (or s0)."""
    data, q = tex._data, tex._data.level_count() - 1
    out = np.empty((uv.shape[0], len(chans)), F32)
    for i in range(uv.shape[0]):
        k0a, k1a, fa = sk._mip_weights(lod[i : i + 1], q, tex.filter)
        k0, k1, f = int(k0a[0]), int(k1a[0]), fa[0]
        s = sk._filter_level(data, k0, uv[i : i + 1, 0], uv[i : i + 1, 1], tex.filter, tex.wrap, chans)
        if k1 != k0:
            s = s * (F32(1.0) - f) + sk._filter_level(data, k1, uv[i : i + 1, 0], uv[i : i + 1, 1], tex.filter,
                                                       tex.wrap, chans) * f
        out[i] = s.reshape(-1)
    return out


@pytest.mark.parametrize("filt", ["linear", "nearest"])
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_per_lane_lod_groups_are_each_lanes_own_trilinear_read(filt: str, channels: int) -> None:
    rng = np.random.default_rng(7)
    tex = _texture(channels, filt, "repeat")
    n = 300
    uv = (rng.random((n, 2), dtype=F32) * 3 - 1).astype(F32)
    lod = (rng.random(n, dtype=F32) * 9 - 2).astype(F32)
    lod[::13] = np.floor(lod[::13])  # whole LODs read one level
    lod[5], lod[6], lod[7] = np.nan, np.inf, -np.inf
    chans = tuple(range(min(channels, 3)))
    want = _trilinear_by_hand(tex, uv, lod, chans)
    sw = "rgb"[: len(chans)] if len(chans) > 1 else "r"
    with sk.invocation(None):
        got = sk.sample_lod(tex, uv, lod, swizzle=sw)
        again = sk.sample_lod(tex, uv, lod, swizzle=sw)  # the cached plan
    got = got.reshape(n, -1)
    assert np.array_equal(got, want) and np.array_equal(again.reshape(n, -1), want)
    assert np.array_equal(sk.sample_lod(tex, uv, lod, swizzle=sw).reshape(n, -1), want)  # no invocation: no cache


def test_the_lod_plan_is_cached_per_array_and_forgotten_with_it() -> None:
    tex = _texture(1, "linear", "repeat")
    uv = np.full((N, 2), 0.3, F32)
    with sk.invocation(None):
        cache = sk._PLANS.get()
        lod = np.linspace(0.0, 4.0, N, dtype=F32)
        sk.sample_lod(tex, uv, lod, swizzle="r")
        sk.sample_lod(tex, uv + F32(0.1), lod, swizzle="r")
        assert len(cache) == 1
        other = lod.copy()  # equal values, another array: its own plan
        sk.sample_lod(tex, uv, other, swizzle="r")
        assert len(cache) == 2
        del lod, other
        gc.collect()
        assert len(cache) == 0
    assert sk._PLANS.get() is None


@pytest.mark.parametrize("swizzle", [None, "rgb", "bgr", "abgr", "ga", "rrgg", "r", "a"])
@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_reading_plane_by_plane_picks_the_swizzled_channels(swizzle: str | None, channels: int) -> None:
    rng = np.random.default_rng(11)
    img = rng.random((16, 24, channels), dtype=F32)
    padded = np.concatenate([img, np.zeros((16, 24, 4 - channels), F32)], axis=2)
    padded[..., 3] = img[..., 3] if channels == 4 else 1.0  # missing channels read as 0, alpha 1
    uv = rng.random((N, 2), dtype=F32)
    want_chans = [("rgba".index(c)) for c in (swizzle or "rgba")]
    for filt, wrap in (("linear", "clamp"), ("nearest", "mirror")):
        tex = sk.Texture(img, filt, wrap)
        full = sk.Texture(padded, filt, wrap)
        got = sk.sample_lod(tex, uv, F32(0.0), swizzle)
        ref = sk.sample_lod(full, uv, F32(0.0), None)[:, want_chans]
        assert np.array_equal(got.reshape(N, -1), ref), (filt, wrap)
        coords = rng.integers(-2, 30, (N, 2)).astype(np.int32)
        got = sk.texel_fetch(tex, coords, np.int32(0), swizzle)
        ref = sk.texel_fetch(full, coords, np.int32(0), None)[:, want_chans]
        assert np.array_equal(got.reshape(N, -1), ref)


SRC = '''class P(Uniforms):
    e: float = 0.75

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V, p: P) -> vec4:
{body}
'''


def _run(body: str, uv: np.ndarray) -> tuple[str, np.ndarray]:
    from shaderkit.api import load_source

    effect = load_source(SRC.format(body=body), "fast_paths.py")
    text = effect.numpy_source()
    return text, effect.run("fs", inputs={"uv": uv})["color"]


def test_splat_constants_become_scalars_only_next_to_a_vector() -> None:
    uv = np.random.default_rng(2).random((4, 8, 2), dtype=F32)
    text, out = _run("    c = pow(vec3(v.uv, 0.5), vec3(2.2)) + max(vec3(v.uv.x), vec3(0.25))\n"
                     "    k = pow(vec3(2.0), vec3(p.e)) * vec3(3.0)\n"
                     "    return vec4(c + k, 1.0)\n", uv)
    assert "np.power(sk.vec3(v.uv, 0.5), 2.2)" in text
    assert "np.maximum(sk.vec3(v.uv[..., 0]), 0.25)" in text
    assert "np.power(2.0, sk.vec3(p.e)) * 3.0" in text  # still a (1, 3) vector: vec3(p.e) carries the shape
    x, y = uv[..., 0], uv[..., 1]
    c = np.stack([x, y, np.full_like(x, 0.5)], -1) ** F32(2.2) + np.maximum(x, F32(0.25))[..., None]
    k = np.power(F32(2.0), F32(0.75)) * F32(3.0)
    assert out.shape == (4, 8, 4)
    assert np.array_equal(out[..., :3], c + k)


@pytest.mark.parametrize("direct", [True, False])
def test_a_return_leaves_a_compacted_divergent_loop(direct: bool) -> None:
    """The regression test's loops on enough lanes for `LoopLanes` to compact them (most lanes
    never enter the loop: it compacts before its first body)."""
    h, w = 64, 128
    u = (np.arange(w, dtype=F32) + F32(0.5)) / F32(w)
    uv = np.stack(np.broadcast_arrays(u[None, :], np.full((h, 1), 0.5, F32)), -1).astype(F32)
    ret = "        return vec4(float(n))\n" if direct else "        if i >= 1:\n            return vec4(float(n))\n"
    body = "    n = 0\n    for i in range(int(v.uv.x * 16.0) - 11):\n        n += 1\n" + ret + "    return vec4(-1.0)\n"
    text, out = _run(body, uv)
    assert "compact(" in text
    trips = (u * F32(16.0)).astype(np.int32) - 11
    first = 0 if direct else 1
    want = np.where(first < trips, F32(first + 1), F32(-1.0))
    assert np.array_equal(out[..., 0], np.broadcast_to(want, (h, w)))


def test_compacting_a_loop_that_writes_nothing_outside_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """`(_loop1,), (v,) = _lanes1.compact(_loop1, (), (v,))`: the mask alone is a 1-tuple
    (it was `(_loop1), ...`, which bound the tuple to the mask; found by the random programs
    of test_numpy_backend.py with compaction at every chance)."""
    monkeypatch.setattr(sk.LoopLanes, "MIN_LANES", 1)
    uv = np.random.default_rng(5).random((8, 8, 2), dtype=F32)
    body = ("    for i in range(3):\n"
            "        if v.uv.x > 0.25:\n"
            "            break\n"
            "        if v.uv.y > 0.5:\n"
            "            continue\n"
            "    return vec4(v.uv, 0.0, 1.0)\n")
    text, out = _run(body, uv)
    assert "(_loop1,), (v,) = _lanes1.compact(_loop1, (), (v,))" in text
    assert np.array_equal(out[..., :2], uv)
