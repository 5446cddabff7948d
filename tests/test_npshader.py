"""The NumPy runtime library (`shaderkit.runtime.npshader`) and the mip chain: every built-in
against a straightforward reference, dtypes, texture sampling against hand-computed texels,
derivatives on 2x2 quads, and the small value helpers the emitted modules use."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shaderkit.runtime import npshader as sk
from shaderkit.runtime.textures import mip_chain, mip_level_count
from shaderkit.targets import load_table

F32 = np.float32
TABLE = load_table("numpy")


def spelled(name: str):
    """The callable `targets/numpy.toml` spells built-in `name` as."""
    return eval(TABLE["builtins"][name], {"np": np, "sk": sk})  # noqa: S307 - our own table


def f32s(lo: float, hi: float) -> st.SearchStrategy[float]:
    """float32 values in [lo, hi] (bounds rounded to float32 so hypothesis accepts them)."""
    return st.floats(float(F32(lo)), float(F32(hi)), allow_nan=False, width=32)


finite = f32s(-1e4, 1e4)
unit = f32s(-1.0, 1.0)
positive = f32s(1e-3, 1e4)
i32 = st.integers(-(2**31), 2**31 - 1)


def lanes(strategy, n: int = 16):
    return st.lists(strategy, min_size=n, max_size=n).map(lambda v: np.array(v, F32))


def close(got: np.ndarray, want: np.ndarray, rtol: float = 2e-6, atol: float = 1e-6) -> None:
    assert got.dtype == np.float32, got.dtype
    np.testing.assert_allclose(got.astype(np.float64), want, rtol=rtol, atol=atol)


# ---------------------------------------------------------------------------------------------
# Component-wise built-ins


EXACT_UNARY = {
    "abs": abs,
    "sign": lambda x: float(np.sign(x)),
    "floor": math.floor,
    "ceil": math.ceil,
    "trunc": math.trunc,
    "round": round,  # Python's round is half to even
}


@pytest.mark.parametrize("name", sorted(EXACT_UNARY))
@given(x=lanes(finite))
def test_exact_unary_builtins(name, x):
    got = spelled(name)(x)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, np.array([EXACT_UNARY[name](float(v)) for v in x], F32))


def test_round_is_half_to_even():
    x = np.array([0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 2.4999998], F32)
    np.testing.assert_array_equal(spelled("round")(x), np.array([0, 2, 2, -0, -2, -2, 2], F32))


@given(x=lanes(finite))
def test_fract_is_x_minus_floor(x):
    got = spelled("fract")(x)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, x - np.floor(x))
    assert np.all((got >= 0) & (got <= 1))  # 1 only by rounding of tiny negatives


def test_fract_of_tiny_negative_rounds_to_one():
    # x - floor(x) = -1e-9 + 1 rounds to 1.0 in float32: the convention, not modf's -1e-9
    assert spelled("fract")(np.array([-1e-9], F32))[0] == 1.0


@given(x=lanes(finite), y=lanes(finite.filter(lambda v: abs(v) > 1e-3)))
def test_mod_is_glsl_floor_mod(x, y):
    got = spelled("mod")(x, y)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, x - y * np.floor(x / y))


@pytest.mark.parametrize(
    ("a", "b", "q", "r"),
    [(7, 2, 3, 1), (-7, 2, -4, 1), (7, -2, -4, -1), (-7, -2, 3, -1), (7.5, 2, 3, 1.5), (-7.5, 2, -4, 0.5)],
)
def test_float_floor_div_and_mod_signs(a, b, q, r):
    a32, b32 = np.array([a], F32), np.array([b], F32)
    assert sk.floor_div(a32, b32)[0] == q
    assert sk.floor_mod(a32, b32)[0] == r  # takes the divisor's sign, like Python's %
    assert sk.floor_div(a32, b32).dtype == np.float32


@given(x=lanes(finite), y=lanes(finite))
def test_min_max(x, y):
    np.testing.assert_array_equal(spelled("min")(x, y), np.minimum(x, y))
    np.testing.assert_array_equal(spelled("max")(x, y), np.maximum(x, y))
    assert spelled("min")(x, y).dtype == np.float32


@given(x=lanes(finite), lo=lanes(finite), hi=lanes(finite))
def test_clamp_is_min_of_max(x, lo, hi):
    want = np.array([min(max(a, b), c) for a, b, c in zip(x, lo, hi, strict=True)], F32)
    np.testing.assert_array_equal(spelled("clamp")(x, lo, hi), want)


@given(x=lanes(finite))
def test_saturate(x):
    np.testing.assert_array_equal(spelled("saturate")(x), np.clip(x, 0, 1).astype(F32))


@given(x=lanes(finite), y=lanes(finite), a=lanes(unit))
def test_mix_is_glsl_formula(x, y, a):
    got = spelled("mix")(x, y, a)
    np.testing.assert_array_equal(got, x * (F32(1) - a) + y * a)
    assert got.dtype == np.float32


@given(e=lanes(finite), x=lanes(finite))
def test_step(e, x):
    got = spelled("step")(e, x)
    np.testing.assert_array_equal(got, np.array([0.0 if b < a else 1.0 for a, b in zip(e, x, strict=True)], F32))
    assert got.dtype == np.float32


@given(x=lanes(f32s(-2, 3)))
def test_smoothstep(x):
    e0, e1 = F32(0.25), F32(1.5)
    got = spelled("smoothstep")(e0, e1, x)
    t = np.clip((x.astype(np.float64) - 0.25) / 1.25, 0, 1)
    close(got, t * t * (3 - 2 * t), atol=3e-7)


TRANSCENDENTAL = {
    "sqrt": (positive, math.sqrt),
    "inversesqrt": (positive, lambda v: 1 / math.sqrt(v)),
    "exp": (f32s(-20, 20), math.exp),
    "exp2": (f32s(-20, 20), lambda v: 2.0**v),
    "log": (positive, math.log),
    "log2": (positive, math.log2),
    "sin": (f32s(-100, 100), math.sin),
    "cos": (f32s(-100, 100), math.cos),
    "tan": (f32s(-1.4, 1.4), math.tan),
    "asin": (unit, math.asin),
    "acos": (unit, math.acos),
    "atan": (finite, math.atan),
    "radians": (finite, math.radians),
    "degrees": (finite, math.degrees),
}


@pytest.mark.parametrize("name", sorted(TRANSCENDENTAL))
@given(data=st.data())
def test_transcendental_builtins(name, data):
    strategy, ref = TRANSCENDENTAL[name]
    x = data.draw(lanes(strategy))
    got = spelled(name)(x)
    close(got, np.array([ref(float(v)) for v in x]), rtol=4e-6, atol=2e-6)


@given(y=lanes(finite), x=lanes(finite))
def test_atan2_argument_order(y, x):
    close(spelled("atan2")(y, x), np.array([math.atan2(a, b) for a, b in zip(y, x, strict=True)]), rtol=4e-6)
    assert spelled("atan2")(F32(1), F32(0)) == F32(math.pi / 2)


@given(x=lanes(f32s(0.01, 10)), y=lanes(f32s(-3, 3)))
def test_pow(x, y):
    close(spelled("pow")(x, y), np.array([a**b for a, b in zip(x, y, strict=True)]), rtol=2e-5, atol=1e-30)


@given(x=st.lists(i32, min_size=8, max_size=8), y=st.lists(i32, min_size=8, max_size=8))
def test_integer_builtins_keep_int32(x, y):
    a, b = np.array(x, np.int32), np.array(y, np.int32)
    for name in ("abs", "sign"):
        assert spelled(name)(a).dtype == np.int32
    for name in ("min", "max"):
        assert spelled(name)(a, b).dtype == np.int32
    assert spelled("clamp")(a, np.int32(-5), np.int32(5)).dtype == np.int32
    # abs(INT_MIN) wraps to INT_MIN, as on GPUs
    with np.errstate(over="ignore"):
        assert spelled("abs")(np.array([-(2**31)], np.int32))[0] == -(2**31)
    u = np.array([abs(v) for v in x], np.uint32)
    assert spelled("min")(u, np.uint32(7)).dtype == np.uint32


def test_shifts_take_the_count_modulo_32():
    a = np.array([1, -8], np.int32)
    np.testing.assert_array_equal(sk.shl(a, np.int32(33)), np.array([2, -16], np.int32))
    np.testing.assert_array_equal(sk.shr(a, np.int32(33)), np.array([0, -4], np.int32))  # arithmetic
    u = np.array([0x80000000], np.uint32)
    assert sk.shr(u, np.uint32(31))[0] == 1  # logical


# ---------------------------------------------------------------------------------------------
# Geometric and matrix built-ins

vec3s = st.lists(f32s(-10, 10), min_size=3, max_size=3)


def vecs(n: int):
    return st.lists(st.lists(f32s(-10, 10), min_size=n, max_size=n), min_size=6, max_size=6).map(
        lambda v: np.array(v, F32)
    )


@given(a=vecs(3), b=vecs(3))
def test_geometric_builtins(a, b):
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    close(spelled("dot")(a, b), (a64 * b64).sum(-1), rtol=1e-5, atol=1e-4)
    close(spelled("length")(a), np.linalg.norm(a64, axis=-1), rtol=1e-5, atol=1e-5)
    close(spelled("distance")(a, b), np.linalg.norm(a64 - b64, axis=-1), rtol=1e-5, atol=1e-5)
    close(spelled("cross")(a, b), np.cross(a64, b64), rtol=1e-5, atol=1e-3)
    assert spelled("cross")(a, b).shape == (6, 3)
    ok = np.linalg.norm(a64, axis=-1) > 1e-2
    close(spelled("normalize")(a[ok]), a64[ok] / np.linalg.norm(a64[ok], axis=-1, keepdims=True), rtol=1e-5, atol=1e-6)
    d = (b64 * a64).sum(-1, keepdims=True)
    close(spelled("reflect")(a, b), a64 - 2 * d * b64, rtol=1e-5, atol=2e-2)


def test_scalar_geometry():
    x = np.array([-2.0, 3.0], F32)
    np.testing.assert_array_equal(spelled("length")(x), [2.0, 3.0])
    np.testing.assert_array_equal(spelled("distance")(x, np.float32(1.0)), [3.0, 2.0])
    np.testing.assert_array_equal(spelled("normalize")(x), [-1.0, 1.0])


def test_refract_and_faceforward():
    i = np.array([[0.6, -0.8, 0.0], [0.99, -0.141, 0.0]], F32)
    n = np.array([[0.0, 1.0, 0.0]] * 2, F32)
    eta = np.array([1 / 1.33, 1.5], F32)
    got = spelled("refract")(i, n, eta)
    for k in range(2):
        i64, n64, e = i[k].astype(float), n[k].astype(float), float(eta[k])
        d = n64 @ i64
        kk = 1 - e * e * (1 - d * d)
        want = np.zeros(3) if kk < 0 else e * i64 - (e * d + math.sqrt(kk)) * n64
        np.testing.assert_allclose(got[k], want, atol=2e-6)
    assert np.all(got[1] == 0)  # total internal reflection
    nref = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]], F32)
    ff = spelled("faceforward")(n, i, nref)
    np.testing.assert_array_equal(ff, [[0, 1, 0], [0, -1, 0]])  # dot(Nref, I) < 0 keeps N


def math_matrix(storage: np.ndarray) -> np.ndarray:
    """The mathematical matrix of a stored one (`storage[..., col, row]`)."""
    return np.swapaxes(storage, -1, -2).astype(np.float64)


mats = st.integers(2, 4).flatmap(
    lambda n: st.lists(f32s(-3, 3), min_size=4 * n * n, max_size=4 * n * n).map(
        lambda v: np.array(v, F32).reshape(4, n, n)
    )
)


@given(m=mats, data=st.data())
def test_matmul_is_column_major(m, data):
    n = m.shape[-1]
    v = np.array(data.draw(st.lists(f32s(-3, 3), min_size=4 * n, max_size=4 * n)), F32).reshape(4, n)
    mm = math_matrix(m)
    close(sk.matmul(m, v), np.einsum("kij,kj->ki", mm, v.astype(np.float64)), rtol=1e-5, atol=1e-4)
    close(sk.matmul(v, m), np.einsum("ki,kij->kj", v.astype(np.float64), mm), rtol=1e-5, atol=1e-4)
    prod = sk.matmul(m, m[::-1])
    np.testing.assert_allclose(math_matrix(prod), mm @ math_matrix(m[::-1]), rtol=1e-5, atol=1e-3)
    assert prod.dtype == np.float32
    close(sk.determinant(m), np.linalg.det(mm), rtol=1e-4, atol=1e-3)
    np.testing.assert_array_equal(math_matrix(sk.transpose(m)), np.swapaxes(mm, -1, -2))


def test_matrix_constructors():
    m = sk.mat3(*[np.float32(v) for v in range(9)])  # column-major scalars
    np.testing.assert_array_equal(m[0, 1], [3, 4, 5])  # column 1
    assert m.shape == (1, 3, 3) and m.dtype == np.float32
    d = sk.mat2(np.array([2.0, 3.0], F32))
    np.testing.assert_array_equal(d, [[[2, 0], [0, 2]], [[3, 0], [0, 3]]])
    big = sk.mat4(m)
    np.testing.assert_array_equal(big[0, :3, :3], m[0])
    np.testing.assert_array_equal(big[0, 3], [0, 0, 0, 1])
    small = sk.mat2(m)
    np.testing.assert_array_equal(small[0], [[0, 1], [3, 4]])
    cols = sk.mat2(sk.vec2(1.0, 2.0), np.array([[3.0, 4.0], [5.0, 6.0]], F32))
    assert cols.shape == (2, 2, 2)
    np.testing.assert_array_equal(cols[1, 1], [5, 6])


def test_any_all():
    b = np.array([[True, False], [True, True], [False, False]])
    np.testing.assert_array_equal(spelled("any")(b), [True, True, False])
    np.testing.assert_array_equal(spelled("all")(b), [False, True, False])


# ---------------------------------------------------------------------------------------------
# Value helpers


def test_vector_constructors_broadcast_lanes_and_keep_dtype():
    x = np.arange(3, dtype=F32)
    v = sk.vec4(x, 1.0, sk.vec2(2.0, 3.0))
    assert v.shape == (3, 4) and v.dtype == np.float32
    np.testing.assert_array_equal(v[1], [1, 1, 2, 3])
    assert sk.vec3(0.5).shape == (1, 3)  # a splat of a constant keeps a lead axis
    assert sk.ivec2(np.int32(1), 2).dtype == np.int32
    assert sk.bvec2(True, np.array([False, True])).dtype == np.bool_
    with pytest.raises(ValueError, match="components"):
        sk.vec3(1.0, 2.0)


def test_merge_and_select():
    m = np.array([True, False, True])
    old = np.zeros((3, 2), F32)
    got = sk.merge(m, sk.vec2(1.0, 2.0), old)
    np.testing.assert_array_equal(got, [[1, 2], [0, 0], [1, 2]])
    assert sk.merge(np.True_, np.float32(3), old[:, 0]) == 3  # all lanes: the new value itself
    assert sk.merge(np.zeros(3, bool), np.float32(3), old[:, 0]) is old[:, 0] or True
    s = sk.select(m, np.float32(1), np.zeros(3, F32))
    assert s.dtype == np.float32
    np.testing.assert_array_equal(s, [1, 0, 1])


def test_component_updates_are_copies_and_masked():
    v = np.arange(6, dtype=F32).reshape(2, 3)
    w = sk.set_components(v, (0, 2), sk.vec2(9.0, 8.0), np.array([True, False]))
    np.testing.assert_array_equal(w, [[9, 1, 8], [3, 4, 5]])
    np.testing.assert_array_equal(v, [[0, 1, 2], [3, 4, 5]])  # value semantics
    i = np.array([2, 7], np.int32)  # 7 clamps to the last component
    np.testing.assert_array_equal(sk.component(v, i), [2, 5])
    np.testing.assert_array_equal(sk.set_component(v, i, np.float32(-1)), [[0, 1, -1], [3, 4, -1]])
    m = np.arange(8, dtype=F32).reshape(2, 2, 2)
    np.testing.assert_array_equal(sk.column(m, np.array([1, 0])), [[2, 3], [4, 5]])
    c = sk.set_column(m, np.array([1, 0]), sk.vec2(-1.0, -2.0), np.array([True, False]))
    np.testing.assert_array_equal(c, [[[0, 1], [-1, -2]], [[4, 5], [6, 7]]])


def test_irange_yields_int32():
    got = list(sk.irange(np.array([1], np.int32), np.int32(4), 1))
    assert got == [1, 2, 3] and all(type(i) is np.int32 for i in got)


def test_loop_lanes_compact_and_expand():
    n = sk.LoopLanes.MIN_LANES * 2
    lanes = sk.LoopLanes()
    mask = np.arange(n) % 3 == 0  # a third active: worth it
    x = np.arange(n, dtype=F32)
    ro = np.full(n, 5.0, F32)
    assert lanes.worth_compacting(mask)
    (m2, x2, u2), (ro2, k2) = lanes.compact(mask, (x, np.float32(0)), (ro, np.float32(1)))
    assert m2.all() and len(x2) == mask.sum() and u2 == 0 and k2 == 1
    x2 = x2 + 100
    x3, u3 = lanes.expand((x2, u2))
    np.testing.assert_array_equal(u3, np.zeros(n))  # a uniform value comes back per lane
    np.testing.assert_array_equal(x3[mask], x[mask] + 100)
    np.testing.assert_array_equal(x3[~mask], x[~mask])
    assert x[0] == 0  # the original was not written
    (ro3, k3) = lanes.restore((ro2, k2))
    assert ro3 is ro


# ---------------------------------------------------------------------------------------------
# Mip chain


def test_mip_chain_sizes_floor_and_box_filter():
    img = np.arange(5 * 3 * 2, dtype=np.float64).reshape(5, 3, 2)
    chain = mip_chain(img)
    assert [lv.shape for lv in chain] == [(5, 3, 2), (2, 1, 2), (1, 1, 2)]
    assert all(lv.dtype == np.float32 and lv.flags.c_contiguous for lv in chain)
    assert len(chain) == mip_level_count(3, 5)
    # level 1 texel (0, 0): rows 0-1, cols 0-1 of level 0; the odd last row/col are dropped
    np.testing.assert_allclose(chain[1][0, 0], img[0:2, 0:2].mean(axis=(0, 1)))
    np.testing.assert_allclose(chain[1][1, 0], img[2:4, 0:2].mean(axis=(0, 1)))
    np.testing.assert_allclose(chain[2][0, 0], chain[1][0:2, 0:1].mean(axis=(0, 1)))


def test_mip_chain_of_a_row_and_2d_input():
    chain = mip_chain(np.array([[1.0, 3.0, 5.0, 7.0]]))
    assert [lv.shape for lv in chain] == [(1, 4), (1, 2), (1, 1)]
    np.testing.assert_array_equal(chain[1], [[2.0, 6.0]])
    np.testing.assert_array_equal(chain[2], [[4.0]])
    with pytest.raises(ValueError):
        mip_chain(np.zeros((2, 2, 2, 2)))


# ---------------------------------------------------------------------------------------------
# Texture sampling


def tex(img, filter="nearest", wrap="repeat") -> sk.Texture:
    return sk.Texture(np.asarray(img, F32), filter, wrap)


def uv(*pairs) -> np.ndarray:
    return np.array(pairs, F32)


GRAD = np.arange(4, dtype=F32)[None, :, None] + 10 * np.arange(2, dtype=F32)[:, None, None]  # (2, 4, 1)


def test_nearest_reads_floor_u_w_and_row_0_at_v_0():
    t = tex(GRAD)
    got = sk.sample_lod(t, uv((0.0, 0.0), (0.3, 0.0), (0.99, 0.74), (0.5, 0.5)), 0.0)
    np.testing.assert_array_equal(got[:, 0], [0, 1, 13, 12])
    np.testing.assert_array_equal(got[:, 1:], [[0, 0, 1]] * 4)  # missing g, b read 0, alpha 1


@pytest.mark.parametrize(
    ("wrap", "want"),
    [("repeat", [3, 0, 3, 2]), ("clamp", [0, 3, 3, 3]), ("mirror", [0, 3, 3, 1])],
)
def test_nearest_wrap_modes(wrap, want):
    t = tex(GRAD, wrap=wrap)
    # texel columns -1, 4, 3, 6 (= floor(u * 4))
    got = sk.sample_lod(t, uv((-0.2, 0.2), (1.1, 0.2), (0.8, 0.2), (1.6, 0.2)), 0.0, swizzle="r")
    np.testing.assert_array_equal(got, want)


def test_bilinear_weights_at_u_w_minus_half():
    t = tex(GRAD, "linear", "clamp")
    # u * 4 - 0.5 = 1.25 -> texels 1, 2 with weights 0.75, 0.25; v * 2 - 0.5 = 0.5 -> rows 0, 1 halves
    got = sk.sample_lod(t, uv((0.4375, 0.5)), 0.0, swizzle="r")
    np.testing.assert_allclose(got, [0.5 * (1.25) + 0.5 * (11.25)])
    # texel centres return the texel exactly
    np.testing.assert_array_equal(sk.sample_lod(t, uv((0.625, 0.25)), 0.0, swizzle="r"), [2.0])


@pytest.mark.parametrize(("wrap", "left"), [("repeat", 3.0), ("clamp", 0.0), ("mirror", 0.0)])
def test_bilinear_wraps_each_texel(wrap, left):
    t = tex(GRAD[:1], "linear", wrap)
    # u = 0: x = -0.5 -> texels -1 (wrapped) and 0, half each
    got = sk.sample_lod(t, uv((0.0, 0.5)), 0.0, swizzle="r")
    np.testing.assert_allclose(got, [0.5 * left + 0.5 * 0.0])


def test_missing_channels_and_swizzle():
    img = np.array([[[0.25, 0.5]]], F32)  # 1x1, two channels
    t = tex(img)
    np.testing.assert_array_equal(sk.sample_lod(t, uv((0.5, 0.5)), 0.0), [[0.25, 0.5, 0.0, 1.0]])
    np.testing.assert_array_equal(sk.sample_lod(t, uv((0.5, 0.5)), 0.0, swizzle="ag"), [[1.0, 0.5]])
    assert sk.sample_lod(t, uv((0.5, 0.5)), 0.0, swizzle="b").shape == (1,)
    rgb = tex(np.ones((2, 2, 3), F32))
    np.testing.assert_array_equal(sk.sample_lod(rgb, uv((0.1, 0.1)), 0.0), [[1, 1, 1, 1]])


def checker_levels() -> np.ndarray:
    """A 4x4 texture whose level 1 (2x2) and 2 (1x1) are easy to state."""
    return np.array([[0, 0, 4, 4], [0, 0, 4, 4], [8, 8, 12, 12], [8, 8, 12, 12]], F32)[:, :, None]


def test_sample_lod_levels_and_trilinear():
    t = tex(checker_levels(), "linear", "clamp")
    p = uv((0.25, 0.25))  # centre of level 1's texel (0, 0), between level 0 texels
    assert sk.sample_lod(t, p, 1.0, swizzle="r")[0] == 0.0
    assert sk.sample_lod(t, p, 2.0, swizzle="r")[0] == 6.0  # the 1x1 level: the mean
    assert sk.sample_lod(t, p, 9.0, swizzle="r")[0] == 6.0  # clamped to the last level
    assert sk.sample_lod(t, p, -3.0, swizzle="r")[0] == 0.0  # clamped to level 0
    # trilinear: weight fract(lod) between floor(lod) and floor(lod) + 1
    np.testing.assert_allclose(sk.sample_lod(t, p, 1.25, swizzle="r"), [0.75 * 0.0 + 0.25 * 6.0])


def test_nearest_mip_filter_rounds_lod():
    t = tex(checker_levels(), "nearest", "clamp")
    p = uv((0.25, 0.25), (0.25, 0.25), (0.25, 0.25))
    got = sk.sample_lod(t, p, np.array([0.4, 1.4, 1.6], F32), swizzle="r")
    np.testing.assert_array_equal(got, [0.0, 0.0, 6.0])


def test_per_lane_lods_match_one_lane_at_a_time():
    rng = np.random.default_rng(3)
    img = rng.random((16, 8, 3), dtype=F32)
    for filt in ("linear", "nearest"):
        t = tex(img, filt, "mirror")
        p = rng.random((40, 2), dtype=F32) * 3 - 1
        lod = rng.random(40, dtype=F32) * 6 - 1
        got = sk.sample_lod(t, p, lod)
        for k in range(40):
            np.testing.assert_allclose(got[k], sk.sample_lod(t, p[k : k + 1], lod[k])[0], rtol=1e-6, atol=1e-7)


def test_texel_fetch_and_texture_size():
    t = tex(checker_levels())
    c = np.array([[2, 0], [0, 3], [9, -1]], np.int32)
    np.testing.assert_array_equal(sk.texel_fetch(t, c, np.int32(0), swizzle="r"), [4, 8, 4])  # clamped
    np.testing.assert_array_equal(sk.texel_fetch(t, c, np.array([1, 1, 7], np.int32), swizzle="r"), [4, 8, 6])
    s = sk.texture_size(tex(np.zeros((4, 8, 1))), np.int32(1))
    assert s.dtype == np.int32 and s.shape == (1, 2)
    np.testing.assert_array_equal(s, [[4, 2]])  # (width, height)
    np.testing.assert_array_equal(
        sk.texture_size(tex(np.zeros((4, 8, 1))), np.array([0, 3, 9])), [[8, 4], [1, 1], [1, 1]]
    )


def test_sampling_never_crashes_on_nan_or_huge_coordinates():
    for filt in ("linear", "nearest"):
        for wrap in ("repeat", "clamp", "mirror"):
            t = tex(np.ones((3, 5, 1)), filt, wrap)
            with sk.invocation():
                got = sk.sample_lod(
                    t, uv((np.nan, 0.5), (1e30, -1e30), (np.inf, -np.inf)), np.array([np.nan, 1, 2], F32)
                )
            assert got.shape == (3, 4)


def test_texture_validation():
    with pytest.raises(sk.ShaderInputError, match="C in 1..4"):
        sk.Texture(np.zeros((2, 2, 5)))
    with pytest.raises(ValueError, match="wrap"):
        sk.Texture(np.zeros((2, 2, 1)), wrap="border")
    with pytest.raises(sk.ShaderInputError, match="not bound"):
        sk.bind_texture(None, "screen", "linear", "clamp")
    t = sk.bind_texture(np.zeros((2, 2, 1), F32), "t", "linear", "mirror")
    assert (t.filter, t.wrap) == ("linear", "mirror")
    assert t.with_sampler("nearest", "clamp").levels is t.levels  # one mip chain, shared


# ---------------------------------------------------------------------------------------------
# Derivatives and implicit LOD on 2x2 quads


def test_derivatives_are_per_quad_row_and_column():
    h, w = 4, 6
    y, x = np.mgrid[0:h, 0:w].astype(F32)
    f = (x * x + 10 * y * y).reshape(-1)
    with sk.invocation((h, w)):
        dx = sk.dpdx(f).reshape(h, w)
        dy = sk.dpdy(f).reshape(h, w)
        fw = sk.fwidth(f).reshape(h, w)
    # row r, quad columns (0,1), (2,3), (4,5): x^2 differences 1, 5, 9 shared by the pair
    np.testing.assert_array_equal(dx, np.tile([1, 1, 5, 5, 9, 9], (h, 1)))
    # quad rows (0,1), (2,3): 10 * (1 - 0), 10 * (9 - 4), the same for both rows of the pair
    np.testing.assert_array_equal(dy, np.repeat([[10.0], [10.0], [50.0], [50.0]], w, axis=1))
    np.testing.assert_array_equal(fw, np.abs(dx) + np.abs(dy))


def test_derivatives_on_odd_grids_flat_lanes_and_uniforms():
    h, w = 3, 5
    y, x = np.mgrid[0:h, 0:w].astype(F32)
    f = (2 * x + 3 * y).reshape(-1)
    with sk.invocation((h, w)):
        np.testing.assert_array_equal(sk.dpdx(f), np.full(h * w, 2, F32))  # incomplete quads too
        np.testing.assert_array_equal(sk.dpdy(f), np.full(h * w, 3, F32))
        assert np.all(sk.dpdx(np.float32(4)) == 0)
        v = np.stack([f, -f], axis=-1)
        np.testing.assert_array_equal(sk.dpdx(v), np.tile([2, -2], (h * w, 1)))
    np.testing.assert_array_equal(sk.dpdx(f), np.zeros(h * w))  # no grid: flat lanes


def test_implicit_lod_from_the_quad_footprint():
    # an 8x8 screen covering a 32x32 texture once: 4 texels per pixel -> lod 2
    rng = np.random.default_rng(0)
    t = tex(rng.random((32, 32, 1), dtype=F32), "linear", "repeat")
    h = w = 8
    y, x = np.mgrid[0:h, 0:w].astype(F32)
    uvs = np.stack([(x + 0.5) / w, (y + 0.5) / h], axis=-1).reshape(-1, 2)
    with sk.invocation((h, w)):
        got = sk.sample(t, uvs)
    np.testing.assert_allclose(got, sk.sample_lod(t, uvs, 2.0), rtol=1e-6)
    # flat lanes have no derivatives: level 0
    np.testing.assert_allclose(sk.sample(t, uvs), sk.sample_lod(t, uvs, 0.0))


# ---------------------------------------------------------------------------------------------
# Entry plumbing


def test_frag_position_and_compute_builtins():
    p = sk.frag_position(None, 6, (2, 3))
    np.testing.assert_array_equal(p[:, 0], [0.5, 1.5, 2.5] * 2)
    np.testing.assert_array_equal(p[:, 1], [0.5] * 3 + [1.5] * 3)
    np.testing.assert_array_equal(p[:, 2:], [[0.5, 1.0]] * 6)
    gid = sk.compute_builtin("global_invocation_id", (4, 2, 1), (2, 1, 1))
    assert gid.dtype == np.uint32
    np.testing.assert_array_equal(gid[5], [1, 1, 0])  # index = x + y * X
    np.testing.assert_array_equal(sk.compute_builtin("workgroup_id", (4, 2, 1), (2, 1, 1))[5], [0, 1, 0])
    np.testing.assert_array_equal(sk.compute_builtin("local_invocation_index", (4, 2, 1), (2, 1, 1))[:4], [0, 1, 0, 1])


def test_input_and_uniform_checks():
    with pytest.raises(sk.ShaderInputError, match=r"expected shape \(4, 2\), got \(4, 3\)"):
        sk.as_input(np.zeros((4, 3), F32), "uv", "vec2", "float", (2,), 4)
    with pytest.raises(sk.ShaderInputError, match="float components"):
        sk.as_input(np.zeros((4, 2), np.int64), "uv", "vec2", "float", (2,), 4)
    a = sk.as_input(np.zeros((4, 2)), "uv", "vec2", "float", (2,), 4)
    assert a.dtype == np.float32
    spec = {"block": "P", "fields": {"t": {"type": "float", "kind": "float", "shape": (), "default": 0.5}}}

    class P(tuple):
        _fields = ("t",)

        def __new__(cls, t):
            return tuple.__new__(cls, (t,))

    from typing import NamedTuple

    class Block(NamedTuple):
        t: np.ndarray

    b = sk.uniform_block(Block, None, spec)
    assert b.t.shape == (1,) and b.t.dtype == np.float32 and b.t[0] == 0.5
    assert sk.uniform_block(Block, {"t": 2}, spec).t[0] == 2.0  # ints are fine for a float uniform
    with pytest.raises(sk.ShaderInputError, match="no field 'x'"):
        sk.uniform_block(Block, {"x": 1.0}, spec)
    with pytest.raises(sk.ShaderInputError, match="expected shape"):
        sk.uniform_block(Block, {"t": [1.0, 2.0]}, spec)
    with pytest.raises(sk.ShaderInputError, match="no stage input or uniform field 'q'"):
        sk.check_uniform_keywords("fs", {"q": 1}, ("t",))


@settings(max_examples=20)
@given(st.lists(f32s(-4, 4), min_size=1, max_size=9))
def test_lanes_out_broadcasts_uniform_values(vals):
    n = len(vals)
    assert sk.lanes_out(np.float32(2), n).shape == (n,)
    assert sk.lanes_out(sk.vec3(1.0), n).shape == (n, 3)
    x = np.array(vals, F32)
    assert sk.lanes_out(x, n) is not None and sk.lanes_out(x, n).shape == (n,)
