"""Image files in and out: textures from PNG/JPEG, frames to PNG and GIF (pillow).

Textures follow the runtime's convention, row 0 at v = 0, i.e. the bottom row of the picture;
render targets read back with row 0 at the bottom too, so both are flipped on the way through
a file (docs/conventions.md).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shaderkit.files import write_atomically

__all__ = ["MAX_TEXTURE_PIXELS", "MAX_TEXTURE_SIDE", "ImageError", "check_device_size", "read_image",
           "read_texture", "rgba8_levels", "rgba16_levels", "rgba16f_levels", "to_rgb8", "write_gif", "write_png"]

# Checked from the file's header, before anything is decoded (a "decompression bomb" is a small
# file that inflates to gigabytes). 16384 is the largest side any driver here samples; the
# pixel cap is 8192², 1 GiB once read as float32 RGBA. The renderer then checks the device's
# own limit (GL_MAX_TEXTURE_SIZE, WebGPU's max_texture_dimension_2d).
MAX_TEXTURE_SIDE = 16384
MAX_TEXTURE_PIXELS = 8192 * 8192

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_UINT16_MODES = ("I;16", "I;16L", "I;16B", "I;16N")


class ImageError(ValueError):
    """An image file that can't be a texture. The message says what is wrong with the file,
    never what is in it."""


def read_image(path: Path) -> np.ndarray:
    """The picture of `read_texture`, without its bit depth."""
    return read_texture(path)[0]


def read_texture(path: Path) -> tuple[np.ndarray, int]:
    """(pixels, bits per channel of the file: 8 or 16). Pixels are float32 `(H, W, C)` in
    [0, 1], C = 3 (RGB) or 4 (with alpha), row 0 = the picture's bottom row.

    8-bit and 16-bit PNGs keep their precision (16-bit values are v / 65535): grayscale (L,
    16-bit I;16, with alpha), palette (with transparency), RGB, RGBA; JPEG and the other
    formats Pillow reads as 8-bit. Raises ImageError (too large, damaged, unsupported).
    """
    import warnings

    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    png = _png_header(path)
    if png is not None:
        _check_size(png[0], png[1])
        if png[2] == 16 and png[3] in (2, 4, 6):  # 16-bit RGB, gray + alpha, RGBA: Pillow keeps 8 bits
            return np.ascontiguousarray(_read_png16(path, *png)[::-1]), 16
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # our own limit is lower
            with Image.open(path) as im:
                _check_size(*im.size)
                a = _pixels(im)
                bits = 16 if im.mode in _UINT16_MODES else 8
    except ImageError:
        raise
    except Image.DecompressionBombError:
        raise ImageError(f"the image is too large (the limit is {MAX_TEXTURE_PIXELS} pixels)") from None
    except UnidentifiedImageError:
        raise ImageError("not an image file Pillow can read (PNG, JPEG, ...)") from None
    except (OSError, ValueError, SyntaxError, EOFError, struct.error, zlib.error) as e:
        raise ImageError(f"the file is damaged or not a supported image ({type(e).__name__})") from None
    return np.ascontiguousarray(a[::-1]), bits


def _check_size(w: int, h: int) -> None:
    if w < 1 or h < 1:
        raise ImageError(f"the image is {w}x{h} pixels: empty")
    if w > MAX_TEXTURE_SIDE or h > MAX_TEXTURE_SIDE or w * h > MAX_TEXTURE_PIXELS:
        raise ImageError(f"the image is {w}x{h} pixels; textures are at most {MAX_TEXTURE_SIDE} on a side "
                         f"and {MAX_TEXTURE_PIXELS} pixels (8192x8192)")


def _pixels(im) -> np.ndarray:
    """A Pillow image as float32 (H, W, 3 or 4) in [0, 1], top row first, at its own precision."""
    mode = im.mode
    if mode in _UINT16_MODES:
        raw = np.asarray(im).astype(np.uint16)
        g = raw.astype(np.float32) / 65535.0
        out = [g, g, g]
        key = im.info.get("transparency")
        if isinstance(key, int):  # a tRNS grey level: that value is transparent
            out.append((raw != key).astype(np.float32))
        return np.stack(out, -1)
    if mode in ("I", "F"):
        raise ImageError(f"unsupported pixel format (Pillow mode {mode}, 32-bit): use an 8- or 16-bit PNG")
    alpha = "A" in mode or mode == "La" or im.has_transparency_data
    return np.asarray(im.convert("RGBA" if alpha else "RGB"), np.float32) / 255.0


def _png_header(path: Path) -> tuple[int, int, int, int, int] | None:
    """(width, height, bit depth, colour type, interlace) of a PNG file; None for other files."""
    try:
        with open(path, "rb") as f:
            head = f.read(33)
    except OSError as e:
        raise ImageError(f"cannot read the file: {e.strerror or e}") from None
    if len(head) < 29 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        return None
    w, h, depth, ctype, _comp, _filt, interlace = struct.unpack(">IIBBBBB", head[16:29])
    return w, h, depth, ctype, interlace


def _read_png16(path: Path, w: int, h: int, depth: int, ctype: int, interlace: int) -> np.ndarray:
    """A 16-bit RGB / gray+alpha / RGBA PNG as float32 (H, W, 3 or 4), top row first: Pillow
    has no 16-bit colour mode and would keep only the high byte of each value."""
    if interlace:
        raise ImageError("interlaced 16-bit colour PNGs are not supported: save it without interlacing")
    channels = {2: 3, 4: 2, 6: 4}[ctype]
    data = path.read_bytes()
    pos, idat, trns = 8, [], None
    while pos + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if len(body) < n:
            raise ImageError("the PNG file is truncated")
        if kind == b"IDAT":
            idat.append(body)
        elif kind == b"tRNS":
            trns = body
        elif kind == b"IEND":
            break
        pos += 12 + n
    bpp = 2 * channels
    expected = h * (w * bpp + 1)
    try:  # max_length: never inflate more than the header says the picture holds
        raw = zlib.decompressobj().decompress(b"".join(idat), expected)
    except zlib.error:
        raise ImageError("the PNG file's image data is damaged") from None
    if len(raw) < expected:
        raise ImageError("the PNG file's image data is truncated")
    rows = np.frombuffer(raw, np.uint8).reshape(h, w * bpp + 1)
    if rows[:, 0].max(initial=0) > 4:
        raise ImageError("the PNG file's image data is damaged (an unknown row filter)")
    px = _unfilter(rows[:, 0], rows[:, 1:].reshape(h, w, bpp))
    v = px.reshape(h, w * bpp).view(">u2").reshape(h, w, channels)
    out = v.astype(np.float32) / 65535.0
    if ctype == 4:  # gray + alpha
        out = np.stack([out[..., 0], out[..., 0], out[..., 0], out[..., 1]], -1)
    elif ctype == 2 and trns is not None and len(trns) == 6:  # one transparent colour
        key = np.frombuffer(trns, ">u2")
        out = np.concatenate([out, np.any(v != key, axis=-1, keepdims=True).astype(np.float32)], -1)
    return out


def _unfilter(ft: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Undo PNG's per-row filters: `f` (H, W, bytes per pixel) uint8, `ft` each row's filter.

    Sub / Average / Paeth read the reconstructed pixel to the left, so a row is sequential in x;
    every filter reads only the left, upper and upper-left pixels, so all pixels on one
    anti-diagonal (row + column = d) are independent: H + W - 1 vector steps, not H x W.
    Bytes stay uint8 (int16 only for the step at hand): an 8192² RGBA16 picture is 0.5 GiB."""
    h, w, bpp = f.shape
    out = np.zeros((h + 1, w + 1, bpp), np.uint8)  # a zero row above and a zero column on the left
    if int(ft.max(initial=0)) <= 2:  # None / Sub / Up only: row by row
        for r in range(h):
            t = int(ft[r])
            if t == 0:
                out[r + 1, 1:] = f[r]
            elif t == 1:
                out[r + 1, 1:] = np.cumsum(f[r], axis=0, dtype=np.int64) & 255
            else:
                out[r + 1, 1:] = f[r] + out[r, 1:]  # (uint8 arithmetic wraps mod 256, as PNG's does)
        return out[1:, 1:]
    fts = ft.astype(np.int16)
    for d in range(h + w - 1):
        r = np.arange(max(0, d - w + 1), min(h, d + 1))
        x = d - r
        a, b, c = (out[r + 1, x].astype(np.int16), out[r, x + 1].astype(np.int16), out[r, x].astype(np.int16))
        t = fts[r][:, None]
        p = a + b - c
        pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
        paeth = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
        pred = np.select([t == 1, t == 2, t == 3, t == 4], [a, b, (a + b) >> 1, paeth], 0)
        out[r + 1, x + 1] = (f[r, x] + pred) & 255
    return out[1:, 1:]


