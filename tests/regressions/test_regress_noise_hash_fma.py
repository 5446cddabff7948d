"""Regression: the library's `hash12` differed by up to 0.999 between NumPy and OpenGL.

Found by: issue 20 (a procedural dissolve over `fbm2` failed crossval on GL at every size).
Bug: the float-only "hash without sine" hashes take `fract` of products of values in the
hundreds; llvmpipe's GL compiler may fuse `a * b + c` into one rounding where NumPy (and WGSL
on lavapipe) round twice, and one float32 step of a value near 1e3 is enough to move `fract`
across a wrap. The module claimed agreement for inputs within +-1e4.
What must hold: `hash12` (now PCG over the int bits of the floored cell) has the same bits on
NumPy and GL at inputs in the hundreds and thousands.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

import shaderkit
from shaderkit.validate import naga

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import missing  # noqa: E402

if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

EFFECT = '''from shaderkit.lang import *

from library.noise import hash12


class P(Varyings):
    position: vec4 = builtin.position
    p: vec2


@fragment
def fs(v: P) -> vec4:
    return vec4(hash12(v.p), hash12(v.p + vec2(0.5, 0.25)), 0.0, 1.0)
'''


def test_hash12_has_the_same_bits_on_numpy_and_gl_in_the_hundreds(tmp_path: Path):
    from shaderkit.runtime import gl

    if (reason := gl.unavailable_reason()) is not None:
        missing(f"no OpenGL: {reason}")
    (tmp_path / "h.py").write_text(EFFECT, encoding="utf-8")
    effect = shaderkit.load(tmp_path / "h.py")
    rng = np.random.default_rng(20)
    p = rng.uniform(100.0, 5000.0, (64, 64, 2)).astype(np.float32) * np.float32([1.0, -1.0])
    ref = effect.run("fs", inputs={"p": p})["color"]
    out = effect.run("fs", backend="glsl", inputs={"p": p})["color"]
    assert np.array_equal(ref.view(np.uint32), out.view(np.uint32)), float(np.abs(ref - out).max())
    assert len(np.unique(ref[..., 0])) > 3000  # a real hash, not a constant


@pytest.mark.parametrize("x", [0.0, -0.25, 1e6])
def test_one_cell_one_value(tmp_path: Path, x: float):
    """The new hash is constant over a unit cell (documented): p and p + 0.5 share a value."""
    (tmp_path / "h.py").write_text(EFFECT, encoding="utf-8")
    effect = shaderkit.load(tmp_path / "h.py")
    p = np.full((1, 1, 2), np.float32(np.floor(x)))
    out = effect.run("fs", inputs={"p": p})["color"]
    assert out[0, 0, 0] == out[0, 0, 1]
