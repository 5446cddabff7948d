"""The one schema of `targets/*.toml` (`shaderkit/targets.py`): every shipped table follows it,
its op-keyed tables are keyed by the IR's own names, and a table that strays is refused at load
with a message naming the file, the table and the key."""

from __future__ import annotations

import copy
import keyword
import tomllib

import pytest

from shaderkit.check.builtins import BUILTINS
from shaderkit.ir.nodes import BinaryOp, UnaryOp
from shaderkit.targets import TARGETS_DIR, TargetTableError, load_table, validate_table

TARGETS = ("glsl", "wgsl", "numpy")


def _raw(name: str) -> dict:
    with open(TARGETS_DIR / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


@pytest.mark.parametrize("name", TARGETS)
def test_every_shipped_table_follows_the_schema(name: str) -> None:
    t = load_table(name)
    assert set(t["unary"]) == set(UnaryOp.__members__)
    assert set(t["builtins"]) == set(BUILTINS)
    assert set(t["binary"]) - {"int", "uint"} <= set(BinaryOp.__members__)
    assert "keywords" in t["reserved"]


def test_python_keywords_are_the_numpy_tables_reserved_words() -> None:
    assert sorted(load_table("numpy")["reserved"]["keywords"]) == sorted(keyword.kwlist)


@pytest.mark.parametrize("name, change, message", [
    ("wgsl", lambda t: t["binary"].update({"+": {"op": "+", "class": "add"}}), r"\[binary\] \+: not an IR binary"),
    ("glsl", lambda t: t["binary"]["ADD"].pop("prec"), r"\[binary\] ADD: must be one of `prec`"),
    ("numpy", lambda t: t["binary"]["int"].update({"SHL": ["<<", 10]}), r"\[binary.int\] SHL: must be an inline"),
    ("glsl", lambda t: t["unary"].pop("BIT_NOT"), r"\[unary\]: missing BIT_NOT"),
    ("wgsl", lambda t: t["builtins"].pop("fwidth"), r"\[builtins\]: missing fwidth"),
    ("numpy", lambda t: t["builtins"].update({"fwidht": "sk.fwidth"}), r"\[builtins\] fwidht: not a built-in"),
    ("glsl", lambda t: t["vector_compare"].update({"ADD": "plus"}), r"\[vector_compare\] ADD: not an IR comparison"),
    ("wgsl", lambda t: t.update({"names": t.pop("reserved")}), r"unknown table \[names\]"),
    ("numpy", lambda t: t["reserved"].pop("keywords"), r"\[reserved\]: needs a `keywords` list"),
])  # fmt: skip
def test_a_table_that_strays_is_refused_naming_where(name: str, change, message: str) -> None:
    t = copy.deepcopy(_raw(name))
    change(t)
    with pytest.raises(TargetTableError, match=rf"targets/{name}\.toml.*{message}"):
        validate_table(name, t)
