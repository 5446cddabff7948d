"""`library/crt.py`'s `crt_fs` (MASK=2, CURVED=True) written by hand in vectorised NumPy.

The same arithmetic as the effect, operation for operation in float32 (so the results agree
to the last bit or so), written the way one would write it without a compiler:

- only the lanes inside the warped screen are computed (the others are black);
- the five columns' horizontal texel coordinates and Gaussian weights and the three rows'
  vertical coordinates are computed once each (the effect's `scanline` recomputes the
  column weights for every row: the same numbers; `hoist=False` keeps that structure), and the 15
  texels are gathered from a contiguous RGB copy of the picture (`prepare`, done once per
  picture, like a texture upload);
- every step is an in-place ufunc on fresh arrays where possible.

Sampling is the runtime's rule: bilinear at `u * W - 0.5`, clamp-to-edge, level 0
(`sample_lod(screen, uv, 0.0)`). Only NumPy is imported.
"""

from __future__ import annotations

import numpy as np

F32 = np.float32
_DEFAULTS = {
    "resolution": (320.0, 240.0),
    "warp": (1.0 / 32.0, 1.0 / 24.0),
    "hard_scan": -8.0,
    "hard_pix": -3.0,
    "chroma": 0.35,
    "mask_dark": 0.5,
    "mask_light": 1.5,
    "mask_size": 1.0,
    "vignette": 0.2,
    "brightness": 1.25,
}


class Picture:
    """The `screen` texture's level 0 as `(H * W, 3)` RGB rows (alpha is never read)."""

    def __init__(self, image: np.ndarray) -> None:
        img = np.asarray(image, F32)
        if img.ndim == 2:
            img = img[:, :, None]
        self.h, self.w = img.shape[:2]
        rgb = np.zeros((self.h, self.w, 3), F32)  # channels the texture lacks read as 0
        c = min(3, img.shape[2])
        rgb[..., :c] = img[..., :c]
        self.rgb = rgb.reshape(self.h * self.w, 3)


def prepare(image: np.ndarray) -> Picture:
    return Picture(image)


