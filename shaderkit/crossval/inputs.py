"""Deterministic inputs: seeded by effect and entry name, smooth where derivatives read them,
procedural textures."""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, StructType, Vector
from shaderkit.runtime.npshader import Texture
from shaderkit.runtime.textures import mip_chain
from shaderkit.testing import checker, value_noise

__all__ = ["LOSSY_FORMATS", "Case", "make_case", "procedural_texture", "quantise"]

# what a driver's texture format keeps of a float32 texel (rgba32float keeps everything)
LOSSY_FORMATS = ("rgba16float", "rgba8unorm")


def quantise(texture: np.ndarray, fmt: str) -> np.ndarray | Texture:
    """`texture` as a driver stores it in format `fmt`: every mip level (the runtimes upload
    `mip_chain(texture)`) rounded to nearest on its own, rgba16float through float16, rgba8unorm
    to k / 255 with values clamped to [0, 1] (rounding the base alone and filtering that is not
    the same: the reference then differs at the coarse levels a small target samples)."""
    if fmt not in LOSSY_FORMATS:
        return texture
    levels = mip_chain(texture)
    if fmt == "rgba16float":
        levels = [lvl.astype(np.float16).astype(np.float32) for lvl in levels]
    elif fmt == "rgba8unorm":
        levels = [(np.round(np.clip(lvl, 0.0, 1.0) * 255.0) / 255.0).astype(np.float32) for lvl in levels]
    return Texture.from_levels(levels)


@dataclass
class Case:
    entry: str
    stage: str
    inputs: dict[str, np.ndarray]
    textures: dict[str, np.ndarray]
    grid: tuple[int, ...] | None = None


def _seed(*parts: str) -> int:
    return zlib.crc32("/".join(parts).encode())


def procedural_texture(name: str, size: int = 64) -> np.ndarray:
    """A tileable 64x64 RGBA float32 texture: seeded value noise blended with a checker (so both
    smooth gradients and hard edges are filtered), alpha varying too."""
    seed = _seed("texture", name) % 2**31
    noise = value_noise(size, size, seed=seed, octaves=4, channels=4)
    noise[..., 3] = value_noise(size, size, seed=seed + 1, octaves=2, channels=1)[..., 0]
    return (0.75 * noise + 0.25 * checker(size, size, 8)).astype(np.float32)


def _width(t: Any) -> int:
    return t.size if isinstance(t, Vector) else 1


def _smooth(rng: np.random.Generator, u: np.ndarray, v: np.ndarray, k: int, lo: float, hi: float) -> np.ndarray:
    """k smooth functions of (u, v) in [lo, hi]: low-frequency sines, so neighbouring pixels
    differ a little (derivatives and implicit LODs are well conditioned)."""
    out = []
    for _ in range(k):
        a, b = rng.uniform(0.3, 1.2, 2) * rng.choice([-1.0, 1.0], 2)
        ph = rng.uniform(0, 2 * np.pi)
        out.append(0.5 * (lo + hi) + 0.5 * (hi - lo) * np.sin(2 * np.pi * (a * u + b * v) + ph))
    return np.stack(out, -1)


def _name_kind(name: str) -> str:
    n = name.lower()
    if "uv" in n or "texcoord" in n:
        return "uv"
    if "normal" in n or n in ("n", "nrm") or "tangent" in n:
        return "unit"
    if "pos" in n:
        return "position"
    return "other"


def _fragment_field(rng: np.random.Generator, name: str, t: Any, u: np.ndarray, v: np.ndarray,
                    xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    k = _width(t)
    if t.kind is not Kind.FLOAT:
        # piecewise constant on 8x8 blocks: whole 2x2 quads agree, integers stay small
        block = (xs // 8 + 3 * (ys // 8)).astype(np.int64)
        vals = np.stack([(block + 5 * c) % 7 - (3 if t.kind is Kind.INT else 0) for c in range(k)], -1)
        return vals.astype(np.int32 if t.kind is Kind.INT else np.uint32)
    role = _name_kind(name)
    if role == "uv" and k == 2:
        return np.stack([u, v], -1).astype(np.float32)
    if role == "unit" and k >= 2:
        d = _smooth(rng, u, v, k, -0.6, 0.6)
        d[..., -1] = np.abs(d[..., -1]) + 0.6  # facing +z: a surface seen from the front
        return (d / np.linalg.norm(d, axis=-1, keepdims=True)).astype(np.float32)
    if role == "position":
        return _smooth(rng, u, v, k, -1.0, 1.0).astype(np.float32)
    return _smooth(rng, u, v, k, 0.1, 0.9).astype(np.float32)


def _vertex_field(rng: np.random.Generator, name: str, t: Any, n: int) -> np.ndarray:
    k = _width(t)
    if t.kind is Kind.INT:
        return rng.integers(-8, 9, (n, k)).astype(np.int32)
    if t.kind is Kind.UINT:
        return rng.integers(0, 17, (n, k)).astype(np.uint32)
    role = _name_kind(name)
    if role == "unit" and k >= 3:
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        if k == 4:
            d = np.concatenate([d, rng.choice([-1.0, 1.0], (n, 1))], -1)  # tangent handedness
        return d.astype(np.float32)
    if role == "position":
        p = rng.uniform(-1.0, 1.0, (n, k))
        if k == 4:
            p[:, 3] = 1.0
        return p.astype(np.float32)
    if role == "uv":
        return rng.uniform(0.0, 1.0, (n, k)).astype(np.float32)
    return rng.uniform(0.0, 1.0, (n, k)).astype(np.float32)


def make_case(program: ir.Program, entry: str, size: int) -> Case:
    """The deterministic inputs of one entry: vertex N = size * size seeded attributes;
    fragment an (size, size) grid of smooth Varyings (`position` left to the backends: the
    real window position); compute a (size, size, 1) grid rounded up to the workgroup size."""
    e = program.entry(entry)
    rng = np.random.default_rng(_seed(program.effect, entry))
    textures = {t: procedural_texture(t) for t in e.textures}
    fields = e.input.type.fields if e.input is not None and isinstance(e.input.type, StructType) else ()
    if e.stage is ir.Stage.COMPUTE:
        wx, wy, wz = e.workgroup_size
        grid = (-(-size // wx) * wx, -(-size // wy) * wy, wz)
        return Case(entry, "compute", {}, textures, grid)
    if e.stage is ir.Stage.VERTEX:
        n = size * size
        inputs = {f.name: _vertex_field(rng, f.name, f.type, n) for f in fields if f.builtin is None}
        return Case(entry, "vertex", inputs, textures)
    ys, xs = np.mgrid[0:size, 0:size]
    u, v = (xs + 0.5) / size, (ys + 0.5) / size
    inputs = {}
    for f in fields:
        if f.builtin is None and isinstance(f.type, (Scalar, Vector)):
            inputs[f.name] = _fragment_field(rng, f.name, f.type, u, v, xs, ys)
    return Case(entry, "fragment", inputs, textures, (size, size) if not inputs else None)
