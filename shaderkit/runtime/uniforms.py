"""Uniform-buffer bytes for the GL (std140) and WebGPU (WGSL uniform) runtimes.

The offsets come from the IR (`UniformField.std140_offset` / `.wgsl_offset`, computed once by
`shaderkit.ir.layout`); this module only writes values at them:
- `bool` is a 4-byte int (GLSL) / `u32` (WGSL, read back as `x != 0u`);
- a matrix is written column by column; each column starts on a 16-byte boundary, except
  `mat2` under the WGSL rule, whose columns are 8 bytes apart (std140 pads them to 16);
- vectors are tightly packed (a `vec3` is 12 bytes; the next scalar may sit in its 4th slot).

Values reach here already canonical (see `shaderkit.runtime.inputs`): scalars `()`, vectors
`(n,)`, matrices `(n, n)` with `value[i]` = column i, each with the field's exact dtype.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from shaderkit.ir.nodes import UniformBlock, UniformField
from shaderkit.ir.types import Kind, Matrix, Scalar, Vector

__all__ = ["column_stride", "pack_block"]

_DTYPE = {Kind.FLOAT: np.float32, Kind.INT: np.int32, Kind.UINT: np.uint32, Kind.BOOL: np.uint32}


def column_stride(t: Matrix, rule: str) -> int:
    """Bytes from one matrix column to the next under `rule` ("std140" | "wgsl")."""
    if rule == "wgsl" and t.size == 2:
        return 8
    return 16


def _offset(f: UniformField, rule: str) -> int:
    return f.std140_offset if rule == "std140" else f.wgsl_offset


def _size(b: UniformBlock, rule: str) -> int:
    return b.std140_size if rule == "std140" else b.wgsl_size


def pack_block(block: UniformBlock, values: Mapping[str, np.ndarray], rule: str) -> bytes:
    """The bytes of `block` with `values` (every field, canonical form) under `rule`."""
    if rule not in ("std140", "wgsl"):
        raise ValueError(f"unknown uniform layout rule {rule!r}")
    buf = bytearray(_size(block, rule))
    for f in block.fields:
        v = np.asarray(values[f.name])
        off = _offset(f, rule)
        t = f.type
        if isinstance(t, Matrix):
            cols = np.asarray(v, np.float32).reshape(t.size, t.size)
            stride = column_stride(t, rule)
            for c in range(t.size):
                raw = cols[c].tobytes()
                buf[off + c * stride : off + c * stride + len(raw)] = raw
            continue
        if not isinstance(t, (Scalar, Vector)):
            raise TypeError(f"uniform {block.name}.{f.name}: {t} cannot live in a uniform block")
        raw = np.asarray(v, _DTYPE[t.kind]).reshape(-1).tobytes()
        buf[off : off + len(raw)] = raw
    return bytes(buf)
