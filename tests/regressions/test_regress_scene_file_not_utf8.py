"""Regression: a binary or UTF-16 scene file crashes `shaderkit render` (AttributeError, exit 3).

Found by: issue 19, item 18.
Bug: `load_scene` caught UnicodeDecodeError with OSError and read `e.strerror`, which a
UnicodeDecodeError does not have. A UTF-8 BOM (which Python and most editors accept) was an
E801 "Invalid statement" at 1:1.
What must hold: E805 naming the scene and saying why (UTF-16, binary, not UTF-8), exit status
1, nothing written; a scene with a UTF-8 BOM renders.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main

TEXT = '[render]\nsize = [16, 16]\n\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'


@pytest.mark.parametrize("data, why", [
    (TEXT.encode("utf-16"), "it is UTF-16 text; scene files are UTF-8"),
    (bytes(range(256)) * 4, "it is a binary file, not TOML text"),
    (TEXT.encode("latin-1") + "é = 1\n".encode("latin-1"), "it is not UTF-8 text (an invalid byte on line 7)"),
])
def test_undecodable_scene_is_E805(tmp_path: Path, capsys, data: bytes, why: str) -> None:
    f = tmp_path / "s.toml"
    f.write_bytes(data)
    assert main(["render", str(f), "-o", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err
    assert f"error[E805]: cannot read scene `{f}`: {why}" in err, err
    assert "internal error" not in err and not (tmp_path / "o.png").exists()


def test_utf8_bom_is_accepted(tmp_path: Path, capsys) -> None:
    f = tmp_path / "s.toml"
    f.write_bytes(b"\xef\xbb\xbf" + TEXT.encode())
    rc = main(["render", str(f), "-o", str(tmp_path / "o.png")])
    err = capsys.readouterr().err
    if rc == 1 and "E820" in err:
        pytest.skip("no OpenGL driver")
    assert rc == 0 and (tmp_path / "o.png").exists(), err
