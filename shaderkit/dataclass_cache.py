"""`dataclass`, exactly the standard library's, with the bytecode of its generated methods cached.

Creating a dataclass compiles the source of each generated method (`__init__`, `__repr__`,
`__eq__`, frozen `__setattr__` ...) with `exec`: about 1 ms a class, and the IR, the syntax
tree and the types are ~75 classes, so that alone was ~80 ms of every cold `shaderkit compile`.
Here the methods' source text is the key of a cache of code objects (marshal, on disk next to
the grammar cache): a later process runs the same `exec` on the compiled code instead of the text.
The classes are the standard library's (`fields`, `replace`, `is_dataclass`, equality, hashing),
but for the compile step skipped and, outside the tests, a frozen class's frozen check (below).
Where `dataclasses` is not the one this was written against (Python 3.13 builds the methods
differently, and faster), this is plain `dataclasses.dataclass`.
"""

from __future__ import annotations

import atexit
import dataclasses
import inspect
import marshal
import os
import sys
import threading
from importlib.util import MAGIC_NUMBER
from types import CodeType

from shaderkit.files import write_atomically

__all__ = ["dataclass", "field"]

field = dataclasses.field

_ORIGINAL = getattr(dataclasses, "_create_fn", None)
_LOCK = threading.RLock()
_MAX_ENTRIES = 4000  # a cache grown past this (old sources) starts again from what is in use
_codes: dict[str, CodeType] | None = None
_used: set[str] = set()
_new = False


def _supported() -> bool:
    if _ORIGINAL is None or getattr(dataclasses, "MISSING", None) is None:
        return False
    try:
        params = list(inspect.signature(_ORIGINAL).parameters)
    except (TypeError, ValueError):
        return False
    return params == ["name", "args", "body", "globals", "locals", "return_type"]


_SUPPORTED = _supported()


def _cache_file() -> str:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    tag = f"{sys.implementation.cache_tag}-{MAGIC_NUMBER.hex()}"
    return os.path.join(base, "shaderkit", f"dataclass-methods-{tag}.marshal")


def _load() -> dict[str, CodeType]:
    global _codes
    if _codes is None:
        _codes = {}
        try:
            with open(_cache_file(), "rb") as f:
                data = marshal.loads(f.read())  # marshal.load(f) reads in small pieces: 20x slower
            if isinstance(data, dict):
                _codes = {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, CodeType)}
        except (OSError, EOFError, ValueError, TypeError):
            pass
        atexit.register(_save)
    return _codes


def _save() -> None:
    if not _new or _codes is None:
        return
    keep = _codes if len(_codes) <= _MAX_ENTRIES else {k: _codes[k] for k in _used}
    try:
        write_atomically(_cache_file(), marshal.dumps(keep))
    except OSError:  # an unwritable cache only costs the next process the compile
        pass


def _create_fn(name, args, body, *, globals=None, locals=None, return_type=dataclasses.MISSING):
    """`dataclasses._create_fn` of Python 3.11/3.12, with the compiled text looked up first."""
    global _new
    if locals is None:
        locals = {}
    return_annotation = ""
    if return_type is not dataclasses.MISSING:
        locals["_return_type"] = return_type
        return_annotation = "->_return_type"
    args = ",".join(args)
    body = "\n".join(f"  {b}" for b in body)
    txt = f" def {name}({args}){return_annotation}:\n{body}"
    local_vars = ", ".join(locals.keys())
    txt = f"def __create_fn__({local_vars}):\n{txt}\n return {name}"
    codes = _load()
    code = codes.get(txt)
    if code is None:
        code = codes[txt] = compile(txt, "<string>", "exec")
        _new = True
    _used.add(txt)
    ns: dict = {}
    exec(code, globals, ns)
    return ns["__create_fn__"](**locals)


# A frozen dataclass's `__init__` stores each field with `object.__setattr__` (a Python-level
# call each), and its `__setattr__` override keeps CPython from specialising attribute stores;
# the IR, the syntax tree and spans are built and read thousands of times a compile (7% of its
# instructions: bench/bench_compile.py --instructions). So a frozen class (without `__slots__`)
# is built as the same class less the frozen check: the same fields, `__init__`, `__eq__` and
# field-based `__hash__` (`unsafe_hash` is what frozen + eq give). The test suite sets
# SHADERKIT_CHECK_FROZEN=1 (tests/conftest.py), which keeps frozen classes frozen, so an
# assignment to a frozen field still fails the tests.
CHECK_FROZEN = os.environ.get("SHADERKIT_CHECK_FROZEN") == "1"


def _unfrozen(c: type, kwargs: dict) -> dict:
    """`kwargs` for `c` without the frozen check, where that changes nothing else."""
    if (CHECK_FROZEN or not kwargs.get("frozen", False) or kwargs.get("slots", False)
            or any("__slots__" in k.__dict__ for k in c.__mro__[:-1])
            or any(getattr(getattr(k, "__dataclass_params__", None), "frozen", False) for k in c.__mro__[1:])):
        return kwargs  # (a subclass of a class that stays frozen must stay frozen too)
    hashed = kwargs.get("eq", True) and not kwargs.get("unsafe_hash", False) and "__hash__" not in c.__dict__
    return kwargs | {"frozen": False, "unsafe_hash": hashed or kwargs.get("unsafe_hash", False)}


def dataclass(cls=None, /, **kwargs):
    """`dataclasses.dataclass(cls, **kwargs)`, compiling each generated method at most once."""

    def wrap(c):
        if not _SUPPORTED:
            return dataclasses.dataclass(c, **kwargs)
        with _LOCK:
            dataclasses._create_fn = _create_fn
            try:
                return dataclasses.dataclass(c, **_unfrozen(c, kwargs))
            finally:
                dataclasses._create_fn = _ORIGINAL

    return wrap if cls is None else wrap(cls)
