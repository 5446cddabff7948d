# Golden input: a vertex + fragment pair: mat2/mat3/bool uniforms, a struct, a texture, while loops with
# break/continue, discard, int // and %, swizzle assignment, a conditional expression; option STEPS.
from shaderkit.lang import *

STEPS = option(4, choices=[2, 4])

class Light(Struct):
    dir: vec3
    color: vec3

class Params(Uniforms):
    time: float = 0.0
    rot: mat2 = mat2(1.0)
    basis: mat3 = mat3(1.0)
    enabled: bool = True
    count: int = 3
    tint: vec3 = vec3(1.0, 0.5, 0.25)

albedo = Texture2D(filter="nearest", wrap="repeat")

class Mesh(Attributes):
    pos: vec3
    uv: vec2
    id: int

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    id: int
    normal: vec3

def lambert(l: Light, n: vec3) -> vec3:
    return l.color * max(dot(n, l.dir), 0.0)

def cells(i: int, n: int) -> int:
    return i // n + i % n

@vertex
def mesh(p: Params, m: Mesh) -> V2F:
    xy = p.rot @ m.pos.xy
    return V2F(position=vec4(xy, m.pos.z, 1.0), uv=m.uv, id=m.id, normal=p.basis @ vec3(0.0, 0.0, 1.0))

@fragment
def shade(p: Params, v: V2F) -> vec4:
    if v.uv.x < 0.0:
        discard()
    input = sample(albedo, v.uv)
    acc = vec3(0.0)
    j = 0
    while j < STEPS:
        j += 1
        if j == 1:
            continue
        acc += input.rgb * float(cells(j - 3, 2))
    k = 0
    while k < p.count:
        k += 1
        if k > 10:
            break
    c = acc + lambert(Light(dir=normalize(vec3(1.0, 1.0, 0.0)), color=p.tint), v.normal)
    c.xz = c.zx
    if not p.enabled:
        return vec4(c, 1.0)
    f = fract(p.time) // 0.25 + v.position.x % 2.0
    return vec4(c * f, 1.0) if v.id % 2 == 0 else vec4(saturate(c), round(f))
