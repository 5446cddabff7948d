"""Parallax mapping for floors and walls: offset, steep, occlusion (POM) and relief mapping.

`height_map` (red channel, tileable, 1 = top of the surface, 0 = deepest) is treated as a
layer of depth `height_scale * 0.05` uv units under the polygon: the default 1.5 gives 0.075
(a deep floor tile), the useful range is 0 ... 5 (0 = flat, 5 = 0.25 uv, extreme). The view
and light directions are brought into tangent space by the TBN frame built in the vertex
stage from `MeshT` (normal, tangent along +u, bitangent `cross(normal, tangent)` along +v);
shading happens in tangent space.

`METHOD` (option):
- 0 offset: `uv - V.xy * depth(uv) * scale`, with offset limiting (no division by V.z, so
  grazing views do not explode); one extra sample.
- 1 steep: linear search through layers to the first one under the height field.
- 2 parallax occlusion mapping (default): steep, then linear interpolation between the
  last layer above and the first below the height field.
- 3 relief: steep, then `BINARY_STEPS` halvings of the last layer step (binary search).
Layer count: `mix(LAYERS, LAYERS / 4, V.z)` (more layers at grazing angles); the loop runs at
most `LAYERS` times (option 16 / 32 / 64), so it is bounded.
`SHADOW` (option): soft self-shadowing, a march from the found point towards the light
through `SHADOW_STEPS` samples; `shadow_hardness` scales the penumbra.

All samples inside loops use `sample_lod` at the LOD an implicit sample would choose at the
unshifted uv (`mip_level`, computed in uniform control flow), which also avoids the seams
implicit derivatives give at parallax discontinuities. The lit normal comes from the height
map's central differences at the found uv. Shading: Blinn-Phong (library.lighting).

Uniforms: the scene contract (`model view proj camera_pos time light_pos light_color ambient
light_falloff`), `height_scale`, `uv_scale` (tiling), `base_color` (tints `color_map`),
`spec_color`, `shininess`, `shadow_hardness`.
Textures: `height_map`, `color_map` (both linear, repeat). Vertex input: `MeshT`.
Entry points: `parallax_vs`, `parallax_fs`.
"""

from shaderkit.lang import *

from library.common import MeshT, mip_level, normal_matrix
from library.lighting import blinn_phong, point_attenuation, safe_normalize

METHOD = option(2, choices=[0, 1, 2, 3])
LAYERS = option(32, choices=[16, 32, 64])
SHADOW = option(False)
DEPTH_PER_UNIT = 0.05  # uv units of depth per unit of height_scale
BINARY_STEPS = 6
SHADOW_STEPS = 16


