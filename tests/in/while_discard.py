# Golden input: while/continue, discard, a bool uniform, an int varying (flat), swizzle += and int //.
class P(Uniforms):
    n: int = 4
    gain: float = 0.5
    invert: bool = False

class Quad(Attributes):
    pos: vec2

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    cell: int

@vertex
def vs(a: Quad) -> V2F:
    return V2F(position=vec4(a.pos, 0.0, 1.0), uv=a.pos * 0.5 + 0.5, cell=int(a.pos.x * 4.0))

@fragment
def fs(p: P, v: V2F) -> vec4:
    c = vec4(0.0, 0.0, 0.0, 1.0)
    i = 0
    while i < p.n:
        i += 1
        if i % 2 == 0:
            continue
        c.rg += vec2(v.uv.x * p.gain, float(v.cell // 3))
    if p.invert:
        c.rgb = 1.0 - c.rgb
    if c.r < 0.0:
        discard()
    return c
