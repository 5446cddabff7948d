"""Helpers for unit-testing effects: standard inputs, procedural textures and float comparisons.

    from shaderkit.testing import assert_close, uv_grid, value_noise
    out = shaderkit.load("crt.py").run("crt", inputs={"uv": uv_grid(64, 64)},
                                       textures={"screen": value_noise(64, 64)})
    assert_close(out["color"][..., 3], 1.0)
"""

from __future__ import annotations

import numpy as np

from shaderkit import meshes


def uv_grid(h: int, w: int) -> np.ndarray:
    """`(h, w, 2)` float32 texture coordinates of pixel centres; row 0 is v = 0.5 / h (bottom)."""
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    return np.stack([u, v], -1).astype(np.float32)


def clip_grid(h: int, w: int) -> np.ndarray:
    """`(h, w, 2)` clip-space xy of pixel centres, in [-1, 1] (the full-screen quad's positions)."""
    return (uv_grid(h, w) * 2.0 - 1.0).astype(np.float32)


def sphere(rings: int = 16, segments: int = 32, radius: float = 1.0) -> dict[str, np.ndarray]:
    """A UV sphere's vertex attributes (`position`, `normal`, `uv`, `tangent`, `indices`)."""
    return meshes.uv_sphere(rings, segments, radius)


def checker(h: int = 64, w: int = 64, squares: int = 8) -> np.ndarray:
    """A tileable black/white checkerboard, `(h, w, 4)` float32, alpha 1."""
    y, x = np.mgrid[0:h, 0:w]
    c = (((x * squares) // w + (y * squares) // h) % 2).astype(np.float32)
    return np.stack([c, c, c, np.ones_like(c)], -1)


def gradient(h: int = 64, w: int = 64) -> np.ndarray:
    """Red rises with u, green with v, blue constant 0.25: shows orientation at a glance."""
    uv = uv_grid(h, w)
    return np.concatenate([uv, np.full((h, w, 1), 0.25, np.float32), np.ones((h, w, 1), np.float32)], -1)


def value_noise(h: int = 64, w: int = 64, seed: int = 0, octaves: int = 4, channels: int = 4) -> np.ndarray:
    """Tileable fractal value noise in [0, 1], `(h, w, channels)` float32 (alpha 1 when 4 channels)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((h, w, channels), np.float64)
    total = 0.0
    for o in range(octaves):
        cells = 4 * 2**o
        lattice = rng.random((cells, cells, channels))
        y = (np.arange(h) + 0.5) / h * cells
        x = (np.arange(w) + 0.5) / w * cells
        y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
        fy, fx = y - y0, x - x0
        fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
        y1, x1 = (y0 + 1) % cells, (x0 + 1) % cells
        y0, x0 = y0 % cells, x0 % cells
        a = lattice[y0][:, x0] * (1 - fx)[None, :, None] + lattice[y0][:, x1] * fx[None, :, None]
        b = lattice[y1][:, x0] * (1 - fx)[None, :, None] + lattice[y1][:, x1] * fx[None, :, None]
        amp = 0.5**o
        out += amp * (a * (1 - fy)[:, None, None] + b * fy[:, None, None])
        total += amp
    out /= total
    if channels == 4:
        out[..., 3] = 1.0
    return out.astype(np.float32)


def ulp_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How many float32 steps apart `a` and `b` are, element-wise (int64)."""
    ia = np.asarray(a, np.float32).view(np.int32).astype(np.int64)
    ib = np.asarray(b, np.float32).view(np.int32).astype(np.int64)
    # map the sign-magnitude bit patterns onto one monotonic integer line
    ia = np.where(ia < 0, -(1 << 31) - ia, ia)
    ib = np.where(ib < 0, -(1 << 31) - ib, ib)
    return np.abs(ia - ib)


def assert_close(actual, expected, atol: float = 1e-5, rtol: float = 0.0, ulp: int | None = None,
                 name: str = "value") -> None:
    """Assert `actual` matches `expected` like a GPU result should.

    Shapes must agree exactly (no broadcasting of `actual`; `expected` may be a scalar). An
    element passes when `|a - e| <= atol + rtol * |e|`, or when it is within `ulp` float32
    steps. NaN and Inf never pass as numbers: they must sit at the same places in both.
    """
    a = np.asarray(actual)
    exp = np.asarray(expected)
    if exp.ndim and exp.shape != a.shape:
        raise AssertionError(f"{name}: shape {a.shape} != expected {exp.shape}")
    e = np.broadcast_to(exp, a.shape)
    if a.dtype.kind in "biu":
        bad = a != e
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise AssertionError(
                f"{name}: {int(bad.sum())} of {a.size} differ; first at {idx}: {a[idx]} != {e[idx]}")
        return
    af, ef = a.astype(np.float64), e.astype(np.float64)
    fin_a, fin_e = np.isfinite(af), np.isfinite(ef)
    same_special = (np.isnan(af) & np.isnan(ef)) | (np.isinf(af) & (af == ef))
    if ((~fin_a | ~fin_e) & ~same_special).any():
        where = tuple(int(i) for i in np.argwhere((~fin_a | ~fin_e) & ~same_special)[0])
        raise AssertionError(f"{name}: NaN/Inf where the other has a number (first at {where}: "
                             f"{af[where]!r} vs {ef[where]!r})")
    af, ef = np.where(fin_a, af, 0.0), np.where(fin_e, ef, 0.0)
    err = np.abs(af - ef)
    ok = err <= atol + rtol * np.abs(ef)
    if ulp is not None:
        ok |= ulp_diff(a.astype(np.float32), e.astype(np.float32)) <= ulp
    if not ok.all():
        bad = np.argwhere(~ok)
        idx = tuple(int(i) for i in bad[0])
        worst = tuple(int(i) for i in np.unravel_index(np.argmax(np.where(ok, 0, err)), err.shape))
        raise AssertionError(
            f"{name}: {len(bad)} of {a.size} elements differ by more than atol={atol}"
            + (f", ulp={ulp}" if ulp is not None else "")
            + f"; max error {err[worst]:.3g} at {worst} ({af[worst]!r} vs {ef[worst]!r}); first at {idx}"
        )
