"""A procedural dissolve over the library's fbm (issue 20): `discard` where the noise is below
`threshold`, the rest coloured by the noise. `SPAN` picks where on the noise plane the pixels
look: cells of 1/8 around the origin (0), or around offsets of a few hundred (1), thousands (2)
and +-1e6 (3), where a float hash would have wrapped. Used by tests/test_noise_exact.py."""

from shaderkit.lang import *

from library.noise import fbm2, fbm3

SPAN = option(0, choices=[0, 1, 2, 3])


class Dissolve(Uniforms):
    threshold: float = 0.45
    cells: float = 8.0


class Px(Varyings):
    position: vec4 = builtin.position
    uv: vec2


def origin() -> vec2:
    if SPAN == 1:
        return vec2(-317.0, 613.25)
    if SPAN == 2:
        return vec2(4096.5, -7351.0)
    if SPAN == 3:
        return vec2(-999999.0, 999000.0)
    return vec2(0.0, 0.0)


@fragment
def dissolve(d: Dissolve, v: Px) -> vec4:
    p = origin() + v.uv * d.cells
    n = fbm2(p)
    if n < d.threshold:
        discard()
    edge = fbm3(vec3(p, p.x - p.y))
    return vec4(n, edge, n - d.threshold, 1.0)
