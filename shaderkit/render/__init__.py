"""Scene rendering: TOML scene files drawn with the library's effects on OpenGL or WebGPU.

`load_scene(path)` checks a scene (every mistake at its key and line); `GlRenderer` /
`WgpuRenderer` draw its frames, both with `shaderkit.render.renderer`'s lifecycle (`Renderer`,
`make_renderer(scene, size, backend)`); `shaderkit render` is the command line. See docs/render.md.

Nothing is imported eagerly: `shaderkit compile` should not pay for the renderer. The command
line is `shaderkit.commands.render`.
"""

from __future__ import annotations

from typing import Any

__all__ = ["GlRenderer", "Renderer", "Scene", "WgpuRenderer", "load_scene", "make_renderer", "parse_scene",
           "render_frames"]

_HOME = {"GlRenderer": "gl", "WgpuRenderer": "webgpu", "Scene": "model", "load_scene": "scene", "parse_scene": "scene",
         "Renderer": "renderer", "make_renderer": "renderer", "render_frames": "frames"}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        import importlib

        return getattr(importlib.import_module(f"shaderkit.render.{_HOME[name]}"), name)
    raise AttributeError(name)
