"""WGSL test harnesses: the backend's whole module plus a few generated entry points.

The module the WGSL backend emits is kept byte for byte (so naga compiles, and the driver runs,
the very `<entry>_body` functions an engine gets); harness code is appended after it:
- vertex entries: a `@compute` wrapper reads each invocation's Attributes from a storage
  buffer, calls `<entry>_body` and writes every Varyings field to a storage buffer. WebGPU
  vertex shaders can't write storage buffers, hence compute; the wrapper skips the `@vertex`
  wrapper's clip-space flip, so `position` comes back in the language's (GL) convention;
- fragment entries: a full-screen `@vertex` triangle and a `@fragment` entry that reads the
  Varyings of its pixel with `textureLoad(sk_in, vec2<i32>(pos.xy), slot, 0)` from an
  `rgba32uint` texture array (position from `@builtin(position)` unless given explicitly),
  calls `<entry>_body`, and writes the colour to `@location(0)` and an alive flag (1) to
  `@location(1)` (a discarded pixel keeps the clear 0); `rgba32float` targets, or the same
  bits through `rgba32uint` where an adapter can't render to `rgba32float`. A texture, not a storage buffer:
  lavapipe returns 0 from storage-buffer loads in helper invocations, which breaks derivatives
  along the full-screen triangle's clipped edge (docs/runtime.md, "Known traps");
- compute entries need nothing: the real `@compute` entry runs.

Per-invocation data is one 16-byte `vec4<u32>` slot per field (a storage-buffer element, or a
texel of one layer), float and int fields reinterpreted with `bitcast`: one binding whatever
the mix of kinds. Harness resources live in `@group(1)`: binding 0 the input slots, and for
vertex runs 1 the output slots and 2 a `vec4<u32>` with the invocation count in `x`.
"""

from __future__ import annotations

from dataclasses import dataclass

from shaderkit.backends.common import Analyses, Emitted, Writer
from shaderkit.backends.wgsl import _Module
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, StructType, Vector

__all__ = ["Slot", "WgslHarness", "emit_wgsl_harness"]

GROUP = 1
IN_BINDING, OUT_BINDING, PARAMS_BINDING = 0, 1, 2
WORKGROUP = 64  # vertex wrapper invocations per workgroup
_SWIZZLE = {1: ".x", 2: ".xy", 3: ".xyz", 4: ""}
_SCALAR = {Kind.FLOAT: "f32", Kind.INT: "i32", Kind.UINT: "u32"}


@dataclass(frozen=True)
class Slot:
    field: str
    kind: Kind
    width: int
    slot: int  # index of its vec4<u32> within the invocation's slots


@dataclass
class WgslHarness:
    emitted: Emitted  # the backend's module with the harness appended
    stage: ir.Stage
    entry: str  # the entry point to run: the harness's (vertex/fragment) or the real one
    vertex: str | None  # fragment: the full-screen vertex entry
    inputs: list[Slot]
    outputs: list[Slot]  # vertex: the Varyings fields
    out_data: str | None = None  # compute: the storage variable

    @property
    def in_slots(self) -> int:
        return len(self.inputs)

    @property
    def out_slots(self) -> int:
        return len(self.outputs)


def _vec(kind: Kind, width: int) -> str:
    return _SCALAR[kind] if width == 1 else f"vec{width}<{_SCALAR[kind]}>"


def _slots(t: StructType | None, skip_position: bool) -> list[Slot]:
    out: list[Slot] = []
    for f in t.fields if t is not None else ():
        if f.builtin == "position" and skip_position:
            continue
        assert isinstance(f.type, (Scalar, Vector)) and f.type.kind in _SCALAR, f.type
        out.append(Slot(f.name, f.type.kind, f.type.size if isinstance(f.type, Vector) else 1, len(out)))
    return out


def _read(raw_slot: str, s: Slot) -> str:
    raw = f"{raw_slot}{_SWIZZLE[s.width]}"
    return raw if s.kind is Kind.UINT else f"bitcast<{_vec(s.kind, s.width)}>({raw})"


def _write(value: str, s: Slot) -> str:
    bits = value if s.kind is Kind.UINT else f"bitcast<{_vec(Kind.UINT, s.width)}>({value})"
    pad = ", ".join(["0u"] * (4 - s.width))
    return bits if s.width == 4 else f"vec4<u32>({bits}, {pad})"


