"""One lifecycle for the renderers: `Renderer` (what a caller may use), `RendererBase` (the
shared body), `make_renderer` (by backend name).

Every renderer goes through the same steps, in `RendererBase`:

- **start** (`start`): its own context / device, or the runtime's `...Unavailable` with
  nothing made;
- **prepare** (`prepare`, inside `current()`): render targets, programs / pipelines, meshes
  and images made up front, so `frame()` only draws; a failure here (a texture over the
  device's limit, a driver error) releases everything made so far before it propagates;
- **frame / read_target / describe**, each inside `current()`;
- **release** (`close`, once; also on `with` exit): afterwards every call raises
  `RuntimeError` saying the renderer was released, instead of a driver error.

`current()` is where context preservation lives: the GL renderer makes its context current
around each call and puts back whatever the calling thread had current
(`shaderkit.runtime.gl.preserve_current_context`); WebGPU has no current context, so nothing.
"""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Iterator
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = ["RENDERERS", "Renderer", "RendererBase", "make_renderer", "renderer_class"]


@runtime_checkable
class Renderer(Protocol):
    backend: str  # "gl" | "wgsl"
    scene: Any
    size: tuple[int, int]

    def frame(self, t: float) -> np.ndarray: ...

    def read_target(self, name: str) -> np.ndarray: ...

    def describe(self) -> str: ...

    def profile(self, t: float) -> dict[str, float]: ...

    def release(self) -> None: ...

    def __enter__(self) -> Renderer: ...

    def __exit__(self, *exc: object) -> None: ...


class RendererBase:
    """The shared lifecycle; subclasses fill in `start`, `prepare`, `draw_frame`, `read`,
    `device_line`, `close` (and `current` where a context must be current)."""

    backend: ClassVar[str]
    title: ClassVar[str]  # "OpenGL", "WebGPU": for messages

    def __init__(self, scene: Any, size: tuple[int, int], msaa: int | None = None):
        self.scene, self.size = scene, size
        self._open = False
        self.start(scene.settings.msaa if msaa is None else msaa)
        self._open = True
        try:
            with self.current():
                self.prepare()
        except BaseException:  # nothing of a half-made renderer is left behind
            self.release()
            raise

    # -- hooks

    def start(self, msaa: int) -> None:
        """Make the context / device (raise the runtime's Unavailable error, nothing made)."""
        raise NotImplementedError

    def prepare(self) -> None:
        """Make targets, programs, meshes and images up front (inside `current()`)."""
        raise NotImplementedError

    def current(self) -> contextlib.AbstractContextManager[Any]:
        """What must hold around every call that touches the device."""
        return contextlib.nullcontext()

    def draw_frame(self, t: float) -> np.ndarray:
        raise NotImplementedError

    def read(self, name: str) -> np.ndarray:
        raise NotImplementedError

    def device_line(self) -> str:
        raise NotImplementedError

    def close(self) -> None:
        """Release the context / device objects (called once)."""
        raise NotImplementedError

    # -- shared

    def _require_open(self) -> None:
        if not self._open:
            raise RuntimeError(f"this {self.title} renderer was released; make a new one")

    @contextlib.contextmanager
    def _using(self) -> Iterator[None]:
        self._require_open()
        with self.current():
            yield

    def frame(self, t: float) -> np.ndarray:
        """The screen at time `t`: `(H, W, 4)` uint8, row 0 at the bottom."""
        with self._using():
            return self.draw_frame(t)

    def read_target(self, name: str) -> np.ndarray:
        """The latest finished picture of target `name`, `(H, W, 4)` float32, row 0 at the bottom."""
        if name not in self.scene.targets:
            raise KeyError(f"no render target {name!r} (targets: {', '.join(self.scene.targets) or 'none'})")
        with self._using():
            return self.read(name)

    def describe(self) -> str:
        with self._using():
            return self.device_line()

    def profile(self, t: float) -> dict[str, float]:
        """Seconds per pass of one frame (GL: per draw too, as "pass/object"), and "read back"."""
        raise NotImplementedError

    def release(self) -> None:
        """Release everything this renderer made (idempotent)."""
        if self._open:
            self._open = False
            self.close()

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


# backend name (and the names the command line accepts for it) -> "module:class"
RENDERERS: dict[str, str] = {"gl": "shaderkit.render.gl:GlRenderer", "wgsl": "shaderkit.render.webgpu:WgpuRenderer"}
ALIASES = {"gl": "gl", "opengl": "gl", "glsl": "gl", "wgsl": "wgsl", "webgpu": "wgsl", "wgpu": "wgsl"}


def renderer_class(backend: str) -> type[RendererBase]:
    """The renderer class for `backend` ("gl" or "wgsl", or an alias: opengl, glsl, webgpu, wgpu)."""
    name = ALIASES.get(backend.lower()) if isinstance(backend, str) else None
    if name is None:
        raise ValueError(f"unknown renderer backend {backend!r} (use {' or '.join(RENDERERS)})")
    module, _, cls = RENDERERS[name].partition(":")
    return getattr(importlib.import_module(module), cls)


def make_renderer(scene: Any, size: tuple[int, int], backend: str, msaa: int | None = None) -> RendererBase:
    return renderer_class(backend)(scene, size, msaa)
