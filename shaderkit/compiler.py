"""The compiler's front door: effect text -> checked `Program` for one variant.

front end (parse, modules) -> checker -> IR. Backends and the runtime take it from there.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from shaderkit.check.checker import Checker, OptionDecl
from shaderkit.diagnostics import Diagnostic, DiagnosticSink, ShaderkitError, Span
from shaderkit.frontend.modules import ModuleSet, load_program_modules
from shaderkit.ir.nodes import Program
from shaderkit.passes import tree_pass


def _guarded(fn, path: str):
    """Hostile input (deep nesting) must end in a diagnostic, never a RecursionError."""
    try:
        with tree_pass():
            return fn()
    except RecursionError:
        raise ShaderkitError([Diagnostic("E005", "program nested too deeply", Span(path, 1, 1, 1, 1))]) from None


Include = str | os.PathLike | Sequence[str | os.PathLike] | None


def include_paths(include: object, path: str) -> list[str]:
    """`include` (one folder, or a list or tuple of folders, each a str or os.PathLike) as a
    list of folder names. Anything else is refused with E006, naming the argument: a bare
    string must not be iterated (`"lib"` would search `l`, `i`, `b`, and `"/"` the whole disk)."""
    if include is None:
        return []
    items = [include] if isinstance(include, str | os.PathLike) else include
    if not isinstance(items, list | tuple):
        raise _bad_argument(f"include= takes a folder or a list of folders, not {type(include).__name__}", path)
    out: list[str] = []
    for item in items:
        try:
            name = os.fspath(item) if isinstance(item, str | os.PathLike) else None
        except TypeError:  # an __fspath__ that returns neither str nor bytes
            name = None
        if not isinstance(name, str):
            raise _bad_argument(f"include= folders are str or os.PathLike, not {type(item).__name__}", path)
        if name == "" or "\0" in name:
            raise _bad_argument(f"include= folder {name!r} is not a folder name", path)
        out.append(name)
    return out


def _bad_argument(message: str, path: str) -> ShaderkitError:
    return ShaderkitError([Diagnostic("E006", message, Span(path, 0, 0, 0, 0))])


def load_modules(text: str, path: str, include: Include = None) -> ModuleSet:
    sink = DiagnosticSink()
    folders = include_paths(include, path)
    modules = _guarded(lambda: load_program_modules(text, path, folders, sink), path)
    sink.raise_if_any()
    return modules


def check_program(modules: ModuleSet, options: dict[str, object] | None = None) -> Program:
    sink = DiagnosticSink()
    return _guarded(lambda: Checker(modules, options, sink).build(), modules.root.path)


def option_decls(modules: ModuleSet) -> dict[str, OptionDecl]:
    """The options the effect declares (name -> default, choices, type), without building code."""
    sink = DiagnosticSink()
    checker = Checker(modules, None, sink)
    for name, stmt in modules.root.decls.items():
        if _is_option(stmt):
            checker.lookup(modules.root, name)
    sink.raise_if_any()
    return checker.option_decls


def texture_names(modules: ModuleSet) -> set[str]:
    """The names the effect's files declare as `Texture2D(...)` (what any variant may sample),
    without building code."""
    return {name for m in modules.modules.values() for name, stmt in m.decls.items() if _is_call(stmt, "Texture2D")}


def _is_call(stmt, fn: str) -> bool:
    from shaderkit.frontend import ast

    value = getattr(stmt, "value", None)
    return isinstance(value, ast.Call) and isinstance(value.func, ast.Name) and value.func.id == fn


def _is_option(stmt) -> bool:
    from shaderkit.frontend import ast

    value = getattr(stmt, "value", None)
    return isinstance(value, ast.Call) and isinstance(value.func, ast.Name) and value.func.id == "option"


def compile_source(text: str, path: str = "effect.py", options: dict[str, object] | None = None,
                   include: Include = None) -> Program:
    """Check effect source `text` (shown as `path` in diagnostics) into the IR of one variant."""
    return check_program(load_modules(text, path, include), options)


def compile_file(path: str | Path, options: dict[str, object] | None = None,
                 include: Include = None) -> Program:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ShaderkitError([Diagnostic("E004", f"cannot read `{p}`: {e}", Span(str(p), 0, 0, 0, 0))]) from None
    return compile_source(text, str(p), options, include)
