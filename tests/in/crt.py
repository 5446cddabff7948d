"""CRT monitor: barrel warp, scanlines, chroma shift and vignette."""
from shaderkit.lang import *          # allowed and ignored by the compiler

from library.noise import hash12      # another effect module: its functions, structs, constants

LINES = 240.0                         # a module constant
CURVED = option(True)                 # compile-time option: one variant per value
TAPS = option(3, choices=[1, 3, 5])   # compile-time option with a closed set of values

class Params(Uniforms):               # one uniform block (std140 in GLSL, var<uniform> in WGSL)
    resolution: vec2 = vec2(320.0, 240.0)
    scan_strength: float = 0.35
    chroma: float = 0.003
    time: float = 0.0

screen = Texture2D(filter="linear", wrap="clamp")   # texture + its sampler state

class Quad(Attributes):               # vertex inputs
    pos: vec2

class V2F(Varyings):                  # vertex -> fragment
    position: vec4 = builtin.position # the clip-space position
    uv: vec2

state = RenderState(blend="opaque", depth_write=True, cull="none")

def warp(uv: vec2, k: vec2) -> vec2:
    p = uv * 2.0 - 1.0
    p = p * vec2(1.0 + p.y * p.y * k.x, 1.0 + p.x * p.x * k.y)
    return p * 0.5 + 0.5

@vertex
def fullscreen(a: Quad) -> V2F:
    return V2F(position=vec4(a.pos, 0.0, 1.0), uv=a.pos * 0.5 + 0.5)

@fragment
def crt(p: Params, v: V2F) -> vec4:
    uv = warp(v.uv, vec2(0.031, 0.041)) if CURVED else v.uv
    if uv.x < 0.0 or uv.x > 1.0 or uv.y < 0.0 or uv.y > 1.0:
        return vec4(0.0, 0.0, 0.0, 1.0)
    r = sample_lod(screen, uv + vec2(p.chroma, 0.0), 0.0).r
    g = sample_lod(screen, uv, 0.0).g
    b = sample_lod(screen, uv - vec2(p.chroma, 0.0), 0.0).b
    scan = 1.0 - p.scan_strength * (0.5 - 0.5 * cos(uv.y * LINES * TAU))
    return vec4(vec3(r, g, b) * scan, 1.0)
