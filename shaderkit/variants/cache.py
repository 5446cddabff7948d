"""A content-addressed cache of compiled and validated variant outputs.

One entry per (effect sources, option values, target, compiler): its key is the sha256 of all
of those (see `cache_key`), so a changed module, option or compiler simply misses. An entry is
one JSON file `<root>/variants/v1/<key[:2]>/<key>.json` holding the emitted files, their
validation diagnostics and the variant's reflection, plus a sha256 of that payload (the
envelope is `shaderkit.datacache`'s, shared with the render cache: data only, parsed, never
executed). A file whose JSON, format, key, checksum or shape does not hold up is reported,
deleted and rebuilt — never served; a doctored entry with a good checksum can name no file
outside the output folder (a file name is a plain name) and cannot crash the build.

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

from shaderkit import datacache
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
    return text.encode("utf-8", "surrogatepass")  # (a file name's undecodable bytes are lone surrogates)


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
        try:  # no fsync: after a crash a torn entry fails its checksum and is rebuilt
            datacache.write_entry(path, CACHE_FORMAT, key, payload)
        except (OSError, ValueError) as e:
            self.warn(f"cannot write cache entry {path}: {e}")
            return
        self.stats.writes += 1


def _check_entry(raw: bytes, key: str) -> dict | str:
    """The payload, or why the entry cannot be trusted."""
    payload, problem = datacache.check_entry(raw, CACHE_FORMAT, key)
    if problem is not None:
        return problem
    return _payload_problem(payload) or payload


def _payload_problem(payload: object) -> str | None:
    """Why a payload (whose checksum held) is not one `build_variants` can use, or None."""
    if not isinstance(payload, dict):
        return "no payload"
    outputs = payload.get("outputs")
    if not isinstance(outputs, list) or not isinstance(payload.get("reflection", {}), dict):
        return "outputs or reflection of the wrong kind"
    for out in outputs:
        if not isinstance(out, dict):
            return "an output of the wrong kind"
        text, name = out.get("text"), out.get("filename")
        if not isinstance(text, str) or hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest() \
                != out.get("sha256"):
            return "an output's text does not match its sha256"
        if not isinstance(name, str) or not _plain_name(name):
            return "an output's file name is not a plain name"
        if not all(isinstance(out.get(k), str | None) for k in ("entry", "stage")):
            return "an output's entry or stage of the wrong kind"
    for d in payload.get("diagnostics", []) if isinstance(payload.get("diagnostics", []), list) else [None]:
        if not (isinstance(d, dict) and all(isinstance(d.get(k), str) for k in ("code", "message", "file"))
                and all(isinstance(d.get(k), int) for k in ("line", "col", "end_line", "end_col"))
                and isinstance(d.get("notes", []), list)):
            return "a diagnostic of the wrong kind"
    return None


def _plain_name(name: str) -> bool:
    # what `emit` makes (`effect.entry.target.ext`): no folder, nothing that climbs out of one
    return name not in ("", ".", "..") and not any(c in name for c in "/\\\0")


def _warn_stderr(message: str) -> None:
    print(f"shaderkit: warning: {message}", file=sys.stderr)
