"""Uniformity (an IR analysis, after naga's `valid/analyzer`): which values are the same in
every lane of an invocation group, so that a writer over lanes (the NumPy backend) can branch
and loop in plain Python where they are, and under lane masks where they are not.

A value is uniform when it is a literal, a uniform or texture reference, a local not known to
be per-lane, a call of a helper that takes no lane mask on uniform arguments, or an operation
on uniform values; a stage input is per-lane. Which locals are per-lane depends on the control
flow around their assignments (an assignment under a per-lane branch merges lanes), so the set
grows as the writer walks the body: `converge` repeats a walk with the set found so far until
it no longer grows (it is monotone, so it ends).
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from typing import Any, TypeVar

from shaderkit.ir import nodes as ir
from shaderkit.ir.walk import children

__all__ = ["Uniformity", "converge"]

_T = TypeVar("_T")

_MAX_ROUNDS = 64


class Uniformity:
    """The uniformity of one function's expressions, given the locals known to be per-lane and
    whether each helper takes a lane mask (`masked(name)`: None for an unknown function)."""

    def __init__(self, nonuniform: Collection[str], masked: Callable[[str], bool | None]) -> None:
        self.nonuniform = nonuniform
        self.masked = masked
        # by node identity, holding the node: an id is not reused while its node is kept here
        self._memo: dict[int, tuple[Any, bool]] = {}

    def uniform(self, e: Any) -> bool:
        """True if `e` has the same value in every lane."""
        key = id(e)
        got = self._memo.get(key)
        if got is not None and got[0] is e:
            return got[1]
        if isinstance(e, (ir.Literal, ir.UniformRef, ir.TextureRef)):
            r = True
        elif isinstance(e, ir.StageInput):
            r = False
        elif isinstance(e, ir.Local):
            r = e.name not in self.nonuniform
        elif isinstance(e, ir.Call):
            r = self.masked(e.function) is False and all(self.uniform(a) for a in e.args)
        else:
            r = all(self.uniform(c) for c in children(e))
        self._memo[key] = (e, r)
        return r


def converge(walk: Callable[[set[str]], tuple[_T, set[str]]]) -> _T:
    """`walk(nonuniform)` returns its result and the per-lane locals it found; run it again
    with what it found until that adds nothing, and return the last result."""
    nonuniform: set[str] = set()
    for _ in range(_MAX_ROUNDS):
        result, found = walk(nonuniform)
        if found <= nonuniform:
            return result
        nonuniform = nonuniform | found
    raise AssertionError("uniformity analysis did not converge")  # pragma: no cover - monotone
