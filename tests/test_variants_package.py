"""Engine packages: the three.js module and the WebGPU description.

The JavaScript is checked by node (`node --check`, and by running it). three.js itself is not
installed here, so the three.js module runs against a small recording stand-in for the `three`
package (it records what the module asks three.js to build; it decides nothing). The WebGPU
bind-group layouts are created for real with wgpu and used to build the variant's pipeline.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
from conftest import missing
from hypothesis import given
from hypothesis import strategies as st

from shaderkit.commands import main
from shaderkit.compiler import load_modules
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir.layout import layout
from shaderkit.ir.types import Kind, Matrix, Scalar, Vector
from shaderkit.variants.build import EffectSource, build_variants
from shaderkit.variants.package import package_files, three_std140_offsets

EFFECTS = Path(__file__).parent / "effects" / "variants"
RELIEF = str(EFFECTS / "relief.py")


@pytest.fixture(scope="module")
def node() -> str:
    path = shutil.which("node")
    if path is None:
        missing("node is not on PATH")
    return path  # type: ignore[return-value]


@pytest.fixture(scope="module")
def packaged(tmp_path_factory) -> Path:
    """relief, MODE 2 and 3, packaged for both engines (no validation: the build tests do that)."""
    out = tmp_path_factory.mktemp("pkg") / "out"
    code = main(["variants", RELIEF, "-t", "glsl330", "-o", str(out), "--no-cache", "--no-validate",
                 "--option", "MODE=2,3", "--option", "STEPS=8,16", "--package", "threejs,webgpu"])
    assert code == 0
    return out


def node_run(node: str, script: str, cwd: Path) -> dict:
    (cwd / "probe.mjs").write_text(script)
    done = subprocess.run([node, "probe.mjs"], cwd=cwd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


# ---- files and manifest ------------------------------------------------------------------------


def test_packages_are_written_next_to_the_manifest_and_listed_in_it(packaged):
    m = json.loads((packaged / "manifest.json").read_text())
    (effect,) = m["effects"]
    assert effect["packages"] == {"threejs": "relief.three.js", "webgpu": "relief.webgpu.json",
                                  "webgpu-js": "relief.webgpu.js"}
    assert "gles300" in m["targets"] and "wgsl" in m["targets"]  # added for the packages
    for name in effect["packages"].values():
        assert (packaged / name).is_file()


@pytest.mark.parametrize("name", ["relief.three.js", "relief.webgpu.js"])
def test_the_generated_javascript_parses(node, packaged, name):
    done = subprocess.run([node, "--check", str(packaged / name)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr


# ---- three.js -----------------------------------------------------------------------------------

STAND_IN = """
// records constructor arguments; just enough of three's API for the generated module
export const GLSL3 = '300 es';
export const NormalBlending = 'NormalBlending', AdditiveBlending = 'AdditiveBlending';
export const FrontSide = 'FrontSide', BackSide = 'BackSide', DoubleSide = 'DoubleSide';
class V { constructor(...c) { this.c = c; } toJSON() { return { [this.constructor.name]: this.c }; } }
export class Vector2 extends V {}
export class Vector3 extends V {}
export class Vector4 extends V {}
class M {
  fromArray(a) { this.elements = a; return this; }
  toJSON() { return { [this.constructor.name]: this.elements }; }
}
export class Matrix3 extends M {}
export class Matrix4 extends M {}
export class Uniform { constructor(value) { this.value = value; } }
export class UniformsGroup {
  constructor() { this.uniforms = []; this.name = ''; }
  setName(n) { this.name = n; return this; }
  add(u) { this.uniforms.push(u); return this; }
}
export class RawShaderMaterial { constructor(p) { Object.assign(this, p); this.userData = {}; } }
"""


@pytest.fixture(scope="module")
def three_env(packaged, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("three")
    pkg = root / "node_modules" / "three"
    pkg.mkdir(parents=True)
    (pkg / "package.json").write_text(json.dumps({"name": "three", "type": "module", "main": "index.js"}))
    (pkg / "index.js").write_text(STAND_IN)
    shutil.copy(packaged / "relief.three.js", root / "relief.three.js")
    return root


def test_create_material_builds_a_raw_shader_material_for_the_variant(node, three_env):
    got = node_run(node, """
