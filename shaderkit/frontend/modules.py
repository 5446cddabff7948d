"""Loading effect modules and resolving `from ... import ...` across them.

The search path is, in order: the importing effect's own folder, the bundled `library/`, then
each `-I` folder. `from library.x import y` names the bundled library (a local `library/`
folder next to the effect wins, as the first root). Relative imports (`from .x import y`)
start at the importing file's folder. Every resolved file must lie inside one of the roots
after symlinks are resolved; a cycle of imports is an error. Nothing is ever executed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from shaderkit.diagnostics import DiagnosticSink, ShaderkitError, Span
from shaderkit.frontend import ast
from shaderkit.frontend.parser import parse_module

BUNDLED_LIBRARY = Path(__file__).resolve().parent.parent.parent / "library"

# `from shaderkit.lang import *` lets editors and linters know the built-ins; the compiler skips it.
IGNORED_MODULES = {"shaderkit.lang", "shaderkit"}


@dataclass
class ImportedName:
    module: ModuleInfo
    name: str  # the name in `module`
    span: Span  # where the importing module names it


@dataclass
class ModuleInfo:
    path: str  # as given/displayed
    real_path: str
    name: str  # dotted module name relative to its root ("noise", "library.noise"); "" for the effect
    text: str
    tree: ast.Module
    decls: dict[str, ast.Stmt] = field(default_factory=dict)
    decl_spans: dict[str, Span] = field(default_factory=dict)
    imports: dict[str, ImportedName] = field(default_factory=dict)
    star_imports: list[ModuleInfo] = field(default_factory=list)
    requires: list[ast.Call] = field(default_factory=list)
    docstring: str | None = None

    @property
    def stem(self) -> str:
        return Path(self.path).stem


@dataclass
class ModuleSet:
    root: ModuleInfo
    modules: dict[str, ModuleInfo]  # real path -> module

    @property
    def sources(self) -> dict[str, str]:
        return {m.path: m.text for m in self.modules.values()}


def _inside(path: str, roots: list[str]) -> bool:
    for r in roots:
        try:
            if os.path.commonpath([path, r]) == r:
                return True
        except ValueError:
            continue
    return False


class Loader:
    def __init__(self, include: list[str] | None = None, sink: DiagnosticSink | None = None):
        self.include = [str(Path(p)) for p in (include or [])]
        self.sink = sink or DiagnosticSink()
        self.modules: dict[str, ModuleInfo] = {}
        self._stack: list[str] = []

    def load_root(self, text: str, path: str) -> ModuleSet:
        real = os.path.realpath(path) if os.path.exists(path) else os.path.abspath(path)
        root = self._load(text, path, real, "")
        return ModuleSet(root, self.modules)

    def _roots_for(self, importer: ModuleInfo) -> list[Path]:
        roots = [Path(importer.real_path).parent]
        if self._stack:
            # an imported module's "own folder" is still the effect's: searching the effect's
            # folder, the library and -I keeps one search path for the whole program
            roots = [Path(self.modules[self._stack[0]].real_path).parent]
        return [*roots, BUNDLED_LIBRARY, *[Path(p) for p in self.include]]

    def _load(self, text: str, path: str, real: str, name: str) -> ModuleInfo:
        tree = parse_module(text, path)
        info = ModuleInfo(path, real, name, text, tree)
        self.modules[real] = info
        self._stack.append(real)
        try:
            self._collect(info)
        finally:
            self._stack.pop()
        return info

    def _resolve(self, importer: ModuleInfo, stmt: ast.ImportFrom) -> tuple[str, str] | None:
        """(display path, real path) of the imported file, or None after reporting why not."""
        roots = self._roots_for(importer)
        real_roots = [os.path.realpath(r) for r in roots]
        parts = stmt.module.split(".") if stmt.module else []
        candidates: list[Path] = []
        if stmt.level > 0:
            base = Path(importer.real_path).parent
            for _ in range(stmt.level - 1):
                base = base.parent
            if not parts:
                self.sink.error("E012", "`from . import name` is not supported: name the module",
                                stmt.module_span, "write `from .module import name`")
                return None
            candidates.append(base.joinpath(*parts).with_suffix(".py"))
            outside = not _inside(os.path.realpath(base), real_roots)
            if outside:
                self.sink.error("E011", f"import `{'.' * stmt.level}{stmt.module}` leaves the search path",
                                stmt.module_span,
                                "imports may only reach the effect's folder, the bundled library and -I folders")
                return None
        else:
            for r in roots:
                candidates.append(r.joinpath(*parts).with_suffix(".py"))
            if parts and parts[0] == "library" and len(parts) > 1:
                candidates.insert(1, BUNDLED_LIBRARY.joinpath(*parts[1:]).with_suffix(".py"))
        for c in candidates:
            if c.is_file():
                real = os.path.realpath(c)
                if not _inside(real, real_roots):
                    self.sink.error("E011", f"import `{stmt.module}` resolves to `{c}`, outside the search path",
                                    stmt.module_span, "a symlink may not lead out of the search path")
                    return None
                return str(c), real
        searched = ", ".join(str(r) for r in roots)
        self.sink.error("E010", f"cannot find effect module `{'.' * stmt.level}{stmt.module}`",
                        stmt.module_span, f"searched {searched}")
        return None

    def _import(self, importer: ModuleInfo, stmt: ast.ImportFrom) -> ModuleInfo | None:
        resolved = self._resolve(importer, stmt)
        if resolved is None:
            return None
        display, real = resolved
        if real in self._stack:
            chain = [Path(self.modules[p].path).name for p in self._stack[self._stack.index(real):]]
            chain.append(Path(display).name)
            self.sink.error("E013", "import cycle: " + " -> ".join(chain), stmt.module_span,
                            "move the shared definitions into a module both can import")
            return None
        if real in self.modules:
            return self.modules[real]
        try:
            text = Path(real).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            self.sink.error("E010", f"cannot read effect module `{stmt.module}`: {e}", stmt.module_span)
            return None
        try:
            return self._load(text, display, real, stmt.module)
        except ShaderkitError as e:
            self.sink.items.extend(e.diagnostics)
            return None

    def _collect(self, info: ModuleInfo) -> None:
        body = info.tree.body
        for i, stmt in enumerate(body):
            if i == 0 and isinstance(stmt, ast.ExprStmt) and isinstance(stmt.value, ast.Str):
                info.docstring = stmt.value.value
                continue
            self._collect_stmt(info, stmt)

    def _declare(self, info: ModuleInfo, name: str, stmt: ast.Stmt, span: Span) -> None:
        if name in info.decls or name in info.imports:
            prev = info.decl_spans.get(name)
            where = f" (first defined at line {prev.line})" if prev else ""
            self.sink.error("E014", f"`{name}` is defined twice at module level{where}", span)
            return
        info.decls[name] = stmt
        info.decl_spans[name] = span

    def _collect_stmt(self, info: ModuleInfo, stmt: ast.Stmt) -> None:
        sink = self.sink
        if isinstance(stmt, ast.ImportFrom):
            dotted = "." * stmt.level + stmt.module
            if stmt.level == 0 and (stmt.module in IGNORED_MODULES or stmt.module.startswith("shaderkit.")):
                if stmt.module != "shaderkit.lang":
                    sink.error("E015", f"`from {stmt.module} import ...`: only `shaderkit.lang` may be imported",
                               stmt.module_span)
                return
            mod = self._import(info, stmt)
            if mod is None:
                return
            if stmt.star:
                info.star_imports.append(mod)
                return
            for alias in stmt.names:
                local = alias.asname or alias.name
                if alias.name not in mod.decls and alias.name not in mod.imports:
                    sink.error("E016", f"module `{dotted}` has no `{alias.name}`", alias.span)
                    continue
                if local in info.decls or local in info.imports:
                    sink.error("E014", f"`{local}` is defined twice at module level", alias.span)
                    continue
                info.imports[local] = ImportedName(mod, alias.name, alias.span)
                info.decl_spans[local] = alias.span
        elif isinstance(stmt, ast.FunctionDef | ast.ClassDef):
            self._declare(info, stmt.name, stmt, stmt.name_span)
        elif isinstance(stmt, ast.Assign):
            if len(stmt.targets) != 1 or not isinstance(stmt.targets[0], ast.Name):
                sink.error("E017", "a module-level assignment must bind one name", stmt.span)
                return
            self._declare(info, stmt.targets[0].id, stmt, stmt.targets[0].span)
        elif isinstance(stmt, ast.AnnAssign):
            if not isinstance(stmt.target, ast.Name) or stmt.value is None:
                sink.error("E017", "a module-level constant needs a name and a value", stmt.span)
                return
            self._declare(info, stmt.target.id, stmt, stmt.target.span)
        elif isinstance(stmt, ast.ExprStmt):
            v = stmt.value
            if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and v.func.id == "requires":
                info.requires.append(v)
            elif isinstance(v, ast.Str):
                pass  # a stray string is a comment
            elif isinstance(v, ast.Unsupported):
                sink.error("E002", f"{v.construct} is not supported in effects", v.span, v.hint)
            else:
                sink.error("E017", "an expression on its own does nothing at module level", stmt.span)
        elif isinstance(stmt, ast.Pass):
            pass
        elif isinstance(stmt, ast.UnsupportedStmt):
            sink.error("E002", f"{stmt.construct} is not supported in effects", stmt.span, stmt.hint)
        else:
            what = type(stmt).__name__.lower()
            sink.error("E017", f"`{what}` statement is not allowed at module level", stmt.span,
                       "code runs only inside functions")


def load_program_modules(text: str, path: str, include: list[str] | None, sink: DiagnosticSink) -> ModuleSet:
    return Loader(include, sink).load_root(text, path)
