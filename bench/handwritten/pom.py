"""`library/parallax.py`'s `parallax_fs` (METHOD=2 occlusion mapping, LAYERS=32, SHADOW=False)
written by hand in vectorised NumPy.

The same arithmetic as the effect, operation for operation in float32, written the way one
would write it without a compiler:

- the mip level (`mip_level`: quad derivatives of `uv * size`) is computed once, and with it
  each lane's pair of levels and trilinear weight; the lanes are then sorted by that pair
  (a stable argsort, once), so every texture read below works on contiguous slices, one
  per pair of levels, with scalar level sizes; the result is put back in grid order at the end
  (`sort_lanes=False` keeps grid order and reads through per-pair index lists instead);
- the linear search continues on the lanes still above the height field only (active-lane
  compaction: the finished lanes are written out and dropped as soon as they finish);
- u and v are separate contiguous arrays, updated in place.

Sampling is the runtime's rule: bilinear at `u * W - 0.5` on each level of
`shaderkit.runtime.textures.mip_chain`, repeat wrap (power-of-two sizes: `& (n - 1)`, else a
floor-modulo), trilinear between `floor(lod)` and the next level with weight `fract(lod)`,
the LOD clamped to the chain. Only NumPy and `mip_chain` are imported.
"""

from __future__ import annotations

import numpy as np

from shaderkit.runtime.textures import mip_chain

F32 = np.float32
LAYERS = 32
DEPTH_PER_UNIT = 0.05
_DEFAULTS = {
    "light_pos": (2.0, 4.0, 3.0),
    "light_color": (1.0, 0.97, 0.92),
    "ambient": (0.12, 0.12, 0.14),
    "light_falloff": 0.02,
    "height_scale": 1.5,
    "base_color": (1.0, 1.0, 1.0),
    "spec_color": (0.25, 0.25, 0.25),
    "shininess": 24.0,
}


class MipTexture:
    """A texture's mip chain as flat per-level arrays: `planes[k][c]` is channel c of level k,
    `(h * w,)`; `rows[k]` is level k as `(h * w, len(channels))` (multi-channel reads)."""

    def __init__(self, image: np.ndarray, channels: tuple[int, ...]) -> None:
        img = np.asarray(image, F32)
        if img.ndim == 2:
            img = img[:, :, None]
        self.levels = mip_chain(img)
        self.sizes = [(lvl.shape[0], lvl.shape[1]) for lvl in self.levels]
        self.q = len(self.levels) - 1
        self.channels = channels
        self.rows = []
        self.planes = []
        for lvl in self.levels:
            h, w, c = lvl.shape
            sel = np.zeros((h * w, len(channels)), F32)  # channels the texture lacks read as 0
            for j, ch in enumerate(channels):
                if ch < c:
                    sel[:, j] = lvl.reshape(h * w, c)[:, ch]
            self.rows.append(sel)
            self.planes.append([np.ascontiguousarray(sel[:, j]) for j in range(len(channels))])


def prepare(height_map: np.ndarray, color_map: np.ndarray) -> tuple[MipTexture, MipTexture]:
    """The two textures as the kernel reads them (the height map's red, the colour's rgb);
    done once per texture, like an upload."""
    return MipTexture(height_map, (0,)), MipTexture(color_map, (0, 1, 2))


def _wrap(i: np.ndarray, n: int) -> np.ndarray:
    if n & (n - 1) == 0:
        i &= n - 1
        return i
    return np.mod(i, n, out=i)


