"""The support library every module emitted by the NumPy backend imports (as `sk`).

Value representation (shared with `shaderkit.backends.numpy`)
------------------------------------------------------------
Every shader value is a NumPy array (or NumPy scalar) whose first axis runs over the
invocations ("lanes"); the lead is one of `()` or `(1,)` (the same value in every lane:
literals, uniforms, anything computed from them only) or `(N,)`, and broadcasting does the rest.

=========  ===========================  ==============================================
type       shape                        notes
=========  ===========================  ==============================================
scalar     `()`, `(1,)` or `(N,)`       float32 / int32 / uint32 / bool exactly
vecN       `(1, n)` or `(N, n)`         always a lead axis, so ndim tells a scalar from a vector
matN       `(1, n, n)` or `(N, n, n)`   `m[:, i]` is column i: element `[k, col, row]`
struct     a `NamedTuple` of the above  field-wise; never mutated in place
=========  ===========================  ==============================================

So a value's rank can be read off its ndim (scalar <= 1, vector 2, matrix 3), which is what
the generic helpers here (`merge`, `length`, `matmul` ...) rely on. Arrays are never written
in place once they are bound to a name (value semantics: `a = b` shares the array), so every
"update" helper (`set_components`, ...) returns a fresh array.

Masks are bool lane arrays (or `np.True_`); `merge(mask, new, old)` takes `new` where the
lane is active. Integer arithmetic wraps at 32 bits: entry points run inside `invocation()`,
which silences NumPy's overflow / invalid / divide warnings like a GPU would.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import math
import weakref
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from shaderkit.runtime.textures import mip_chain

F32 = np.float32
I32 = np.int32
U32 = np.uint32
BOOL = np.bool_

DTYPES: dict[str, type] = {"float": F32, "int": I32, "uint": U32, "bool": BOOL}
_KIND_CHARS = {"float": "f", "int": "i", "uint": "u", "bool": "b"}


class ShaderInputError(ValueError):
    """An entry point was given inputs, uniforms or textures that do not match its interface."""


# ---------------------------------------------------------------------------------------------
# Invocation context: the fragment grid (for derivatives) and GPU-like float/int error handling


@dataclass(frozen=True)
class Grid:
    """A fragment entry's render target: H rows, W columns, lanes in row-major order."""

    h: int
    w: int

    @property
    def n(self) -> int:
        return self.h * self.w


_GRID: contextvars.ContextVar[Grid | None] = contextvars.ContextVar("shaderkit_grid", default=None)
_T = TypeVar("_T")
# Per-invocation cache of what was computed from one array (`_per_array`): LOD plans, sample axes.
_PLANS: contextvars.ContextVar[dict | None] = contextvars.ContextVar("shaderkit_lod_plans", default=None)


@contextlib.contextmanager
def invocation(grid: tuple[int, int] | Grid | None = None) -> Iterator[None]:
    """Run shader code: derivatives see `grid` (H, W), and 32-bit wrap-around, inf and NaN
    are silent, as on a GPU."""
    g = grid if isinstance(grid, Grid) or grid is None else Grid(int(grid[0]), int(grid[1]))
    token = _GRID.set(g)
    cache: dict = {}
    plans = _PLANS.set(cache)
    try:
        with np.errstate(all="ignore"):
            yield
    finally:
        _PLANS.reset(plans)
        cache.clear()  # (the entries' weak-reference callbacks refer to the dict: a cycle)
        _GRID.reset(token)


def current_grid() -> Grid | None:
    return _GRID.get()


# ---------------------------------------------------------------------------------------------
# Constructors


def _lead(x: Any) -> tuple[int, ...]:
    return np.shape(x)[:1]


def _vector(dtype: type, n: int, parts: tuple[Any, ...]) -> np.ndarray:
    if len(parts) == 1 and np.ndim(parts[0]) <= 1:  # splat
        s = np.asarray(parts[0])
        out = np.empty((s.shape or (1,)) + (n,), dtype)
        out[...] = s[..., None]
        return out
    lead = np.broadcast_shapes(*(_lead(p) for p in parts)) or (1,)
    out = np.empty(lead + (n,), dtype)
    k = 0
    for p in parts:
        if np.ndim(p) <= 1:
            out[..., k] = p
            k += 1
        else:
            w = np.shape(p)[-1]
            out[..., k : k + w] = p
            k += w
    if k != n:
        raise ValueError(f"vector constructor got {k} components for a {n}-vector")
    return out


def _vector_ctor(dtype: type, n: int) -> Any:
    def ctor(*parts: Any) -> np.ndarray:
        return _vector(dtype, n, parts)

    ctor.__name__ = ctor.__qualname__ = {F32: "vec", I32: "ivec", U32: "uvec", BOOL: "bvec"}[dtype] + str(n)
    ctor.__doc__ = f"`{ctor.__name__}(...)`: scalars / vectors whose widths add up to {n}, or one scalar."
    return ctor


vec2, vec3, vec4 = (_vector_ctor(F32, n) for n in (2, 3, 4))
ivec2, ivec3, ivec4 = (_vector_ctor(I32, n) for n in (2, 3, 4))
uvec2, uvec3, uvec4 = (_vector_ctor(U32, n) for n in (2, 3, 4))
bvec2, bvec3, bvec4 = (_vector_ctor(BOOL, n) for n in (2, 3, 4))


