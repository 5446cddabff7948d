"""issue 22 item 4: the WebGPU description could not be passed to WebGPU as it was: depthStencil
had no `format`, `blend` was null for opaque effects, vertex buffers had no arrayStride and
attributes no offset, and with two vertex entries in one module the entryPoint must be named.
Here its members go to wgpu (naga + the driver) unchanged, for both CRT vertex entries; the
browser tests (tests/browser) do the same through the module's pipelineDescriptor in Chromium."""

from __future__ import annotations

import json

from conftest import missing
from pkg_helpers import build


def _snake(d):
    """WebGPU's camelCase descriptor keys as wgpu-py spells them (only the spelling changes)."""
    if isinstance(d, dict):
        return {"".join("_" + c.lower() if c.isupper() else c for c in k): _snake(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_snake(x) for x in d]
    return d


def test_the_description_is_a_valid_pipeline_descriptor_as_it_stands(tmp_path):
    from shaderkit.validate import naga

    build(tmp_path, "crt", "fade")
    crt = json.loads((tmp_path / "crt.webgpu.json").read_text())
    fade = json.loads((tmp_path / "fade.webgpu.json").read_text())
    v = next(iter(crt["variants"].values()))
    assert v["depthStencil"] == {"format": "depth24plus", "depthWriteEnabled": True, "depthCompare": "less"}
    assert "blend" not in v  # opaque: absent, not null
    assert "blend" in next(iter(fade["variants"].values()))  # alpha: a GPUBlendState
    assert [b["entryPoint"] for b in v["vertexBuffers"]] == ["fullscreen_vs", "monitor_vs"]
    assert v["vertexBuffers"][0]["buffers"] == [
        {"attribute": "pos", "arrayStride": 8, "stepMode": "vertex",
         "attributes": [{"shaderLocation": 0, "offset": 0, "format": "float32x2"}]}]

    reason = naga.unavailable_reason()
    if reason:
        missing(reason)
    device = naga.get_device()
    bgl = device.create_bind_group_layout(entries=_snake(v["bindGroupLayouts"][0]["entries"]))
    layout = device.create_pipeline_layout(bind_group_layouts=[bgl])
    module = device.create_shader_module(code=crt["modules"][v["module"]])
    for vb in v["vertexBuffers"]:
        device.create_render_pipeline(
            layout=layout, vertex={"module": module, "entry_point": vb["entryPoint"], "buffers": _snake(vb["buffers"])},
            fragment={"module": module, "entry_point": "crt_fs", "targets": [{"format": "rgba8unorm"}]},
            primitive=_snake(v["primitive"]), depth_stencil=_snake(v["depthStencil"]))
