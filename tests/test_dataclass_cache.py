"""shaderkit.dataclass_cache.dataclass makes the standard library's dataclasses: same fields,
equality, hashing, frozenness (under the tests, SHADERKIT_CHECK_FROZEN=1), `replace`, defaults;
only how the methods are compiled differs, and outside the tests a frozen class is built without
its frozen check, every other method the same."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import pytest

from shaderkit.dataclass_cache import dataclass, field


@dataclass(frozen=True)
class Point:
    x: int
    y: int = 2
    tags: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class Slotted:
    a: int
    b: str = "b"


@dataclass
class Plain:
    items: list[int] = field(default_factory=list)


@pytest.mark.parametrize("cls", [Point, Slotted])
def test_a_frozen_class_is_frozen_equal_and_hashable(cls) -> None:
    one, two = cls(1), cls(1)
    assert one == two and hash(one) == hash(two) and one is not two
    assert dataclasses.is_dataclass(one)
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.__setattr__(dataclasses.fields(cls)[0].name, 5)
    assert dataclasses.replace(one, **{dataclasses.fields(cls)[0].name: 7}) != one


def test_fields_and_defaults_are_the_standard_librarys() -> None:
    p = Point(1)
    assert (p.x, p.y, p.tags) == (1, 2, ())
    assert [f.name for f in dataclasses.fields(Point)] == ["x", "y", "tags"]
    assert repr(p) == "Point(x=1, y=2, tags=())"
    assert Point(1, y=3) != p and Point(1, 2) == p
    assert vars(p) == {"x": 1, "y": 2, "tags": ()}  # stored in the instance's dict


def test_a_slotted_frozen_class_keeps_its_slots() -> None:
    s = Slotted(3)
    assert not hasattr(s, "__dict__") and (s.a, s.b) == (3, "b")


def test_default_factories_are_fresh_per_instance() -> None:
    a, b = Plain(), Plain()
    a.items.append(1)
    assert b.items == []


def test_the_suite_checks_frozen_classes_frozen() -> None:
    from shaderkit.diagnostics import Span

    assert os.environ.get("SHADERKIT_CHECK_FROZEN") == "1"
    with pytest.raises(dataclasses.FrozenInstanceError):
        Span("f", 1, 1, 1, 2).line = 3  # type: ignore[misc]


_OUTSIDE_THE_TESTS = """
import dataclasses
from shaderkit.dataclass_cache import dataclass
from shaderkit.diagnostics import Span

@dataclass(frozen=True)
class Point:
    x: int
    y: int = 2

@dataclass(frozen=True, eq=False)
class Node:
    x: int

@dataclass(frozen=True, slots=True)
class Slotted:
    a: int

a, b = Span("f", 1, 2, 3, 4), Span("f", 1, 2, 3, 4)
assert a == b and hash(a) == hash(b) and a is not b and hash(a) == hash(("f", 1, 2, 3, 4))
assert hash(Point(1)) == hash((1, 2)) and Point(1) == Point(1, 2) and {Point(1): 0}[Point(1, 2)] == 0
n = Node(1)  # eq=False: identity equality and hashing, as the standard library's
assert n == n and n != Node(1) and hash(n) == object.__hash__(n)
assert dataclasses.replace(Point(1), y=5) == Point(1, 5) and repr(Point(1)) == "Point(x=1, y=2)"
a.line = 9  # no frozen check outside the tests
try:
    Slotted(1).a = 2
except dataclasses.FrozenInstanceError:
    print("slotted stays frozen")
"""


def test_outside_the_tests_a_frozen_class_keeps_equality_and_hashing_without_the_check() -> None:
    env = {k: v for k, v in os.environ.items() if k != "SHADERKIT_CHECK_FROZEN"}
    run = subprocess.run([sys.executable, "-c", _OUTSIDE_THE_TESTS], capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "slotted stays frozen"