def _bilinear(tex: MipTexture, k: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Level k at (u, v), repeat wrap: `(L,)` for a one-channel texture, else `(L, C)`."""
    h, w = tex.sizes[k]
    fx = u * F32(w)
    fx -= F32(0.5)
    x0 = np.floor(fx)
    fx -= x0
    fy = v * F32(h)
    fy -= F32(0.5)
    y0 = np.floor(fy)
    fy -= y0
    ix0 = x0.astype(np.intp)
    ix1 = _wrap(ix0 + 1, w)
    ix0 = _wrap(ix0, w)
    iy0 = y0.astype(np.intp)
    del x0, y0
    iy1 = _wrap(iy0 + 1, h)
    iy0 = _wrap(iy0, h)
    iy0 *= w
    iy1 *= w
    if len(tex.channels) == 1:
        src = tex.planes[k][0]
        take = src.take
    else:
        src = tex.rows[k]
        fx = fx[:, None]
        fy = fy[:, None]

        def take(i):
            return src.take(i, axis=0)

    top = take(iy0 + ix0)
    t = take(iy0 + ix1)
    t -= top
    t *= fx
    top += t
    bot = take(iy1 + ix0)
    t = take(iy1 + ix1)
    t -= bot
    t *= fx
    bot += t
    del t
    bot -= top
    bot *= fy
    top += bot
    return top


def _mip_weights(lod: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per lane: lower level, upper level (the same for a whole LOD), weight of the upper."""
    lod = np.nan_to_num(lod, nan=0.0, posinf=float(q), neginf=0.0)
    lodc = np.clip(lod, F32(0.0), F32(q))
    k0f = np.floor(lodc)
    k0 = k0f.astype(np.intp)
    f = lodc - k0f
    k1 = np.where(f > 0, np.minimum(k0 + 1, q), k0)
    return k0, k1, f


class Groups:
    """Lanes by their (lower, upper) level pair `pairs[g]`; `gid` is each lane's pair.

    Sorted (`sort_lanes=True`): the lanes are in `gid` order, `bounds[g]:bounds[g + 1]` are
    pair g's lanes (compaction keeps them sorted). Unsorted: `idx[g]` lists pair g's lanes
    (rebuilt at each compaction, not at each read)."""

    def __init__(self, pairs: list[tuple[int, int]], gid: np.ndarray, f: np.ndarray, is_sorted: bool) -> None:
        self.pairs = pairs
        self.gid = gid
        self.f = f
        self.g = F32(1.0) - f
        self.is_sorted = is_sorted
        if is_sorted:
            self.bounds = np.searchsorted(gid, np.arange(len(pairs) + 1))
        else:
            by = np.argsort(gid, kind="stable")
            self.idx = np.split(by, np.cumsum(np.bincount(gid, minlength=len(pairs)))[:-1])

    def keep(self, sel: np.ndarray) -> Groups:
        return Groups(self.pairs, self.gid[sel], self.f[sel], self.is_sorted)


def _sample(tex: MipTexture, grp: Groups, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Trilinear at each lane's level pair: `s0 * (1 - f) + s1 * f`, or `s0` on a whole LOD."""
    n = u.shape[0]
    out = np.empty((n,) if len(tex.channels) == 1 else (n, len(tex.channels)), F32)
    for gi, (k0, k1) in enumerate(grp.pairs):
        if grp.is_sorted:
            a, z = int(grp.bounds[gi]), int(grp.bounds[gi + 1])
            if a == z:
                continue
            lanes = slice(a, z)
        else:
            lanes = grp.idx[gi]
            if lanes.size == 0:
                continue
            if lanes.size == n:
                lanes = slice(None)
        gu, gv = u[lanes], v[lanes]
        s = _bilinear(tex, k0, gu, gv)
        if k1 != k0:
            g, f = grp.g[lanes], grp.f[lanes]
            if s.ndim == 2:
                g, f = g[:, None], f[:, None]
            s *= g
            t = _bilinear(tex, k1, gu, gv)
            t *= f
            s += t
        out[lanes] = s
    return out


def _group(lod: np.ndarray, q: int, sort_lanes: bool) -> tuple[np.ndarray | None, Groups]:
    """The sort order of the lanes by level pair (None: unsorted), and the groups in that order."""
    k0, k1, f = _mip_weights(lod, q)
    key = k0 * (q + 1) + k1
    order = np.argsort(key, kind="stable") if sort_lanes else None
    if order is not None:
        key = key[order]
        f = f[order]
    present = np.unique(key)
    pairs = [(int(c) // (q + 1), int(c) % (q + 1)) for c in present]
    gid = np.searchsorted(present, key)
    return order, Groups(pairs, gid, f, sort_lanes)


def _mip_level(uv: np.ndarray, size: np.ndarray) -> np.ndarray:
    """`mip_level(uv, size)` on an (H, W) grid (H and W even): the 2x2-quad derivatives."""
    t = uv * size  # (H, W, 2)
    dx = t[:, 1::2] - t[:, 0::2]  # right minus left of each quad row
    dy = t[1::2] - t[0::2]  # lower minus upper row of each quad column
    rx = dx[..., 0] * dx[..., 0]
    rx += dx[..., 1] * dx[..., 1]
    ry = dy[..., 0] * dy[..., 0]
    ry += dy[..., 1] * dy[..., 1]
    rho = np.maximum(np.repeat(rx, 2, axis=1), np.repeat(ry, 2, axis=0))
    np.maximum(rho, F32(1e-08), out=rho)
    np.log2(rho, out=rho)
    rho *= F32(0.5)
    np.maximum(rho, F32(0.0), out=rho)
    return rho.reshape(-1)


def _safe_normalize(x: np.ndarray) -> np.ndarray:
    d = x[:, 0] * x[:, 0]
    d += x[:, 1] * x[:, 1]
    d += x[:, 2] * x[:, 2]
    np.maximum(d, F32(1e-12), out=d)
    np.sqrt(d, out=d)
    np.divide(F32(1.0), d, out=d)
    return x * d[:, None]


def parallax_fs(uv: np.ndarray, eye_ts: np.ndarray, light_ts: np.ndarray, height: MipTexture,
                color: MipTexture, uniforms: dict | None = None, sort_lanes: bool = True) -> np.ndarray:
    """Inputs `(H, W, k)` float32 on an even H x W grid; returns the `(H, W, 4)` colour.
    `sort_lanes=False` keeps the lanes in grid order and reads each level pair's lanes through
    index lists (rebuilt at each compaction), as a per-read grouping without its per-read cost
    would (`bench_numpy.py --kernels pom-direct` times it)."""
    p = dict(_DEFAULTS)
    p.update(uniforms or {})
    p = {k: np.asarray(v, F32) for k, v in p.items()}
    gh, gw = uv.shape[:2]
    if gh % 2 or gw % 2:
        raise ValueError("the hand-written kernel takes quads: H and W must be even")
    n = gh * gw

    hh, hw = height.sizes[0]
    size = np.array([hw, hh], F32)
    lod = _mip_level(uv, size)
    order, grp = _group(lod, height.q, sort_lanes)
    ch, cw = color.sizes[0]
    if (ch, cw) == (hh, hw) and color.q == height.q:
        corder, cgrp = order, grp
    else:
        corder, cgrp = _group(_mip_level(uv, np.array([cw, ch], F32)), color.q, sort_lanes)

    def ordered(a: np.ndarray) -> np.ndarray:
        return a if order is None else a[order]

    lod = ordered(lod)

    # everything below runs in `order` (lanes sorted by the height map's level pair)
    flat = uv.reshape(n, 2)
    u = ordered(flat[:, 0])
    v = ordered(flat[:, 1])
    eye = ordered(eye_ts.reshape(n, 3))
    vv = _safe_normalize(eye)
    del eye
    scale = np.minimum(np.maximum(p["height_scale"], F32(0.0)), F32(5.0)) * F32(DEPTH_PER_UNIT)

    # linear_search: layers = mix(LAYERS, LAYERS / 4, saturate(v.z)); step = 1 / layers
    a = np.minimum(np.maximum(vv[:, 2], F32(0.0)), F32(1.0))
    layers = F32(LAYERS) * (F32(1.0) - a)
    a *= F32(LAYERS * 0.25)
    layers += a
    del a
    step = F32(1.0) / layers
    del layers
    den = np.maximum(vv[:, 2], F32(0.05))
    du = vv[:, 0] / den
    du *= scale
    du *= step
    dv = vv[:, 1] / den
    dv *= scale
    dv *= step
    del den

    # the march, on the active lanes only; res_* receive each lane's values when it stops
    cu, cv = u.copy(), v.copy()
    layer = np.zeros(n, F32)
    d = _sample(height, grp, cu, cv)
    np.subtract(F32(1.0), d, out=d)
    res_u = res_v = res_layer = res_d = None  # full arrays, once some lanes have stopped
    live = np.arange(n)
    a_du, a_dv, a_step, a_grp = du, dv, step, grp
    compacted = False
    for _ in range(LAYERS):
        stop = layer >= d
        if stop.any():
            go = ~stop
            if compacted:  # (the first time, the full arrays already hold every lane's values)
                gone = live[stop]
                res_u[gone] = cu[stop]
                res_v[gone] = cv[stop]
                res_layer[gone] = layer[stop]
                res_d[gone] = d[stop]
            else:
                res_u, res_v, res_layer, res_d = cu, cv, layer, d
                compacted = True
            live = live[go]
            cu, cv, layer, d = cu[go], cv[go], layer[go], d[go]
            if live.size == 0:
                break
            a_du, a_dv, a_step = a_du[go], a_dv[go], a_step[go]
            a_grp = a_grp.keep(go)
        cu -= a_du
        cv -= a_dv
        layer += a_step
        d = _sample(height, a_grp, cu, cv)
        np.subtract(F32(1.0), d, out=d)
    if compacted:
        res_u[live] = cu
        res_v[live] = cv
        res_layer[live] = layer
        res_d[live] = d
        cu, cv, layer, d = res_u, res_v, res_layer, res_d
    del res_u, res_v, res_layer, res_d, live, a_du, a_dv, a_step, a_grp

    # occlusion: interpolate between the last layer above and the first under the height field
    pu = cu + du
    pv = cv + dv
    del du, dv
    after = d - layer
    del d
    prev_layer = layer - step
    del step
    before = _sample(height, grp, pu, pv)
    np.subtract(F32(1.0), before, out=before)
    before -= prev_layer
    den = after - before
    del before
    np.minimum(den, F32(-1e-06), out=den)
    w = np.divide(after, den, out=den)
    del after
    np.maximum(w, F32(0.0), out=w)
    np.minimum(w, F32(1.0), out=w)
    omw = F32(1.0) - w
    fu = cu * omw
    t = pu * w
    fu += t
    fv = cv * omw
    np.multiply(pv, w, out=t)
    fv += t
    del cu, cv, pu, pv, t, omw, w, layer, prev_layer

    # albedo, at the colour map's own LOD
    if corder is order:  # the same lane order (both None when unsorted)
        albedo = _sample(color, cgrp, fu, fv)
    else:  # another level grouping: read in its order, then bring back to `order`
        inv = np.empty(n, np.intp)
        inv[order] = np.arange(n)
        pos = inv[corder]
        albedo = np.empty((n, 3), F32)
        albedo[pos] = _sample(color, cgrp, fu[pos], fv[pos])
    albedo *= p["base_color"]

    # height_normal: central differences one texel of the level in use apart
    e_lod = np.exp2(lod)
    del lod
    ex = e_lod / size[0]
    ey = e_lod / size[1]
    del e_lod
    t1 = fu + ex
    dx = _sample(height, grp, t1, fv)
    np.subtract(fu, ex, out=t1)
    dx -= _sample(height, grp, t1, fv)
    np.add(fv, ey, out=t1)
    dy = _sample(height, grp, fu, t1)
    np.subtract(fv, ey, out=t1)
    dy -= _sample(height, grp, fu, t1)
    del t1, fu, fv
    nrm = np.empty((n, 3), F32)
    np.negative(dx, out=dx)
    ex *= F32(2.0)
    dx /= ex
    dx *= scale
    nrm[:, 0] = dx
    np.negative(dy, out=dy)
    ey *= F32(2.0)
    dy /= ey
    dy *= scale
    nrm[:, 1] = dy
    nrm[:, 2] = 1.0
    del dx, dy, ex, ey
    ln = nrm[:, 0] * nrm[:, 0]
    ln += nrm[:, 1] * nrm[:, 1]
    ln += nrm[:, 2] * nrm[:, 2]
    np.sqrt(ln, out=ln)
    nrm /= ln[:, None]
    del ln

    # Blinn-Phong with the point light's attenuation
    lts = ordered(light_ts.reshape(n, 3))
    dist2 = lts[:, 0] * lts[:, 0]
    dist2 += lts[:, 1] * lts[:, 1]
    dist2 += lts[:, 2] * lts[:, 2]
    np.sqrt(dist2, out=dist2)  # length(light_ts)
    att = np.maximum(p["light_falloff"], F32(0.0)) * dist2
    att *= dist2
    att += F32(1.0)
    np.divide(F32(1.0), att, out=att)
    del dist2
    ll = _safe_normalize(lts)
    del lts
    ndl = nrm[:, 0] * ll[:, 0]
    ndl += nrm[:, 1] * ll[:, 1]
    ndl += nrm[:, 2] * ll[:, 2]
    ll += vv
    h = _safe_normalize(ll)
    del ll, vv
    ndh = nrm[:, 0] * h[:, 0]
    ndh += nrm[:, 1] * h[:, 1]
    ndh += nrm[:, 2] * h[:, 2]
    del h, nrm
    np.maximum(ndh, F32(0.0), out=ndh)
    spec = np.power(ndh, np.maximum(p["shininess"], F32(1.0)), out=ndh)
    spec[~(ndl > 0.0)] = 0.0
    np.maximum(ndl, F32(0.0), out=ndl)
    direct = albedo * ndl[:, None]
    direct += p["spec_color"] * spec[:, None]
    direct *= p["light_color"]
    del ndl, spec
    direct *= att[:, None]
    res = p["ambient"] * albedo
    res += direct
    del direct, albedo

    out = np.empty((n, 4), F32)
    if order is None:
        out[:, :3] = res
    else:
        out[order, :3] = res
    out[:, 3] = 1.0
    return out.reshape(gh, gw, 4)
