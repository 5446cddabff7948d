"""One variant does not compile: LANE=5 indexes a vec4 out of range (E045)."""
from shaderkit.lang import *

LANE = option(0, choices=[0, 1, 5])

@fragment
def pick() -> vec4:
    v = vec4(1.0, 2.0, 3.0, 4.0)
    return vec4(v[LANE])
