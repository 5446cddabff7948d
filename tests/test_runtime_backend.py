"""The runtime protocol (`shaderkit.runtime.backend`): every registered backend satisfies it,
`Effect.run` dispatches through the registry, an unknown name lists the registered ones, and a
runtime registered under a new name is reachable from `Effect.run` at once."""

from __future__ import annotations

import inspect
import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.emit import ALL_TARGETS
from shaderkit.runtime import backend as rb
from shaderkit.runtime.backend import device_limits
from shaderkit.runtime.limits import DeviceLimits
from shaderkit.runtime.npshader import ShaderInputError
from shaderkit.runtime.numpy_backend import NumpyBackend
from shaderkit.validate import naga

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])  # before any adapter: wgpu's GL adapter breaks moderngl

SRC = '''from shaderkit.lang import *


class P(Uniforms):
    gain: float = 2.0


class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2


@fragment
def fs(p: P, v: V) -> vec4:
    return vec4(v.uv * p.gain, 0.25, 1.0)
'''

RUN_ARGS = ("program", "entry", "inputs", "uniforms", "textures", "grid")


def uv_grid(h: int, w: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    return np.stack([(x + 0.5) / w, (y + 0.5) / h], -1)


@pytest.mark.parametrize("name", rb.backend_names())
def test_every_registered_backend_satisfies_the_protocol(name: str) -> None:
    b = rb.get_backend(name)
    assert isinstance(b, rb.RuntimeBackend)
    assert b.name == name
    assert b.target in ALL_TARGETS
    assert b.stages and set(b.stages) <= set(rb.STAGES)
    assert list(inspect.signature(b.run).parameters) == list(RUN_ARGS)
    reason = b.unavailable_reason()
    assert reason is None or (isinstance(reason, str) and reason)
    assert b.available() is (reason is None)
    if reason is None:
        assert isinstance(b.describe(), str) and b.describe()
        lim = b.limits()
        assert lim is None or (isinstance(lim, DeviceLimits) and lim.backend == name and lim.max_texture_2d > 0)


@pytest.mark.parametrize("name", [n for n in rb.backend_names() if isinstance(rb.get_backend(n), rb.DeviceBackend)])
def test_device_backends_share_one_body(name: str) -> None:
    b = rb.get_backend(name)
    assert isinstance(b, rb.DeviceBackend)
    reason = b.unavailable_reason()
    if reason is not None:
        missing(reason)
    stats = b.cache_stats()
    assert set(b.cache_kinds) <= set(stats) and {"bytes", "limit", "effects"} <= set(stats)
    old = b.set_cache_limit(stats["limit"])
    assert old == stats["limit"]
    with pytest.raises(ValueError, match="nbytes"):
        b.set_cache_limit(-1)
    assert device_limits(name) == b.limits()


def test_effect_run_dispatches_through_the_registry() -> None:
    e = load_source(SRC)
    uv = uv_grid(4, 6)
    ran = {}
    for name in rb.backend_names():
        b = rb.get_backend(name)
        if not b.available():
            continue
        ran[name] = e.run("fs", backend=name, inputs={"uv": uv})["color"]
        np.testing.assert_array_equal(ran[name], b.run(e, "fs", inputs={"uv": uv})["color"])
    want = np.concatenate([uv * 2.0, np.full((4, 6, 1), 0.25), np.ones((4, 6, 1))], -1)
    for name, got in ran.items():
        np.testing.assert_allclose(got, want, atol=1e-6, err_msg=name)


@pytest.mark.parametrize("bad", ["cuda", "GLSL", "", None, 3])
def test_an_unknown_backend_lists_the_registered_ones(bad: object) -> None:
    e = load_source(SRC)
    with pytest.raises(ShaderInputError, match="backend must be") as info:
        e.run("fs", backend=bad, inputs={"uv": uv_grid(2, 2)})  # type: ignore[arg-type]
    for name in rb.backend_names():
        assert repr(name) in str(info.value)
    assert repr(bad) in str(info.value)


class _Scaled(NumpyBackend):
    """A real runtime of its own: the NumPy reference module, its colour halved on return."""

    name = "numpy-half"

    def run(self, program, entry, inputs=None, uniforms=None, textures=None, grid=None):  # type: ignore[override]
        out = super().run(program, entry, inputs, uniforms, textures, grid)
        return {k: v * 0.5 if k == "color" else v for k, v in out.items()}


def test_a_new_runtime_is_one_class_registered() -> None:
    e = load_source(SRC)
    uv = uv_grid(3, 5)
    rb.register(_Scaled())
    try:
        assert "numpy-half" in rb.backend_names()
        got = e.run("fs", backend="numpy-half", inputs={"uv": uv})["color"]
        np.testing.assert_array_equal(got, e.run("fs", inputs={"uv": uv})["color"] * 0.5)
        with pytest.raises(ShaderInputError, match="'numpy-half'"):
            e.run("fs", backend="nope", inputs={"uv": uv})
    finally:
        rb.unregister("numpy-half")
    assert "numpy-half" not in rb.backend_names()


def test_register_refuses_what_does_not_satisfy_the_protocol() -> None:
    with pytest.raises(TypeError, match="RuntimeBackend"):
        rb.register(object(), "thing")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="name"):
        rb.register("some.module:BACKEND")
    assert "thing" not in rb.backend_names()


def test_a_program_without_an_effect_runs_on_numpy() -> None:
    e = load_source(SRC)
    uv = uv_grid(2, 3)
    b = rb.get_backend("numpy")
    np.testing.assert_array_equal(b.run(e.program, "fs", inputs={"uv": uv})["color"],
                                  e.run("fs", inputs={"uv": uv})["color"])
    assert b.module(e.program) is b.module(e.program)  # loaded once per live program


def test_bad_arguments_are_refused_before_any_device_starts() -> None:
    """The shared call order: arguments are checked before the device is asked anything (a
    fresh process, so no other test has started a runtime)."""
    import subprocess
    import sys

    code = f"""
import numpy as np
from shaderkit.api import load_source
from shaderkit.runtime import backend as rb
from shaderkit.runtime.npshader import ShaderInputError
e = load_source({SRC!r})
said = []
for name in ("glsl", "wgsl"):
    try:
        e.run("fs", backend=name, inputs={{"uv": np.zeros((2, 2, 3), np.float32)}})
    except ShaderInputError as exc:
        said.append("uv" in str(exc))
    said.append(rb.get_backend(name).state().started())
print(said)
"""
    env = {**os.environ, "SHADERKIT_WGPU_BACKENDS": os.environ.get("SHADERKIT_WGPU_BACKENDS", "Vulkan")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-4:] == ["[True,", "False,", "True,", "False]"], out.stdout
