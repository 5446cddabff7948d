"""Checking scene values against what a key or a uniform field expects.

Each `as_*` function returns the converted value or raises `BadValue` with a message that says
what was expected and what was found; the scene builder turns that into a diagnostic at the
key's line. Booleans are not numbers here (TOML `true` for a float is a mistake, not 1.0).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

import numpy as np

from shaderkit.ir.types import Kind, Matrix, Scalar, Type, Vector

__all__ = ["BadValue", "as_bool", "as_float", "as_int", "as_str", "as_uniform", "as_vec", "describe", "did_you_mean"]


class BadValue(Exception):
    pass


def describe(v: object) -> str:
    """A short, TOML-flavoured description of a value for messages."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'the string "{v}"' if len(v) < 40 else "a string"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    return repr(v)


def did_you_mean(word: str, choices: Iterable[str]) -> str | None:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else None


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def as_float(v: object, lo: float | None = None, hi: float | None = None) -> float:
    if not _is_number(v):
        raise BadValue(f"expected a number, got {describe(v)}")
    f = float(v)  # type: ignore[arg-type]
    if not np.isfinite(f):
        raise BadValue(f"expected a finite number, got {v}")
    if lo is not None and f < lo:
        raise BadValue(f"expected a number >= {lo:g}, got {v}")
    if hi is not None and f > hi:
        raise BadValue(f"expected a number <= {hi:g}, got {v}")
    return f


def as_int(v: object, lo: int | None = None, hi: int | None = None) -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        raise BadValue(f"expected an integer, got {describe(v)}")
    if lo is not None and v < lo:
        raise BadValue(f"expected an integer >= {lo}, got {v}")
    if hi is not None and v > hi:
        raise BadValue(f"expected an integer <= {hi}, got {v}")
    return v


def as_bool(v: object) -> bool:
    if not isinstance(v, bool):
        raise BadValue(f"expected true or false, got {describe(v)}")
    return v


def as_str(v: object) -> str:
    if not isinstance(v, str):
        raise BadValue(f"expected a string, got {describe(v)}")
    return v


def as_vec(v: object, n: int | tuple[int, ...]) -> tuple[float, ...]:
    sizes = (n,) if isinstance(n, int) else n
    want = " or ".join(str(s) for s in sizes)
    if not isinstance(v, list) or len(v) not in sizes:
        raise BadValue(f"expected a list of {want} numbers, got {describe(v)}")
    for i, x in enumerate(v):
        if not _is_number(x):
            raise BadValue(f"expected a list of {want} numbers; element {i + 1} is {describe(x)}")
    return tuple(float(x) for x in v)


def as_uniform(v: object, t: Type) -> np.ndarray:
    """A scene value for a uniform field of type `t`, in the packer's canonical form
    (scalars `()`, vectors `(n,)`, matrices `(n, n)` with `value[i]` = column i)."""
    if isinstance(t, Scalar):
        return np.asarray(_scalar(v, t.kind))
    if isinstance(t, Vector):
        if not isinstance(v, list) or len(v) != t.size:
            raise BadValue(f"expected a list of {t.size} {_what(t.kind)}s ({t.name}), got {describe(v)}")
        out = []
        for i, x in enumerate(v):
            try:
                out.append(_scalar(x, t.kind))
            except BadValue as e:
                raise BadValue(f"element {i + 1} of the {t.name}: {e}") from None
        return np.asarray(out)
    if isinstance(t, Matrix):
        n = t.size
        ok = isinstance(v, list) and len(v) == n and all(
            isinstance(c, list) and len(c) == n and all(_is_number(x) for x in c) for c in v)
        if not ok:
            raise BadValue(f"expected {n} columns of {n} numbers ({t.name}, column-major: "
                           f"[[c0], [c1], ...]), got {describe(v)}")
        return np.asarray(v, np.float64)
    raise BadValue(f"a {t} can't be set from a scene")


def _what(kind: Kind) -> str:
    return {Kind.FLOAT: "number", Kind.INT: "integer", Kind.UINT: "non-negative integer", Kind.BOOL: "boolean"}[kind]


def _scalar(v: object, kind: Kind) -> object:
    if kind is Kind.FLOAT:
        return as_float(v)
    if kind is Kind.INT:
        return as_int(v, -(2**31), 2**31 - 1)
    if kind is Kind.UINT:
        return as_int(v, 0, 2**32 - 1)
    return as_bool(v)
