"""One protocol for the runtimes that `Effect.run(backend=...)` dispatches through.

`RuntimeBackend` is what every runtime offers: its `name` (the `backend=` string), the
emitted `target` it runs, the `stages` it has, `available()` / `unavailable_reason()`,
`describe()`, `limits()` (None where the device has none: NumPy) and `run(...)` with the
arguments and result of `run_numpy` (docs/runtime.md). `DeviceBackend` is the shared body of
the GPU runtimes (OpenGL, WebGPU): the availability reason, the describe line, the cache
knobs, fork handling and one call order for every run:

    check arguments (`prepare`) -> stage refused? -> device limits (read once; textures
    refused) -> empty run (no driver asked to draw nothing) -> serialised: the runtime's own
    run, then trim the caches

A runtime fills in the few hooks (`serial`, `start`, `device_line`, `device_limits`,
`run_prepared`, `state`, `new_state`), and one `register()` call makes it reachable by name:
a new runtime (e.g. SPIR-V on wgpu) is one class and one registration. The built-in ones are
registered by module path, so naming `"numpy"` never imports moderngl or wgpu.
"""

from __future__ import annotations

import importlib
import threading
import warnings
from collections.abc import Callable, Iterable, Mapping
from typing import Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np

from shaderkit.runtime.caches import empty_outputs
from shaderkit.runtime.inputs import prepare
from shaderkit.runtime.limits import (
    ALWAYS_FITS,
    DeviceLimits,
    ShaderLimitWarning,
    check_textures,
    texture_sizes,
    too_large,
)

__all__ = ["DeviceBackend", "RuntimeBackend", "backend_names", "device_limits", "get_backend", "register", "unregister",
           "warn_texture_limits"]

T = TypeVar("T")
STAGES = ("vertex", "fragment", "compute")


@runtime_checkable
class RuntimeBackend(Protocol):
    """What `Effect.run(backend=name)` needs of a runtime."""

    name: str  # the `backend=` string: "numpy", "glsl", "wgsl"
    target: str  # the emitted target it runs ("numpy", "glsl330", "wgsl")
    stages: tuple[str, ...]  # the entry-point stages it can run

    def available(self) -> bool: ...

    def unavailable_reason(self) -> str | None: ...

    def describe(self) -> str: ...

    def limits(self) -> DeviceLimits | None: ...

    def run(self, program: Any, entry: str, inputs: Mapping[str, Any] | None = None,
            uniforms: Mapping[str, Any] | None = None, textures: Mapping[str, Any] | None = None,
            grid: tuple[int, ...] | None = None) -> dict[str, np.ndarray]: ...


# ---------------------------------------------------------------------------------------------
# Registry

# name -> the backend, or "module:attribute" where it lives until first asked for
_REGISTRY: dict[str, RuntimeBackend | str] = {
    "numpy": "shaderkit.runtime.numpy_backend:BACKEND",
    "glsl": "shaderkit.runtime.gl:BACKEND",
    "wgsl": "shaderkit.runtime.webgpu:BACKEND",
}
_REGISTRY_LOCK = threading.Lock()


def register(backend: RuntimeBackend | str, name: str | None = None) -> None:
    """Make `backend` (an object, or "module:attribute" loaded on first use) reachable as
    `Effect.run(backend=name)`; `name` defaults to the object's own `name`."""
    if name is None:
        if isinstance(backend, str):
            raise ValueError("register: a backend given by module path needs a name")
        name = backend.name
    if not isinstance(name, str) or not name:
        raise ValueError(f"register: the name must be a non-empty string, got {name!r}")
    if not isinstance(backend, str) and not isinstance(backend, RuntimeBackend):
        raise TypeError(f"register: {backend!r} does not satisfy RuntimeBackend "
                        "(name, target, stages, available, unavailable_reason, describe, limits, run)")
    with _REGISTRY_LOCK:
        _REGISTRY[name] = backend


def unregister(name: str) -> None:
    """Remove the backend registered as `name` (KeyError when none is)."""
    with _REGISTRY_LOCK:
        del _REGISTRY[name]


def backend_names() -> list[str]:
    """The registered backend names, in registration order."""
    return list(_REGISTRY)


