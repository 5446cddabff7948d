"""Packaged outputs for engines: a three.js ES module and a WebGPU description.

three.js (`<effect>.three.js`): `createMaterial(options)` builds a `THREE.RawShaderMaterial`
from the variant's `gles300` vertex/fragment pair. The emitted GLSL ES keeps its uniforms in a
`layout(std140) uniform Block { ... }`; three.js uploads such blocks through
`THREE.UniformsGroup` (WebGL 2), whose std140 packing we check field by field against ours
(`three_std140_offsets`). What three.js's UniformsGroup cannot express is refused with E720:
integer/bool vectors and `mat2`. Integer scalars are written through a float bit-cast
(`intBits`), because three.js stores every number of a group as a float32 (exact for
0 <= v < 2^31 - 2^23 and for small negative values; see docs/variants.md).

WebGPU (`<effect>.webgpu.json`, plus `<effect>.webgpu.js` with the same data and helpers):
per variant the WGSL module, its entry points, a bind-group layout to pass to
`device.createBindGroupLayout`, the uniform buffers' field offsets, sampler descriptors,
vertex buffer layouts and the pipeline state the effect's `RenderState` asks for.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from shaderkit.backends.text_safety import comment_text, escape_lone_surrogates
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.variants.build import VariantBuild, json_text
from shaderkit.variants.space import VariantSpace, display_value, format_value
from shaderkit.version import __version__

__all__ = ["PACKAGES", "package_files", "three_std140_offsets", "threejs_module", "webgpu_data",
           "webgpu_module"]

PACKAGES = {"threejs": "gles300", "webgpu": "wgsl"}  # package -> the target it is made from

GPU_STAGE = {"vertex": 1, "fragment": 2, "compute": 4}  # GPUShaderStage flags
DEPTH_FORMAT = "depth24plus"  # depthStencil.format of the WebGPU description (replace it to use another)


def _err(message: str, path: str, hint: str | None = None) -> ShaderkitError:
    return ShaderkitError([Diagnostic("E720", message, Span(path, 1, 1, 1, 1), hint)])


def _js(value: object) -> str:
    return escape_lone_surrogates(json.dumps(value, ensure_ascii=False))


def _num(v: object) -> str:
    """A JS number literal for a (float32) value, as short as it reads back."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return format_value(v)
    return str(v)


def _flat_columns(default: Sequence[Sequence[object]]) -> list[object]:
    """A matrix default (columns) flattened column-major, as THREE.Matrix*.fromArray wants it."""
    return [x for col in default for x in col]


def _options_json(space: VariantSpace | None, variants: Sequence[VariantBuild]) -> dict:
    """name -> {default, values, labels}: every value the option can take (not only the built ones,
    so an unbuilt combination is reported as such); labels are the spellings in variant keys."""
    out: dict[str, dict] = {}
    if space is not None:
        for d in space.options.values():
            if d.choices is not None:
                vals = list(d.choices)
            elif d.kind == "bool":
                vals = [False, True]
            else:
                vals = [d.default, *(v for v in d.values if v != d.default)]
            out[d.name] = {"default": display_value(d.default), "values": [display_value(v) for v in vals],
                           "labels": [format_value(v) for v in vals]}
        return out
    for n in list(variants[0].options) if variants else []:
        seen: list[object] = []
        for vb in variants:
            if vb.options[n] not in seen:
                seen.append(vb.options[n])
        out[n] = {"default": display_value(seen[0]), "values": [display_value(v) for v in seen],
                  "labels": [format_value(v) for v in seen]}
    return out


# ---- three.js ----------------------------------------------------------------------------------

_THREE_VEC = {"vec2": "Vector2", "vec3": "Vector3", "vec4": "Vector4"}
_THREE_SIZES = {"float": (4, 4), "int": (4, 4), "uint": (4, 4), "bool": (4, 4), "vec2": (8, 8),
                "vec3": (16, 12), "vec4": (16, 16), "mat3": (48, 48), "mat4": (64, 64)}  # (boundary, storage)


