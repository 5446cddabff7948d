"""Collecting scene-file mistakes as diagnostics at the key's line (see `Locator`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from shaderkit.diagnostics import Diagnostic, Span
from shaderkit.render.locate import Locator
from shaderkit.render.schema import Conv
from shaderkit.render.values import BadValue, describe, did_you_mean

__all__ = ["KeyPath", "Reporter", "dotted"]

KeyPath = tuple[str | int, ...]


class Reporter:
    """One scene file's text, where its keys are, and the diagnostics found so far."""

    def __init__(self, text: str, path: Path):
        self.text, self.path = text, path
        self.where = Locator(text)
        self.diags: list[Diagnostic] = []

    def error(self, code: str, at: KeyPath, message: str, hint: str | None = None,
              notes: list[str] | None = None) -> None:
        w = self.where.find(at)
        span = Span(str(self.path), w.line, w.col, w.line, w.col + w.width)
        self.diags.append(Diagnostic(code, f"`{dotted(at)}`: {message}", span, hint, notes=list(notes or [])))

    def keys(self, table: Any, at: KeyPath, allowed: Mapping[str, Conv], required: tuple[str, ...] = (),
             extra_hint: Callable[[str], str | None] | None = None) -> dict[str, Any]:
        """Check a table's keys and convert their values; bad ones are reported and left out."""
        if not isinstance(table, dict):
            self.error("E803", at, f"expected a table, got {describe(table)}")
            return {}
        out: dict[str, Any] = {}
        for k, v in table.items():
            if k not in allowed:
                hint = (extra_hint(k) if extra_hint else None) or did_you_mean(k, allowed)
                self.error("E802", (*at, k), "unknown key", hint, [f"allowed here: {', '.join(allowed)}"])
                continue
            try:
                out[k] = allowed[k](v)
            except BadValue as e:
                self.error("E803", (*at, k), str(e))
        for k in required:
            if k not in table:
                self.error("E804", at, f"missing key `{k}`")
        return out

    def rows(self, doc: dict, key: str) -> list[tuple[KeyPath, dict]]:
        """The tables of an array of tables (`[[objects]]`), with their paths."""
        v = doc.get(key, [])
        if not isinstance(v, list):
            self.error("E803", (key,), f"expected an array of tables ([[{key}]]), got {describe(v)}")
            return []
        out = []
        for i, row in enumerate(v):
            if not isinstance(row, dict):
                self.error("E803", (key, i), f"expected a table, got {describe(row)}")
            else:
                out.append(((key, i), row))
        return out

    # -- the document


def dotted(path: KeyPath) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out
