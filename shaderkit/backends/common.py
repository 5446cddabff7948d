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
    printing them through float32 gives `0.35` back.
    """
    import numpy as np

    f = np.float32(value)
    if f != 0 and not 1e-5 <= abs(f) < 1e7:
        mantissa, exp = np.format_float_scientific(f, unique=True, trim="0").split("e")
        if "." not in mantissa:
            mantissa += ".0"
        if mantissa.endswith("."):
            mantissa += "0"
        return f"{mantissa}e{int(exp)}"
    text = np.format_float_positional(f, unique=True, trim="0")
    if text.endswith("."):
        text += "0"
    if "." not in text:
        text += ".0"
    return text