def three_std140_offsets(types: Sequence[str]) -> list[int]:
    """The offsets three.js's WebGLUniformsGroups gives a group's uniforms, in order.

    A transcription of its `prepareUniformsGroup` (16-byte chunks, a value that does not fit the
    rest of a chunk starts the next one), so we can prove it agrees with std140 for a block.
    """
    offsets: list[int] = []
    offset = 0
    chunk = 16
    for t in types:
        boundary, storage = _THREE_SIZES[t]
        chunk_offset = offset % chunk
        padding = chunk_offset % boundary
        start = chunk_offset + padding
        offset += padding
        if start != 0 and chunk - start < storage:
            offset += chunk - start
        offsets.append(offset)
        offset += storage
    return offsets


def _three_value(field: Mapping[str, Any]) -> str:
    t, d = field["type"], field["default"]
    if t == "float":
        return _num(d)
    if t in ("int", "uint"):
        return f"{'intBits' if t == 'int' else 'uintBits'}({_num(d)})"
    if t == "bool":
        return "true" if d else "false"
    if t in _THREE_VEC:
        return f"new THREE.{_THREE_VEC[t]}({', '.join(_num(x) for x in d)})"
    if t in ("mat3", "mat4"):
        cls = "Matrix3" if t == "mat3" else "Matrix4"
        return f"new THREE.{cls}().fromArray([{', '.join(_num(x) for x in _flat_columns(d))}])"
    raise AssertionError(t)


def _check_three_block(block: Mapping, path: str, effect: str) -> None:
    fields = block["fields"]
    bad = [f for f in fields if f["type"] not in _THREE_SIZES]
    if bad:
        names = ", ".join(f"`{f['name']}: {f['type']}`" for f in bad)
        raise _err(f"--package threejs: three.js's UniformsGroup cannot upload {names} of uniform block "
                   f"`{block['name']}` in `{effect}`", path,
                   "use float vectors / mat3 / mat4 in uniform blocks, or leave the three.js package out")
    theirs = three_std140_offsets([f["type"] for f in fields])
    for f, off in zip(fields, theirs, strict=True):
        if off != f["std140_offset"]:
            where = f"`{block['name']}.{f['name']}`"
            raise _err(f"--package threejs: three.js would place {where} at byte {off}, std140 at "
                       f"{f['std140_offset']}", path, "reorder the block's fields")


_THREE_BLEND = {
    "opaque": ("THREE.NormalBlending", False),
    "alpha": ("THREE.NormalBlending", False),
    "additive": ("THREE.AdditiveBlending", False),
    "premultiplied": ("THREE.NormalBlending", True),
}
_THREE_SIDE = {"none": "THREE.DoubleSide", "back": "THREE.FrontSide", "front": "THREE.BackSide"}


def threejs_module(effect: str, source: str, variants: Sequence[VariantBuild],
                   space: VariantSpace | None) -> str:
    """The ES module text of `<effect>.three.js`."""
    shaders: list[str] = []
    shader_index: dict[str, int] = {}
    layouts: list[str] = []
    layout_index: dict[str, int] = {}
    table: dict[str, dict] = {}

    def shader(text: str) -> int:
        # three.js writes `#version 300 es` itself for glslVersion GLSL3: drop ours
        body = text.split("\n", 1)[1] if text.startswith("#version") else text
        if body not in shader_index:
            shader_index[body] = len(shaders)
            shaders.append(body)
        return shader_index[body]

    for vb in variants:
        recs = vb.files.get("gles300")
        if not recs:
            raise _err("--package threejs needs the gles300 target", source)
        stages: dict[str, dict[str, int]] = {"vertex": {}, "fragment": {}}
        for r in recs:
            if r.stage in stages and r.entry is not None:
                stages[r.stage][r.entry] = shader(r.text)
        if not stages["vertex"] or not stages["fragment"]:
            raise _err(f"--package threejs: `{effect}` needs a vertex and a fragment entry point", source)
        refl = vb.reflection or {}
        for b in refl.get("uniform_blocks", []):
            _check_three_block(b, source, effect)
        code = _three_layout_code(refl)
        if code not in layout_index:
            layout_index[code] = len(layouts)
            layouts.append(code)
        table[vb.id] = {"vertex": stages["vertex"], "fragment": stages["fragment"],
                        "layout": layout_index[code]}

    options = _options_json(space, variants)
    lines = [
        f"// Generated by shaderkit {__version__} from {comment_text(source)}; do not edit.",
        f"// {len(variants)} variant(s) of `{comment_text(effect)}` as THREE.RawShaderMaterial (GLSL ES 3.00).",
        "// Uniform blocks are THREE.UniformsGroup objects (WebGL 2); textures are plain sampler uniforms.",
        "// Geometry attributes must be named as the effect's Attributes fields (see ATTRIBUTES).",
        "import * as THREE from 'three';",
        "",
        "// three.js stores every number of a UniformsGroup as a float32: an int field gets the float",
        "// whose bits are the int (exact for 0 <= v < 2**31 - 2**23).",
        "const _f32 = new Float32Array(1);",
        "const _i32 = new Int32Array(_f32.buffer);",
        "const _u32 = new Uint32Array(_f32.buffer);",
        "export function intBits(v) { _i32[0] = v; return _f32[0]; }",
        "export function uintBits(v) { _u32[0] = v; return _f32[0]; }",
        "",
        f"export const EFFECT = {_js(effect)};",
        f"export const OPTIONS = {json.dumps(options, indent=2)};",
        "",
        "// each distinct shader text once (without its #version line: three.js adds it)",
        "const SHADERS = [",
        *[f"  {_js(s)}," for s in shaders],
        "];",
        "",
        "// uniforms, uniform groups and render state, shared by variants that agree",
        "const LAYOUTS = [",
        *layouts,
        "];",
        "",
        f"export const VARIANTS = {json_text(table, depth=1).rstrip()};",
        "",
        _THREE_RUNTIME,
    ]
    return "\n".join(lines)


