"""Line-level delta debugging of a failing effect, after hypothesis has shrunk it.

    reduce_source(text, still_fails, seconds=300) -> str

Hypothesis shrinks the *choices* that built a program; what is left often still carries
statements that have nothing to do with the bug. This pass works on the text: it removes one
statement at a time (a line together with the block indented under it), from the last to the
first, keeping a removal whenever `still_fails(candidate)` says the same bug still shows, until
nothing more can go or the time is up. A block left empty gets a `pass`.
"""

from __future__ import annotations

import time
from collections.abc import Callable


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" \t"))


def _unit(lines: list[str], i: int) -> int:
    """The end (exclusive) of the statement starting at line i: its block included."""
    base = _indent(lines[i])
    j = i + 1
    while j < len(lines) and (not lines[j].strip() or _indent(lines[j]) > base):
        j += 1
    return j


def _without(lines: list[str], i: int, j: int) -> list[str]:
    out = lines[:i] + lines[j:]
    # the header above lost its only statement: give it a `pass`
    k = i - 1
    while k >= 0 and not out[k].strip():
        k -= 1
    if k >= 0 and out[k].rstrip().endswith(":"):
        nxt = next((ln for ln in out[i:] if ln.strip()), None)
        if nxt is None or _indent(nxt) <= _indent(out[k]):
            out.insert(i, " " * (_indent(out[k]) + 4) + "pass")
    return out


def reduce_source(text: str, still_fails: Callable[[str], bool], seconds: float = 300.0) -> str:
    """The smallest text (by removing whole statements) for which `still_fails` holds."""
    lines = text.rstrip("\n").split("\n")
    deadline = time.monotonic() + seconds
    changed = True
    while changed and time.monotonic() < deadline:
        changed = False
        i = len(lines) - 1
        while i >= 0 and time.monotonic() < deadline:
            if not lines[i].strip() or lines[i].lstrip().startswith(("from shaderkit", "#")):
                i -= 1
                continue
            candidate = _without(lines, i, _unit(lines, i))
            if candidate != lines and still_fails("\n".join(candidate) + "\n"):
                lines = candidate
                changed = True
            i = min(i, len(lines)) - 1
    # drop runs of blank lines the removals left
    out: list[str] = []
    for ln in lines:
        if ln.strip() or (out and out[-1].strip()):
            out.append(ln)
    return "\n".join(out).rstrip("\n") + "\n"
