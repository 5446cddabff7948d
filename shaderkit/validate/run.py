"""Validate emitted outputs with the validator each target needs."""

from __future__ import annotations

from collections.abc import Sequence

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
        return _validate_wgsl(program, out)
    return []  # the NumPy module is checked by running it (crossval)


def validate_outputs(items: Sequence[tuple[Program, Output]], *, workers: int | None = None) -> list[list[Diagnostic]]:
    """`validate_output` for many (program, output) pairs: `result[i]` is item i's diagnostics.

    The GLSL outputs go through `glslang.validate_glsl_batch` (glsl330 and gles300 compiled
    many to a glslangValidator process; glsl450 one process each, with spirv-val, on `workers`
    threads); WGSL through naga in this thread, meanwhile.
    """
    from shaderkit.validate.glslang import GlslJob, ToolNotFoundError, validate_glsl_batch

    results: list[list[Diagnostic]] = [[] for _ in items]
    glsl = [i for i, (_, o) in enumerate(items) if o.target in GLSL_TARGETS]
    jobs = []
    for i in glsl:
        program, out = items[i]
        entry = program.entry(out.entry or "")
        jobs.append(GlslJob(out.emitted, Stage(out.stage), out.target, entry.span))
    wgsl = [i for i, (_, o) in enumerate(items) if o.target == "wgsl"]
    if not jobs:
        for i in wgsl:
            results[i] = _validate_wgsl(*items[i])
        return results
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1) as pool:
        # glslang runs in its own processes: naga (in-process) overlaps it
        future = pool.submit(validate_glsl_batch, jobs, workers=workers)
        for i in wgsl:
            results[i] = _validate_wgsl(*items[i])
        try:
            found = future.result()
        except ToolNotFoundError as e:
            for i in glsl:
                program, out = items[i]
                results[i] = [_unavailable(program, f"cannot validate {out.filename}: {e}")]
            return results
    for i, ds in zip(glsl, found, strict=True):
        results[i] = ds
    return results


def _validate_wgsl(program: Program, out: Output) -> list[Diagnostic]:
    from shaderkit.validate.naga import NagaUnavailable, validate_wgsl

    try:
        return validate_wgsl(out.emitted)
    except NagaUnavailable as e:
        return [_unavailable(program, f"cannot validate {out.filename}: no WebGPU adapter for naga ({e})")]


def _unavailable(program: Program, message: str) -> Diagnostic:
    """A validator that can't run fails the check (it never passes silently)."""
    span = program.entry_points[0].span if program.entry_points else Span(program.path, 1, 1, 1, 1)
    return Diagnostic("E902", message, span)