def _matrix(n: int, parts: tuple[Any, ...]) -> np.ndarray:
    if len(parts) == 1:
        p = np.asarray(parts[0])
        if p.ndim <= 1:  # that value on the diagonal
            out = np.zeros((p.shape or (1,)) + (n, n), F32)
            for i in range(n):
                out[..., i, i] = p
            return out
        k = p.shape[-1]  # another matrix: top-left block, identity-extended
        out = np.zeros(p.shape[:-2] + (n, n), F32)
        for i in range(n):
            out[..., i, i] = 1.0
        c = min(k, n)
        out[..., :c, :c] = p[..., :c, :c]
        return out
    lead = np.broadcast_shapes(*(_lead(p) for p in parts)) or (1,)
    out = np.empty(lead + (n, n), F32)
    if len(parts) == n:  # columns
        for c, col in enumerate(parts):
            out[..., c, :] = col
    elif len(parts) == n * n:  # scalars, column-major
        for j, s in enumerate(parts):
            out[..., j // n, j % n] = s
    else:
        raise ValueError(f"mat{n} constructor got {len(parts)} arguments")
    return out


def mat2(*parts: Any) -> np.ndarray:
    """2 columns, 4 scalars (column-major), one scalar (diagonal) or one matrix."""
    return _matrix(2, parts)


def mat3(*parts: Any) -> np.ndarray:
    """3 columns, 9 scalars (column-major), one scalar (diagonal) or one matrix."""
    return _matrix(3, parts)


def mat4(*parts: Any) -> np.ndarray:
    """4 columns, 16 scalars (column-major), one scalar (diagonal) or one matrix."""
    return _matrix(4, parts)


# ---------------------------------------------------------------------------------------------
# Masks, selection, component access


def _expand_mask(m: np.ndarray, nd: int) -> np.ndarray:
    """A lane mask shaped to broadcast against a value of ndim `nd` (scalar <= 1, vec 2, mat 3)."""
    return m.reshape(m.shape + (1,) * (nd - 1)) if nd >= 2 else m


def select(cond: Any, a: Any, b: Any) -> Any:
    """`a` in the lanes where `cond` holds, else `b` (scalars, vectors, matrices or structs)."""
    if isinstance(b, tuple):
        return type(b)(*(select(cond, x, y) for x, y in zip(a, b, strict=True)))
    m = np.asarray(cond)
    # Whole-mask shortcuts: the common "every lane agrees" case costs one reduction, not a pass
    # over the values.
    if m.all():
        return a
    if not m.any():
        return b
    if (
        m.ndim == 1
        and isinstance(a, np.ndarray)
        and isinstance(b, np.ndarray)
        and a.shape == b.shape
        and a.shape[:1] == m.shape
        and a.dtype == b.dtype
    ):
        # One lane's components as one item: `np.where` then copies whole lanes with a 1-D
        # mask (2-4x faster than broadcasting the mask over the components; the same bytes).
        ia, ib = _lane_items(a), _lane_items(b)
        if ia is not None and ib is not None:
            return np.where(m, ia, ib).view(a.dtype).reshape(a.shape)
    return np.where(_expand_mask(m, max(np.ndim(a), np.ndim(b))), a, b)


def merge(mask: Any, new: Any, old: Any) -> Any:
    """An assignment under `mask`: `new` in the active lanes, `old` elsewhere."""
    return select(mask, new, old)


def all_lanes() -> np.bool_:
    """The mask of a helper called without one."""
    return np.True_


def _uniform_int(x: Any) -> int:
    a = np.asarray(x)
    if a.size != 1:
        raise ValueError("expected a lane-uniform integer")
    return int(a.reshape(-1)[0])


def irange(start: Any, stop: Any, step: int) -> Iterator[np.int32]:
    """`range` over lane-uniform bounds, yielding int32 values (so arithmetic wraps like the GPU)."""
    for i in range(_uniform_int(start), _uniform_int(stop), step):
        yield I32(i)


def component(v: Any, i: Any) -> np.ndarray:
    """`v[i]` with a per-lane index (clamped to the vector, like WGSL's robust indexing)."""
    v = np.asarray(v)
    n = v.shape[-1]
    i = np.clip(np.asarray(i), 0, n - 1)
    if i.size == 1:
        return v[..., int(i.reshape(-1)[0])]
    lead = np.broadcast_shapes(v.shape[:-1], i.shape)
    vb = np.broadcast_to(v, lead + (n,))
    ib = np.broadcast_to(i, lead).astype(np.intp)
    return np.take_along_axis(vb, ib[..., None], axis=-1)[..., 0]


def column(m: Any, i: Any) -> np.ndarray:
    """`m[i]` (column i) with a per-lane index, clamped."""
    m = np.asarray(m)
    n = m.shape[-1]
    i = np.clip(np.asarray(i), 0, n - 1)
    if i.size == 1:
        return m[..., int(i.reshape(-1)[0]), :]
    lead = np.broadcast_shapes(m.shape[:-2], i.shape)
    mb = np.broadcast_to(m, lead + (n, n))
    ib = np.broadcast_to(i, lead).astype(np.intp)
    return np.take_along_axis(mb, ib[..., None, None], axis=-2)[..., 0, :]


def _fresh(base: np.ndarray, *others: Any) -> np.ndarray:
    """A writable copy of `base` broadcast to the lanes of `others` too."""
    lead = np.broadcast_shapes(base.shape[:1], *(np.shape(o)[:1] for o in others if o is not None))
    return np.array(np.broadcast_to(base, lead + base.shape[1:]))


def set_components(v: Any, comps: tuple[int, ...], value: Any, mask: Any = None) -> np.ndarray:
    """A copy of vector `v` with components `comps` (a swizzle, distinct) set to `value`
    (a scalar for one component, else a vector), in the lanes of `mask` only."""
    v = np.asarray(v)
    out = _fresh(v, value, mask)
    key = comps[0] if len(comps) == 1 else list(comps)
    new = value if mask is None else select(mask, value, out[..., key])
    out[..., key] = new
    return out


def set_component(v: Any, i: Any, value: Any, mask: Any = None) -> np.ndarray:
    """A copy of vector `v` with component `i` (per-lane index, clamped) set to scalar `value`."""
    v = np.asarray(v)
    n = v.shape[-1]
    i = np.clip(np.asarray(i), 0, n - 1)
    if i.size == 1:
        return set_components(v, (int(i.reshape(-1)[0]),), value, mask)
    hit = np.arange(n) == i[..., None]
    if mask is not None:
        hit &= np.asarray(mask)[..., None]
    out = _fresh(v, value, mask, i)
    return np.where(hit, np.asarray(value)[..., None], out)


def set_column(m: Any, i: Any, col: Any, mask: Any = None) -> np.ndarray:
    """A copy of matrix `m` with column `i` (clamped) set to vector `col`, in the lanes of `mask`."""
    m = np.asarray(m)
    n = m.shape[-1]
    i = np.clip(np.asarray(i), 0, n - 1)
    out = _fresh(m, col, mask, i if i.size > 1 else None)
    if i.size == 1:
        k = int(i.reshape(-1)[0])
        out[..., k, :] = col if mask is None else select(mask, col, out[..., k, :])
        return out
    hit = np.arange(n) == i[..., None]
    if mask is not None:
        hit &= np.asarray(mask)[..., None]
    return np.where(hit[..., None], np.asarray(col)[..., None, :], out)


# ---------------------------------------------------------------------------------------------
# Operators that are not a plain NumPy operator


def floor_mod(a: Any, b: Any) -> Any:
    """Python `%` on floats: `a - b * floor(a / b)` (the result takes the divisor's sign)."""
    return a - b * np.floor(a / b)


def floor_div(a: Any, b: Any) -> Any:
    """Python `//` on floats: `floor(a / b)`."""
    return np.floor(a / b)


def shl(a: Any, b: Any) -> Any:
    """`a << b`; the shift count is taken modulo 32, as WGSL defines (GLSL leaves >= 32 undefined)."""
    return a << (b & 31)


def shr(a: Any, b: Any) -> Any:
    """`a >> b` (arithmetic for int, logical for uint); shift count modulo 32."""
    return a >> (b & 31)


def matmul(a: Any, b: Any) -> np.ndarray:
    """The language's `@`: matrix @ matrix, matrix @ vector, vector @ matrix (column-major)."""
    a = np.asarray(a)
    b = np.asarray(b)
    if a.ndim == 3 and b.ndim == 2:  # m @ v = sum_c column_c * v[c]
        n = a.shape[-1]
        out = a[..., 0, :] * b[..., 0:1]
        for c in range(1, n):
            out = out + a[..., c, :] * b[..., c : c + 1]
        return out
    if a.ndim == 2 and b.ndim == 3:  # v @ m: component c is dot(v, column c)
        return (b * a[..., None, :]).sum(axis=-1, dtype=F32)
    if a.ndim == 3 and b.ndim == 3:
        # Storage holds M^T; (A B)^T = B^T A^T, so the stored product is b @ a.
        return np.matmul(b, a)
    raise ValueError(f"matmul of shapes {a.shape} and {b.shape}")


# Float vector arithmetic where one operand broadcasts over the other (a lane-uniform `(1, n)`
# vector, or a scalar given a trailing axis: `(N, 1)`): NumPy iterates such a broadcast with
# an inner loop as short as the vector (3), several times slower than a 1-D loop, and so it
# does equal shapes when one is a strided view (`v[..., :2]` of a vec3). These do it one
# component column at a time instead: the same operation on the same elements.

_COLUMNS_MIN = 4096  # fewer lanes: one NumPy call is cheaper than n


def _by_columns(f: Any, a: Any, b: Any) -> Any:
    if type(a) is np.ndarray and type(b) is np.ndarray and a.ndim == 2 and b.ndim == 2 and a.dtype == b.dtype:
        (na, ca), (nb, cb) = a.shape, b.shape
        n, c = max(na, nb), max(ca, cb)
        if (
            c > 1
            and n >= _COLUMNS_MIN
            # equal shapes run as one flat loop when both are C-contiguous; a strided view
            # (`v[..., :2]` of a vec3) gets an inner loop of c as a broadcast does
            and ((na, ca) != (nb, cb) or not (a.flags.c_contiguous and b.flags.c_contiguous))
            and na in (1, n) and nb in (1, n) and ca in (1, c) and cb in (1, c)
        ):  # fmt: skip
            out = np.empty((n, c), a.dtype)
            for j in range(c):
                f(a[:, j if ca > 1 else 0], b[:, j if cb > 1 else 0], out=out[:, j])
            return out
    return f(a, b)


def vadd(a: Any, b: Any) -> Any:
    """`a + b` (vectors, one broadcasting over the other), component by component."""
    return _by_columns(np.add, a, b)


def vsub(a: Any, b: Any) -> Any:
    """`a - b` (vectors, one broadcasting over the other), component by component."""
    return _by_columns(np.subtract, a, b)


def vmul(a: Any, b: Any) -> Any:
    """`a * b` (vectors, one broadcasting over the other), component by component."""
    return _by_columns(np.multiply, a, b)


def vdiv(a: Any, b: Any) -> Any:
    """`a / b` (float vectors, one broadcasting over the other), component by component."""
    return _by_columns(np.true_divide, a, b)


# ---------------------------------------------------------------------------------------------
# Built-ins (GLSL meanings, float32 arithmetic)

_ZERO = F32(0.0)
_ONE = F32(1.0)
_TWO = F32(2.0)
_THREE = F32(3.0)


def fract(x: Any) -> Any:
    """`x - floor(x)` (never `np.modf`)."""
    return x - np.floor(x)


def mod(x: Any, y: Any) -> Any:
    """GLSL `mod`: `x - y * floor(x / y)`."""
    return x - y * np.floor(x / y)


def clamp(x: Any, lo: Any, hi: Any) -> Any:
    """`min(max(x, lo), hi)` (GLSL's definition; lo > hi is outside the domain)."""
    return np.minimum(np.maximum(x, lo), hi)


def saturate(x: Any) -> Any:
    """`min(max(x, 0), 1)`, the second pass in place on the first's fresh array."""
    t = np.maximum(x, _ZERO)
    if type(t) is np.ndarray:
        return np.minimum(t, _ONE, out=t)
    return np.minimum(t, _ONE)


def mix(x: Any, y: Any, a: Any) -> Any:
    """`x * (1 - a) + y * a` (GLSL's definition)."""
    return x * (_ONE - a) + y * a


def step(edge: Any, x: Any) -> Any:
    """0.0 where `x < edge`, else 1.0."""
    return np.where(x < edge, _ZERO, _ONE)


def smoothstep(e0: Any, e1: Any, x: Any) -> Any:
    """`t * t * (3 - 2 t)` with `t = clamp((x - e0) / (e1 - e0), 0, 1)`."""
    t = saturate((x - e0) / (e1 - e0))
    return t * t * (_THREE - _TWO * t)


def inversesqrt(x: Any) -> Any:
    return _ONE / np.sqrt(x)


_RADIANS = F32(math.pi / 180.0)
_DEGREES = F32(180.0 / math.pi)


def radians(x: Any) -> Any:
    return x * _RADIANS


def degrees(x: Any) -> Any:
    return x * _DEGREES


def dot(a: Any, b: Any) -> Any:
    """Sum of component products, in component order (scalars: `a * b`)."""
    if np.ndim(a) <= 1 and np.ndim(b) <= 1:
        return a * b
    n = np.shape(a)[-1]
    acc = a[..., 0] * b[..., 0]
    for i in range(1, n):
        acc = acc + a[..., i] * b[..., i]
    return acc


def length(x: Any) -> Any:
    if np.ndim(x) <= 1:
        return np.abs(x)
    return np.sqrt(dot(x, x))


def distance(a: Any, b: Any) -> Any:
    return length(a - b)


def _as_col(s: Any, like: Any) -> Any:
    """Scalar `s` shaped to multiply a value like `like` (a vector gets a trailing axis)."""
    return np.asarray(s)[..., None] if np.ndim(like) >= 2 else s


def normalize(v: Any) -> Any:
    return v / _as_col(length(v), v)


def cross(a: Any, b: Any) -> np.ndarray:
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return vec3(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)


def reflect(i: Any, n: Any) -> Any:
    """`I - 2 * dot(N, I) * N`."""
    return i - _as_col(_TWO * dot(n, i), i) * n


def refract(i: Any, n: Any, eta: Any) -> Any:
    """GLSL `refract`: 0 where `k = 1 - eta^2 (1 - dot(N, I)^2) < 0`, else
    `eta * I - (eta * dot(N, I) + sqrt(k)) * N`."""
    d = dot(n, i)
    k = _ONE - eta * eta * (_ONE - d * d)
    r = _as_col(eta, i) * i - _as_col(eta * d + np.sqrt(np.maximum(k, _ZERO)), i) * n
    return np.where(_as_col(k < _ZERO, i), _ZERO, r)


def faceforward(n: Any, i: Any, nref: Any) -> Any:
    """`N` where `dot(Nref, I) < 0`, else `-N`."""
    return np.where(_as_col(dot(nref, i) < _ZERO, n), n, -n)


def transpose(m: Any) -> np.ndarray:
    return np.swapaxes(m, -1, -2)


def _det3(c0: Any, c1: Any, c2: Any) -> Any:
    # columns c0, c1, c2: expansion along the first column
    return (
        c0[..., 0] * (c1[..., 1] * c2[..., 2] - c2[..., 1] * c1[..., 2])
        - c1[..., 0] * (c0[..., 1] * c2[..., 2] - c2[..., 1] * c0[..., 2])
        + c2[..., 0] * (c0[..., 1] * c1[..., 2] - c1[..., 1] * c0[..., 2])
    )


def determinant(m: Any) -> Any:
    m = np.asarray(m)
    n = m.shape[-1]
    if n == 2:
        return m[..., 0, 0] * m[..., 1, 1] - m[..., 1, 0] * m[..., 0, 1]
    if n == 3:
        return _det3(m[..., 0, :], m[..., 1, :], m[..., 2, :])
    # 4x4: Laplace expansion along row 0 (element [col, 0]) with 3x3 minors of rows 1..3.
    cols = [m[..., c, 1:] for c in range(4)]
    acc = None
    for c in range(4):
        others = [cols[k] for k in range(4) if k != c]
        term = m[..., c, 0] * _det3(*others)
        acc = term if acc is None else (acc - term if c % 2 else acc + term)
    return acc


def any(v: Any) -> Any:  # the language's name (shadows the builtin here only)
    return np.any(v, axis=-1)


def all(v: Any) -> Any:  # the language's name (shadows the builtin here only)
    return np.all(v, axis=-1)


# ---------------------------------------------------------------------------------------------
# Derivatives on 2x2 quads
#
# Lanes are row-major over the grid (row 0 first); quads are rows (2i, 2i+1) x columns
# (2j, 2j+1). As llvmpipe's `lp_build_ddx`/`lp_build_ddy` do, `dpdx` is the right-minus-left
# difference of each quad row (shared by the row's two pixels) and `dpdy` the difference of
# each quad column (row 2i+1 minus row 2i, i.e. toward larger y). An odd last column/row (an
# incomplete quad) uses the difference with its left/upper neighbour. Without a grid (flat
# lanes) or on lane-uniform values, derivatives are 0.


def _grid_view(x: np.ndarray) -> tuple[Grid | None, np.ndarray | None]:
    g = _GRID.get()
    if g is None or x.ndim == 0 or x.shape[0] != g.n:
        return g, None
    return g, x.reshape((g.h, g.w) + x.shape[1:])


def _ddx_grid(a: np.ndarray) -> np.ndarray:
    w = a.shape[1]
    if w < 2 or a.shape[0] == 0:  # no quads (an empty (0, W) grid: nothing to divide by)
        return np.zeros_like(a)
    h, w2 = a.shape[0], w - w % 2
    out = np.empty(a.shape, a.dtype)  # C order, so the reshapes below are views
    k = a.size // (h * w)  # components per lane
    a3, o3 = a.reshape(h, w, k), out.reshape(h, w, k)
    # One component at a time: NumPy runs `(h, w / 2, k)` arithmetic with an inner loop of k
    # (10x slower for a vec2); per component the inner loop is a row of quads.
    for c in range(k):
        np.subtract(a3[:, 1:w2:2, c], a3[:, 0:w2:2, c], out=o3[:, 0:w2:2, c])
    if k > 1 and k * a.itemsize in (8, 16):  # the right lane of each quad row: whole lanes
        lanes = out.reshape(h, w * k).view(np.dtype((np.void, k * a.itemsize)))
        lanes[:, 1:w2:2] = lanes[:, 0:w2:2]
    else:
        for c in range(k):
            o3[:, 1:w2:2, c] = o3[:, 0:w2:2, c]
    if w % 2:
        out[:, w - 1] = a[:, w - 1] - a[:, w - 2]
    return out


def _ddy_grid(a: np.ndarray) -> np.ndarray:
    h = a.shape[0]
    out = np.zeros_like(a)
    if h >= 2:
        h2 = h - h % 2
        d = a[1:h2:2] - a[0:h2:2]
        out[0:h2:2] = d
        out[1:h2:2] = d
        if h % 2:
            out[h - 1] = a[h - 1] - a[h - 2]
    return out


def dpdx(x: Any) -> np.ndarray:
    """d/dx on the quad (see above); 0 on flat lanes."""
    x = np.asarray(x)
    _, a = _grid_view(x)
    if a is None:
        return np.zeros(x.shape, x.dtype)
    return _ddx_grid(a).reshape(x.shape)


def dpdy(x: Any) -> np.ndarray:
    """d/dy on the quad (toward larger window y = larger row); 0 on flat lanes."""
    x = np.asarray(x)
    _, a = _grid_view(x)
    if a is None:
        return np.zeros(x.shape, x.dtype)
    return _ddy_grid(a).reshape(x.shape)


def fwidth(x: Any) -> np.ndarray:
    return np.abs(dpdx(x)) + np.abs(dpdy(x))


# ---------------------------------------------------------------------------------------------
# Textures
#
# Sampling follows the Vulkan / WebGPU rules (which GL's agree with for these modes):
# nearest reads texel floor(u * W); linear reads the 2x2 texels around u * W - 0.5 with the
# fractional parts as weights; the wrap applies to each integer texel coordinate: repeat is
# floor-modulo, clamp is clamp-to-edge, mirror is mirrored repeat. Row 0 is v = 0. Channels
# the texture lacks read as 0 (alpha as 1). Mip levels come from `mip_chain`; the LOD is
# clamped to [0, levels - 1]; linear -> trilinear between floor(lod) and the next level with
# weight fract(lod); nearest -> level floor(lod + 0.5) (Vulkan's allowed rounding and what
# llvmpipe does; the spec's preferred ceil(lod + 0.5) - 1 differs only at exact halves).

_FILTERS = ("linear", "nearest")
_WRAPS = ("repeat", "clamp", "mirror")
_RGBA = "rgba"


class _TextureData:
    """An image's mip chain and per-level flat views, computed on first use and shared."""

    def __init__(self, image: np.ndarray) -> None:
        self.image = image
        self._levels: list[np.ndarray] | None = None
        self._flat: dict[int, np.ndarray] = {}
        self._planes: dict[tuple[int, int], np.ndarray] = {}

    @property
    def levels(self) -> list[np.ndarray]:
        if self._levels is None:
            chain = mip_chain(self.image)
            chain[0] = self.image  # the same bits; keep one copy of the largest level
            self._levels = chain
        return self._levels

    def level_count(self) -> int:
        h, w = self.image.shape[:2]
        return int(max(h, w)).bit_length()

    def level_shape(self, k: int) -> tuple[int, int]:
        h, w = self.image.shape[0], self.image.shape[1]
        return max(1, h >> k), max(1, w >> k)  # repeated floor-halving, without building the chain

    def level(self, k: int) -> np.ndarray:
        return self.image if k == 0 else self.levels[k]

    def flat(self, k: int) -> np.ndarray:
        """Level k as (h * w, C)."""
        f = self._flat.get(k)
        if f is None:
            lvl = self.level(k)
            f = self._flat[k] = lvl.reshape(lvl.shape[0] * lvl.shape[1], lvl.shape[2])
        return f

    def plane(self, k: int, c: int) -> np.ndarray:
        """Channel c of level k as a contiguous (h * w,) array (every gather reads planes)."""
        p = self._planes.get((k, c))
        if p is None:
            flat = self.flat(k)
            p = self._planes[(k, c)] = flat[:, 0] if flat.shape[1] == 1 else np.ascontiguousarray(flat[:, c])
        return p


class Texture:
    """A 2-D float texture (`(H, W, C)`, C in 1..4, row 0 at v = 0) with its sampler state."""

    def __init__(
        self, image: Any, filter: str = "linear", wrap: str = "repeat", *, _data: _TextureData | None = None
    ) -> None:
        if filter not in _FILTERS:
            raise ValueError(f"texture filter must be one of {_FILTERS}, got {filter!r}")
        if wrap not in _WRAPS:
            raise ValueError(f"texture wrap must be one of {_WRAPS}, got {wrap!r}")
        if _data is None:
            a = np.asarray(image)
            if a.ndim == 2:
                a = a[:, :, None]
            if a.ndim != 3 or not 1 <= a.shape[2] <= 4 or a.shape[0] < 1 or a.shape[1] < 1:
                raise ShaderInputError(f"a texture is an (H, W, C) array with C in 1..4; got shape {a.shape}")
            if a.dtype.kind not in "fiub":
                raise ShaderInputError(f"a texture holds numbers; got dtype {a.dtype}")
            _data = _TextureData(np.array(a, dtype=F32, order="C", copy=True))
        self._data = _data
        self.filter = filter
        self.wrap = wrap

    @property
    def shape(self) -> tuple[int, int, int]:
        return self._data.image.shape  # type: ignore[return-value]

    @property
    def channels(self) -> int:
        return self._data.image.shape[2]

    @property
    def levels(self) -> list[np.ndarray]:
        """The mip chain this texture samples (`mip_chain(image)`)."""
        return self._data.levels

    @classmethod
    def from_levels(cls, levels: list[np.ndarray], filter: str = "linear", wrap: str = "repeat") -> Texture:
        """A texture whose whole mip chain is given (level 0 first, each level the shape
        `mip_chain` makes): what a driver holds after storing each level in a lossy format."""
        t = cls(levels[0], filter, wrap)
        data = t._data
        shapes = [tuple(np.shape(lvl)[:2]) for lvl in levels]  # (this module's `any` is the shader built-in)
        if shapes != [data.level_shape(k) for k in range(data.level_count())]:
            raise ShaderInputError(f"a mip chain of a {data.image.shape[0]}x{data.image.shape[1]} image has "
                                   f"{data.level_count()} levels, halving; got {[np.shape(x) for x in levels]}")
        data._levels = [data.image, *(np.array(lvl, dtype=F32, order="C").reshape(data.level_shape(k) + (-1,))
                                      for k, lvl in enumerate(levels) if k > 0)]
        return t

    def with_sampler(self, filter: str, wrap: str) -> Texture:
        """The same image (and cached mip chain) with another sampler state."""
        return Texture(None, filter, wrap, _data=self._data)

    def __repr__(self) -> str:
        h, w, c = self.shape
        return f"Texture({h}x{w}x{c}, filter={self.filter!r}, wrap={self.wrap!r})"


def bind_texture(value: Any, name: str, filter: str, wrap: str) -> Texture:
    """An entry point's texture argument (a `Texture` or an `(H, W, C)` array) with the
    sampler state the effect declared for it."""
    if value is None:
        raise ShaderInputError(f"texture {name!r} is not bound: pass an (H, W, C) float array or a Texture")
    if isinstance(value, Texture):
        return value if (value.filter, value.wrap) == (filter, wrap) else value.with_sampler(filter, wrap)
    a = np.asarray(value)
    if a.ndim != 3 or not 1 <= a.shape[-1] <= 4 or a.dtype.kind != "f":
        raise ShaderInputError(
            f"texture {name!r}: expected a float (H, W, C) array with C in 1..4, got {a.dtype} {a.shape}"
        )
    return Texture(a, filter, wrap)


def _wrap_coord(i: np.ndarray, n: int, wrap: str) -> np.ndarray:
    """Integer texel coordinates wrapped into [0, n); `i` is a fresh array (updated in place)."""
    if wrap == "repeat":
        if n & (n - 1) == 0:
            i &= n - 1  # floor-modulo by a power of two (two's complement)
            return i
        return np.mod(i, n, out=i)
    if wrap == "clamp":
        return np.clip(i, 0, n - 1, out=i)
    t = np.mod(i, 2 * n, out=i)  # mirrored repeat
    return np.where(t >= n, 2 * n - 1 - t, t)


def _take(data: _TextureData, k: int, idx: np.ndarray, chans: tuple[int, ...]) -> np.ndarray:
    """Texels at flat indices `idx` of level k, a fresh array: (L,) for one channel, else
    (L, len(chans)), the channels `chans` in that order (gathered plane by plane: a 4-byte
    gather is NumPy's fast path, a 12- or 16-byte row is not)."""
    if len(chans) == 1:
        return data.plane(k, chans[0]).take(idx)
    out = np.empty((idx.shape[0], len(chans)), F32)
    for j, c in enumerate(chans):
        data.plane(k, c).take(idx, out=out[:, j])
    return out


def _lerp_plane(plane: np.ndarray, i00: np.ndarray, i01: np.ndarray, i10: np.ndarray, i11: np.ndarray,
                fx: np.ndarray, fy: np.ndarray) -> np.ndarray:
    """lerp(lerp(t00, t01, fx), lerp(t10, t11, fx), fy) of one channel, every step in place
    on fresh arrays."""
    top = _lerp_taken(plane, i00, i01, fx)
    bot = _lerp_taken(plane, i10, i11, fx)
    bot -= top
    bot *= fy
    top += bot
    return top


def _lerp_taken(plane: np.ndarray, ia: np.ndarray, ib: np.ndarray, f: np.ndarray) -> np.ndarray:
    """a + (b - a) * f of the texels at `ia` and `ib`, in place on the gathered arrays."""
    a = plane.take(ia)
    b = plane.take(ib)
    b -= a
    b *= f
    a += b
    return a


def _axis(u: np.ndarray, size: int, stride: int, filt: str, wrap: str, key: bool) -> tuple[Any, ...]:
    """One axis of a sample: the wrapped texel indices times `stride` (a row's length for y)
    and, for linear filtering, the next texel's and its weight: `(i0, i1, f)` (nearest:
    `(i0,)`). The arrays are shared (cached) and must not be written. `key`: cache by `u`'s
    identity, as `_lod_plan` does (arrays are never written in place once bound), so a
    coordinate array read by several samples (an x that a loop over rows reuses) is
    converted once."""
    if key:
        return _per_array(u, ("axis", size, stride, filt, wrap), lambda: _axis(u, size, stride, filt, wrap, False))
    if filt == "nearest":
        i = _wrap_coord(np.floor(u * F32(size)).astype(np.intp), size, wrap)
        if stride != 1:
            i *= stride
        out: tuple[Any, ...] = (i,)
    else:
        f = u * F32(size)
        f -= F32(0.5)
        x0 = np.floor(f)
        f -= x0  # the weight of the next texel
        i0 = x0.astype(np.intp)
        del x0
        i1 = _wrap_coord(i0 + 1, size, wrap)
        i0 = _wrap_coord(i0, size, wrap)
        if stride != 1:
            i0 *= stride
            i1 *= stride
        out = (i0, i1, f)
    return out


def _per_array(a: np.ndarray, what: tuple, compute: Callable[[], _T]) -> _T:
    """`compute()`, once per array object and invocation: arrays are never written in place
    once bound, so the same object (checked through a weak reference, forgotten when it dies)
    gives the same result. Outside an invocation (no cache) it is computed every time."""
    cache = _PLANS.get()
    if cache is None:
        return compute()
    key = (id(a), *what)
    hit = cache.get(key)
    if hit is not None and hit[0]() is a:
        return hit[1]
    value = compute()
    try:
        ref = weakref.ref(a, lambda _r, key=key, cache=cache: cache.pop(key, None))
    except TypeError:  # pragma: no cover - ndarrays take weak references
        return value
    cache[key] = (ref, value)
    return value


def _filter_level(
    data: _TextureData, k: int, u: np.ndarray, v: np.ndarray, filt: str, wrap: str, chans: tuple[int, ...],
    key: tuple[bool, bool] = (False, False),
) -> np.ndarray:
    """Level k sampled at (u, v) (1-D lane arrays): (L,) for one channel else (L, len(chans)).
    `key`: whether u's and v's axis work may be cached by their identity (`_axis`)."""
    h, w = data.level_shape(k)
    if filt == "nearest":
        (x,) = _axis(u, w, 1, filt, wrap, key[0])
        (y,) = _axis(v, h, w, filt, wrap, key[1])
        return _take(data, k, y + x, chans)
    ix0, ix1, fx = _axis(u, w, 1, filt, wrap, key[0])
    iy0, iy1, fy = _axis(v, h, w, filt, wrap, key[1])  # row offsets (index * w)
    i00 = iy0 + ix0  # flat indices of the four texels
    i01 = iy0 + ix1
    i10 = iy1 + ix0
    i11 = iy1 + ix1
    if len(chans) == 1:
        return _lerp_plane(data.plane(k, chans[0]), i00, i01, i10, i11, fx, fy)
    # one channel at a time: contiguous 1-D gathers and arithmetic, written into the columns
    out = np.empty((u.shape[0], len(chans)), F32)
    for j, c in enumerate(chans):
        out[:, j] = _lerp_plane(data.plane(k, c), i00, i01, i10, i11, fx, fy)
    return out


def _parse_swizzle(swizzle: str | None) -> tuple[tuple[int, ...], bool]:
    if swizzle is None:
        return (0, 1, 2, 3), False
    return tuple(_RGBA.index(c) for c in swizzle), len(swizzle) == 1


def _assemble(lead: tuple[int, ...], want: tuple[int, ...], scalar: bool, have: int, fetch: Any) -> np.ndarray:
    """Build the result for channels `want` from `fetch(chans) -> (L,)|(L, k)` for the ones the
    texture has (`< have`), filling the others with 0 (alpha 1)."""
    present = tuple(dict.fromkeys(c for c in want if c < have))
    got = fetch(present) if present else None
    if not scalar and present == want and len(want) > 1:  # `fetch` made these channels, in order
        return got.reshape((lead or (1,)) + (len(want),))  # type: ignore[union-attr]
    if scalar:
        c = want[0]
        if c < have:
            return got.reshape(lead)  # type: ignore[union-attr]
        return np.full(lead or (1,), _ONE if c == 3 else _ZERO, F32)
    if got is not None and len(present) == 1:
        got = got[:, None]
    out = np.empty((lead or (1,)) + (len(want),), F32)
    flat = out.reshape(-1, len(want))
    for j, c in enumerate(want):
        if c < have:
            flat[:, j] = got[:, present.index(c)]  # type: ignore[index]
        else:
            flat[:, j] = _ONE if c == 3 else _ZERO
    return out


def _level_weight(lod: np.ndarray, q: int, filt: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Per-lane (lower level as int32, weight of the next level) of a clamped LOD; the weight
    is 0 where the LOD is whole (one level is read), None for nearest mip filtering."""
    lod = np.nan_to_num(lod.astype(F32, copy=False), nan=0.0, posinf=float(q), neginf=0.0)
    if filt == "nearest":
        return np.clip(np.floor(lod + F32(0.5)), 0, q).astype(np.int32), None
    lodc = np.clip(lod, F32(0.0), F32(q))  # a fresh array: becomes the weights in place
    k0f = np.floor(lodc)
    lodc -= k0f
    return k0f.astype(np.int32), lodc


def _mip_weights(lod: np.ndarray, q: int, filt: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-lane (level0, level1, weight of level1) for a clamped LOD."""
    k0, f = _level_weight(lod, q, filt)
    if f is None:
        return k0, k0, np.zeros(k0.shape, F32)
    k1 = np.where(f > 0, np.minimum(k0 + 1, q), k0)  # a whole LOD reads one level
    return k0, k1, f


def _lane_array(x: np.ndarray, lead: tuple[int, ...], n: int) -> tuple[np.ndarray, bool]:
    """`x` as an (n,) lane array, and whether it is the caller's own array (its identity can
    key a cache) rather than a broadcast copy."""
    if x.shape == (n,) and len(lead) == 1:
        return x, True
    return np.broadcast_to(x, lead).reshape(n), False


# A masked read (`mask=`) samples only the active lanes once at most this share of them is
# active: below it, gathering the active lanes' coordinates and scattering the results back
# costs less than filtering the inactive ones (a trilinear read is ~50 passes over its lanes,
# the selection ~6).
_MASKED_SHARE = 7 / 8


def _sample(tex: Texture, uv: Any, lod: Any, swizzle: str | None, mask: Any = None) -> np.ndarray:
    lod = np.asarray(lod, F32)
    want, scalar = _parse_swizzle(swizzle)
    pairs: np.ndarray | None = None  # the coordinates as one (n, 2) array, gathered by lanes
    if isinstance(uv, tuple):  # (u, v): the coordinate's two components, as separate arrays
        u0, v0 = (np.asarray(c, F32) for c in uv)
        lead = np.broadcast_shapes(u0.shape, v0.shape, lod.shape)
    else:
        a = np.asarray(uv, F32)
        u0, v0 = a[..., 0], a[..., 1]
        lead = np.broadcast_shapes(a.shape[:-1], lod.shape)
        if a.ndim == 2 and a.shape == lead + (2,) and a.flags.c_contiguous:
            pairs = a
    data = tex._data
    q = data.level_count() - 1
    n = int(np.prod(lead)) if lead else 1
    u, ku = _lane_array(u0, lead, n)
    v, kv = _lane_array(v0, lead, n)
    key = (ku and isinstance(uv, tuple), kv and isinstance(uv, tuple))
    filt, wrap = tex.filter, tex.wrap

    def lanes(idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """u and v of the lanes `idx`: one gather of 8-byte rows where the coordinates are an
        (n, 2) array (twice as fast as two 4-byte gathers from its strided columns)."""
        if pairs is None:
            return u[idx], v[idx]
        g = _take_lanes(pairs, idx)
        return g[:, 0], g[:, 1]

    # The lanes to read: all, or (masked, few enough active) the active ones only, which the
    # caller merges under the same mask; the other lanes then read 0.
    m = None if mask is None else np.asarray(mask)
    if m is not None and (m.shape != (n,) or n < _COLUMNS_MIN or np.count_nonzero(m) > _MASKED_SHARE * n):
        m = None

    if lod.size == 1 or q == 0:  # one LOD for every lane: at most two levels, no grouping
        k0a, k1a, fa = _mip_weights(lod.reshape(-1)[:1], q, filt)
        k0, k1, f = int(k0a[0]), int(k1a[0]), F32(fa[0])
        sel = None if m is None else np.flatnonzero(m)

        def fetch(chans: tuple[int, ...]) -> np.ndarray:
            gu, gv = (u, v) if sel is None else lanes(sel)
            gkey = key if sel is None else (False, False)
            a = _filter_level(data, k0, gu, gv, filt, wrap, chans, gkey)
            if f > 0 and k1 != k0:
                b = _filter_level(data, k1, gu, gv, filt, wrap, chans, gkey)
                a = a * (_ONE - f) + b * f
            if sel is None:
                return a
            out = np.zeros((n,) + a.shape[1:], F32)
            _put_lanes(out, sel, a)
            return out

        return _assemble(lead, want, scalar, tex.channels, fetch)

    groups = _lod_plan(lod, lead, n, q, filt)
    if m is not None:
        groups = _masked_groups(groups, m)

    def fetch_lanes(chans: tuple[int, ...]) -> np.ndarray:
        # Each group of lanes (one pair of levels) filters its own lanes only:
        # s0 * (1 - f) + s1 * f, or s0 where the LOD is whole.
        shape = (n,) if len(chans) == 1 else (n, len(chans))
        out = np.empty(shape, F32) if m is None else np.zeros(shape, F32)
        for grp in groups:
            idx = grp.idx
            gu, gv = (u, v) if idx is None else lanes(idx)
            gkey = key if idx is None else (False, False)
            s = _filter_level(data, grp.k0, gu, gv, filt, wrap, chans, gkey)
            if grp.k1 != grp.k0:
                g, f = (grp.g, grp.f) if len(chans) == 1 else (grp.g[:, None], grp.f[:, None])
                s *= g
                t = _filter_level(data, grp.k1, gu, gv, filt, wrap, chans, gkey)
                t *= f
                s += t
                del t
            if idx is None:
                return s
            _put_lanes(out, idx, s)
        return out

    return _assemble(lead, want, scalar, tex.channels, fetch_lanes)


def _masked_groups(groups: list[_LodGroup], m: np.ndarray) -> list[_LodGroup]:
    """The groups restricted to the lanes where `m` holds (lane order kept; a group's weights
    are its own elements, so the same bits). Never `idx=None`: some lanes are left out."""
    out = []
    for grp in groups:
        if grp.idx is None:
            sel = np.flatnonzero(m)
            f = grp.f if grp.f is None else grp.f[sel]
        else:
            keep = m[grp.idx]
            sel = grp.idx[keep]
            f = grp.f if grp.f is None else grp.f[keep]
        if sel.size:
            out.append(_LodGroup(grp.k0, grp.k1, sel, None if f is None else _ONE - f, f))
    return out


@dataclass(frozen=True)
class _LodGroup:
    """The lanes `idx` (None: every lane) whose LOD reads levels k0 and k1 (k1 == k0: one
    level), with their weights `g = 1 - f` and `f`."""

    k0: int
    k1: int
    idx: np.ndarray | None
    g: np.ndarray | None
    f: np.ndarray | None


def _lod_groups(lod_l: np.ndarray, q: int, filt: str) -> list[_LodGroup]:
    """The lanes of each pair of levels, in increasing pair order and increasing lane order
    within a pair. A pair is (k0, k0) or (k0, k0 + 1), so `2 * k0 + (f > 0)` names it; one
    stable sort of those keys (spatially coherent LODs make it nearly a merge of runs) and a
    split replace a compare-and-flatnonzero pass per pair (about half the time at 1M lanes)."""
    n = lod_l.shape[0]
    if n == 0:
        return []
    key, f = _level_weight(lod_l, q, filt)
    key <<= 1
    if f is not None:
        key |= f > 0
    lo, hi = int(key.min()), int(key.max())
    if lo == hi:  # one pair for every lane: no lane lists
        a, b = lo >> 1, (lo >> 1) + (lo & 1)
        return [_LodGroup(a, b, None, None, None) if a == b else _LodGroup(a, b, None, _ONE - f, f)]
    order = np.argsort(key, kind="stable")
    bounds = np.searchsorted(key[order], np.arange(lo, hi + 2, dtype=np.int32))
    groups = []
    for c in range(lo, hi + 1):
        s, e = int(bounds[c - lo]), int(bounds[c - lo + 1])
        if s == e:
            continue
        a, b = c >> 1, (c >> 1) + (c & 1)
        idx = order[s:e]
        if a == b:
            groups.append(_LodGroup(a, b, idx, None, None))
        else:
            fg = f[idx]  # type: ignore[index]
            groups.append(_LodGroup(a, b, idx, _ONE - fg, fg))
    return groups


def _lod_plan(lod: np.ndarray, lead: tuple[int, ...], n: int, q: int, filt: str) -> list[_LodGroup]:
    """The lane groups of a per-lane LOD, computed once per LOD array and invocation: arrays
    are never written in place once bound, so the same array object (checked through a weak
    reference, forgotten when it dies) has the same groups. A loop-invariant LOD is grouped
    once, not at every read (and once more after each `LoopLanes` compaction, which gathers it)."""
    if lod.shape != lead or lod.ndim != 1:
        return _lod_groups(np.broadcast_to(lod, lead).reshape(n), q, filt)
    return _per_array(lod, ("lod", q, filt), lambda: _lod_groups(lod, q, filt))


def sample_lod(tex: Texture, uv: Any, lod: Any, swizzle: str | None = None, mask: Any = None) -> np.ndarray:
    """`sample_lod(t, uv, lod) -> vec4` with an explicit LOD; `swizzle="r"` etc. reads only
    those channels (what `.r` of the result would be, without sampling the rest). `uv` may be
    a `(u, v)` pair of lane arrays: then each axis' texel indices and weights are computed
    once per array and invocation (a loop reading many rows at one x converts x once).
    `mask`: the lanes whose values are used (the caller merges the result under it); where at
    most `_MASKED_SHARE` of the lanes are active, only those are read and the others are 0."""
    return _sample(tex, uv, lod, swizzle, mask)


def _implicit_lod(tex: Texture, uv: np.ndarray) -> Any:
    """log2 of the larger screen-space footprint, per 2x2 quad (like GPUs and llvmpipe: the
    quad's top-left based differences, one LOD for its four pixels)."""
    g, a = _grid_view(uv)
    if a is None:
        return _ZERO  # no grid or lane-uniform uv: zero derivatives -> level 0
    dx = _ddx_grid(a)
    dy = _ddy_grid(a)
    h, w = a.shape[0], a.shape[1]
    h2, w2 = h - h % 2, w - w % 2
    dx[1:h2:2] = dx[0:h2:2]  # a quad's bottom row uses its top row's x-difference
    dy[:, 1:w2:2] = dy[:, 0:w2:2]  # and its right column the left column's y-difference
    size = np.array([tex.shape[1], tex.shape[0]], F32)
    dx *= size
    dy *= size
    rho = np.maximum(np.sqrt(dot(dx, dx)), np.sqrt(dot(dy, dy)))
    return np.log2(rho).reshape(uv.shape[:-1])


def sample(tex: Texture, uv: Any, swizzle: str | None = None) -> np.ndarray:
    """`sample(t, uv) -> vec4` with the implicit LOD of the fragment grid (level 0 on flat lanes)."""
    uv = np.asarray(uv, F32)
    return _sample(tex, uv, _implicit_lod(tex, uv), swizzle)


def texel_fetch(tex: Texture, coord: Any, lod: Any, swizzle: str | None = None) -> np.ndarray:
    """`texel_fetch(t, ivec2, lod) -> vec4`: one texel, no filtering; out-of-range levels and
    coordinates clamp (WGSL's robust `textureLoad`; GLSL leaves them undefined)."""
    coord = np.asarray(coord)
    lod = np.asarray(lod)
    want, scalar = _parse_swizzle(swizzle)
    data = tex._data
    q = data.level_count() - 1
    lead = np.broadcast_shapes(coord.shape[:-1], lod.shape)
    n = int(np.prod(lead)) if lead else 1
    x = np.broadcast_to(coord[..., 0], lead).reshape(n).astype(np.intp)
    y = np.broadcast_to(coord[..., 1], lead).reshape(n).astype(np.intp)
    levels = np.clip(np.broadcast_to(lod, lead).reshape(n).astype(np.intp), 0, q)

    def fetch(chans: tuple[int, ...]) -> np.ndarray:
        out = np.zeros((n,) if len(chans) == 1 else (n, len(chans)), F32)
        for k in np.unique(levels):
            k = int(k)
            idx = slice(None) if levels.size == 1 or bool((levels == k).all()) else np.flatnonzero(levels == k)
            h, w = data.level_shape(k)
            fi = np.clip(y[idx], 0, h - 1) * w + np.clip(x[idx], 0, w - 1)
            out[idx] = _take(data, k, fi, chans)
        return out

    return _assemble(lead, want, scalar, tex.channels, fetch)


def texture_size(tex: Texture, lod: Any) -> np.ndarray:
    """`texture_size(t, lod) -> ivec2` = (width, height) of level `lod` (clamped)."""
    data = tex._data
    q = data.level_count() - 1
    sizes = np.array([data.level_shape(k)[::-1] for k in range(q + 1)], I32)
    k = np.clip(np.asarray(lod).astype(np.intp), 0, q)
    out = sizes[k]
    return out[None, :] if out.ndim == 1 else out


# ---------------------------------------------------------------------------------------------
# Entry-point plumbing (used by the generated wrappers)


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def lane_count(n: int | None, grid: tuple[int, ...] | None, *inputs: Any) -> int:
    """N: explicit, else the grid's size, else the leading axis of the first given input."""
    if n is not None:
        return int(n)
    if grid is not None:
        return int(np.prod(grid))
    for x in inputs:
        if x is not None:
            s = np.shape(x)
            if not s:
                raise ShaderInputError("stage inputs need a leading invocation axis (N, ...)")
            return int(s[0])
    return 1


def check_kind(value: np.ndarray, type_name: str, kind: str, what: str, lenient: bool = False) -> None:
    """Refuse a dtype of another kind (`lenient`, for uniforms: integers for a float, and an
    integer of either signedness for an int or uint, whose range `check_range` then checks)."""
    ok = value.dtype.kind == _KIND_CHARS[kind]
    if not ok and lenient and kind == "float" and value.dtype.kind in "iu":
        ok = True
    if not ok and lenient and kind in ("int", "uint") and value.dtype.kind in "iu":
        ok = True
    if not ok:
        raise ShaderInputError(f"{what}: expected {type_name} ({kind} components), got dtype {value.dtype}")


INT_RANGES: dict[str, tuple[int, int]] = {"int": (-(2**31), 2**31 - 1), "uint": (0, 2**32 - 1)}


@functools.lru_cache(maxsize=64)
def _dtype_fits(dtype: np.dtype, kind: str) -> bool:
    """Every value of integer `dtype` fits `kind` (no need to look at the values)."""
    info = np.iinfo(dtype)
    lo, hi = INT_RANGES[kind]
    return bool(info.min >= lo and info.max <= hi)


def check_range(value: np.ndarray, type_name: str, kind: str, what: str) -> None:
    """Refuse integers that don't fit the 32-bit `kind` (a cast would wrap them silently)."""
    if kind not in INT_RANGES or value.size == 0:
        return
    lo, hi = INT_RANGES[kind]
    if value.dtype.kind == "O":  # Python ints beyond int64
        items = value.ravel().tolist()
        if not all(isinstance(x, int) and not isinstance(x, bool) for x in items):
            return  # not integers: check_kind says so
        bad = next((x for x in items if not lo <= x <= hi), None)
    elif value.dtype.kind in "iu":
        if _dtype_fits(value.dtype, kind):
            return
        mn, mx = int(value.min()), int(value.max())
        bad = mn if mn < lo else mx if mx > hi else None
    else:
        return
    if bad is not None:
        raise ShaderInputError(f"{what} ({type_name}): {bad} does not fit a 32-bit {kind} ({lo} .. {hi})")


def as_array(value: Any, what: str) -> np.ndarray:
    """`np.asarray(value)`, with a ragged or non-numeric nesting reported against `what`."""
    try:
        return np.asarray(value)
    except (ValueError, TypeError, OverflowError) as exc:
        detail = str(exc).split(". ")[0]
        raise ShaderInputError(f"{what}: expected an array of numbers, got {type(value).__name__} ({detail})") from None


def as_input(value: Any, name: str, type_name: str, kind: str, shape: tuple[int, ...], n: int) -> np.ndarray:
    """A stage-input field as an exact-dtype `(n,) + shape` array, or a clear error."""
    if value is None:
        raise ShaderInputError(f"missing stage input {name!r} ({type_name}, shape {_shape_text((n,) + shape)})")
    a = as_array(value, f"stage input {name!r}")
    check_range(a, type_name, kind, f"stage input {name!r}")
    check_kind(a, type_name, kind, f"stage input {name!r}")
    want = (n,) + shape
    if a.shape != want:
        raise ShaderInputError(
            f"stage input {name!r} ({type_name}): expected shape {_shape_text(want)}, got {_shape_text(a.shape)}"
        )
    return np.ascontiguousarray(a, dtype=DTYPES[kind])


def as_uniform(value: Any, name: str, type_name: str, kind: str, shape: tuple[int, ...]) -> np.ndarray:
    """A uniform field as an exact-dtype `(1,) + shape` array (one value for every lane)."""
    a = as_array(value, f"uniform {name!r}")
    check_range(a, type_name, kind, f"uniform {name!r}")
    check_kind(a, type_name, kind, f"uniform {name!r}", lenient=True)
    if a.shape == (1,) + shape:
        a = a[0]
    if a.shape != shape:
        raise ShaderInputError(
            f"uniform {name!r} ({type_name}): expected shape {_shape_text(shape)}, got {_shape_text(a.shape)}"
        )
    return np.array(a, dtype=DTYPES[kind])[None, ...]


def uniform_block(cls: type, value: Any, spec: dict[str, Any], fields: dict[str, Any] | None = None) -> Any:
    """An instance of the uniform-block struct `cls` from a dict (missing fields take their
    declared defaults), an instance of `cls`, and/or per-field keyword values."""
    given: dict[str, Any] = {}
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        given.update(value._asdict())
    elif value is not None:
        if not isinstance(value, dict):
            raise ShaderInputError(f"uniform block {spec['block']!r}: expected a dict of fields, got {type(value)}")
        given.update(value)
    for k, v in (fields or {}).items():
        if k in spec["fields"]:
            given[k] = v
    unknown = sorted(set(given) - set(spec["fields"]), key=str)
    if unknown:
        raise ShaderInputError(
            f"uniform block {spec['block']!r} has no field {unknown[0]!r}; fields: {', '.join(spec['fields'])}"
        )
    vals = {}
    for fname, f in spec["fields"].items():
        # a declared default is exact already: give it its dtype (a Python 3 is not an int64 uint)
        v = given[fname] if fname in given else np.array(f["default"], dtype=DTYPES[f["kind"]])
        vals[fname] = as_uniform(v, fname, f["type"], f["kind"], tuple(f["shape"]))
    return cls(**vals)


def frag_position(value: Any, n: int, grid: tuple[int, int] | None) -> np.ndarray:
    """The fragment `position` builtin: pixel centre `(x + 0.5, y + 0.5)` with y counting from
    row 0, z = 0.5, w = 1. Flat lanes count as one row of N pixels unless given explicitly."""
    if value is not None:
        return as_input(value, "position", "vec4", "float", (4,), n)
    h, w = (int(grid[0]), int(grid[1])) if grid is not None else (1, n)
    if h * w != n:
        raise ShaderInputError(f"grid {h}x{w} does not match {n} invocations")
    out = np.empty((n, 4), F32)
    out[:, 0] = np.tile(np.arange(w, dtype=F32) + F32(0.5), h)
    out[:, 1] = np.repeat(np.arange(h, dtype=F32) + F32(0.5), w)
    out[:, 2] = 0.5
    out[:, 3] = 1.0
    return out


def compute_builtin(name: str, grid: tuple[int, int, int] | None, workgroup_size: tuple[int, int, int]) -> np.ndarray:
    """A compute builtin for every invocation of the dispatch `grid = (X, Y, Z)` invocations,
    lanes ordered by `gid.x + gid.y * X + gid.z * X * Y`."""
    if grid is None:
        raise ShaderInputError("a compute entry needs grid=(X, Y, Z)")
    gx, gy, gz = (int(g) for g in grid)
    z, y, x = np.meshgrid(np.arange(gz), np.arange(gy), np.arange(gx), indexing="ij")
    gid = np.stack([x.reshape(-1), y.reshape(-1), z.reshape(-1)], axis=-1).astype(U32)
    wgs = np.array(workgroup_size, U32)
    if name == "global_invocation_id":
        return gid
    if name == "local_invocation_id":
        return gid % wgs
    if name == "workgroup_id":
        return gid // wgs
    if name == "num_workgroups":
        return np.broadcast_to(np.array([gx, gy, gz], U32) // wgs, gid.shape).copy()
    if name == "local_invocation_index":
        lid = gid % wgs
        return (lid[:, 0] + lid[:, 1] * wgs[0] + lid[:, 2] * wgs[0] * wgs[1]).astype(U32)
    raise ShaderInputError(f"unknown compute builtin {name!r}")


def vertex_builtin(name: str, n: int, kind: str) -> np.ndarray:
    """`vertex_index` (the lane index) and `instance_index` (0) for vertex entries."""
    if name == "vertex_index":
        return np.arange(n, dtype=DTYPES[kind])
    if name == "instance_index":
        return np.zeros(n, DTYPES[kind])
    raise ShaderInputError(f"unknown vertex builtin {name!r}")


def lanes_out(value: Any, n: int) -> np.ndarray:
    """An output broadcast to exactly N lanes, contiguous: `(N,)` for scalars, `(N,) + shape`."""
    a = np.asarray(value)
    trailing = a.shape[1:] if a.ndim >= 2 else ()
    want = (n,) + trailing
    if a.shape == want:
        return np.ascontiguousarray(a)
    return np.ascontiguousarray(np.broadcast_to(a, want))


def check_uniform_keywords(entry: str, given: dict[str, Any], known: tuple[str, ...]) -> None:
    """Extra keywords of an entry wrapper must be uniform field names."""
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ShaderInputError(
            f"entry {entry!r} has no stage input or uniform field {unknown[0]!r}"
            + (f"; uniform fields: {', '.join(known)}" if known else "")
        )


# ---------------------------------------------------------------------------------------------
# Loop compaction


def _lane_items(a: np.ndarray) -> np.ndarray | None:
    """A C-contiguous `(n, ...)` array as an `(n,)` view with one item per lane (4- and
    8-byte lanes as unsigned words, others as opaque bytes), or None."""
    if a.ndim < 2 or not a.flags.c_contiguous or a.shape[0] == 0:
        return None
    size = a.itemsize * (a.size // a.shape[0])
    if size == 0:
        return None
    item = np.uint32 if size == 4 else np.uint64 if size == 8 else np.dtype((np.void, size))
    return a.reshape(a.shape[0], -1).view(item).reshape(a.shape[0])


def _take_lanes(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """`a[idx]` of lane indices: vectors and matrices as one item per lane (NumPy's 2-D fancy
    index is ~10x slower than a 1-D gather of the same bytes: 11.6 against 0.6 ms for 512K
    vec2 lanes)."""
    items = _lane_items(a)
    if items is None:
        return a[idx]
    return items.take(idx).view(a.dtype).reshape(idx.shape + a.shape[1:])


def _put_lanes(out: np.ndarray, idx: np.ndarray, v: np.ndarray) -> None:
    """`out[idx] = v` of lane indices, one item per lane where both are contiguous."""
    dst = _lane_items(out)
    src = _lane_items(v) if dst is not None and v.shape == idx.shape + out.shape[1:] and v.dtype == out.dtype else None
    if src is None:
        out[idx] = v
    else:
        dst[idx] = src


def _gather(v: Any, keep: np.ndarray, size: int) -> Any:
    if isinstance(v, (list, tuple)):  # a struct (NamedTuple), or a hoisted table: a list of tuples
        parts = [_gather(x, keep, size) for x in v]
        return parts if type(v) is list else tuple(parts) if type(v) is tuple else type(v)(*parts)
    if np.ndim(v) >= 1 and np.shape(v)[0] == size:
        return _take_lanes(v, keep) if type(v) is np.ndarray else v[keep]
    return v  # lane-uniform: the same for the lanes that stay


def _owned(full: Any, n: int) -> Any:
    """A writable (N, ...) copy of `full` (which may be lane-uniform or shared)."""
    if isinstance(full, tuple):
        return type(full)(*(_owned(x, n) for x in full))
    a = np.asarray(full)
    trailing = a.shape[1:] if a.ndim >= 2 else ()
    return np.array(np.broadcast_to(a, (n,) + trailing))


def _scatter(full: Any, idx: np.ndarray, v: Any) -> None:
    if isinstance(full, tuple):
        for f, x in zip(full, v, strict=True):
            _scatter(f, idx, x)
        return
    if type(full) is np.ndarray and type(v) is np.ndarray:
        _put_lanes(full, idx, v)
    else:
        full[idx] = v


class LoopLanes:
    """Lets a masked loop continue on its active lanes only.

    Once at most half of the lanes are still active (and there are at least `MIN_LANES`),
    `compact` gathers the loop mask and every value the body uses to the active lanes; later
    compactions narrow further. `expand` scatters the values the body wrote back into full
    `(N, ...)` arrays (the lanes that left keep what they had), `restore` gives back the
    read-only values. Without a compaction both return their arguments unchanged.
    """

    MIN_LANES = 4096

    def __init__(self) -> None:
        self.idx: np.ndarray | None = None
        self.n = 0
        self.full_w: list[Any] = []
        self.full_r: tuple[Any, ...] = ()
        self.owned: list[bool] = []

    def worth_compacting(self, mask: Any) -> bool:
        m = np.asarray(mask)
        if m.ndim == 0 or m.shape[0] < self.MIN_LANES:
            return False
        return 2 * int(np.count_nonzero(m)) <= m.shape[0]

    def _store(self, j: int, v: Any) -> None:
        if not self.owned[j]:
            self.full_w[j] = _owned(self.full_w[j], self.n)
            self.owned[j] = True
        _scatter(self.full_w[j], self.idx, v)  # type: ignore[arg-type]

    def compact(
        self, mask: np.ndarray, written: tuple[Any, ...], read: tuple[Any, ...]
    ) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        size = mask.shape[0]
        keep = np.flatnonzero(mask)
        if self.idx is None:
            self.n = size
            self.full_w = list(written)
            self.owned = [False] * len(written)
            self.full_r = read
            self.idx = keep
        else:
            for j, v in enumerate(written):  # every current lane, including those leaving now
                self._store(j, v)
            self.idx = self.idx[keep]
        out_w = tuple(_gather(v, keep, size) for v in (mask, *written))
        out_r = tuple(_gather(v, keep, size) for v in read)
        return out_w, out_r

    def expand(self, written: tuple[Any, ...]) -> tuple[Any, ...]:
        if self.idx is None:
            return written
        for j, v in enumerate(written):
            self._store(j, v)
        return tuple(self.full_w)

    def restore(self, read: tuple[Any, ...]) -> tuple[Any, ...]:
        return read if self.idx is None else self.full_r
