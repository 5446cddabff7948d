"""Hashes and noise that compute the same bits on every backend (GLSL, WGSL, NumPy).

Everything here is integer arithmetic on the lattice; floats appear only where their result
is exact, so no driver's rounding, fused multiply-add or reordering can change a bit
(docs/runtime.md, "Float rules"). `shaderkit crossval` reports every function bit-exact for
inputs up to +-1e6 (tests/test_noise_exact.py).

- Lattice: `cell2(p) = uvec2(ivec2(floor(p)))`, the int bits of the floor'd coordinates
  reinterpreted as uint (int -> uint keeps the bits on every target, so negative cells hash
  as well as positive ones). `p` must be finite with `abs(p) < 2**31` (the float -> int
  conversion is undefined beyond; for `fbm*`, whose last octave is at 16 p, `abs(p) < 2**27`).
- Integer hashes (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020):
  `pcg(uint)`, `pcg2d(uvec2)`, `pcg3d(uvec3)`; uint arithmetic wraps mod 2**32 everywhere.
- Float hashes `hashNM(p)`: N outputs in [0, 1), M float inputs; one random value per unit
  cell of `p` (the hash of `floor(p)`), a multiple of 2**-24 (the top 24 bits of the hash,
  so the uint -> float conversion and the scaling are exact).
- `value_noise2(p)` / `value_noise3(p)`: lattice value noise in [0, 1), C1 (cubic fade).
- `gradient_noise2(p)` / `gradient_noise3(p)`: Perlin gradient noise (quintic fade, C2) in
  about [-1, 1]; 0 on every lattice point.
- `fbm2(p)` / `fbm3(p)`: `FBM_OCTAVES` octaves of value noise, lacunarity 2, gain 0.5, each
  octave with its own hash seed, normalised into [0, 1).

The position inside a cell is taken in fixed point, `FRAC_BITS` = 12 bits (1/4096 of a cell:
`(p - floor(p)) * 4096` is exact for every float `p`), and fades, lerps and sums are uint/int
arithmetic; values carry 16 bits. So noise is a step function on a 1/4096-cell grid (at 64
pixels per cell, 64 steps per pixel: invisible), and the float result is an integer times a
power of two, exact to convert.

Entry point `preview` (fragment only, no uniforms beyond `Preview`) shows fbm at the pixel
position so the module can be compiled, checked and looked at on its own. Uniforms:
`scale` (pixels per noise cell, default 64) and `time` (scrolls the pattern).
"""

from shaderkit.lang import *

FBM_OCTAVES = 5
FRAC_BITS = 12
FRAC_ONE = 4096  # 1 << FRAC_BITS: one cell in fixed point
INV_2_24 = 5.9604644775390625e-08  # 2**-24: top 24 hash bits -> [0, 1), exact
INV_2_16 = 1.52587890625e-05  # 2**-16: a 16-bit noise value -> [0, 1), exact
INV_2_12 = 0.000244140625  # 2**-12: a fixed-point cell unit -> float, exact
INV_2_19 = 1.9073486328125e-06  # 2**-19
OCTAVE_SEED = 0x9E3779B9  # golden-ratio increment: decorrelates the octaves of fbm


# --- integer hashes -------------------------------------------------------------------------

def pcg(v: uint) -> uint:
    state = v * 747796405 + 2891336453
    word = ((state >> ((state >> 28) + 4)) ^ state) * 277803737
    return (word >> 22) ^ word


def pcg2d(v: uvec2) -> uvec2:
    v = v * 1664525 + 1013904223
    v.x += v.y * 1664525
    v.y += v.x * 1664525
    v = v ^ (v >> 16)
    v.x += v.y * 1664525
    v.y += v.x * 1664525
    v = v ^ (v >> 16)
    return v


def pcg3d(v: uvec3) -> uvec3:
    v = v * 1664525 + 1013904223
    v.x += v.y * v.z
    v.y += v.z * v.x
    v.z += v.x * v.y
    v = v ^ (v >> 16)
    v.x += v.y * v.z
    v.y += v.z * v.x
    v.z += v.x * v.y
    return v


# --- lattice ----------------------------------------------------------------------------------

def cell1(p: float) -> uint:
    return uint(int(floor(p)))


def cell2(p: vec2) -> uvec2:
    return uvec2(ivec2(floor(p)))


def cell3(p: vec3) -> uvec3:
    return uvec3(ivec3(floor(p)))


