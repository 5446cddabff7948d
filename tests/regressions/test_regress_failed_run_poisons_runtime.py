"""Regression: a failed GL vertex run poisons every later run with the same attribute names.

Found by: issue 19 item 12.
Bug: `_buffer` released the cached attribute buffer *before* making its replacement; when the
replacement failed (a 0-vertex run: moderngl's "the buffer cannot be empty"), the released
buffer stayed cached, and every later vertex run reading that attribute failed with
`'InvalidObject' object has no attribute 'size'` for the rest of the process. The per-run
vertex array was released only on success.
What must hold: a run that fails part-way (the driver's own failure, or one injected after
uploads and allocations) leaves the runtime as it was: the next good run returns exactly the
result it returned before, on GL and on WebGPU.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])


def _runtime(name: str):
    from shaderkit.runtime import gl, webgpu

    mod = gl if name == "gl" else webgpu
    reason = mod.unavailable_reason()
    if reason is not None:
        missing(f"no {name}: {reason}")
    return mod


def _equal(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_an_empty_vertex_run_between_good_runs() -> None:
    """(WebGPU's empty runs, which aborted the process, run in a child process in
    test_regress_empty_runs.py, followed by a good run there.)"""
    from test_runtime_gl import probe, vertex_inputs

    run = _runtime("gl").run_gl
    e, inp = probe(), vertex_inputs()
    ref = run(e, "vs", inp)
    empty = run(e, "vs", {k: v[:0] for k, v in inp.items()})
    assert empty["position"].shape == (0, 4)
    _equal(run(e, "vs", inp), ref)


class Injected(RuntimeError):
    pass


def _fail_on_call(real, at: int):
    calls = {"n": 0}

    def wrapper(*args, **kw):
        calls["n"] += 1
        if calls["n"] == at:
            raise Injected("failure injected part-way through a run")
        return real(*args, **kw)

    return wrapper


def test_gl_runs_that_fail_part_way(monkeypatch) -> None:
    from test_runtime_gl import fragment_inputs, probe, textures_of, vertex_inputs

    gl = _runtime("gl")
    e = probe()
    frag, tex, vert = fragment_inputs(10, 14), textures_of(e, "fs"), vertex_inputs(123)
    ref_f, ref_v = gl.run_gl(e, "fs", frag, textures=tex), gl.run_gl(e, "vs", vert)
    # fragment: after the program, its textures and the first input texture are in place
    monkeypatch.setattr(gl, "_pad4", _fail_on_call(gl._pad4, 2))
    with pytest.raises(Injected):
        gl.run_gl(e, "fs", fragment_inputs(6, 4), textures=tex)  # a new size: new target, inputs
    monkeypatch.undo()
    _equal(gl.run_gl(e, "fs", frag, textures=tex), ref_f)
    # vertex: after the attribute buffers and the run's vertex array are made
    monkeypatch.setattr(gl, "_scratch_target", _fail_on_call(gl._scratch_target, 1))
    with pytest.raises(Injected):
        gl.run_gl(e, "vs", vertex_inputs(50))
    monkeypatch.undo()
    _equal(gl.run_gl(e, "vs", vert), ref_v)
    # the driver's own failure: a texture larger than it allows, after the program is made
    big = {k: np.zeros((1, 1, 4), np.float32) for k in tex}
    big["lin"] = np.zeros((1, 40000, 4), np.float32)
    try:
        gl.run_gl(e, "fs", frag, textures=big)
    except Exception:  # noqa: BLE001 - whatever the driver (or an up-front check) says
        pass
    _equal(gl.run_gl(e, "fs", frag, textures=tex), ref_f)


def test_webgpu_runs_that_fail_part_way(monkeypatch) -> None:
    from test_runtime_gl import fragment_inputs, probe, textures_of, vertex_inputs

    wg = _runtime("webgpu")
    e = probe()
    frag, tex, vert = fragment_inputs(10, 14), textures_of(e, "fs"), vertex_inputs(123)
    ref_f, ref_v = wg.run_webgpu(e, "fs", frag, textures=tex), wg.run_webgpu(e, "vs", vert)
    # after the draw was submitted, before its read-back
    monkeypatch.setattr(wg, "_read_texture", _fail_on_call(wg._read_texture, 1))
    with pytest.raises(Injected):
        wg.run_webgpu(e, "fs", fragment_inputs(6, 4), textures=tex)
    monkeypatch.undo()
    _equal(wg.run_webgpu(e, "fs", frag, textures=tex), ref_f)
    monkeypatch.setattr(wg, "_group0", _fail_on_call(wg._group0, 1))
    with pytest.raises(Injected):
        wg.run_webgpu(e, "vs", vertex_inputs(50))
    monkeypatch.undo()
    _equal(wg.run_webgpu(e, "vs", vert), ref_v)
