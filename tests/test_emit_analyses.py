"""The one-walk body analysis the GLSL and WGSL writers share (`walk.body_facts`): on every
variant of every library effect, the CRT example and the bench effects, each fact equals what
the separate walks it replaced computed (written out here as they were)."""

from __future__ import annotations

from pathlib import Path

import pytest

import shaderkit
from shaderkit.backends.common import Analyses, FloatTexts
from shaderkit.backends.glsl import glsl_identifier
from shaderkit.backends.namer import NamePolicy, Namer, suffix_number, suffix_underscores
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import INT, Kind, StructType, Type, Vector, kind_of
from shaderkit.ir.walk import body_expressions, body_facts, expressions, lvalue_root, statement_expressions, statements

ROOT = Path(__file__).resolve().parent.parent
EFFECTS = sorted(
    [p for p in (ROOT / "library").glob("*.py") if not p.name.startswith("_")]
    + [ROOT / "examples" / "crt.py", *(ROOT / "bench" / "effects").glob("*.py")]
)


def _bodies(path: Path) -> list[tuple[ir.Program, list[ir.Stmt]]]:
    base = shaderkit.load(path)
    out = []
    for values in base.option_space():
        p = base.variant(**values).program
        out += [(p, f.body) for f in p.functions] + [(p, e.body) for e in p.entry_points]
    return out


def _declared(body: list[ir.Stmt]) -> list[str]:
    return [s.name if isinstance(s, ir.Declare) else s.var
            for s in statements(body) if isinstance(s, (ir.Declare, ir.ForRange))]


def _reads(body: list[ir.Stmt]) -> list[str]:
    names = [e.name for e in body_expressions(body) if isinstance(e, (ir.Local, ir.StageInput))]
    return list(dict.fromkeys(names))


def _structs(body: list[ir.Stmt]) -> list[StructType]:
    types: list[Type] = [s.type for s in statements(body) if isinstance(s, ir.Declare)]
    types += [e.type for e in body_expressions(body)]
    first: dict[str, StructType] = {}
    for t in types:
        if isinstance(t, StructType):
            first.setdefault(t.name, t)
    return list(first.values())


def _floor_ops(body: list[ir.Stmt]) -> set[tuple[ir.BinaryOp, Type]]:
    return {
        (e.op, e.type) for e in body_expressions(body)
        if isinstance(e, ir.Binary) and e.op in (ir.BinaryOp.FLOOR_DIV, ir.BinaryOp.FLOOR_MOD)
        and kind_of(e.type) is Kind.INT
    }


@pytest.mark.parametrize("path", EFFECTS, ids=lambda p: p.stem)
def test_body_facts_equal_the_separate_walks(path: Path):
    bodies = _bodies(path)
    assert bodies
    analyses: dict[int, Analyses] = {}
    for program, body in bodies:
        facts = body_facts(body)
        assert facts.declared == _declared(body)
        first_types: dict[str, Type] = {}
        for s in statements(body):
            if isinstance(s, ir.Declare):
                first_types.setdefault(s.name, s.type)
        assert facts.declared_types == first_types
        assert facts.reads == _reads(body)
        assert facts.local_reads == {
            id(s): [x.name for root in statement_expressions(s) for x in expressions(root) if isinstance(x, ir.Local)]
            for s in statements(body)
        }
        assigned = {lvalue_root(s.target) for s in statements(body) if isinstance(s, ir.Assign)}
        assert facts.assigned == assigned - {None}
        assert [t.name for t in facts.structs] == [t.name for t in _structs(body)]
        assert facts.int_floor_ops == _floor_ops(body)
        a = analyses.setdefault(id(program), Analyses(program))
        assert a.facts(body) is a.facts(body)  # walked once per compile