def _bilinear_clamp(rgb: np.ndarray, w: int, h: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """One bilinear sample at (u, v), clamp-to-edge: `(L, 3)`."""
    fx = u * F32(w)
    fx -= F32(0.5)
    x0 = np.floor(fx)
    fx -= x0
    fy = v * F32(h)
    fy -= F32(0.5)
    y0 = np.floor(fy)
    fy -= y0
    ix0 = x0.astype(np.intp)
    ix1 = ix0 + 1
    np.clip(ix0, 0, w - 1, out=ix0)
    np.clip(ix1, 0, w - 1, out=ix1)
    iy0 = y0.astype(np.intp)
    iy1 = iy0 + 1
    np.clip(iy0, 0, h - 1, out=iy0)
    np.clip(iy1, 0, h - 1, out=iy1)
    iy0 *= w
    iy1 *= w
    fx, fy = fx[:, None], fy[:, None]
    top = rgb.take(iy0 + ix0, axis=0)
    t = rgb.take(iy0 + ix1, axis=0)
    t -= top
    t *= fx
    top += t
    bot = rgb.take(iy1 + ix0, axis=0)
    t = rgb.take(iy1 + ix1, axis=0)
    t -= bot
    t *= fx
    bot += t
    bot -= top
    bot *= fy
    top += bot
    return top


def _uniforms(given: dict | None) -> dict:
    u = dict(_DEFAULTS)
    u.update(given or {})
    return {k: np.asarray(v, F32) for k, v in u.items()}


def crt_fs(uv: np.ndarray, screen: Picture, uniforms: dict | None = None, hoist: bool = True) -> np.ndarray:
    """`uv`: `(H, W, 2)` float32 (row 0 = pixel row 0); returns the `(H, W, 4)` colour.
    `hoist=False` keeps the effect's structure instead: the column weights for every row (as
    `scanline` does) and one sample, with its own coordinates, per texel (the same numbers;
    `bench_numpy.py --kernels crt-direct` times it)."""
    u = _uniforms(uniforms)
    gh, gw = uv.shape[:2]
    n = gh * gw
    out = np.zeros((n, 4), F32)
    out[:, 3] = 1.0

    # warp (CURVED): p = uv * 2 - 1; p *= (1 + p.y^2 k.x, 1 + p.x^2 k.y); uv = p * 0.5 + 0.5
    flat = uv.reshape(n, 2)
    px = flat[:, 0] * F32(2.0)
    px -= F32(1.0)
    py = flat[:, 1] * F32(2.0)
    py -= F32(1.0)
    kx, ky = u["warp"][0], u["warp"][1]
    sx = py * py
    sx *= kx
    sx += F32(1.0)
    sy = px * px
    sy *= ky
    sy += F32(1.0)
    px *= sx
    py *= sy
    del sx, sy
    px *= F32(0.5)
    px += F32(0.5)
    py *= F32(0.5)
    py += F32(0.5)
    inside = ~((px < 0.0) | (px > 1.0) | (py < 0.0) | (py > 1.0))  # the effect's test (NaN stays inside)
    lanes = np.flatnonzero(inside)
    if lanes.size < n:
        ux, uy = px[lanes], py[lanes]
    else:
        ux, uy = px, py
    del px, py
    m = lanes.size

    res_x, res_y = u["resolution"][0], u["resolution"][1]
    x = ux * res_x  # pos = uv * resolution
    y = uy * res_y
    fl_x = np.floor(x)
    fl_y = np.floor(y)
    shift = np.array([u["chroma"], 0.0, -u["chroma"]], F32)
    hard_pix = u["hard_pix"]
    tw, th = screen.w, screen.h
    rgb = screen.rgb

    def columns():
        """The five columns: texel x indices, bilinear weight and per-channel Gaussian weights."""
        cols = []
        weight = np.zeros((m, 3), F32)
        for k in range(-2, 3):
            col = fl_x + F32(k)
            d = col + F32(0.5)
            d -= x
            d = d[:, None] + shift
            w = hard_pix * d
            w *= d
            np.exp2(w, out=w)
            weight += w
            fx = col + F32(0.5)
            fx /= res_x
            fx *= F32(tw)
            fx -= F32(0.5)
            x0 = np.floor(fx)
            fx -= x0
            ix0 = x0.astype(np.intp)
            ix1 = ix0 + 1
            np.clip(ix0, 0, tw - 1, out=ix0)
            np.clip(ix1, 0, tw - 1, out=ix1)
            cols.append((ix0, ix1, fx[:, None], w))
        return cols, weight

    color = np.zeros((m, 3), F32)
    if not hoist:  # the effect's structure: scanline() per row, one sample (its own coordinates) per texel
        for j in range(-1, 2):
            row = fl_y + F32(j)
            total = np.zeros((m, 3), F32)
            weight = np.zeros((m, 3), F32)
            for k in range(-2, 3):
                col = fl_x + F32(k)
                d = col + F32(0.5)
                d -= x
                d = d[:, None] + shift
                w = hard_pix * d
                w *= d
                np.exp2(w, out=w)
                c = _bilinear_clamp(rgb, tw, th, (col + F32(0.5)) / res_x, (row + F32(0.5)) / res_y)
                np.clip(c, F32(0.0), F32(1.0), out=c)
                np.power(c, F32(2.2), out=c)
                c *= w
                total += c
                weight += w
            total /= weight
            dy = row + F32(0.5)
            dy -= y
            s = u["hard_scan"] * dy
            s *= dy
            np.exp2(s, out=s)
            total *= s[:, None]
            color += total
        cols = weight = None
    else:
        cols, weight = columns()
    for j in range(-1, 2) if hoist else ():
        row = fl_y + F32(j)
        fy = row + F32(0.5)
        fy /= res_y
        fy *= F32(th)
        fy -= F32(0.5)
        y0 = np.floor(fy)
        fy -= y0
        iy0 = y0.astype(np.intp)
        iy1 = iy0 + 1
        np.clip(iy0, 0, th - 1, out=iy0)
        np.clip(iy1, 0, th - 1, out=iy1)
        iy0 *= tw
        iy1 *= tw
        fy = fy[:, None]
        total = np.zeros((m, 3), F32)
        for ix0, ix1, fx, w in cols:
            top = rgb.take(iy0 + ix0, axis=0)
            t = rgb.take(iy0 + ix1, axis=0)
            t -= top
            t *= fx
            top += t
            bot = rgb.take(iy1 + ix0, axis=0)
            t = rgb.take(iy1 + ix1, axis=0)
            t -= bot
            t *= fx
            bot += t
            bot -= top
            bot *= fy
            top += bot
            del t, bot
            np.clip(top, F32(0.0), F32(1.0), out=top)  # fetch: pow(saturate(c), 2.2)
            np.power(top, F32(2.2), out=top)
            top *= w
            total += top
        total /= weight
        dy = row + F32(0.5)
        dy -= y
        s = u["hard_scan"] * dy
        s *= dy
        np.exp2(s, out=s)
        total *= s[:, None]
        color += total
    del cols, weight

    # shadow mask (MASK=2), aligned to output pixels: position.xy = (column + 0.5, row + 0.5)
    if lanes.size < n:
        pr, pc = np.divmod(lanes, gw)
    else:
        pr = np.repeat(np.arange(gh), gw)
        pc = np.tile(np.arange(gw), gh)
    size = np.maximum(u["mask_size"], F32(1.0))
    qx = np.floor((pc.astype(F32) + F32(0.5)) / size)
    qy = np.floor((pr.astype(F32) + F32(0.5)) / size)
    del pr, pc
    qx += qy * F32(3.0)
    qx /= F32(6.0)
    f = qx - np.floor(qx)
    which = np.where(f < F32(0.333), 0, np.where(f < F32(0.666), 1, 2))
    mask = np.where(which[:, None] == np.arange(3), u["mask_light"], u["mask_dark"]).astype(F32)
    mask *= u["brightness"]
    color *= mask

    vig = u["vignette"]
    if vig > 0.0:
        edge = F32(16.0) * ux
        edge *= uy
        edge *= F32(1.0) - ux
        edge *= F32(1.0) - uy
        np.power(edge, np.maximum(vig, F32(0.0)), out=edge)
        color *= edge[:, None]
    np.clip(color, F32(0.0), F32(1.0), out=color)
    np.power(color, F32(1.0) / F32(2.2), out=color)  # the effect's folded 1.0 / 2.2
    if lanes.size < n:
        out[lanes, :3] = color
    else:
        out[:, :3] = color
    return out.reshape(gh, gw, 4)
