"""Toon: quantised diffuse bands, a hard highlight, and light shining through.

Diffuse `N.L` is cut into `bands` flat steps (library.lighting `toon_bands`: 0 ... 1) that
blend from `shade_color` (the darkest band) to `base_color`; the highlight is a hard disc
where `N.H > 1 - spec_size`; the Barre-Brisebois & Bouchard translucency term is added on top
(smooth, so a back light gives a soft glow through the silhouette, in `sub_color`). The
light is attenuated by distance like every library effect.

Uniforms: the scene contract (`model view proj camera_pos time light_pos light_color ambient
light_falloff`), `base_color`, `shade_color`, `bands` (>= 2), `spec_color`, `spec_size`,
`sub_color`, `trans_distortion`, `trans_power` (0.7 ... 1.5), `trans_scale` (>= 20),
`thickness`. Vertex input: `Mesh` (library.common). Entry points: `toon_vs`, `toon_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, Surface, surface
from library.lighting import point_attenuation, safe_normalize, toon_bands, translucency

state = RenderState(blend="opaque", depth_test=True, depth_write=True, cull="back", queue="geometry")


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
    base_color: vec3 = vec3(1.0, 0.55, 0.25)
    shade_color: vec3 = vec3(0.35, 0.15, 0.2)
    bands: float = 3.0
    spec_color: vec3 = vec3(1.0)
    spec_size: float = 0.02
    sub_color: vec3 = vec3(1.0, 0.4, 0.2)
    trans_distortion: float = 0.25
    trans_power: float = 1.0
    trans_scale: float = 20.0
    thickness: float = 0.04


@vertex
def toon_vs(p: Params, a: Mesh) -> Surface:
    return surface(p.model, p.view, p.proj, a.position, a.normal, a.uv)


@fragment
def toon_fs(p: Params, s: Surface) -> vec4:
    n = safe_normalize(s.normal)
    to_light = p.light_pos - s.world_pos
    l = safe_normalize(to_light)
    v = safe_normalize(p.camera_pos - s.world_pos)
    att = point_attenuation(length(to_light), p.light_falloff)
    ndl = dot(n, l)
    diffuse = mix(p.shade_color, p.base_color, toon_bands(ndl, p.bands))
    highlight = step(1.0 - p.spec_size, dot(n, safe_normalize(l + v))) if ndl > 0.0 else 0.0
    trans = translucency(n, l, v, p.trans_distortion, p.trans_power, p.trans_scale, att, p.thickness,
                         p.sub_color, p.base_color, p.light_color)
    c = p.ambient * p.base_color + att * p.light_color * (diffuse + p.spec_color * highlight) + trans
    return vec4(c, 1.0)
