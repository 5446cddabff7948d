"""Melt: an object slumps down and spreads into a puddle on the floor.

Vertex displacement, in world space (the floor is the plane y = `surf_point`):
1. slide: shader-driven (`ANIMATED = False`) vertices move down by `rate * time * 0.1`, but
   never below the floor, and a vertex that already is below it stays where it is. Animated
   (`ANIMATED = True`) the scene moves the object's `model` transform towards the ground and
   drives `melt_var` / `melt_form` from its timeline; the shader applies them and never moves a
   vertex vertically. In neither mode does a vertex ever move up.
2. melt fraction `m = 1 - saturate((y - surf_point) / melt_form)`, reshaped by Perlin's
   smootherstep: 1 on the floor, 0 from `melt_form` above it.
3. spread: x and z move outwards along the normal's x and z by `m * melt_var` (shader-driven,
   `melt_var` grows in with the slide, so time 0 is the untouched mesh); the z spread is scaled
   by `noise_tex` (red channel, `sample_lod(noise_tex, uv, 0.0)`, mixed in by
   `noise_amount`) so the puddle's rim is not a perfect copy of the outline.
Normals are recomputed by finite differences of the same displacement along two tangents, so
the puddle's top faces up and the lighting follows the slump. Fragment: Blinn-Phong; melted
parts get a wetter (tighter, brighter) highlight.

Uniforms: the scene contract (`model view proj camera_pos time light_pos light_color ambient
light_falloff`), `base_color`, `spec_color`, `shininess`, `rate` (slide speed, 0.1 world units
per second per unit of rate), `surf_point` (floor height, put it a hair above the floor to
avoid z-fighting, e.g. 0.002), `melt_form` (height of the melting band, > 0), `melt_var`
(spread in world units), `noise_amount` (0 = uniform spread ... 1 = fully noise-scaled).
Texture: `noise_tex` (any tileable greyscale noise; red channel is used).
Vertex input: `Mesh` (library.common). Entry points: `melt_vs`, `melt_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, normal_matrix
from library.lighting import point_light, smootherstep01

ANIMATED = option(False)
EPS = 0.01  # finite-difference step for the normals, world units
UNDERSIDE = 0.001  # how far below the top the flattened underside settles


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
    base_color: vec3 = vec3(0.85, 0.25, 0.2)
    spec_color: vec3 = vec3(0.4)
    shininess: float = 32.0
    rate: float = 1.0
    surf_point: float = 0.002
    melt_form: float = 0.5
    melt_var: float = 0.45
    noise_amount: float = 0.8


noise_tex = Texture2D(filter="linear", wrap="repeat")


class Melted(Varyings):
    position: vec4 = builtin.position
    world_pos: vec3
    normal: vec3
    uv: vec2
    melt: float


def melt_amount(p: Params, y: float) -> float:
    return smootherstep01(1.0 - saturate((y - p.surf_point) / max(p.melt_form, 1e-4)))


def slide(p: Params) -> float:
    return 0.0 if ANIMATED else max(p.rate * p.time * 0.1, 0.0)


def slid_y(p: Params, y: float, ny: float) -> float:
    """Down by the slide, not below the floor; a vertex already below the floor stays put.
    Downward-facing vertices stop a hair lower, so the flattened underside stays under the top."""
    return max(y - slide(p), min(y, p.surf_point + UNDERSIDE * min(ny, 0.0)))


def progress(p: Params) -> float:
    """How far the melt has come, 0 ... 1: the timeline's business when ANIMATED."""
    return 1.0 if ANIMATED else saturate(slide(p) / max(p.melt_form, 1e-4))


def displace(p: Params, w: vec3, n: vec3, zscale: float) -> vec3:
    """World position `w` with world normal `n` -> melted world position."""
    y = slid_y(p, w.y, n.y)
    m = melt_amount(p, y) * p.melt_var * progress(p)
    return vec3(w.x + n.x * m, y, w.z + n.z * m * zscale)


@vertex
def melt_vs(p: Params, a: Mesh) -> Melted:
    w = (p.model @ vec4(a.position, 1.0)).xyz
    n = normalize(normal_matrix(p.model) @ a.normal)
    zscale = mix(1.0, 2.0 * sample_lod(noise_tex, a.uv, 0.0).r, p.noise_amount)
    # two tangents around n; the displaced neighbours give the displaced surface's normal
    t = normalize(cross(n, vec3(0.0, 0.0, 1.0) if abs(n.y) > 0.9 else vec3(0.0, 1.0, 0.0)))
    b = cross(n, t)
    q = displace(p, w, n, zscale)
    dt = displace(p, w + t * EPS, n, zscale) - q
    db = displace(p, w + b * EPS, n, zscale) - q
    nn = cross(dt, db)
    nn = nn if dot(nn, n) >= 0.0 else -nn  # a flattened sliver's tangents may cross the wrong way
    pressed = q.y < w.y and q.y <= p.surf_point  # slid onto the floor: the puddle faces up
    n2 = vec3(0.0, 1.0, 0.0) if pressed or dot(nn, nn) < 1e-14 else normalize(nn)
    return Melted(position=p.proj @ p.view @ vec4(q, 1.0), world_pos=q, normal=n2, uv=a.uv,
                  melt=melt_amount(p, slid_y(p, w.y, n.y)) * progress(p))


@fragment
def melt_fs(p: Params, s: Melted) -> vec4:
    n = normalize(s.normal)
    shininess = mix(p.shininess, p.shininess * 4.0, s.melt)
    spec = p.spec_color * (1.0 + s.melt)
    c = point_light(n, s.world_pos, p.camera_pos, p.light_pos, p.light_color, p.ambient, p.light_falloff,
                    p.base_color, spec, shininess)
    return vec4(c, 1.0)
