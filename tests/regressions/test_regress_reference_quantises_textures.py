"""On wgpu's GL adapter (SHADERKIT_WGPU_BACKENDS=GL) textures are rgba16float, and every POM, steep
and relief variant of the parallax effect failed crossval (max error 0.11-0.18): the NumPy
reference sampled the float32 texels the driver never had, and the height search amplified the
difference. Now the reference for a backend whose textures are rgba16float or rgba8unorm samples
textures quantised the same way. SHADERKIT_WGPU_TEXTURES=rgba16float gives the same format on
Vulkan, in a process of its own (the WebGPU device is made once per process)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from shaderkit.crossval.backends import Backend
from shaderkit.crossval.inputs import quantise
from shaderkit.runtime.textures import mip_chain

ROOT = Path(__file__).resolve().parents[2]


def test_quantise_rounds_as_the_formats_store() -> None:
    t = np.array([[[0.1, 0.5, 1.2, -0.3]]], np.float32)
    assert np.array_equal(quantise(t, "rgba16float").levels[0], t.astype(np.float16).astype(np.float32))
    assert quantise(t, "rgba8unorm").levels[0].tolist() == [[[np.float32(26 / 255), np.float32(128 / 255), 1.0, 0.0]]]
    assert quantise(t, "rgba32float") is t


def test_every_mip_level_is_rounded_on_its_own() -> None:
    """The runtimes upload `mip_chain(texture)` level by level, so the driver rounds each level;
    filtering the rounded base is another image (it failed a parallax lane at --size 16)."""
    rng = np.random.default_rng(7)
    t = rng.random((8, 8, 4), dtype=np.float32)
    q = quantise(t, "rgba16float")
    chain = mip_chain(t)
    assert len(q.levels) == len(chain) == 4
    for got, level in zip(q.levels, chain, strict=True):
        assert np.array_equal(got, level.astype(np.float16).astype(np.float32))
    assert not np.array_equal(q.levels[2], mip_chain(t.astype(np.float16).astype(np.float32))[2])


def test_backend_reads_its_format_from_the_driver_line() -> None:
    def backend(text: str) -> Backend:
        return Backend("wgsl", lambda *a, **k: {}, lambda: text)

    assert backend("WebGPU: llvmpipe via OpenGL, textures rgba16float").texture_format() == "rgba16float"
    assert backend("WebGPU: llvmpipe via Vulkan, textures rgba32float").texture_format() is None


def test_parallax_passes_where_textures_are_half_floats() -> None:
    env = {**os.environ, "SHADERKIT_WGPU_TEXTURES": "rgba16float"}
    r = subprocess.run([sys.executable, "-m", "shaderkit", "crossval", "library/parallax.py", "--backend", "numpy,wgsl",
                        "--option", "METHOD=3", "--option", "LAYERS=32", "--option", "SHADOW=false", "--json"],
                       capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
    report = json.loads(r.stdout)
    rows = [x for x in report["rows"] if x["backend"] == "wgsl"]
    if rows and "rgba16float" not in rows[0]["driver"]:  # a device that ignores the request
        raise AssertionError(f"expected rgba16float textures, driver: {rows[0]['driver']}")
    assert r.returncode == 0, [(x["entry"], x["verdict"], x["max_abs"], x["reason"]) for x in rows]
    fs = next(x for x in rows if x["entry"] == "parallax_fs")
    assert fs["verdict"] == "pass" and fs["max_abs"] < 1e-3
