"""naga pipeline checks use an explicit bind group layout (not `layout="auto"`), built from the
module's `@group @binding` declarations: real naga through wgpu-py, hand-written WGSL."""

from __future__ import annotations

import textwrap

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.validate import naga


@pytest.fixture(scope="module", autouse=True)
def device() -> None:
    from fuzz.differential import Runtimes

    Runtimes.start()  # wgpu restricted to Vulkan before the device exists (moderngl shares the process)
    reason = naga.unavailable_reason()
    if reason is not None:
        pytest.skip(f"naga unavailable: {reason}")


def wgsl(text: str) -> Emitted:
    text = textwrap.dedent(text).lstrip("\n")
    return Emitted(text, [None] * len(text.splitlines()))


HEADER = """
struct V {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}
@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var tex_sampler: sampler;
struct P { k: f32, }
@group(0) @binding(2) var<uniform> p: P;
"""


def test_a_texture_loaded_by_the_vertex_stage_and_sampled_by_the_fragment_stage() -> None:
    # "auto" derives unfilterable-float (vertex: no sampler) and filterable (fragment) and refuses
    em = wgsl(HEADER + """
fn size() -> vec2<f32> { return vec2<f32>(textureDimensions(tex, 0u)); }
@vertex
fn vs(@location(0) pos: vec2<f32>) -> V {
    return V(vec4<f32>(pos, 0.0, 1.0), pos + size() * 0.001 + textureLoad(tex, vec2<i32>(0), 0).xy);
}
@fragment fn fs(v: V) -> @location(0) vec4<f32> { return textureSample(tex, tex_sampler, v.uv) * p.k; }
""")
    assert naga.validate_wgsl(em) == []


def test_sampled_with_a_level_in_the_vertex_stage_and_loaded_in_the_fragment_stage() -> None:
    em = wgsl(HEADER + """
@vertex fn vs(@location(0) pos: vec2<f32>) -> V {
    let c = textureSampleLevel(tex, tex_sampler, pos, 0.0);
    return V(vec4<f32>(pos, 0.0, 1.0) + c * p.k, pos);
}
@fragment fn fs(v: V) -> @location(0) vec4<f32> { return textureLoad(tex, vec2<i32>(v.uv), 0); }
""")
    assert naga.validate_wgsl(em) == []


def test_compute_with_uniforms_textures_and_storage() -> None:
    em = wgsl("""
@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var tex_sampler: sampler;
struct P { k: f32, }
@group(0) @binding(2) var<uniform> p: P;
@group(0) @binding(3) var<storage, read_write> out_data: array<vec4<f32>>;
@compute @workgroup_size(8, 1, 1) fn cs(@builtin(global_invocation_id) id: vec3<u32>) {
    out_data[id.x] = textureSampleLevel(tex, tex_sampler, vec2<f32>(0.5), 0.0) * p.k;
}
""")
    assert naga.validate_wgsl(em) == []


def test_a_real_pipeline_error_is_still_reported() -> None:
    # 512 invocations per workgroup: past WebGPU's default limit (256), a pipeline-time error
    em = wgsl("""
struct P { k: f32, }
@group(0) @binding(0) var<uniform> p: P;
@group(0) @binding(1) var<storage, read_write> out_data: array<f32>;
@compute @workgroup_size(512, 1, 1) fn cs(@builtin(global_invocation_id) id: vec3<u32>) {
    out_data[id.x] = p.k;
}
""")
    diags = naga.validate_wgsl(em)
    assert diags and all(d.code == "E901" for d in diags)
    assert any("compute pipeline" in n for d in diags for n in d.notes)


def test_the_layout_follows_what_each_stage_reaches() -> None:
    text = wgsl(HEADER + """
fn helper() -> f32 { return p.k; }
@vertex fn vs(@location(0) pos: vec2<f32>) -> V { return V(vec4<f32>(pos, helper(), 1.0), pos); }
@fragment fn fs(v: V) -> @location(0) vec4<f32> { return textureSample(tex, tex_sampler, v.uv); }
""").text
    refs = naga._function_refs(text)
    assert {"p", "helper"} <= naga._reachable("vs", refs) and "tex" not in naga._reachable("vs", refs)
    assert {"tex", "tex_sampler"} <= naga._reachable("fs", refs) and "p" not in naga._reachable("fs", refs)
    kinds = {g.name: next(iter(g.layout)) for g in naga._globals(text) or []}
    assert kinds == {"tex": "texture", "tex_sampler": "sampler", "p": "buffer"}
    # something it can't describe (a storage texture) keeps "auto"
    assert naga._globals("@group(0) @binding(0) var img: texture_storage_2d<rgba8unorm, write>;") is None