def _three_layout_code(refl: Mapping) -> str:
    """A JS arrow function building fresh uniform objects for one variant (values are per material)."""
    groups = []
    for b in refl.get("uniform_blocks", []):
        fields = ", ".join(f"[{_js(f['name'])}, new THREE.Uniform({_three_value(f)})]" for f in b["fields"])
        groups.append(f"group({_js(b['name'])}, [{fields}])")
    textures = ", ".join(f"{_js(t['name'])}: {{ value: null }}" for t in refl.get("textures", []))
    rs = refl.get("render_state", {})
    blending, premultiplied = _THREE_BLEND.get(rs.get("blend", "opaque"), _THREE_BLEND["opaque"])
    transparent = rs.get("blend", "opaque") != "opaque" or rs.get("queue") == "transparent"
    # per vertex entry: each reads its own Attributes struct (the CRT's quad `pos` vs a mesh's)
    attributes: dict[str, dict[str, str]] = {}
    for e in refl.get("entry_points", []):
        if e["stage"] == "vertex":
            attributes[e["name"]] = {a["name"]: a["type"] for a in e["inputs"] if "builtin" not in a}
    samplers = {t["name"]: {"filter": t["filter"], "wrap": t["wrap"]} for t in refl.get("textures", [])}
    state = (f"transparent: {_num(transparent)}, depthWrite: {_num(bool(rs.get('depth_write', True)))}, "
             f"depthTest: {_num(bool(rs.get('depth_test', True)))}, "
             f"side: {_THREE_SIDE.get(rs.get('cull', 'back'))}, "
             f"blending: {blending}, premultipliedAlpha: {_num(premultiplied)}")
    return (f"  () => ({{ groups: [{', '.join(groups)}], textures: {{ {textures} }},\n"
            f"          state: {{ {state} }},\n"
            f"          queue: {_js(rs.get('queue', 'geometry'))}, attributes: {_js(attributes)},\n"
            f"          samplers: {_js(samplers)} }}),")


