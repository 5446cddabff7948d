# Golden input: mat2/mat3/mat4 uniforms and locals, matrix @ vector, matrix @ matrix, @=, column indexing,
# transpose, determinant, matrix * scalar.
from shaderkit.lang import *

class Xf(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    normal_m: mat3 = mat3(1.0)
    spin: mat2 = mat2(1.0)

class V(Attributes):
    pos: vec3
    n: vec3

class F(Varyings):
    position: vec4 = builtin.position
    n: vec3
    d: float

@vertex
def vs(x: Xf, a: V) -> F:
    mv = x.view @ x.model
    mv @= mat4(2.0)
    p = mv @ vec4(a.pos, 1.0)
    q = x.spin @ p.xy
    t = transpose(x.normal_m) * 0.5
    return F(position=vec4(q, p.z, p.w), n=t @ a.n + mv[3].xyz, d=determinant(x.normal_m))

@fragment
def fs(v: F) -> vec4:
    return vec4(normalize(v.n) * 0.5 + 0.5, v.d)
