"""Every float function of library/noise.py at one point per pixel: `p = offset + uv * cells`
(tests/test_noise_exact.py runs it at offsets up to +-1e6 and asserts equal bits)."""

from shaderkit.lang import *

from library.noise import (fbm2, fbm3, gradient_noise2, gradient_noise3, hash11, hash12, hash13, hash21, hash22,
                           hash33, value_noise2, value_noise3)


class Where(Uniforms):
    offset: vec2 = vec2(0.0, 0.0)
    cells: float = 8.0
    which: int = 0


class Px(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def probe(w: Where, v: Px) -> vec4:
    p = w.offset + v.uv * w.cells
    p3 = vec3(p, p.y - p.x * 0.5)
    if w.which == 0:
        return vec4(hash11(p.x), hash12(p), hash13(p3), hash21(p.y).x)
    if w.which == 1:
        return vec4(hash22(p), hash33(p3).xz)
    if w.which == 2:
        return vec4(value_noise2(p), value_noise3(p3), gradient_noise2(p), gradient_noise3(p3))
    return vec4(fbm2(p), fbm3(p3), hash21(p.y).y, hash33(p3).y)
