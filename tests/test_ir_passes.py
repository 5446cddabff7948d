"""The IR passes (`shaderkit/ir/passes/`): their results are plain IR nodes plus side tables,
the input program is left as it was, and no backend defines a subclass of an IR node."""

from __future__ import annotations

import copy
import importlib
import inspect
import pkgutil
from dataclasses import fields, is_dataclass
from pathlib import Path

import shaderkit
import shaderkit.backends
from shaderkit.ir import nodes as ir
from shaderkit.ir.passes import hoist_loops, inline_loops, optimise
from shaderkit.ir.walk import statements

ROOT = Path(__file__).resolve().parent.parent
_IR_CLASSES = {c for _, c in inspect.getmembers(ir, inspect.isclass) if c.__module__ == ir.__name__}


def _all_nodes(x: object, out: list[object]) -> list[object]:
    """Every dataclass instance reachable from `x` (the whole tree)."""
    if is_dataclass(x) and not isinstance(x, type):
        out.append(x)
        for f in fields(x):
            _all_nodes(getattr(x, f.name), out)
    elif isinstance(x, list | tuple):
        for v in x:
            _all_nodes(v, out)
    return out


def test_crt_tables_are_a_side_table_over_plain_for_loops() -> None:
    program = shaderkit.load(ROOT / "library" / "crt.py").program
    before = copy.deepcopy(program)
    hoisted = optimise(program)
    assert program == before  # the pass built new lists; the checked program is unchanged
    body = hoisted.program.entry("crt_fs").body
    loops = [s for s in statements(body) if isinstance(s, ir.ForRange)]
    fills = [s for s in loops if hoisted.tables.fills(s) is not None]
    reads = [s for s in loops if hoisted.tables.reads(s) is not None]
    assert len(fills) == 1 and len(reads) == 1
    assert hoisted.tables.fills(fills[0]) is hoisted.tables.reads(reads[0])  # one table, both ends
    table = hoisted.tables.fills(fills[0])
    assert table.name == "k_hoisted" and table.names == ["w", "c_col"]
    # a filling loop's body is declarations only, of the names its table keeps (and their parts)
    assert all(isinstance(s, ir.Declare) for s in fills[0].body)
    assert set(table.names) <= {s.name for s in fills[0].body}
    # every node of the result is one of the IR's own classes, not a pass's subclass
    assert {type(n) for n in _all_nodes(hoisted.program, [])} - _IR_CLASSES - _type_classes() == set()


def test_an_equal_loop_elsewhere_is_not_taken_for_a_tabled_one() -> None:
    program = shaderkit.load(ROOT / "library" / "crt.py").program
    hoisted = optimise(program)
    loop = next(s for s in statements(hoisted.program.entry("crt_fs").body) if hoisted.tables.reads(s))
    twin = ir.ForRange(loop.var, loop.start, loop.stop, loop.step, list(loop.body), loop.span)
    assert twin == loop and hoisted.tables.reads(twin) is None  # keyed by identity, not value


def test_the_two_passes_compose_to_optimise() -> None:
    program = shaderkit.load(ROOT / "library" / "crt.py").program
    assert hoist_loops(inline_loops(program)).program == optimise(program).program


def test_no_backend_subclasses_an_ir_node() -> None:
    for info in pkgutil.iter_modules(shaderkit.backends.__path__):
        mod = importlib.import_module(f"shaderkit.backends.{info.name}")
        for _, cls in inspect.getmembers(mod, inspect.isclass):
            if cls.__module__ == mod.__name__:
                assert not (set(cls.__mro__[1:]) & _IR_CLASSES), f"{mod.__name__}.{cls.__name__} subclasses IR"


def _type_classes() -> set[type]:
    from shaderkit.ir import types

    return {c for _, c in inspect.getmembers(types, inspect.isclass)} | {
        c for _, c in inspect.getmembers(shaderkit.diagnostics, inspect.isclass)
    }


def test_uniformity_of_expressions() -> None:
    from shaderkit.ir.passes.uniformity import Uniformity, converge
    from shaderkit.ir.types import FLOAT

    u = ir.UniformRef("params", FLOAT)
    lane = ir.StageInput("uv", FLOAT)
    x, y = ir.Local("x", FLOAT), ir.Local("y", FLOAT)
    masked = {"plain": False, "takes_mask": True}.get
    a = Uniformity({"y"}, masked)
    assert a.uniform(ir.Binary(ir.BinaryOp.ADD, u, x, FLOAT))
    assert not a.uniform(ir.Binary(ir.BinaryOp.ADD, u, y, FLOAT))
    assert not a.uniform(lane)
    assert a.uniform(ir.Call("plain", (x,), FLOAT)) and not a.uniform(ir.Call("takes_mask", (x,), FLOAT))
    assert not a.uniform(ir.Call("unknown", (x,), FLOAT))
    # the fixpoint: each walk finds one more per-lane local until nothing is added
    chain = ["a", "b", "c"]
    rounds: list[set[str]] = []

    def walk(nonuniform: set[str]) -> tuple[int, set[str]]:
        rounds.append(set(nonuniform))
        grown = {chain[i + 1] for i, n in enumerate(chain[:-1]) if n in nonuniform}
        return len(rounds), {"a"} | grown

    assert converge(walk) == 4 and rounds[-1] == {"a", "b", "c"}
