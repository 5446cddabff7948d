# Golden input: imports: a sibling module's struct, function and constant, and a bundled library function.
from shaderkit.lang import *

from modules.palette import GAMMA, Swatch, tone
from library.noise import hash12

class Px(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def shade(v: Px) -> vec4:
    s = Swatch(base=vec3(v.uv, 0.5), weight=0.75)
    return vec4(tone(s, hash12(v.uv * 64.0)), 1.0 / GAMMA)
