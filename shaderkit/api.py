"""The Python API: `shaderkit.load(path) -> Effect`."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

from shaderkit.compiler import Include, check_program, include_paths, load_modules, option_decls, texture_names
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.emit import ALL_TARGETS, GLSL_TARGETS, Analyses, Output, emit_target
from shaderkit.interface import interface_diagnostics
from shaderkit.ir.nodes import Program
from shaderkit.reflect import reflect


@dataclass(frozen=True)
class EntryPointInfo:
    name: str
    stage: str


def checked_interface(program: Program) -> Program:
    diags = interface_diagnostics(program)
    if diags:
        raise ShaderkitError(diags)
    return program


def option_space(decls) -> list[dict[str, object]]:
    """Every combination of option values: bools take both, `choices` each choice, others the default."""
    names = list(decls)
    values = []
    for n in names:
        d = decls[n]
        if d.choices is not None:
            values.append(list(d.choices))
        elif isinstance(d.default, bool):
            values.append([False, True])
        else:
            values.append([d.default])
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]


class Effect:
    """One effect compiled for one set of option values (one variant)."""

    def __init__(self, text: str, path: str, options: dict[str, object] | None = None,
                 include: Include = None):
        self.path = path
        self.include = include_paths(include, path)
        self.modules = load_modules(text, path, self.include)
        self.program: Program = checked_interface(check_program(self.modules, options))
        self.options = dict(self.program.options)
        self._outputs: dict[str, list[Output]] = {}
        self._analyses = Analyses(self.program)  # shared by this variant's targets

    @property
    def name(self) -> str:
        return self.program.effect

    @property
    def entry_points(self) -> list[EntryPointInfo]:
        return [EntryPointInfo(e.name, e.stage.value) for e in self.program.entry_points]

    @property
    def reflection(self) -> dict:
        return reflect(self.program)

    def option_space(self) -> list[dict[str, object]]:
        return option_space(option_decls(self.modules))

    def variant(self, **options: object) -> Effect:
        """The same effect with some options changed."""
        merged = {**self.options, **options}
        e = Effect.__new__(Effect)
        e.path, e.include, e.modules = self.path, self.include, self.modules
        e.program = checked_interface(check_program(self.modules, merged))
        e.options = dict(e.program.options)
        e._outputs = {}
        e._analyses = Analyses(e.program)
        return e

    def outputs(self, target: str) -> list[Output]:
        if target not in ALL_TARGETS:
            raise ShaderkitError([Diagnostic("E003", f"unknown target `{target}`", Span(self.path, 0, 0, 0, 0))])
        if target not in self._outputs:
            self._outputs[target] = emit_target(self.program, target, self._analyses)
        return self._outputs[target]

    def compile(self, target: str, entry: str | None = None) -> str:
        """Source text for `target`. GLSL is one stage per entry point: name `entry` when the
        effect has more than one."""
        outs = self.outputs(target)
        if target in GLSL_TARGETS:
            names = [o.entry for o in outs]
            if entry is None:
                if len(outs) != 1:
                    raise ValueError(f"{self.name} has entry points {names}: pass entry=...")
                return outs[0].emitted.text
            for o in outs:
                if o.entry == entry:
                    return o.emitted.text
            raise KeyError(f"no entry point {entry!r} for {target} (entry points: {names})")
        return outs[0].emitted.text

    def numpy_source(self) -> str:
        """The NumPy reference module's source: readable, importable on its own."""
        return self.compile("numpy")

    def numpy_module(self):
        """The NumPy reference module, imported (once per variant)."""
        if getattr(self, "_numpy_module", None) is None:
            from shaderkit.runtime.numpy_runner import load_module

            opts = "_".join(f"{k}{v}" for k, v in sorted(self.options.items()))
            name = f"shaderkit_effect_{self.name}_{abs(hash((self.path, opts))):x}"
            self._numpy_module = load_module(self.outputs("numpy")[0].emitted, name)
        return self._numpy_module

    def run(self, entry: str, backend: str = "numpy", inputs: dict | None = None, uniforms: dict | None = None,
            textures: dict | None = None, grid: tuple[int, ...] | None = None) -> dict:
        """Run entry point `entry` over a batch of invocations and return its outputs.

        inputs: the stage inputs by field name, arrays whose leading axes are the invocations
        (`(N, k)` or, for fragment entries, an `(H, W, k)` grid); uniforms: values by field name
        (missing ones take their defaults; matrices are math matrices `m[row, col]`); textures:
        float32 `(H, W, C)` arrays, row 0 sampled at v = 0; grid: `(H, W)` for a fragment entry
        without array inputs, `(X, Y, Z)` for a compute entry. Returns a vertex entry's Varyings
        fields by name (`position` included), a fragment entry's `color` (and `discarded` when
        it can discard), a compute entry's `value`. backend: a name registered in
        `shaderkit.runtime.backend`: "numpy" (the reference module), "glsl" (the emitted GLSL on
        OpenGL through moderngl) or "wgsl" (the emitted WGSL on WebGPU through wgpu); another
        name raises `ShaderInputError` listing the registered ones. Bad arguments raise
        `shaderkit.runtime.npshader.ShaderInputError` naming the argument, before anything
        runs: integers outside their 32-bit type, a run whose estimated memory is over
        `SHADERKIT_RUN_MEMORY` (default half the physical memory), a texture over the device's
        size; targets and batches over the device's sizes are tiled (docs/runtime.md, "Limits").
        A texture the effect declares but this variant doesn't sample is ignored (one set of test
        textures serves every variant); a name the effect doesn't declare at all is refused, with
        the closest name it has."""
        from shaderkit.runtime.backend import get_backend  # unknown names: the registered ones listed

        runtime = get_backend(backend)
        return runtime.run(self, entry, inputs, uniforms, self._sampled(entry, textures), grid)


    def _sampled(self, entry: str, textures: dict | None) -> dict | None:
        from shaderkit.runtime.inputs import drop_unsampled

        e = next((x for x in self.program.entry_points if x.name == entry), None)
        if e is None:
            return textures  # the runner names the entry points
        return drop_unsampled(textures, e.textures, texture_names(self.modules))  # type: ignore[return-value]


def load(path: str | Path, options: dict[str, object] | None = None, include: Include = None) -> Effect:
    """Compile the effect at `path`; user mistakes raise `ShaderkitError` with every diagnostic."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ShaderkitError([Diagnostic("E004", f"cannot read `{p}`: {e}", Span(str(p), 0, 0, 0, 0))]) from None
    return Effect(text, str(p), options, include)


def load_source(text: str, path: str = "effect.py", options: dict[str, object] | None = None,
                include: Include = None) -> Effect:
    return Effect(text, path, options, include)
