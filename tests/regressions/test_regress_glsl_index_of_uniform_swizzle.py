"""Regression: indexing a swizzle of a uniform-block member gives the wrong component on Mesa.

Found by: tests/test_fuzz_programs.py (`test_numpy_gl_and_webgpu_agree_on_generated_programs`,
`p.u2.xxxx[clamp(v.k, 0, 3)] // 2`), then minimised by hand.
Target: GLSL on the GL driver (Mesa 22.3.6 llvmpipe, glsl330); glslangValidator accepts the
GLSL, NumPy and WebGPU agree with each other.
Bug: `p.u0.zyx[0]` is valid GLSL and means `p.u0.z`, but Mesa reads `p.u0[0]`: the swizzle is
dropped when a vector index (constant or computed) is applied to a swizzle of a uniform block
member (also through a folded copy: `(p.u0 + vec3(0.0)).zyx[0]`, `ivec4(p.u2.xxxx)[3]`; a
swizzle of a local computed from varyings is fine, and so is `p.u0[1]` or `p.u0.zyx.x`).
`shaderkit/backends/glsl.py` writes `v.swz[i]` as the language spells it; a fix there would
write the component for a constant index (`.zyx[0]` -> `.z`) and read a swizzle through a
temporary (or a select of its components) for a computed one, so the driver never sees
`swizzle[index]` on uniform storage.
What must hold: the GL result equals NumPy's for both index kinds.
Fixed: the GLSL writer never emits an index of a swizzle (`_BodyWriter.index`): a constant
index is the component, `.zyx[0]` -> `.z`; a computed one indexes the swizzled vector through a
constant vector of component numbers, `u.zyx[i]` -> `u[ivec3(2, 1, 0)[i]]`; an index into a
conversion is taken first, `ivec4(u.xxxx)[i]` -> `int(u[ivec4(0, 0, 0, 0)[i]])`.
"""

import pytest

SOURCE = '''class P(Uniforms):
    u0: vec3 = vec3(2.0, 0.0, 0.0)
    u2: ivec3 = ivec3(2, 0, 0)

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2
    k: int

@fragment
def fs(v: V, p: P) -> vec4:
    return vec4(EXPR, 0.0, v.uv)
'''

CASES = {
    "constant index": "p.u0.zyx[0]",
    "computed index": "float(p.u2.xxxx[clamp(v.k, 0, 3)])",
    "computed index, mixed swizzle": "p.u0.zyx[clamp(v.k, 0, 2)]",
    "through a folded copy": "(p.u0 + vec3(0.0)).zyx[0]",
    "through a conversion, constant": "float(ivec4(p.u2.xxxx)[3])",
    "through a conversion, computed": "float(ivec4(p.u2.zyxx)[clamp(v.k, 0, 3)])",
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_an_index_of_a_uniform_swizzle_reads_the_swizzled_component_on_gl(case: str) -> None:
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason["gl"] is not None:
        pytest.skip(rt.reason["gl"])
    outcome = check_source(SOURCE.replace("EXPR", CASES[case]), validate=False, run=("numpy", "gl"), runtimes=rt)
    assert outcome.ok and outcome.compared, "\n".join(map(str, outcome.findings))


@pytest.mark.parametrize("case", sorted(CASES))
def test_numpy_and_webgpu_agree_on_it(case: str) -> None:
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason["webgpu"] is not None:
        pytest.skip(rt.reason["webgpu"])
    outcome = check_source(SOURCE.replace("EXPR", CASES[case]), validate=True, run=("numpy", "webgpu"), runtimes=rt)
    assert outcome.ok and outcome.compared, "\n".join(map(str, outcome.findings))
