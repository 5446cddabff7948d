"""Loads the per-target tables in `targets/` (type names, built-in spellings, headers)."""

from __future__ import annotations

import tomllib
from functools import cache
from pathlib import Path

TARGETS_DIR = Path(__file__).resolve().parent.parent / "targets"


@cache
def load_table(name: str) -> dict:
    """The parsed `targets/<name>.toml`."""
    with open(TARGETS_DIR / f"{name}.toml", "rb") as f:
        return tomllib.load(f)