import * as fx from './relief.three.js';
const m = fx.createMaterial({ MODE: 3, STEPS: 8, SHADOW: true });
const g = m.uniformsGroups[0];
console.log(JSON.stringify({
  name: m.name, glslVersion: m.glslVersion, vertex: m.vertexShader.split('\\n')[0],
  hasVersion: /#version/.test(m.vertexShader + m.fragmentShader),
  usesBlock: m.fragmentShader.includes('uniform Params'),
  textures: m.uniforms, group: g.name, fields: g.uniforms.map((u) => u.value),
  byName: Object.keys(m.userData.blocks.Params), tint: m.userData.blocks.Params.tint.value,
  state: [m.transparent, m.depthWrite, m.depthTest, m.side, m.blending, m.premultipliedAlpha],
  queue: m.userData.queue, attributes: fx.ATTRIBUTES({ MODE: 2, STEPS: 8 }),
  key: fx.variantKey({ MODE: 2 }), keyDefault: fx.variantKey(),
}));
""", three_env)
    assert got["name"] == "relief[MODE=3,STEPS=8,SHADOW=true]"
    assert got["glslVersion"] == "300 es"
    assert got["vertex"] == "precision highp float;"  # three.js writes the #version line itself
    assert not got["hasVersion"] and got["usesBlock"]
    assert got["textures"] == {"albedo": {"value": None}, "height": {"value": None}}
    assert got["group"] == "Params"  # bound to the GLSL uniform block by name
    assert got["fields"] == [{"Vector3": [0.3, 0.5, 0.8]}, 0.05, {"Vector4": [1, 1, 1, 1]},
                             {"Matrix4": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}]
    assert got["byName"] == ["light_dir", "height_scale", "tint", "model"]
    # RenderState(blend="alpha", depth_write=False, cull="back")
    assert got["state"] == [True, False, True, "FrontSide", "NormalBlending", False]
    assert got["queue"] == "transparent"
    assert got["attributes"] == {"mesh": {"pos": "vec3", "uv": "vec2"}}  # per vertex entry (issue 22)
    assert got["key"] == "MODE=2,STEPS=16,SHADOW=false"
    assert got["keyDefault"] == "MODE=0,STEPS=16,SHADOW=false"


def test_create_material_refuses_variants_that_were_not_built(node, three_env):
    got = node_run(node, """
import * as fx from './relief.three.js';
const errors = [];
for (const opts of [{ MODE: 2, SHADOW: true }, { MODE: 1 }, { STEPS: 12 }, { MOOD: 1 }]) {
  try { fx.createMaterial(opts); errors.push(null); } catch (e) { errors.push(e.message); }
}
console.log(JSON.stringify(errors));
""", three_env)
    assert "MODE=2,STEPS=16,SHADOW=true was not built" in got[0]  # unreachable: SHADOW needs MODE 3
    assert "MODE=1,STEPS=16,SHADOW=false was not built" in got[1]  # narrowed away on the command line
    assert "option STEPS takes 8, 16, 32, 64, not 12" in got[2]
    assert "unknown option MOOD" in got[3]


def test_int_fields_are_bit_cast_for_three_uniform_groups(node, three_env):
    got = node_run(node, """
import { intBits, uintBits } from './relief.three.js';
const f = new Float32Array([intBits(7), uintBits(4000000000), intBits(-1)]);
console.log(JSON.stringify(Array.from(new Int32Array(f.buffer)).concat(Array.from(new Uint32Array(f.buffer)))));
""", three_env)
    assert got[0] == 7 and got[4] == 4000000000


_TYPES = {"float": Scalar(Kind.FLOAT), "int": Scalar(Kind.INT), "bool": Scalar(Kind.BOOL),
          "vec2": Vector(Kind.FLOAT, 2), "vec3": Vector(Kind.FLOAT, 3),
          "vec4": Vector(Kind.FLOAT, 4), "mat3": Matrix(3), "mat4": Matrix(4)}


@given(st.lists(st.sampled_from(sorted(_TYPES)), min_size=1, max_size=12))
def test_three_js_packs_every_supported_block_exactly_like_std140(names):
    offsets, _ = layout([_TYPES[n] for n in names], "std140")
    assert three_std140_offsets(names) == offsets


def test_a_block_three_js_cannot_upload_is_refused():
    src = """from shaderkit.lang import *
class P(Uniforms):
    cells: ivec2 = ivec2(4, 4)
class Quad(Attributes):
    pos: vec2
class V2F(Varyings):
    position: vec4 = builtin.position
@vertex
def vs(p: P, a: Quad) -> V2F:
    return V2F(position=vec4(a.pos * float(p.cells.x), 0.0, 1.0))
@fragment
def fs(p: P, v: V2F) -> vec4:
    return vec4(float(p.cells.y))