def test_facts_of_a_body_with_every_fact():
    """A hand-built body where each fact is non-empty (the library has no int `//`, say)."""
    s = StructType("S", ())
    ivec2 = ir.Construct(Vector(Kind.INT, 2), (ir.Literal(1, INT), ir.Literal(2, INT)))
    body: list[ir.Stmt] = [
        ir.Declare("a", INT, ir.Binary(ir.BinaryOp.FLOOR_DIV, ir.Local("n", INT), ir.Literal(2, INT), INT)),
        ir.Declare("v", ivec2.type, ir.Binary(ir.BinaryOp.FLOOR_MOD, ivec2, ivec2, ivec2.type)),
        ir.ForRange("i", ir.Literal(0, INT), ir.Local("a", INT), 1, [
            ir.Assign(ir.Swizzle(ir.Local("v", ivec2.type), (0,), INT), ir.Local("i", INT)),
            ir.Declare("a", INT, ir.Local("i", INT)),
        ]),
        ir.Declare("s", s, None),
        ir.Return(ir.StageInput("inp", INT)),
    ]
    facts = body_facts(body)
    assert facts.declared == ["a", "v", "i", "a", "s"]
    assert facts.declared_types == {"a": INT, "v": ivec2.type, "s": s}
    assert facts.reads == ["n", "a", "v", "i", "inp"]
    assert [facts.local_reads[id(x)] for x in statements(body)] == [["n"], [], ["a"], ["v", "i"], ["i"], [], []]
    assert facts.assigned == {"v"}
    assert facts.structs == [s]
    assert facts.int_floor_ops == {(ir.BinaryOp.FLOOR_DIV, INT), (ir.BinaryOp.FLOOR_MOD, ivec2.type)}


def test_float_texts_spell_each_bit_pattern_once():
    calls: list[float] = []
    texts = FloatTexts(lambda v: calls.append(v) or repr(v))
    assert [texts(v) for v in (0.0, 1.0, -0.0, 0.0, 1.0, -0.0)] == ["0.0", "1.0", "-0.0", "0.0", "1.0", "-0.0"]
    assert [repr(v) for v in calls] == ["0.0", "1.0", "-0.0"]  # -0.0 == 0.0, yet spelled apart


def test_glsl_names_layer_over_the_reserved_words():
    """A `Namer` answers as the union of the reserved words and the claimed names, and renames
    as GLSL's copied-set allocator did: a reserved or taken name gets a suffix, the reserved
    set is not grown."""
    reserved = frozenset({"texture", "x_1"})
    taken = Namer(NamePolicy(reserved, lambda n: glsl_identifier(n, reserved), suffix_number), ["x"])
    assert "texture" in taken and "x" in taken and "y" not in taken
    assert taken.claim_all(["texture", "x", "y", "y_"]) == {
        "texture": "texture_",
        "x": "x_2",  # x_1 is reserved
        "y": "y",
        "y_": "y_",
    }
    assert taken.fresh("y") == "y_1"
    assert reserved == {"texture", "x_1"} and taken.names == {"x", "texture_", "x_2", "y", "y_", "y_1"}


def test_wgsl_and_python_names_are_suffixed_with_underscores():
    policy = NamePolicy(frozenset({"loop"}), lambda n: "u" + n if n.startswith("__") else n, suffix_underscores)
    names = Namer(policy, ["a"])
    # a free legal name keeps its spelling even when listed after one that must change
    assert list(names.claim_all(["loop", "loop_", "a", "__x"]).items()) == [
        ("loop", "loop__"), ("loop_", "loop_"), ("a", "a_"), ("__x", "u__x"),
    ]  # fmt: skip
    child = names.child()
    assert child.fresh("b") == "b" and "b" not in names  # a nested scope takes on its own


def test_one_compiles_analyses_are_an_explicit_object_not_stashed_on_the_program():
    """The targets of one compile share an `Analyses`; the program itself carries nothing, and
    the text is the same with a shared object, fresh ones, or none."""
    from shaderkit.emit import TEXT_TARGETS, emit_target

    program = shaderkit.load(ROOT / "examples" / "crt.py").program
    before = dict(vars(program))
    shared = Analyses(program)
    together = {t: [o.emitted.text for o in emit_target(program, t, shared)] for t in TEXT_TARGETS}
    assert vars(program) == before  # no per-compile values hidden in the program's __dict__
    apart = {t: [o.emitted.text for o in emit_target(program, t)] for t in TEXT_TARGETS}
    assert together == apart
    other = shaderkit.load(ROOT / "library" / "crt.py").program
    # an Analyses made for another program is not used for this one
    assert [o.emitted.text for o in emit_target(other, "wgsl", shared)] == [
        o.emitted.text for o in emit_target(other, "wgsl")
    ]
