"""Image files in and out: textures from PNG/JPEG, frames to PNG and GIF (pillow).

Textures follow the runtime's convention, row 0 at v = 0, i.e. the bottom row of the picture;
render targets read back with row 0 at the bottom too, so both are flipped on the way through
a file (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shaderkit.files import write_atomically

__all__ = ["read_image", "rgba8_levels", "to_rgb8", "write_gif", "write_png"]


def read_image(path: Path) -> np.ndarray:
    """float32 `(H, W, C)` in [0, 1], row 0 = the picture's bottom row."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            im = im.convert("RGBA" if im.mode in ("RGBA", "LA", "P") else "RGB")
            a = np.asarray(im, np.float32) / 255.0
    except UnidentifiedImageError:
        raise ValueError("not an image pillow can read") from None
    return np.ascontiguousarray(a[::-1])


def rgba8_levels(img: np.ndarray) -> list[np.ndarray]:
    """A scene texture's mip chain (`runtime.textures.mip_chain`, filtered in float) as RGBA8.

    Scene textures are 8-bit like the pictures they usually come from: llvmpipe samples
    unorm8 textures on a fast path, about twice as fast as float ones (the lab's floor, 16
    parallax layers of two textures, is most of a frame); a tileable height map keeps 255
    levels, plenty for the parallax march.
    """
    from shaderkit.runtime.inputs import rgba
    from shaderkit.runtime.textures import mip_chain

    return [np.ascontiguousarray((np.clip(lvl, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8))
            for lvl in mip_chain(rgba(np.asarray(img, np.float32)))]


def to_rgb8(frame: np.ndarray) -> np.ndarray:
    """A frame read back from a target (row 0 at the bottom, float or uint8) as top-down RGB8."""
    a = frame[..., :3]
    if a.dtype != np.uint8:
        a = (np.clip(a, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    return np.ascontiguousarray(a[::-1])


def write_png(path: Path, rgb: np.ndarray, compress_level: int = 1) -> None:
    """Level 1 by default: a third of the time of pillow's default 6 for files ~20 % larger
    (at 1280x720 that is ~0.3 s of a cold render); pass 9 for pictures that get committed."""
    from PIL import Image

    write_atomically(path, lambda f: Image.fromarray(rgb).save(f, format="PNG", compress_level=compress_level),
                     public=True)


def write_gif(path: Path, frames: Sequence[np.ndarray], fps: float) -> None:
    """An endlessly looping GIF. One shared adaptive palette keeps colours from flickering
    between frames. (Pillow merges identical consecutive frames into one longer frame.)"""
    from PIL import Image

    ims = [Image.fromarray(f) for f in frames]
    palette = ims[len(ims) // 2].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    quant = [im.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG) for im in ims]
    ms = max(20, int(round(1000.0 / fps)))
    write_atomically(path, lambda f: quant[0].save(f, format="GIF", save_all=True, append_images=quant[1:],
                                            duration=ms, loop=0, disposal=1))
