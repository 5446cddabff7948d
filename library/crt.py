"""CRT monitor: barrel warp, scanlines, chroma shift, shadow mask and vignette.

After Timothy Lottes' public-domain crt-lottes shader, with its defaults where they apply:
warp `(1/32, 1/24)`, `hard_scan` -8 (scanline sharpness), `hard_pix` -3 (horizontal
sharpness), `mask_dark` 0.5 / `mask_light` 1.5. The `screen` texture is read as an emulated
picture of `resolution` texels: each output pixel mixes three scanlines (Gaussian weights in
y, not normalised, which is what leaves dark gaps between the lines) of five texels each
(Gaussian in x, normalised). The chroma shift moves the red and blue reconstruction kernels
`chroma` emulated pixels right and left; it reuses the same five texels, so keep it below ~1.
Colour is filtered in linear light (`screen` holds sRGB-encoded colour, gamma 2.2) and written
back sRGB-encoded, so a CRT can film its own output.

`MASK` (option): 0 none, 1 aperture grille, 2 Lottes' "stretched VGA" shadow mask (default);
the mask is aligned to output pixels (`position.xy / mask_size`) to stay free of moire.
`CURVED` (option): barrel warp on or off. Outside the warped screen the output is black.

Entry points: `fullscreen_vs` (post-process: a quad with `pos` in [-1, 1]^2) or `monitor_vs`
(the screen of a monitor mesh in the scene: `Mesh`, `model view proj`), both feeding
`crt_fs`. For a monitor showing a render-to-texture view, render the monitor's camera into a
target of `resolution` texels (no mip chain is needed: every read is `sample_lod(.., 0.0)`) and
bind it as `screen`. A monitor that films itself (feedback) must not read the target it is
drawn into: keep two targets and swap them every frame (ping-pong). The output is clamped to
[0, 1], so the loop converges instead of growing without bound.

Uniforms (`Crt`): `model view proj` (monitor only), `resolution`, `warp`, `hard_scan`,
`hard_pix`, `chroma`, `mask_dark`, `mask_light`, `mask_size`, `vignette` (exponent, 0 = off),
`brightness` (makes up for the mask and scanline darkening).
"""

from shaderkit.lang import *

from library.common import Mesh

MASK = option(2, choices=[0, 1, 2])
CURVED = option(True)


class Crt(Uniforms):
    model: mat4 = mat4(1.0)
    view: mat4 = mat4(1.0)
    proj: mat4 = mat4(1.0)
    resolution: vec2 = vec2(320.0, 240.0)
    warp: vec2 = vec2(1.0 / 32.0, 1.0 / 24.0)
    hard_scan: float = -8.0
    hard_pix: float = -3.0
    chroma: float = 0.35
    mask_dark: float = 0.5
    mask_light: float = 1.5
    mask_size: float = 1.0
    vignette: float = 0.2
    brightness: float = 1.25


# one state serves both uses: a post-process pass draws into a cleared (or depth-less) target,
# a monitor screen is an ordinary opaque surface; no culling, so either quad winding works
state = RenderState(blend="opaque", depth_test=True, depth_write=True, cull="none", queue="geometry")

screen = Texture2D(filter="linear", wrap="clamp")


class Quad(Attributes):
    pos: vec2


class Screen(Varyings):
    position: vec4 = builtin.position
    uv: vec2


def warp(uv: vec2, k: vec2) -> vec2:
    p = uv * 2.0 - 1.0
    p *= vec2(1.0 + p.y * p.y * k.x, 1.0 + p.x * p.x * k.y)
    return p * 0.5 + 0.5


def fetch(p: Crt, texel: vec2) -> vec3:
    """One emulated texel (integer coordinates), in linear light."""
    c = sample_lod(screen, (texel + 0.5) / p.resolution, 0.0).rgb
    return pow(saturate(c), vec3(2.2))


def scanline(p: Crt, x: float, row: float, shift: vec3) -> vec3:
    """Five texels of one row, Gaussian-weighted per channel around x - shift."""
    total = vec3(0.0)
    weight = vec3(0.0)
    for k in range(-2, 3):
        col = floor(x) + float(k)
        d = col + 0.5 - x + shift
        w = exp2(p.hard_pix * d * d)
        total += fetch(p, vec2(col, row)) * w
        weight += w
    return total / weight


def shadow_mask(p: Crt, px: vec2) -> vec3:
    if MASK == 0:
        return vec3(1.0)
    q = floor(px / max(p.mask_size, 1.0))
    if MASK == 2:
        q.x += q.y * 3.0
        f = fract(q.x / 6.0)
    else:
        f = fract(q.x / 3.0)
    mask = vec3(p.mask_dark)
    if f < 0.333:
        mask.r = p.mask_light
    elif f < 0.666:
        mask.g = p.mask_light
    else:
        mask.b = p.mask_light
    return mask


@vertex
def fullscreen_vs(a: Quad) -> Screen:
    return Screen(position=vec4(a.pos, 0.0, 1.0), uv=a.pos * 0.5 + 0.5)


@vertex
def monitor_vs(p: Crt, a: Mesh) -> Screen:
    return Screen(position=p.proj @ p.view @ p.model @ vec4(a.position, 1.0), uv=a.uv)


@fragment
def crt_fs(p: Crt, v: Screen) -> vec4:
    uv = warp(v.uv, p.warp) if CURVED else v.uv
    if uv.x < 0.0 or uv.x > 1.0 or uv.y < 0.0 or uv.y > 1.0:
        return vec4(0.0, 0.0, 0.0, 1.0)
    pos = uv * p.resolution
    shift = vec3(p.chroma, 0.0, -p.chroma)
    color = vec3(0.0)
    for j in range(-1, 2):
        row = floor(pos.y) + float(j)
        dy = row + 0.5 - pos.y
        color += scanline(p, pos.x, row, shift) * exp2(p.hard_scan * dy * dy)
    color *= shadow_mask(p, v.position.xy) * p.brightness
    edge = 16.0 * uv.x * uv.y * (1.0 - uv.x) * (1.0 - uv.y)
    color *= pow(edge, max(p.vignette, 0.0)) if p.vignette > 0.0 else 1.0
    return vec4(pow(saturate(color), vec3(1.0 / 2.2)), 1.0)
