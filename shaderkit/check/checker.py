"""Module-level checking: names, constants, options, types, resources; then one `Program`.

The checker runs once per variant (option values are just constants to it), resolves every
name across the imported modules lazily (declaration order doesn't matter), checks every
function body (`functions.py`, which specialises helpers per texture argument; the body checkers
see this class only through `context.CheckContext`), and assembles the `Program` of the IR with
bindings and uniform layouts. It never knows a target exists.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from shaderkit.check import fold as F
from shaderkit.check.builtins import BUILTIN_CONSTANTS, BUILTINS
from shaderkit.check.context import CheckedEntry, Namer, Spec
from shaderkit.check.exprs import ConstContext
from shaderkit.check.functions import check_entry, check_unreached_helpers, specialise
from shaderkit.check.symbols import (
    SPECIAL_NAMES,
    STAGE_BUILTINS,
    STRUCT_BASES,
    BuiltinFuncSym,
    ConstSym,
    FuncSym,
    OptionSym,
    RenderStateSym,
    SpecialSym,
    Symbol,
    TextureSym,
    TypeSym,
)
from shaderkit.diagnostics import DiagnosticSink, ShaderkitError, Span, suggest
from shaderkit.frontend import ast
from shaderkit.frontend.modules import ModuleInfo, ModuleSet
from shaderkit.ir import layout
from shaderkit.ir import nodes as ir
from shaderkit.ir.scalars import f32
from shaderkit.ir.types import (
    BOOL,
    BUILTIN_TYPES,
    FLOAT,
    INT,
    Field,
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    TextureType,
    Type,
    Vector,
)

FILTERS = ("linear", "nearest")
WRAPS = ("repeat", "clamp", "mirror")
BLENDS = ("opaque", "alpha", "additive", "premultiplied")
CULLS = ("none", "back", "front")
QUEUES = ("background", "geometry", "transparent", "overlay")


def snake(name: str) -> str:
    s = re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name)
    return s.lower()


@dataclass
class OptionDecl:
    name: str
    default: object
    choices: list[object] | None
    type: Type
    span: Span


_UNRESOLVED = object()


class Checker:
    def __init__(self, modules: ModuleSet, options: dict[str, object] | None, sink: DiagnosticSink):
        self.modules = modules
        self.root = modules.root
        self.sink = sink
        self.requested_options = dict(options or {})
        self.namer = Namer()
        self._symbols: dict[tuple[str, str], Symbol | None] = {}
        self._resolving: set[tuple[str, str]] = set()
        self.option_decls: dict[str, OptionDecl] = {}
        # filled as functions are checked (functions.py)
        self.specs: dict[tuple, Spec] = {}
        self.spec_order: list[Spec] = []
        self._instances: dict[str, str] = {}  # uniform block -> its instance's name

    # ---- diagnostics ----
    def error(self, code: str, message: str, span: Span, hint: str | None = None) -> None:
        for d in self.sink.items:  # a helper checked for several specialisations reports once
            if d.code == code and d.span == span and d.message == message:
                return
        self.sink.error(code, message, span, hint)

    def specialise(self, sym: FuncSym, bindings: dict[str, ir.Expr], span: Span) -> Spec | None:
        return specialise(self, sym, bindings, span)

    # ---- name resolution ----
    def lookup(self, mod: ModuleInfo, name: str) -> Symbol | None:
        key = (mod.real_path, name)
        sym = self._symbols.get(key, _UNRESOLVED)
        if sym is not _UNRESOLVED:  # (None is a result too: an unknown name)
            return sym  # type: ignore[return-value]
        if key in self._resolving:
            span = mod.decl_spans.get(name)
            if span is not None:
                self.error("E021", f"`{name}` is defined in terms of itself", span)
            return None
        self._resolving.add(key)
        try:
            sym = self._resolve(mod, name)
        finally:
            self._resolving.discard(key)
        self._symbols[key] = sym
        return sym

    def _resolve(self, mod: ModuleInfo, name: str) -> Symbol | None:
        if name in mod.decls:
            return self._declare(mod, name, mod.decls[name])
        if name in mod.imports:
            imp = mod.imports[name]
            return self.lookup(imp.module, imp.name)
        for star in mod.star_imports:
            if not name.startswith("_") and (name in star.decls or name in star.imports):
                return self.lookup(star, name)
        if name in BUILTIN_TYPES:
            return TypeSym(BUILTIN_TYPES[name])
        if name in BUILTINS:
            return BuiltinFuncSym(name)
        if name in BUILTIN_CONSTANTS:
            return ConstSym(ir.Literal(f32(BUILTIN_CONSTANTS[name]), FLOAT), Span("<builtin>", 0, 0, 0, 0))
        if name in SPECIAL_NAMES:
            return SpecialSym(name)
        return None

    def visible_names(self, mod: ModuleInfo) -> set[str]:
        names = set(mod.decls) | set(mod.imports) | set(BUILTIN_TYPES) | set(BUILTINS)
        names |= set(BUILTIN_CONSTANTS) | SPECIAL_NAMES
        for star in mod.star_imports:
            names |= {n for n in star.decls if not n.startswith("_")}
        return names

    def declared(self, mod: ModuleInfo, name: str) -> bool:
        """`name` is declared (its declaration may have failed and been reported already)."""
        return name in mod.decls or name in mod.imports or any(name in s.decls for s in mod.star_imports)

    def unknown_name(self, mod: ModuleInfo, name: str, span: Span, extra: set[str] = frozenset(),
                     field_of: str | None = None) -> None:
        """E020; `field_of` names the parameter that has a field `name` (`h` for a bare
        `rim_power` meant as `h.rim_power`), the likeliest fix of all."""
        if self.declared(mod, name):
            return  # its own declaration already has an error
        if field_of is not None:
            hint = f"did you mean `{field_of}.{name}`? (`{name}` is a field of the parameter `{field_of}`)"
        else:
            hint = suggest(name, self.visible_names(mod) | set(extra))
        pyhint = {
            "print": "shaders can't print; return the value and inspect it with `Effect.run`",
            "len": "vector sizes are static: use the type (vec3 has 3 components)",
            "sum": "there is no `sum`: add the terms up in a `for` loop "
                   "(`total = 0.0`, then `for i in range(n): total += ...`)",
            "math": "the math functions are built in: write `sin(x)`, not `math.sin(x)`",
            "np": "effects are compiled, not run: NumPy isn't available inside them",
            "self": "classes have no methods in effects",
            "float32": "use `float`", "True_": None,
        }.get(name)
        self.error("E020", f"unknown name `{name}`", span, pyhint or hint)

    # ---- module-level declarations ----
    def _declare(self, mod: ModuleInfo, name: str, stmt: ast.Stmt) -> Symbol | None:
        if isinstance(stmt, ast.ClassDef):
            return self._class(mod, stmt)
        if isinstance(stmt, ast.FunctionDef):
            return self._function_signature(mod, stmt)
        if isinstance(stmt, ast.Assign):
            return self._assignment(mod, name, None, stmt.value, stmt.span)
        if isinstance(stmt, ast.AnnAssign):
            return self._assignment(mod, name, stmt.annotation, stmt.value, stmt.span)
        return None

    def const_expr(self, mod: ModuleInfo, e: ast.Expr, want: Type | None = None, what: str = "value") -> ir.Expr | None:
        """Check `e` as a compile-time constant (module constants, defaults, options)."""
        ctx = ConstContext(self, mod)
        value = ctx.expr(e)
        if value is None:
            return None
        if want is not None:
            value = ctx.coerce(value, want, e.span, what)
            if value is None:
                return None
        if not F.is_const(value):
            self.error("E022", f"{what} must be a compile-time constant", e.span,
                       "module-level names are constants; compute per-pixel values inside a function")
            return None
        return value

    def _assignment(self, mod: ModuleInfo, name: str, ann: ast.Expr | None, value: ast.Expr, span: Span):
        if isinstance(value, ast.Call) and isinstance(value.func, ast.Name):
            fn = self.lookup(mod, value.func.id)
            if isinstance(fn, TypeSym) and isinstance(fn.type, TextureType):
                return self._texture(mod, name, value)
            if isinstance(fn, SpecialSym):
                if fn.name == "option":
                    return self._option(mod, name, value)
                if fn.name == "Texture2D":
                    return self._texture(mod, name, value)
                if fn.name == "RenderState":
                    return self._render_state(mod, value)
        want = self.type_of(mod, ann) if ann is not None else None
        if ann is not None and want is None:
            return None
        expr = self.const_expr(mod, value, want, f"module constant `{name}`")
        return ConstSym(expr, span) if expr is not None else None

    def _pick(self, mod: ModuleInfo, v: ast.Expr) -> ast.Expr | None:
        """`"alpha" if OUTER else "opaque"`: the branch a constant condition (an option) takes."""
        while isinstance(v, ast.IfExp):
            cond = self.const_expr(mod, v.test, BOOL, "the condition")
            if cond is None:
                return None
            v = v.body if F.value_of(cond) else v.orelse
        return v

    def _keywords(self, mod: ModuleInfo, call: ast.Call, allowed: dict[str, tuple], what: str) -> dict[str, object]:
        """String/bool keyword arguments of Texture2D(...) / RenderState(...); each may be an
        `a if OPTION else b` choice between constants."""
        out: dict[str, object] = {}
        if call.args:
            self.error("E023", f"`{what}` takes keyword arguments only", call.args[0].span,
                       "write e.g. " + ", ".join(f"{k}=..." for k in allowed))
        for kw in call.keywords:
            if kw.name not in allowed:
                self.error("E023", f"`{what}` has no option `{kw.name}`", kw.span,
                           suggest(kw.name, allowed) or "options: " + ", ".join(allowed))
                continue
            choices = allowed[kw.name]
            v = self._pick(mod, kw.value)
            if v is None:
                continue
            if choices == (True, False):
                if not (isinstance(v, ast.Const) and isinstance(v.value, bool)):
                    self.error("E023", f"`{kw.name}` must be True or False", v.span)
                    continue
                out[kw.name] = v.value
                continue
            if not isinstance(v, ast.Str) or v.value not in choices:
                shown = ", ".join(f'"{c}"' for c in choices)
                got = f'"{v.value}"' if isinstance(v, ast.Str) else "an expression"
                hint = suggest(v.value, choices) if isinstance(v, ast.Str) else None
                self.error("E023", f"`{kw.name}` must be one of {shown}, not {got}", v.span, hint)
                continue
            out[kw.name] = v.value
        return out

    def _texture(self, mod: ModuleInfo, name: str, call: ast.Call) -> Symbol | None:
        kw = self._keywords(mod, call, {"filter": FILTERS, "wrap": WRAPS}, "Texture2D")
        gname = name if mod is self.root else f"{mod.stem}_{name}"
        return TextureSym(self.namer.take(gname), str(kw.get("filter", "linear")), str(kw.get("wrap", "repeat")),
                          call.span)

    def _render_state(self, mod: ModuleInfo, call: ast.Call) -> Symbol:
        kw = self._keywords(mod, call, {"blend": BLENDS, "depth_test": (True, False), "depth_write": (True, False),
                                   "cull": CULLS, "queue": QUEUES}, "RenderState")
        if "queue" not in kw and kw.get("blend", "opaque") != "opaque":
            kw["queue"] = "transparent"  # (made with it: IR nodes are not assigned to once made)
        return RenderStateSym(ir.RenderState(**kw), call.span)  # type: ignore[arg-type]

    def _option(self, mod: ModuleInfo, name: str, call: ast.Call) -> Symbol | None:
        if len(call.args) != 1:
            self.error("E024", "`option(default, choices=[...])` takes one default value", call.span)
            return None
        default = self.const_expr(mod, call.args[0], None, f"the default of option `{name}`")
        if default is None:
            return None
        t = default.type
        if not isinstance(t, Scalar):
            self.error("E024", f"option `{name}` must be a bool, int or float, not `{t}`", call.args[0].span)
            return None
        choices: list[object] | None = None
        for kw in call.keywords:
            if kw.name != "choices":
                self.error("E024", f"`option` has no argument `{kw.name}`", kw.span, "options: choices=[...]")
                continue
            if not isinstance(kw.value, ast.List) or not kw.value.elts:
                self.error("E024", "`choices` must be a non-empty list of constants", kw.value.span)
                continue
            choices = []
            for el in kw.value.elts:
                c = self.const_expr(mod, el, t, f"a choice of option `{name}`")
                if c is not None:
                    choices.append(F.python_value(c))
        dval = F.python_value(default)
        if choices is not None and dval not in choices:
            self.error("E024", f"the default {dval!r} of option `{name}` is not among its choices {choices}",
                       call.args[0].span)
        value_expr = default
        if mod is self.root:
            self.option_decls[name] = OptionDecl(name, dval, choices, t, call.span)
            if name in self.requested_options:
                req = self.requested_options[name]
                value_expr = self._option_value(name, req, t, choices, call.span)
        return OptionSym(name, dval, choices, t, value_expr, call.span)

    def _option_value(self, name: str, value: object, t: Type, choices, span: Span) -> ir.Expr:
        from shaderkit.check.options import coerce_option_value

        try:
            v = coerce_option_value(value, t, choices)
        except ValueError as e:
            raise ShaderkitError([self._opt_diag(f"option `{name}`: {e}", span)]) from None
        return F.to_ir(v, t, span)

    def _opt_diag(self, msg: str, span: Span):
        from shaderkit.diagnostics import Diagnostic

        return Diagnostic("E025", msg, span)

    # ---- types ----
    def type_of(self, mod: ModuleInfo, e: ast.Expr | None, allow_texture: bool = False,
                allow_none: bool = False) -> Type | None:
        if e is None:
            return None
        if isinstance(e, ast.Const) and e.value is None and allow_none:
            from shaderkit.ir.types import VOID

            return VOID
        if isinstance(e, ast.Str):
            self.error("E026", "string annotations are not supported", e.span, "write the type name itself")
            return None
        if not isinstance(e, ast.Name):
            self.error("E026", "a type must be a name such as `float`, `vec3` or a struct", e.span)
            return None
        sym = self.lookup(mod, e.id)
        if isinstance(sym, TypeSym):
            if isinstance(sym.type, TextureType) and not allow_texture:
                self.error("E026", "`Texture2D` can only be a module-level texture or a helper parameter", e.span)
                return None
            return sym.type
        if sym is None:
            hint = suggest(e.id, list(BUILTIN_TYPES) + [n for n in self.visible_names(mod) if n[:1].isupper()])
            pyhint = {"list": "effects have no lists", "tuple": "use a vector type such as vec3",
                      "double": "use `float` (32-bit)", "str": "effects have no strings"}.get(e.id)
            self.error("E027", f"unknown type `{e.id}`", e.span, pyhint or hint)
            return None
        self.error("E026", f"`{e.id}` is not a type", e.span)
        return None

    def _class(self, mod: ModuleInfo, c: ast.ClassDef) -> Symbol | None:
        if c.decorators:
            self.error("E002", "decorated classes are not supported", c.decorators[0].span)
        base_names = [b.id for b in c.bases if isinstance(b, ast.Name)]
        bases = [n for n in base_names if isinstance(self.lookup(mod, n), SpecialSym) and n in STRUCT_BASES]
        if len(c.bases) != 1 or len(bases) != 1 or c.keywords:
            self.error("E030", f"class `{c.name}` must derive from exactly one of Uniforms, Struct, Attributes, "
                       "Varyings", c.name_span, "e.g. `class Params(Uniforms):`")
            return None
        kind = StructKind(bases[0])
        fields: list[Field] = []
        defaults: dict[str, ir.Expr] = {}
        field_spans: dict[str, Span] = {}
        for i, st in enumerate(c.body):
            if i == 0 and isinstance(st, ast.ExprStmt) and isinstance(st.value, ast.Str):
                continue
            if isinstance(st, ast.Pass):
                continue
            if isinstance(st, ast.FunctionDef):
                self.error("E002", f"classes with methods are not supported (`{c.name}.{st.name}`)", st.name_span,
                           "write a module-level helper function that takes the struct")
                continue
            if not isinstance(st, ast.AnnAssign) or not isinstance(st.target, ast.Name):
                self.error("E031", "a class body holds only fields: `name: type` or `name: type = default`",
                           st.span)
                continue
            fname = st.target.id
            if fname in field_spans:
                self.error("E031", f"field `{fname}` is declared twice", st.target.span)
                continue
            ft = self.type_of(mod, st.annotation)
            if ft is None:
                continue
            builtin = None
            if st.value is not None and _is_builtin_marker(st.value):
                builtin = st.value.attr  # type: ignore[union-attr]
                if kind not in (StructKind.VARYINGS, StructKind.ATTRIBUTES):
                    self.error("E032", "`builtin.*` marks stage inputs/outputs: only in Attributes or Varyings",
                               st.value.span)
                    continue
                want = STAGE_BUILTINS.get(builtin)
                if want is None:
                    self.error("E032", f"unknown builtin `{builtin}`", st.value.span,
                               suggest(builtin, STAGE_BUILTINS) or "builtins: " + ", ".join(STAGE_BUILTINS))
                    continue
                if ft != BUILTIN_TYPES[want]:
                    self.error("E032", f"`builtin.{builtin}` is a `{want}`, not `{ft}`", st.annotation.span)
                    continue
                if builtin == "position" and kind is not StructKind.VARYINGS:
                    self.error("E032", "`builtin.position` belongs in a Varyings class", st.value.span)
                    continue
                if builtin != "position" and kind is not StructKind.ATTRIBUTES:
                    self.error("E032", f"`builtin.{builtin}` is a compute input: put it in an Attributes class",
                               st.value.span)
                    continue
            elif st.value is not None:
                if kind is not StructKind.UNIFORMS:
                    self.error("E033", f"only Uniforms fields have defaults (`{c.name}` is a {kind.value})",
                               st.value.span)
                    continue
                d = self.const_expr(mod, st.value, ft, f"the default of `{c.name}.{fname}`")
                if d is None:
                    continue
                defaults[fname] = d
            if not self._field_type_ok(kind, ft, st.annotation.span, c.name, fname):
                continue
            fields.append(Field(fname, ft, builtin))
            field_spans[fname] = st.target.span
        if kind is StructKind.VARYINGS and sum(1 for f in fields if f.builtin == "position") > 1:
            self.error("E032", f"`{c.name}` marks more than one field as `builtin.position`", c.name_span)
        gname = c.name if mod is self.root else f"{mod.stem}_{c.name}"
        st_type = StructType(self.namer.take(gname), tuple(fields), kind)
        return TypeSym(st_type, c.name_span, defaults, field_spans)

    def _field_type_ok(self, kind: StructKind, t: Type, span: Span, cls: str, fname: str) -> bool:
        if kind is StructKind.UNIFORMS:
            ok = isinstance(t, (Scalar, Vector, Matrix))
            why = "uniform fields are scalars, vectors or matrices"
        elif kind in (StructKind.ATTRIBUTES, StructKind.VARYINGS):
            ok = isinstance(t, (Scalar, Vector)) and t.kind is not Kind.BOOL  # type: ignore[union-attr]
            why = "stage inputs/outputs are float, int or uint scalars and vectors (no bool, no matrix)"
        else:
            ok = not isinstance(t, TextureType)
            why = "struct fields can't be textures"
        if not ok:
            self.error("E034", f"`{cls}.{fname}` can't be `{t}`: {why}", span)
        return ok

    # ---- functions ----
    def _function_signature(self, mod: ModuleInfo, d: ast.FunctionDef) -> Symbol | None:
        stage, wg = self._stage_of(mod, d)
        params = []
        ok = True
        seen_default = False
        for p in d.params:
            if p.default is not None:
                seen_default = True
            elif seen_default and p.name != "*":
                self.error("E001", "syntax error: a parameter without a default follows one with a default",
                           p.span, f"give `{p.name}` a default, or move it before the defaulted parameters")
                ok = False
            if p.name == "*":
                self.error("E002", "`*args`, `**kwargs` and `/` parameters are not supported", p.span)
                ok = False
                continue
            if p.annotation is None:
                self.error("E035", f"parameter `{p.name}` of `{d.name}` needs a type annotation", p.span,
                           f"e.g. `{p.name}: float`")
                ok = False
                continue
            t = self.type_of(mod, p.annotation, allow_texture=stage is None)
            if t is None:
                ok = False
                continue
            if p.default is not None and stage is None and not isinstance(t, TextureType) \
                    and not (isinstance(t, StructType) and t.kind is StructKind.UNIFORMS) \
                    and self.const_expr(mod, p.default, t, f"the default of `{p.name}`") is None:
                ok = False  # checked here, not at a call that omits it: an unused default is reported too
            params.append((p.name, t, p.default, p.span))
        if d.returns is None:
            self.error("E035", f"`{d.name}` needs a return annotation", d.name_span, "e.g. `-> vec4`")
            return None
        ret = self.type_of(mod, d.returns, allow_none=True)
        if ret is None or not ok:
            return None
        gname = d.name if mod is self.root else f"{mod.stem}_{d.name}"
        ir_name = self.namer.take(gname) if stage is None else d.name
        return FuncSym(mod, d, ir_name, params, ret, stage, wg)

    def _stage_of(self, mod: ModuleInfo, d: ast.FunctionDef) -> tuple[ir.Stage | None, tuple[int, int, int]]:
        stage = None
        wg = (1, 1, 1)
        for dec in d.decorators:
            target = dec.func if isinstance(dec, ast.Call) else dec
            name = target.id if isinstance(target, ast.Name) else None
            sym = self.lookup(mod, name) if name else None
            if not (isinstance(sym, SpecialSym) and sym.name in ("vertex", "fragment", "compute")):
                self.error("E036", "the only decorators are @vertex, @fragment and @compute(workgroup_size=...)",
                           dec.span)
                continue
            if stage is not None:
                self.error("E036", f"`{d.name}` has more than one stage decorator", dec.span)
                continue
            stage = ir.Stage(sym.name)
            if isinstance(dec, ast.Call):
                if sym.name != "compute":
                    self.error("E036", f"@{sym.name} takes no arguments", dec.span)
                else:
                    wg = self._workgroup(mod, dec)
        return stage, wg

    def _workgroup(self, mod: ModuleInfo, dec: ast.Call) -> tuple[int, int, int]:
        for kw in dec.keywords:
            if kw.name == "workgroup_size" and isinstance(kw.value, ast.Tuple) and 1 <= len(kw.value.elts) <= 3:
                sizes = []
                for el in kw.value.elts:
                    v = self.const_expr(mod, el, INT, "a workgroup size")
                    sizes.append(int(F.python_value(v)) if v is not None else 1)
                while len(sizes) < 3:
                    sizes.append(1)
                if any(s < 1 for s in sizes) or sizes[0] * sizes[1] * sizes[2] > 256:
                    self.error("E036", "workgroup sizes are positive and at most 256 invocations in all",
                               kw.value.span)
                return sizes[0], sizes[1], sizes[2]
        self.error("E036", "@compute needs `workgroup_size=(x, y, z)`", dec.span)
        return (1, 1, 1)

    # ---- program ----
    def build(self) -> ir.Program:
        root = self.root
        for name in [*root.decls, *root.imports]:  # resolve everything so every error is reported
            self.lookup(root, name)
        for name in self.requested_options:
            if name not in self.option_decls:
                hint = suggest(name, self.option_decls)
                opts = ", ".join(self.option_decls) or "none"
                raise ShaderkitError([self._opt_diag(
                    f"unknown option `{name}` (this effect's options: {opts})" + (f"; {hint}" if hint else ""),
                    Span(root.path, 1, 1, 1, 1))])
        entries: list[CheckedEntry] = []
        helpers: list[FuncSym] = []
        for name in root.decls:
            sym = self._symbols.get((root.real_path, name))
            if isinstance(sym, FuncSym) and sym.stage is not None:
                e = check_entry(self, sym)
                if e is not None:
                    entries.append(e)
            elif isinstance(sym, FuncSym):
                helpers.append(sym)
        check_unreached_helpers(self, helpers)  # a module of helpers only is checked all the same
        self.sink.raise_if_any()
        return self._assemble(entries)

    def _assemble(self, checked: list[CheckedEntry]) -> ir.Program:
        specs = [s for s in self.spec_order if s.reached]
        entries = [c.entry for c in checked]
        used_blocks: list[str] = []
        used_textures: list[str] = []
        for e in entries:
            for u in e.uniforms:
                if u not in used_blocks:
                    used_blocks.append(u)
            for t in e.textures:
                if t not in used_textures:
                    used_textures.append(t)
        block_syms = {s.type.name: s for s in self._symbols.values()
                      if isinstance(s, TypeSym) and isinstance(s.type, StructType)}
        tex_syms = {s.name: s for s in self._symbols.values() if isinstance(s, TextureSym)}
        # declaration order, not first-use order, keeps bindings stable when code moves
        order = {n: i for i, n in enumerate(self._decl_order())}
        used_blocks.sort(key=lambda n: order.get(n, 1 << 20))
        used_textures.sort(key=lambda n: order.get(n, 1 << 20))
        uniforms = []
        for b, name in enumerate(used_blocks):
            sym = block_syms[name]
            st = sym.type
            assert isinstance(st, StructType)
            types = [f.type for f in st.fields]
            o140, s140 = layout.layout(types, "std140")
            ow, sw = layout.layout(types, "wgsl")
            fields = [
                ir.UniformField(f.name, f.type, F.python_value(sym.defaults[f.name]) if f.name in sym.defaults
                                else _zero(f.type), o140[i], ow[i], sym.field_spans.get(f.name, sym.span))
                for i, f in enumerate(st.fields)
            ]
            uniforms.append(ir.UniformBlock(name, self.instance_name(name), fields, b, s140, sw, st,
                                            sym.span or Span(self.root.path, 1, 1, 1, 1)))
        nb = len(uniforms)
        textures = []
        for i, name in enumerate(used_textures):
            t = tex_syms[name]
            textures.append(ir.Texture(name, t.filter, t.wrap, i, nb + i, nb + 2 * i, nb + 2 * i + 1, t.span))
        structs = self._structs(specs, checked)
        state = ir.RenderState()
        for name in self.root.decls:
            sym = self._symbols.get((self.root.real_path, name))
            if isinstance(sym, RenderStateSym):
                state = sym.state
        options = {n: F.python_value(self._symbols[(self.root.real_path, n)].expr)  # type: ignore[union-attr]
                   for n in self.option_decls if (self.root.real_path, n) in self._symbols}
        return ir.Program(
            effect=self.root.stem,
            path=self.root.path,
            options=options,
            structs=structs,
            uniforms=uniforms,
            textures=textures,
            functions=[s.function for s in specs],  # type: ignore[misc]  (a reached helper was checked to its end)
            entry_points=entries,
            render_state=state,
            sources=self.modules.sources,
        )

    def _decl_order(self) -> list[str]:
        names = []
        for sym in self._symbols.values():
            if isinstance(sym, TypeSym) and isinstance(sym.type, StructType):
                names.append(sym.type.name)
            elif isinstance(sym, TextureSym):
                names.append(sym.name)
        return names

    def instance_name(self, block: str) -> str:
        if block not in self._instances:
            self._instances[block] = self.namer.take(snake(block))
        return self._instances[block]

    def _structs(self, specs: list[Spec], checked: list[CheckedEntry]) -> list[StructType]:
        seen: dict[str, StructType] = {}

        def visit(t: Type) -> None:
            if isinstance(t, StructType) and t.name not in seen:
                for f in t.fields:
                    visit(f.type)
                seen[t.name] = t

        for s in specs:
            for t in s.struct_types:
                visit(t)
        for c in checked:
            e = c.entry
            if e.input is not None:
                visit(e.input.type)
            visit(e.return_type)
            for t in c.struct_types:
                visit(t)
        return [t for t in seen.values() if t.kind is not StructKind.UNIFORMS]


def _is_builtin_marker(e: ast.Expr) -> bool:
    return isinstance(e, ast.Attribute) and isinstance(e.value, ast.Name) and e.value.id == "builtin"


def _zero(t: Type):
    if isinstance(t, Scalar):
        return False if t.kind is Kind.BOOL else (0.0 if t.kind is Kind.FLOAT else 0)
    if isinstance(t, Vector):
        z = False if t.kind is Kind.BOOL else (0.0 if t.kind is Kind.FLOAT else 0)
        return tuple([z] * t.size)
    if isinstance(t, Matrix):
        return tuple(tuple(0.0 for _ in range(t.size)) for _ in range(t.size))
    return None


__all__ = ["Checker", "BOOL"]
