"""Two variants whose code is the same: FLAVOR is declared but read nowhere."""
from shaderkit.lang import *

FLAVOR = option(0, choices=[0, 1])
BRIGHT = option(False)

class Quad(Attributes):
    pos: vec2

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@vertex
def quad(a: Quad) -> V2F:
    return V2F(position=vec4(a.pos, 0.0, 1.0), uv=a.pos * 0.5 + 0.5)

@fragment
def paint(v: V2F) -> vec4:
    k = 2.0 if BRIGHT else 1.0
    return vec4(v.uv * k, 0.0, 1.0)