class Params(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    camera_pos: vec3 = vec3(0.0, 1.5, 4.0)
    time: float = 0.0
    light_pos: vec3 = vec3(2.0, 4.0, 3.0)
    light_color: vec3 = vec3(1.0, 0.97, 0.92)
    ambient: vec3 = vec3(0.12, 0.12, 0.14)
    light_falloff: float = 0.02
    height_scale: float = 1.5
    uv_scale: vec2 = vec2(4.0, 4.0)
    base_color: vec3 = vec3(1.0)
    spec_color: vec3 = vec3(0.25)
    shininess: float = 24.0
    shadow_hardness: float = 8.0


height_map = Texture2D(filter="linear", wrap="repeat")
color_map = Texture2D(filter="linear", wrap="repeat")


class TangentSurface(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    eye_ts: vec3  # surface -> eye, tangent space (not normalised: it interpolates linearly)
    light_ts: vec3  # surface -> light, tangent space


class March(Struct):
    uv: vec2  # the first layer at or under the height field
    delta: vec2  # uv step per layer
    layer: float  # the ray's depth at uv (0 = top, 1 = bottom)
    step: float  # depth step per layer
    surface: float  # the height field's depth at uv


def depth_at(uv: vec2, lod: float) -> float:
    return 1.0 - sample_lod(height_map, uv, lod).r


def linear_search(uv: vec2, v: vec3, scale: float, lod: float) -> March:
    layers = mix(float(LAYERS), float(LAYERS) * 0.25, saturate(v.z))
    step = 1.0 / layers
    delta = v.xy / max(v.z, 0.05) * scale * step
    cur = uv
    layer = 0.0
    d = depth_at(cur, lod)
    for _ in range(LAYERS):
        if layer >= d:
            break
        cur -= delta
        layer += step
        d = depth_at(cur, lod)
    return March(uv=cur, delta=delta, layer=layer, step=step, surface=d)


def occlusion(m: March, lod: float) -> vec3:
    """POM: interpolate between the last layer above and the first under the height field."""
    prev = m.uv + m.delta
    after = m.surface - m.layer  # <= 0
    before = depth_at(prev, lod) - (m.layer - m.step)  # >= 0
    w = saturate(after / min(after - before, -1e-6))
    return vec3(mix(m.uv, prev, w), mix(m.layer, m.layer - m.step, w))


def relief(m: March, lod: float) -> vec3:
    """Binary search between the last layer above (a) and the first under (b) the height field."""
    uv_a = m.uv + m.delta
    d_a = m.layer - m.step
    uv_b = m.uv
    d_b = m.layer
    for _ in range(BINARY_STEPS):
        uv_m = (uv_a + uv_b) * 0.5
        d_m = (d_a + d_b) * 0.5
        if depth_at(uv_m, lod) <= d_m:  # under (or on) the height field
            uv_b = uv_m
            d_b = d_m
        else:
            uv_a = uv_m
            d_a = d_m
    return vec3(uv_b, d_b)


def parallax(uv: vec2, v: vec3, scale: float, lod: float) -> vec3:
    """(shifted uv, depth there) for tangent-space view direction `v`."""
    if METHOD == 0:
        d = depth_at(uv, lod)
        return vec3(uv - v.xy * d * scale, d)
    m = linear_search(uv, v, scale, lod)
    if METHOD == 1:
        return vec3(m.uv, m.surface)
    if METHOD == 2:
        return occlusion(m, lod)
    return relief(m, lod)


def self_shadow(uv: vec2, d0: float, l: vec3, scale: float, hardness: float, lod: float) -> float:
    """1 = lit; the largest (ray depth - height-field depth) on the way to the light darkens."""
    if l.z <= 0.0 or d0 <= 0.0:
        return 1.0
    total = l.xy / max(l.z, 0.05) * d0 * scale  # uv shift until the ray leaves the layer
    occ = 0.0
    for i in range(SHADOW_STEPS):
        f = (float(i) + 1.0) / float(SHADOW_STEPS)
        occ = max(occ, (d0 * (1.0 - f) - depth_at(uv + total * f, lod)) * (1.0 - f))
    return 1.0 - saturate(occ * hardness)


def height_normal(uv: vec2, scale: float, lod: float, size: vec2) -> vec3:
    """Tangent-space normal of the height field (height in uv units = h * scale)."""
    e = exp2(lod) / size  # one texel of the mip level in use
    ex = vec2(e.x, 0.0)
    ey = vec2(0.0, e.y)
    dx = sample_lod(height_map, uv + ex, lod).r - sample_lod(height_map, uv - ex, lod).r
    dy = sample_lod(height_map, uv + ey, lod).r - sample_lod(height_map, uv - ey, lod).r
    return normalize(vec3(-dx / (2.0 * e.x) * scale, -dy / (2.0 * e.y) * scale, 1.0))


@vertex
def parallax_vs(p: Params, a: MeshT) -> TangentSurface:
    world = p.model @ vec4(a.position, 1.0)
    n = normalize(normal_matrix(p.model) @ a.normal)
    t = safe_normalize(mat3(p.model) @ a.tangent)
    t = safe_normalize(t - n * dot(n, t))  # Gram-Schmidt: an orthonormal TBN
    tbn_t = transpose(mat3(t, cross(n, t), n))  # world -> tangent space
    return TangentSurface(position=p.proj @ p.view @ world, uv=a.uv * p.uv_scale,
                          eye_ts=tbn_t @ (p.camera_pos - world.xyz), light_ts=tbn_t @ (p.light_pos - world.xyz))


@fragment
def parallax_fs(p: Params, s: TangentSurface) -> vec4:
    size = vec2(texture_size(height_map, 0))
    lod = mip_level(s.uv, size)  # before any branch: derivatives need uniform control flow
    clod = mip_level(s.uv, vec2(texture_size(color_map, 0)))
    v = safe_normalize(s.eye_ts)
    l = safe_normalize(s.light_ts)
    scale = clamp(p.height_scale, 0.0, 5.0) * DEPTH_PER_UNIT
    found = parallax(s.uv, v, scale, lod)
    uv = found.xy
    shadow = self_shadow(uv, found.z, l, scale, p.shadow_hardness, lod) if SHADOW else 1.0
    albedo = sample_lod(color_map, uv, clod).rgb * p.base_color
    att = point_attenuation(length(s.light_ts), p.light_falloff)
    direct = blinn_phong(height_normal(uv, scale, lod, size), l, v, p.light_color, albedo, p.spec_color,
                         p.shininess)
    return vec4(p.ambient * albedo + att * shadow * direct, 1.0)
