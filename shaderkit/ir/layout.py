"""Uniform-buffer layouts: std140 (GLSL) and WGSL's uniform address space.

Uniform fields are scalars, vectors and square matrices. The two rules agree except for
`mat2`: std140 pads each column to 16 bytes (32 in all), WGSL packs `mat2x2<f32>` in 16.
`bool` occupies 4 bytes in both (WGSL stores it as `u32`; the backend converts on read).
"""

from __future__ import annotations

from shaderkit.ir.types import Matrix, Scalar, Type, Vector


def _round_up(x: int, align: int) -> int:
    return (x + align - 1) // align * align


def std140_align_size(t: Type) -> tuple[int, int]:
    if isinstance(t, Scalar):
        return 4, 4
    if isinstance(t, Vector):
        return (8, 8) if t.size == 2 else (16, 4 * t.size)
    if isinstance(t, Matrix):
        return 16, 16 * t.size
    raise TypeError(f"{t} cannot live in a uniform block")


def wgsl_align_size(t: Type) -> tuple[int, int]:
    if isinstance(t, Scalar):
        return 4, 4
    if isinstance(t, Vector):
        return (8, 8) if t.size == 2 else (16, 4 * t.size)
    if isinstance(t, Matrix):
        col_align = 8 if t.size == 2 else 16
        return col_align, col_align * t.size
    raise TypeError(f"{t} cannot live in a uniform block")


def layout(types: list[Type], rule: str) -> tuple[list[int], int]:
    """Offsets of each field in order and the block's total size, under `rule` ("std140"|"wgsl")."""
    align_size = std140_align_size if rule == "std140" else wgsl_align_size
    offsets: list[int] = []
    pos = 0
    max_align = 4
    for t in types:
        align, size = align_size(t)
        pos = _round_up(pos, align)
        offsets.append(pos)
        pos += size
        max_align = max(max_align, align)
    # std140 rounds a block to a vec4; WGSL rounds a struct to its alignment, and a uniform
    # binding is at least 16 bytes in practice; round both to 16 so one buffer size serves.
    total = _round_up(max(pos, 16), 16 if rule == "std140" else max(max_align, 16))
    return offsets, total
