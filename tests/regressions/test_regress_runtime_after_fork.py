"""Regression: a fork()ed child of a process that used the runtimes hangs.

Found by: this branch's own test run (tests/test_hostile.py's bounded compiles, forked, timed
out after the runtime tests had run in the same pytest process).
Bug: resetting the runtimes' state in the child dropped the parent's wgpu / moderngl objects,
whose destructors called into driver state whose locks belonged to threads that do not exist
in the child: a hang. A GL run in such a child also hangs in llvmpipe's first upload.
What must hold: after GL and WebGPU runs in the parent, a forked child collects garbage and
compiles an effect promptly, and a GL or WebGPU run there raises `GlUnavailable` /
`WebGpuUnavailable` saying why, instead of hanging.
"""

from __future__ import annotations

import multiprocessing
import os

from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])


def _child(conn, inputs, textures) -> None:
    import gc

    from test_runtime_gl import probe

    from shaderkit.runtime import gl, webgpu

    gc.collect()  # the parent's runtime objects must not be released here
    e = probe()  # a compile works
    said = []
    for run, error in ((gl.run_gl, gl.GlUnavailable), (webgpu.run_webgpu, webgpu.WebGpuUnavailable)):
        try:
            run(e, "fs", inputs, textures=textures)
            said.append("ran")
        except error as exc:
            said.append(str(exc))
    conn.send(said)


def test_a_forked_child_neither_hangs_nor_uses_the_parents_driver() -> None:
    from test_runtime_gl import fragment_inputs, probe, textures_of

    from shaderkit.runtime import gl, webgpu

    for mod in (gl, webgpu):
        reason = mod.unavailable_reason()
        if reason is not None:
            missing(reason)
    e = probe()
    inp, tex = fragment_inputs(8, 8), textures_of(e, "fs")
    gl.run_gl(e, "fs", inp, textures=tex)
    webgpu.run_webgpu(e, "fs", inp, textures=tex)
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(child, inp, tex))
    p.start()
    child.close()
    try:
        assert parent.poll(60), "the forked child hung"
        said = parent.recv()
    finally:
        p.join(5)
        if p.is_alive():
            p.kill()
            p.join()
    assert len(said) == 2 and all("fork" in s for s in said), said
