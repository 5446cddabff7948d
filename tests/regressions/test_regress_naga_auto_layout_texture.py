"""Regression: naga validation rejects a texture sampled in one stage and loaded in the other.

Found by: tests/fuzz differential (`shaderkit.validate.run.validate_output` on the WGSL), then
minimised by hand.
Target: WGSL validation (`shaderkit/validate/naga.py`, `_check_pipelines`); the WGSL is fine.
Bug: the validator creates each render pipeline with `layout="auto"`. When the vertex stage
uses a texture without its sampler (`texel_fetch` -> `textureLoad`, `texture_size` ->
`textureDimensions`) and the fragment stage samples it (`sample`, `sample_lod`), or the other
way round, wgpu derives an unfilterable-float binding from one stage and a filterable one from
the other: "Shader global ResourceBinding { group: 0, binding: 1 } is not available in the
pipeline layout: Derived bind group layout type is not consistent between stages" -> E901, so
`shaderkit check` fails a valid effect. The WebGPU runtime, which builds the bind group layout
explicitly, runs the same module and agrees with NumPy and GL. (An engine using
`layout: "auto"` would hit the same wall: worth a line in docs/conventions.md either way.)
What must hold: `validate_output` accepts the WGSL of this effect (e.g. pipelines created with
the explicit layout the reflection describes: float filterable texture + filtering sampler).
Fixed: `_check_pipelines` gives every pipeline an explicit layout built from the module's
`@group @binding` declarations (`naga._explicit_layout`: filterable float textures, filtering
samplers, each binding visible to the stages that reach it), as the runtimes do.
"""

import pytest

SOURCE = '''tex = Texture2D(filter="linear", wrap="repeat")

class A(Attributes):
    pos: vec2

class V(Varyings):
    position: vec4 = builtin.position
    uv: vec2

@vertex
def vs(a: A) -> V:
    return V(position=vec4(a.pos, 0.0, 1.0), uv=a.pos + vec2(texture_size(tex)) * 0.001)

@fragment
def fs(v: V) -> vec4:
    return sample(tex, v.uv)
'''


def wgsl_errors() -> list[str]:
    from fuzz.differential import Runtimes

    from shaderkit.api import load_source
    from shaderkit.validate import naga
    from shaderkit.validate.run import validate_output

    Runtimes.start()  # wgpu restricted to Vulkan first
    if naga.unavailable_reason() is not None:
        pytest.skip(naga.unavailable_reason())
    effect = load_source(SOURCE, "two_stages.py")
    return [d.message for d in validate_output(effect.program, effect.outputs("wgsl")[0]) if d.severity == "error"]


def test_a_texture_loaded_in_one_stage_and_sampled_in_the_other_validates() -> None:
    assert wgsl_errors() == []


def test_the_webgpu_runtime_already_runs_it() -> None:
    from fuzz.differential import Runtimes, check_source

    rt = Runtimes.start()
    if rt.reason["webgpu"] is not None:
        pytest.skip(rt.reason["webgpu"])
    outcome = check_source(SOURCE, validate=False, runtimes=rt)
    assert outcome.ok and outcome.compared, "\n".join(map(str, outcome.findings))
