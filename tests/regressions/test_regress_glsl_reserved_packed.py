"""Regression: a local, parameter or helper named `packed` breaks the GLSL on a real driver.

Found by: tests/fuzz differential (a local named `packed`; the GL runtime on Mesa llvmpipe).
Target: GLSL (glsl330 at least); the validator misses it, the driver doesn't.
Bug: GLSL reserves `packed` ("reserved for future use", GLSL 3.30 §3.6; Mesa's lexer makes
it PACKED_TOK), but the GLSL backend doesn't rename it, so
`float packed = v_uv.x;` fails to compile on Mesa: "syntax error, unexpected PACKED_TOK".
glslangValidator accepts it, which is why `shaderkit check` passes this effect: the backend
must rename every word the GLSL specs reserve, not only those glslang enforces. (All the other
reserved and special names in tests/fuzz/generator.py HOSTILE_NAMES, tried as locals,
parameters and helpers, compile and run on every target.)
What must hold: the effect runs on the GL driver and gives the NumPy result.
Fixed: `packed` and `row_major` (Mesa tokens in GLSL >= 1.40 / ESSL 3.00) and the other words
the GLSL 3.30 / 4.50 / ESSL 3.00 specs and Mesa's lexer reserve are in targets/glsl.toml's
`[reserved] keywords`, so the backend renames them (`packed_`).
"""

import pytest

SOURCES = {
    "local": '''class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    packed = v.uv.x
    return vec4(packed)
''',
    "helper": '''def packed(q: float) -> float:
    return q * 2.0

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    return vec4(packed(v.uv.x))
''',
    "row_major parameter": '''def h(row_major: float) -> float:
    return row_major * 2.0

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@fragment
def fs(v: V) -> vec4:
    return vec4(h(v.uv.x))
''',
}


@pytest.mark.parametrize("where", sorted(SOURCES))
def test_a_name_glsl_reserves_is_renamed(where: str) -> None:
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason["gl"] is not None:
        pytest.skip(rt.reason["gl"])
    outcome = check_source(SOURCES[where], validate=False, run=("numpy", "gl"), runtimes=rt)
    assert outcome.ok, "\n".join(map(str, outcome.findings))
