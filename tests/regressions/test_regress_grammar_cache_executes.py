"""Regression (issue 19, item 2): the grammar cache was lark's pickle (`Lark.open(cache=...)`
under ~/.cache/shaderkit), unpickled at every start, so an edited or planted file ran code. Now
the cache is our own JSON table with a version and a checksum: a corrupted, edited or planted
file (a pickle included) is ignored and rebuilt, and nothing in it executes."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from shaderkit import datacache
from shaderkit.frontend import grammar_table, lark_adapter, parser
from shaderkit.frontend.grammar_table import BadTable

ROOT = Path(__file__).resolve().parents[2]
DIGEST = hashlib.sha256(parser.GRAMMAR_PATH.read_bytes()).hexdigest()


class _Planted:
    """Unpickling this creates `marker`: the proof that a pickle was loaded."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "executed"))


def _load(cache: Path, builds: list) -> grammar_table.GrammarTable:
    real = parser._grammar()

    def build(grammar: Path) -> grammar_table.GrammarTable:
        builds.append(grammar)
        return real

    return grammar_table.load(parser.GRAMMAR_PATH, lark_adapter.VERSION, build, cache)


def test_a_table_round_trips_through_its_file(tmp_path: Path) -> None:
    table = parser._grammar()
    data = grammar_table.encode(table, lark_adapter.VERSION, DIGEST)
    assert grammar_table.decode(data, lark_adapter.VERSION, DIGEST) == table
    with pytest.raises(BadTable):
        grammar_table.decode(data, "0.0.1", DIGEST)  # another lark: its analysis may differ


def test_a_verified_file_is_used_and_a_missing_one_written(tmp_path: Path) -> None:
    builds: list = []
    first = _load(tmp_path, builds)
    assert len(builds) == 1 and grammar_table.cache_file(DIGEST, tmp_path).is_file()
    assert _load(tmp_path, builds) == first and len(builds) == 1


def _rebuilt(tmp_path: Path, data: bytes) -> bytes:
    path = grammar_table.cache_file(DIGEST, tmp_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    builds: list = []
    assert _load(tmp_path, builds) == parser._grammar()
    assert len(builds) == 1, "the bad file was used"
    return path.read_bytes()


def _good() -> bytes:
    return grammar_table.encode(parser._grammar(), lark_adapter.VERSION, DIGEST)


@pytest.mark.parametrize("at", [10, 200, 5000, -3])
def test_a_flipped_byte_is_ignored_and_the_file_rewritten(tmp_path: Path, at: int) -> None:
    data = bytearray(_good())
    data[at] ^= 0x20
    assert _rebuilt(tmp_path, bytes(data)) == _good()


def _signed(payload: bytes) -> bytes:
    """A hand-edited payload whose entry checksum was recomputed to match."""
    return datacache.framed(grammar_table.FMT, grammar_table.key(lark_adapter.VERSION, DIGEST), payload)


@pytest.mark.parametrize("edit", [
    lambda p: p.replace(b'"start":', b'"start":-5,"x":', 1),
    lambda p: p.replace(b'"re"', b'"exec"', 1),
    lambda p: p.replace(b'"states":[{', b'"states":[{"NOT_A_TERMINAL":99999999,', 1),
    lambda p: p[: len(p) // 2],
    lambda p: b'{"terminals": "__import__(\'os\')"}',
    lambda p: p.replace(b'"terminals":[["', b'"terminals":[["(?P<', 1),
])
def test_an_edited_file_that_passes_the_checksum_is_still_checked(tmp_path: Path, edit) -> None:
    payload = datacache.payload_bytes(json.loads(_good())["payload"])
    edited = edit(payload)
    assert edited != payload
    assert _rebuilt(tmp_path, _signed(edited)) == _good()


def test_a_planted_pickle_is_never_unpickled(tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    planted = pickle.dumps(_Planted(marker))
    pickle.loads(planted)  # (the plant works: loading it as a pickle would create the marker)
    assert marker.exists()
    marker.unlink()
    _rebuilt(tmp_path, planted)
    _rebuilt(tmp_path, _signed(planted))
    assert not marker.exists()


def test_a_fresh_process_ignores_planted_pickles_at_every_old_cache_name(tmp_path: Path) -> None:
    """lark's old pickle, the old dataclass methods' marshal file and our table's own name, all
    planted: `shaderkit compile` runs none of them and compiles."""
    marker = tmp_path / "marker"
    cache = tmp_path / "cache" / "shaderkit"
    cache.mkdir(parents=True)
    planted = pickle.dumps(_Planted(marker))
    (cache / f"grammar-{DIGEST[:16]}-v3.lark-cache").write_bytes(planted)
    tag = f"{sys.implementation.cache_tag}"
    for name in (f"dataclass-methods-{tag}.marshal", grammar_table.cache_file(DIGEST, cache).name):
        (cache / name).write_bytes(planted)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env |= {"PYTHONPATH": str(ROOT), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    effect = ROOT / "bench" / "effects" / "lit_parallax150.py"
    run = subprocess.run([sys.executable, "-m", "shaderkit", "compile", str(effect), "--target", "glsl330",
                          "-o", str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert not marker.exists()
    table = grammar_table.cache_file(DIGEST, cache).read_bytes()
    assert json.loads(table)["format"] == grammar_table.FMT  # the planted file was replaced by a table
    # (lark numbers the states differently from process to process: the terminals are the same)
    assert grammar_table.decode(table, lark_adapter.VERSION, DIGEST).terminals == parser._grammar().terminals


def test_an_unwritable_cache_folder_costs_only_the_analysis(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    builds: list = []
    assert _load(blocked / "shaderkit", builds) == parser._grammar() and len(builds) == 1


def test_a_table_that_verifies_but_does_not_build_falls_back_to_lark(monkeypatch) -> None:
    """An edited table can pass every check and still not build (a terminal's regexp naming a
    group after another terminal): the parser then takes lark's public pipeline, no crash."""
    import dataclasses

    real = parser._grammar()
    first, *rest = real.terminals
    clash = dataclasses.replace(first, regexp=f"(?P<{rest[0].name}>x)")
    monkeypatch.setattr(parser, "_grammar", lambda: dataclasses.replace(real, terminals=(clash, *rest)))
    parser._fast.cache_clear()
    parser._MODULE_CACHE.clear()
    try:
        assert parser._fast() is None
        module = parser.parse_module("x = 1\n", "effect.py")
        assert len(module.body) == 1
    finally:
        monkeypatch.undo()
        parser._fast.cache_clear()
        parser._MODULE_CACHE.clear()
    assert parser._fast() is not None
