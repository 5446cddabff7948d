"""The renderers' one lifecycle (`shaderkit.render.renderer`): both satisfy `Renderer`, start
-> prepare -> frame -> release the same way, a failure while preparing releases what was made,
a released renderer says so, and `make_renderer` picks by name."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit.diagnostics import ShaderkitError
from shaderkit.render.model import TextureSource
from shaderkit.render.renderer import Renderer, RendererBase, make_renderer, renderer_class
from shaderkit.render.scene import parse_scene
from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])  # before any adapter: wgpu's GL adapter breaks moderngl

ROOT = Path(__file__).resolve().parent.parent
SCENE = """\
[render]
msaa = 0
[camera]
position = [0, 0.5, 3]
[[lights]]
position = [1, 2, 3]
[[targets]]
name = "cam"
width = 16
height = 16
[[passes]]
name = "film"
target = "cam"
[[passes]]
name = "main"
[[objects]]
name = "ball"
mesh = "sphere"
effect = "library/standard.py"
"""


def scene():
    return parse_scene(SCENE, str(ROOT / "lab.toml"))


def make(backend: str, cls: type | None = None, sc=None):
    cls = cls or renderer_class(backend)
    try:
        return cls(sc or scene(), (24, 16))
    except RuntimeError as exc:  # GlUnavailable / WebGpuUnavailable: no driver here
        if "released" in str(exc):
            raise
        missing(str(exc))


@pytest.mark.parametrize("backend", ["gl", "wgsl"])
def test_both_renderers_have_one_lifecycle(backend: str) -> None:
    r = make(backend)
    assert isinstance(r, Renderer) and isinstance(r, RendererBase) and r.backend == backend
    with r:
        pic = r.frame(0.0)
        assert pic.shape == (16, 24, 4) and pic.dtype == np.uint8 and pic[..., 3].max() == 255
        assert r.read_target("cam").shape == (16, 16, 4)
        with pytest.raises(KeyError, match="targets: cam"):
            r.read_target("nope")
        assert r.describe().startswith({"gl": "OpenGL: ", "wgsl": "WebGPU: "}[backend])
        times = r.profile(0.0)
        assert {"film", "main", "read back"} <= set(times) and all(v >= 0.0 for v in times.values())
    for call in (lambda: r.frame(0.0), lambda: r.read_target("cam"), r.describe, lambda: r.profile(0.0)):
        with pytest.raises(RuntimeError, match="renderer was released"):
            call()
    r.release()  # twice is fine


@pytest.mark.parametrize("backend", ["gl", "wgsl"])
def test_a_failure_while_preparing_releases_what_was_made(backend: str) -> None:
    closed = []

    class Recording(renderer_class(backend)):  # type: ignore[misc, valid-type]
        def close(self) -> None:
            closed.append(self.backend)
            super().close()

    sc = scene()
    big = np.zeros((1, 40000, 3), np.float32)  # past every driver's texture limit
    sc.objects[0].textures["albedo_map"] = TextureSource("image", "huge.png", big)
    with pytest.raises(ShaderkitError, match="huge.png"):
        make(backend, Recording, sc)
    assert closed == [backend]


def test_make_renderer_by_name_and_alias() -> None:
    assert renderer_class("opengl") is renderer_class("gl")
    assert renderer_class("WebGPU") is renderer_class("wgsl")
    with pytest.raises(ValueError, match="gl or wgsl"):
        make_renderer(scene(), (8, 8), "vulkan")
