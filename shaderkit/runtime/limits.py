"""What a run may ask of the machine, checked before anything is allocated.

Two kinds of limit (docs/runtime.md, "Limits"):
- **memory**: a run's estimated footprint (`run_bytes`) against `memory_limit()`, by default
  half of the physical memory, or `SHADERKIT_RUN_MEMORY` (bytes, or with a K/M/G/T suffix;
  `unlimited` turns the check off). Over it: `ShaderInputError` before any array is made.
- **the device's**: `DeviceLimits` of the OpenGL or WebGPU runtime (`runtime.backend.device_limits(backend)`,
  which the renderer can use too). A texture input larger than the device's 2-D texture limit
  is refused with its name, its size and the limit (`check_textures`); render targets, vertex
  batches and buffers larger than the device takes are split into tiles by
  `shaderkit.runtime.tiling`, so only the memory limit bounds those.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderkit.runtime.npshader import ShaderInputError, Texture

__all__ = ["ALWAYS_FITS", "DeviceLimits", "ShaderLimitWarning", "check_memory", "check_textures",
           "format_bytes", "memory_limit", "run_bytes", "texture_sizes", "too_large"]

MEMORY_ENV = "SHADERKIT_RUN_MEMORY"
TILE_ENV = "SHADERKIT_TILE"  # largest tile side / lanes per batch (default: the device's limit)
# Copies of a run's per-lane data the estimate assumes alive at once: the inputs as given and
# as canonical copies, the outputs, and the NumPy module's temporaries (each expression is an
# (N, k) array) or the GPU's buffers and read-backs.
WORKING_COPIES = 6
# The smallest texture side no supported device refuses (GL 3.3 guarantees 1024, WebGPU 8192,
# every driver seen here takes 16384): below it a NumPy run asks no device for its limits.
ALWAYS_FITS = 4096


class ShaderLimitWarning(UserWarning):
    """A NumPy run whose arguments some GPU backend here could not take (too large a texture)."""


@dataclass(frozen=True)
class DeviceLimits:
    """The limits of one GPU runtime's device that a run can meet (sizes in texels, bytes)."""

    backend: str  # "glsl" | "wgsl"
    device: str  # the runtime's describe() line
    max_texture_2d: int  # width or height of a sampled texture, and of a render target
    max_lanes: int = 0  # invocations of one vertex batch (0: memory is the only bound)
    max_workgroups: int = 0  # compute workgroups per dimension (0: no compute on this runtime)
    max_storage_binding: int = 0  # bytes of one storage-buffer binding (0: none used)

    def tile_side(self) -> int:
        """The largest render-target side to use: the device's, or `SHADERKIT_TILE` if smaller,
        rounded down to even so that no 2x2 quad straddles two tiles."""
        side = min(self.max_texture_2d, _env_tile() or self.max_texture_2d)
        return max(2, side - side % 2)

    def batch_lanes(self, cap: int = 0) -> int:
        """Lanes of one vertex batch: the smallest of `cap` (this entry's bound on the device),
        `max_lanes` and `SHADERKIT_TILE`; 0 when nothing bounds it (one batch)."""
        bounds = [b for b in (cap, self.max_lanes, _env_tile()) if b > 0]
        return min(bounds) if bounds else 0


def _env_tile() -> int:
    raw = os.environ.get(TILE_ENV, "").strip()
    if not raw:
        return 0
    try:
        value = int(raw)
    except ValueError:
        raise ShaderInputError(f"{TILE_ENV}={raw!r}: expected a whole number of texels (at least 2)") from None
    if value < 2:
        raise ShaderInputError(f"{TILE_ENV}={raw!r}: expected a whole number of texels (at least 2)")
    return value


# ---------------------------------------------------------------------------------------------
# Memory

_SUFFIX = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


@functools.cache  # sysconf costs ~30 us, and every run asks
def _physical_memory() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 8 << 30  # no sysconf (Windows): assume a modest machine


def memory_limit() -> int | None:
    """Bytes one run may need: `SHADERKIT_RUN_MEMORY`, or half of the physical memory; None
    when the variable says `unlimited`."""
    raw = os.environ.get(MEMORY_ENV, "").strip().lower()
    if not raw:
        return _physical_memory() // 2
    if raw in ("unlimited", "none", "off"):
        return None
    m = re.fullmatch(r"(\d+(?:\.\d+)?)\s*([kmgt]?)i?b?", raw)
    if m is None:
        raise ShaderInputError(f"{MEMORY_ENV}={raw!r}: expected bytes, e.g. 2000000000, 512M or 4G, or 'unlimited'")
    return int(float(m.group(1)) * _SUFFIX[m.group(2)])


def format_bytes(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def run_bytes(lanes: int, components: int) -> int:
    """The estimated footprint of `lanes` invocations moving `components` 32-bit values each
    (stage inputs, outputs and the position builtin): `WORKING_COPIES` copies of them."""
    return int(lanes) * 4 * max(int(components), 1) * WORKING_COPIES


def check_memory(what: str, lanes: int, components: int) -> None:
    """Refuse (`ShaderInputError`) a run of `lanes` invocations whose estimate is over the limit."""
    limit = memory_limit()
    need = run_bytes(lanes, components)
    if limit is not None and need > limit:
        raise ShaderInputError(
            f"{what}: {lanes:,} invocations need about {format_bytes(need)} "
            f"({components} values of 4 bytes each, x{WORKING_COPIES} working copies), over the "
            f"{format_bytes(limit)} a run may use (set {MEMORY_ENV}, e.g. {MEMORY_ENV}=16G, to change it)"
        )


# ---------------------------------------------------------------------------------------------
# Device limits


def texture_sizes(textures: Mapping[str, Any]) -> dict[str, tuple[int, int]]:
    """`{name: (H, W)}` of checked texture arguments (arrays or `Texture`s)."""
    out = {}
    for k, v in textures.items():
        shape = v.shape if isinstance(v, Texture) else np.shape(v)
        out[k] = (int(shape[0]), int(shape[1]))
    return out


def too_large(sizes: Mapping[str, tuple[int, int]], limit: int) -> list[str]:
    return [f"texture {k!r} is {w}x{h} texels (W x H)" for k, (h, w) in sizes.items() if max(h, w) > limit]


def check_textures(sizes: Mapping[str, tuple[int, int]], lim: DeviceLimits) -> None:
    """Refuse textures wider or taller than the device samples (a driver would read 0 or fail)."""
    bad = too_large(sizes, lim.max_texture_2d)
    if bad:
        others = "numpy" + (", wgsl" if lim.backend == "glsl" else ", glsl")
        raise ShaderInputError(
            f"{'; '.join(bad)}: the {lim.backend} backend's device ({lim.device}) takes at most "
            f"{lim.max_texture_2d} texels per side; split or downscale it (the {others} backends may take it)"
        )
