"""The runtimes' cache bookkeeping (`shaderkit.runtime.caches`) without a driver: the byte
bound, owners, release on collection, the environment knob, the API knob's argument check."""

from __future__ import annotations

import gc

import pytest

from shaderkit.runtime.caches import ByteLru, Owners, default_limit


class Obj:
    pass


def test_trim_releases_least_recently_used_first_and_only_at_trim() -> None:
    released: list[str] = []
    lru = ByteLru(250)
    for k in "abc":
        lru.put(k, k, 100, released.append, "target")
    assert released == [] and lru.total == 300  # nothing goes in the middle of a run
    assert lru.get("a") == "a"  # now the most recent
    lru.trim()
    assert released == ["b"] and lru.total == 200 and lru.counts() == {"target": 2}


def test_replacing_a_key_releases_the_old_value_first() -> None:
    released: list[str] = []
    lru = ByteLru(10**9)
    lru.put("k", "old", 5, released.append, "buffer")
    lru.put("k", "new", 7, released.append, "buffer")
    assert released == ["old"] and lru.total == 7 and lru.get("k") == "new"


def test_an_entry_goes_with_its_last_owner() -> None:
    released: list[str] = []
    lru = ByteLru(10**9)
    lru.put("shared", "s", 1, released.append, "program", owner=1)
    lru.get("shared", owner=2)
    lru.put("mine", "m", 1, released.append, "program", owner=1)
    lru.forget_owner(1)
    assert released == ["m"]
    lru.forget_owner(2)
    assert released == ["m", "s"] and lru.total == 0


def test_owners_queue_a_collected_program_once() -> None:
    owners = Owners()
    woken: list[bool] = []
    owners.on_dead = lambda: woken.append(True)
    a, b = Obj(), Obj()
    ta, tb = owners.token(a), owners.token(b)
    assert ta != tb and owners.token(a) == ta and owners.live() == 2
    del a
    gc.collect()
    assert list(owners.drain()) == [ta] and woken == [True] and owners.live() == 1
    assert list(owners.drain()) == []


@pytest.mark.parametrize(("value", "expected"), [("", 256_000_000), ("64", 64_000_000), ("0.5", 500_000),
                                                 ("0", 0), ("lots", 256_000_000), ("-3", 0)])
def test_the_environment_knob(monkeypatch, value: str, expected: int) -> None:
    monkeypatch.setenv("SHADERKIT_RUNTIME_CACHE_MB", value)
    assert default_limit() == expected


@pytest.mark.parametrize("bad", [-1, 1.5, "10", True, None])
def test_set_cache_limit_refuses_what_is_not_a_byte_count(bad) -> None:
    from shaderkit.runtime import gl, webgpu

    for mod in (gl, webgpu):
        with pytest.raises(ValueError, match="nbytes"):
            mod.set_cache_limit(bad)
