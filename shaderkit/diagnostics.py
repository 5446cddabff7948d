"""Source spans, diagnostics and the one exception type user mistakes raise.

Every stage of the compiler reports problems as `Diagnostic`s that carry the DSL span, so a
message from glslang or naga can be printed at the user's line just like a type error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(unsafe_hash=True)
class Span:
    """A half-open region of one source file; lines and columns count from 1."""

    file: str
    line: int
    col: int
    end_line: int
    end_col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"

    def to(self, other: Span) -> Span:
        """The span from the start of `self` to the end of `other`."""
        return Span(self.file, self.line, self.col, other.end_line, other.end_col)


NO_SPAN = Span("<builtin>", 0, 0, 0, 0)


@dataclass
class Diagnostic:
    code: str  # "E001"...; stable, documented in docs/diagnostics.md
    message: str
    span: Span
    hint: str | None = None
    severity: str = "error"
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        return {
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "file": self.span.file,
            "line": self.span.line,
            "col": self.span.col,
            "end_line": self.span.end_line,
            "end_col": self.span.end_col,
            "hint": self.hint,
            "notes": list(self.notes),
        }


class ShaderkitError(Exception):
    """Raised for every user mistake; `diagnostics` holds each independent error found."""

    def __init__(self, diagnostics: list[Diagnostic]):
        self.diagnostics = by_position(diagnostics)
        super().__init__(render_all(self.diagnostics, sources=None))

    def render(self, sources: dict[str, str] | None = None) -> str:
        return render_all(self.diagnostics, sources)


def by_position(diagnostics: list[Diagnostic]) -> list[Diagnostic]:
    """In the order a reader meets them: files in the order they first appear, then line and
    column (the checker finds module constants before function bodies, say). Stable: two at one
    place keep the order they were found in."""
    files: dict[str, int] = {}
    for d in diagnostics:
        files.setdefault(d.span.file, len(files))
    return sorted(diagnostics, key=lambda d: (files[d.span.file], d.span.line, d.span.col))


class DiagnosticSink:
    """Collects diagnostics so one run reports every independent error."""

    def __init__(self) -> None:
        self.items: list[Diagnostic] = []

    def error(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        self.items.append(Diagnostic(code, message, span, hint))

    def raise_if_any(self) -> None:
        if self.items:
            raise ShaderkitError(self.items)


def _source_line(path: str, line: int, sources: dict[str, str] | None) -> str | None:
    text = None
    if sources is not None and path in sources:
        text = sources[path]
    else:
        try:
            text = Path(path).read_text(encoding="utf-8", errors="replace")
        except OSError:
            return None
    lines = text.removeprefix("\ufeff").splitlines()  # (columns count after a BOM, as the lexer's do)
    if 1 <= line <= len(lines):
        return lines[line - 1]
    return None


def render(d: Diagnostic, sources: dict[str, str] | None = None) -> str:
    """rustc-style text: header, the source line, a caret under the span, the hint."""
    s = d.span
    out = [f"{s.file}:{s.line}:{s.col}: {d.severity}[{d.code}]: {d.message}"]
    src = _source_line(s.file, s.line, sources) if s.line > 0 else None
    if src is not None:
        gutter = str(s.line)
        pad = " " * len(gutter)
        width = (s.end_col - s.col) if s.end_line == s.line and s.end_col > s.col else 1
        width = max(1, min(width, max(1, len(src) - s.col + 1)))
        out.append(f"{pad} |")
        out.append(f"{gutter} | {src}")
        out.append(f"{pad} | {' ' * (s.col - 1)}{'^' * width}")
    for n in d.notes:
        out.append(f"  = note: {n}")
    if d.hint:
        out.append(f"  = help: {d.hint}")
    return "\n".join(out)


def render_all(diags: list[Diagnostic], sources: dict[str, str] | None) -> str:
    return "\n\n".join(render(d, sources) for d in diags)


def suggest(name: str, candidates) -> str | None:
    """A did-you-mean hint: the closest of `candidates` to a misspelt `name`, if one is close."""
    import difflib  # (only a misspelling pays for it: not every start)

    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else None
