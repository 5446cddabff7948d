"""`run()` refused a texture that a variant doesn't sample ("samples no texture 'noise_tex'"), so
one test helper couldn't serve every variant. Now a texture the effect declares is accepted and
ignored where the variant doesn't sample it; a name the effect doesn't declare at all is refused,
with the closest declared name."""

from __future__ import annotations

import numpy as np
import pytest

from shaderkit.api import Effect
from shaderkit.runtime.npshader import ShaderInputError

SRC = """\
from shaderkit.lang import *

NOISY = option(True)
base_tex = Texture2D(filter="nearest", wrap="repeat")
noise_tex = Texture2D(filter="nearest", wrap="repeat")


class V(Varyings):
    uv: vec2


@fragment
def fs(v: V) -> vec4:
    c = sample(base_tex, v.uv)
    if NOISY:
        c = c * sample(noise_tex, v.uv).x
    return c
"""

TEX = {"base_tex": np.full((4, 4, 4), 0.5, np.float32), "noise_tex": np.full((4, 4, 4), 0.25, np.float32)}
UV = np.full((2, 2, 2), 0.3, np.float32)


@pytest.fixture(scope="module")
def effect(tmp_path_factory: pytest.TempPathFactory) -> Effect:
    p = tmp_path_factory.mktemp("fx") / "opt_tex.py"
    p.write_text(SRC)
    return Effect(SRC, str(p))


@pytest.mark.parametrize("backend", ["numpy", "glsl"])
def test_one_texture_set_serves_every_variant(effect: Effect, backend: str) -> None:
    noisy = effect.variant(NOISY=True).run("fs", backend, inputs={"uv": UV}, textures=TEX)["color"]
    plain = effect.variant(NOISY=False).run("fs", backend, inputs={"uv": UV}, textures=TEX)["color"]
    np.testing.assert_allclose(noisy, 0.125, atol=1e-6)
    np.testing.assert_allclose(plain, 0.5, atol=1e-6)


def test_a_name_the_effect_does_not_declare_is_refused_with_a_suggestion(effect: Effect) -> None:
    plain = effect.variant(NOISY=False)
    with pytest.raises(ShaderInputError, match=r"declares no texture 'nosie_tex' \(did you mean 'noise_tex'\?\)"):
        plain.run("fs", inputs={"uv": UV}, textures={**TEX, "nosie_tex": TEX["noise_tex"]})
    with pytest.raises(ShaderInputError, match="texture 'noise_tex' is not bound"):
        effect.run("fs", inputs={"uv": UV}, textures={"base_tex": TEX["base_tex"]})
