"""`dataclass`, exactly the standard library's, with the bytecode of its generated methods cached.

Creating a dataclass compiles the source of each generated method (`__init__`, `__repr__`,
`__eq__`, frozen `__setattr__` ...) with `exec`: about 1 ms a class, and the IR, the syntax
tree and the types are ~75 classes, so that alone was ~80 ms of every cold `shaderkit compile`.
Here the methods' source text is the key of a cache of code objects (marshal, on disk next to
the grammar cache): a later process runs the same `exec` on the compiled code instead of the text.
The classes are the standard library's in every respect (`fields`, `replace`, `is_dataclass`);
only the compile step is skipped. Where `dataclasses` is not the one this was written against
(Python 3.13 builds the methods differently, and faster), this is plain `dataclasses.dataclass`.
"""

from __future__ import annotations

import atexit
import dataclasses
import inspect
import marshal
import os
import re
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
    if name == "__init__" and getattr(_FAST_FROZEN_INIT, "active", False):
        body = [_dict_store(b) for b in body]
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


# A frozen dataclass's `__init__` stores each field with `object.__setattr__(self, name, value)`
# (a global lookup, an attribute lookup and a call: 5x the cost of a plain class's `__init__`).
# Where the instance keeps its fields in `__dict__` (no `__slots__`), storing into the dict is
# the same effect: the IR, the syntax tree and spans are built thousands of times a compile.
_FROZEN_STORE = re.compile(r"^__dataclass_builtins_object__\.__setattr__\(self,('[A-Za-z_][A-Za-z_0-9]*'),(.*)\)$")
_FAST_FROZEN_INIT = threading.local()  # set for our own class only (another thread may build one)


def _dict_store(line: str) -> str:
    m = _FROZEN_STORE.match(line)
    return f"self.__dict__[{m.group(1)}]={m.group(2)}" if m else line


def dataclass(cls=None, /, **kwargs):
    """`dataclasses.dataclass(cls, **kwargs)`, compiling each generated method at most once."""

    def wrap(c):
        if not _SUPPORTED:
            return dataclasses.dataclass(c, **kwargs)
        with _LOCK:
            dataclasses._create_fn = _create_fn
            _FAST_FROZEN_INIT.active = (kwargs.get("frozen", False) and not kwargs.get("slots", False)
                                        and not any("__slots__" in k.__dict__ for k in c.__mro__[:-1]))
            try:
                return dataclasses.dataclass(c, **kwargs)
            finally:
                dataclasses._create_fn = _ORIGINAL
                _FAST_FROZEN_INIT.active = False

    return wrap if cls is None else wrap(cls)
