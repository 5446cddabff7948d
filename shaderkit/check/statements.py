"""Checking function bodies: locals, statements, assignment.

`FunctionChecker` adds locals, statements and Python's function-wide scoping to `ExprContext`.
"""

from __future__ import annotations

from shaderkit.check import fold as F
from shaderkit.check.context import CheckContext, Spec
from shaderkit.check.exprs import BINOPS, RESERVED_LOCALS, Bail, ExprContext, is_int_literal, respan
from shaderkit.check.scope import Scan, Var, common_prefix
from shaderkit.check.symbols import FuncSym, SpecialSym
from shaderkit.diagnostics import Span, suggest
from shaderkit.frontend import ast
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import (
    BOOL,
    FLOAT,
    INT,
    TEXTURE,
    VOID,
    Scalar,
    StructKind,
    StructType,
    TextureType,
    Type,
    Vector,
    VoidType,
)


class FunctionChecker(ExprContext):
    def __init__(self, checker: CheckContext, spec: Spec | None, sym: FuncSym, stage: ir.Stage | None,
                 entry_input: tuple[str, StructType] | None = None):
        super().__init__(checker, sym.module)
        self.spec = spec or Spec(sym, {}, sym.ir_name)
        self.sym = sym
        self.stage = stage  # the entry's stage, None for helpers
        self.vars: dict[str, Var] = {}
        self.loop_depth = 0
        self.return_type = sym.return_type
        self.entry_input = entry_input
        self.local_taken: set[str] = set()
        self._decl_points: dict[tuple, list[tuple[str, bool]]] = {}
        self.had_errors = False  # a statement was dropped: don't also claim a missing return
        self.quiet_unknown = False
        self.reading: set[int] = set()  # ids of the top-level IR statements that built resource nodes

    # ---- names ----
    def local_names(self) -> set[str]:
        return set(self.vars)

    def field_owner(self, name: str) -> str | None:
        for local, v in self.vars.items():
            if isinstance(v.type, StructType) and v.type.field(name) is not None:
                return local
        return None

    def fresh_local(self, want: str) -> str:
        name, i = want, 2
        while name in self.local_taken or name in self.c.namer.taken or name in RESERVED_LOCALS:
            name = f"{want}_{i}" if i > 2 or want.endswith("_") else f"{want}_"
            i += 1
        self.local_taken.add(name)
        return name

    def x_Name(self, e: ast.Name) -> ir.Expr:
        v = self.vars.get(e.id)
        if v is not None:
            if v.type is None:
                if v.poisoned:
                    raise Bail
                self.bail("E057", f"`{e.id}` is used before it is assigned", e.span)
            if isinstance(v.type, TextureType) or v.readonly == "binding":
                bound = self.spec.bindings.get(e.id)
                assert bound is not None
                self.resource_nodes += 1
                return respan(bound, e.span) if not isinstance(bound, ir.TextureRef) else \
                    ir.TextureRef(bound.name, TEXTURE, e.span)
            if v.readonly == "stage":
                return ir.StageInput(v.name, v.type, e.span)
            return ir.Local(v.name, v.type, e.span)
        if e.id in self.pending_loop_vars:
            self.bail("E057", f"loop variable `{e.id}` is not visible outside its loop", e.span,
                      "copy it into another variable inside the loop")
        sym = self.c.lookup(self.mod, e.id)
        if sym is None and self.quiet_unknown:
            raise Bail
        return self.symbol_value(sym, e)

    pending_loop_vars: set[str] = set()

    def use_struct(self, t: Type) -> None:
        if isinstance(t, StructType) and t not in self.spec.struct_types:
            self.spec.struct_types.append(t)

    def fragment_only(self, name: str, span: Span) -> None:
        if self.stage is None:
            if self.spec.fragment_only_span is None:
                self.spec.fragment_only_span, self.spec.fragment_only_name = span, name
            return
        if self.stage is not ir.Stage.FRAGMENT:
            self.bail("E056", f"`{name}` is only available in fragment entry points, not in @{self.stage.value}",
                      span, "use `sample_lod(t, uv, 0.0)` outside fragment code" if name == "sample" else None)

    # ---- calls of helpers ----
    def helper_call(self, sym: FuncSym, e: ast.Call) -> ir.Expr:
        if sym.stage is not None:
            self.bail("E058", f"`{sym.decl.name}` is an entry point and can't be called", e.span,
                      "move the shared code into a helper function")
        params = sym.params
        given: dict[str, tuple[ast.Expr, Span]] = {}
        if len(e.args) > len(params):
            self.bail("E054", f"`{sym.decl.name}` takes {len(params)} argument{'s' if len(params) != 1 else ''}, "
                      f"got {len(e.args)}", e.span)
        for (pname, _, _, _), a in zip(params, e.args, strict=False):
            given[pname] = (a, a.span)
        pnames = [p[0] for p in params]
        for kw in e.keywords:
            if kw.name not in pnames:
                self.bail("E052", f"`{sym.decl.name}` has no parameter `{kw.name}`", kw.span,
                          suggest(kw.name, pnames))
            if kw.name in given:
                self.bail("E052", f"parameter `{kw.name}` is given twice", kw.span)
            given[kw.name] = (kw.value, kw.value.span)
        bindings: dict[str, ir.Expr] = {}
        values: list[ir.Expr] = []
        for pname, ptype, default, _ in params:
            if pname not in given:
                if default is None:
                    self.bail("E054", f"`{sym.decl.name}` is missing argument `{pname}`", e.span)
                v = self.c.const_expr(sym.module, default, ptype, f"the default of `{pname}`")
                if v is None:
                    raise Bail
                values.append(v)
                continue
            a, span = given[pname]
            v = self.check(a)
            if isinstance(ptype, TextureType):
                if not isinstance(v, ir.TextureRef):
                    self.bail("E040", f"argument `{pname}` must be a Texture2D, found `{v.type}`", span)
                bindings[pname] = v
                continue
            if isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS:
                if not isinstance(v, ir.UniformRef) or v.block != ptype.name:
                    self.bail("E040", f"argument `{pname}` must be the `{ptype.name}` uniform block", span)
                bindings[pname] = v
                continue
            values.append(self._coerce(v, ptype, span, f"argument `{pname}`"))
        callee = self.c.specialise(sym, bindings, e.span)
        if callee is None:
            raise Bail
        if callee not in self.spec.calls:
            self.spec.calls.append(callee)
        self.use_struct(sym.return_type)
        self.resource_nodes += 1
        return ir.Call(callee.name, tuple(values), sym.return_type, e.span)

    # ---- statements ----
    def body(self, stmts: list[ast.Stmt]) -> list[ir.Stmt]:
        scan = Scan()
        scan.block(stmts, ())
        self.pending_loop_vars = set(scan.loop_vars)
        for name, refs in scan.refs.items():
            if name in self.vars:  # parameters are declared already
                continue
            if name not in scan.written:
                continue
            if name in scan.loop_vars:
                loops = scan.loop_vars[name]
                outside = [r for r in refs if r.write and not any(r.path[:len(lp)] == lp for lp in loops)]
                if outside:
                    self.err("E059", f"`{name}` is both a loop variable and assigned elsewhere", outside[0].stmt.span,
                             "use another name for one of them")
                continue  # writes inside its loop are reported by the assignment itself
            first = refs[0]
            if not first.write:
                # read before any assignment in program order: Python's UnboundLocalError
                self.vars[name] = Var(None, name)
                continue
            lca = common_prefix([r.path for r in refs])
            if first.path == lca:
                key, direct = (lca, first.index), isinstance(first.stmt, (ast.Assign, ast.AnnAssign))
            else:
                key, direct = (lca, first.path[len(lca)][0]), False
            self._decl_points.setdefault(key, []).append((name, direct))
            self.vars[name] = Var(None, self.fresh_local(name))
        return self.block(stmts, ())

    def block(self, stmts: list[ast.Stmt], path: tuple) -> list[ir.Stmt]:
        out: list[ir.Stmt] = []
        points = self._decl_points
        placeholders = False  # a Declare of this block may be left without a type (then dropped)
        for i, s in enumerate(stmts):
            pending = []
            for name, direct in points.get((path, i), ()):
                var = self.vars[name]
                if direct and self._is_plain_assign(s, name):
                    var.declare = ir.Declare(var.name, VOID, None, s.span)  # the statement fills it in
                    var.direct = True
                    continue
                d = ir.Declare(var.name, VOID, None, s.span)
                var.declare = d
                out.append(d)
                pending.append((var, d))
                placeholders = True
            before = self.resource_nodes
            produced = self.stmt(s, path, i)
            if not path and self.resource_nodes != before:
                self.reading.update(map(id, produced))
            out.extend(produced)
            for var, d in pending:
                if var.type is not None:
                    d.type = var.type
                    self.use_struct(var.type)
        if not placeholders:  # (the statements' own Declares have their types)
            return out
        return [s for s in out if not (isinstance(s, ir.Declare) and isinstance(s.type, VoidType))]

    @staticmethod
    def _is_plain_assign(s: ast.Stmt, name: str) -> bool:
        if isinstance(s, ast.Assign):
            return len(s.targets) == 1 and isinstance(s.targets[0], ast.Name) and s.targets[0].id == name
        return isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name) and s.target.id == name

    def stmt(self, s: ast.Stmt, path: tuple, i: int) -> list[ir.Stmt]:
        # the `s_<Node>` method, kept in the table of `check` (no syntax class is both a
        # statement and an expression)
        table = self._methods
        method = table.get(s.__class__)
        if method is None:
            method = table[s.__class__] = getattr(type(self), "s_" + type(s).__name__)
        try:
            return method(self, s, path, i)
        except Bail:
            self.had_errors = True
            return []
        except F.FoldError as fe:
            self.err("E060", str(fe), s.span)
            self.had_errors = True
            return []

    def s_Pass(self, s, path, i):
        return []

    def s_ExprStmt(self, s: ast.ExprStmt, path, i):
        v = s.value
        if isinstance(v, ast.Str):
            return []  # a docstring or a string used as a comment
        if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and isinstance(
                self.c.lookup(self.mod, v.func.id), SpecialSym) and v.func.id == "discard" \
                and v.func.id not in self.vars:
            if v.args or v.keywords:
                self.bail("E054", "`discard()` takes no arguments", v.span)
            if self.stage is None:
                self.bail("E061", "`discard()` is only allowed in a fragment entry point, not in a helper",
                          v.span, "return a flag from the helper and discard in the entry point")
            if self.stage is not ir.Stage.FRAGMENT:
                self.bail("E061", f"`discard()` is only allowed in fragment entry points, not @{self.stage.value}",
                          v.span)
            return [ir.Discard(s.span)]
        if isinstance(v, ast.Unsupported):
            self.check(v)
        self.check(v)
        self.bail("E062", "this expression's value is unused", s.span,
                  "functions have no side effects; assign the result" if isinstance(v, ast.Call) else None)
        return []

    def s_UnsupportedStmt(self, s: ast.UnsupportedStmt, path, i):
        self.quiet_unknown = True  # names it would have bound are unknown now; one error is enough
        self.bail("E002", f"{s.construct} is not supported in effects", s.span, s.hint)

    def s_FunctionDef(self, s: ast.FunctionDef, path, i):
        self.bail("E002", "nested functions are not supported", s.name_span, "define helpers at module level")

    def s_ClassDef(self, s: ast.ClassDef, path, i):
        self.bail("E002", "classes inside functions are not supported", s.name_span)

    def s_ImportFrom(self, s: ast.ImportFrom, path, i):
        self.bail("E002", "imports inside functions are not supported", s.span, "import at module level")

    def s_Return(self, s: ast.Return, path, i):
        rt = self.return_type
        if s.value is None:
            if not isinstance(rt, VoidType):
                self.bail("E063", f"`return` needs a `{rt}` value", s.span)
            return [ir.Return(None, s.span)]
        v = self.check(s.value)
        if isinstance(rt, VoidType):
            self.bail("E063", "this function returns nothing (`-> None`)", s.value.span)
        return [ir.Return(self._coerce(v, rt, s.value.span, "the return value"), s.span)]

    def s_Break(self, s, path, i):
        if self.loop_depth == 0:
            self.bail("E064", "`break` outside a loop", s.span)
        return [ir.Break(s.span)]

    def s_Continue(self, s, path, i):
        if self.loop_depth == 0:
            self.bail("E064", "`continue` outside a loop", s.span)
        return [ir.Continue(s.span)]

    def cond(self, e: ast.Expr, what: str) -> ir.Expr:
        c = self.check(e)
        if c.type != BOOL:
            hint = "use `any(...)` or `all(...)` on a bool vector" if isinstance(c.type, Vector) else \
                "compare explicitly, e.g. `x != 0.0`" if c.type.is_numeric else None
            self.bail("E046", f"the condition of `{what}` must be a bool, found `{c.type}`", e.span, hint)
        return c

    def s_If(self, s: ast.If, path, i):
        c = self.cond(s.test, "if")
        then = self.block(s.body, (*path, (i, "then")))
        orelse = self.block(s.orelse, (*path, (i, "else")))
        cv = F.value_of(c)
        if cv is not None:  # options and constants: keep only the branch this variant takes
            return then if bool(cv) else orelse
        return [ir.If(c, then, orelse, s.span)]

    def s_While(self, s: ast.While, path, i):
        if s.orelse:
            self.err("E002", "`while ... else` is not supported", s.orelse[0].span)
        c = self.cond(s.test, "while")
        self.loop_depth += 1
        try:
            body = self.block(s.body, (*path, (i, "body")))
        finally:
            self.loop_depth -= 1
        cv = F.value_of(c)
        if cv is not None and not bool(cv):
            return []
        return [ir.While(c, body, s.span)]

    def s_For(self, s: ast.For, path, i):
        if s.orelse:
            self.err("E002", "`for ... else` is not supported", s.orelse[0].span)
        it = s.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and it.func.id == "range"):
            self.bail("E065", "only `for i in range(...)` loops are supported", it.span,
                      "loop over an index: `for i in range(n):`")
        if not isinstance(s.target, ast.Name):
            self.bail("E065", "the loop variable must be a single name", s.target.span)
        if not 1 <= len(it.args) <= 3 or it.keywords:
            self.bail("E065", "`range` takes 1 to 3 int arguments", it.span)
        args = []
        for a in it.args:
            v = self.check(a)
            if v.type != INT:
                self.bail("E065", f"`range` takes int arguments, found `{v.type}`", a.span,
                          "convert with `int(...)`" if v.type == FLOAT else None)
            args.append(v)
        if len(args) == 1:
            start, stop, step = ir.Literal(0, INT, it.span), args[0], 1
        else:
            start, stop = args[0], args[1]
            step = 1
            if len(args) == 3:
                sv = F.value_of(args[2])
                if sv is None or int(sv) == 0:
                    self.bail("E065", "the step of `range` must be a nonzero constant", it.args[2].span)
                step = int(sv)
        name = s.target.id
        if name in self.vars and not self.vars[name].is_loop_var:
            self.bail("E059", f"`{name}` is both a loop variable and assigned elsewhere", s.target.span)
        outer = self.vars.get(name)
        if outer is not None and outer.is_loop_var:
            self.bail("E059", f"loop variable `{name}` is already used by an enclosing loop", s.target.span)
        var = Var(INT, self.fresh_local(name) if name in self.local_taken else name, is_loop_var=True,
                   readonly="loop")
        self.local_taken.add(var.name)
        self.vars[name] = var
        self.loop_depth += 1
        try:
            body = self.block(s.body, (*path, (i, "body")))
        finally:
            self.loop_depth -= 1
            del self.vars[name]
        sv, ev = F.value_of(start), F.value_of(stop)
        if sv is not None and ev is not None and (int(ev) - int(sv)) * step <= 0:
            return []  # an empty range
        return [ir.ForRange(var.name, start, stop, step, body, s.span)]

    # ---- assignment ----
    def s_Assign(self, s: ast.Assign, path, i):
        try:
            value = self.check(s.value)
        except Bail:
            for t in s.targets:
                for n in (t.elts if isinstance(t, ast.Tuple) else [t]):
                    if isinstance(n, ast.Name) and n.id in self.vars:
                        self.vars[n.id].poisoned = True
            raise
        out: list[ir.Stmt] = []
        for t in reversed(s.targets):
            out.extend(self.assign_to(t, value, s))
        return out

    def s_AnnAssign(self, s: ast.AnnAssign, path, i):
        if not isinstance(s.target, ast.Name):
            self.bail("E066", "only a plain name can be annotated", s.target.span)
        t = self.c.type_of(self.mod, s.annotation)
        if t is None:
            raise Bail
        var = self.vars[s.target.id]
        if var.type is not None and var.type != t:
            self.bail("E067", f"`{s.target.id}` is `{var.type}`, it can't be re-declared as `{t}`", s.annotation.span)
        if s.value is None:
            if var.type is None:
                var.type = t
                self.use_struct(t)
                d = var.declare
                if var.direct and d is not None and isinstance(d.type, VoidType):
                    d.type = t
                    return [d]  # `x: float` alone declares a zero
            return []
        try:
            value = self._coerce(self.check(s.value), t, s.value.span, f"the value of `{s.target.id}`")
        except Bail:
            var.poisoned = True
            raise
        if var.type is None:
            var.type = t
        return self.assign_to(s.target, value, s)

    def s_AugAssign(self, s: ast.AugAssign, path, i):
        target = self.check(s.target)
        value = self.check(s.value)
        if s.op not in BINOPS:
            self.bail("E048", f"`{s.op}=` is not supported", s.span)
        new = self.binary(s.op, target, value, s.span, s.span)
        return self.assign_to(s.target, new, s)

    def assign_to(self, t: ast.Expr, value: ir.Expr, s) -> list[ir.Stmt]:
        if isinstance(t, ast.Name):
            var = self.vars.get(t.id)
            if var is None:
                self.bail("E068", f"can't assign to `{t.id}`", t.span)
            assert var is not None
            if var.readonly == "loop":
                self.bail("E068", f"can't assign to loop variable `{t.id}`", t.span,
                          "use a `while` loop to change the index yourself")
            if var.readonly is not None:
                self.bail("E068", f"`{t.id}` is read-only", t.span, "copy it into a new variable first")
            if var.type is None:
                if isinstance(value.type, (TextureType, VoidType)):
                    self.bail("E068", f"`{t.id}` can't hold a `{value.type}`", t.span)
                if isinstance(value.type, StructType) and value.type.kind is StructKind.UNIFORMS:
                    self.bail("E068", "a uniform block can't be copied into a variable", t.span,
                              "read its fields directly")
                var.type = value.type
                self.use_struct(value.type)
            if value.type != var.type:  # (else there is nothing to coerce)
                value_span = s.value.span if getattr(s, "value", None) is not None else t.span
                if not (is_int_literal(value) and self._adapt_literal(value, var.type)):
                    self.bail("E067", f"`{t.id}` is a `{var.type}`; it can't be assigned a `{value.type}`",
                              value_span, "a variable keeps the type of its first assignment: use a new name")
                value = self._coerce(value, var.type, value_span, f"`{t.id}`")
            d = var.declare
            if var.direct and d is not None and isinstance(d.type, VoidType) and self._is_plain_assign(s, t.id):
                d.type, d.value, d.span = var.type, value, s.span
                return [d]
            return [ir.Assign(ir.Local(var.name, var.type, t.span), value, s.span)]
        target = self.lvalue(t)
        value = self._coerce(value, target.type, t.span, "the assigned value")
        return [ir.Assign(target, value, s.span)]

    def lvalue(self, t: ast.Expr) -> ir.Expr:
        if isinstance(t, ast.Name):
            var = self.vars.get(t.id)
            if var is None or var.type is None:
                if var is None and self.c.lookup(self.mod, t.id) is not None:
                    self.bail("E068", f"`{t.id}` is a module-level name and can't be assigned", t.span)
                self.bail("E057", f"`{t.id}` is used before it is assigned", t.span)
            assert var is not None
            if var.readonly == "stage":
                self.bail("E068", f"the stage input `{t.id}` is read-only", t.span,
                          f"copy it first: `w = {t.id}`")
            if var.readonly == "binding":
                self.bail("E068", f"uniforms are read-only: `{t.id}` can't be assigned", t.span,
                          "copy the value into a local first")
            if var.readonly is not None:
                self.bail("E068", f"`{t.id}` is read-only", t.span)
            return ir.Local(var.name, var.type, t.span)  # type: ignore[arg-type]
        if isinstance(t, ast.Attribute):
            base = self.lvalue(t.value)
            if isinstance(base.type, (Vector, Scalar)):
                comps = self.swizzle_components(base.type, t.attr, t.attr_span)
                if len(set(comps)) != len(comps):
                    self.bail("E069", f"swizzle `.{t.attr}` repeats a component and can't be assigned", t.attr_span)
            return self.member(base, t.attr, t.span, t.attr_span)
        if isinstance(t, ast.Subscript):
            base = self.lvalue(t.value)
            return self.index(base, self.check(t.index), t)
        if isinstance(t, ast.Tuple):
            self.bail("E002", "tuple assignment is not supported", t.span, "assign each value on its own line")
        self.bail("E068", "can't assign to this expression", t.span)
        raise AssertionError