_THREE_RUNTIME = r"""function group(name, fields) {
  const g = new THREE.UniformsGroup();
  g.setName(name);  // three.js binds the group to the uniform block of this name
  const byName = {};
  for (const [field, uniform] of fields) { g.add(uniform); byName[field] = uniform; }
  return { group: g, fields: byName };
}

function canonical(name, value) {
  const opt = OPTIONS[name];
  for (let i = 0; i < opt.values.length; i++) {
    const v = opt.values[i];
    const numbers = typeof v === 'number' && typeof value === 'number';
    if (v === value || (numbers && Math.fround(v) === Math.fround(value))) return opt.labels[i];
  }
  throw new Error(`${EFFECT}: option ${name} takes ${opt.labels.join(', ')}, not ${value}`);
}

/** The variant key (`MODE=3,STEPS=64,SHADOW=true`) of some option values; missing ones take their default. */
export function variantKey(options = {}) {
  for (const name of Object.keys(options)) {
    if (!(name in OPTIONS)) {
      throw new Error(`${EFFECT}: unknown option ${name} (options: ${Object.keys(OPTIONS).join(', ')})`);
    }
  }
  return Object.keys(OPTIONS)
    .map((name) => `${name}=${canonical(name, name in options ? options[name] : OPTIONS[name].default)}`)
    .join(',');
}

/**
 * The geometry attributes (name -> GLSL type) of each vertex entry point of a variant:
 * `{ entry: { name: type } }`. Name the geometry's attributes after the entry you draw with.
 */
export function ATTRIBUTES(options = {}) {
  return LAYOUTS[lookup(options).layout]().attributes;
}

function lookup(options) {
  const key = variantKey(options);
  const v = VARIANTS[key];
  if (v === undefined) {
    throw new Error(`${EFFECT}: variant ${key} was not built `
      + "(unreachable under the effect's requires(...), or narrowed away)");
  }
  return v;
}

function pick(table, name, stage) {
  const names = Object.keys(table);
  if (name === undefined) return names[0];
  if (!(name in table)) {
    throw new Error(`${EFFECT}: no ${stage} entry point ${name} (entry points: ${names.join(', ')})`);
  }
  return name;
}

// three.js constants for the effect's Texture2D(filter=..., wrap=...): every texture is sampled
// with mipmaps (as shaderkit's runtimes do), so the min filter is the mipmapped one.
const FILTERS = {
  linear: { magFilter: THREE.LinearFilter, minFilter: THREE.LinearMipmapLinearFilter },
  nearest: { magFilter: THREE.NearestFilter, minFilter: THREE.NearestMipmapNearestFilter },
};
const WRAPS = { repeat: THREE.RepeatWrapping, clamp: THREE.ClampToEdgeWrapping, mirror: THREE.MirroredRepeatWrapping };

function textureNames(material) {
  return Object.keys(material.userData.samplers).join(', ') || 'none';
}

/**
 * Bind `texture` to the effect's texture `name` of `material`, applying the sampler state the
 * effect declares (filter -> magFilter/minFilter with mipmaps, wrap -> wrapS/wrapT). A texture
 * without its own `mipmaps` gets `generateMipmaps`. Returns the texture.
 */
export function setTexture(material, name, texture) {
  const sampler = material.userData.samplers?.[name];
  if (sampler === undefined) {
    throw new Error(`${EFFECT}: no texture ${name} (textures: ${textureNames(material)})`);
  }
  if (!texture?.isTexture) throw new Error(`${EFFECT}: texture ${name} must be a THREE.Texture`);
  Object.assign(texture, FILTERS[sampler.filter]);
  texture.wrapS = texture.wrapT = WRAPS[sampler.wrap];
  if (!(texture.mipmaps && texture.mipmaps.length)) texture.generateMipmaps = true;
  texture.needsUpdate = true;
  material.uniforms[name].value = texture;
  return texture;
}

// At bind time (three.js calls this before drawing with the material): every texture set, and
// with the sampler state the effect declares, or the draw throws naming the texture.
function checkTextures() {
  for (const [name, sampler] of Object.entries(this.userData.samplers)) {
    const t = this.uniforms[name].value;
    if (!t?.isTexture) {
      throw new Error(`${EFFECT}: texture ${name} is not set (use setTexture(material, '${name}', texture))`);
    }
    const want = { ...FILTERS[sampler.filter], wrapS: WRAPS[sampler.wrap], wrapT: WRAPS[sampler.wrap] };
    for (const [key, value] of Object.entries(want)) {
      if (t[key] !== value) {
        throw new Error(`${EFFECT}: texture ${name} has ${key} ${t[key]}, but the effect declares `
          + `filter="${sampler.filter}", wrap="${sampler.wrap}" (use setTexture(material, '${name}', texture))`);
      }
    }
  }
}

/**
 * A THREE.RawShaderMaterial for one variant. `entries` names the vertex and fragment entry
 * points to use, `{ vertex: 'monitor_vs', fragment: 'crt_fs' }`; a missing one is the effect's
 * first entry of that stage, an unknown one throws, listing the entry points. Uniform values
 * live in `material.userData.blocks[BlockName][field].value`; bind textures with
 * `setTexture(material, name, texture)` (drawing with a texture unset throws).
 */
export function createMaterial(options = {}, entries = {}) {
  for (const k of Object.keys(entries)) {
    if (k !== 'vertex' && k !== 'fragment') {
      throw new Error(`${EFFECT}: createMaterial entries take vertex and fragment, not ${k}`);
    }
  }
  const v = lookup(options);
  const layout = LAYOUTS[v.layout]();
  const vertex = pick(v.vertex, entries.vertex, 'vertex');
  const fragment = pick(v.fragment, entries.fragment, 'fragment');
  const material = new THREE.RawShaderMaterial({
    name: `${EFFECT}[${variantKey(options)}]`,
    glslVersion: THREE.GLSL3,
    vertexShader: SHADERS[v.vertex[vertex]],
    fragmentShader: SHADERS[v.fragment[fragment]],
    uniforms: layout.textures,
    ...layout.state,
  });
  material.uniformsGroups = layout.groups.map((g) => g.group);
  const blocks = {};
  for (const g of layout.groups) blocks[g.group.name] = g.fields;
  material.userData.blocks = blocks;
  material.userData.queue = layout.queue;
  material.userData.entries = { vertex, fragment };
  material.userData.attributes = layout.attributes[vertex];
  material.userData.samplers = layout.samplers;
  material.onBeforeRender = checkTextures;
  return material;
}
"""


