"""shaderkit.dataclass_cache.dataclass makes the standard library's dataclasses: same fields,
equality, hashing, frozenness, `replace`, defaults; only how the methods are compiled differs
(and a frozen class's `__init__` stores through `__dict__`, to the same effect)."""

from __future__ import annotations

import dataclasses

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
