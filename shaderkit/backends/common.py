"""What every backend returns, the line writer they share, and one compile's analyses."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from typing import TypeVar

from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.scalars import f32
from shaderkit.ir.walk import BodyFacts, body_facts, by_class

_DOUBLE = struct.Struct("<d")
_T = TypeVar("_T")
_F = TypeVar("_F", bound=Callable)


@dataclass
class Emitted:
    """Emitted source text plus a source map: `source_map[i]` is the DSL span of line i + 1."""

    text: str
    source_map: list[Span | None] = field(default_factory=list)

    def span_of_line(self, line: int) -> Span | None:
        if 1 <= line <= len(self.source_map):
            return self.source_map[line - 1]
        return None


class Writer:
    """Indented line writer that records, for each line, the DSL span it came from."""

    def __init__(self, indent: str = "    ") -> None:
        self._lines: list[str] = []
        self._spans: list[Span | None] = []
        self._indent = indent
        self.depth = 0

    def line(self, text: str = "", span: Span | None = None) -> None:
        self._lines.append(f"{self._indent * self.depth}{text}" if text else "")
        self._spans.append(span)

    def indent(self) -> None:
        self.depth += 1

    def dedent(self) -> None:
        self.depth -= 1

    def lines(self) -> tuple[list[str], list[Span | None]]:
        """What was written so far, to `extend` another writer with (at depth 0)."""
        return self._lines, self._spans

    def extend(self, lines: tuple[list[str], list[Span | None]]) -> None:
        self._lines.extend(lines[0])
        self._spans.extend(lines[1])

    def finish(self) -> Emitted:
        return Emitted("\n".join(self._lines) + "\n", list(self._spans))


class ExprWriters(dict[type, _F]):
    """The one expression-dispatch idiom of the writers: a table from IR node class to the
    method that writes it, called as `TABLE[e.__class__](self, e, ...)` (one dict lookup per
    node, where a chain of isinstance tests costs one call per case tried). A class not in
    the table (a writer's own helper node's subclass, say) resolves along its bases once;
    `default` answers a class with none (else TypeError)."""

    def __init__(self, table: dict[type, _F], default: _F | None = None) -> None:
        super().__init__(table)
        self.default = default

    def __missing__(self, cls: type) -> _F:
        return by_class(self, cls, self.default)


def parenthesise(text: str, prec: int, min_prec: int) -> str:
    """The one precedence convention of every writer: a level is an int, higher binds tighter
    (each target's levels are its grammar's, in its table or writer); an operand whose level is
    below what its place needs (`min_prec`) is parenthesised."""
    return text if prec >= min_prec else f"({text})"


class FloatTexts:
    """One emission's float literal spellings by `spell`, each value spelled once: a body
    repeats a few values (0.0 and 1.0 above all), and spelling one takes a dozen calls."""

    def __init__(self, spell: Callable[[float], str]) -> None:
        self._spell = spell
        self._texts: dict[bytes, str] = {}

    def __call__(self, value: float) -> str:
        bits = _DOUBLE.pack(value)  # keyed by bit pattern: 0.0 == -0.0, but they print differently
        text = self._texts.get(bits)
        if text is None:
            text = self._texts[bits] = self._spell(value)
        return text


def shortest_float32(value: float) -> tuple[float, str]:
    """`value` rounded to float32, and the fewest significant digits (`%e` text) that read back as it.

    IR float literals hold float32 values widened to Python floats (0.35 is 0.3499999940395355);
    each backend spells the digits its own way (exponent form, suffixes). Pure Python: no NumPy
    import at compile time. Raises ValueError for NaN, infinities and values past float32's range.
    """
    return _shortest_float32(_DOUBLE.pack(value))


@cache  # keyed by bit pattern: 0.0 == -0.0 as keys, but they print differently
def _shortest_float32(bits: bytes) -> tuple[float, str]:
    (value,) = _DOUBLE.unpack(bits)
    v = f32(value)
    if not math.isfinite(v):
        raise ValueError(f"float literal {value!r} is non-finite as a float32")
    for digits in range(1, 10):  # 9 significant digits always round-trip a float32
        text = f"{v:.{digits - 1}e}"
        if f32(float(text)) == v:
            return v, text
    raise AssertionError(f"no 9-digit decimal reads back as {v!r}")  # unreachable for a float32


class Analyses:
    """One compile's per-program analyses: what every target, profile and entry point of that
    compile asks for alike (a body's facts, GLSL's reach and global names, std140 offsets, the
    text the three GLSL profiles share), computed once. The caller that compiles one program to
    several targets makes one and passes it to each `emit_target`; without one, each call
    makes its own (the same text, computed again). The IR is not changed once checked.

    Keys may hold `id()`s of the program's statement lists: the object holds the program, so
    those lists stay alive and their ids stay theirs."""

    def __init__(self, program: ir.Program) -> None:
        self.program = program
        self._memo: dict[tuple, object] = {}

    def get(self, key: tuple, compute: Callable[[], _T]) -> _T:
        """`compute()`, once per `key`."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]  # type: ignore[return-value]

    def facts(self, body: list[ir.Stmt]) -> BodyFacts:
        """`body_facts` of one of the program's function or entry bodies, walked once."""
        return self.get(("facts", id(body)), lambda: body_facts(body))


def analyses_for(program: ir.Program, analyses: Analyses | None) -> Analyses:
    """`analyses` when it is `program`'s, else a fresh object for it."""
    if analyses is not None and analyses.program is program:
        return analyses
    return Analyses(program)
