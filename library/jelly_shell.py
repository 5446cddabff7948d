"""Jelly, outer body: the transparent shell drawn over `jelly.py`'s inner body.

Same `Jelly` uniform block as the inner body (bind the same values to both draws); see
`jelly.py` for the motion, the shading and every uniform. The shell uses the outer wobble,
breathes with the body, is pushed `shell_inflate` along its normal (so the body's mesh can be
reused), and is shaded with the same Blinn-Phong + translucency in `shell_color`. Its alpha
goes from `shell_alpha_min` facing the eye to `shell_alpha_max` at grazing angles (0.4 ...
0.7 by default), a cheap Fresnel.

Render state: alpha blended, depth tested but not written, back faces culled, transparent
queue: draw it after the opaque inner body (and after other opaque objects), sorted with the
other transparent objects back to front.
Vertex input: `Mesh` (library.common). Entry points: `shell_vs`, `shell_fs`.
"""

from shaderkit.lang import *

from library.common import Mesh, Surface
from library.jelly import Jelly, breathe, jelly_light, outer_wobble, to_surface
from library.lighting import fresnel_rim, safe_normalize

state = RenderState(blend="alpha", depth_test=True, depth_write=False, cull="back", queue="transparent")


@vertex
def shell_vs(p: Jelly, a: Mesh) -> Surface:
    pos = breathe(p, a.position + a.normal * p.shell_inflate)
    return to_surface(p, outer_wobble(p, pos, a.normal), a.uv)


@fragment
def shell_fs(p: Jelly, s: Surface) -> vec4:
    v = safe_normalize(p.camera_pos - s.world_pos)
    alpha = mix(p.shell_alpha_min, p.shell_alpha_max, fresnel_rim(safe_normalize(s.normal), v, 2.0))
    return vec4(jelly_light(p, s, p.shell_color), alpha)
