"""Regression: a 0-invocation run aborts Python on WebGPU and fails raw on GL.

Found by: issue 19 item 12.
Bug: an empty vertex batch, or a compute grid with a 0, reached wgpu as a 0-sized buffer
binding / dispatch, and wgpu-native panicked ("non-unwinding panic", SIGABRT: the whole
process died); on GL a 0-vertex run raised moderngl's raw "the buffer cannot be empty".
What must hold: empty runs return empty outputs of NumPy's shapes and dtypes on every backend
(vertex, fragment `(0, W)` / `(H, 0)` / flat, compute `(0, Y, 1)`...). The WebGPU runs happen in
a child process, so a regression shows as a failed test, not a dead pytest.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from conftest import missing

from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])


def _cases():
    from test_runtime_gl import TEXTURES, fragment_inputs, probe, textures_of, vertex_inputs

    e = probe()
    frag = fragment_inputs(8, 6)
    return e, {
        "vertex": ("vs", {k: v[:0] for k, v in vertex_inputs().items()}, {}, None),
        "fragment rows": ("fs", {k: v[:0] for k, v in frag.items()}, textures_of(e, "fs"), None),
        "fragment columns": ("fs", {k: v[:, :0] for k, v in frag.items()}, textures_of(e, "fs"), None),
        "fragment flat": ("fs", {k: v.reshape(-1, v.shape[-1])[:0] for k, v in frag.items()},
                          textures_of(e, "fs"), None),
        "compute x": ("k", None, {"lin": TEXTURES["lin"]}, (0, 4, 1)),
        "compute z": ("k", None, {"lin": TEXTURES["lin"]}, (8, 4, 0)),
    }


def _shapes(out: dict) -> dict:
    return {k: (v.shape, v.dtype.str) for k, v in out.items()}


def _numpy_shapes() -> dict:
    from test_runtime_gl import numpy_of

    from shaderkit.runtime.numpy_runner import run_numpy

    e, cases = _cases()
    mod = numpy_of(e)
    return {name: _shapes(run_numpy(mod, entry, inp, textures=tex, grid=grid))
            for name, (entry, inp, tex, grid) in cases.items()}


def test_numpy_returns_empty_outputs() -> None:
    shapes = _numpy_shapes()
    assert shapes["vertex"]["position"] == ((0, 4), "<f4") and shapes["vertex"]["id"] == ((0, 1), "<i4")
    assert shapes["fragment columns"] == {"color": ((8, 0, 4), "<f4"), "discarded": ((8, 0), "|b1")}
    assert shapes["compute x"] == {"value": ((1, 4, 0, 4), "<f4")}


def test_gl_returns_numpys_empty_outputs() -> None:
    from shaderkit.runtime import gl

    reason = gl.unavailable_reason()
    if reason is not None:
        missing(f"no OpenGL: {reason}")
    e, cases = _cases()
    ref = _numpy_shapes()
    for name, (entry, inp, tex, grid) in cases.items():
        if entry == "k":
            continue  # glsl330 has no compute stage
        assert _shapes(gl.run_gl(e, entry, inp, textures=tex, grid=grid)) == ref[name], name
    # and the runtime still runs a real batch afterwards
    from test_runtime_gl import vertex_inputs

    assert gl.run_gl(e, "vs", vertex_inputs(5))["position"].shape == (5, 4)


CHILD = """
import json, sys
sys.path[:0] = [TESTS, TESTS + "/regressions"]
from shaderkit.validate import naga
naga.configure_backends(["Vulkan"])
from shaderkit.runtime import webgpu
from test_regress_empty_runs import _cases, _shapes
reason = webgpu.unavailable_reason()
if reason is not None:
    print(json.dumps({"skip": reason}))
    sys.exit(0)
e, cases = _cases()
out = {}
for name, (entry, inp, tex, grid) in cases.items():
    out[name] = {k: [list(s), d] for k, (s, d) in _shapes(webgpu.run_webgpu(e, entry, inp, textures=tex,
                                                                               grid=grid)).items()}
    print(name, file=sys.stderr, flush=True)  # the last case reached, if the process dies
from test_runtime_gl import vertex_inputs
out["after"] = list(webgpu.run_webgpu(e, "vs", vertex_inputs(5))["position"].shape)
print(json.dumps(out))
"""


def test_webgpu_returns_numpys_empty_outputs_without_aborting() -> None:
    import json

    tests = str(Path(__file__).resolve().parent.parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([tests, *sys.path])}
    proc = subprocess.run([sys.executable, "-c", f"TESTS = {tests!r}\n" + CHILD], capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, f"exit {proc.returncode}, after: {proc.stderr.splitlines()[-3:]}"
    got = json.loads(proc.stdout.splitlines()[-1])
    if "skip" in got:
        missing(f"no WebGPU adapter: {got['skip']}")
    ref = _numpy_shapes()
    for name, shapes in ref.items():
        assert {k: (tuple(s), d) for k, (s, d) in got[name].items()} == shapes, name
    assert got["after"] == [5, 4]


def test_numpy_an_empty_fragment_grid_keeps_its_width() -> None:
    from test_runtime_gl import numpy_of, probe, textures_of

    from shaderkit.runtime.numpy_runner import run_numpy

    e, entry = probe(), "fs"
    inp = {"uv": np.zeros((0, 3, 2), np.float32), "n": np.zeros((0, 3, 3), np.float32),
           "id": np.zeros((0, 3, 1), np.int32), "tag": np.zeros((0, 3, 1), np.uint32),
           "w": np.zeros((0, 3, 1), np.float32)}
    assert _shapes(run_numpy(numpy_of(e), entry, inp, textures=textures_of(e, entry)))["color"] == ((0, 3, 4), "<f4")
