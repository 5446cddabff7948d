"""The hand-written NumPy baselines of `bench/bench_numpy.py` compute what the generated code
computes, so the benchmark compares the same work (max abs error <= 1e-5 at 64x64)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import shaderkit  # noqa: E402
from bench.handwritten import crt as hand_crt  # noqa: E402
from bench.handwritten import pom as hand_pom  # noqa: E402
from bench.handwritten.scenes import crt_scene, pom_scene  # noqa: E402
from shaderkit.testing import assert_close, value_noise  # noqa: E402

SIZE = 64


@pytest.fixture(scope="module")
def parallax():
    return shaderkit.load(ROOT / "library" / "parallax.py", {"METHOD": 2, "LAYERS": 32})


@pytest.fixture(scope="module")
def crt():
    return shaderkit.load(ROOT / "library" / "crt.py")


@pytest.mark.parametrize(
    "tex, color_tex",
    [(128, 128), (64, 256), (128, 96)],  # same levels (shared grouping), other sizes, non-power-of-two wrap
)
def test_pom_baseline_matches_the_generated_module(parallax, tex, color_tex):
    inputs, uniforms, textures = pom_scene(SIZE, tex=tex, uv_scale=0.2)
    if color_tex != tex:
        textures["color_map"] = value_noise(color_tex, color_tex, seed=9, channels=4)
    got = parallax.run("parallax_fs", backend="numpy", inputs=inputs, uniforms=uniforms, textures=textures)["color"]
    height, color = hand_pom.prepare(textures["height_map"], textures["color_map"])
    for sort_lanes in (True, False):
        want = hand_pom.parallax_fs(inputs["uv"], inputs["eye_ts"], inputs["light_ts"], height, color, uniforms,
                                    sort_lanes=sort_lanes)
        assert want.dtype == np.float32 and want.shape == got.shape == (SIZE, SIZE, 4)
        assert_close(want, got, atol=1e-5, name=f"hand-written parallax_fs (sort_lanes={sort_lanes})")
    # the scene exercises what the baseline special-cases: several mip levels, trilinear and
    # whole-LOD lanes, and marches that stop at different layers
    lod = hand_pom._mip_level(inputs["uv"], np.array([tex, tex], np.float32))
    assert lod.min() == 0.0 and lod.max() > 2.0 and ((lod > 0) & (lod != np.floor(lod))).any()


def test_pom_baseline_without_parallax_depth(parallax):
    inputs, uniforms, textures = pom_scene(SIZE, tex=64)
    uniforms = {**uniforms, "height_scale": 0.0, "light_falloff": 0.5, "shininess": 0.5}
    got = parallax.run("parallax_fs", inputs=inputs, uniforms=uniforms, textures=textures)["color"]
    want = hand_pom.parallax_fs(inputs["uv"], inputs["eye_ts"], inputs["light_ts"],
                                *hand_pom.prepare(textures["height_map"], textures["color_map"]), uniforms)
    assert_close(want, got, atol=1e-5)


@pytest.mark.parametrize(
    "uniforms",
    [{}, {"mask_size": 2.0, "vignette": 0.0, "chroma": 0.8}, {"warp": (0.2, 0.3), "resolution": (64.0, 48.0)}],
)
def test_crt_baseline_matches_the_generated_module(crt, uniforms):
    inputs, _, textures = crt_scene(SIZE)
    got = crt.run("crt_fs", backend="numpy", inputs=inputs, uniforms=uniforms, textures=textures)["color"]
    for hoist in (True, False):
        want = hand_crt.crt_fs(inputs["uv"], hand_crt.prepare(textures["screen"]), uniforms, hoist=hoist)
        assert want.dtype == np.float32
        assert_close(want, got, atol=1e-5, name=f"hand-written crt_fs (hoist={hoist})")
    assert (got[..., :3] == 0).all(axis=-1).any()  # some lanes are outside the warped screen


def test_baselines_import_only_numpy_and_mip_chain():
    for mod in (hand_pom, hand_crt):
        imports = [line.strip() for line in Path(mod.__file__).read_text().splitlines()
                   if line.startswith(("import ", "from "))]
        assert not [i for i in imports if "shaderkit" in i and i != "from shaderkit.runtime.textures import mip_chain"]
