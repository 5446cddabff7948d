"""GLSL test harnesses: the backend's own code, fed from textures instead of a vertex stage.

A fragment entry is run as a real fragment shader over an `(H, W)` render target. The file is
the GLSL backend's output for that entry with two pieces replaced (a subclass of its writer,
so every declaration, helper and the entry *function* are byte for byte what an engine gets):
- the stage interface: instead of `in T v_<field>;` each Varyings field is a texture
  (`sampler2D`, or `isampler2D` / `usampler2D` for int / uint fields) read with
  `texelFetch(tex, ivec2(gl_FragCoord.xy), 0)`; the colour goes to attachment 0 and a constant
  1 to attachment 1 (the "alive" flag: a discarded pixel keeps the cleared 0);
- `main()`: builds the Varyings from those reads (position from `gl_FragCoord`, or from a texture
  when the caller gave positions explicitly), calls the entry function, writes both outputs.
A vertex entry needs no harness (its unchanged shader runs under transform feedback).
"""

from __future__ import annotations

from dataclasses import dataclass

from shaderkit.backends.common import Analyses, Emitted
from shaderkit.backends.glsl import _GlslWriter, dialect
from shaderkit.backends.namer import Namer
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, StructType, Vector

__all__ = ["FragmentHarness", "HarnessInput", "emit_fragment_harness", "glsl_resource_names", "vertex_varyings"]

PROFILE = "glsl330"
_SWIZZLE = {1: ".x", 2: ".xy", 3: ".xyz", 4: ""}
_SAMPLER = {Kind.FLOAT: "sampler2D", Kind.INT: "isampler2D", Kind.UINT: "usampler2D"}


@dataclass(frozen=True)
class HarnessInput:
    field: str  # the Varyings field
    sampler: str  # the sampler uniform's name in the harness
    kind: Kind  # FLOAT -> RGBA32F, INT -> RGBA32I, UINT -> RGBA32UI texture
    width: int  # components


@dataclass
class FragmentHarness:
    emitted: Emitted
    inputs: list[HarnessInput]
    color: str  # attachment 0
    alive: str  # attachment 1
    blocks: dict[str, str]  # uniform block name -> GLSL block name
    textures: dict[str, str]  # texture name -> sampler uniform name


class _FragmentWriter(_GlslWriter):
    def __init__(self, program: ir.Program, entry: ir.EntryPoint, explicit_position: bool):
        super().__init__(program, entry, dialect(PROFILE), Analyses(program))
        self.explicit_position = explicit_position
        taken = Namer(self.d.module_names, self.g.all())
        self.inputs: list[HarnessInput] = []
        t = entry.input.type if entry.input is not None else None
        for f in t.fields if isinstance(t, StructType) else ():
            if f.builtin == "position" and not explicit_position:
                continue
            assert isinstance(f.type, (Scalar, Vector)) and f.type.kind in _SAMPLER, f.type
            width = f.type.size if isinstance(f.type, Vector) else 1
            self.inputs.append(HarnessInput(f.name, taken.fresh(f"sk_in_{f.name}"), f.type.kind, width))
        self.color = self.g.io["out_color"]
        self.alive = taken.fresh("sk_alive")
        self.px = taken.fresh("sk_px")

    def interface(self) -> None:
        w = self.w
        w.line()
        for h in self.inputs:
            w.line(f"uniform {_SAMPLER[h.kind]} {h.sampler};")
        w.line(f"layout(location = 0) out vec4 {self.color};")
        w.line(f"layout(location = 1) out vec4 {self.alive};")

    def main(self) -> None:
        w, e = self.w, self.e
        by_field = {h.field: h for h in self.inputs}
        args = []
        t = e.input.type if e.input is not None else None
        for f in t.fields if isinstance(t, StructType) else ():
            h = by_field.get(f.name)
            if h is None:  # the position builtin, read from the real fragment
                args.append("gl_FragCoord")
            else:
                args.append(f"texelFetch({h.sampler}, {self.px}, 0){_SWIZZLE[h.width]}")
        fn = self.g.functions[e.name]
        call = f"{fn}({self.type(t)}({', '.join(args)}))" if isinstance(t, StructType) else f"{fn}()"
        w.line()
        w.line("void main() {")
        w.indent()
        w.line(f"ivec2 {self.px} = ivec2(gl_FragCoord.xy);")
        w.line(f"{self.color} = {call};")
        w.line(f"{self.alive} = vec4(1.0);  // not reached by a discarded fragment")
        w.dedent()
        w.line("}")


def emit_fragment_harness(program: ir.Program, entry: str, explicit_position: bool = False) -> FragmentHarness:
    """The glsl330 fragment harness for `entry` (see the module docstring)."""
    ep = program.entry(entry)
    if ep.stage is not ir.Stage.FRAGMENT:
        raise ValueError(f"entry {entry!r} is a {ep.stage.value} entry, not a fragment entry")
    wr = _FragmentWriter(program, ep, explicit_position)
    emitted = wr.emit()
    return FragmentHarness(emitted, wr.inputs, wr.color, wr.alive, dict(wr.g.blocks), dict(wr.g.textures))


def vertex_varyings(program: ir.Program, entry: str) -> tuple[list[tuple[str, str]], dict[str, str], dict[str, str]]:
    """For the unchanged glsl330 vertex shader of `entry`: `(field, GLSL output variable)` for
    each Varyings field in order (`gl_Position` for the position builtin), the attribute names
    by field, and the uniform block names by block."""
    ep = program.entry(entry)
    wr = _GlslWriter(program, ep, dialect(PROFILE), Analyses(program))
    outs: list[tuple[str, str]] = []
    rt = ep.return_type
    for f in rt.fields if isinstance(rt, StructType) else ():
        if f.builtin is None:
            outs.append((f.name, wr.g.io["out:" + f.name]))
        else:
            outs.append((f.name, wr.d.stage_outputs["vertex"][f.builtin]))
    t = ep.input.type if ep.input is not None else None
    attrs = {f.name: wr.g.io["in:" + f.name] for f in (t.fields if isinstance(t, StructType) else ())
             if f.builtin is None}
    return outs, attrs, dict(wr.g.blocks)


def glsl_resource_names(program: ir.Program, entry: str) -> tuple[dict[str, str], dict[str, str]]:
    """GLSL block names by uniform block and sampler names by texture, for `entry`'s shader."""
    wr = _GlslWriter(program, program.entry(entry), dialect(PROFILE), Analyses(program))
    return dict(wr.g.blocks), dict(wr.g.textures)
