"""shaderkit.datacache: the data-only cache envelope and the dataclass-graph codec.

Real files, real IR from the library; what a hostile or damaged entry can do is covered per
cache in tests/regressions/test_regress_render_cache_pickle.py and
test_regress_variant_cache_doctored_entry.py.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest

from shaderkit import datacache
from shaderkit.api import load
from shaderkit.emit import emit_target
from shaderkit.passes import tree_pass
from shaderkit.render.compiled import _codec

REPO = Path(__file__).resolve().parents[1]


def test_an_entry_round_trips_and_any_changed_byte_is_refused() -> None:
    payload = {"a": [1, 2.5, "x\u2028\udcff", None, True], "b": {"c": "é"}}
    raw = datacache.entry_bytes("fmt/1", "k" * 64, payload)
    assert raw.isascii()
    assert datacache.check_entry(raw, "fmt/1", "k" * 64) == (payload, None)
    for i in range(0, len(raw), 7):  # every 7th byte flipped in turn
        bad = raw[:i] + bytes([raw[i] ^ 0x04]) + raw[i + 1:]
        got, problem = datacache.check_entry(bad, "fmt/1", "k" * 64)
        assert got is None and problem, i
    assert datacache.check_entry(raw, "fmt/2", "k" * 64)[1].startswith("format")
    assert datacache.check_entry(raw, "fmt/1", "j" * 64)[1] == "stored under the wrong key"
    spaced = json.dumps(json.loads(raw)).encode()  # same data, other bytes: not what was written
    assert datacache.check_entry(spaced, "fmt/1", "k" * 64)[1] == "checksum mismatch"


def test_read_and_write_entry(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b.json"
    assert datacache.read_entry(path, "f", "k") == (None, None)
    datacache.write_entry(path, "f", "k", {"x": 1})
    assert datacache.read_entry(path, "f", "k") == ({"x": 1}, None)
    with pytest.raises(ValueError):
        datacache.write_entry(path, "f", "k", {"x": float("nan")})
    assert datacache.read_entry(path, "f", "k") == ({"x": 1}, None)  # the old entry is whole
    assert [p.name for p in path.parent.iterdir()] == ["b.json"]


def test_the_ir_of_every_library_effect_round_trips_and_emits_the_same_text() -> None:
    codec = _codec()
    for f in sorted((REPO / "library").glob("*.py")):
        program = load(f).program
        with tree_pass():
            data = json.loads(json.dumps(codec.encode(program)))
            back = codec.decode(data)
        assert back == program, f
        for target in ("glsl330", "glsl450", "gles300", "wgsl", "numpy"):
            assert [o.emitted.text for o in emit_target(back, target)] == \
                [o.emitted.text for o in emit_target(program, target)], (f, target)


def test_shared_objects_stay_shared() -> None:
    program = load(REPO / "library" / "jelly.py").program
    with tree_pass():
        back = _codec().decode(json.loads(json.dumps(_codec().encode(program))))
    pairs = [(v.return_type, f.input.type) for v in program.entry_points for f in program.entry_points
             if v.stage.value == "vertex" and f.stage.value == "fragment" and f.input is not None]
    assert pairs and all(a is b for a, b in pairs)  # one Varyings object in the IR ...
    back_pairs = [(v.return_type, f.input.type) for v in back.entry_points for f in back.entry_points
                  if v.stage.value == "vertex" and f.stage.value == "fragment" and f.input is not None]
    assert all(a is b for a, b in back_pairs)  # ... and in the copy


@dataclass
class _Node:
    child: object


def test_only_the_given_classes_are_made_and_cycles_are_refused() -> None:
    codec = datacache.ObjectCodec([_Node])
    n = _Node(None)
    n.child = n
    with pytest.raises(ValueError, match="cycle"):
        codec.encode(n)
    with pytest.raises(ValueError, match="cannot store"):
        datacache.ObjectCodec([]).encode(_Node(1))
    good = codec.encode(_Node((1, {"k": [2.0, float("inf")]})))
    assert codec.decode(json.loads(json.dumps(good))) == _Node((1, {"k": [2.0, float("inf")]}))
    for bad in ({"classes": ["builtins:eval"], "data": {"o": [0, "1"]}},
                {"classes": ["posix:system"], "data": None},
                {"classes": good["classes"], "data": {"o": [0]}},  # a field missing
                {"classes": good["classes"], "data": {"o": [0, 1, 2]}},  # one too many
                {"classes": good["classes"], "data": {"r": 0}},  # a reference before its object
                {"classes": good["classes"], "data": {"x": 1}},
                {"classes": good["classes"], "data": {"d": [[1], 2]}},  # an unhashable key
                {"classes": good["classes"], "data": {"f": "1e400"}}):
        with pytest.raises(ValueError):
            codec.decode(bad)


@dataclass(frozen=True, slots=True)
class _Slotted:
    a: int
    b: tuple


def test_frozen_and_slotted_dataclasses_are_rebuilt_with_every_field() -> None:
    codec = datacache.ObjectCodec([_Slotted, _Node])
    value = [_Slotted(1, (2, "x")), _Node(_Slotted(3, ()))]
    back = codec.decode(json.loads(json.dumps(codec.encode(value))))
    assert back == value and type(back[0]) is _Slotted
