"""Regression: a 17,000-pixel PNG renders an object black with exit status 0.

Found by: issue 19, item 7 (render side).
Bug: scene textures were uploaded whatever their size; past the driver's GL_MAX_TEXTURE_SIZE
(16384 on llvmpipe) the upload fails quietly and the texture samples 0, so the object is black.
What must hold: a texture past shaderkit's own limit (16384 on a side, 8192² pixels) is E805
at its scene key before anything is decoded; one that passes that but not the device's limit
(a scene built in Python, or a smaller driver limit) is E821 naming the texture file and the
limit, before any drawing.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from shaderkit.commands import main
from shaderkit.diagnostics import ShaderkitError


def grey_png(w: int, h: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    raw = (b"\0" + bytes(w)) * h
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


SCENE = ('[render]\nsize = [16, 16]\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'
         'textures = { albedo_map = "wide.png" }\n')


def test_17000_pixel_png_is_E805(tmp_path: Path, capsys) -> None:
    (tmp_path / "wide.png").write_bytes(grey_png(17000, 2))
    (tmp_path / "s.toml").write_text(SCENE)
    assert main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err
    assert "error[E805]: `objects[0].textures.albedo_map`: cannot read image `wide.png`: the image is 17000x2" in err
    assert "at most 16384 on a side" in err and not (tmp_path / "o.png").exists()


@pytest.mark.parametrize("backend", ["gl", "wgsl"])
def test_texture_past_the_device_limit_is_E821(tmp_path: Path, backend: str) -> None:
    from shaderkit.render.frames import make_renderer
    from shaderkit.render.model import TextureSource
    from shaderkit.render.scene import load_scene

    (tmp_path / "wide.png").write_bytes(grey_png(4, 2))
    (tmp_path / "s.toml").write_text(SCENE)
    scene = load_scene(tmp_path / "s.toml")
    obj = scene.objects[0]
    big = np.zeros((1, 40000, 3), np.float32)  # past every driver's limit
    obj.textures["albedo_map"] = TextureSource("image", str(tmp_path / "huge.png"), big)
    try:
        with pytest.raises(ShaderkitError) as e:
            make_renderer(scene, (16, 16), backend, None)
    except RuntimeError as exc:  # GlUnavailable / WebGpuUnavailable
        pytest.skip(str(exc))
    d = e.value.diagnostics[0]
    assert d.code == "E821" and "huge.png` is 40000x1 texels" in d.message and "at most" in d.message, d.message
