"""Regression: a decompression-bomb PNG texture exits 3 instead of E805.

Found by: issue 19, item 18.
Bug: Pillow raises `DecompressionBombError` (not an OSError or ValueError) for a picture over
2 x 89 million pixels; `read_image` let it through to the CLI's internal-error handler.
Smaller bombs (a 30 kB file that inflates to gigabytes within Pillow's limit) were decoded.
What must hold: E805 at the texture's key saying the image is too large, from the header,
within seconds and without the memory the picture would take; exit status 1.
"""

from __future__ import annotations

import contextlib
import io
import struct
import zlib
from pathlib import Path

import pytest
from fuzz.bounded import bounded

from shaderkit.commands import main


def bomb(w: int, h: int) -> bytes:
    """A valid header and a compressed stream of zeros for a w x h grey picture."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    z = zlib.compressobj(9)
    row = b"\0" * (w + 1)
    body = b"".join(z.compress(row) for _ in range(min(h, 64))) + z.flush()
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", body) + chunk(b"IEND", b""))


def render(argv: list[str]) -> tuple[int, str]:
    """`shaderkit render` as the child runs it: its status and what it printed on stderr."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, err.getvalue()


@pytest.mark.parametrize("w, h", [(20000, 20000), (16000, 16000), (9000, 9000)])
def test_bomb_texture_is_E805(tmp_path: Path, w: int, h: int) -> None:
    (tmp_path / "bomb.png").write_bytes(bomb(w, h))
    f = tmp_path / "s.toml"
    f.write_text('[render]\nsize = [16, 16]\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'
                 'textures = { albedo_map = "bomb.png" }\n')
    r = bounded(render, ["render", str(f), "-o", str(tmp_path / "o.png")], seconds=60, megabytes=512)
    assert r.kind == "ok", str(r)
    rc, err = r.value
    assert rc == 1, err
    assert f"error[E805]: `objects[0].textures.albedo_map`: cannot read image `bomb.png`: the image is {w}x{h}" in err
