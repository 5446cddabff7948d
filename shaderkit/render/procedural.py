"""Procedural textures for scenes (`textures = { name = "procedural:NAME" }`), all tileable.

Every generator is deterministic (fixed seeds) and returns float32 `(H, W, C)` in [0, 1] with
row 0 at v = 0, the runtime's texture convention. Tileable matters: parallax rays and the melt's
noise lookups wrap into the neighbouring tile, and a seam would show as a crack.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

__all__ = ["GENERATORS", "procedural"]

SIZE = 256


def _lattice_noise(size: int, period: int, rng: np.random.Generator) -> np.ndarray:
    """Value noise on a `period`-cell lattice that wraps, smoothstep-interpolated."""
    grid = rng.random((period, period))
    t = np.arange(size) * period / size
    i0 = np.floor(t).astype(int)
    f = t - i0
    f = f * f * (3 - 2 * f)
    i1 = (i0 + 1) % period
    i0 %= period
    # separable: along x first (rows of the lattice), then along y
    rows = grid[:, i0] * (1 - f)[None, :] + grid[:, i1] * f[None, :]
    return rows[i0] * (1 - f)[:, None] + rows[i1] * f[:, None]


def fbm(size: int = SIZE, base: int = 4, octaves: int = 5, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    total = np.zeros((size, size))
    amp, norm = 1.0, 0.0
    for k in range(octaves):
        total += _lattice_noise(size, base * 2**k, rng) * amp
        norm += amp
        amp *= 0.5
    out = total / norm
    return (out - out.min()) / max(out.max() - out.min(), 1e-9)


def _noise() -> np.ndarray:
    return fbm()[..., None]


def _checker(n: int = 8) -> np.ndarray:
    i = (np.arange(SIZE) * n // SIZE) % 2
    c = np.where((i[:, None] + i[None, :]) % 2 == 0, 0.85, 0.25)
    return np.repeat(c[..., None], 3, axis=2)


def _tile_field(n: int = 2, grout: float = 0.035, bevel: float = 0.06) -> tuple[np.ndarray, np.ndarray]:
    """(height, tile id) of an `n` x `n` grid of square tiles with rounded bevels."""
    t = (np.arange(SIZE) + 0.5) / SIZE * n
    cell = np.floor(t).astype(int)
    f = t - cell
    edge = np.minimum(f, 1 - f)  # distance to the cell border, in tiles
    d = np.minimum(edge[:, None], edge[None, :])
    h = np.clip((d - grout) / bevel, 0.0, 1.0)
    h = np.sqrt(h * (2 - h))  # a rounded (quarter-circle) bevel
    return h, cell[:, None] * n + cell[None, :]


def _tiles() -> np.ndarray:
    """Height map: bevelled floor tiles (1 = top), grout at 0, a little wear on the tops."""
    h, _ = _tile_field()
    wear = fbm(base=8, octaves=4, seed=5)
    return (h * (0.92 + 0.08 * wear))[..., None]


def _tiles_color() -> np.ndarray:
    """Albedo matching `tiles`: two tones of worn lab-floor tiles, dark grout."""
    h, cell = _tile_field()
    rng = np.random.default_rng(3)
    tone = rng.uniform(0.85, 1.0, cell.max() + 1)[cell]
    dirt = fbm(base=8, octaves=5, seed=9)
    base = np.array([0.62, 0.66, 0.68])[None, None, :] * (tone * (0.85 + 0.15 * dirt))[..., None]
    grout = np.array([0.12, 0.12, 0.13])
    w = np.clip(h * 3.0, 0.0, 1.0)[..., None]
    return base * w + grout * (1 - w)


def _panels() -> np.ndarray:
    """Wall albedo: large pale panels with thin seams and faint grime."""
    h, _ = _tile_field(n=2, grout=0.008, bevel=0.01)
    grime = fbm(base=4, octaves=5, seed=11)
    col = np.array([0.72, 0.75, 0.78])[None, None, :] * (0.9 + 0.1 * grime)[..., None]
    return col * (0.55 + 0.45 * h[..., None])


def _white() -> np.ndarray:
    return np.ones((4, 4, 3))


GENERATORS: dict[str, Callable[[], np.ndarray]] = {
    "noise": _noise,
    "checker": _checker,
    "tiles": _tiles,
    "tiles_color": _tiles_color,
    "panels": _panels,
    "white": _white,
}


@cache
def procedural(name: str) -> np.ndarray:
    """The texture `procedural:<name>` (cached: generators are pure)."""
    img = np.ascontiguousarray(GENERATORS[name](), np.float32)
    img.setflags(write=False)
    return img
