"""Data-only cache entries on disk: parsed JSON with a format version and a sha256, written atomically.

Every on-disk cache of shaderkit's own (the grammar table, the variant cache, the render cache) stores its entries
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

__all__ = ["ObjectCodec", "check_entry", "entry_bytes", "framed", "payload_bytes", "read_entry", "write_entry"]


def payload_bytes(payload: object) -> bytes:
    """How a payload is written (and what its checksum is taken over): compact JSON, insertion
    order kept, ASCII only (`\\u` escapes), so any str (a file name's lone surrogates too) encodes."""
    text = json.dumps(payload, sort_keys=False, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return text.encode("ascii")


def _head(fmt: str, key: str, checksum: str) -> bytes:
    # the entry's bytes up to its payload: `{"format":...,"key":...,"checksum":...,"payload":`
    return payload_bytes({"format": fmt, "key": key, "checksum": checksum})[:-1] + b',"payload":'


def entry_bytes(fmt: str, key: str, payload: object) -> bytes:
    return framed(fmt, key, payload_bytes(payload))


def framed(fmt: str, key: str, body: bytes) -> bytes:
    """The entry holding `body`, a payload already encoded (as `payload_bytes` writes it)."""
    return _head(fmt, key, hashlib.sha256(body).hexdigest()) + body + b"}"


def check_entry(raw: bytes, fmt: str, key: str) -> tuple[Any, str | None]:
    """(payload, None), or (None, why the entry cannot be trusted).

    The checksum is over the payload's bytes as they lie in the file (the head before them must be
    exactly what `entry_bytes` writes), so checking it costs a hash, not a re-encoding."""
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
    checksum = entry.get("checksum")
    if "payload" not in entry or not isinstance(checksum, str):
        return None, "no payload"
    head = _head(fmt, key, checksum)
    if not (raw.startswith(head) and raw.endswith(b"}")) \
            or hashlib.sha256(raw[len(head):-1]).hexdigest() != checksum:
        return None, "checksum mismatch"
    return entry["payload"], None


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

    `encode(obj)` gives `{"classes": [module:qualname ...], "data": ...}`. In `data`: None, bools,
    ints, strs and finite floats are themselves and lists are lists; everything else is a
    one-key object: `{"t": [...]}` a tuple, `{"d": [k, v, k, v ...]}` a dict, `{"f": "inf"}` a
    non-finite float, `{"e": [class, value]}` an enum member, `{"o": [class, field values ...]}`
    a dataclass object (its init fields, in order) and `{"r": n}` the n-th object again, so shared
    objects stay shared (struct types compare by name, analyses key bodies by `id`). Decoding
    makes objects only of the classes given, with all of their fields set as an `__init__` would
    (a frozen class's too), so a doctored entry can make wrong data at worst, never run code;
    anything malformed is a ValueError. Run deep graphs under `passes.tree_pass()` (both ways
    recurse).
    """

    def __init__(self, classes: Iterable[type]) -> None:
        self._by_name: dict[str, type] = {}
        self._fields: dict[type, tuple[str, ...]] = {}
        self._slotted: set[type] = set()  # `slots=True` classes: no __dict__ to fill
        for cls in classes:
            if dataclasses.is_dataclass(cls):
                fs = dataclasses.fields(cls)
                if any(not f.init for f in fs) or hasattr(cls, "__post_init__"):
                    raise TypeError(f"{cls!r}: only plain dataclasses (init fields, no __post_init__) are stored")
                self._fields[cls] = tuple(f.name for f in fs)
                if not any("__dict__" in vars(k) for k in cls.__mro__):  # instances without a __dict__
                    self._slotted.add(cls)
            elif not issubclass(cls, enum.Enum):
                raise TypeError(f"{cls!r} is neither a dataclass nor an Enum")
            self._by_name[f"{cls.__module__}:{cls.__qualname__}"] = cls

    def encode(self, obj: object) -> dict[str, Any]:
        table: dict[type, int] = {}
        names: list[str] = []
        refs: dict[int, int] = {}
        keep: list[object] = []  # keeps every encoded object alive, so no id() is reused meanwhile
        fields = self._fields

        def cls_index(cls: type) -> int:
            n = table.get(cls)
            if n is None:
                name = f"{cls.__module__}:{cls.__qualname__}"
                if self._by_name.get(name) is not cls:
                    raise ValueError(f"{name} is not a class this cache stores")
                n = table[cls] = len(names)
                names.append(name)
            return n

        def enc(o: object) -> Any:
            t = type(o)
            if o is None or t is bool or t is int or t is str:
                return o
            if t is float:
                return o if math.isfinite(o) else {"f": repr(o)}  # type: ignore[arg-type]
            if t is list:
                return [enc(x) for x in o]  # type: ignore[attr-defined]
            if t is tuple:
                return {"t": [enc(x) for x in o]}  # type: ignore[attr-defined]
            if t is dict:
                return {"d": [enc(x) for kv in o.items() for x in kv]}  # type: ignore[attr-defined]
            names_ = fields.get(t)
            if names_ is not None:
                n = refs.get(id(o))
                if n is not None:
                    if n < 0:
                        raise ValueError(f"a cycle through {t.__qualname__}")
                    return {"r": n}
                refs[id(o)] = -1
                keep.append(o)
                item = [cls_index(t), *(enc(getattr(o, f)) for f in names_)]
                refs[id(o)] = next(counter)  # numbered when done: a reference follows its object
                return {"o": item}
            if isinstance(o, enum.Enum):
                return {"e": [cls_index(t), enc(o.value)]}
            raise ValueError(f"cannot store a {t.__qualname__}")

        counter = itertools.count()
        data = enc(obj)
        return {"classes": names, "data": data}

    def decode(self, encoded: Any) -> Any:
        if not isinstance(encoded, dict) or not isinstance(encoded.get("classes"), list):
            raise ValueError("not an encoded graph")
        classes: list[type] = []
        for name in encoded["classes"]:
            cls = self._by_name.get(name) if isinstance(name, str) else None
            if cls is None:
                raise ValueError(f"{str(name)[:80]} is not a class this cache stores")
            classes.append(cls)
        fields = [self._fields.get(c) for c in classes]
        made: list[object] = []
        new = object.__new__
        slotted = self._slotted

        def dec(d: Any) -> Any:
            t = type(d)
            if t is list:
                return [dec(x) for x in d]
            if t is not dict:
                return d  # None, bool, int, float, str: what json.loads makes besides
            if len(d) != 1:
                raise ValueError("not an encoded value")
            ((tag, v),) = d.items()
            if tag == "o":
                k = v[0] if type(v) is list and v and type(v[0]) is int else -1
                names = fields[k] if 0 <= k < len(fields) else None
                if names is None or len(v) != len(names) + 1:
                    raise ValueError("a malformed object")
                cls = classes[k]
                obj = new(cls)
                values = [dec(x) for x in v[1:]]
                if cls in slotted:
                    for name, value in zip(names, values, strict=True):
                        object.__setattr__(obj, name, value)  # as a frozen class's __init__ does
                else:
                    obj.__dict__.update(zip(names, values, strict=True))
                made.append(obj)
                return obj
            if tag == "r":
                if type(v) is not int or not 0 <= v < len(made):
                    raise ValueError("a reference to an object not yet read")
                return made[v]
            if tag == "t":
                return tuple(dec(x) for x in _list(v))
            if tag == "d":
                items = [dec(x) for x in _list(v)]
                if len(items) % 2:
                    raise ValueError("a dict of odd length")
                return {_hashable(k): val for k, val in zip(items[::2], items[1::2], strict=True)}
            if tag == "f":
                if v not in ("inf", "-inf", "nan"):
                    raise ValueError("not a non-finite float")
                return float(v)
            if tag == "e":
                k = v[0] if type(v) is list and len(v) == 2 and type(v[0]) is int else -1
                if not 0 <= k < len(classes) or fields[k] is not None:
                    raise ValueError("a malformed enum member")
                return classes[k](dec(v[1]))
            raise ValueError("not an encoded value")

        return dec(encoded.get("data"))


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
