"""Camera and object matrices, as NumPy float64 arrays in math notation (`M @ v`).

The uniform packer wants column-major values (`value[i]` is column i), i.e. the transpose of
these arrays: `to_uniform` does that once, at the edge. Conventions: right-handed world, the
camera looks down its -z, GL clip space (z in [-1, 1]), so an effect's `proj @ view @ model`
is the textbook product.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["look_at", "perspective", "rotation", "to_uniform", "trs"]


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float]) -> np.ndarray:
    e, t, u = (np.asarray(x, float) for x in (eye, target, up))
    f = t - e
    f /= max(np.linalg.norm(f), 1e-12)
    s = np.cross(f, u)
    if np.linalg.norm(s) < 1e-9:  # looking along `up`: any perpendicular will do
        s = np.cross(f, [0.0, 0.0, 1.0] if abs(f[2]) < 0.9 else [1.0, 0.0, 0.0])
    s /= np.linalg.norm(s)
    v = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, v, -f
    m[:3, 3] = -m[:3, :3] @ e
    return m


def rotation(degrees: Sequence[float]) -> np.ndarray:
    """Euler angles in degrees, applied about x first, then y, then z: `Rz @ Ry @ Rx`."""
    ax, ay, az = np.radians(np.asarray(degrees, float))
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def trs(translate: Sequence[float], rotate: Sequence[float], scale: Sequence[float]) -> np.ndarray:
    """The model matrix `T @ R @ S`: scale, then rotate, then translate."""
    m = np.eye(4)
    m[:3, :3] = rotation(rotate) @ np.diag(np.asarray(scale, float))
    m[:3, 3] = translate
    return m


def to_uniform(m: np.ndarray) -> np.ndarray:
    """A math-notation matrix as the uniform packer's column-major float32 value."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T)
