"""Comparing two pictures: difference statistics and a heat map (for golden tests, the GL /
WebGPU comparison in docs/render.md, and the benchmark)."""

from __future__ import annotations

import numpy as np

__all__ = ["diff_stats", "heat_map"]

# a few stops of a perceptual ramp (black -> purple -> orange -> yellow -> white)
_RAMP = np.array([[0, 0, 0], [40, 10, 90], [150, 30, 110], [230, 90, 40], [250, 200, 40], [255, 255, 255]],
                 np.float64)


def diff_stats(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Per-pixel max-over-channels absolute difference of two RGB8 pictures, in 0..255 units."""
    if a.shape != b.shape:
        raise ValueError(f"pictures differ in shape: {a.shape} vs {b.shape}")
    d = np.abs(a[..., :3].astype(np.int16) - b[..., :3].astype(np.int16)).max(axis=-1)
    return {"max": float(d.max()), "mean": float(d.mean()), "p99": float(np.percentile(d, 99)),
            "over_16": float((d > 16).mean())}


def heat_map(a: np.ndarray, b: np.ndarray, full_scale: float = 32.0) -> np.ndarray:
    """RGB8 heat map of |a - b|: black where equal, white at `full_scale` (0..255 units) or more."""
    d = np.abs(a[..., :3].astype(np.float64) - b[..., :3].astype(np.float64)).max(axis=-1)
    x = np.clip(d / full_scale, 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(x.astype(int), len(_RAMP) - 2)
    f = (x - i)[..., None]
    return (_RAMP[i] * (1 - f) + _RAMP[i + 1] * f).astype(np.uint8)
