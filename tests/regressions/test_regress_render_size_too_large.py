"""Regression: `shaderkit render --size 16384x16384` is accepted and then crashes.

Found by: issue 19, item 18.
Bug: `--size` (and `[render] size`) allowed 16384 on a side: a 268-million-pixel frame, with
4x multisampling several GB of buffers, which the drivers fail on with raw errors.
What must hold: a picture is at most 8192 on a side and 2^25 pixels (8192x4096); `--size`
past that is a usage error (exit 2), `[render] size` an E803 at its key (exit 1), both
before any driver is touched.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main

TEXT = '[render]\nsize = {size}\n\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'


@pytest.mark.parametrize("size", ["16384x16384", "8193x10", "8192x8192"])
def test_too_large_size_option_is_a_usage_error(tmp_path: Path, capsys, size: str) -> None:
    f = tmp_path / "s.toml"
    f.write_text(TEXT.format(size="[16, 16]"))
    assert main(["render", str(f), "-o", str(tmp_path / "o.png"), "--size", size]) == 2
    err = capsys.readouterr().err
    assert f"--size {size} is too large: at most 8192 on a side and 33554432 pixels" in err, err


def test_too_large_scene_size_is_E803(tmp_path: Path, capsys) -> None:
    f = tmp_path / "s.toml"
    f.write_text(TEXT.format(size="[8192, 8192]"))
    assert main(["render", str(f), "-o", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err
    assert "s.toml:2:1: error[E803]: `render.size`: 8192x8192 is 67108864 pixels; a picture has at most" in err, err
