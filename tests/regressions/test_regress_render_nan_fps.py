"""Regression: `shaderkit render --fps nan` (or a tiny fps, or `--time nan`) exits 3.

Found by: checking issue 19.18's command-line cases further.
Bug: `--fps` was only checked `> 0`, which NaN passes: the GIF writer then failed on
`round(1000 / nan)`; `--fps 1e-300` made frame times overflow float32 and the GIF duration
overflow an int; `--time nan` was drawn as NaN.
What must hold: `--fps` from 0.01 to 1000 and a finite `--time` within +-1e9 s, anything else
a usage error naming the option (exit 2), nothing written.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderkit.commands import main

TEXT = '[render]\nsize = [8, 8]\n\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'


@pytest.mark.parametrize("argv, option", [
    (["--fps", "nan", "--frames", "2"], "--fps"), (["--fps", "1e-300", "--frames", "2"], "--fps"),
    (["--fps", "inf"], "--fps"), (["--time", "nan"], "--time"), (["--time=-inf"], "--time"),
    (["--time", "1e300"], "--time"),
])
def test_bad_fps_or_time_is_a_usage_error(tmp_path: Path, capsys, argv: list[str], option: str) -> None:
    f = tmp_path / "s.toml"
    f.write_text(TEXT)
    assert main(["render", str(f), "-o", str(tmp_path / "o.gif"), *argv]) == 2
    err = capsys.readouterr().err
    assert f"shaderkit: error: {option} expects a number from" in err, err
    assert [p.name for p in tmp_path.iterdir()] == ["s.toml"]