# ---- WebGPU ------------------------------------------------------------------------------------

_WGSL_SIZE = {"float": 4, "int": 4, "uint": 4, "bool": 4, "mat2": 16, "mat3": 48, "mat4": 64}
_WRAP = {"repeat": "repeat", "clamp": "clamp-to-edge", "mirror": "mirror-repeat"}
_VERTEX_FORMAT = {"float": "float32", "int": "sint32", "uint": "uint32"}
_BLEND = {
    "opaque": None,
    "alpha": {"color": {"srcFactor": "src-alpha", "dstFactor": "one-minus-src-alpha", "operation": "add"},
              "alpha": {"srcFactor": "one", "dstFactor": "one-minus-src-alpha", "operation": "add"}},
    "additive": {"color": {"srcFactor": "src-alpha", "dstFactor": "one", "operation": "add"},
                 "alpha": {"srcFactor": "one", "dstFactor": "one", "operation": "add"}},
    "premultiplied": {"color": {"srcFactor": "one", "dstFactor": "one-minus-src-alpha", "operation": "add"},
                      "alpha": {"srcFactor": "one", "dstFactor": "one-minus-src-alpha", "operation": "add"}},
}


def _display_deep(v: object) -> object:
    if isinstance(v, list | tuple):
        return [_display_deep(x) for x in v]
    return display_value(v)


def _wgsl_size(t: str) -> int:
    if t in _WGSL_SIZE:
        return _WGSL_SIZE[t]
    for prefix in ("vec", "ivec", "uvec", "bvec"):
        if t.startswith(prefix) and t[len(prefix):].isdigit():
            return 4 * int(t[len(prefix):])
    raise ValueError(f"no uniform size for {t}")


def _vertex_format(t: str) -> str | None:
    if t in _VERTEX_FORMAT:
        return _VERTEX_FORMAT[t]
    for prefix, base in (("vec", "float32"), ("ivec", "sint32"), ("uvec", "uint32")):
        if t.startswith(prefix) and t[len(prefix):].isdigit():
            return f"{base}x{t[len(prefix):]}"
    return None


