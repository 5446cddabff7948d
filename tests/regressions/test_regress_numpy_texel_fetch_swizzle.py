"""Regression: NumPy mishandles a swizzle applied straight to `texel_fetch`.

Found by: tests/fuzz differential ("could not broadcast input array from shape (256,4) into
shape (256,2)" in 4 of 300 programs), then minimised by hand.
Target: the NumPy runtime (`shaderkit/runtime/npshader.py`, `texel_fetch` -> `fetch`); GL and
WebGPU agree with each other.
Bug: the backend passes the swizzle into `sk.texel_fetch(..., swizzle)`. `fetch(chans)` sizes
its output for the distinct channels asked for, but `_take` returns all four, so
- `texel_fetch(t, c).xy` / `.zw` / `.xxyy` / `.zyx` (2 or 3 distinct channels) raise
  ValueError "could not broadcast input array from shape (N,4) into shape (N,2)";
- `texel_fetch(t, c).wzyx` (4 distinct channels, reordered) returns `.xyzw`: wrong values.
One channel (`.y`, `.yyyy`, `[2]`) and `sample` / `sample_lod` with any swizzle are right.
What must hold: NumPy, GL and WebGPU agree on every swizzle of a texel_fetch.
Fixed: `texel_fetch`'s `fetch` passes what `_take` returns through `_pick(..., chans)`, so
it holds the asked channels in the asked order, as `_filter_level` already did;
"texel_fetch_swizzle" is out of `KNOWN_BUGS` in tests/fuzz/generator.py.
"""

import pytest

HEAD = '''tex = Texture2D(filter="linear", wrap="repeat")

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
'''
RETURNS = {
    "xy": "vec4(texel_fetch(tex, ivec2(v.uv * 8.0)).xy, 0.0, 1.0)",
    "xxyy": "texel_fetch(tex, ivec2(3, 4)).xxyy",
    "zyx": "vec4(texel_fetch(tex, ivec2(3, 4), 1).zyx, 1.0)",
    "wzyx": "texel_fetch(tex, ivec2(3, 4)).wzyx",
}


@pytest.mark.parametrize("swizzle", sorted(RETURNS))
def test_numpy_swizzles_a_texel_fetch_like_the_drivers(swizzle: str) -> None:
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason["gl"] is not None and rt.reason["webgpu"] is not None:
        pytest.skip(f"no GPU runtime: {rt.reason}")
    outcome = check_source(HEAD + f"    return {RETURNS[swizzle]}\n", validate=False, runtimes=rt)
    assert outcome.ok, "\n".join(map(str, outcome.findings))
