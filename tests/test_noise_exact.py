"""library/noise.py computes the same bits on NumPy, OpenGL (llvmpipe) and WebGPU (lavapipe)
at inputs up to +-1e6 (issue 20 item 1), and is the noise it claims to be.

The float hashes it replaced differed by up to 0.999 on llvmpipe at inputs in the hundreds
(`fract` of a product that the GL compiler may fuse into a multiply-add); these tests fail on
them (crossval max error > 0 on GL at SPAN >= 1)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from conftest import missing

import shaderkit
from shaderkit import crossval as cv
from shaderkit.validate import naga

# wgpu's GL adapter would break moderngl in this process (see tests/test_crossval.py).
if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])

HERE = Path(__file__).resolve().parent / "effects" / "noise"
M32 = 0xFFFFFFFF


@pytest.fixture(scope="module")
def drivers() -> None:
    from shaderkit.runtime import gl, webgpu

    for name, reason in (("OpenGL", gl.unavailable_reason()), ("WebGPU", webgpu.unavailable_reason())):
        if reason is not None:
            missing(f"no {name}: {reason}")


def test_dissolve_over_fbm_is_bit_exact_on_every_backend_up_to_1e6(drivers: None):
    """The issue's dissolve: every SPAN (cells near 0, hundreds, thousands, +-1e6), NumPy vs GL
    and WebGPU: the same lanes discarded and the same colour bits on the others."""
    rows = cv.crossval([str(HERE / "dissolve.py")], size=64, backends=["numpy", "glsl", "wgsl"])
    gpu = [r for r in rows if r.backend != "numpy"]
    assert {r.variant["SPAN"] for r in gpu} == {0, 1, 2, 3}
    assert len(gpu) == 8, [(r.backend, r.verdict, r.reason) for r in gpu]
    for r in gpu:
        assert r.verdict == "pass", (r.variant, r.backend, r.reason, r.outputs)
        assert r.outputs["discarded"]["differ"] == 0, (r.variant, r.backend)
        assert r.max_abs == 0.0 and r.outputs["color"]["max_ulp"] == 0, (r.variant, r.backend, r.outputs)


OFFSETS = [(0.0, 0.0), (-317.0, 613.25), (250.5, -480.0), (4096.5, -7351.0), (-9000.0, 8191.75),
           (-999999.0, 999000.0), (1e6 - 8.0, -1e6)]


@pytest.mark.parametrize("offset", OFFSETS, ids=lambda o: f"{o[0]:g},{o[1]:g}")
def test_every_noise_function_has_the_same_bits_on_gl_and_webgpu(drivers: None, offset: tuple[float, float]):
    effect = shaderkit.load(HERE / "probe.py")
    n = 48
    ys, xs = np.mgrid[0:n, 0:n]
    uv = np.stack([(xs + 0.37) / n, (ys + 0.61) / n], -1).astype(np.float32)
    for which in range(4):
        uniforms = {"offset": list(offset), "cells": 6.0, "which": which}
        ref = effect.run("probe", inputs={"uv": uv}, uniforms=uniforms)["color"]
        assert np.all(np.isfinite(ref))
        for backend in ("glsl", "wgsl"):
            out = effect.run("probe", backend=backend, inputs={"uv": uv}, uniforms=uniforms)["color"]
            same = ref.view(np.uint32) == out.view(np.uint32)
            assert same.all(), (backend, which, offset, int((~same).sum()), float(np.abs(ref - out).max()))


# --- the published algorithms, in plain Python ints (an independent reference) -----------------

def pcg2d(x: int, y: int) -> tuple[int, int]:
    x, y = (x * 1664525 + 1013904223) & M32, (y * 1664525 + 1013904223) & M32
    x = (x + y * 1664525) & M32
    y = (y + x * 1664525) & M32
    x, y = x ^ (x >> 16), y ^ (y >> 16)
    x = (x + y * 1664525) & M32
    y = (y + x * 1664525) & M32
    return x ^ (x >> 16), y ^ (y >> 16)


def pcg(v: int) -> int:
    state = (v * 747796405 + 2891336453) & M32
    word = (((state >> ((state >> 28) + 4)) ^ state) * 277803737) & M32
    return (word >> 22) ^ word


def samples(points: np.ndarray) -> np.ndarray:
    """probe's which=0 outputs at the given points (offset 0, cells 1: p = uv)."""
    effect = shaderkit.load(HERE / "probe.py")
    return effect.run("probe", inputs={"uv": points.astype(np.float32)},
                      uniforms={"cells": 1.0, "which": 0})["color"]


def test_hashes_are_pcg_of_the_floored_cell_with_negative_cells_as_int_bits():
    pts = np.array([[0.5, 0.25], [-0.5, 3.75], [-1e6 + 0.5, 7.0], [123456.0, -654321.0], [-1.0, -2.5]])
    out = samples(pts)
    for (px, py), row in zip(pts, out, strict=True):
        cx, cy = int(np.floor(np.float32(px))) & M32, int(np.floor(np.float32(py))) & M32
        assert row[0] == (pcg(cx) >> 8) * 2.0 ** -24  # hash11(p.x)
        assert row[1] == (pcg2d(cx, cy)[0] >> 8) * 2.0 ** -24  # hash12(p)


def test_hashes_are_uniform_and_differ_between_mirrored_cells():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1e6, 1e6, (4096, 2)).astype(np.float32)
    out = samples(pts)
    for k in range(4):
        x = out[:, k]
        assert x.min() >= 0.0 and x.max() < 1.0
        assert abs(x.mean() - 0.5) < 0.02 and abs(x.std() - 12 ** -0.5) < 0.02
    mirrored = samples(-pts - 0.5)  # the cell -c-1: a sign-magnitude lattice would repeat values
    assert np.mean(out[:, 1] == mirrored[:, 1]) < 0.01


def test_noise_ranges_lattice_values_and_smoothness():
    effect = shaderkit.load(HERE / "probe.py")
    n = 128
    ys, xs = np.mgrid[0:n, 0:n]
    uv = np.stack([xs / n, ys / n], -1).astype(np.float32)  # cells=8: 16 samples a cell, lattice included
    a = effect.run("probe", inputs={"uv": uv}, uniforms={"offset": [-40.0, 21.0], "cells": 8.0, "which": 2})["color"]
    b = effect.run("probe", inputs={"uv": uv}, uniforms={"offset": [-40.0, 21.0], "cells": 8.0, "which": 3})["color"]
    value2, value3, grad2, grad3, fbm2, fbm3 = a[..., 0], a[..., 1], a[..., 2], a[..., 3], b[..., 0], b[..., 1]
    for v in (value2, value3, fbm2, fbm3):
        assert v.min() >= 0.0 and v.max() < 1.0 and 0.3 < v.mean() < 0.7 and v.std() > 0.05
    for g in (grad2, grad3):
        assert g.min() >= -1.05 and g.max() <= 1.05 and abs(g.mean()) < 0.1 and g.std() > 0.1
    assert np.all(grad2[::16, ::16] == 0.0)  # gradient noise is 0 on the lattice
    for v in (value2, value3, grad2, grad3, fbm2):  # continuous: neighbouring samples agree
        assert np.abs(np.diff(v, axis=0)).max() < 0.25 and np.abs(np.diff(v, axis=1)).mean() < 0.05
