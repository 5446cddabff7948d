"""Validate one emitted output with the validator its target needs."""

from __future__ import annotations

from shaderkit.diagnostics import Diagnostic
from shaderkit.emit import GLSL_TARGETS, Output
from shaderkit.ir.nodes import Program, Stage


def validate_output(program: Program, out: Output) -> list[Diagnostic]:
    """glslangValidator (+ spirv-val for glsl450) for GLSL, naga (through wgpu) for WGSL.

    Only errors count; warnings are returned with severity "warning".
    """
    if out.target in GLSL_TARGETS:
        from shaderkit.validate.glslang import validate_glsl

        entry = program.entry(out.entry or "")
        return validate_glsl(out.emitted, Stage(out.stage), out.target, entry_span=entry.span)
    if out.target == "wgsl":
        from shaderkit.validate.naga import validate_wgsl

        return validate_wgsl(out.emitted)
    return []  # the NumPy module is checked by running it (crossval)
