"""A 150-line effect for the compile benchmark: lit, parallax-mapped, fogged, with options."""
from shaderkit.lang import *

STEPS_MAX = 32
SHADOWS = option(True)
FOG = option(True)
TONEMAP = option(1, choices=[0, 1, 2])


class Scene(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    camera: vec3 = vec3(0.0, 1.0, 3.0)
    light_dir: vec3 = vec3(0.3, 1.0, 0.2)
    light_color: vec3 = vec3(1.0, 0.95, 0.9)
    ambient: vec3 = vec3(0.08, 0.09, 0.11)
    height_scale: float = 0.08
    shininess: float = 48.0
    fog_density: float = 0.06
    fog_color: vec3 = vec3(0.5, 0.55, 0.6)
    exposure: float = 1.2
    time: float = 0.0


albedo_map = Texture2D(filter="linear", wrap="repeat")
height_map = Texture2D(filter="linear", wrap="repeat")


class Vertex(Attributes):
    position: vec3
    normal: vec3
    tangent: vec3
    uv: vec2


class Frag(Varyings):
    clip: vec4 = builtin.position
    world: vec3
    uv: vec2
    view_ts: vec3
    light_ts: vec3
    normal: vec3


class Surface(Struct):
    color: vec3
    normal: vec3
    uv: vec2


state = RenderState(blend="opaque", depth_write=True, cull="back")


def tbn(n: vec3, t: vec3) -> mat3:
    nn = normalize(n)
    tt = normalize(t - nn * dot(nn, t))
    bb = cross(nn, tt)
    return mat3(tt, bb, nn)


def depth_at(tex: Texture2D, uv: vec2) -> float:
    return 1.0 - sample_lod(tex, uv, 0.0).r


def parallax(tex: Texture2D, uv: vec2, view: vec3, scale: float) -> vec2:
    layers = mix(float(STEPS_MAX), 8.0, abs(view.z))
    step_depth = 1.0 / layers
    delta = view.xy / max(view.z, 0.05) * scale / layers
    cur = uv
    depth = 0.0
    sampled = depth_at(tex, cur)
    for i in range(STEPS_MAX):
        if depth >= sampled or float(i) >= layers:
            break
        cur -= delta
        sampled = depth_at(tex, cur)
        depth += step_depth
    prev = cur + delta
    after = sampled - depth
    before = depth_at(tex, prev) - depth + step_depth
    w = after / (after - before) if abs(after - before) > 1e-6 else 0.0
    return mix(cur, prev, w)


def soft_shadow(tex: Texture2D, uv: vec2, light: vec3, scale: float) -> float:
    if light.z <= 0.0:
        return 0.0
    start = depth_at(tex, uv)
    shadow = 0.0
    steps = 8
    delta = light.xy / light.z * scale / float(steps)
    for i in range(1, steps + 1):
        d = depth_at(tex, uv + delta * float(i))
        shadow = max(shadow, (start - d - float(i) / float(steps) * start) * (1.0 - float(i) / float(steps)))
    return saturate(1.0 - shadow * 4.0)


def shade(s: Surface, light: vec3, view: vec3, sc: Scene) -> vec3:
    n = normalize(s.normal)
    h = normalize(light + view)
    diffuse = max(dot(n, light), 0.0)
    spec = pow(max(dot(n, h), 0.0), sc.shininess) if diffuse > 0.0 else 0.0
    return s.color * (sc.ambient + sc.light_color * diffuse) + sc.light_color * spec * 0.25


def tonemap(c: vec3, exposure: float) -> vec3:
    x = c * exposure
    if TONEMAP == 1:
        return x / (x + 1.0)
    if TONEMAP == 2:
        a = 2.51
        b = 0.03
        cc = 2.43
        d = 0.59
        e = 0.14
        return saturate((x * (a * x + b)) / (x * (cc * x + d) + e))
    return saturate(x)


@vertex
def vs(v: Vertex, sc: Scene) -> Frag:
    world = (sc.model @ vec4(v.position, 1.0)).xyz
    normal = (sc.model @ vec4(v.normal, 0.0)).xyz
    tangent = (sc.model @ vec4(v.tangent, 0.0)).xyz
    m = transpose(tbn(normal, tangent))
    view_ts = m @ (sc.camera - world)
    light_ts = m @ normalize(sc.light_dir)
    clip = sc.proj @ sc.view @ vec4(world, 1.0)
    return Frag(clip=clip, world=world, uv=v.uv, view_ts=view_ts, light_ts=light_ts, normal=normal)


@fragment
def fs(f: Frag, sc: Scene) -> vec4:
    view = normalize(f.view_ts)
    uv = parallax(height_map, f.uv, view, sc.height_scale)
    if uv.x < -4.0 or uv.y < -4.0:
        discard()
    light = normalize(f.light_ts)
    dx = sample_lod(height_map, uv + vec2(1.0 / 256.0, 0.0), 0.0).r - sample_lod(height_map, uv, 0.0).r
    dy = sample_lod(height_map, uv + vec2(0.0, 1.0 / 256.0), 0.0).r - sample_lod(height_map, uv, 0.0).r
    n = normalize(vec3(-dx * 4.0, -dy * 4.0, 1.0))
    base = sample(albedo_map, uv).rgb
    surf = Surface(color=base, normal=n, uv=uv)
    color = shade(surf, light, view, sc)
    if SHADOWS:
        color *= 0.35 + 0.65 * soft_shadow(height_map, uv, light, sc.height_scale)
    if FOG:
        dist = length(sc.camera - f.world)
        fog = 1.0 - exp(-sc.fog_density * dist)
        color = mix(color, sc.fog_color, saturate(fog))
    color = tonemap(color, sc.exposure)
    gamma = vec3(1.0 / 2.2)
    return vec4(pow(max(color, vec3(0.0)), gamma), 1.0)
