"""Shared mesh interface for the library's lit effects, and a debug view of it.

Every mesh effect in `library/` reads the same vertex attributes and passes the same basic
varyings, so an engine binds one vertex layout for all of them:

- `Mesh`: `position` (object space), `normal` (object space, unit length), `uv`.
- `MeshT`: `Mesh` plus `tangent` (object space, along +u); the bitangent is `cross(normal,
  tangent)`, i.e. right-handed tangent frames with +v along the bitangent.
- `Surface`: clip `position`, `world_pos`, world `normal`, `uv`.

Helpers: `normal_matrix(model)` (exact for non-uniform scale, unlike `mat3(model)`),
`surface(...)` (the ordinary vertex transform), `mip_level(uv, size)` (the LOD an implicit
`sample` would pick, so code after a data-dependent loop can use `sample_lod`).

Entry points (a debug view, so the module can be compiled and checked on its own):
`normals_vs` / `normals_fs` show the world normal as a colour (`n * 0.5 + 0.5`).
Uniforms (`View`): `model`, `view`, `proj`.
"""

from shaderkit.lang import *


class Mesh(Attributes):
    position: vec3
    normal: vec3
    uv: vec2


class MeshT(Attributes):
    position: vec3
    normal: vec3
    uv: vec2
    tangent: vec3


class Surface(Varyings):
    position: vec4 = builtin.position
    world_pos: vec3
    normal: vec3
    uv: vec2


def normal_matrix(model: mat4) -> mat3:
    """The cofactor matrix of the upper 3x3 (= det * inverse-transpose), sign-corrected so a
    mirroring transform keeps normals pointing outwards; normalize after multiplying."""
    m = mat3(model)
    c = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]))
    return c * (-1.0 if determinant(m) < 0.0 else 1.0)


def surface(model: mat4, view: mat4, proj: mat4, pos: vec3, normal: vec3, uv: vec2) -> Surface:
    """Object-space position and normal -> clip position, world position, world normal."""
    world = model @ vec4(pos, 1.0)
    n = normalize(normal_matrix(model) @ normal)
    return Surface(position=proj @ view @ world, world_pos=world.xyz, normal=n, uv=uv)


def mip_level(uv: vec2, size: vec2) -> float:
    """The mip level an implicit-LOD `sample` would use at `uv` for a texture of `size` texels.
    Call it in uniform control flow (it uses derivatives)."""
    t = uv * size
    rho = max(dot(dpdx(t), dpdx(t)), dot(dpdy(t), dpdy(t)))
    return max(0.5 * log2(max(rho, 1e-8)), 0.0)


class View(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)


@vertex
def normals_vs(u: View, a: Mesh) -> Surface:
    return surface(u.model, u.view, u.proj, a.position, a.normal, a.uv)


@fragment
def normals_fs(s: Surface) -> vec4:
    return vec4(normalize(s.normal) * 0.5 + 0.5, 1.0)
