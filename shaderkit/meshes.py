"""Procedural meshes (sphere, cube, plane, blob) and OBJ loading, as float32 attribute arrays.

A mesh is a dict of per-vertex arrays: `position (N, 3)`, `normal (N, 3)`, `uv (N, 2)`,
`tangent (N, 3)`, plus `indices (M,)` uint32 for triangles (counter-clockwise front faces).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

Mesh = dict[str, np.ndarray]


def _finish(pos, nrm, uv, tan, idx) -> Mesh:
    return {
        "position": np.ascontiguousarray(pos, np.float32),
        "normal": np.ascontiguousarray(nrm, np.float32),
        "uv": np.ascontiguousarray(uv, np.float32),
        "tangent": np.ascontiguousarray(tan, np.float32),
        "indices": np.ascontiguousarray(idx, np.uint32).reshape(-1),
    }


def uv_sphere(rings: int = 16, segments: int = 32, radius: float = 1.0) -> Mesh:
    """A UV sphere: `rings + 1` latitude rows of `segments + 1` vertices (the seam is duplicated)."""
    v = np.linspace(0.0, 1.0, rings + 1, dtype=np.float64)
    u = np.linspace(0.0, 1.0, segments + 1, dtype=np.float64)
    uu, vv = np.meshgrid(u, v)
    theta = uu * 2 * np.pi  # around y
    phi = vv * np.pi  # from the south pole (v = 0) to the north pole
    n = np.stack([np.sin(phi) * np.cos(theta), -np.cos(phi), np.sin(phi) * np.sin(theta)], -1)
    tan = np.stack([-np.sin(theta), np.zeros_like(theta), np.cos(theta)], -1)
    uv = np.stack([uu, vv], -1)
    idx = []
    cols = segments + 1
    for r in range(rings):
        for s in range(segments):
            a, b = r * cols + s, r * cols + s + 1
            c, d = a + cols, b + cols
            idx += [a, c, b, b, c, d]
    return _finish((n * radius).reshape(-1, 3), n.reshape(-1, 3), uv.reshape(-1, 2), tan.reshape(-1, 3), idx)


def plane(size: float = 2.0, divisions: int = 1, uv_scale: float = 1.0) -> Mesh:
    """A square in the xz plane facing +y, `divisions` quads per side."""
    t = np.linspace(-size / 2, size / 2, divisions + 1)
    xx, zz = np.meshgrid(t, t)
    pos = np.stack([xx, np.zeros_like(xx), zz], -1).reshape(-1, 3)
    nrm = np.tile([0.0, 1.0, 0.0], (len(pos), 1))
    tan = np.tile([1.0, 0.0, 0.0], (len(pos), 1))
    uv = np.stack([(xx / size + 0.5), (0.5 - zz / size)], -1).reshape(-1, 2) * uv_scale
    cols = divisions + 1
    idx = []
    for r in range(divisions):
        for c in range(divisions):
            a, b = r * cols + c, r * cols + c + 1
            d, e = a + cols, b + cols
            idx += [a, d, b, b, d, e]
    return _finish(pos, nrm, uv, tan, idx)


def cube(size: float = 1.0) -> Mesh:
    """A cube with flat faces (4 vertices per face)."""
    h = size / 2
    faces = [  # normal, tangent
        ((1, 0, 0), (0, 0, -1)), ((-1, 0, 0), (0, 0, 1)), ((0, 1, 0), (1, 0, 0)),
        ((0, -1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0)),
    ]
    pos, nrm, uv, tan, idx = [], [], [], [], []
    for n, t in faces:
        n_, t_ = np.array(n, float), np.array(t, float)
        b_ = np.cross(n_, t_)
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append((n_ + t_ * su + b_ * sv) * h)
            nrm.append(n_)
            tan.append(t_)
            uv.append(((su + 1) / 2, (sv + 1) / 2))
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return _finish(pos, nrm, uv, tan, idx)


def blob(subdivisions: int = 3, radius: float = 1.0, lumpiness: float = 0.12, seed: int = 7) -> Mesh:
    """A lumpy sphere: an icosphere subdivided `subdivisions` times, pushed out by smooth noise."""
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    vs = [np.array(v, float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        faces = _subdivide(faces, vs)
    unit = np.array(vs)
    rng = np.random.default_rng(seed)
    k = rng.normal(size=(6, 3)) * 2.0
    ph = rng.uniform(0, 2 * np.pi, 6)
    bump = sum(np.sin(unit @ k[i] + ph[i]) for i in range(6)) / 6
    pos = unit * (radius * (1 + lumpiness * bump))[:, None]
    idx = np.array(faces, np.uint32)
    nrm = vertex_normals(pos, idx.reshape(-1))
    u = 0.5 + np.arctan2(unit[:, 2], unit[:, 0]) / (2 * np.pi)
    uv = np.stack([u, 0.5 + np.arcsin(unit[:, 1]) / np.pi], -1)
    tan = np.cross(np.array([0.0, 1.0, 0.0]), nrm)
    tan[np.linalg.norm(tan, axis=1) < 1e-6] = (1.0, 0.0, 0.0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    return _finish(pos, nrm, uv, tan, idx)


def _subdivide(faces: list[tuple[int, int, int]], vs: list[np.ndarray]) -> list[tuple[int, int, int]]:
    """Split each triangle in four, with new vertices on the unit sphere (shared per edge)."""
    cache: dict[tuple[int, int], int] = {}

    def mid(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in cache:
            m = vs[a] + vs[b]
            vs.append(m / np.linalg.norm(m))
            cache[key] = len(vs) - 1
        return cache[key]

    new = []
    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    return new


def vertex_normals(pos: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of a triangle mesh."""
    tri = idx.reshape(-1, 3)
    fn = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
    n = np.zeros_like(pos, dtype=np.float64)
    for k in range(3):
        np.add.at(n, tri[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return n


MAX_OBJ_BYTES = 256 << 20  # a mesh a renderer of library effects could draw is far smaller


class ObjError(ValueError):
    """A malformed Wavefront OBJ: `file:line: problem`, never the file's text."""


def _obj_numbers(parts: list[str], lo: int, hi: int, where: str, what: str) -> list[float]:
    n = len(parts) - 1
    if not lo <= n <= hi:
        want = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise ObjError(f"{where}: `{parts[0]}` needs {want} numbers ({what}), found {n}")
    try:
        xs = [float(x) for x in parts[1:]]
    except ValueError:
        raise ObjError(f"{where}: `{parts[0]}` holds something that is not a number") from None
    if not all(math.isfinite(x) and abs(x) <= _F32_MAX for x in xs):
        raise ObjError(f"{where}: `{parts[0]}` holds a number that is not finite in float32 (nan, inf or too large)")
    return xs


_F32_MAX = 3.4028234663852886e38


_PLURAL = {"vertex": "vertices", "texture coordinate": "texture coordinates", "normal": "normals"}


def _obj_index(text: str, count: int, where: str, what: str) -> int:
    """A 1-based (or negative, relative) OBJ index into `count` elements, as a 0-based one."""
    try:
        i = int(text)
    except ValueError:
        raise ObjError(f"{where}: a face's {what} index is not an integer") from None
    if i == 0:
        raise ObjError(f"{where}: a face's {what} index is 0 (OBJ indices start at 1; -1 is the last)")
    k = i - 1 if i > 0 else count + i
    if not 0 <= k < count:
        raise ObjError(f"{where}: a face's {what} index {i} is out of range "
                       f"({count} {_PLURAL[what]} defined before it)")
    return k


def load_obj(path: str | Path) -> Mesh:
    """Positions, normals and uvs of a Wavefront OBJ (triangulated as fans; normals computed if absent).

    Strict, since a scene may name a file from anywhere: `v` takes 3 to 7 numbers (x y z; a w
    or a vertex colour after them is ignored), `vt` 1 to 3 (u [v [w]]), `vn` exactly 3; every number
    finite in float32; a face has 3 or more corners whose indices (1-based, or negative from
    the end) name elements defined before it. Other statements (o, g, s, usemtl, l ...) are
    ignored. Raises ObjError (`file:line: problem`) or OSError.
    """
    p = Path(path)
    if p.stat().st_size > MAX_OBJ_BYTES:
        raise ObjError(f"{p}: {p.stat().st_size} bytes is larger than the {MAX_OBJ_BYTES >> 20} MiB OBJ limit")
    data = p.read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ObjError(f"{p}: not a text file (invalid UTF-8 at byte {e.start})") from None
    vp: list[list[float]] = []
    vt: list[list[float]] = []
    vn: list[list[float]] = []
    out_p, out_t, out_n, idx = [], [], [], []
    seen: dict[tuple, int] = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        parts = raw.split()
        if not parts or parts[0].startswith("#"):
            continue
        where = f"{p}:{lineno}"
        if parts[0] == "v":
            vp.append(_obj_numbers(parts, 3, 7, where, "x y z [w], or x y z r g b")[:3])
        elif parts[0] == "vt":
            t = _obj_numbers(parts, 1, 3, where, "u [v [w]]")
            vt.append([t[0], t[1] if len(t) > 1 else 0.0])
        elif parts[0] == "vn":
            vn.append(_obj_numbers(parts, 3, 3, where, "x y z"))
        elif parts[0] == "f":
            if len(parts) < 4:
                raise ObjError(f"{where}: a face needs at least 3 corners, found {len(parts) - 1}")
            corner = []
            for ref in parts[1:]:
                fields = ref.split("/")
                if len(fields) > 3 or not fields[0]:
                    raise ObjError(f"{where}: a face corner is not v, v/vt, v//vn or v/vt/vn")
                fields += [""] * (3 - len(fields))
                i = _obj_index(fields[0], len(vp), where, "vertex")
                t = _obj_index(fields[1], len(vt), where, "texture coordinate") if fields[1] else None
                n = _obj_index(fields[2], len(vn), where, "normal") if fields[2] else None
                key = (i, t, n)
                if key not in seen:
                    seen[key] = len(out_p)
                    out_p.append(vp[i])
                    out_t.append(vt[t] if t is not None else [0.0, 0.0])
                    out_n.append(vn[n] if n is not None else None)
                corner.append(seen[key])
            for k in range(1, len(corner) - 1):
                idx += [corner[0], corner[k], corner[k + 1]]
    pos = np.array(out_p, float).reshape(-1, 3)
    index = np.array(idx, np.uint32)
    if any(n is None for n in out_n):
        nrm = vertex_normals(pos, index)
    else:
        nrm = np.array(out_n, float).reshape(-1, 3)
    tan = np.cross(np.array([0.0, 1.0, 0.0]), nrm)
    tan[np.linalg.norm(tan, axis=1) < 1e-6] = (1.0, 0.0, 0.0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    return _finish(pos, nrm, np.array(out_t, float).reshape(-1, 2), tan, index)
