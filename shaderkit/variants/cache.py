"""A content-addressed cache of compiled and validated variant outputs.

One entry per (effect sources, option values, target, compiler): its key is the sha256 of all
of those (see `cache_key`), so a changed module, option or compiler simply misses. An entry is
one JSON file `<root>/variants/v1/<key[:2]>/<key>.json` holding the emitted files, their
validation diagnostics and the variant's reflection, plus a sha256 of that payload. A file
whose JSON, key or checksum does not hold up is reported, deleted and rebuilt — never served.

Writes go to a temporary file in the same folder and are renamed into place, so concurrent
builders (two CI jobs, two terminals) only ever see whole entries; when both build the same
entry they write the same bytes and the last rename wins.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from shaderkit.files import write_atomically
from shaderkit.version import __version__

__all__ = ["CACHE_FORMAT", "VariantCache", "cache_key", "compiler_fingerprint", "default_cache_dir"]

# Bump when the entry layout or the emitted-text conventions this module relies on change.
CACHE_FORMAT = "shaderkit-variant-cache/1"

_PACKAGE_ROOT = Path(__file__).resolve().parent.parent  # shaderkit/
# Parts of the package that decide nothing about emitted text, reflection or validation: they
# may change without throwing the cache away (its own layout is versioned by CACHE_FORMAT).
_NOT_COMPILER = ("runtime", "variants", "render", "commands", "crossval", "meshes.py")
_DATA_DIRS = ("grammar", "targets")  # shipped data the compiler reads


def default_cache_dir() -> Path:
    """`$XDG_CACHE_HOME/shaderkit`, else `~/.cache/shaderkit`."""
    base = os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "shaderkit"


@lru_cache(maxsize=1)
def compiler_fingerprint() -> str:
    """sha256 of the compiler's own code and tables.

    `__version__` alone is not enough while the compiler is developed: a backend edit that
    keeps the version would otherwise serve stale text from the cache.
    """
    h = hashlib.sha256(__version__.encode())
    files = sorted(p for p in _PACKAGE_ROOT.rglob("*.py")
                   if "__pycache__" not in p.parts and p.relative_to(_PACKAGE_ROOT).parts[0] not in _NOT_COMPILER)
    for d in _DATA_DIRS:
        folder = _PACKAGE_ROOT.parent / d
        if folder.is_dir():
            files += sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    for p in files:
        try:
            data = p.read_bytes()
        except OSError:
            continue
        h.update(str(p.relative_to(_PACKAGE_ROOT.parent)).encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def _canonical(obj: object, sort_keys: bool = True) -> bytes:
    text = json.dumps(obj, sort_keys=sort_keys, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return text.encode()


def _payload_bytes(payload: object) -> bytes:
    # insertion order is kept (the reflection reads as the compiler wrote it), and json.loads then
    # json.dumps of the same settings gives these bytes back, so the checksum can be recomputed
    return _canonical(payload, sort_keys=False)


def _option_repr(v: object) -> object:
    # repr keeps float bits exactly and tells 1 from 1.0 from True
    return [type(v).__name__, repr(v)]


def cache_key(sources: Mapping[str, str], root: str, options: Mapping[str, object], target: str) -> str:
    """The entry key: sha256 over every source text (the effect and each module it imports),
    the option values, the target, the compiler version and fingerprint, and the format."""
    material = {
        "format": CACHE_FORMAT,
        "compiler": __version__,
        "fingerprint": compiler_fingerprint(),
        "root": root,  # the effect's path appears in reflection and diagnostics
        "sources": sorted(sources.items()),
        "options": sorted((k, _option_repr(v)) for k, v in options.items()),
        "target": target,
    }
    return hashlib.sha256(_canonical(material)).hexdigest()


@dataclass
class CacheStats:
    hits: int = 0
    misses: int = 0
    corrupt: int = 0
    writes: int = 0


class VariantCache:
    """Entries under `root`; `get` returns the payload dict or None, `put` stores one."""

    def __init__(self, root: str | Path | None = None, warn: Callable[[str], None] | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()
        self.dir = self.root / "variants" / "v1"
        self.warn = warn or _warn_stderr
        self.stats = CacheStats()

    def path(self, key: str) -> Path:
        return self.dir / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict | None:
        path = self.path(key)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            self.stats.misses += 1
            return None
        except OSError as e:
            self.warn(f"cannot read cache entry {path}: {e}; rebuilding it")
            self.stats.misses += 1
            return None
        problem = _check_entry(raw, key)
        if isinstance(problem, str):
            self.stats.corrupt += 1
            self.stats.misses += 1
            self.warn(f"cache entry {path} is corrupt ({problem}); deleting and rebuilding it")
            try:
                path.unlink()
            except FileNotFoundError:
                pass  # a concurrent builder got there first
            except OSError as e:
                self.warn(f"cannot delete corrupt cache entry {path}: {e}")
            return None
        self.stats.hits += 1
        return problem

    def put(self, key: str, payload: dict) -> None:
        """Store `payload` atomically; a cache that cannot be written only costs speed."""
        path = self.path(key)
        checksum = hashlib.sha256(_payload_bytes(payload)).hexdigest()
        entry = {"format": CACHE_FORMAT, "key": key, "checksum": checksum, "payload": payload}
        data = _canonical(entry, sort_keys=False)
        try:  # no fsync: after a crash a torn entry fails its checksum and is rebuilt
            write_atomically(path, data)
        except OSError as e:
            self.warn(f"cannot write cache entry {path}: {e}")
            return
        self.stats.writes += 1


def _check_entry(raw: bytes, key: str) -> dict | str:
    """The payload, or why the entry cannot be trusted."""
    try:
        entry = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        return f"unreadable JSON: {e.__class__.__name__}"
    if not isinstance(entry, dict) or entry.get("format") != CACHE_FORMAT:
        return "unknown format"
    if entry.get("key") != key:
        return "stored under the wrong key"
    payload = entry.get("payload")
    if not isinstance(payload, dict):
        return "no payload"
    if hashlib.sha256(_payload_bytes(payload)).hexdigest() != entry.get("checksum"):
        return "checksum mismatch"
    for out in payload.get("outputs", []):
        text = out.get("text")
        if not isinstance(text, str) or hashlib.sha256(text.encode()).hexdigest() != out.get("sha256"):
            return "an output's text does not match its sha256"
    return payload


def _warn_stderr(message: str) -> None:
    print(f"shaderkit: warning: {message}", file=sys.stderr)