def _webgpu_variant(vb: VariantBuild, module: int) -> dict:
    refl = vb.reflection or {}
    entries = refl.get("entry_points", [])
    vis_blocks: dict[str, int] = {}
    vis_textures: dict[str, int] = {}
    for e in entries:
        flag = GPU_STAGE[e["stage"]]
        for b in e["uniform_blocks"]:
            vis_blocks[b] = vis_blocks.get(b, 0) | flag
        for t in e["textures"]:
            vis_textures[t] = vis_textures.get(t, 0) | flag
    layout: list[dict] = []
    buffers: list[dict] = []
    for b in refl.get("uniform_blocks", []):
        layout.append({"binding": b["binding"], "visibility": vis_blocks.get(b["name"], 0),
                       "buffer": {"type": "uniform", "minBindingSize": b["wgsl_size"]}})
        buffers.append({"name": b["name"], "group": 0, "binding": b["binding"], "size": b["wgsl_size"],
                        "fields": [{"name": f["name"], "type": f["type"], "offset": f["wgsl_offset"],
                                    "size": _wgsl_size(f["type"]), "default": _display_deep(f["default"])}
                                   for f in b["fields"]]})
    textures: list[dict] = []
    for t in refl.get("textures", []):
        vis = vis_textures.get(t["name"], 0)
        layout.append({"binding": t["wgsl_texture_binding"], "visibility": vis,
                       "texture": {"sampleType": "float", "viewDimension": "2d"}})
        layout.append({"binding": t["wgsl_sampler_binding"], "visibility": vis,
                       "sampler": {"type": "filtering"}})
        filt = "linear" if t["filter"] == "linear" else "nearest"
        descriptor = {"magFilter": filt, "minFilter": filt, "mipmapFilter": filt,
                      "addressModeU": _WRAP[t["wrap"]], "addressModeV": _WRAP[t["wrap"]]}
        textures.append({"name": t["name"], "binding": t["wgsl_texture_binding"],
                         "sampler": {"name": t["wgsl_sampler_name"], "binding": t["wgsl_sampler_binding"],
                                     "descriptor": descriptor}})
    nb, nt = len(refl.get("uniform_blocks", [])), len(refl.get("textures", []))
    if any(e["stage"] == "compute" for e in entries):
        layout.append({"binding": nb + 2 * nt, "visibility": GPU_STAGE["compute"],
                       "buffer": {"type": "storage"}})
    layout.sort(key=lambda x: x["binding"])
    # per vertex entry, GPUVertexBufferLayouts as createRenderPipeline takes them: one buffer per
    # attribute, tightly packed (`attribute` names the field; WebGPU ignores the extra member)
    vertex_buffers = []
    for e in entries:
        if e["stage"] != "vertex":
            continue
        layouts = []
        for a in e["inputs"]:
            if "builtin" in a:
                continue
            fmt = _vertex_format(a["type"])
            layouts.append({"attribute": a["name"], "arrayStride": _wgsl_size(a["type"]), "stepMode": "vertex",
                            "attributes": [{"shaderLocation": a["location"], "offset": 0, "format": fmt}]})
        vertex_buffers.append({"entryPoint": e["name"], "buffers": layouts})
    rs = refl.get("render_state", {})
    blend = _BLEND.get(rs.get("blend", "opaque"))
    return {
        "options": {k: display_value(v) for k, v in vb.options.items()},
        "module": module,
        "entryPoints": [{"name": e["name"], "stage": e["stage"],
                         **({"workgroupSize": e["workgroup_size"]} if "workgroup_size" in e else {})}
                        for e in entries],
        "bindGroupLayouts": [{"entries": layout}],
        "uniformBuffers": buffers,
        "textures": textures,
        "vertexBuffers": vertex_buffers,
        "primitive": {"topology": "triangle-list", "frontFace": "cw", "cullMode": rs.get("cull", "back")},
        "depthStencil": {"format": DEPTH_FORMAT, "depthWriteEnabled": bool(rs.get("depth_write", True)),
                         "depthCompare": "less" if rs.get("depth_test", True) else "always"},
        # a GPUBlendState for the colour target; absent (not null) for opaque effects
        **({"blend": blend} if blend is not None else {}),
        "queue": rs.get("queue", "geometry"),
    }


def webgpu_data(effect: str, source: str, variants: Sequence[VariantBuild],
                space: VariantSpace | None) -> dict:
    modules: list[str] = []
    index: dict[str, int] = {}
    table: dict[str, dict] = {}
    for vb in variants:
        recs = vb.files.get("wgsl")
        if not recs:
            raise _err("--package webgpu needs the wgsl target", source)
        text = recs[0].text
        if text not in index:
            index[text] = len(modules)
            modules.append(text)
        table[vb.id] = _webgpu_variant(vb, index[text])
    return {
        "format": "shaderkit-webgpu/1",
        "effect": effect,
        "source": source,
        "compiler": f"shaderkit {__version__}",
        "notes": "group 0 only; visibility uses GPUShaderStage flags (VERTEX=1, FRAGMENT=2, COMPUTE=4); "
                 "clip space: the vertex wrapper flips y, so use frontFace cw; textures need a filterable "
                 "format (rgba8unorm, rgba16float, or rgba32float with the float32-filterable feature)",
        "options": _options_json(space, variants),
        "modules": modules,
        "variants": table,
    }


