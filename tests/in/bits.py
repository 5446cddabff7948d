# Golden input: uint arithmetic and bit operations (& | ^ ~ << >>, floor // and % on uint), uint uniforms
# and varyings (flat), conversions between uint, int and float.
from shaderkit.lang import *

class Bits(Uniforms):
    seed: uint = 2654435761
    mask: uint = 255
    shift: int = 3

class In(Attributes):
    pos: vec2
    id: uint

class Out(Varyings):
    position: vec4 = builtin.position
    id: uint
    hashed: uint

def mix_bits(x: uint, seed: uint) -> uint:
    x ^= x >> 16
    x *= seed
    x = (x << 5) | (x >> 27)
    return x ^ ~seed

@vertex
def vs(b: Bits, a: In) -> Out:
    h = mix_bits(a.id, b.seed)
    return Out(position=vec4(a.pos, 0.0, 1.0), id=a.id, hashed=h)

@fragment
def fs(b: Bits, v: Out) -> vec4:
    low = v.hashed & b.mask
    high = (v.hashed >> uint(b.shift)) % 7
    k = v.id // 3 + uint(int(low) - 1)
    return vec4(float(low) / 255.0, float(high) / 7.0, float(k % 2), 1.0)
