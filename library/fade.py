"""Distance fade: an object that grows transparent away from its centre (not over time).

Alpha goes from `alpha_near` to `alpha_far` as the distance of the surface point from `center`
(object space, so the fade scales with the object) goes from `fade_start` to `fade_end`,
eased with `smoothstep`. The distance is taken per fragment from the interpolated
object-space position: exact on any mesh (a distance computed per vertex and interpolated
would be constant over a sphere's triangles). The colour is lit with Blinn-Phong.

Render state: alpha blended, depth tested, not written, back faces culled, transparent queue
(draw after opaque objects, sorted back to front).

Uniforms: the scene contract (`model view proj camera_pos time light_pos light_color ambient
light_falloff`), `base_color`, `spec_color`, `shininess`, `center`, `fade_start`, `fade_end`
(> fade_start), `alpha_near`, `alpha_far` (swap them to fade the middle out instead).
Vertex input: `Mesh` (library.common). Entry points: `fade_vs`, `fade_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, normal_matrix
from library.lighting import point_light

state = RenderState(blend="alpha", depth_test=True, depth_write=False, cull="back", queue="transparent")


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
    base_color: vec3 = vec3(0.3, 0.6, 1.0)
    spec_color: vec3 = vec3(0.5)
    shininess: float = 48.0
    center: vec3 = vec3(0.0)
    fade_start: float = 0.2
    fade_end: float = 1.0
    alpha_near: float = 1.0
    alpha_far: float = 0.0


class Faded(Varyings):
    position: vec4 = builtin.position
    world_pos: vec3
    normal: vec3
    local: vec3


@vertex
def fade_vs(p: Params, a: Mesh) -> Faded:
    world = p.model @ vec4(a.position, 1.0)
    return Faded(position=p.proj @ p.view @ world, world_pos=world.xyz,
                 normal=normalize(normal_matrix(p.model) @ a.normal), local=a.position)


@fragment
def fade_fs(p: Params, s: Faded) -> vec4:
    d = distance(s.local, p.center)
    f = smoothstep(p.fade_start, max(p.fade_end, p.fade_start + 1e-4), d)
    c = point_light(normalize(s.normal), s.world_pos, p.camera_pos, p.light_pos, p.light_color, p.ambient,
                    p.light_falloff, p.base_color, p.spec_color, p.shininess)
    return vec4(c, mix(p.alpha_near, p.alpha_far, f))