_WEBGPU_RUNTIME = r"""
/** The variant key (`MODE=3,STEPS=64,SHADOW=true`) of some option values; missing ones take their default. */
export function variantKey(options = {}) {
  for (const name of Object.keys(options)) {
    if (!(name in DATA.options)) throw new Error(`${DATA.effect}: unknown option ${name}`);
  }
  return Object.entries(DATA.options).map(([name, opt]) => {
    const value = name in options ? options[name] : opt.default;
    const i = opt.values.findIndex((v) => v === value
      || (typeof v === 'number' && typeof value === 'number' && Math.fround(v) === Math.fround(value)));
    if (i < 0) throw new Error(`${DATA.effect}: option ${name} takes ${opt.labels.join(', ')}, not ${value}`);
    return `${name}=${opt.labels[i]}`;
  }).join(',');
}

/** One variant's description, plus `code`, its WGSL module text. */
export function variant(options = {}) {
  const key = variantKey(options);
  const v = DATA.variants[key];
  if (v === undefined) throw new Error(`${DATA.effect}: variant ${key} was not built`);
  return { key, ...v, code: DATA.modules[v.module] };
}

/** `device.createBindGroupLayout` for the variant's group 0. */
export function createBindGroupLayout(device, v) {
  const label = `${DATA.effect}[${v.key}]`;
  return device.createBindGroupLayout({ label, entries: v.bindGroupLayouts[0].entries });
}

function entryName(v, stage, name) {
  const names = v.entryPoints.filter((e) => e.stage === stage).map((e) => e.name);
  if (name === undefined) {
    if (!names.length) throw new Error(`${DATA.effect}: no ${stage} entry point`);
    return names[0];
  }
  if (!names.includes(name)) {
    throw new Error(`${DATA.effect}: no ${stage} entry point ${name} (entry points: ${names.join(', ')})`);
  }
  return name;
}

/**
 * A whole GPURenderPipelineDescriptor for `device.createRenderPipeline`, from the variant's
 * description: `vertex` / `fragment` name the entry points (default: the first of each stage;
 * an unknown name throws, listing them), `format` the colour target's format, `depthFormat`
 * the depth buffer's (default `depthStencil.format`, depth24plus; `null`: no depth buffer).
 */
export function pipelineDescriptor(v, { module, layout, format, vertex, fragment, depthFormat } = {}) {
  if (module === undefined || layout === undefined || format === undefined) {
    throw new Error(`${DATA.effect}: pipelineDescriptor needs module, layout and format`);
  }
  const vs = entryName(v, 'vertex', vertex);
  const fs = entryName(v, 'fragment', fragment);
  const target = v.blend === undefined ? { format } : { format, blend: v.blend };
  const descriptor = {
    label: `${DATA.effect}[${v.key}]`,
    layout,
    vertex: { module, entryPoint: vs, buffers: v.vertexBuffers.find((b) => b.entryPoint === vs).buffers },
    fragment: { module, entryPoint: fs, targets: [target] },
    primitive: v.primitive,
  };
  if (depthFormat !== null) {
    descriptor.depthStencil = { ...v.depthStencil, format: depthFormat ?? v.depthStencil.format };
  }
  return descriptor;
}

/**
 * `device.createBindGroup` for group 0: `buffers` maps each uniform buffer's name to a GPUBuffer,
 * `textures` each texture's name to a GPUTexture (or a GPUTextureView); samplers are made from
 * the effect's filter/wrap (`textures[].sampler.descriptor`). A missing one throws, naming it.
 */
export function createBindGroup(device, v, layout, { buffers = {}, textures = {} } = {}) {
  const entries = [];
  for (const b of v.uniformBuffers) {
    if (!(b.name in buffers)) throw new Error(`${DATA.effect}: uniform buffer ${b.name} is not given`);
    entries.push({ binding: b.binding, resource: { buffer: buffers[b.name] } });
  }
  for (const t of v.textures) {
    const tex = textures[t.name];
    if (tex === undefined) {
      const names = v.textures.map((x) => x.name).join(', ');
      throw new Error(`${DATA.effect}: texture ${t.name} is not given (textures: ${names})`);
    }
    const view = typeof tex.createView === 'function' ? tex.createView() : tex;
    entries.push({ binding: t.binding, resource: view });
    entries.push({ binding: t.sampler.binding, resource: device.createSampler(t.sampler.descriptor) });
  }
  for (const name of [...Object.keys(buffers), ...Object.keys(textures)]) {
    if (!v.uniformBuffers.some((b) => b.name === name) && !v.textures.some((t) => t.name === name)) {
      throw new Error(`${DATA.effect}: no uniform buffer or texture ${name}`);
    }
  }
  return device.createBindGroup({ label: `${DATA.effect}[${v.key}]`, layout, entries });
}

const SCALAR = { float: 'setFloat32', int: 'setInt32', uint: 'setUint32', bool: 'setUint32' };

/**
 * The bytes of uniform buffer `name` (WGSL layout): `values` by field name, defaults for the rest.
 * Vectors are arrays; matrices are arrays of columns (or flat, column-major). Bools are u32 0/1.
 */
export function packUniforms(v, name, values = {}) {
  const b = v.uniformBuffers.find((x) => x.name === name);
  if (b === undefined) throw new Error(`${DATA.effect}: no uniform buffer ${name}`);
  const view = new DataView(new ArrayBuffer(b.size));
  for (const f of b.fields) {
    const value = f.name in values ? values[f.name] : f.default;
    const base = f.type.replace(/[0-9]+$/, '');
    const n = Number(f.type.match(/[0-9]+$/)?.[0] ?? 1);
    if (base === 'mat') {
      // WGSL: mat2 columns are 8 bytes apart, mat3 and mat4 columns 16
      const cols = Array.isArray(value[0]) ? value
        : Array.from({ length: n }, (_, c) => value.slice(c * n, c * n + n));
      const stride = n === 2 ? 8 : 16;
      cols.forEach((col, c) => col.forEach((x, r) => {
        view.setFloat32(f.offset + c * stride + 4 * r, x, true);
      }));
      continue;
    }
    const kind = { vec: 'float', ivec: 'int', uvec: 'uint', bvec: 'bool' }[base] ?? f.type;
    const items = Array.isArray(value) ? value : [value];
    items.forEach((x, i) => view[SCALAR[kind]](f.offset + 4 * i, kind === 'bool' ? (x ? 1 : 0) : x, true));
  }
  return view.buffer;
}
"""


