"""Data-only cache entries on disk: parsed JSON with a format version and a sha256, written atomically.

Every on-disk cache of shaderkit's own (the variant cache, the render cache) stores its entries
through here, so that nothing in a cache folder is ever executed: an entry is read with
`json.loads` (never unpickled, unmarshalled, imported or `exec`ed), then trusted only when its
format (which names the layout and its version), its key and the sha256 of its payload all hold.
Anything else (a flipped byte, a torn or truncated file, an edited payload, a file from another
version, a pickle planted under the entry's name) is a miss that the caller rebuilds and rewrites.

An entry is one JSON object: `{"format": ..., "key": ..., "checksum": sha256(payload), "payload": ...}`.
Writes go to a temporary file beside the entry and are renamed over it (`files.write_atomically`),
so concurrent writers only ever leave whole entries, and the last rename wins.

`ObjectCodec` turns a graph of dataclasses and enums into such JSON data and back, constructing
only the classes it was given: what the render cache needs to keep a checked IR `Program`.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import itertools
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from shaderkit.files import write_atomically

__all__ = ["ObjectCodec", "check_entry", "entry_bytes", "payload_bytes", "read_entry", "write_entry"]


def payload_bytes(payload: object) -> bytes:
    """The bytes the checksum is taken over. Insertion order is kept, and `json.loads` then this
    gives the same bytes back, so a reader can recompute the checksum of what it parsed. ASCII
    only (`\\u` escapes), so any str (a file name's lone surrogates too) encodes."""
    text = json.dumps(payload, sort_keys=False, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return text.encode("ascii")


def entry_bytes(fmt: str, key: str, payload: object) -> bytes:
    checksum = hashlib.sha256(payload_bytes(payload)).hexdigest()
    return payload_bytes({"format": fmt, "key": key, "checksum": checksum, "payload": payload})


def check_entry(raw: bytes, fmt: str, key: str) -> tuple[Any, str | None]:
    """(payload, None), or (None, why the entry cannot be trusted)."""
    try:
        entry = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        return None, f"unreadable JSON: {e.__class__.__name__}"
    if not isinstance(entry, dict) or not isinstance(entry.get("format"), str):
        return None, "not a cache entry"
    if entry["format"] != fmt:
        return None, f"format {entry['format'][:80]!r}, expected {fmt!r}"
    if entry.get("key") != key:
        return None, "stored under the wrong key"
    if "payload" not in entry:
        return None, "no payload"
    payload = entry["payload"]
    try:
        digest = hashlib.sha256(payload_bytes(payload)).hexdigest()
    except (ValueError, RecursionError):
        return None, "payload does not re-encode"
    if digest != entry.get("checksum"):
        return None, "checksum mismatch"
    return payload, None


def read_entry(path: Path, fmt: str, key: str) -> tuple[Any, str | None]:
    """`check_entry` of the file at `path`; (None, None) when there is none. An unreadable file
    is a problem like a damaged one (OSError text)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, None
    except OSError as e:
        return None, f"cannot read it: {e}"
    return check_entry(raw, fmt, key)


def write_entry(path: Path, fmt: str, key: str, payload: object) -> None:
    """Store an entry atomically (temporary + rename). Raises OSError, or ValueError for a payload
    JSON cannot hold (NaN, a non-str key ...); a caller whose cache only saves time ignores both."""
    write_atomically(path, entry_bytes(fmt, key, payload))


class ObjectCodec:
    """dataclass / enum graphs <-> JSON data, for the classes given and nothing else.

    Encoded forms: None, bools, ints, strs and finite floats as themselves; lists as lists;
    `{"t": [...]}` a tuple, `{"d": [[k, v], ...]}` a dict, `{"f": "inf"}` a non-finite float,
    `{"e": class, "v": value}` an enum member, `{"c": class, "id": n, "a": {field: ...}}` a
    dataclass object (its init fields only) and `{"r": n}` a later reference to the same object,
    so shared objects stay shared (struct types compare by identity of name, bodies by `id`).
    Decoding builds objects with their own constructors, only of the classes given (by
    `module:qualname`); anything else is a ValueError, so a doctored entry can make wrong data
    at worst, never run code. Run deep graphs under `passes.tree_pass()` (both ways recurse).
    """

    def __init__(self, classes: Iterable[type]) -> None:
        self._by_name: dict[str, type] = {}
        for cls in classes:
            if not (dataclasses.is_dataclass(cls) or issubclass(cls, enum.Enum)):
                raise TypeError(f"{cls!r} is neither a dataclass nor an Enum")
            self._by_name[self._name(cls)] = cls

    @staticmethod
    def _name(cls: type) -> str:
        return f"{cls.__module__}:{cls.__qualname__}"

    def encode(self, obj: object) -> Any:
        ids: dict[int, int] = {}
        keep: list[object] = []  # keeps every encoded object alive, so no id() is reused meanwhile
        counter = itertools.count()

        def enc(o: object) -> Any:
            if o is None or isinstance(o, bool | int | str):
                return o
            if isinstance(o, float):
                return o if math.isfinite(o) else {"f": repr(o)}
            if isinstance(o, enum.Enum):
                return {"e": self._known(type(o)), "v": enc(o.value)}
            if isinstance(o, list):
                return [enc(x) for x in o]
            if isinstance(o, tuple) and type(o) is tuple:
                return {"t": [enc(x) for x in o]}
            if isinstance(o, dict):
                return {"d": [[enc(k), enc(v)] for k, v in o.items()]}
            if dataclasses.is_dataclass(o) and not isinstance(o, type):
                n = ids.get(id(o))
                if n is not None:
                    if n < 0:
                        raise ValueError(f"a cycle through {type(o).__qualname__}")
                    return {"r": n}
                name = self._known(type(o))
                ids[id(o)] = -1
                keep.append(o)
                args = {f.name: enc(getattr(o, f.name)) for f in dataclasses.fields(o) if f.init}
                n = ids[id(o)] = next(counter)  # numbered when done: a reference follows its object
                return {"c": name, "id": n, "a": args}
            raise ValueError(f"cannot store a {type(o).__qualname__}")

        return enc(obj)

    def _known(self, cls: type) -> str:
        name = self._name(cls)
        if self._by_name.get(name) is not cls:
            raise ValueError(f"{name} is not a class this cache stores")
        return name

    def decode(self, data: Any) -> Any:
        made: dict[int, object] = {}

        def dec(d: Any) -> Any:
            if d is None or isinstance(d, bool | int | float | str):
                return d
            if isinstance(d, list):
                return [dec(x) for x in d]
            if not isinstance(d, dict) or len(d) not in (1, 2, 3):
                raise ValueError("not an encoded value")
            if "t" in d and len(d) == 1:
                return tuple(dec(x) for x in _list(d["t"]))
            if "d" in d and len(d) == 1:
                return {_hashable(dec(_pair(kv)[0])): dec(_pair(kv)[1]) for kv in _list(d["d"])}
            if "f" in d and len(d) == 1:
                if d["f"] not in ("inf", "-inf", "nan"):
                    raise ValueError("not a non-finite float")
                return float(d["f"])
            if "r" in d and len(d) == 1:
                if d["r"] not in made:
                    raise ValueError("a reference to an object not yet read")
                return made[d["r"]]
            if "e" in d and "v" in d and len(d) == 2:
                cls = self._class(d["e"])
                if not issubclass(cls, enum.Enum):
                    raise ValueError(f"{d['e']} is not an enum")
                return cls(dec(d["v"]))
            if "c" in d and "id" in d and "a" in d:
                cls = self._class(d["c"])
                if not dataclasses.is_dataclass(cls) or not isinstance(d["a"], dict):
                    raise ValueError(f"{d['c']} is not a dataclass")
                init = {f.name for f in dataclasses.fields(cls) if f.init}
                if not set(d["a"]) <= init:
                    raise ValueError(f"{d['c']} has no field {sorted(set(d['a']) - init)[0]!r}")
                args = {k: dec(v) for k, v in d["a"].items()}
                if not isinstance(d["id"], int) or d["id"] in made:
                    raise ValueError("a bad object id")
                try:
                    obj = cls(**args)
                except TypeError as e:  # a missing field
                    raise ValueError(str(e)) from None
                made[d["id"]] = obj
                return obj
            raise ValueError("not an encoded value")

        return dec(data)

    def _class(self, name: object) -> type:
        cls = self._by_name.get(name) if isinstance(name, str) else None
        if cls is None:
            raise ValueError(f"{str(name)[:80]} is not a class this cache stores")
        return cls


def _list(x: object) -> list:
    if not isinstance(x, list):
        raise ValueError("expected a list")
    return x


def _pair(x: object) -> list:
    if not isinstance(x, list) or len(x) != 2:
        raise ValueError("expected a [key, value] pair")
    return x


def _hashable(k: object) -> object:
    try:
        hash(k)
    except TypeError:
        raise ValueError("an unhashable dict key") from None
    return k
