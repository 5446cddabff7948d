"""Regression: a texture larger than the driver's limit sampled 0 on GL and failed raw on WebGPU.

Found by: issue 19 item 7.
Bug: nothing compared a texture's size with the device's limit (16384 texels a side on
llvmpipe and lavapipe): a 17000 x 1 texture made moderngl's texture incomplete, so GL sampled
(0, 0, 0, 1) with no error while NumPy gave the right value, and wgpu raised a raw
`GPUValidationError`.
What must hold: on GL and WebGPU a `ShaderInputError` naming the texture, its size and the
device's limit, before any upload; on NumPy the run works and a `ShaderLimitWarning` says
which GPU backends here can't take it; a texture exactly at the limit runs and agrees with
NumPy.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.backend import device_limits
from shaderkit.runtime.limits import ShaderLimitWarning
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''tex = Texture2D(filter="nearest", wrap="clamp")

class FI(Varyings):
    position: vec4 = builtin.position
    x: float

@fragment
def ft(v: FI) -> vec4:
    return sample_lod(tex, vec2(v.x, 0.5), 0.0)
'''

X = np.array([[0.1], [0.5], [0.99]], np.float32)


def _limits(backend: str):
    if backend == "wgsl" and not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
        from shaderkit.validate import naga

        naga.configure_backends(["Vulkan"])
    lim = device_limits(backend)
    if lim is None:
        missing(f"no {backend} device here")
    return lim


def _ramp(w: int) -> np.ndarray:
    return np.broadcast_to(np.linspace(0.25, 1.0, w, dtype=np.float32)[None, :, None], (1, w, 1)).copy()


@pytest.mark.parametrize("backend", ["glsl", "wgsl"])
def test_a_texture_over_the_limit_is_refused_with_its_name_size_and_the_limit(backend: str) -> None:
    lim = _limits(backend)
    e = load_source(SOURCE, "big.py")
    w = lim.max_texture_2d + 1
    with pytest.raises(ShaderInputError) as info:
        e.run("ft", backend, inputs={"x": X}, textures={"tex": _ramp(w)})
    msg = str(info.value)
    assert "texture 'tex'" in msg and f"{w}x1" in msg and str(lim.max_texture_2d) in msg, msg


@pytest.mark.parametrize("backend", ["glsl", "wgsl"])
def test_a_texture_at_the_limit_runs_like_numpy(backend: str) -> None:
    lim = _limits(backend)
    e = load_source(SOURCE, "big.py")
    tex = {"tex": _ramp(lim.max_texture_2d)}
    got = e.run("ft", backend, inputs={"x": X}, textures=tex)["color"]
    assert np.array_equal(got, e.run("ft", "numpy", inputs={"x": X}, textures=tex)["color"])
    assert got[:, 0].min() > 0.25  # sampled, not the 0 of an incomplete texture


def test_numpy_runs_it_and_warns_which_backends_cannot() -> None:
    lims = [b for b in ("glsl", "wgsl") if _limits(b) is not None]
    e = load_source(SOURCE, "big.py")
    w = max(_limits(b).max_texture_2d for b in lims) + 1
    with pytest.warns(ShaderLimitWarning) as caught:
        out = e.run("ft", "numpy", inputs={"x": X}, textures={"tex": _ramp(w)})["color"]
    msg = str(caught[0].message)
    assert f"texture 'tex' is {w}x1" in msg and all(b in msg for b in lims), msg
    assert np.allclose(out[:, 0], _ramp(w)[0, (X[:, 0] * w).astype(int), 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a texture every device takes: no warning, no device asked
        e.run("ft", "numpy", inputs={"x": X}, textures={"tex": _ramp(4096)})
