"""The variant space: options, `requires(...)` constraints, narrowing and pruned enumeration."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from shaderkit.compiler import load_modules
from shaderkit.diagnostics import ShaderkitError, Span
from shaderkit.variants.space import UNKNOWN, VariantSpace, parse_expression, space_of

EFFECTS = Path(__file__).parent / "effects" / "variants"
CLI = Span("<command line>", 1, 1, 1, 2)

FRAGMENT = """
@fragment
def f() -> vec4:
    return vec4(1.0)
"""


def space(header: str, path: str = "fx.py") -> VariantSpace:
    """The space of a tiny effect whose module level is `header` (options and requires)."""
    return space_of(load_modules("from shaderkit.lang import *\n" + header + FRAGMENT, path))


def error(fn) -> ShaderkitError:
    with pytest.raises(ShaderkitError) as e:
        fn()
    return e.value


def where(sp: VariantSpace, text: str) -> VariantSpace:
    return sp.where(parse_expression(text, "<command line>"), text)


# ---- the space of the test effect ---------------------------------------------------------------


def relief() -> VariantSpace:
    return space_of(load_modules((EFFECTS / "relief.py").read_text(), str(EFFECTS / "relief.py")))


def test_options_with_choices_and_bools_span_the_space():
    sp = relief()
    assert {n: d.values for n, d in sp.options.items()} == {
        "MODE": (0, 1, 2, 3), "STEPS": (8, 16, 32, 64), "SHADOW": (False, True)}
    assert sp.size == 32


def test_requires_statements_become_constraints_with_their_source_text():
    sp = relief()
    assert [c.text for c in sp.constraints] == ["MODE >= 2 or STEPS == 16", "SHADOW, MODE == 3"]
    assert [c.span.line for c in sp.constraints] == [8, 9]


def test_only_reachable_combinations_are_enumerated_in_declaration_order():
    combos = relief().enumerate()
    assert len(combos) == 14  # MODE 0, 1: STEPS 16 only; SHADOW only with MODE 3
    assert combos[0] == {"MODE": 0, "STEPS": 16, "SHADOW": False}
    assert combos[-1] == {"MODE": 3, "STEPS": 64, "SHADOW": True}
    assert all(c["MODE"] >= 2 or c["STEPS"] == 16 for c in combos)
    assert all(not c["SHADOW"] or c["MODE"] == 3 for c in combos)


def test_an_option_without_choices_keeps_its_default():
    sp = space("GAIN = option(0.5)\nN = option(3)\n")
    assert sp.enumerate() == [{"GAIN": 0.5, "N": 3}]


# ---- the expression language --------------------------------------------------------------------


@pytest.mark.parametrize(("expr", "count"), [  # of the 16 combinations of A, B and N
    ("A and B", 4),
    ("A or B", 12),
    ("not A", 8),
    ("not A or B", 12),  # implication
    ("A == B", 8),
    ("A != B", 8),
    ("N >= 2", 8),
    ("1 < N <= 2", 4),  # chained
    ("N in (0, 3)", 8),
    ("N not in [0, 3]", 8),
    ("(N if A else 0) == 3", 2),
    ("N * 2 + 1 == 5", 4),
    ("N // 2 == 1 and N % 2 == 0", 4),
    ("True", 16),
])
def test_constraint_expressions_mean_what_python_means(expr, count):
    sp = space("A = option(False)\nB = option(False)\nN = option(0, choices=[0, 1, 2, 3])\n")
    assert len(where(sp, expr).enumerate()) == count


def test_two_argument_requires_is_an_implication():
    sp = space("RELIEF = option(False)\nSTEPS = option(8, choices=[8, 16, 32])\nrequires(RELIEF, STEPS >= 16)\n")
    assert sp.enumerate() == [
        {"RELIEF": False, "STEPS": 8}, {"RELIEF": False, "STEPS": 16}, {"RELIEF": False, "STEPS": 32},
        {"RELIEF": True, "STEPS": 16}, {"RELIEF": True, "STEPS": 32}]


def test_float_literals_compare_as_float32_like_option_values():
    sp = space("LOD = option(0.1, choices=[0.1, 0.5])\nrequires(LOD == 0.1)\n")
    (only,) = sp.enumerate()
    assert abs(only["LOD"] - 0.1) < 1e-7


def test_constraint_text_is_the_arguments_as_written():
    sp = space("A = option(False)\nN = option(0, choices=[0, 1])\nrequires(A, (N == 1 or N == 0))\n"
               "requires((N > 0) or not A)\n")
    assert [c.text for c in sp.constraints] == ["A, (N == 1 or N == 0)", "(N > 0) or not A"]


def test_literal_module_constants_may_appear_in_constraints():
    sp = space("MAX = 16\nSTEPS = option(8, choices=[8, 16, 32])\nrequires(STEPS <= MAX)\n")
    assert [c["STEPS"] for c in sp.enumerate()] == [8, 16]


def test_constraints_evaluate_with_three_valued_logic_on_partial_assignments():
    sp = space("A = option(False)\nB = option(False)\nrequires(not A or B)\n")
    (c,) = sp.constraints
    assert c.evaluate({}) is UNKNOWN
    assert c.evaluate({"A": False}) is True  # decided before B is assigned
    assert c.evaluate({"A": True}) is UNKNOWN
    assert c.evaluate({"A": True, "B": False}) is False


def test_an_undecided_conditional_is_known_when_both_branches_agree():
    sp = space("A = option(False)\nB = option(False)\n")
    sp = where(sp, "(1 if A else 1) == 1 and (B if A else B)")
    (c,) = sp.constraints
    assert c.evaluate({"B": True}) is True


# ---- pruning ------------------------------------------------------------------------------------


def big_space_source(n_free: int = 10) -> str:
    """20 bool options (2**20 combinations); Y_i copies X_i and one rule removes 24 more: 1,000 left."""
    xs = [f"X{i}" for i in range(n_free)]
    ys = [f"Y{i}" for i in range(n_free)]
    lines = [f"{n} = option(False)" for n in xs + ys]
    lines += [f"requires(Y{i} == X{i})" for i in range(n_free)]
    lines.append("requires(not (X0 and X1 and X2 and X3 and X4) or not (X5 or X6))")
    return "\n".join(lines) + "\n"


def test_a_2_to_the_20_space_with_1000_reachable_enumerates_fast_by_pruning():
    sp = space(big_space_source())
    assert sp.size == 2**20
    t0 = time.perf_counter()
    combos = sp.enumerate()
    elapsed = time.perf_counter() - t0
    assert len(combos) == 1000
    assert all(c[f"Y{i}"] == c[f"X{i}"] for c in combos for i in range(10))
    # the search visits a few partial assignments per result, not the 2**20 product
    assert sp.stats.nodes < 20 * 1000
    assert elapsed < 1.0


def test_pruning_does_not_depend_on_declaration_order():
    # constraints tie the first option to the last; the search assigns constrained options together
    names = [f"O{i}" for i in range(18)]
    header = "".join(f"{n} = option(False)\n" for n in names)
    header += "requires(O0 == O17)\nrequires(not O0)\n" + "".join(f"requires(not O{i})\n" for i in range(1, 17))
    sp = space(header)
    assert sp.enumerate() == [{n: False for n in names}]
    assert sp.stats.nodes < 100


# ---- narrowing ----------------------------------------------------------------------------------


def test_narrowing_restricts_an_option_to_the_given_values():
    sp = relief().narrow("MODE", ["3"], CLI).narrow("SHADOW", ["true"], CLI)
    assert [c["STEPS"] for c in sp.enumerate()] == [8, 16, 32, 64]


def test_narrowing_matches_float_choices_as_float32():
    sp = space("LOD = option(0.1, choices=[0.1, 0.5, 1.0])\n").narrow("LOD", ["0.1", "1"], CLI)
    assert [round(c["LOD"], 6) for c in sp.enumerate()] == [0.1, 1.0]


def test_a_value_outside_the_choices_names_the_option_and_its_choices():
    e = error(lambda: relief().narrow("STEPS", ["12"], CLI))
    (d,) = e.diagnostics
    assert d.code == "E706"
    assert "`STEPS`" in d.message and "8, 16, 32, 64" in d.message


def test_a_value_of_the_wrong_type_is_an_error():
    (d,) = error(lambda: relief().narrow("SHADOW", ["maybe"], CLI)).diagnostics
    assert d.code == "E706" and "SHADOW" in d.message


def test_narrowing_an_unknown_option_suggests_the_closest_name():
    (d,) = error(lambda: relief().narrow("STEP", ["8"], CLI)).diagnostics
    assert d.code == "E707"
    assert "did you mean `STEPS`" in d.hint


# ---- errors -------------------------------------------------------------------------------------


def test_an_unknown_name_in_requires_is_reported_at_its_span_with_a_suggestion():
    (d,) = error(lambda: space("STEPS = option(8, choices=[8, 16])\nrequires(STEP > 8)\n")).diagnostics
    assert d.code == "E701"
    assert "`STEP`" in d.message
    assert d.hint == "did you mean `STEPS`?"
    assert (d.span.line, d.span.col) == (3, 10)


def test_every_bad_requires_is_reported_at_once():
    e = error(lambda: space("A = option(False)\nrequires(Q)\nrequires(R)\n"))
    assert [d.code for d in e.diagnostics] == ["E701", "E701"]


@pytest.mark.parametrize(("expr", "what"), [
    ("max(N, 1) > 0", "a function call"),
    ("N.real > 0", "attribute access"),
    ('N == "a"', "a string"),
    ("N is 1", "`is`"),
    ("N << 1 == 2", "`<<`"),
])
def test_unsupported_constructs_are_named(expr, what):
    sp = space("N = option(0, choices=[0, 1])\n")
    (d,) = error(lambda: where(sp, expr)).diagnostics
    assert d.code == "E702"
    assert what in d.message


@pytest.mark.parametrize("expr", ["A == 1", "A < B", "A + 1 == 2", "N and (1 if A else False)"])
def test_mixing_bools_and_numbers_is_a_type_error(expr):
    sp = space("A = option(False)\nB = option(False)\nN = option(0, choices=[0, 1])\n")
    (d,) = error(lambda: where(sp, expr)).diagnostics
    assert d.code == "E703"


@pytest.mark.parametrize("call", ["requires()", "requires(A, A, A)", "requires(A, strict=True)"])
def test_malformed_requires_calls_are_errors(call):
    (d,) = error(lambda: space(f"A = option(False)\n{call}\n")).diagnostics
    assert d.code == "E704"


def test_division_by_zero_in_a_constraint_is_reported_with_the_assignment():
    sp = space("N = option(0, choices=[0, 1])\n")
    (d,) = error(lambda: where(sp, "4 // N == 4").enumerate()).diagnostics
    assert d.code == "E708"
    assert "N=0" in d.hint


def test_constraints_that_exclude_everything_blame_the_culprit():
    sp = space("A = option(False)\nN = option(0, choices=[0, 1])\nrequires(N > 1)\nrequires(A or N == 0)\n")
    (d,) = error(sp.enumerate).diagnostics
    assert d.code == "E705"
    assert "no variant satisfies this constraint" in d.message
    assert any("N > 1" in n for n in d.notes)
    assert not any("A or N == 0" in n for n in d.notes)


def test_constraints_that_only_conflict_together_are_all_listed():
    sp = space("A = option(False)\nrequires(A)\nrequires(not A)\n")
    (d,) = error(sp.enumerate).diagnostics
    assert "together" in d.message
    assert len(d.notes) == 2


def test_where_parse_errors_point_into_the_command_line():
    (d,) = error(lambda: parse_expression("MODE >=", "<command line>", line=2)).diagnostics
    assert d.span.file == "<command line>" and d.span.line == 2
