"""Regression: a released renderer's frame() is a raw AttributeError (GL) or silently renders
again on a half-cleared renderer (WebGPU).

Found by: issue 17 item 4 (one lifecycle for the renderers), reading the two copies.
Bug: `GlRenderer.release()` set `ctx = None`, so a later `frame()` / `read_target()` /
`describe()` died with `TypeError: 'NoneType' object does not support the context manager protocol`;
`WgpuRenderer.release()` only cleared some dicts, so `frame()` afterwards re-made pipelines
and buffers and drew as if nothing had happened.
What must hold: on both, every call after `release()` raises `RuntimeError` saying the
renderer was released, and releasing twice is harmless.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from shaderkit.render.scene import parse_scene
from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

ROOT = Path(__file__).resolve().parents[2]
SCENE = '[render]\nmsaa = 0\n[[objects]]\nmesh = "cube"\neffect = "library/standard.py"\n'


@pytest.mark.parametrize("backend", ["gl", "wgsl"])
def test_a_released_renderer_says_so(backend: str) -> None:
    if backend == "gl":
        from shaderkit.render.gl import GlRenderer as cls
    else:
        from shaderkit.render.webgpu import WgpuRenderer as cls
    try:
        r = cls(parse_scene(SCENE, str(ROOT / "s.toml")), (8, 8))
    except RuntimeError as exc:  # no driver here
        pytest.skip(str(exc))
    r.frame(0.0)
    r.release()
    for call in (lambda: r.frame(0.0), r.describe):
        with pytest.raises(RuntimeError, match="renderer was released"):
            call()
    r.release()
