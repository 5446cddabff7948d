# Golden input: a compute entry (glsl450 and WGSL only) with uint built-ins, texel_fetch, names that are
# reserved words in the targets (texture, filter, common, smooth, output, sample) and INT_MIN.
from shaderkit.lang import *

class CS(Attributes):
    gid: uvec3 = builtin.global_invocation_id
    lidx: uint = builtin.local_invocation_index

class K(Uniforms):
    scale: float = 2.0
    sample: int = 3

src = Texture2D(filter="nearest", wrap="clamp")

def texture(filter: vec2, common: int) -> vec2:
    output = filter * float(common // 2)
    return output

@compute(workgroup_size=(8, 8, 1))
def fill(p: K, c: CS) -> vec4:
    smooth = texture(vec2(c.gid.xy) * p.scale, p.sample)
    t = texel_fetch(src, ivec2(c.gid.xy), 0)
    return vec4(smooth, float(c.lidx), t.a) + t * float(-2147483647 - 1)