"""
    src_obj = EffectSource(load_modules(src, "cells.py"))
    result = build_variants(src_obj, None, ["gles300"], jobs=1, validate=False)
    with pytest.raises(ShaderkitError) as e:
        package_files(["threejs"], result.variants, result.spaces)
    (d,) = e.value.diagnostics
    assert d.code == "E720" and "`cells: ivec2`" in d.message


# ---- WebGPU -------------------------------------------------------------------------------------


def test_the_webgpu_description_has_layouts_buffers_and_modules(packaged):
    data = json.loads((packaged / "relief.webgpu.json").read_text())
    v = data["variants"]["MODE=3,STEPS=8,SHADOW=true"]
    assert data["modules"][v["module"]].lstrip().startswith(("//", "struct", "@", "fn", "var", "const", "alias"))
    assert v["entryPoints"] == [{"name": "mesh", "stage": "vertex"}, {"name": "shade", "stage": "fragment"}]
    entries = v["bindGroupLayouts"][0]["entries"]
    assert entries[0] == {"binding": 0, "visibility": 3, "buffer": {"type": "uniform", "minBindingSize": 96}}
    assert entries[1] == {"binding": 1, "visibility": 2, "texture": {"sampleType": "float", "viewDimension": "2d"}}
    assert entries[2] == {"binding": 2, "visibility": 2, "sampler": {"type": "filtering"}}
    (buf,) = v["uniformBuffers"]
    assert [(f["name"], f["offset"], f["size"]) for f in buf["fields"]] == [
        ("light_dir", 0, 12), ("height_scale", 12, 4), ("tint", 16, 16), ("model", 32, 64)]
    assert v["textures"][0]["sampler"]["descriptor"]["addressModeU"] == "repeat"
    assert v["vertexBuffers"] == [{"entryPoint": "mesh", "buffers": [
        {"attribute": "pos", "arrayStride": 12, "stepMode": "vertex",
         "attributes": [{"shaderLocation": 0, "offset": 0, "format": "float32x3"}]},
        {"attribute": "uv", "arrayStride": 8, "stepMode": "vertex",
         "attributes": [{"shaderLocation": 1, "offset": 0, "format": "float32x2"}]}]}]
    assert v["primitive"]["frontFace"] == "cw" and v["depthStencil"]["depthWriteEnabled"] is False
    assert v["depthStencil"]["format"] == "depth24plus"  # createRenderPipeline requires it
    assert v["blend"]["color"] == {"srcFactor": "src-alpha", "dstFactor": "one-minus-src-alpha",
                                   "operation": "add"}
    assert len(data["modules"]) == len(data["variants"]) <= 6


def test_pack_uniforms_writes_fields_at_their_wgsl_offsets(node, packaged, tmp_path):
    shutil.copy(packaged / "relief.webgpu.js", tmp_path / "relief.webgpu.js")
    got = node_run(node, """
import { variant, packUniforms } from './relief.webgpu.js';
const v = variant({ MODE: 3, STEPS: 8, SHADOW: true });
const model = [[2, 0, 0, 0], [0, 3, 0, 0], [0, 0, 4, 0], [5, 6, 7, 1]];
const bytes = packUniforms(v, 'Params', { height_scale: 0.25, model });
const f = Array.from(new Float32Array(bytes));
console.log(JSON.stringify({ key: v.key, size: bytes.byteLength, f, code: v.code.length > 0 }));
""", tmp_path)
    assert got["key"] == "MODE=3,STEPS=8,SHADOW=true" and got["size"] == 96 and got["code"]
    f = got["f"]
    assert f[0:3] == pytest.approx([0.3, 0.5, 0.8]) and f[3] == 0.25  # vec3 then a float in its tail
    assert f[4:8] == [1, 1, 1, 1]
    assert f[8:24] == [2, 0, 0, 0, 0, 3, 0, 0, 0, 0, 4, 0, 5, 6, 7, 1]  # column-major


def _snake(d):
    """WebGPU's camelCase descriptor keys as wgpu-py spells them."""
    if isinstance(d, dict):
        return {"".join("_" + c.lower() if c.isupper() else c for c in k): _snake(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_snake(x) for x in d]
    return d


def test_the_bind_group_layout_creates_a_pipeline_for_the_wgsl_module(packaged):
    from shaderkit.validate import naga

    reason = naga.unavailable_reason()
    if reason:
        missing(reason)
    device = naga.get_device()
    data = json.loads((packaged / "relief.webgpu.json").read_text())
    for key, v in data["variants"].items():
        bgl = device.create_bind_group_layout(entries=_snake(v["bindGroupLayouts"][0]["entries"]))
        layout_ = device.create_pipeline_layout(bind_group_layouts=[bgl])
        module = device.create_shader_module(code=data["modules"][v["module"]])
        (vb,) = v["vertexBuffers"]
        buffers = _snake(vb["buffers"])
        target = {"format": "rgba8unorm"}
        if "blend" in v:  # absent, not null, for opaque effects
            target["blend"] = _snake(v["blend"])
        device.create_render_pipeline(
            layout=layout_, label=key,
            vertex={"module": module, "entry_point": "mesh", "buffers": buffers},
            fragment={"module": module, "entry_point": "shade", "targets": [target]},
            primitive={"topology": "triangle-list", "front_face": "cw", "cull_mode": v["primitive"]["cullMode"]},
        )
