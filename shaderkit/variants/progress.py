"""A one-line progress bar on stderr: count, rate and ETA; silent when nobody is watching."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """`start(total)`, `advance(n)`, `finish()`. Draws only on a terminal (and never with
    `enabled=False`, which `--json` passes), at most ~10 times a second."""

    def __init__(self, label: str = "variants", stream: TextIO | None = None, enabled: bool | None = None,
                 width: int = 28):
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.label = label
        self.width = width
        self.total = 0
        self.done = 0
        self._t0 = time.perf_counter()
        self._last_draw = 0.0
        self._drawn = False

    def start(self, total: int, label: str | None = None) -> None:
        self.total = total
        self.done = 0
        if label is not None:
            self.label = label
        self._t0 = time.perf_counter()
        self._draw(force=True)

    def advance(self, n: int = 1) -> None:
        self.done += n
        self._draw(force=self.done >= self.total)

    def finish(self) -> None:
        if self.enabled and self._drawn:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        self._drawn = False

    def line(self) -> str:
        """The bar as text (what is drawn), e.g. `variants [#####.....] 32/64  5.1/s  ETA 6s`."""
        total = max(self.total, 1)
        frac = min(1.0, self.done / total)
        filled = int(round(frac * self.width))
        elapsed = time.perf_counter() - self._t0
        rate = self.done / elapsed if elapsed > 0 and self.done else 0.0
        if self.done >= self.total:
            eta = f"in {_fmt_s(elapsed)}"
        elif rate > 0:
            eta = f"ETA {_fmt_s((self.total - self.done) / rate)}"
        else:
            eta = "ETA --"
        return (f"{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total}"
                f"  {rate:.1f}/s  {eta}")

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last_draw < 0.1:
            return
        self._last_draw = now
        # \r + clear-to-end-of-line: redraw in place without leaving a longer old tail behind
        self.stream.write("\r" + self.line() + "\x1b[K")
        self.stream.flush()
        self._drawn = True


def _fmt_s(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f}s" if seconds >= 10 else f"{seconds:.1f}s"
    m, s = divmod(int(seconds), 60)
    return f"{m}m{s:02d}s"
