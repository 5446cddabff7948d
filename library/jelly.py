"""Jelly, inner body: an opaque, translucent-looking core that wobbles and breathes.

The jelly is two draws of one `Jelly` uniform block: this file (the inner body, opaque) and
`jelly_shell.py` (the transparent outer body, alpha blended; it imports its code from here).
Render state differs per pass, and render state is per effect file, hence two files.

Motion, in object space, `t = time * speed`, all of it scaled by `wobble`:
- breathing: the position is scaled by `1 + breathe * sin(breathe_speed * time)`;
- inner wobble (the course project's): `y += sin(4t + 8x) * 0.04 + cos(4t + 8x) * 0.05`,
  `x += normal.x * clamp(sin(t) * 0.05, 0, 2)`;
- outer wobble (used by the shell): `x += clamp(sin(t) * 0.01, 0, 1)`,
  `y += clamp(0.03 * sin(4t + 8x) - 0.05 * cos(4t + 8x), 0, 1)`.
Normals follow the `y += g(x)` shear analytically (`n' = (n.x - g'(x) * n.y, n.y, n.z)`, the
inverse-transpose of the shear's Jacobian); the small normal-direction push is ignored.

Shading: Blinn-Phong from one point light plus the Barre-Brisebois & Bouchard translucency
term (library.lighting), attenuated by distance like the diffuse, so a light behind the jelly
shines through it. Tuned defaults: `trans_power` 1.0 (keep 0.7 ... 1.5), `trans_scale` 24
(>= 20; `thickness` is small to match), `trans_distortion` 0.25.

Uniforms (`Jelly`): the scene contract (`model view proj camera_pos time light_pos
light_color ambient light_falloff`), `body_color`, `shell_color`, `sub_color`, `spec_color`,
`shininess`, `speed`, `wobble`, `breathe`, `breathe_speed`, `trans_distortion`,
`trans_power`, `trans_scale`, `thickness`, and for the shell `shell_alpha_min` /
`shell_alpha_max` (0.4 / 0.7, more opaque at grazing angles) and `shell_inflate` (push along
the normal so the shell can reuse the body's mesh; 0 for a separate, larger mesh).
Vertex input: `Mesh` (library.common). Entry points: `jelly_vs`, `jelly_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, Surface, normal_matrix
from library.lighting import blinn_phong, point_attenuation, safe_normalize, translucency


state = RenderState(blend="opaque", depth_write=True, cull="back", queue="geometry")


class Jelly(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    camera_pos: vec3 = vec3(0.0, 1.5, 4.0)
    time: float = 0.0
    light_pos: vec3 = vec3(-2.0, 3.0, -3.0)
    light_color: vec3 = vec3(1.0, 0.97, 0.92)
    ambient: vec3 = vec3(0.12, 0.12, 0.14)
    light_falloff: float = 0.02
    body_color: vec3 = vec3(0.2, 0.85, 0.35)
    shell_color: vec3 = vec3(0.55, 1.0, 0.65)
    sub_color: vec3 = vec3(1.0, 0.6, 0.35)
    spec_color: vec3 = vec3(0.6)
    shininess: float = 64.0
    speed: float = 1.0
    wobble: float = 1.0
    breathe: float = 0.03
    breathe_speed: float = 2.0
    trans_distortion: float = 0.25
    trans_power: float = 1.0
    trans_scale: float = 24.0
    thickness: float = 0.04
    shell_alpha_min: float = 0.4
    shell_alpha_max: float = 0.7
    shell_inflate: float = 0.04


class Deformed(Struct):
    position: vec3
    normal: vec3


def breathe(p: Jelly, pos: vec3) -> vec3:
    return pos * (1.0 + p.breathe * sin(p.breathe_speed * p.time))


def inner_wobble(p: Jelly, pos: vec3, n: vec3) -> Deformed:
    t = p.time * p.speed
    ph = 4.0 * t + 8.0 * pos.x
    g = (sin(ph) * 0.04 + cos(ph) * 0.05) * p.wobble
    dg = 8.0 * (cos(ph) * 0.04 - sin(ph) * 0.05) * p.wobble  # d g / d x
    q = vec3(pos.x + n.x * clamp(sin(t) * 0.05, 0.0, 2.0) * p.wobble, pos.y + g, pos.z)
    return Deformed(position=q, normal=vec3(n.x - dg * n.y, n.y, n.z))


def outer_wobble(p: Jelly, pos: vec3, n: vec3) -> Deformed:
    t = p.time * p.speed
    ph = 4.0 * t + 8.0 * pos.x
    raw = 0.03 * sin(ph) - 0.05 * cos(ph)
    g = clamp(raw, 0.0, 1.0) * p.wobble
    dg = 8.0 * (0.03 * cos(ph) + 0.05 * sin(ph)) * p.wobble if 0.0 < raw < 1.0 else 0.0
    q = vec3(pos.x + clamp(sin(t) * 0.01, 0.0, 1.0) * p.wobble, pos.y + g, pos.z)
    return Deformed(position=q, normal=vec3(n.x - dg * n.y, n.y, n.z))


def to_surface(p: Jelly, d: Deformed, uv: vec2) -> Surface:
    world = p.model @ vec4(d.position, 1.0)
    n = safe_normalize(normal_matrix(p.model) @ d.normal)
    return Surface(position=p.proj @ p.view @ world, world_pos=world.xyz, normal=n, uv=uv)


def jelly_light(p: Jelly, s: Surface, albedo: vec3) -> vec3:
    """Ambient + attenuated Blinn-Phong + attenuated translucency."""
    n = safe_normalize(s.normal)
    to_light = p.light_pos - s.world_pos
    l = safe_normalize(to_light)
    v = safe_normalize(p.camera_pos - s.world_pos)
    att = point_attenuation(length(to_light), p.light_falloff)
    direct = blinn_phong(n, l, v, p.light_color, albedo, p.spec_color, p.shininess)
    trans = translucency(n, l, v, p.trans_distortion, p.trans_power, p.trans_scale, att, p.thickness,
                         p.sub_color, albedo, p.light_color)
    return p.ambient * albedo + att * direct + trans


@vertex
def jelly_vs(p: Jelly, a: Mesh) -> Surface:
    return to_surface(p, inner_wobble(p, breathe(p, a.position), a.normal), a.uv)


@fragment
def jelly_fs(p: Jelly, s: Surface) -> vec4:
    return vec4(jelly_light(p, s, p.body_color), 1.0)
