"""Keyframe tracks: a value over time, eased between keys and held at both ends.

This is what replaces the course project's coroutine that lerped `melt_var` / `melt_form`
over a duration: a track is a sorted list of `(t, value)` keys; before the first key it holds
the first value, after the last it holds the last (a finished melt stays melted), and between
two keys it interpolates component-wise with the track's easing applied to the segment's
local parameter `u` in [0, 1].
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["EASINGS", "Track"]


def _linear(u: float) -> float:
    return u


def _smoothstep(u: float) -> float:
    return u * u * (3.0 - 2.0 * u)


def _ease_in_out(u: float) -> float:
    """Cubic ease-in-out: slower start and end than smoothstep, the same midpoint."""
    return 4.0 * u * u * u if u < 0.5 else 1.0 - (-2.0 * u + 2.0) ** 3 / 2.0


def _step(u: float) -> float:
    return 0.0 if u < 1.0 else 1.0


EASINGS: dict[str, Callable[[float], float]] = {
    "linear": _linear,
    "ease_in_out": _ease_in_out,
    "smoothstep": _smoothstep,
    "step": _step,
}


@dataclass(frozen=True)
class Track:
    """Keys `(t, value)` with strictly increasing `t`; values are floats or equal-length vectors."""

    times: tuple[float, ...]
    values: tuple[np.ndarray, ...]
    ease: str = "linear"

    @classmethod
    def of(cls, keys: Sequence[tuple[float, object]], ease: str = "linear") -> Track:
        if not keys:
            raise ValueError("a track needs at least one key")
        if ease not in EASINGS:
            raise ValueError(f"unknown easing {ease!r}")
        times = tuple(float(t) for t, _ in keys)
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("key times must increase strictly")
        values = tuple(np.asarray(v, np.float64) for _, v in keys)
        if any(v.shape != values[0].shape for v in values):
            raise ValueError("every key of a track needs a value of the same shape")
        return cls(times, values, ease)

    def at(self, t: float) -> np.ndarray:
        ts = self.times
        if t <= ts[0]:
            return self.values[0].copy()
        if t >= ts[-1]:
            return self.values[-1].copy()
        i = int(np.searchsorted(ts, t, side="right")) - 1
        u = (t - ts[i]) / (ts[i + 1] - ts[i])
        w = EASINGS[self.ease](u)
        return self.values[i] + (self.values[i + 1] - self.values[i]) * w
