# Golden input: for-range loops (negative step, a bound read once, continue/break) in a fragment entry.
from shaderkit.lang import *

class P(Uniforms):
    n: int = 5

def total(n: int) -> float:
    acc = 0.0
    for i in range(n * 2):
        if i == 3:
            continue
        if i > 10:
            break
        acc += float(i)
    for j in range(10, 0, -2):
        acc -= float(j)
    for k in range(n):
        n -= 1
    return acc

@fragment
def loops(p: P) -> vec4:
    return vec4(total(p.n))
