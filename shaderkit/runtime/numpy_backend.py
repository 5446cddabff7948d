"""The NumPy reference runtime as a `RuntimeBackend` (`Effect.run(backend="numpy")`).

It runs the module the NumPy backend emitted for the program (`Effect.numpy_module()`, or one
emitted and loaded here once per live IR program), through `run_numpy`. Always available; no
device, so no device limits.
"""

from __future__ import annotations

import threading
import types
import weakref
from collections.abc import Mapping
from typing import Any

import numpy as np

from shaderkit.runtime.backend import STAGES
from shaderkit.runtime.limits import DeviceLimits
from shaderkit.runtime.numpy_runner import load_module, run_numpy

__all__ = ["BACKEND", "NumpyBackend"]


class NumpyBackend:
    name = "numpy"
    target = "numpy"
    stages = STAGES

    def __init__(self) -> None:
        self._modules: dict[int, tuple[weakref.ref, types.ModuleType]] = {}
        self._lock = threading.Lock()

    def available(self) -> bool:
        return True

    def unavailable_reason(self) -> str | None:
        return None

    def describe(self) -> str:
        return f"NumPy {np.__version__} (reference)"

    def limits(self) -> DeviceLimits | None:
        return None

    def module(self, program: Any) -> types.ModuleType:
        """The emitted NumPy module of `program` (an `Effect`, or an IR `Program`)."""
        if hasattr(program, "numpy_module"):
            return program.numpy_module()
        with self._lock:
            hit = self._modules.get(id(program))
            if hit is not None and hit[0]() is program:
                return hit[1]
        from shaderkit.emit import emit_target

        name = f"shaderkit_effect_{program.effect}_{id(program):x}"
        mod = load_module(emit_target(program, "numpy")[0].emitted, name)
        with self._lock:
            self._modules[id(program)] = (weakref.ref(program, self._forget(id(program))), mod)
        return mod

    def _forget(self, pid: int) -> Any:
        def gone(ref: weakref.ref) -> None:
            hit = self._modules.get(pid)
            if hit is not None and hit[0] is ref:
                del self._modules[pid]

        return gone

    def run(self, program: Any, entry: str, inputs: Mapping[str, Any] | None = None,
            uniforms: Mapping[str, Any] | None = None, textures: Mapping[str, Any] | None = None,
            grid: tuple[int, ...] | None = None) -> dict[str, np.ndarray]:
        return run_numpy(self.module(program), entry, inputs, uniforms, textures, grid)  # type: ignore[arg-type]


BACKEND = NumpyBackend()
