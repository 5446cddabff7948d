"""`--backend wgsl`: the same scenes through WebGPU (lavapipe here) agree with OpenGL.

Both renderers execute one frame plan, so what is compared is the WGSL backend, the bind
groups built from reflection, the pipelines' render state (front_face "cw" under the WGSL
clip-space flip) and the mip blits, against the GLSL path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit.render.compare import diff_stats
from shaderkit.render.images import to_rgb8
from shaderkit.render.scene import load_scene, parse_scene

LAB = Path(__file__).resolve().parent.parent / "library" / "lab.toml"


@pytest.fixture(scope="module")
def drivers() -> None:
    from shaderkit.runtime import gl
    from shaderkit.runtime.webgpu import WebGpuUnavailable

    reason = gl.unavailable_reason()
    if reason is not None:
        missing(f"no OpenGL: {reason}")
    try:
        from shaderkit.render.webgpu import get_render_device

        get_render_device()
    except WebGpuUnavailable as exc:
        missing(f"no WebGPU: {exc}")


def both(scene, size, frames: int = 1, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    from shaderkit.render.gl import GlRenderer
    from shaderkit.render.webgpu import WgpuRenderer

    t = scene.settings.time if t is None else t
    out = []
    for cls in (GlRenderer, WgpuRenderer):
        with cls(scene, size) as r:
            for _ in range(frames):
                picture = r.frame(t)
            out.append(to_rgb8(picture))
    return out[0], out[1]


def test_the_lab_through_webgpu_agrees_with_opengl(drivers):
    gl_pic, wgpu_pic = both(load_scene(LAB), (160, 90))
    st = diff_stats(gl_pic, wgpu_pic)
    # measured on llvmpipe vs lavapipe: max 9, mean 0.001 (a few edge pixels); a GPU's two
    # APIs differ more at edges and in mip selection, hence the headroom
    assert st["mean"] < 1.0, st
    assert st["over_16"] < 0.01, st


def test_feedback_and_mipmapped_targets_agree_too(drivers):
    text = """\
    [render]
    msaa = 0
    [camera]
    position = [0, 0.5, 3]
    [[lights]]
    position = [1, 2, 3]
    [[targets]]
    name = "cam"
    width = 64
    height = 64
    [[passes]]
    name = "film"
    target = "cam"
    [[passes]]
    name = "main"
    [[objects]]
    name = "ball"
    mesh = "sphere"
    translate = [0.6, 0.3, 0]
    scale = 0.4
    effect = "library/toon.py"
    [[objects]]
    name = "board"
    mesh = "plane"
    rotate = [90, 0, 0]
    translate = [-0.4, 0, -0.5]
    effect = "library/standard.py"
    textures = { albedo_map = "target:cam" }
    uniforms = { base_color = [1, 1, 1], emissive = [0.2, 0.2, 0.2] }
    """
    import textwrap

    scene = parse_scene(textwrap.dedent(text), Path("/nonexistent/board.toml"))
    assert scene.feedback == {"cam"} and scene.targets["cam"].mipmaps  # standard samples with implicit LOD
    gl_pic, wgpu_pic = both(scene, (96, 96), frames=3)
    st = diff_stats(gl_pic, wgpu_pic)
    assert st["mean"] < 1.5 and st["over_16"] < 0.02, st


def test_the_command_line_renders_with_wgsl(drivers, tmp_path: Path):
    from PIL import Image

    from shaderkit.commands import main

    out = tmp_path / "lab.png"
    assert main(["render", str(LAB), "-o", str(out), "--backend", "wgsl", "--size", "48x27", "-q"]) == 0
    with Image.open(out) as im:
        assert im.size == (48, 27) and np.asarray(im).std() > 10
