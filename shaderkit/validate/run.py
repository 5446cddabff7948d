"""Validate one emitted output with the validator its target needs."""

from __future__ import annotations

from shaderkit.diagnostics import Diagnostic, Span
from shaderkit.emit import GLSL_TARGETS, Output
from shaderkit.ir.nodes import Program, Stage


def validate_output(program: Program, out: Output) -> list[Diagnostic]:
    """glslangValidator (+ spirv-val for glsl450) for GLSL, naga (through wgpu) for WGSL.

    Only errors count; warnings are returned with severity "warning".
    """
    if out.target in GLSL_TARGETS:
        from shaderkit.validate.glslang import ToolNotFoundError, validate_glsl

        entry = program.entry(out.entry or "")
        try:
            return validate_glsl(out.emitted, Stage(out.stage), out.target, entry_span=entry.span)
        except ToolNotFoundError as e:
            return [_unavailable(program, f"cannot validate {out.filename}: {e}")]
    if out.target == "wgsl":
        from shaderkit.validate.naga import NagaUnavailable, validate_wgsl

        try:
            return validate_wgsl(out.emitted)
        except NagaUnavailable as e:
            return [_unavailable(program, f"cannot validate {out.filename}: no WebGPU adapter for naga ({e})")]
    return []  # the NumPy module is checked by running it (crossval)


def _unavailable(program: Program, message: str) -> Diagnostic:
    """A validator that can't run fails the check (it never passes silently)."""
    span = program.entry_points[0].span if program.entry_points else Span(program.path, 1, 1, 1, 1)
    return Diagnostic("E902", message, span)
