"""Float-only hashes, value noise and fbm that agree across drivers.

The hashes are Dave Hoskins' "hash without sine" (https://www.shadertoy.com/view/4djSRW):
only `fract`, `dot`, `*` and `+`, so every target computes the same bits up to float
rounding, unlike `fract(sin(x) * 43758.5)`, whose `sin` of a large argument differs between
drivers. Names are `hashNM`: N outputs in [0, 1), M inputs. Keep the inputs within about
+-1e4 (the first `fract(p * 0.1031)` throws away the integer part; beyond that float32 has too
few fraction bits left and the hash turns blocky).

- `value_noise2(p)` / `value_noise3(p)`: lattice value noise in [0, 1), smooth (C1, the
  cubic fade), one hash per lattice corner.
- `fbm2(p)` / `fbm3(p)`: `FBM_OCTAVES` octaves, lacunarity 2, gain 0.5 (2D octaves are also
  rotated to hide the lattice), normalised back into [0, 1).

Entry point `preview` (fragment only, no uniforms beyond `Preview`) shows fbm at the pixel
position so the module can be compiled, checked and looked at on its own. Uniforms:
`scale` (pixels per noise cell, default 64) and `time` (scrolls the pattern).
"""

from shaderkit.lang import *

FBM_OCTAVES = 5
H1 = 0.1031
H3 = vec3(0.1031, 0.1030, 0.0973)


def hash11(p: float) -> float:
    q = fract(p * H1)
    q *= q + 33.33
    q *= q + q
    return fract(q)


def hash12(p: vec2) -> float:
    p3 = fract(p.xyx * H1)
    p3 += dot(p3, p3.yzx + 33.33)
    return fract((p3.x + p3.y) * p3.z)


def hash13(p: vec3) -> float:
    p3 = fract(p * H1)
    p3 += dot(p3, p3.zyx + 31.32)
    return fract((p3.x + p3.y) * p3.z)


def hash21(p: float) -> vec2:
    p3 = fract(vec3(p) * H3)
    p3 += dot(p3, p3.yzx + 33.33)
    return fract((p3.xx + p3.yz) * p3.zy)


def hash22(p: vec2) -> vec2:
    p3 = fract(p.xyx * H3)
    p3 += dot(p3, p3.yzx + 33.33)
    return fract((p3.xx + p3.yz) * p3.zy)


def hash33(p: vec3) -> vec3:
    p3 = fract(p * H3)
    p3 += dot(p3, p3.yxz + 33.33)
    return fract((p3.xxy + p3.yxx) * p3.zyx)


def value_noise2(p: vec2) -> float:
    i = floor(p)
    f = p - i
    u = f * f * (3.0 - 2.0 * f)
    a = hash12(i)
    b = hash12(i + vec2(1.0, 0.0))
    c = hash12(i + vec2(0.0, 1.0))
    d = hash12(i + vec2(1.0, 1.0))
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y)


def value_noise3(p: vec3) -> float:
    i = floor(p)
    f = p - i
    u = f * f * (3.0 - 2.0 * f)
    z0 = mix(mix(hash13(i), hash13(i + vec3(1.0, 0.0, 0.0)), u.x),
             mix(hash13(i + vec3(0.0, 1.0, 0.0)), hash13(i + vec3(1.0, 1.0, 0.0)), u.x), u.y)
    z1 = mix(mix(hash13(i + vec3(0.0, 0.0, 1.0)), hash13(i + vec3(1.0, 0.0, 1.0)), u.x),
             mix(hash13(i + vec3(0.0, 1.0, 1.0)), hash13(i + vec3(1.0, 1.0, 1.0)), u.x), u.y)
    return mix(z0, z1, u.z)


def fbm2(p: vec2) -> float:
    rot = mat2(0.8, 0.6, -0.6, 0.8)  # 36.87 degrees, column-major
    total = 0.0
    amp = 0.5
    q = p
    for _ in range(FBM_OCTAVES):
        total += amp * value_noise2(q)
        q = rot @ q * 2.0 + vec2(17.0, 31.0)
        amp *= 0.5
    return total / (1.0 - amp * 2.0)  # the amplitudes sum to 1 - 0.5**FBM_OCTAVES


def fbm3(p: vec3) -> float:
    total = 0.0
    amp = 0.5
    q = p
    for _ in range(FBM_OCTAVES):
        total += amp * value_noise3(q)
        q = q * 2.0 + vec3(17.0, 31.0, 47.0)
        amp *= 0.5
    return total / (1.0 - amp * 2.0)


class Preview(Uniforms):
    scale: float = 64.0
    time: float = 0.0


class Pixel(Varyings):
    position: vec4 = builtin.position


@fragment
def preview(p: Preview, v: Pixel) -> vec4:
    n = fbm2(v.position.xy / max(p.scale, 1.0) + vec2(p.time * 0.25, 0.0))
    return vec4(vec3(n), 1.0)
