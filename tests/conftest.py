"""Shared fixtures. Real tools only: a test that needs one asks `require_tool`, which skips
with the reason when it is missing, or fails under SHADERKIT_REQUIRE_ALL=1 (CI installs all)."""

from __future__ import annotations

import os
import shutil

import pytest

REQUIRE_ALL = os.environ.get("SHADERKIT_REQUIRE_ALL") == "1"


def missing(reason: str) -> None:
    """Skip (locally) or fail (CI) because a real tool or driver is unavailable."""
    if REQUIRE_ALL:
        pytest.fail(f"required tool unavailable under SHADERKIT_REQUIRE_ALL=1: {reason}")
    pytest.skip(reason)


@pytest.fixture
def require_tool():
    def need(name: str) -> str:
        path = shutil.which(name)
        if path is None:
            missing(f"{name} is not on PATH")
        return path  # type: ignore[return-value]

    return need


def pytest_addoption(parser: pytest.Parser) -> None:
    # tests/test_snapshots.py: rewrite tests/out from tests/in (as SHADERKIT_UPDATE_GOLDEN=1 does)
    parser.addoption("--update-golden", action="store_true", help="rewrite the golden files in tests/out")