def check_device_size(name: str, w: int, h: int, limit: int, backend: str) -> None:
    """E821 before an upload the driver would refuse or sample as black: a texture side past the
    device's limit (GL_MAX_TEXTURE_SIZE, WebGPU's max_texture_dimension_2d)."""
    if w > limit or h > limit:
        from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span

        raise ShaderkitError([Diagnostic(
            "E821", f"texture `{name}` is {w}x{h} texels; this {backend} device samples at most {limit} on a side",
            Span("<renderer>", 0, 0, 0, 0), "scale the image down, or render with the other backend")])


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


def rgba16_levels(img: np.ndarray) -> list[np.ndarray]:
    """The mip chain of a texture from a 16-bit file, as RGBA16 unorm (GL keeps its 16 bits)."""
    from shaderkit.runtime.inputs import rgba
    from shaderkit.runtime.textures import mip_chain

    return [np.ascontiguousarray((np.clip(lvl, 0.0, 1.0) * 65535.0 + 0.5).astype(np.uint16))
            for lvl in mip_chain(rgba(np.asarray(img, np.float32)))]


def rgba16f_levels(img: np.ndarray) -> list[np.ndarray]:
    """The same as half floats, for WebGPU, whose 16-bit unorm formats are an optional feature
    (11 significant bits: 16 times finer than 8-bit, within 2^-12 of the GL texels)."""
    from shaderkit.runtime.inputs import rgba
    from shaderkit.runtime.textures import mip_chain

    return [np.ascontiguousarray(np.clip(lvl, 0.0, 1.0).astype(np.float16))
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