def frac2(p: vec2) -> uvec2:
    # p - floor(p) is exact (Sterbenz) except in (-1, 0), where it rounds the same on every
    # target; the scale by 2**12 is exact and the value in [0, 4096] converts exactly.
    return uvec2((p - floor(p)) * 4096.0)


def frac3(p: vec3) -> uvec3:
    return uvec3((p - floor(p)) * 4096.0)


def unit24(h: uint) -> float:
    return float(h >> 8) * INV_2_24


# --- float hashes: one value per unit cell ----------------------------------------------------

def hash11(p: float) -> float:
    return unit24(pcg(cell1(p)))


def hash12(p: vec2) -> float:
    return unit24(pcg2d(cell2(p)).x)


def hash13(p: vec3) -> float:
    return unit24(pcg3d(cell3(p)).x)


def hash21(p: float) -> vec2:
    h = pcg2d(uvec2(cell1(p), 0x85EBCA6B))
    return vec2(unit24(h.x), unit24(h.y))


def hash22(p: vec2) -> vec2:
    h = pcg2d(cell2(p))
    return vec2(unit24(h.x), unit24(h.y))


def hash33(p: vec3) -> vec3:
    h = pcg3d(cell3(p))
    return vec3(unit24(h.x), unit24(h.y), unit24(h.z))


# --- fixed-point helpers (12-bit fractions, 16-bit values) ------------------------------------

def fade3(f: uint) -> uint:
    """Cubic smoothstep f^2 (3 - 2 f) in 12-bit fixed point: [0, 4096] -> [0, 4096]."""
    f2 = (f * f) >> 12
    return (f2 * (3 * 4096 - 2 * f)) >> 12


def fade5(f: uint) -> uint:
    """Perlin's quintic f^3 (6 f^2 - 15 f + 10) in 12-bit fixed point (the factor is > 0)."""
    f2 = (f * f) >> 12
    f3 = (f2 * f) >> 12
    return (f3 * (6 * f2 + 10 * 4096 - 15 * f)) >> 12


def lerp_u(a: uint, b: uint, t: uint) -> uint:
    """(a (1 - t) + b t) for 16-bit a, b and a 12-bit t: < 2**29, no wrap."""
    return (a * (4096 - t) + b * t) >> 12


def lerp_i(a: int, b: int, t: uint) -> int:
    """The same for signed values |a|, |b| < 2**17 (floor division: Python's on every target)."""
    return (a * (4096 - int(t)) + b * int(t)) // 4096


def value_lattice2(c: uvec2, f: uvec2, seed: uint) -> uint:
    """16-bit value noise at cell c, fixed-point offset f, hash seed `seed`."""
    s = uvec2(seed, seed)
    a = pcg2d(c + s).x >> 16
    b = pcg2d(c + uvec2(1, 0) + s).x >> 16
    cc = pcg2d(c + uvec2(0, 1) + s).x >> 16
    d = pcg2d(c + uvec2(1, 1) + s).x >> 16
    ux = fade3(f.x)
    return lerp_u(lerp_u(a, b, ux), lerp_u(cc, d, ux), fade3(f.y))


def value_lattice3(c: uvec3, f: uvec3, seed: uint) -> uint:
    s = uvec3(seed, seed, seed)
    ux = fade3(f.x)
    uy = fade3(f.y)
    z0 = lerp_u(lerp_u(pcg3d(c + s).x >> 16, pcg3d(c + uvec3(1, 0, 0) + s).x >> 16, ux),
                lerp_u(pcg3d(c + uvec3(0, 1, 0) + s).x >> 16, pcg3d(c + uvec3(1, 1, 0) + s).x >> 16, ux), uy)
    z1 = lerp_u(lerp_u(pcg3d(c + uvec3(0, 0, 1) + s).x >> 16, pcg3d(c + uvec3(1, 0, 1) + s).x >> 16, ux),
                lerp_u(pcg3d(c + uvec3(0, 1, 1) + s).x >> 16, pcg3d(c + uvec3(1, 1, 1) + s).x >> 16, ux), uy)
    return lerp_u(z0, z1, fade3(f.z))


# --- float noise ------------------------------------------------------------------------------

def value_noise2(p: vec2) -> float:
    return float(value_lattice2(cell2(p), frac2(p), 0)) * INV_2_16


def value_noise3(p: vec3) -> float:
    return float(value_lattice3(cell3(p), frac3(p), 0)) * INV_2_16


