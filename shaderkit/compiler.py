"""The compiler's front door: effect text -> checked `Program` for one variant.

front end (parse, modules) -> checker -> IR. Backends and the runtime take it from there.
"""

from __future__ import annotations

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


def load_modules(text: str, path: str, include: list[str] | None = None) -> ModuleSet:
    sink = DiagnosticSink()
    modules = _guarded(lambda: load_program_modules(text, path, include, sink), path)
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


def _is_option(stmt) -> bool:
    from shaderkit.frontend import ast

    value = getattr(stmt, "value", None)
    return isinstance(value, ast.Call) and isinstance(value.func, ast.Name) and value.func.id == "option"


def compile_source(text: str, path: str = "effect.py", options: dict[str, object] | None = None,
                   include: list[str] | None = None) -> Program:
    """Check effect source `text` (shown as `path` in diagnostics) into the IR of one variant."""
    return check_program(load_modules(text, path, include), options)


def compile_file(path: str | Path, options: dict[str, object] | None = None,
                 include: list[str] | None = None) -> Program:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ShaderkitError([Diagnostic("E004", f"cannot read `{p}`: {e}", Span(str(p), 0, 0, 0, 0))]) from None
    return compile_source(text, str(p), options, include)
