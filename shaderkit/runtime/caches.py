"""What the GL and WebGPU runtimes keep between runs, bounded: `ByteLru`, `Owners`, `empty_outputs`.

- `ByteLru`: driver objects (programs, pipelines, render targets, input textures, buffers,
  uploaded textures) by key, each with the bytes it holds and how to release it. `trim()` (at
  the end of every run, never in the middle of one: what a run holds is never released under
  it) releases the least recently used entries until the total is within the limit.
- `Owners`: the IR programs whose compiled objects are cached. When a program (an `Effect`'s)
  is garbage-collected, a `weakref.finalize` queues its token; the runtime drains the queue on
  its own thread and releases every entry that no live program still owns.

The limit: `SHADERKIT_RUNTIME_CACHE_MB` (default 256 MB) per runtime, or `set_cache_limit()` on
`shaderkit.runtime.gl` / `shaderkit.runtime.webgpu`. Programs and pipelines are counted at a
measured 1.5 MB each (the driver's memory for a compiled program, 1.1 - 1.6 MB on llvmpipe /
lavapipe); textures, targets and buffers at their texel and byte sizes.
"""

from __future__ import annotations

import os
import weakref
from collections import OrderedDict, deque
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["PROGRAM_BYTES", "ByteLru", "Owners", "default_limit", "empty_outputs"]

PROGRAM_BYTES = 1_500_000  # measured driver memory of one compiled program or pipeline
_DEFAULT_MB = 256


def default_limit() -> int:
    """The cache limit in bytes: `SHADERKIT_RUNTIME_CACHE_MB` or 256 MB."""
    raw = os.environ.get("SHADERKIT_RUNTIME_CACHE_MB", "")
    try:
        mb = float(raw) if raw.strip() else _DEFAULT_MB
    except ValueError:
        mb = _DEFAULT_MB  # a malformed setting must not make the runtime unusable
    return max(0, int(mb * 1_000_000))


@dataclass
class _Entry:
    value: Any
    nbytes: int
    release: Callable[[Any], None]
    kind: str
    owners: set[int] = field(default_factory=set)


class ByteLru:
    """Keyed driver objects, least recently used first, bounded by bytes at `trim()`."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.total = 0
        self._entries: OrderedDict[Hashable, _Entry] = OrderedDict()

    def get(self, key: Hashable, owner: int | None = None) -> Any:
        e = self._entries.get(key)
        if e is None:
            return None
        self._entries.move_to_end(key)
        if owner is not None:
            e.owners.add(owner)
        return e.value

    def put(self, key: Hashable, value: Any, nbytes: int, release: Callable[[Any], None], kind: str,
            owner: int | None = None) -> Any:
        self.discard(key)
        self._entries[key] = _Entry(value, int(nbytes), release, kind, {owner} if owner is not None else set())
        self.total += int(nbytes)
        return value

    def discard(self, key: Hashable) -> None:
        e = self._entries.pop(key, None)
        if e is not None:
            self.total -= e.nbytes
            e.release(e.value)

    def trim(self) -> None:
        while self.total > self.limit and self._entries:
            key = next(iter(self._entries))
            self.discard(key)

    def forget_owner(self, owner: int) -> None:
        """Drop `owner` from every entry; release the entries it was the last owner of."""
        for key in [k for k, e in self._entries.items() if owner in e.owners]:
            e = self._entries[key]
            e.owners.discard(owner)
            if not e.owners:
                self.discard(key)

    def clear(self) -> None:
        for key in list(self._entries):
            self.discard(key)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for e in self._entries.values():
            out[e.kind] = out.get(e.kind, 0) + 1
        return out

    def values(self, kind: str) -> list[Any]:
        return [e.value for e in self._entries.values() if e.kind == kind]


class Owners:
    """A token per live IR program, queued for release when the program is collected.

    Programs are unhashable dataclasses, so they are tracked by `id()` with a weak reference
    (a recycled id is never taken for the old program). The finalizer only appends to a deque
    (safe from any thread, and from inside a garbage collection during a run); `drain()` runs
    on the runtime's own thread."""

    def __init__(self) -> None:
        self._live: dict[int, tuple[weakref.ref, int]] = {}
        self._dead: deque[int] = deque()
        self._next = 0
        self.on_dead: Callable[[], None] | None = None  # e.g. wake the GL thread to drain

    def token(self, program: Any) -> int:
        hit = self._live.get(id(program))
        if hit is not None and hit[0]() is program:
            return hit[1]
        self._next += 1
        tok = self._next
        self._live[id(program)] = (weakref.ref(program), tok)
        fin = weakref.finalize(program, self._collected, id(program), tok)
        fin.atexit = False  # nothing to release at interpreter exit: the process frees it all
        return tok

    def _collected(self, pid: int, tok: int) -> None:
        hit = self._live.get(pid)
        if hit is not None and hit[1] == tok:
            del self._live[pid]
        self._dead.append(tok)
        if self.on_dead is not None:
            self.on_dead()

    def drain(self) -> Iterable[int]:
        while self._dead:
            yield self._dead.popleft()

    def live(self) -> int:
        return len(self._live)


def empty_outputs(prep: Any) -> dict[str, np.ndarray]:
    """A 0-invocation run's outputs, shaped and typed as the NumPy runner's (`lead` with a 0 in
    it, then each output's component shape): no driver is asked to draw or dispatch nothing
    (wgpu aborts the process on a 0-sized dispatch or buffer binding)."""
    kinds = {"float": np.float32, "int": np.int32, "uint": np.uint32, "bool": np.bool_}
    out: dict[str, np.ndarray] = {}
    for name, spec in prep.iface.outputs.items():
        if name == "discarded":
            out[name] = prep.shape_output(name, np.zeros((0,), np.bool_))
            continue
        shape = tuple(spec["shape"]) or (1,)
        out[name] = prep.shape_output(name, np.zeros((0,) + shape, kinds[spec["kind"]]))
    return out