def grad2(h: uint, dx: int, dy: int) -> int:
    """One of the 8 gradients (+-1, +-2), (+-2, +-1) (equal length sqrt 5) dotted with (dx, dy)."""
    sx = 1 - 2 * int(h & 1)
    sy = 1 - 2 * int((h >> 1) & 1)
    wide = (h >> 2) & 1
    return sx * dx * (2 if wide == 1 else 1) + sy * dy * (1 if wide == 1 else 2)


def grad3(h: uint, dx: int, dy: int, dz: int) -> int:
    """One of Perlin's 12 cube-edge gradients (+-1, +-1, 0) ... dotted with (dx, dy, dz)."""
    k = h % 12
    s1 = 1 - 2 * int(k & 1)
    s2 = 1 - 2 * int((k >> 1) & 1)
    plane = k >> 2
    first = dx if plane < 2 else dy
    second = dy if plane == 0 else dz
    return s1 * first + s2 * second


def gradient_noise2(p: vec2) -> float:
    c = cell2(p)
    f = frac2(p)
    x = int(f.x)
    y = int(f.y)
    a = grad2(pcg2d(c).x, x, y)
    b = grad2(pcg2d(c + uvec2(1, 0)).x, x - 4096, y)
    cc = grad2(pcg2d(c + uvec2(0, 1)).x, x, y - 4096)
    d = grad2(pcg2d(c + uvec2(1, 1)).x, x - 4096, y - 4096)
    ux = fade5(f.x)
    n = lerp_i(lerp_i(a, b, ux), lerp_i(cc, d, ux), fade5(f.y))
    return float(n * 81) * INV_2_19  # * 81/128: the gradients' length sqrt 5 scaled to ~[-1, 1]


def gradient_noise3(p: vec3) -> float:
    c = cell3(p)
    f = frac3(p)
    x = int(f.x)
    y = int(f.y)
    z = int(f.z)
    ux = fade5(f.x)
    uy = fade5(f.y)
    z0 = lerp_i(lerp_i(grad3(pcg3d(c).x, x, y, z), grad3(pcg3d(c + uvec3(1, 0, 0)).x, x - 4096, y, z), ux),
                lerp_i(grad3(pcg3d(c + uvec3(0, 1, 0)).x, x, y - 4096, z),
                       grad3(pcg3d(c + uvec3(1, 1, 0)).x, x - 4096, y - 4096, z), ux), uy)
    z1 = lerp_i(lerp_i(grad3(pcg3d(c + uvec3(0, 0, 1)).x, x, y, z - 4096),
                       grad3(pcg3d(c + uvec3(1, 0, 1)).x, x - 4096, y, z - 4096), ux),
                lerp_i(grad3(pcg3d(c + uvec3(0, 1, 1)).x, x, y - 4096, z - 4096),
                       grad3(pcg3d(c + uvec3(1, 1, 1)).x, x - 4096, y - 4096, z - 4096), ux), uy)
    return float(lerp_i(z0, z1, fade5(f.z))) * INV_2_12


def fbm2(p: vec2) -> float:
    total: uint = 0
    q = p
    for k in range(FBM_OCTAVES):
        # q doubles each octave (exact); weights 2**(FBM_OCTAVES - 1 - k) sum to 2**5 - 1
        # each octave's lattice is shifted by a fraction of a cell, in fixed point (exact), so
        # the octaves' lattice points don't line up
        f = frac2(q) + uvec2(uint(k) * 1459, uint(k) * 2683) % 4096
        c = cell2(q) + (f >> 12)
        total += value_lattice2(c, f & 4095, uint(k) * OCTAVE_SEED) << uint(FBM_OCTAVES - 1 - k)
        q = q * 2.0
    # total < 31 * 2**16; total * 2**8 / 31 < 2**24 is exact as a float, then * 2**-24
    return float((total << 8) // 31) * INV_2_24


def fbm3(p: vec3) -> float:
    total: uint = 0
    q = p
    for k in range(FBM_OCTAVES):
        f = frac3(q) + uvec3(uint(k) * 1459, uint(k) * 2683, uint(k) * 3571) % 4096
        c = cell3(q) + (f >> 12)
        total += value_lattice3(c, f & 4095, uint(k) * OCTAVE_SEED) << uint(FBM_OCTAVES - 1 - k)
        q = q * 2.0
    return float((total << 8) // 31) * INV_2_24


class Preview(Uniforms):
    scale: float = 64.0
    time: float = 0.0


class Pixel(Varyings):
    position: vec4 = builtin.position


@fragment
def preview(p: Preview, v: Pixel) -> vec4:
    n = fbm2(v.position.xy / max(p.scale, 1.0) + vec2(p.time * 0.25, 0.0))
    return vec4(vec3(n), 1.0)
