"""Standard material: the plain lit surface for floors, walls and props.

Blinn-Phong from one point light (library.lighting) with ambient and distance attenuation,
albedo = `base_color` times `albedo_map` (sRGB-agnostic: whatever the texture holds) when
`TEXTURED` (option, default True), else `base_color` alone (no texture to bind).
`uv_scale` tiles the texture (e.g. 4, 4 for a floor).

Uniforms: the scene contract (`model view proj camera_pos time light_pos light_color ambient
light_falloff`), `base_color`, `spec_color`, `shininess`, `uv_scale`, `emissive` (added
unlit, e.g. for lamps). Texture: `albedo_map` (linear, repeat).
Vertex input: `Mesh` (library.common). Entry points: `standard_vs`, `standard_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, Surface, surface
from library.lighting import point_light

TEXTURED = option(True)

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
    base_color: vec3 = vec3(0.8)
    spec_color: vec3 = vec3(0.2)
    shininess: float = 32.0
    uv_scale: vec2 = vec2(1.0, 1.0)
    emissive: vec3 = vec3(0.0)


albedo_map = Texture2D(filter="linear", wrap="repeat")


@vertex
def standard_vs(p: Params, a: Mesh) -> Surface:
    return surface(p.model, p.view, p.proj, a.position, a.normal, a.uv * p.uv_scale)


@fragment
def standard_fs(p: Params, s: Surface) -> vec4:
    albedo = p.base_color * sample(albedo_map, s.uv).rgb if TEXTURED else p.base_color
    c = point_light(normalize(s.normal), s.world_pos, p.camera_pos, p.light_pos, p.light_color, p.ambient,
                    p.light_falloff, albedo, p.spec_color, p.shininess)
    return vec4(c + p.emissive, 1.0)
