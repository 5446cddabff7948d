"""Checking functions: each helper once per *specialisation*, entry points, unreached helpers.

A helper is checked once per *specialisation*: the textures and uniform blocks bound to its
parameters (`Spec`), so no IR function takes a texture or a uniform block.
"""

from __future__ import annotations

from shaderkit.check.context import CheckContext, CheckedEntry, Spec
from shaderkit.check.exprs import kind_of
from shaderkit.check.flow import drop_dead, terminates
from shaderkit.check.scope import Var
from shaderkit.check.statements import FunctionChecker
from shaderkit.check.symbols import FuncSym
from shaderkit.diagnostics import Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import TEXTURE, Kind, Scalar, StructKind, StructType, TextureType, Vector, VoidType
from shaderkit.ir.walk import resources


def _finish_body(fc: FunctionChecker, body: list[ir.Stmt], name: str, span: Span, errors_before: int) -> list[ir.Stmt]:
    body = drop_dead(body)
    # a dropped, broken statement may have been the return
    clean = len(fc.c.sink.items) == errors_before and not fc.had_errors
    if clean and not isinstance(fc.return_type, VoidType) and not terminates(body):
        fc.err("E070", f"`{name}` can reach its end without returning a `{fc.return_type}`", span,
               "add a `return` at the end")
    return body


def specialise(c: CheckContext, sym: FuncSym, bindings: dict[str, ir.Expr], span: Span) -> Spec | None:
    key = (sym.module.real_path, sym.decl.name, tuple(sorted(
        (k, v.name if isinstance(v, ir.TextureRef) else v.block) for k, v in bindings.items())))  # type: ignore
    spec = c.specs.get(key)
    if spec is not None:
        if spec.in_progress:
            c.error("E071", f"`{sym.decl.name}` calls itself (recursion is not supported on GPUs)", span,
                    "rewrite it as a loop")
            return None
        return spec
    tex = [v.name for v in bindings.values() if isinstance(v, ir.TextureRef)]
    name = sym.ir_name if not tex else c.namer.take(sym.ir_name + "_" + "_".join(tex))
    spec = Spec(sym, bindings, name)
    c.specs[key] = spec
    spec.in_progress = True
    try:
        _check_helper(c, spec)
    finally:
        spec.in_progress = False
    c.spec_order.append(spec)
    return spec


def _check_helper(c: CheckContext, spec: Spec) -> None:
    sym = spec.sym
    fc = FunctionChecker(c, spec, sym, None)
    params: list[ir.Param] = []
    for pname, ptype, _, pspan in sym.params:
        if pname in spec.bindings:
            fc.vars[pname] = Var(ptype, pname, readonly="binding")
            continue
        if isinstance(ptype, TextureType) or (isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS):
            # checked without a binding (a helper nobody calls): bind a stand-in
            placeholder = ir.TextureRef(pname, TEXTURE, pspan) if isinstance(ptype, TextureType) else \
                ir.UniformRef(ptype.name, ptype, pspan)
            spec.bindings[pname] = placeholder
            fc.vars[pname] = Var(ptype, pname, readonly="binding")
            continue
        local = fc.fresh_local(pname)
        fc.vars[pname] = Var(ptype, local)
        fc.use_struct(ptype)
        params.append(ir.Param(local, ptype, pspan))
    fc.use_struct(sym.return_type)
    errors_before = len(c.sink.items)
    body = fc.body(sym.decl.body)
    body = _finish_body(fc, body, sym.decl.name, sym.decl.name_span, errors_before)
    _use_from_ir(spec, body, fc)
    if isinstance(sym.return_type, VoidType):
        c.error("E063", f"helper `{sym.decl.name}` returns nothing: helpers have no side effects, so it would do "
                "nothing", sym.decl.name_span, "return a value")
    spec.function = ir.Function(spec.name, params, sym.return_type, body, sym.decl.span, sym.decl.name)


def _use_from_ir(spec: Spec, body: list[ir.Stmt], fc: FunctionChecker) -> None:
    """What the finished body reads. Taken from the IR, after dead branches of options are
    gone, so a texture only a pruned branch sampled is not bound or reflected; only the
    statements whose checking built a texture, uniform-block or call node are walked (folding
    and pruning only ever drop nodes, so the others read nothing)."""
    blocks, textures, called = resources([s for s in body if id(s) in fc.reading])
    spec.uniforms = blocks
    spec.textures = textures
    spec.calls = [c for c in spec.calls if c.name in called]


def _reach(spec: Spec, seen: list[Spec]) -> None:
    if spec in seen:
        return
    for callee in spec.calls:
        _reach(callee, seen)
    seen.append(spec)