def emit_wgsl_harness(program: ir.Program, entry: str, explicit_position: bool = False,
                      uint_targets: bool = False) -> WgslHarness:
    """The module plus the harness that runs `entry` (see the module docstring).

    `uint_targets`: write the fragment colour bit-cast to `rgba32uint` (and the flag as `r32uint`)
    for adapters that can't render to `rgba32float` (wgpu's GL backend); the bits are the same.
    """
    ep = program.entry(entry)
    m = _Module(program, Analyses(program))
    module = m.emit()
    if ep.stage is ir.Stage.COMPUTE:
        from shaderkit.backends.wgsl import wgsl_type

        return WgslHarness(module, ep.stage, m.entries[ep.name], None, [], [],
                           m.out_data[wgsl_type(ep.return_type)])
    claim = m.names.claim
    inp = ep.input.type if ep.input is not None and isinstance(ep.input.type, StructType) else None
    w = Writer()
    w.line("// ---- shaderkit runtime harness (not part of the emitted module) ----")
    sk_in = claim("sk_in")
    body = m.bodies[ep.name]
    if ep.stage is ir.Stage.VERTEX:
        sk_params = claim("sk_params")
        w.line(f"@group({GROUP}) @binding({IN_BINDING}) var<storage, read> {sk_in}: array<vec4<u32>>;")
        w.line(f"@group({GROUP}) @binding({PARAMS_BINDING}) var<uniform> {sk_params}: vec4<u32>;")
        inputs = _slots(inp, False)
        rt = ep.return_type
        assert isinstance(rt, StructType)
        outputs = _slots(rt, False)
        sk_out, fn = claim("sk_out"), claim(f"sk_{ep.name}_as_compute")
        gid, i, r = claim("sk_gid"), claim("sk_i"), claim("sk_r")  # never shadow what we call
        w.line(f"@group({GROUP}) @binding({OUT_BINDING}) var<storage, read_write> {sk_out}: array<vec4<u32>>;")
        w.line()
        w.line(f"@compute @workgroup_size({WORKGROUP})")
        w.line(f"fn {fn}(@builtin(global_invocation_id) {gid}: vec3<u32>) {{")
        w.indent()
        w.line(f"let {i}: u32 = {gid}.x;")
        w.line(f"if ({i} >= {sk_params}.x) {{")
        w.line("    return;")
        w.line("}")
        args = ", ".join(_read(f"{sk_in}[{i} * {len(inputs)}u + {s.slot}u]", s) for s in inputs)
        call = f"{body}({m.type(inp)}({args}))" if inp is not None else f"{body}()"
        w.line(f"let {r}: {m.type(rt)} = {call};  // no clip-space flip: GL convention, as the DSL")
        for s in outputs:
            w.line(f"{sk_out}[{i} * {len(outputs)}u + {s.slot}u] = {_write(f'{r}.{m.field(rt, s.field)}', s)};")
        w.dedent()
        w.line("}")
        return WgslHarness(_append(module, w.finish()), ep.stage, fn, None, inputs, outputs)

    inputs = _slots(inp, not explicit_position)
    w.line(f"@group({GROUP}) @binding({IN_BINDING}) var {sk_in}: texture_2d_array<u32>;")
    out_t, vs, fs = claim("SkFragmentOut"), claim("sk_fullscreen"), claim(f"sk_{ep.name}_harness")
    pos, px, out = claim("sk_pos"), claim("sk_px"), claim("sk_out")
    w.line()
    target = "vec4<u32>" if uint_targets else "vec4<f32>"
    w.line(f"struct {out_t} {{")
    w.line(f"    @location(0) color: {target},")
    w.line(f"    @location(1) alive: {target},")
    w.line("}")
    w.line()
    w.line("// ids 0, 1, 2 -> (-1, -1), (3, -1), (-1, 3): covers the target; z = 0.5, w = 1")
    w.line("@vertex")
    w.line(f"fn {vs}(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{")
    w.line("    let p = vec2<f32>(f32((i & 1u) << 2u) - 1.0, f32((i & 2u) << 1u) - 1.0);")
    w.line("    return vec4<f32>(p, 0.5, 1.0);")
    w.line("}")
    w.line()
    w.line("@fragment")
    w.line(f"fn {fs}(@builtin(position) {pos}: vec4<f32>) -> {out_t} {{")
    w.indent()
    w.line(f"let {px}: vec2<i32> = vec2<i32>({pos}.xy);")
    by_field = {s.field: s for s in inputs}
    args = []
    for f in inp.fields if inp is not None else ():
        s = by_field.get(f.name)
        args.append(pos if s is None else _read(f"textureLoad({sk_in}, {px}, {s.slot}, 0)", s))
    call = f"{body}({m.type(inp)}({', '.join(args)}))" if inp is not None else f"{body}()"
    w.line(f"var {out}: {out_t};")
    w.line(f"{out}.color = bitcast<vec4<u32>>({call});" if uint_targets else f"{out}.color = {call};")
    w.line(f"{out}.alive = {target}(1);  // not reached by a discarded fragment")
    w.line(f"return {out};")
    w.dedent()
    w.line("}")
    return WgslHarness(_append(module, w.finish()), ep.stage, fs, vs, inputs, [])


def _append(module: Emitted, harness: Emitted) -> Emitted:
    text = module.text if module.text.endswith("\n") else module.text + "\n"
    smap = list(module.source_map) + [None] * (text.count("\n") - len(module.source_map))
    return Emitted(text + harness.text, smap + list(harness.source_map))
