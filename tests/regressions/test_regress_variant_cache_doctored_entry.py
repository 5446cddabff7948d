"""Regression: a doctored or hostile variant-cache entry crashed the build or wrote outside it.

Found by: issue 19 (security 2), a shared cache folder.
Bug: `VariantCache` checked an entry's JSON, key and checksum, but a JSON bomb (deep nesting)
raised RecursionError out of `json.loads`, and an entry edited with its checksum recomputed was
served as it was: an output "file name" of `../../x` was written outside the output folder, and
outputs or diagnostics of the wrong kind raised AttributeError/KeyError out of the build.
What must hold: each of a flipped byte, a truncated file, a wrong checksum, a future format, a
planted pickle (with a marker-file payload), a JSON bomb and doctored entries with a good
checksum (a climbing file name, outputs of the wrong kind) is reported, ignored and rebuilt;
nothing executes, nothing is written outside the output folder, and the build is right.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from pathlib import Path

import pytest

from shaderkit import datacache
from shaderkit.variants.build import EffectSource, build_variants, write_build
from shaderkit.variants.cache import CACHE_FORMAT, VariantCache

TWINS = str(Path(__file__).parents[1] / "effects" / "variants" / "twins.py")
ONLY = [{"FLAVOR": 0, "BRIGHT": False}]


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _build(cache: VariantCache):
    return build_variants(EffectSource.from_file(TWINS), ONLY, ("wgsl",), jobs=1, cache=cache)


def _doctored(raw: bytes, edit) -> bytes:
    entry = json.loads(raw)
    edit(entry["payload"])
    entry["checksum"] = hashlib.sha256(datacache.payload_bytes(entry["payload"])).hexdigest()
    return datacache.payload_bytes(entry)


def _climb(p: dict) -> None:
    p["outputs"][0]["filename"] = "../../../escaped.wgsl"


def _outputs_kind(p: dict) -> None:
    p["outputs"] = "not a list"


def _diagnostics_kind(p: dict) -> None:
    p["diagnostics"] = [{"code": 1}]


DAMAGE = {
    "flipped byte": lambda raw, m: raw[:100] + bytes([raw[100] ^ 0x20]) + raw[101:],
    "truncated": lambda raw, m: raw[: len(raw) // 3],
    "wrong checksum": lambda raw, m: raw.replace(b"vec4<f32>", b"vec4<i32>", 1),
    "future format": lambda raw, m: raw.replace(CACHE_FORMAT.encode(), b"shaderkit-variant-cache/99"),
    "planted pickle": lambda raw, m: pickle.dumps(_Payload(m)),
    "json bomb": lambda raw, m: b"[" * 200_000 + b"]" * 200_000,
    "climbing file name": lambda raw, m: _doctored(raw, _climb),
    "outputs of the wrong kind": lambda raw, m: _doctored(raw, _outputs_kind),
    "diagnostics of the wrong kind": lambda raw, m: _doctored(raw, _diagnostics_kind),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_bad_variant_cache_entry_is_rebuilt_and_runs_nothing(tmp_path: Path, damage: str) -> None:
    cache_dir = tmp_path / "cache"
    first = _build(VariantCache(cache_dir))
    (entry,) = cache_dir.rglob("*.json")
    good = entry.read_bytes()
    marker = tmp_path / "pwned"
    entry.write_bytes(DAMAGE[damage](good, marker))
    warnings: list[str] = []
    again = _build(VariantCache(cache_dir, warn=warnings.append))
    assert not marker.exists()
    assert again.ok and again.stats.compiled == 1 and again.stats.cache_corrupt == 1, warnings
    assert len(warnings) == 1 and "corrupt" in warnings[0]
    assert [r.text for r in again.variants[0].files["wgsl"]] == [r.text for r in first.variants[0].files["wgsl"]]
    assert entry.read_bytes() == good  # rewritten
    out = tmp_path / "deep" / "er" / "out"
    write_build(again, out)
    assert not list(tmp_path.rglob("escaped*"))
