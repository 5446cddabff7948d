"""The grammar's analysis as data the project owns: its terminals, its rules (with what lark
would do with each rule's children) and its LALR table.

lark takes ~1 s to analyse grammar/shaderkit.lark, so the result is kept in the cache folder
as a `shaderkit.datacache` entry: JSON (parsed, never unpickled or executed) whose format names
this layout, whose key names the lark version and the grammar's SHA-256, with the payload's
SHA-256. A file that fails any check (unreadable, another format, lark or grammar, a checksum or
a shape that doesn't hold) is ignored and rebuilt; a new one is written atomically.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from shaderkit import datacache
from shaderkit.files import write_atomically

FORMAT = 1
FMT = f"shaderkit-grammar-table/{FORMAT}"  # the datacache format: this layout, this version


@dataclass(frozen=True)
class Terminal:
    """A terminal as lark's basic lexer reads it."""

    name: str
    kind: str  # "str" (a literal) or "re"
    value: str  # the literal's text or the regexp's source
    regexp: str  # what lark matches: the value escaped or as is, with its flags inline
    priority: int
    max_width: int  # the longest match (lark's estimate): one of lark's ordering keys
    flags: tuple[str, ...]


@dataclass(frozen=True)
class Rule:
    """One grammar rule, and what lark's tree builder does with its children: `picks` are the
    children kept, as (index, splice a `_rule`'s list, Nones to insert before), None for every
    child as it is; `trailing` Nones after; `expand1` hands a lone child up (a `?rule`); then
    the builder method `callback` is called (a `_rule` with none gives its children to splice)."""

    origin: str
    size: int
    callback: str
    expand1: bool
    picks: tuple[tuple[int, bool, int], ...] | None
    trailing: int


@dataclass(frozen=True)
class GrammarTable:
    """`states[s][symbol]`: a state to go to (>= 0; for a rule's name, the goto) or a rule to
    reduce by (-1 - its index in `rules`)."""

    terminals: tuple[Terminal, ...]
    ignore: tuple[str, ...]
    rules: tuple[Rule, ...]
    states: tuple[dict[str, int], ...]
    start: int
    end: int


class BadTable(Exception):
    """A cached table that doesn't verify."""


def load(grammar: Path, lark_version: str, build: Callable[[Path], GrammarTable],
         cache_dir: Path | None = None) -> GrammarTable:
    """The table for `grammar`: from the cache if a verified one is there, else `build(grammar)`
    (lark's analysis), saved for the next process where the folder is writable."""
    digest = hashlib.sha256(grammar.read_bytes()).hexdigest()
    path = cache_file(digest, cache_dir)
    try:
        return decode(path.read_bytes(), lark_version, digest)
    except (OSError, BadTable):
        pass
    table = build(grammar)
    try:
        write_atomically(path, encode(table, lark_version, digest))
    except OSError:  # an unwritable cache costs the next process the analysis, nothing more
        pass
    return table


def cache_file(grammar_digest: str, cache_dir: Path | None = None) -> Path:
    if cache_dir is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        cache_dir = Path(base) / "shaderkit"
    return cache_dir / f"grammar-{grammar_digest[:16]}-table{FORMAT}.json"


def key(lark_version: str, grammar_digest: str) -> str:
    """What a table depends on besides its format: lark's analysis and the grammar's text."""
    return f"lark {lark_version} grammar {grammar_digest}"


def encode(table: GrammarTable, lark_version: str, grammar_digest: str) -> bytes:
    return datacache.entry_bytes(FMT, key(lark_version, grammar_digest), {
        "terminals": [[t.name, t.kind, t.value, t.regexp, t.priority, t.max_width, list(t.flags)]
                      for t in table.terminals],
        "ignore": list(table.ignore),
        "rules": [[r.origin, r.size, r.callback, r.expand1, None if r.picks is None else [list(p) for p in r.picks],
                   r.trailing] for r in table.rules],
        "states": list(table.states),
        "start": table.start,
        "end": table.end,
    })


def decode(data: bytes, lark_version: str, grammar_digest: str) -> GrammarTable:
    """The table in `data`, or BadTable: every field is checked for its type and range. (A
    regexp is compiled where the lexer is built, which falls back to lark's pipeline on an error:
    compiling each here too cost 7 ms of every start.)"""
    raw, problem = datacache.check_entry(data, FMT, key(lark_version, grammar_digest))
    if problem is not None:
        raise BadTable(problem)
    try:
        return _checked(raw)
    except (ValueError, TypeError, KeyError, IndexError, RecursionError) as e:
        raise BadTable(f"shape: {e}") from None


def _is(value: object, kind: type) -> object:
    if type(value) is not kind:
        raise TypeError(f"{value!r:.40} is not {kind.__name__}")
    return value


def _checked(raw: dict) -> GrammarTable:
    _is(raw, dict)
    terminals = []
    for t in _is(raw["terminals"], list):
        name, kind, value, regexp, priority, width, flags = _is(t, list)
        if kind not in ("str", "re"):
            raise ValueError(f"terminal kind {kind!r}")
        for s in (name, value, regexp, *_is(flags, list)):
            _is(s, str)
        if not name.isidentifier():  # (the lexer names a regex group after it)
            raise ValueError(f"terminal name {name!r}")
        terminals.append(Terminal(name, kind, value, regexp, _is(priority, int), _is(width, int), tuple(flags)))
    names = {t.name for t in terminals}
    ignore = tuple(_is(n, str) for n in _is(raw["ignore"], list))
    if not set(ignore) <= names:
        raise ValueError("an ignored terminal that isn't one")
    rules = []
    for r in _is(raw["rules"], list):
        origin, size, callback, expand1, picks, trailing = _is(r, list)
        for value, kind in ((origin, str), (callback, str), (expand1, bool), (trailing, int)):
            _is(value, kind)
        if not (origin.isidentifier() and callback.isidentifier()):
            raise ValueError(f"rule name {origin!r}")
        if _is(size, int) < 0 or trailing < 0:
            raise ValueError("a negative count")
        kept = None
        if picks is not None:
            kept = []
            for p in _is(picks, list):
                i, splice, nones = _is(p, list)
                if not 0 <= _is(i, int) < size or _is(nones, int) < 0:
                    raise ValueError("a pick out of range")
                kept.append((i, _is(splice, bool), nones))
            kept = tuple(kept)
        rules.append(Rule(origin, size, callback, expand1, kept, trailing))
    states = tuple(_is(row, dict) for row in _is(raw["states"], list))
    for row in states:  # (whole rows at a time, in C: ~13,000 entries are read at every start)
        if not row:
            continue
        if set(map(type, row)) != {str} or set(map(type, row.values())) != {int}:
            raise TypeError("a state's row holds something other than names and numbers")
        if min(row.values()) < -len(rules) or max(row.values()) >= len(states):
            raise ValueError("an action out of range")
    start, end = _is(raw["start"], int), _is(raw["end"], int)
    if not (0 <= start < len(states) and 0 <= end < len(states)):
        raise ValueError("start or end out of range")
    return GrammarTable(tuple(terminals), ignore, tuple(rules), states, start, end)


__all__ = ["BadTable", "GrammarTable", "Rule", "Terminal", "decode", "encode", "key", "load"]
