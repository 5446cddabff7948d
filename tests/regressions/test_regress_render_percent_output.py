"""Regression: `shaderkit render -o 100%.png --frames 2` exits 3.

Found by: issue 19, item 18.
Bug: any `%` in a sequence's file name was taken as a printf pattern and applied with Python's
`%`, which raised ValueError ("unsupported format character") for `100%.png`.
What must hold: a `%` in a sequence's name must be exactly one frame-number field (`%d`,
`%04d`; `%%` is a literal percent sign), anything else a usage error naming -o (exit 2,
nothing written); a single frame takes the name as it is.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main
from shaderkit.commands.render import frame_paths, frame_pattern

TEXT = '[render]\nsize = [8, 8]\n\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'


@pytest.mark.parametrize("name", ["100%.png", "a%s.png", "f%d_%d.png", "%"])
def test_ambiguous_percent_is_a_usage_error(tmp_path: Path, capsys, name: str) -> None:
    f = tmp_path / "s.toml"
    f.write_text(TEXT)
    assert main(["render", str(f), "-o", str(tmp_path / name), "--frames", "2"]) == 2
    err = capsys.readouterr().err
    assert "a `%` in a sequence's name must be one frame-number field" in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]


def test_patterns() -> None:
    assert frame_pattern("f_%04d.png") and frame_pattern("100%%_%d.png") and frame_pattern("x.png") is False
    assert frame_pattern("100%.png") is None
    assert [p.name for p in frame_paths(Path("100%%_%02d.png"), 2)] == ["100%_00.png", "100%_01.png"]
    assert frame_paths(Path("100%.png"), 1) == [Path("100%.png")]
