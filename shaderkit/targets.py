"""Loads the per-target tables in `targets/` and checks each against the one schema they share.

Every `targets/<target>.toml` is data over the IR's own names, in the same shapes:

- `[binary]`: keyed by `ir.BinaryOp` names (`ADD`, `FLOOR_DIV` ...), each an inline table with
  the spelling `op` and either `prec` (an int precedence level, higher binds tighter: see
  `backends.common.parenthesise`) or `class` (the grammar's operand rule, WGSL's); a component
  kind (`int`, `uint`, `float`, `bool`) may hold a sub-table of the same, spellings for that
  kind only. An operator left out is one the writer spells itself (`pow`, helpers).
- `[unary]`: keyed by `ir.UnaryOp` names, every one, each a spelling.
- `[builtins]`: keyed by the language's built-in names, every one, each a spelling or template.
- `[reserved]`: lists of words no generated name may be; `keywords` at least.
- `[vector_compare]` where present: keyed by comparison operators' `BinaryOp` names.
- the target's own tables (profiles, capabilities, interface names ...), named in
  `TARGET_TABLES`; any other table is an error.

`load_table` validates once, at load, so a misspelt operator or a missing built-in is an error
naming the file, the table and the key, not a KeyError in the middle of a compile.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from shaderkit.ir.nodes import COMPARISONS, BinaryOp, UnaryOp

__all__ = ["TARGETS_DIR", "TARGET_TABLES", "TargetTableError", "load_table", "validate_table"]

TARGETS_DIR = Path(__file__).resolve().parent.parent / "targets"

# The tables that are each target's own (its real differences); the op-keyed ones are common.
TARGET_TABLES: dict[str, frozenset[str]] = {
    "glsl": frozenset({"profiles", "types", "helpers", "stage_builtins", "stage_outputs"}),
    "wgsl": frozenset({"name", "types", "literals", "io_builtins", "interface", "capabilities"}),
    "numpy": frozenset({"module", "dtypes", "literals", "functions", "texture"}),
}
_KINDS = ("float", "int", "uint", "bool")


class TargetTableError(ValueError):
    """A `targets/*.toml` table that does not follow the schema."""


@dataclass(frozen=True)
class _Keyed:
    """A table keyed by one of the IR's name sets."""

    what: str  # what a key names, for the message
    keys: Callable[[], Iterable[str]]
    complete: bool  # every name must be there
    value: Callable[[object], str | None]  # None when the value has the right shape, else why not


def _string(v: object) -> str | None:
    return None if isinstance(v, str) else "a string"


def _operator(v: object) -> str | None:
    if not isinstance(v, dict) or not isinstance(v.get("op"), str):
        return "an inline table with a string `op`"
    extra = set(v) - {"op", "prec", "class"}
    if extra:
        return f"only `op`, `prec` or `class` (not {', '.join(sorted(extra))})"
    if ("prec" in v) == ("class" in v):
        return "one of `prec` (an int level) or `class` (a grammar class)"
    if "prec" in v and (not isinstance(v["prec"], int) or isinstance(v["prec"], bool)):
        return "an int `prec`"
    if "class" in v and not isinstance(v["class"], str):
        return "a string `class`"
    return None


def _builtin_names() -> Iterable[str]:
    from shaderkit.check.builtins import BUILTINS  # (the checker's table of the language's built-ins)

    return BUILTINS


_COMMON: dict[str, _Keyed] = {
    "binary": _Keyed("an IR binary operator", lambda: BinaryOp.__members__, False, _operator),
    "unary": _Keyed("an IR unary operator", lambda: UnaryOp.__members__, True, _string),
    "builtins": _Keyed("a built-in of the language", _builtin_names, True, _string),
    "vector_compare": _Keyed("an IR comparison", lambda: [op.name for op in COMPARISONS], True, _string),
}


def validate_table(name: str, table: dict) -> dict:
    """`table` (the parsed `targets/<name>.toml`) if it follows the schema; else
    `TargetTableError` naming the table and key."""
    where = f"targets/{name}.toml"
    own = TARGET_TABLES.get(name, frozenset())
    for section in table:
        if section not in _COMMON and section != "reserved" and section not in own:
            raise TargetTableError(f"{where}: unknown table [{section}]")
    for section, spec in _COMMON.items():
        if section in table:
            _check_keyed(where, section, table[section], spec, nested=section == "binary")
    if section_missing := [s for s in ("unary", "builtins", "reserved") if s not in table]:
        raise TargetTableError(f"{where}: missing table [{', '.join(section_missing)}]")
    reserved = table["reserved"]
    if not isinstance(reserved, dict) or "keywords" not in reserved:
        raise TargetTableError(f"{where} [reserved]: needs a `keywords` list")
    for key, words in reserved.items():
        if not isinstance(words, list) or not all(isinstance(w, str) for w in words):
            raise TargetTableError(f"{where} [reserved] {key}: must be a list of strings")
    return table


def _check_keyed(where: str, section: str, values: object, spec: _Keyed, nested: bool) -> None:
    if not isinstance(values, dict):
        raise TargetTableError(f"{where} [{section}]: must be a table")
    names = set(spec.keys())
    for key, v in values.items():
        if nested and key in _KINDS:  # per-kind spellings, the same schema
            _check_keyed(where, f"{section}.{key}", v, _Keyed(spec.what, spec.keys, False, spec.value), False)
            continue
        if key not in names:
            raise TargetTableError(f"{where} [{section}] {key}: not {spec.what} ({', '.join(sorted(names))})")
        why = spec.value(v)
        if why is not None:
            raise TargetTableError(f"{where} [{section}] {key}: must be {why}, not {v!r}")
    if spec.complete and (missing := sorted(names - set(values))):
        raise TargetTableError(f"{where} [{section}]: missing {', '.join(missing)}")


@cache
def load_table(name: str) -> dict:
    """The parsed, validated `targets/<name>.toml`."""
    with open(TARGETS_DIR / f"{name}.toml", "rb") as f:
        return validate_table(name, tomllib.load(f))
