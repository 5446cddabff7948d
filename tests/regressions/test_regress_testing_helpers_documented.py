"""`shaderkit.testing` had no documentation beyond its docstrings: what `uv_grid` and the
procedural textures contain and which way up they are. docs/testing.md now has a section naming
every public helper; the orientation it states is checked here against the helpers."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np

import shaderkit.testing as testing

ROOT = Path(__file__).resolve().parents[2]


def test_every_public_helper_is_in_docs_testing() -> None:
    text = (ROOT / "docs" / "testing.md").read_text()
    section = text.split("## Unit-testing helpers (`shaderkit.testing`)", 1)
    assert len(section) == 2, "docs/testing.md has no shaderkit.testing section"
    public = [n for n, f in vars(testing).items() if inspect.isfunction(f) and not n.startswith("_")
              and f.__module__ == testing.__name__]
    missing = [n for n in public if f"`{n}(" not in section[1]]
    assert not missing, missing
    assert "`discarded`" in section[1]


def test_the_documented_orientation_holds() -> None:
    uv = testing.uv_grid(4, 8)
    assert uv[0, 0].tolist() == [0.5 / 8, 0.5 / 4]  # row 0 is the bottom, v = 0.5 / h
    assert uv[0, -1, 0] > uv[0, 0, 0] and uv[-1, 0, 1] > uv[0, 0, 1]  # u along a row, v up the rows
    g = testing.gradient(4, 8)
    assert g[0, -1, 0] > 0.9 and g[-1, 0, 1] > 0.8 and np.all(g[..., 2] == 0.25)
    c = testing.checker(16, 16, 4)
    assert c[0, 0].tolist() == [0.0, 0.0, 0.0, 1.0] and c[0, 4, 0] == 1.0
    n = testing.value_noise(32, 32, seed=3)
    assert n.min() >= 0.0 and n.max() <= 1.0 and np.all(n[..., 3] == 1.0)
    assert np.array_equal(n, testing.value_noise(32, 32, seed=3))
    assert int(testing.ulp_diff(np.float32(0.0), np.float32(-0.0))) == 0
