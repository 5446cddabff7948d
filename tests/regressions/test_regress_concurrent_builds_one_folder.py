"""Regression: concurrent builds into one output folder could leave a manifest naming deleted files.

Found by: issue 19 item 9 (concurrent builds through the API, about 1 round in 10).
Bug: `write_build` read the folder's old manifest (to prune what it named and the new build
doesn't), moved its files in and replaced the manifest with no coordination: build B could
prune the files build A had just written after A's manifest (naming them) was in place, or
A's manifest could land last, naming files B had pruned.
What must hold: builds into one folder take turns (an OS lock on the folder), so after any
mix of concurrent builds the manifest names exactly the files present, each with the bytes
its sha256 says. Threads in one process and separate processes both.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import threading
from pathlib import Path

import pytest

from shaderkit.variants.build import EffectSource, build_variants, write_build

REPO = Path(__file__).resolve().parents[2]
ROUNDS = 30


def _results() -> list:
    """Two builds of library/crt.py with different files (no validation: only writing is tested)."""
    src = EffectSource.from_file(REPO / "library" / "crt.py")
    a = build_variants(src, [{"MASK": 0, "CURVED": True}], ["glsl330", "wgsl"], jobs=1, validate=False)
    b = build_variants(src, [{"MASK": 1, "CURVED": False}, {"MASK": 2, "CURVED": True}], ["glsl330"], jobs=1,
                       validate=False)
    assert a.ok and b.ok
    return [a, b]


def assert_consistent(out: Path) -> None:
    m = json.loads((out / "manifest.json").read_text())
    named = {r["path"]: r["sha256"] for e in m["effects"] for v in e["variants"]
             for recs in v["files"].values() for r in recs}
    present = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()} - {"manifest.json"}
    assert set(named) == present, (sorted(set(named) - present), sorted(present - set(named)))
    for rel, sha in named.items():
        assert hashlib.sha256((out / rel).read_bytes()).hexdigest() == sha, rel


def _write(result, out: Path, errors: list[BaseException]) -> None:
    try:
        write_build(result, out)
    except BaseException as e:  # noqa: BLE001 - reported by the test
        errors.append(e)


def test_threads_writing_one_folder_leave_a_consistent_manifest(tmp_path: Path) -> None:
    results = _results()
    out = tmp_path / "out"
    for r in range(ROUNDS):
        errors: list[BaseException] = []

        threads = [threading.Thread(target=_write, args=(results[(k + r) % 2], out, errors)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert not errors, errors
        assert_consistent(out)


def _write_rounds(results: list, out: str, k: int, rounds: int) -> None:
    for r in range(rounds):
        write_build(results[(k + r) % 2], out)


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="needs fork")
def test_processes_writing_one_folder_leave_a_consistent_manifest(tmp_path: Path) -> None:
    results = _results()
    out = tmp_path / "out"
    ctx = multiprocessing.get_context("fork")
    for _ in range(6):
        procs = [ctx.Process(target=_write_rounds, args=(results, str(out), k, 5)) for k in range(3)]
        for p in procs:
            p.start()
        for p in procs:
            p.join(120)
        assert [p.exitcode for p in procs] == [0, 0, 0]
        assert_consistent(out)


def test_a_build_waits_for_the_one_holding_the_folder(tmp_path: Path) -> None:
    """The lock is a real OS lock another process sees: `compile` into a folder this test holds
    says it waits, writes nothing until the folder is released, then finishes."""
    import os
    import subprocess
    import sys
    import time

    from shaderkit.files import locked_folder

    out = tmp_path / "out"
    with locked_folder(out):
        p = subprocess.Popen([sys.executable, "-m", "shaderkit", "compile", str(REPO / "library" / "fade.py"),
                              "-o", str(out), "-t", "wgsl"], cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = p.stderr.readline()  # (blocks until it says something)
        assert "waiting for another build into" in first, first
        time.sleep(0.5)
        assert p.poll() is None and list(out.iterdir()) == []
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert sorted(x.name for x in out.iterdir()) == ["fade.reflect.json", "fade.wgsl"]