def check_entry(c: CheckContext, sym: FuncSym) -> CheckedEntry | None:
    stage = sym.stage
    assert stage is not None
    spec = Spec(sym, {}, sym.ir_name)
    fc = FunctionChecker(c, spec, sym, stage)
    stage_input: ir.StageInput | None = None
    want_input = {ir.Stage.VERTEX: StructKind.ATTRIBUTES, ir.Stage.FRAGMENT: StructKind.VARYINGS,
                  ir.Stage.COMPUTE: StructKind.ATTRIBUTES}[stage]
    ok = True
    for pname, ptype, default, pspan in sym.params:
        if default is not None:
            c.error("E072", "entry-point parameters have no defaults", pspan)
        if isinstance(ptype, StructType) and ptype.kind is StructKind.UNIFORMS:
            ref = ir.UniformRef(ptype.name, ptype, pspan)
            spec.bindings[pname] = ref
            fc.vars[pname] = Var(ptype, pname, readonly="binding")
            if ptype.name not in spec.uniforms:
                spec.uniforms.append(ptype.name)
            continue
        if isinstance(ptype, StructType) and ptype.kind is want_input and stage_input is None:
            if stage is ir.Stage.COMPUTE and any(f.builtin is None for f in ptype.fields):
                c.error("E072", "compute inputs are builtins only (`builtin.global_invocation_id` ...)", pspan)
                ok = False
            if stage is ir.Stage.VERTEX and any(f.builtin is not None for f in ptype.fields):
                c.error("E072", "vertex Attributes can't hold builtins", pspan)
                ok = False
            stage_input = ir.StageInput(pname, ptype, pspan)
            fc.vars[pname] = Var(ptype, pname, readonly="stage")
            fc.local_taken.add(pname)
            continue
        what = {StructKind.ATTRIBUTES: "an Attributes struct", StructKind.VARYINGS: "a Varyings struct"}[want_input]
        c.error("E072", f"a @{stage.value} entry point takes {what} and Uniforms blocks; `{pname}` is `{ptype}`",
                pspan)
        ok = False
    rt = sym.return_type
    if stage is ir.Stage.VERTEX:
        if not (isinstance(rt, StructType) and rt.kind is StructKind.VARYINGS
                and any(f.builtin == "position" for f in rt.fields)):
            c.error("E073", "a @vertex entry point returns a Varyings struct with a `builtin.position` field",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    elif stage is ir.Stage.FRAGMENT:
        if rt != Vector(Kind.FLOAT, 4):
            c.error("E073", f"a @fragment entry point returns `vec4`, not `{rt}`",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    else:
        if not isinstance(rt, (Scalar, Vector)) or kind_of(rt) is Kind.BOOL:
            c.error("E073", f"a @compute entry point returns a number or a numeric vector, not `{rt}`",
                    sym.decl.returns.span if sym.decl.returns else sym.decl.name_span)
            ok = False
    if not ok:
        return None
    errors_before = len(c.sink.items)
    body = fc.body(sym.decl.body)
    body = _finish_body(fc, body, sym.decl.name, sym.decl.name_span, errors_before)
    _use_from_ir(spec, body, fc)
    reached: list[Spec] = []
    for callee in spec.calls:
        _reach(callee, reached)
    uniforms = list(spec.uniforms)
    textures = list(spec.textures)
    struct_types = list(spec.struct_types)
    for r in reached:
        r.reached = True
        uniforms += [u for u in r.uniforms if u not in uniforms]
        textures += [t for t in r.textures if t not in textures]
        if r.fragment_only_span is not None and stage is not ir.Stage.FRAGMENT:
            c.error("E056", f"`{r.fragment_only_name}` is only available in fragment code, but "
                    f"`{r.sym.decl.name}` is called from @{stage.value} `{sym.decl.name}`", r.fragment_only_span)
    entry = ir.EntryPoint(
        name=sym.decl.name,
        stage=stage,
        input=stage_input,
        return_type=rt,
        body=body,
        uniforms=uniforms,
        textures=textures,
        functions=[r.name for r in reached],
        workgroup_size=sym.workgroup_size,
        span=sym.decl.span,
    )
    return CheckedEntry(entry, struct_types)


def check_unreached_helpers(c: CheckContext, helpers: list[FuncSym]) -> None:
    """The effect's own helpers (`helpers`, in declaration order) that no entry point calls are
    still checked, so their errors show."""
    for sym in helpers:
        has_resources = any(isinstance(t, TextureType) or (isinstance(t, StructType) and t.kind is
                                                           StructKind.UNIFORMS) for _, t, _, _ in sym.params)
        if has_resources and any(s.sym is sym for s in c.spec_order):
            continue
        specialise(c, sym, {}, sym.decl.name_span)


__all__ = ["check_entry", "check_unreached_helpers", "specialise"]
