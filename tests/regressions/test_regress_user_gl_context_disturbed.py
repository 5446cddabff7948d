"""Regression: a shaderkit GL run leaves the user's own moderngl context non-current.

Found by: issue 19 item 5 / issue 21 item 2 (a hand-written kernel gave max error 0.97 after
one shaderkit call).
Bug: `run_gl` created its context (which makes it current) before saving the current one, and
moderngl's `with ctx:` makes *no* context current on exit; the user's next draw in their own
context then ran with no context (or shaderkit's) current and read back garbage. The renderer
(`GlRenderer`) did the same on creation and after every frame.
What must hold: a user's standalone context, used as a plain current context (no `with`),
draws a known kernel with exactly the same pixels before and after a shaderkit GL run, a
WebGPU run and a renderer's frame, and a threaded shaderkit run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

KERNEL_VS = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""
KERNEL_FS = """#version 330 core
uniform float gain;
out vec4 color;
void main() { color = vec4(gl_FragCoord.x / 16.0, gl_FragCoord.y / 8.0, gain, 1.0); }
"""


class UserKernel:
    """What a user writes: their own standalone context, current since its creation."""

    def __init__(self) -> None:
        import moderngl

        self.ctx = moderngl.create_context(standalone=True, backend="egl")
        self.prog = self.ctx.program(vertex_shader=KERNEL_VS, fragment_shader=KERNEL_FS)
        self.prog["gain"].value = 0.75
        self.vao = self.ctx.vertex_array(self.prog, [])
        self.fbo = self.ctx.framebuffer(color_attachments=[self.ctx.texture((16, 8), 4, dtype="f4")])

    def draw(self) -> np.ndarray:
        import moderngl

        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0)
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        return np.frombuffer(self.fbo.read(components=4, dtype="f4"), np.float32).reshape(8, 16, 4).copy()

    def release(self) -> None:
        self.ctx.release()


def expected() -> np.ndarray:
    ys, xs = np.mgrid[0:8, 0:16].astype(np.float32)
    return np.stack([(xs + 0.5) / 16, (ys + 0.5) / 8, np.full_like(xs, 0.75), np.ones_like(xs)], -1)


@pytest.fixture(scope="module")
def gl():
    from shaderkit.runtime import gl

    reason = gl.unavailable_reason()
    if reason is not None:
        missing(f"no OpenGL context: {reason}")
    return gl


def _crt_run():
    from test_runtime_gl import fragment_inputs, probe, textures_of

    e = probe()
    return e, (lambda run: run(e, "fs", fragment_inputs(8, 8), textures=textures_of(e, "fs")))


def test_a_user_context_draws_the_same_before_and_after_a_gl_run(gl) -> None:
    user = UserKernel()  # created *before* the runtime's first run in this process, or after
    try:
        np.testing.assert_array_equal(user.draw(), expected())
        _, run = _crt_run()
        run(gl.run_gl)
        np.testing.assert_array_equal(user.draw(), expected())
        run(gl.run_gl)
        run(gl.run_gl)
        np.testing.assert_array_equal(user.draw(), expected())
    finally:
        user.release()


FRESH = """
import sys
import numpy as np
sys.path[:0] = [TESTS, str(__import__("pathlib").Path(TESTS) / "regressions")]
from shaderkit.validate import naga
naga.configure_backends(["Vulkan"])
from test_regress_user_gl_context_disturbed import UserKernel, _crt_run, expected
from shaderkit.runtime import gl
user = UserKernel()  # the user's context exists before shaderkit's first GL call
before = user.draw()
_, run = _crt_run()
run(gl.run_gl)  # creates the runtime's context
after = user.draw()
print(float(np.abs(before - expected()).max()), float(np.abs(after - expected()).max()))
"""


def test_a_fresh_process_user_context_survives_the_runtimes_first_call(gl) -> None:
    """The runtime's first call creates its context: in a process where the user's context
    already exists, that creation must not take the user's thread over."""
    tests = str(Path(__file__).resolve().parent.parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([tests, *sys.path])}  # the shaderkit this test runs
    out = subprocess.run([sys.executable, "-c", f"TESTS = {tests!r}\n" + FRESH], capture_output=True,
                         text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    before, after = (float(x) for x in out.stdout.split())
    assert before == 0.0 and after == 0.0, out.stdout


def test_a_user_context_draws_the_same_after_a_threaded_gl_run(gl) -> None:
    user = UserKernel()
    try:
        _, run = _crt_run()
        t = threading.Thread(target=run, args=(gl.run_gl,))
        t.start()
        t.join()
        np.testing.assert_array_equal(user.draw(), expected())
    finally:
        user.release()


def test_a_user_context_draws_the_same_after_a_webgpu_run(gl) -> None:
    from shaderkit.runtime import webgpu

    reason = webgpu.unavailable_reason()
    if reason is not None:
        missing(f"no WebGPU adapter: {reason}")
    user = UserKernel()
    try:
        np.testing.assert_array_equal(user.draw(), expected())
        _, run = _crt_run()
        run(webgpu.run_webgpu)
        np.testing.assert_array_equal(user.draw(), expected())
    finally:
        user.release()


def test_the_user_context_stays_current_through_a_renderer(gl) -> None:
    from test_render_gl import MIRROR, ROOT

    from shaderkit.render.gl import GlRenderer
    from shaderkit.render.scene import parse_scene

    user = UserKernel()
    try:
        scene = parse_scene(MIRROR, ROOT / "mirror.toml")
        with GlRenderer(scene, (16, 16)) as r:  # creating it made its context current
            np.testing.assert_array_equal(user.draw(), expected())
            r.frame(0.0)
            np.testing.assert_array_equal(user.draw(), expected())
        np.testing.assert_array_equal(user.draw(), expected())
    finally:
        user.release()