def get_backend(name: Any) -> RuntimeBackend:
    """The backend registered as `name`; `ShaderInputError` listing the registered names for
    anything else (an unknown name, a non-string)."""
    hit = _REGISTRY.get(name) if isinstance(name, str) else None
    if hit is None:
        from shaderkit.runtime.npshader import ShaderInputError

        names = backend_names()
        listed = ", ".join(repr(n) for n in names[:-1]) + f" or {names[-1]!r}" if len(names) > 1 else repr(names[0])
        raise ShaderInputError(f"backend must be {listed}, got {name!r}")
    if isinstance(hit, str):
        module, _, attr = hit.partition(":")
        loaded: RuntimeBackend = getattr(importlib.import_module(module), attr)
        with _REGISTRY_LOCK:
            if _REGISTRY.get(name) == hit:  # not replaced meanwhile
                _REGISTRY[name] = loaded
        return loaded
    return hit


# ---------------------------------------------------------------------------------------------
# The GPU runtimes' shared body


class DeviceBackend:
    """A runtime on a driver: one context / device per process, serialised work, byte-bounded
    caches (`state().cache`, a `ByteLru`; `state().owners`, an `Owners`).

    The state object the hooks return has `cache`, `owners`, `error` (why the runtime can't
    start, remembered), `limits` (the device's, once read) and `started()`."""

    name: ClassVar[str]
    target: ClassVar[str]
    stages: ClassVar[tuple[str, ...]] = STAGES
    title: ClassVar[str]  # "OpenGL", "WebGPU": for messages
    unavailable: ClassVar[type[RuntimeError]]  # raised when the runtime can't start or run a stage
    cache_kinds: ClassVar[tuple[str, ...]] = ()  # cache_stats() reports each, 0 when absent
    fork_why: ClassVar[str] = "its threads don't survive a fork"

    def __init__(self) -> None:
        self._forked_away: list[Any] = []  # a parent's states: referenced, never released

    # -- hooks (each called inside `serial` unless it says otherwise)

    def serial(self, fn: Callable[..., T], *args: Any) -> T:
        """`fn(*args)` with this runtime's work serialised (an owner thread, a lock), after
        releasing what garbage-collected programs left. Called from any thread."""
        raise NotImplementedError

    def state(self) -> Any:
        """The process's runtime state (called from any thread)."""
        raise NotImplementedError

    def new_state(self) -> Any:
        """A fresh state installed as the process's (after a fork); returns it."""
        raise NotImplementedError

    def start(self) -> None:
        """Make the context / device if not made; raise `unavailable` saying why not."""
        raise NotImplementedError

    def device_line(self) -> str:
        """The describe() line, device started."""
        raise NotImplementedError

    def device_limits(self) -> DeviceLimits:
        """The device's limits, device started."""
        raise NotImplementedError

    def stage_refusal(self, stage: str) -> str | None:
        """Why this runtime can't run `stage` (None: it can). Called before anything runs."""
        return None if stage in self.stages else f"{self.target} has no {stage} stage"

    def run_prepared(self, program: Any, prep: Any, lim: DeviceLimits) -> dict[str, np.ndarray]:
        """Run a checked, non-empty call (device started, textures within the limits)."""
        raise NotImplementedError

    def after_failure(self) -> None:
        """Clean up after a run that raised (e.g. clear the GL error flag)."""

    def extra_stats(self) -> dict[str, int]:
        return {}

    # -- shared

    def _reason(self) -> str | None:
        try:
            self.start()
        except self.unavailable as exc:
            return str(exc)
        return None

    def unavailable_reason(self) -> str | None:
        """None when the runtime can start here, else why not (for skips)."""
        return self.serial(self._reason)

    def available(self) -> bool:
        return self.unavailable_reason() is None

    def _describe(self) -> str:
        self.start()
        return self.device_line()

    def describe(self) -> str:
        return self.serial(self._describe)

    def limits_now(self) -> DeviceLimits:
        """The device's limits, read once per state (inside `serial`)."""
        st = self.state()
        if st.limits is None:
            self.start()
            st.limits = self.device_limits()
        return st.limits

    def limits(self) -> DeviceLimits:
        """The device's size limits (`shaderkit.runtime.limits`)."""
        lim = self.state().limits
        return lim if lim is not None else self.serial(self.limits_now)

    def set_cache_limit(self, nbytes: int) -> int:
        """Bound what the runtime keeps between runs to `nbytes` (enforced at once and at the
        end of every run, least recently used first); returns the previous limit."""
        if isinstance(nbytes, bool) or not isinstance(nbytes, int) or nbytes < 0:
            raise ValueError(f"set_cache_limit: nbytes must be an int >= 0, got {nbytes!r}")

        def job() -> int:
            cache = self.state().cache
            old, cache.limit = cache.limit, nbytes
            cache.trim()
            return old

        return self.serial(job)

    def cache_stats(self) -> dict[str, int]:
        """Entries by kind (each of `cache_kinds`), `bytes` (as counted), `limit`, `effects`
        (programs with a live token), and the runtime's own extras."""
        def job() -> dict[str, int]:
            st = self.state()
            counts = dict.fromkeys(self.cache_kinds, 0)
            counts.update(st.cache.counts())
            return {**counts, "bytes": st.cache.total, "limit": st.cache.limit, "effects": st.owners.live(),
                    **self.extra_stats()}

        return self.serial(job)

    def run(self, program: Any, entry: str, inputs: Mapping[str, Any] | None = None,
            uniforms: Mapping[str, Any] | None = None, textures: Mapping[str, Any] | None = None,
            grid: tuple[int, ...] | None = None) -> dict[str, np.ndarray]:
        """Run `entry` of `program` (an IR `Program`, or an `Effect`); the arguments and the
        result are exactly `run_numpy`'s. Bad arguments raise `ShaderInputError` before the
        device is asked anything."""
        program = getattr(program, "program", program)
        prep = prepare(program, entry, inputs, uniforms, textures, grid)
        why = self.stage_refusal(prep.iface.entry.stage.value)
        if why is not None:
            raise self.unavailable(why)
        lim = self.limits()  # starts the device; textures over its size are refused, larger runs tiled
        check_textures(texture_sizes(prep.textures), lim)
        if prep.n == 0:
            return empty_outputs(prep)  # wgpu aborts the process on a 0-sized dispatch or binding
        return self.serial(self._run, program, prep, lim)

    def _run(self, program: Any, prep: Any, lim: DeviceLimits) -> dict[str, np.ndarray]:
        try:
            return self.run_prepared(program, prep, lim)
        except BaseException:
            self.after_failure()
            raise
        finally:
            self.state().cache.trim()  # after the run: nothing it uses is released under it

    def after_fork(self) -> None:
        """In a forked child: the parent's context / device is not the child's. Start afresh,
        keeping the parent's objects referenced and never released (a destructor calling into
        the driver after a fork can hang on a lock another thread of the parent held); a
        runtime the parent had started refuses to start here, saying why."""
        old = self.state()
        self._forked_away.append(old)
        new = self.new_state()
        if old.started():
            new.error = (f"the {self.title} runtime was started in the parent before fork(); {self.fork_why}: "
                         f"run {self.title} work in a 'spawn'ed process")


