"""Lighting terms shared by the library's lit effects.

All vectors are unit length and point away from the surface: `n` normal, `l` towards the
light, `v` towards the eye. Every function stays inside the domains where GLSL, WGSL and NumPy
agree: `pow` only sees a base >= 0 and an exponent > 0, nothing divides by zero, no
`normalize` of a zero vector.

- `blinn_phong(n, l, v, light_color, albedo, spec_color, shininess)`: Lambert diffuse plus the
  Blinn-Phong half-vector highlight (no highlight where the surface faces away from the light).
- `point_light(...)`: the whole Blinn-Phong response to one point light with ambient and
  distance attenuation `1 / (1 + falloff * d^2)` (`point_attenuation`).
- `translucency(n, l, v, distortion, power, scale, attenuation, thickness, sub_color, albedo,
  light_color)`: the Barre-Brisebois & Bouchard (GDC 2011) fast subsurface term:
  `tL = L + N * distortion; tDot = pow(saturate(dot(V, -tL)), power) * scale;
  trans = attenuation * 2 * tDot * thickness * sub_color * albedo * light_color`.
  Light that enters the back of the object reaches the eye when the eye looks towards it.
- `toon_bands(ndotl, bands)`: diffuse quantised to `bands` flat steps, 0 ... 1.
- `smootherstep(e0, e1, x)` / `smootherstep01(m)`: Perlin's `m*m*m*(m*(6m - 15) + 10)`
  (C2 at both ends); `e0 < e1` is required.
- `fresnel_rim(n, v, power)`: `(1 - n.v)^power`, 1 at the silhouette, 0 facing the eye.

Entry point `preview` (fragment only) draws an analytic sphere per pixel, lit from the upper
left (`light_pos`: left half Blinn-Phong, right half toon bands) with translucency from a
light behind it (`back_light_pos`). Uniforms (`Preview`): `resolution`, `light_pos`,
`back_light_pos`, `light_color`.
"""

from shaderkit.lang import *


def safe_normalize(x: vec3) -> vec3:
    """normalize(x), or 0 where x is 0 (plain normalize gives NaN there)."""
    return x * inversesqrt(max(dot(x, x), 1e-12))


def smootherstep01(m: float) -> float:
    t = saturate(m)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def smootherstep(e0: float, e1: float, x: float) -> float:
    return smootherstep01((x - e0) / (e1 - e0))


def point_attenuation(dist: float, falloff: float) -> float:
    return 1.0 / (1.0 + max(falloff, 0.0) * dist * dist)


def blinn_phong(n: vec3, l: vec3, v: vec3, light_color: vec3, albedo: vec3, spec_color: vec3,
                shininess: float) -> vec3:
    ndl = dot(n, l)
    h = safe_normalize(l + v)
    spec = pow(max(dot(n, h), 0.0), max(shininess, 1.0)) if ndl > 0.0 else 0.0
    return light_color * (albedo * max(ndl, 0.0) + spec_color * spec)


def point_light(n: vec3, world_pos: vec3, camera_pos: vec3, light_pos: vec3, light_color: vec3,
                ambient: vec3, falloff: float, albedo: vec3, spec_color: vec3, shininess: float) -> vec3:
    to_light = light_pos - world_pos
    l = safe_normalize(to_light)
    v = safe_normalize(camera_pos - world_pos)
    att = point_attenuation(length(to_light), falloff)
    return ambient * albedo + att * blinn_phong(n, l, v, light_color, albedo, spec_color, shininess)


def translucency(n: vec3, l: vec3, v: vec3, distortion: float, power: float, scale: float,
                 attenuation: float, thickness: float, sub_color: vec3, albedo: vec3,
                 light_color: vec3) -> vec3:
    tl = l + n * distortion
    tdot = pow(saturate(dot(v, -tl)), max(power, 1e-3)) * scale
    return attenuation * 2.0 * tdot * thickness * sub_color * albedo * light_color


def toon_bands(ndotl: float, bands: float) -> float:
    b = max(floor(bands), 2.0)
    return saturate(floor(saturate(ndotl) * b) / (b - 1.0))


def fresnel_rim(n: vec3, v: vec3, power: float) -> float:
    return pow(1.0 - saturate(dot(n, v)), max(power, 1e-3))


class Preview(Uniforms):
    resolution: vec2 = vec2(512.0, 512.0)
    light_pos: vec3 = vec3(-1.5, 2.0, 1.5)
    back_light_pos: vec3 = vec3(0.8, 0.4, -3.0)
    light_color: vec3 = vec3(1.0, 0.95, 0.9)


class Pixel(Varyings):
    position: vec4 = builtin.position


@fragment
def preview(p: Preview, v: Pixel) -> vec4:
    q = (v.position.xy - 0.5 * p.resolution) / (0.45 * min(p.resolution.x, p.resolution.y))
    r2 = dot(q, q)
    if r2 >= 1.0:
        return vec4(0.05, 0.05, 0.06, 1.0)
    n = vec3(q, sqrt(1.0 - r2))  # unit sphere at the origin, eye on +z
    eye = vec3(0.0, 0.0, 1.0)
    l = safe_normalize(p.light_pos - n)
    back = safe_normalize(p.back_light_pos - n)
    albedo = vec3(0.3, 0.8, 0.4)
    trans = translucency(n, back, eye, 0.3, 1.0, 24.0, 0.5, 0.04, vec3(1.0, 0.5, 0.3), albedo, p.light_color)
    if q.x < 0.0:
        c = blinn_phong(n, l, eye, p.light_color, albedo, vec3(0.5), 48.0)
    else:
        c = albedo * p.light_color * toon_bands(dot(n, l), 3.0)
    return vec4(c + 0.08 * albedo + trans, 1.0)
