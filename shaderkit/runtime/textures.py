"""Texture data shared by every runtime: the mip chain all backends sample.

The GL and WebGPU runtimes upload exactly the levels `mip_chain` returns, and the NumPy
sampler (`shaderkit.runtime.npshader`) reads the same arrays, so the three agree on every
level bit for bit; only the filtering arithmetic differs between drivers.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mip_chain", "mip_level_count"]


def mip_level_count(width: int, height: int) -> int:
    """Levels of a full chain down to 1x1 when each step halves with floor (`floor(log2(max)) + 1`)."""
    return int(max(width, height)).bit_length()


def _half(level: np.ndarray) -> np.ndarray:
    """One 2x2 box-filter step; an odd size drops its last row/column (floor), size 1 stays 1."""
    h, w = level.shape[0], level.shape[1]
    nh, nw = max(1, h // 2), max(1, w // 2)
    if h > 1 and w > 1:
        # ((a + b) + c) + d in float32, then the exact * 0.25: one fixed order so every
        # caller (and every runtime uploading this chain) gets identical bits.
        s = level[0 : 2 * nh : 2, 0 : 2 * nw : 2] + level[1 : 2 * nh : 2, 0 : 2 * nw : 2]
        s += level[0 : 2 * nh : 2, 1 : 2 * nw : 2]
        s += level[1 : 2 * nh : 2, 1 : 2 * nw : 2]
        s *= np.float32(0.25)
        return s
    if h > 1:  # a column: only the vertical pair
        s = level[0 : 2 * nh : 2] + level[1 : 2 * nh : 2]
    else:  # a row
        s = level[:, 0 : 2 * nw : 2] + level[:, 1 : 2 * nw : 2]
    s *= np.float32(0.5)
    return s


def mip_chain(img: np.ndarray) -> list[np.ndarray]:
    """The full mip chain of `img` (`(H, W, C)` or `(H, W)`), level 0 first, as float32.

    Each level is a 2x2 box filter of the previous one; odd sizes floor (the last row or
    column of an odd level does not contribute), a dimension of 1 stays 1, down to 1x1.
    Level 0 is a float32 copy of `img`; every level is C-contiguous and keeps `img`'s ndim.
    """
    a = np.asarray(img)
    if a.ndim not in (2, 3):
        raise ValueError(f"mip_chain expects an (H, W) or (H, W, C) image, got shape {a.shape}")
    if a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"mip_chain expects a non-empty image, got shape {a.shape}")
    levels = [np.array(a, dtype=np.float32, order="C", copy=True)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        levels.append(np.ascontiguousarray(_half(levels[-1])))
    return levels
