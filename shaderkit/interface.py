"""Names an engine binds by must come out of every backend unchanged.

A backend renames a user name that is a reserved word of its language (`sample`, `type`,
`filter` ...). Inside function bodies that is harmless; on the interface (entry points,
textures, uniform fields, stage inputs and outputs) it would break an engine that binds by
name, so those are refused up front, with the targets that reserve them. This runs on the IR
after checking and before any backend, which keeps the checker free of target knowledge.
"""

from __future__ import annotations

from functools import cache

from shaderkit.diagnostics import Diagnostic, Span
from shaderkit.ir.nodes import Program
from shaderkit.ir.types import StructType
from shaderkit.targets import load_table


@cache
def _reserved(member: bool) -> dict[str, frozenset[str]]:
    """Words each language won't accept unchanged: as a module-level name, or as a struct member
    (a member may share a built-in function's name, a global may not)."""
    glsl = load_table("glsl")["reserved"]
    wgsl = load_table("wgsl")["reserved"]
    g = frozenset(glsl["keywords"]) | frozenset(glsl["fields"] if member else glsl["functions"])
    w = frozenset(wgsl["keywords"]) | frozenset(wgsl["reserved"])
    return {"GLSL": g, "WGSL": w if member else w | frozenset(wgsl["predeclared"])}


def _clash(name: str, member: bool) -> list[str]:
    hits = [lang for lang, words in _reserved(member).items() if name in words]
    if name.startswith("gl_") or "__" in name:
        hits.append("GLSL")
    return sorted(set(hits))


def interface_diagnostics(program: Program) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    seen: set[tuple[str, str]] = set()

    def check(name: str, what: str, span: Span, member: bool = True) -> None:
        langs = _clash(name, member)
        if langs and (what, name) not in seen:
            seen.add((what, name))
            out.append(Diagnostic(
                "E080", f"{what} `{name}` is a reserved name in {' and '.join(langs)}", span,
                f"engines bind {what}s by name, so it can't be renamed quietly: choose another name"))

    for e in program.entry_points:
        check(e.name, "entry point", e.span, member=False)
        for st in (e.input.type if e.input else None, e.return_type):
            if isinstance(st, StructType):
                for f in st.fields:
                    if f.builtin is None:
                        check(f.name, "stage input/output", e.span)
    for t in program.textures:
        check(t.name, "texture", t.span, member=False)
    for u in program.uniforms:
        for f in u.fields:
            check(f.name, "uniform", f.span)
    return out
