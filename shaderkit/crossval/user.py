"""crossval at a user's values: `--uniform NAME=VALUE`, `--texture NAME=FILE` and tolerance
overrides (the effect's `CROSSVAL_TOLERANCE` constants or `--tolerance`).

A uniform given by name goes to every entry that reads a field of that name (`block.field`
picks one block); a texture to every entry that samples it; an entry that reads neither keeps
crossval's own inputs. A name that no entry of any effect reads is a usage error, found before
anything runs (`unused`).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shaderkit.crossval.tolerance import Tolerance
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import array_shape, component_kind

__all__ = ["TOLERANCE_CONSTANT", "UserValues", "UserValueError", "effect_tolerances", "load_png"]

TOLERANCE_CONSTANT = "CROSSVAL_TOLERANCE"  # every entry; CROSSVAL_TOLERANCE_<entry> one entry


class UserValueError(ValueError):
    """A `--uniform`, `--texture` or `--tolerance` that can't be used (the command line: exit 2)."""


def load_png(path: str) -> np.ndarray:
    """A picture file as a float32 `(H, W, 4)` texture in [0, 1], row 0 at the bottom (v = 0, the
    way `Effect.run` samples); 8-bit and 16-bit files keep their steps exactly (k / 255, k / 65535)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            deep = img.mode in ("I;16", "I;16B", "I")
            a = np.asarray(img if deep else img.convert("RGBA"))
    except (OSError, UnidentifiedImageError) as exc:
        raise UserValueError(f"--texture: can't read {path!r} as a picture: {exc}") from None
    if deep:  # 16-bit grey: one channel repeated, alpha 1
        g = a.astype(np.float64) / 65535.0
        rgba = np.stack([g, g, g, np.ones_like(g)], -1)
    else:
        rgba = a.astype(np.float64) / 255.0
    return np.ascontiguousarray(rgba[::-1], dtype=np.float32)


def _parse_value(text: str, kind: str, shape: tuple[int, ...], name: str) -> np.ndarray:
    parts = [p.strip() for p in text.split(",")]
    want = int(np.prod(shape)) if shape else 1
    if len(parts) == 1 and want > 1:
        parts = parts * want  # `--uniform tint=0.5` fills a vec3, as vec3(0.5) does
    if len(parts) != want:
        raise UserValueError(f"--uniform {name}={text}: expected {want} comma-separated values, got {len(parts)}")
    try:
        if kind == "bool":
            words = {"true": True, "1": True, "false": False, "0": False}
            vals: list[Any] = [words[p.lower()] for p in parts]
        elif kind == "float":
            vals = [float(p) for p in parts]
        else:
            vals = [int(p, 0) for p in parts]
    except (KeyError, ValueError):
        raise UserValueError(f"--uniform {name}={text}: expected {kind} values") from None
    dtype = {"float": np.float32, "int": np.int32, "uint": np.uint32, "bool": np.bool_}[kind]
    return np.array(vals, dtype=dtype).reshape(shape)  # a matrix row by row: a math matrix, as run() takes


@dataclass
class UserValues:
    """What the command line gave: uniform texts, texture arrays, tolerance overrides."""

    uniforms: dict[str, str] = field(default_factory=dict)  # NAME or BLOCK.NAME -> text
    textures: dict[str, np.ndarray] = field(default_factory=dict)
    tolerances: dict[str, float] = field(default_factory=dict)  # entry name or "" (all) -> atol
    used: set[str] = field(default_factory=set)  # names some entry read (for `unused`)

    def uniforms_for(self, program: ir.Program, entry: ir.EntryPoint) -> dict[str, dict[str, Any]]:
        """`{instance: {field: value}}` for the given uniforms `entry` reads, typed by the IR."""
        out: dict[str, dict[str, Any]] = {}
        blocks = {b.name: b for b in program.uniforms}
        for key, text in self.uniforms.items():
            block_name, _, fname = key.rpartition(".")
            for bn in entry.uniforms:
                b = blocks[bn]
                if block_name and block_name not in (b.name, b.instance):
                    continue
                f = next((f for f in b.fields if f.name == fname), None)
                if f is None:
                    continue
                value = _parse_value(text, component_kind(f.type), tuple(array_shape(f.type)), key)
                out.setdefault(b.instance, {})[fname] = value
                self.used.add(f"uniform {key}")
        return out

    def textures_for(self, entry: ir.EntryPoint) -> dict[str, np.ndarray]:
        got = {t: a for t, a in self.textures.items() if t in entry.textures}
        self.used.update(f"texture {t}" for t in got)
        return got

    def tolerance_for(self, program: ir.Program, entry: str, base: Tolerance,
                      constants: dict[str, float]) -> Tolerance | None:
        """The override for `entry`: the command line's (per entry, then for all), else the
        effect's constants; None keeps the built-in families."""
        for src, what in ((self.tolerances, "--tolerance"), (constants, TOLERANCE_CONSTANT)):
            atol = src.get(entry, src.get(""))
            if atol is not None:
                return Tolerance(f"{what} {atol:g}", atol, base.ulps)
        return None

    def unused(self, known: dict[str, set[str]]) -> list[str]:
        """Messages for the names no entry read; `known` has every effect's uniform fields
        (`uniform`) and textures (`texture`) for the "did you mean"."""
        out = []
        for kind, names in (("uniform", self.uniforms), ("texture", self.textures)):
            for n in names:
                if f"{kind} {n}" in self.used:
                    continue
                close = difflib.get_close_matches(n.rpartition(".")[2], sorted(known[kind]), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                have = ", ".join(sorted(known[kind])) or "none"
                out.append(f"--{kind} {n}: no entry point reads a {kind} of that name{hint}; {kind}s: {have}")
        return out


def effect_tolerances(effect: Any) -> dict[str, float]:
    """The effect's `CROSSVAL_TOLERANCE = 2e-3` (every entry) and `CROSSVAL_TOLERANCE_<entry> =
    ...` constants, read from its parsed source (never executed): "" or the entry name -> atol."""
    from shaderkit.frontend import ast

    out: dict[str, float] = {}
    for name, stmt in effect.modules.root.decls.items():
        if name != TOLERANCE_CONSTANT and not name.startswith(TOLERANCE_CONSTANT + "_"):
            continue
        value = getattr(stmt, "value", None)
        if not isinstance(value, ast.Number) or not float(value.value) > 0:
            span = getattr(stmt, "span", None)
            where = f"{span.file}:{span.line}: " if span is not None else ""
            raise UserValueError(f"{where}{name} must be a positive number (an absolute tolerance, e.g. 2e-3)")
        out[name[len(TOLERANCE_CONSTANT) + 1:]] = float(value.value)
    return out


def known_names(program: ir.Program) -> dict[str, set[str]]:
    return {"uniform": {f.name for b in program.uniforms for f in b.fields},
            "texture": {t.name for t in program.textures}}


def read_textures(pairs: list[str]) -> dict[str, np.ndarray]:
    out = {}
    for p in pairs:
        name, eq, path = p.partition("=")
        if not eq or not name.strip() or not path:
            raise UserValueError(f"--texture expects NAME=FILE, got {p!r}")
        if not Path(path).is_file():
            raise UserValueError(f"--texture {name}: no file {path!r}")
        out[name.strip()] = load_png(path)
    return out
