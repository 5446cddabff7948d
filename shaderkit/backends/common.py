"""What every backend returns, and the line writer they share."""

from __future__ import annotations

from dataclasses import dataclass, field

from shaderkit.diagnostics import Span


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

    def finish(self) -> Emitted:
        return Emitted("\n".join(self._lines) + "\n", list(self._spans))


def format_float(value: float) -> str:
    """The shortest decimal that reads back as the same float32, always with a `.` or exponent.

    IR float literals hold float32 values widened to Python floats (0.35 is 0.3499999940395355);
    printing them through float32 gives `0.35` back. Pure Python: no NumPy import at compile time.
    """
    from shaderkit.ir.scalars import f32

    f = f32(float(value))
    if f == 0:
        return "-0.0" if str(f).startswith("-") else "0.0"
    for digits in range(1, 10):
        text = f"{f:.{digits}g}"
        if f32(float(text)) == f:
            break
    # repr of the shortest decimal: positional for ordinary magnitudes, exponent otherwise
    mantissa, _, exp = repr(float(text)).partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if exp:
        return f"{mantissa}e{int(exp)}"
    return mantissa
