"""Effects as the renderer needs them, compiled once and kept on disk between runs.

A scene names up to a dozen effect variants; parsing and checking them is most of a cold
`shaderkit render` (about 1.3 s for the lab on this machine), while the renderer only needs
the checked IR `Program`, the option declarations and the glsl330 / WGSL text. So each
variant is stored as one JSON entry under `<cache>/render/v2/` (the cache folder of
`shaderkit.variants.cache`), keyed by the compiler's fingerprint, the effect's path and the
option values, and served only while every source file it came from still has the same
sha256. The entry is data only (`shaderkit.datacache`: parsed JSON with a format, a key and a
checksum; the IR objects rebuilt by `ObjectCodec` from the IR's own classes, nothing else), so
a cache folder shared between CI jobs can at worst make a render miss, never run code. A
damaged, doctored, foreign or stale entry is ignored and rewritten. SHADERKIT_RENDER_CACHE=0
turns the disk cache off.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import os
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import ModuleType

from shaderkit import datacache, diagnostics
from shaderkit.api import load
from shaderkit.backends.common import Emitted
from shaderkit.check.checker import OptionDecl
from shaderkit.compiler import option_decls
from shaderkit.emit import Analyses, Output, emit_target
from shaderkit.ir import nodes, types
from shaderkit.ir.nodes import Program
from shaderkit.passes import tree_pass

__all__ = ["CompiledEffect", "compile_effect"]

FORMAT = "shaderkit-render-effect/2"  # /1 was a pickle
TARGETS = ("glsl330", "wgsl")


@dataclass
class CompiledEffect:
    """One effect variant: its IR, its options' declarations, and emitted code per target."""

    path: str
    program: Program
    option_decls: dict[str, OptionDecl]
    _outputs: dict[str, list[Output]] = field(default_factory=dict)
    _analyses: Analyses | None = None  # shared by this variant's targets, made on first use

    @property
    def name(self) -> str:
        return self.program.effect

    @property
    def options(self) -> dict[str, object]:
        return dict(self.program.options)

    def outputs(self, target: str) -> list[Output]:
        if target not in self._outputs:
            if self._analyses is None:
                self._analyses = Analyses(self.program)
            self._outputs[target] = emit_target(self.program, target, self._analyses)
        return self._outputs[target]


_MEMO: dict[str, CompiledEffect] = {}


def _key(path: Path, options: dict[str, object]) -> str:
    from shaderkit.variants.cache import compiler_fingerprint

    h = hashlib.sha256(FORMAT.encode())
    h.update(compiler_fingerprint().encode())
    h.update(str(path.resolve()).encode())
    h.update(repr(sorted((k, repr(v)) for k, v in options.items())).encode())
    return h.hexdigest()


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _fresh(entry: dict) -> bool:
    """Every file the variant was compiled from still reads the same."""
    for path, digest in entry["sources"].items():
        try:
            if _digest(Path(path).read_text(encoding="utf-8")) != digest:
                return False
        except (OSError, UnicodeDecodeError):
            return False
    return True


def _folder() -> Path | None:
    if os.environ.get("SHADERKIT_RENDER_CACHE") == "0":
        return None
    from shaderkit.variants.cache import default_cache_dir

    return default_cache_dir() / "render" / "v2"


def _classes(module: ModuleType) -> list[type]:
    return [v for v in vars(module).values() if isinstance(v, type) and v.__module__ == module.__name__
            and (dataclasses.is_dataclass(v) or issubclass(v, enum.Enum))]


@cache
def _codec() -> datacache.ObjectCodec:
    """The IR's own classes and the few around it: all an entry can make."""
    return datacache.ObjectCodec([*_classes(nodes), *_classes(types), diagnostics.Span, OptionDecl, Output,
                                  Emitted])


def _read(file: Path, key: str) -> CompiledEffect | None:
    payload, _problem = datacache.read_entry(file, FORMAT, key)
    if not isinstance(payload, dict) or not isinstance(payload.get("sources"), dict):
        return None  # none, damaged, or written by another version: a miss, rewritten below
    try:
        with tree_pass():  # an IR is as deep as its longest operator chain
            program, decls, outputs = _codec().decode(payload["effect"])
    except (ValueError, TypeError, KeyError, RecursionError):
        return None
    if not (isinstance(program, Program) and isinstance(payload.get("path"), str)
            and isinstance(decls, dict) and all(isinstance(d, OptionDecl) for d in decls.values())
            and isinstance(outputs, dict) and all(isinstance(o, list) and all(
                isinstance(x, Output) and isinstance(x.emitted, Emitted) for x in o) for o in outputs.values())):
        return None  # well-formed data of the wrong kinds (a doctored entry): a miss too
    try:
        if not _fresh(payload):
            return None
    except TypeError:  # a well-formed entry holding the wrong kinds of values
        return None
    return CompiledEffect(payload["path"], program, decls, outputs)


def _write(file: Path, key: str, effect: CompiledEffect) -> None:
    try:
        with tree_pass():
            data = _codec().encode([effect.program, effect.option_decls, effect._outputs])
        sources = {p: _digest(t) for p, t in effect.program.sources.items()}
        # readers see the old entry or the whole new one
        datacache.write_entry(file, FORMAT, key, {"path": effect.path, "sources": sources, "effect": data})
    except (OSError, ValueError, TypeError, RecursionError):
        pass  # an unwritable cache (or a value or class it cannot hold) must not stop a render


def compile_effect(path: Path, options: dict[str, object] | None = None) -> CompiledEffect:
    """The effect at `path` with `options` (already checked against its declarations).
    Raises `ShaderkitError` when it does not compile (nothing is cached then)."""
    options = dict(options or {})
    key = _key(path, options)
    hit = _MEMO.get(key)
    if hit is not None and _fresh({"sources": {p: _digest(t) for p, t in hit.program.sources.items()}}):
        return hit
    folder = _folder()
    file = folder / key[:2] / f"{key}.json" if folder is not None else None
    effect = _read(file, key) if file is not None else None
    if effect is None:
        e = load(path, options or None)
        effect = CompiledEffect(str(path), e.program, option_decls(e.modules))
        for t in TARGETS:
            effect.outputs(t)
        if file is not None:
            _write(file, key, effect)
    _MEMO[key] = effect
    return effect
