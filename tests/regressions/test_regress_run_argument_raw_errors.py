"""Regression: bad `Effect.run` argument shapes escaped as raw Python errors.

Found by: issue 19 item 21 (the full table of argument x shape is in tests/test_hostile.py).
Bug: `check_call` did `dict(inputs or {})`, `len(grid)`, `int(g)` and `np.asarray(v)` on
whatever it was given, and the runtimes passed the rest to NumPy, moderngl and wgpu:
`inputs=[...]` -> TypeError, `inputs="abc"` -> ValueError, `grid=4` -> TypeError, a NaN grid
-> ValueError, a negative grid -> ValueError (NumPy), moderngl `Error` (GL) or OverflowError
(WebGPU), a ragged list -> ValueError, a 0-row texture -> ValueError from `mip_chain` (GL,
WebGPU), `entry=[...]` -> TypeError, `backend=3` -> a plain ValueError.
What must hold: each is a `ShaderInputError` whose message names the argument, on every backend.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from conftest import missing

from shaderkit.api import load_source
from shaderkit.runtime.npshader import ShaderInputError

SOURCE = '''tex = Texture2D(filter="nearest", wrap="clamp")

class FI(Varyings):
    position: vec4 = builtin.position
    x: float

@fragment
def ft(v: FI) -> vec4:
    return sample_lod(tex, vec2(v.x, 0.5), 0.0)

class FP(Varyings):
    position: vec4 = builtin.position

@fragment
def fp(v: FP) -> vec4:
    return vec4(v.position.xy, 0.0, 1.0)
'''

X = np.zeros((4, 1), np.float32)
T = {"tex": np.ones((2, 2, 4), np.float32)}
CASES = [
    ({"entry": "ft", "inputs": [1, 2], "textures": T}, "inputs"),
    ({"entry": "ft", "inputs": "abc", "textures": T}, "inputs"),
    ({"entry": "ft", "inputs": {"x": X}, "uniforms": [1]}, "uniforms"),
    ({"entry": "ft", "inputs": {"x": X}, "textures": [1]}, "textures"),
    ({"entry": "ft", "inputs": {"x": [[1.0], [1.0, 2.0]]}, "textures": T}, "stage input 'x'"),
    ({"entry": "ft", "inputs": {"x": X}, "textures": {"tex": np.zeros((0, 4, 4), np.float32)}}, "texture 'tex'"),
    ({"entry": "ft", "inputs": {"x": X}, "textures": {"tex": [[[1.0], [1.0, 2.0]]]}}, "texture 'tex'"),
    ({"entry": "fp", "grid": 4}, "grid"),
    ({"entry": "fp", "grid": (float("nan"), 2)}, "grid"),
    ({"entry": "fp", "grid": (-2, 3)}, "grid"),
    ({"entry": "fp", "grid": ("a", 3)}, "grid"),
    ({"entry": ["fp"], "grid": (2, 2)}, "entry"),
]


@pytest.mark.parametrize("backend", ["numpy", "glsl", "wgsl"])
@pytest.mark.parametrize(("kw", "named"), CASES)
def test_a_bad_argument_shape_is_a_shader_input_error(backend: str, kw: dict, named: str) -> None:
    if backend == "glsl":
        from shaderkit.runtime import gl

        if (why := gl.unavailable_reason()) is not None:
            missing(why)
    if backend == "wgsl":
        from shaderkit.runtime import webgpu
        from shaderkit.validate import naga

        if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
            naga.configure_backends(["Vulkan"])
        if (why := webgpu.unavailable_reason()) is not None:
            missing(why)
    e = load_source(SOURCE, "shapes.py")
    with pytest.raises(ShaderInputError) as info:
        e.run(backend=backend, **kw)
    assert named in str(info.value), str(info.value)


@pytest.mark.parametrize("backend", [3, ["glsl"], None, "vulkan"])
def test_a_bad_backend_is_a_shader_input_error(backend: object) -> None:
    e = load_source(SOURCE, "shapes.py")
    with pytest.raises(ShaderInputError, match="backend must be"):
        e.run("fp", backend, grid=(2, 2))  # type: ignore[arg-type]
