"""Outline for transparent objects: a Fresnel-rim shell drawn over the object.

Draw the object's mesh a second time with this effect, after the object itself. The vertices
are pushed `width` outwards along the normal (world units, or `width` pixels on screen with
`SCREEN_SPACE`), only front faces are drawn, and the alpha is a rim term: `smoothstep` of
`1 - |N.V|` around `threshold`. Facing the eye the shell is fully transparent; towards the
silhouette it turns into the outline, and the push makes it reach just past the silhouette.

Why this works on a transparent object, where the usual inverted hull does not: an inverted
hull draws the back faces of a grown copy with front-face culling and relies on the object's
own depth to hide everything but the rim. A transparent object writes no depth and shows what
is behind it, so the hull's back faces show through the whole body and tint it. This shell
draws no back faces, so nothing behind the body is added; it writes no depth, so other
transparent objects still blend correctly; and it depth-tests only against opaque geometry,
which hides the rim where the object is occluded. Flat faces seen head-on have no rim (the
price of a Fresnel outline): the silhouette of curved objects is what it outlines.

Render state: alpha blended, depth tested, not written, back faces culled, transparent queue
(submit it right after the object it outlines).

Uniforms: `model view proj camera_pos`, `resolution` (render-target size, for
`SCREEN_SPACE`), `outline_color`, `width`, `threshold`, `softness` (> 0), `opacity`.
Vertex input: `Mesh` (library.common). Entry points: `outline_vs`, `outline_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, normal_matrix
from library.lighting import safe_normalize

SCREEN_SPACE = option(False)

state = RenderState(blend="alpha", depth_test=True, depth_write=False, cull="back", queue="transparent")


class Params(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    camera_pos: vec3 = vec3(0.0, 1.5, 4.0)
    time: float = 0.0
    resolution: vec2 = vec2(1280.0, 720.0)
    outline_color: vec3 = vec3(0.05, 0.9, 1.0)
    width: float = 0.02
    threshold: float = 0.7
    softness: float = 0.12
    opacity: float = 1.0


class Rim(Varyings):
    position: vec4 = builtin.position
    world_pos: vec3
    normal: vec3


@vertex
def outline_vs(p: Params, a: Mesh) -> Rim:
    n = normalize(normal_matrix(p.model) @ a.normal)
    world = (p.model @ vec4(a.position, 1.0)).xyz
    if SCREEN_SPACE:
        clip = p.proj @ p.view @ vec4(world, 1.0)
        push = (p.proj @ p.view @ vec4(n, 0.0)).xy
        push *= inversesqrt(max(dot(push, push), 1e-12))
        clip.xy += push * p.width * 2.0 / p.resolution * clip.w
        return Rim(position=clip, world_pos=world, normal=n)
    world += n * p.width
    return Rim(position=p.proj @ p.view @ vec4(world, 1.0), world_pos=world, normal=n)


@fragment
def outline_fs(p: Params, s: Rim) -> vec4:
    v = safe_normalize(p.camera_pos - s.world_pos)
    rim = 1.0 - saturate(abs(dot(safe_normalize(s.normal), v)))
    soft = max(p.softness, 1e-3)
    alpha = smoothstep(p.threshold - soft, p.threshold + soft, rim) * p.opacity
    return vec4(p.outline_color, alpha)
