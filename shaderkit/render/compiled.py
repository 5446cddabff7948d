"""Effects as the renderer needs them, compiled once and kept on disk between runs.

A scene names up to a dozen effect variants; parsing and checking them is most of a cold
`shaderkit render` (about 1.3 s for the lab on this machine), while the renderer only needs
the checked IR `Program`, the option declarations and the glsl330 / WGSL text. So each
variant is stored as one pickled entry under `<cache>/render/v1/` (the cache folder of
`shaderkit.variants.cache`), keyed by the compiler's fingerprint, the effect's path and the
option values, and served only while every source file it came from still has the same
sha256. Lark's grammar cache is a pickle in the same folder: the same trust. A damaged or
stale entry is ignored and rewritten. SHADERKIT_RENDER_CACHE=0 turns the disk cache off.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from dataclasses import dataclass, field
from pathlib import Path

from shaderkit.api import load
from shaderkit.check.checker import OptionDecl
from shaderkit.compiler import option_decls
from shaderkit.emit import Analyses, Output, emit_target
from shaderkit.files import write_atomically
from shaderkit.ir.nodes import Program

__all__ = ["CompiledEffect", "compile_effect"]

FORMAT = "shaderkit-render-effect/1"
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

    return default_cache_dir() / "render" / "v1"


def _read(file: Path) -> dict | None:
    try:
        entry = pickle.loads(file.read_bytes())
    except FileNotFoundError:
        return None
    except Exception:  # damaged, or written by another version: a miss
        return None
    return entry if isinstance(entry, dict) and entry.get("format") == FORMAT else None


def _write(file: Path, entry: dict) -> None:
    try:  # readers see the old entry or the whole new one
        write_atomically(file, lambda f: pickle.dump(entry, f, protocol=pickle.HIGHEST_PROTOCOL))
    except OSError:
        pass  # an unwritable cache must not stop a render


def compile_effect(path: Path, options: dict[str, object] | None = None) -> CompiledEffect:
    """The effect at `path` with `options` (already checked against its declarations).
    Raises `ShaderkitError` when it does not compile (nothing is cached then)."""
    options = dict(options or {})
    key = _key(path, options)
    hit = _MEMO.get(key)
    if hit is not None and _fresh({"sources": {p: _digest(t) for p, t in hit.program.sources.items()}}):
        return hit
    folder = _folder()
    file = folder / key[:2] / f"{key}.pickle" if folder is not None else None
    entry = _read(file) if file is not None else None
    if entry is not None and _fresh(entry):
        effect = CompiledEffect(entry["path"], entry["program"], entry["decls"], entry["outputs"])
    else:
        e = load(path, options or None)
        effect = CompiledEffect(str(path), e.program, option_decls(e.modules))
        for t in TARGETS:
            effect.outputs(t)
        if file is not None:
            _write(file, {"format": FORMAT, "path": effect.path, "program": effect.program,
                          "decls": effect.option_decls, "outputs": effect._outputs,
                          "sources": {p: _digest(t) for p, t in effect.program.sources.items()}})
    _MEMO[key] = effect
    return effect