# ---------------------------------------------------------------------------------------------
# The limits of the registered devices


def device_limits(backend: str) -> DeviceLimits | None:
    """The limits of the device `backend` (a registered name with a device: "glsl", "wgsl")
    runs on here, or None when that runtime can't start. Starts the runtime (a context or
    device) on first use."""
    if backend == "numpy" or backend not in backend_names():
        raise ValueError(f"device_limits: unknown backend {backend!r} (use 'glsl' or 'wgsl')")
    b = get_backend(backend)
    return b.limits() if b.available() else None


def warn_texture_limits(sizes: Mapping[str, tuple[int, int]], backends: Iterable[str] = ("glsl", "wgsl")) -> None:
    """On a NumPy run: warn (`ShaderLimitWarning`) which GPU backends here could not take a
    texture this large. Asks the devices only for textures over 4096 texels a side."""
    if not any(max(s) > ALWAYS_FITS for s in sizes.values()):
        return
    refused = []
    for b in backends:
        lim = device_limits(b)
        if lim is not None and too_large(sizes, lim.max_texture_2d):
            refused.append(f"{b} (at most {lim.max_texture_2d} texels per side on {lim.device})")
    if refused:
        big = "; ".join(too_large(sizes, ALWAYS_FITS))
        warnings.warn(f"{big}: NumPy runs it, but these backends cannot: {', '.join(refused)}",
                      ShaderLimitWarning, stacklevel=4)
