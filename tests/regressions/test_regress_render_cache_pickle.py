"""Regression: the render cache stored pickles, which run code when read.

Found by: issue 19 (security 2), a shared cache folder.
Bug: `shaderkit.render.compiled` kept each compiled effect as a pickle under
`<cache>/render/v1/` and `pickle.loads`-ed whatever file sat there: an edited or planted file
ran arbitrary code on the next `shaderkit render`, and the default cache folder is one the docs
say CI jobs may share.
What must hold: an entry is JSON data (`shaderkit.datacache`: format, key, sha256), rebuilt into
IR objects of the IR's own classes only; a flipped byte, a truncated file, an edited file whose
checksum no longer holds, a file from a future format, a planted pickle (whose payload would
create a marker file), a doctored entry naming a class outside the IR (with a good checksum)
and a deeply nested JSON bomb are each ignored and rewritten, nothing executes, and the effect
comes back right. A good entry is served without compiling; concurrent writers leave whole entries.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import threading
from pathlib import Path

import pytest

from shaderkit import datacache
from shaderkit.render import compiled

FLAT = '''from library.common import Mesh


class P(Uniforms):
    model: mat4 = mat4(1.0)
    tint: vec3 = vec3(0.5, 0.25, 1.0)


class V(Varyings):
    position: vec4 = builtin.position


@vertex
def vs(p: P, a: Mesh) -> V:
    return V(position=p.model @ vec4(a.position, 1.0))


@fragment
def fs(p: P, v: V) -> vec4:
    return vec4(p.tint, 1.0)
'''


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.fixture
def setup(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv("SHADERKIT_RENDER_CACHE", raising=False)
    monkeypatch.setattr(compiled, "_MEMO", {})
    fx = tmp_path / "flat.py"
    fx.write_text(FLAT)
    loads: list[Path] = []
    real = compiled.load

    def counting(path, *a, **k):
        loads.append(path)
        return real(path, *a, **k)

    monkeypatch.setattr(compiled, "load", counting)
    first = compiled.compile_effect(fx, {})
    (entry,) = (tmp_path / "cache").rglob("*.json")
    compiled._MEMO.clear()  # a new process: only the disk cache is left
    loads.clear()
    return fx, entry, loads, first


def _texts(effect) -> dict[str, list[str]]:
    return {t: [o.emitted.text for o in effect.outputs(t)] for t in compiled.TARGETS}


def _same(a, b) -> None:
    assert _texts(a) == _texts(b)
    assert a.program == b.program and a.option_decls == b.option_decls
    assert [(u.name, [f.default for f in u.fields]) for u in a.program.uniforms] == \
        [(u.name, [f.default for f in u.fields]) for u in b.program.uniforms]


def test_a_good_entry_is_data_and_is_served_without_compiling(setup) -> None:
    fx, entry, loads, first = setup
    data = json.loads(entry.read_bytes())
    assert data["format"] == compiled.FORMAT and len(data["checksum"]) == 64
    assert b"pickle" not in entry.read_bytes()[:64]
    hit = compiled.compile_effect(fx, {})
    assert loads == []
    _same(hit, first)
    # the IR still emits what it emitted before it was stored (every target, NumPy included)
    from shaderkit.emit import emit_target

    for t in ("glsl330", "glsl450", "gles300", "wgsl", "numpy"):
        assert [o.emitted.text for o in emit_target(hit.program, t)] == \
            [o.emitted.text for o in emit_target(first.program, t)]


def _doctored(raw: bytes, edit) -> bytes:
    entry = json.loads(raw)
    edit(entry["payload"])
    entry["checksum"] = hashlib.sha256(datacache.payload_bytes(entry["payload"])).hexdigest()
    return datacache.payload_bytes(entry)



def _foreign_class(payload: dict) -> None:
    payload["effect"]["classes"][0] = "posix:system"


DAMAGE = {
    "flipped byte": lambda raw, marker: raw[:200] + bytes([raw[200] ^ 0x01]) + raw[201:],
    "truncated": lambda raw, marker: raw[: len(raw) // 2],
    "wrong checksum": lambda raw, marker: raw.replace(b"1.0", b"2.0", 1),
    "future format": lambda raw, marker: raw.replace(compiled.FORMAT.encode(), b"shaderkit-render-effect/99"),
    "planted pickle": lambda raw, marker: pickle.dumps(_Payload(marker)),
    "foreign class, good checksum": lambda raw, marker: _doctored(raw, _foreign_class),
    "json bomb": lambda raw, marker: b"[" * 200_000 + b"]" * 200_000,
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_bad_entry_is_ignored_rebuilt_and_nothing_runs(setup, tmp_path: Path, damage: str) -> None:
    fx, entry, loads, first = setup
    marker = tmp_path / "pwned"
    good = entry.read_bytes()
    bad = DAMAGE[damage](good, marker)
    assert bad != good
    entry.write_bytes(bad)
    again = compiled.compile_effect(fx, {})
    assert not marker.exists(), "the cache entry ran code"
    assert loads == [fx]  # rebuilt from the source
    _same(again, first)
    assert entry.read_bytes() == good  # rewritten, whole
    compiled._MEMO.clear()
    loads.clear()
    compiled.compile_effect(fx, {})
    assert loads == []  # and served from there on


def test_concurrent_writers_leave_only_whole_entries(setup) -> None:
    fx, entry, loads, first = setup
    good = entry.read_bytes()
    key = entry.stem
    problems: list[str] = []
    stop = threading.Event()

    def write() -> None:
        for _ in range(30):
            compiled._write(entry, key, first)

    def read() -> None:
        while not stop.is_set():
            payload, problem = datacache.read_entry(entry, compiled.FORMAT, key)
            if problem is not None:
                problems.append(problem)

    readers = [threading.Thread(target=read) for _ in range(2)]
    writers = [threading.Thread(target=write) for _ in range(4)]
    for t in readers + writers:
        t.start()
    for t in writers:
        t.join()
    stop.set()
    for t in readers:
        t.join()
    assert problems == []
    assert entry.read_bytes() == good
    assert [p.name for p in entry.parent.iterdir()] == [entry.name]  # no temporaries left
