"""Which backend makes which files: targets, output names, and the compute-stage capability."""

from __future__ import annotations

from dataclasses import dataclass

from shaderkit.backends.common import Analyses, Emitted
from shaderkit.ir.nodes import EntryPoint, Program, Stage
from shaderkit.passes import tree_pass

GLSL_TARGETS = ("glsl330", "glsl450", "gles300")
TEXT_TARGETS = (*GLSL_TARGETS, "wgsl")
ALL_TARGETS = (*TEXT_TARGETS, "numpy")


@dataclass
class Output:
    target: str
    filename: str  # relative to the output folder
    emitted: Emitted
    entry: str | None = None  # None for a module holding every entry point (WGSL, NumPy)
    stage: str | None = None

    def to_json(self) -> dict:
        return {"target": self.target, "file": self.filename, "entry": self.entry, "stage": self.stage}


def supports(target: str, entry: EntryPoint) -> bool:
    """glsl330 and gles300 have no compute stage."""
    return not (entry.stage is Stage.COMPUTE and target in ("glsl330", "gles300"))


def emit_target(program: Program, target: str, analyses: Analyses | None = None) -> list[Output]:
    """Every file `target` makes for `program` (one variant). Pass one `Analyses(program)` to
    every call of one compile: the targets share what they would each compute again (the GLSL
    profiles' common text above all)."""
    with tree_pass():  # the writers recurse once per operand
        return _emit(program, target, analyses if analyses is not None else Analyses(program))


def _emit(program: Program, target: str, analyses: Analyses) -> list[Output]:
    if target in GLSL_TARGETS:
        from shaderkit.backends.glsl import emit_glsl

        return [
            Output(target, f"{program.effect}.{e.name}.{target}.{e.stage.extension}",
                   emit_glsl(program, e.name, target, analyses), e.name, e.stage.value)
            for e in program.entry_points
            if supports(target, e)
        ]
    if target == "wgsl":
        from shaderkit.backends.wgsl import emit_wgsl

        return [Output(target, f"{program.effect}.wgsl", emit_wgsl(program, analyses))]
    if target == "numpy":
        from shaderkit.backends.numpy import emit_numpy

        return [Output(target, f"{program.effect}.numpy.py", emit_numpy(program))]
    raise ValueError(f"unknown target {target!r}")


GROUPS = {"all": ALL_TARGETS, "gpu": TEXT_TARGETS}  # `all` is every target, NumPy included


def parse_targets(spec: str) -> list[str]:
    """`glsl330,wgsl`, `gpu` (the four shader languages) or `all` (those and numpy) -> target
    names; ValueError names an unknown one."""
    names = [t.strip() for t in spec.split(",") if t.strip()]
    out: list[str] = []
    for n in names:
        if n in GROUPS:
            out.extend(t for t in GROUPS[n] if t not in out)
            continue
        if n not in ALL_TARGETS:
            import difflib

            close = difflib.get_close_matches(n, [*ALL_TARGETS, *GROUPS], n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ValueError(f"unknown target `{n}`{hint}; targets: {', '.join(ALL_TARGETS)}, gpu, all")
        if n not in out:
            out.append(n)
    if not out:
        raise ValueError("no target given")
    return out
