"""Regression: the checker smuggled its own bookkeeping onto the IR it returns.

Found by: issue 17 item 4 (a review of `check/functions.py`).
Bug: `check_entry` set `entry._struct_types` on the `ir.EntryPoint` it built (not a field of
the class: `dataclasses.fields`, `replace`, equality and every reader of the IR missed it), and
the checker read it back with `getattr(e, "_struct_types", ())`; `RenderState.queue` was
assigned after the node was made.
What must hold: every IR node of a checked program carries exactly its dataclass fields (the
entries' struct types come back in the checker's own `CheckedEntry`), and the render state is
made with its queue.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from shaderkit.compiler import compile_file, compile_source

ROOT = Path(__file__).resolve().parents[2]
EFFECTS = sorted((ROOT / "library").glob("*.py")) + [ROOT / "examples" / "crt.py",
                                                     ROOT / "bench" / "effects" / "lit_parallax150.py"]


def _extra_attributes(node: object, path: str, out: list[str], seen: set[int]) -> None:
    """Every attribute of a dataclass node in the tree under `node` that is not one of its fields."""
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, (list, tuple)):
        for i, x in enumerate(node):
            _extra_attributes(x, f"{path}[{i}]", out, seen)
        return
    if isinstance(node, dict):
        for k, x in node.items():
            _extra_attributes(x, f"{path}[{k!r}]", out, seen)
        return
    if not dataclasses.is_dataclass(node) or isinstance(node, type):
        return
    names = {f.name for f in dataclasses.fields(node)}
    out += [f"{path}.{a}" for a in vars(node) if a not in names]
    for n in names:
        _extra_attributes(getattr(node, n), f"{path}.{n}", out, seen)


@pytest.mark.parametrize("path", EFFECTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_checked_ir_carries_only_its_fields(path: Path) -> None:
    program = compile_file(path)
    assert program.entry_points or program.functions
    extra: list[str] = []
    _extra_attributes(program, "program", extra, set())
    assert extra == []


def test_the_struct_types_an_entry_uses_still_reach_the_program() -> None:
    # a struct only a local of the entry holds (no parameter, no return type) is still declared
    program = compile_source('''from shaderkit.lang import *

class V(Varyings):
    pos: vec4 = builtin.position

class Pair(Struct):
    a: float
    b: float

@fragment
def fs(v: V) -> vec4:
    p = Pair(a=v.pos.x, b=v.pos.y)
    return vec4(p.a, p.b, 0.0, 1.0)
''', "pair.py")
    assert [s.name for s in program.structs] == ["V", "Pair"]
    assert not hasattr(program.entry("fs"), "_struct_types")


def test_render_state_is_made_with_its_queue() -> None:
    program = compile_source('''from shaderkit.lang import *

STATE = RenderState(blend="alpha")

class V(Varyings):
    pos: vec4 = builtin.position

@fragment
def fs(v: V) -> vec4:
    return vec4(1.0)
''', "blend.py")
    assert program.render_state.queue == "transparent" and program.render_state.blend == "alpha"
