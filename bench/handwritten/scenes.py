"""Benchmark inputs: the fragment-stage inputs a GPU would interpolate, built analytically.

- `pom_scene(size)`: a parallax-mapped floor seen from a camera looking 40 degrees down (60
  degree field of view), so the view direction, the uv footprint and with it the mip level
  vary across the screen as in a real frame (at 1024x1024 with 512x512 textures: level 0
  near the camera, up to ~4.6 at the top); `uv_scale` is uv units per world unit.
- `crt_scene(size)`: the full-screen quad's `uv` over a `size` x `size` target and an emulated
  320x240 RGBA picture.

Each returns `(inputs, uniforms, textures)`: `inputs` are `(H, W, k)` float32 arrays by stage
input name, `uniforms` the values given to the effect (others keep their declared defaults),
`textures` `(H, W, C)` float32 arrays by texture name.
"""

from __future__ import annotations

import numpy as np

from shaderkit.testing import uv_grid, value_noise

F32 = np.float32


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def pom_scene(size: int, tex: int = 512, seed: int = 3, uv_scale: float = 1.0):
    h = w = size
    cam = np.array([0.0, 1.5, 0.0])
    light = np.array([2.0, 4.0, -3.0])
    pitch, half_fov = np.radians(40.0), np.radians(30.0)
    forward = np.array([0.0, -np.sin(pitch), -np.cos(pitch)])
    right = np.array([1.0, 0.0, 0.0])
    up = np.cross(right, forward)
    sx = (np.arange(w) + 0.5) / w * 2.0 - 1.0
    sy = (np.arange(h) + 0.5) / h * 2.0 - 1.0  # row 0 at the bottom of the picture
    t = np.tan(half_fov)
    d = forward + sx[None, :, None] * t * right + sy[:, None, None] * t * up
    d = _normalize(d)
    hit = cam - d * (cam[1] / d[..., 1:2])  # the floor y = 0 (every ray points down)
    # tangent frame of the floor: normal +y, tangent +x (along u), bitangent cross(n, t) = -z
    tangent, bitangent, normal = np.eye(3)[0], -np.eye(3)[2], np.eye(3)[1]
    tbn = np.stack([tangent, bitangent, normal])  # world -> tangent space (rows)
    uv = np.stack([hit[..., 0], -hit[..., 2]], -1) * uv_scale
    eye_ts = (cam - hit) @ tbn.T
    light_ts = (light - hit) @ tbn.T
    inputs = {"uv": uv.astype(F32), "eye_ts": eye_ts.astype(F32), "light_ts": light_ts.astype(F32)}
    uniforms = {"height_scale": 1.5, "light_pos": tuple(light), "camera_pos": tuple(cam)}
    textures = {
        "height_map": value_noise(tex, tex, seed=seed, octaves=5, channels=1),
        "color_map": value_noise(tex, tex, seed=seed + 1, octaves=4, channels=4),
    }
    return inputs, uniforms, textures


def crt_scene(size: int, seed: int = 5):
    inputs = {"uv": uv_grid(size, size)}
    uniforms: dict = {}
    textures = {"screen": value_noise(240, 320, seed=seed, octaves=5, channels=4)}
    return inputs, uniforms, textures