def webgpu_module(data: Mapping) -> str:
    effect = comment_text(data["effect"])  # (outside text, in comments: kept inside them)
    return (f"// Generated by shaderkit {__version__} from {comment_text(data['source'])}; do not edit.\n"
            f"// WebGPU variants of `{effect}`: the data of {effect}.webgpu.json, with helpers.\n"
            f"export const DATA = {json_text(data, depth=3).rstrip()};\n" + _WEBGPU_RUNTIME)


def package_files(kinds: Sequence[str], variants: Sequence[VariantBuild],
                  spaces: Mapping[str, VariantSpace]) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """(relative path -> text, effect -> {package kind: path}) for every effect in `variants`."""
    by_effect: dict[str, list[VariantBuild]] = {}
    for vb in variants:
        by_effect.setdefault(vb.effect, []).append(vb)
    files: dict[str, str] = {}
    index: dict[str, dict[str, str]] = {}
    for effect, vbs in by_effect.items():
        source = vbs[0].source
        space = spaces.get(effect)
        for kind in kinds:
            if kind == "threejs":
                path = f"{effect}.three.js"
                files[path] = threejs_module(effect, source, vbs, space)
                index.setdefault(effect, {})["threejs"] = path
            elif kind == "webgpu":
                data = webgpu_data(effect, source, vbs, space)
                files[f"{effect}.webgpu.json"] = json_text(data, depth=3)  # a line per variant
                files[f"{effect}.webgpu.js"] = webgpu_module(data)
                index.setdefault(effect, {})["webgpu"] = f"{effect}.webgpu.json"
                index[effect]["webgpu-js"] = f"{effect}.webgpu.js"
            else:
                raise ValueError(f"unknown package {kind!r}")
    return files, index
