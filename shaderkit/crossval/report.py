"""A crossval's rows: what each (effect, variant, entry, backend) gave, as JSON and as a table line."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["HEADER", "Row", "format_row"]


@dataclass
class Row:
    effect: str
    entry: str
    stage: str
    variant: dict[str, object]
    backend: str
    verdict: str  # pass | FAIL | NaN | error | skip | reference
    driver: str = ""
    max_abs: float | None = None
    p99: float | None = None
    family: str = ""
    outputs: dict[str, dict[str, Any]] = field(default_factory=dict)
    reason: str = ""
    seconds: float = 0.0
    unavailable: bool = False  # skipped because the backend could not start
    boundary: int = 0  # lanes tolerated at a discard/branch threshold (most of any one output)

    @property
    def failed(self) -> bool:
        return self.verdict in ("FAIL", "NaN", "error")

    def to_json(self) -> dict[str, Any]:
        return {"effect": self.effect, "entry": self.entry, "stage": self.stage, "variant": self.variant,
                "backend": self.backend, "verdict": self.verdict, "driver": self.driver, "max_abs": self.max_abs,
                "p99": self.p99, "tolerance": self.family, "outputs": self.outputs, "reason": self.reason,
                "boundary": self.boundary, "seconds": round(self.seconds, 4)}


def format_row(r: Row) -> str:
    opts = ",".join(f"{k}={v}" for k, v in r.variant.items()) or "-"

    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:.3g}"

    verdict = r.verdict if r.verdict not in ("skip", "error") else f"{r.verdict}: {r.reason.splitlines()[0][:60]}"
    line = (f"{r.effect:<12} {r.entry:<16} {opts:<28} {r.backend:<6} {num(r.max_abs):>9} {num(r.p99):>9} "
            f"{r.family:<14} {verdict:<10} {r.driver}")
    if r.verdict in ("FAIL", "NaN", "pass") and r.reason:  # why, under the row: lanes, worst lane, values
        line += "".join(f"\n    {part}" for part in r.reason.splitlines())
    return line


HEADER = (f"{'effect':<12} {'entry':<16} {'variant':<28} {'backend':<6} {'max abs':>9} {'p99':>9} "
          f"{'tolerance':<14} {'verdict':<10} driver")
