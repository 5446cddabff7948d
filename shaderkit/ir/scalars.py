"""32-bit scalar arithmetic in pure Python: what the IR's literal values mean.

Float literals hold float32 values widened to Python floats; integers wrap at 32 bits. The
checker folds with these, and the backends print literals with them, without importing NumPy.
"""

from __future__ import annotations

import math
import struct

from shaderkit.ir.types import Kind

_F32 = struct.Struct("<f")
F32_MAX = 3.4028234663852886e38


# past this a float rounds to infinity (half an ulp of F32_MAX above it)
_F32_LIMIT = F32_MAX * (1 + 2**-25)
_pack, _unpack = _F32.pack, _F32.unpack


def f32(x: float) -> float:
    """`x` rounded to the nearest float32 (infinity when it overflows)."""
    if -_F32_LIMIT <= x <= _F32_LIMIT:  # (false for NaN): every literal and folded value
        return _unpack(_pack(x))[0]
    if math.isnan(x) or math.isinf(x):
        return x
    return math.copysign(math.inf, x)


def wrap_int(x: int, kind: Kind) -> int:
    """`x` wrapped to int32 (two's complement) or uint32."""
    if kind is Kind.UINT:
        return x & 0xFFFFFFFF
    x &= 0xFFFFFFFF
    return x - (1 << 32) if x >= 1 << 31 else x
