"""Regression: a 16-bit PNG texture is clipped at 255 (a gradient averaging 0.5 reads as 0.998).

Found by: issue 19, item 8.
Bug: `read_image` converted every picture with Pillow's `convert("RGB")` and divided by 255:
a 16-bit grayscale PNG (Pillow mode I;16) clips each value to 255 on the way, so almost
everything became 1.0; 16-bit RGB(A) PNGs, which Pillow can only read as 8 bits, lost their
low byte; grayscale and palette pictures with transparency lost their alpha.
What must hold: 8- and 16-bit PNGs in every colour type read at their real precision (16-bit
as v / 65535, float32), alpha kept where the file has it; the scene keeps a 16-bit file's
depth and the GL renderer uploads it as RGBA16 (read back exactly).
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shaderkit.render.images import read_image, read_texture


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png16(a: np.ndarray, ctype: int, filters: tuple[int, ...] = (0,)) -> bytes:
    """A 16-bit PNG of `a` (H, W, C) uint16 written with the given row filters, cycled (Pillow
    can't write 16-bit colour): 0 none, 1 sub, 2 up, 3 average, 4 Paeth."""
    h, w = a.shape[:2]
    b = a.astype(">u2").reshape(h, -1).view(np.uint8).reshape(h, w, -1).astype(np.int32)
    bpp = b.shape[2]
    zero = np.zeros((1, bpp), np.int32)
    rows = []
    for y in range(h):
        t = filters[y % len(filters)]
        cur, up = b[y], (b[y - 1] if y else np.zeros_like(b[y]))
        left, ul = np.concatenate([zero, cur[:-1]]), np.concatenate([zero, up[:-1]])
        p = left + up - ul
        pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
        paeth = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, up, ul))
        pred = [0, left, up, (left + up) >> 1, paeth][t]
        rows.append(bytes([t]) + ((cur - pred) & 255).astype(np.uint8).tobytes())
    ihdr = struct.pack(">IIBBBBB", w, h, 16, ctype, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr) + _chunk(b"IDAT", zlib.compress(b"".join(rows)))
            + _chunk(b"IEND", b""))


def gradient(w: int = 256, h: int = 3) -> np.ndarray:
    return np.broadcast_to((np.arange(w) * 65535 // (w - 1)).astype(np.uint16), (h, w)).copy()


def test_16_bit_gray_is_not_clipped(tmp_path: Path) -> None:
    g = gradient()
    Image.fromarray(g).save(tmp_path / "g.png")  # Pillow writes a 16-bit grey PNG from uint16
    assert Image.open(tmp_path / "g.png").mode == "I;16"
    img, bits = read_texture(tmp_path / "g.png")
    assert bits == 16 and img.dtype == np.float32 and img.shape == (3, 256, 3)
    assert abs(float(img.mean()) - 0.5) < 1e-3  # was 0.998
    np.testing.assert_array_equal(img[0, :, 0], g[0].astype(np.float32) / 65535.0)


@pytest.mark.parametrize("ctype, channels", [(2, 3), (4, 2), (6, 4)])
@pytest.mark.parametrize("filters", [(0,), (1,), (2,), (3,), (4,), (0, 1, 2, 3, 4)])
def test_16_bit_colour_keeps_every_bit(tmp_path: Path, ctype: int, channels: int, filters: tuple[int, ...]) -> None:
    a = np.random.default_rng(ctype).integers(0, 65536, (9, 23, channels)).astype(np.uint16)
    (tmp_path / "c.png").write_bytes(png16(a, ctype, filters))
    img, bits = read_texture(tmp_path / "c.png")
    want = a.astype(np.float32) / 65535.0
    if ctype == 4:  # grey + alpha -> RGBA
        want = np.stack([want[..., 0]] * 3 + [want[..., 1]], -1)
    assert bits == 16
    np.testing.assert_array_equal(img[::-1], want)  # (row 0 of a texture is the picture's bottom)


def test_8_bit_modes_keep_alpha(tmp_path: Path) -> None:
    la = np.zeros((2, 4, 2), np.uint8)
    la[..., 0], la[..., 1] = 200, [[0, 85, 170, 255]] * 2
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    a = read_image(tmp_path / "la.png")
    assert a.shape == (2, 4, 4) and np.allclose(a[0, :, 3], [0, 1 / 3, 2 / 3, 1]) and np.allclose(a[..., 0], 200 / 255)
    p = Image.new("P", (3, 1))
    p.putpalette([255, 0, 0, 0, 255, 0, 0, 0, 255])
    p.putdata([0, 1, 2])
    p.save(tmp_path / "p.png", transparency=1)
    a = read_image(tmp_path / "p.png")
    assert a.shape == (1, 3, 4) and a[0, :, 3].tolist() == [1.0, 0.0, 1.0] and a[0, 2, :3].tolist() == [0, 0, 1]
    Image.fromarray(np.array([[0, 128, 255]], np.uint8), "L").save(tmp_path / "l.png")
    a = read_image(tmp_path / "l.png")
    assert a.shape == (1, 3, 3) and np.allclose(a[0, :, 1], [0, 128 / 255, 1])


def test_scene_uploads_16_bit_at_16_bits(tmp_path: Path) -> None:
    from shaderkit.render.scene import load_scene

    rgba = np.zeros((4, 64, 4), np.uint16)
    rgba[..., :3] = (np.arange(64) * 1021 + 7)[None, :, None]
    rgba[..., 3] = 65535
    (tmp_path / "t.png").write_bytes(png16(rgba, 6, (4,)))
    (tmp_path / "s.toml").write_text('[render]\nsize = [16, 16]\n[[objects]]\nmesh = "cube"\n'
                                     'effect = "library/standard.py"\ntextures = { albedo_map = "t.png" }\n')
    s = load_scene(tmp_path / "s.toml")
    src = s.objects[0].textures["albedo_map"]
    assert src.bits == 16
    try:
        from shaderkit.render.gl import GlRenderer

        r = GlRenderer(s, (16, 16))
    except RuntimeError as e:  # no EGL driver here
        pytest.skip(str(e))
    try:
        with r.ctx:
            got = np.frombuffer(r.images[src.name].read(), np.uint16).reshape(4, 64, 4)
        np.testing.assert_array_equal(got, rgba[::-1])
        assert r.frame(0.0).shape == (16, 16, 4)
    finally:
        r.release()


def test_webgpu_uploads_16_bit_as_half_floats(tmp_path: Path) -> None:
    from shaderkit.render.scene import load_scene

    (tmp_path / "t.png").write_bytes(png16(np.full((2, 4, 4), 40000, np.uint16), 6))
    (tmp_path / "s.toml").write_text('[render]\nsize = [16, 16]\n[[objects]]\nmesh = "cube"\n'
                                     'effect = "library/standard.py"\ntextures = { albedo_map = "t.png" }\n')
    s = load_scene(tmp_path / "s.toml")
    try:
        from shaderkit.render.webgpu import WgpuRenderer

        r = WgpuRenderer(s, (16, 16))
    except RuntimeError as e:  # no WebGPU adapter here
        pytest.skip(str(e))
    try:
        view = r.images[s.objects[0].textures["albedo_map"].name]
        assert view.texture.format == "rgba16float"
        assert r.frame(0.0).shape == (16, 16, 4)
    finally:
        r.release()
