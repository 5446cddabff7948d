"""A small parallax-occlusion-like effect for the variant tests: ray-march a height map."""
from shaderkit.lang import *

MODE = option(0, choices=[0, 1, 2, 3])        # 0 flat, 1 offset, 2 steep, 3 occlusion
STEPS = option(16, choices=[8, 16, 32, 64])   # ray-march steps
SHADOW = option(False)                        # self-shadowing along the light ray

requires(MODE >= 2 or STEPS == 16)            # only marching modes choose a step count
requires(SHADOW, MODE == 3)                   # shadows need the occlusion march

class Params(Uniforms):
    light_dir: vec3 = vec3(0.3, 0.5, 0.8)
    height_scale: float = 0.05
    tint: vec4 = vec4(1.0, 1.0, 1.0, 1.0)
    model: mat4 = mat4(1.0)

albedo = Texture2D(filter="linear", wrap="repeat")
height = Texture2D(filter="linear", wrap="repeat")

class Mesh(Attributes):
    pos: vec3
    uv: vec2

class V2F(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    view: vec3

state = RenderState(blend="alpha", depth_write=False, cull="back")

def depth_at(uv: vec2) -> float:
    return 1.0 - sample_lod(height, uv, 0.0).r

def march(uv: vec2, view: vec3, scale: float) -> vec2:
    delta = view.xy / max(view.z, 0.05) * scale / float(STEPS)
    layer = 1.0 / float(STEPS)
    d = 0.0
    p = uv
    for i in range(STEPS):
        if depth_at(p) <= d:
            break
        p = p - delta
        d += layer
    if MODE == 3:
        prev = p + delta
        after = depth_at(p) - d
        before = depth_at(prev) - d + layer
        w = after / (after - before)
        p = mix(p, prev, w)
    return p

def shadow(uv: vec2, light: vec3, scale: float) -> float:
    lit = 1.0
    step_uv = light.xy / max(light.z, 0.05) * scale / float(STEPS)
    d = depth_at(uv)
    p = uv
    for i in range(STEPS):
        p = p + step_uv
        d -= 1.0 / float(STEPS)
        if d <= 0.0:
            break
        if depth_at(p) < d:
            lit = 0.4
            break
    return lit

@vertex
def mesh(p: Params, a: Mesh) -> V2F:
    world = p.model @ vec4(a.pos, 1.0)
    return V2F(position=world, uv=a.uv, view=normalize(vec3(0.0, 0.0, 1.0) - world.xyz))

@fragment
def shade(p: Params, v: V2F) -> vec4:
    uv = v.uv
    if MODE == 1:
        uv = uv - v.view.xy * (depth_at(uv) * p.height_scale)
    elif MODE >= 2:
        uv = march(uv, v.view, p.height_scale)
    c = sample(albedo, uv) * p.tint
    if SHADOW:
        c = vec4(c.rgb * shadow(uv, normalize(p.light_dir), p.height_scale), c.a)
    return c
