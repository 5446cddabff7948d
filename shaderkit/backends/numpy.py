"""The NumPy reference backend: one readable, vectorised Python module per `Program`.

Every helper and entry point becomes a Python function with the user's names, computing
over all invocations at once (see `shaderkit.runtime.npshader` for the value layout).
Divergent control flow runs the way SIMT hardware runs it: both sides of a data-dependent
`if` execute under lane masks and assignments merge into the active lanes; loops iterate
while any lane is active, with per-lane break/continue masks; a `return` records the value
of the returning lanes and deactivates them; `discard` deactivates lanes and marks them.
Code whose control flow is lane-uniform (conditions on literals and uniforms only) is
emitted as plain Python `if`/`for`/`while` with no masks, which is the common, fast case.

The spelling of types, operators and built-ins comes from `targets/numpy.toml`.
"""

from __future__ import annotations

import keyword
import pprint
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

import numpy as np

from shaderkit.backends.common import Emitted, ExprWriters, Writer, parenthesise
from shaderkit.backends.namer import NamePolicy, Namer, suffix_underscores
from shaderkit.backends.text_safety import docstring_text
from shaderkit.diagnostics import Diagnostic, ShaderkitError, Span
from shaderkit.ir import nodes as ir
from shaderkit.ir.passes import LoopTables, Table, optimise
from shaderkit.ir.passes.uniformity import Uniformity, converge
from shaderkit.ir.types import (
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    Type,
    Vector,
    VoidType,
    array_shape,
    component_kind,
)
from shaderkit.ir.walk import body_expressions, expressions, statement_expressions, statements
from shaderkit.passes import tree_pass
from shaderkit.targets import load_table

__all__ = ["emit_numpy"]

# Python precedence levels (`common.parenthesise`: higher binds tighter): comparisons, |, ^, &, shifts, + -, * / // % @,
# unary - ~, **, and atoms (names, calls, subscripts).
_P_CMP, _P_OR, _P_XOR, _P_AND, _P_SHIFT = 6, 7, 8, 9, 10
_P_ADD, _P_MUL, _P_UNARY, _P_POW, _P_ATOM = 11, 12, 13, 14, 16

_MODULE_NAMES = {"np", "sk", "NamedTuple", "ENTRY_POINTS", "UNIFORM_BLOCKS", "TEXTURES", "STRUCTS"}
# names the generated entry wrappers use for themselves
_WRAPPER_NAMES = {"_grid", "_n", "uniform_fields", "_lanes", "_input", "_out", "_color", "_discarded"}
_RGBA = "rgba"
_MAX_DEPTH = 64  # deepest expression written inline (see `_FunctionWriter.expr`)


def emit_numpy(program: ir.Program, hoist: bool = True) -> Emitted:
    """The NumPy module for `program`: importable on its own (it imports numpy and
    `shaderkit.runtime.npshader`), with one function per helper and per entry point, a
    `<entry>_body` function holding each entry's code, and an `ENTRY_POINTS` table.
    `hoist`: inline small helpers called in loops and move loop invariants out of loops
    (the IR passes `shaderkit.ir.passes.optimise`; the values are bit for bit the same either way)."""
    with tree_pass():  # the writer walks expressions recursively, as the compiler does
        if not hoist:
            return _ModuleWriter(program, LoopTables()).emit()
        hoisted = optimise(program)
        return _ModuleWriter(hoisted.program, hoisted.tables).emit()


# ---------------------------------------------------------------------------------------------
# Small type helpers


def _user_name(want: str) -> str:
    """A user identifier as a Python name that can't collide with the backend's own: those all
    start with `_`, so a user name starting with `_` gets a `u` in front."""
    name = want if want.isidentifier() else "".join(c if c.isalnum() else "_" for c in want)
    return "u" + name if name.startswith("_") else name


@cache
def _names() -> NamePolicy:
    """Python names: no keyword (`[reserved]` in targets/numpy.toml), user names kept apart
    from the backend's own (`_user_name`), `_` appended until free."""
    return NamePolicy(frozenset(load_table("numpy")["reserved"]["keywords"]), _user_name, suffix_underscores)


def _rank(t: Type) -> int:
    return len(array_shape(t)) if isinstance(t, (Scalar, Vector, Matrix)) else 0


def _wrap_int(v: int, kind: Kind) -> int:
    v = int(v)
    if kind is Kind.UINT:
        return v % (1 << 32)
    return (v + (1 << 31)) % (1 << 32) - (1 << 31)


def _float_text(v: float) -> str:
    f = np.float32(v)
    if np.isnan(f):
        return "np.nan"
    if np.isinf(f):
        return "np.inf" if f > 0 else "-np.inf"
    s = str(f)  # shortest text that reads back as this float32
    return s if any(c in s for c in ".en") else s + ".0"


# Component-wise built-ins where a splat constant vector argument (`vec3(2.2)`) can be the
# scalar it splats: broadcasting against another, vector-valued argument gives the same
# values and the same shape, and NumPy's loops run several times faster on a scalar operand.
_SPLAT_AS_SCALAR_BUILTINS = frozenset({"pow", "min", "max", "clamp", "mix", "step", "smoothstep", "mod", "atan2"})
_SPLAT_AS_SCALAR_OPS = frozenset({"ADD", "SUB", "MUL", "DIV"})


def _splat_scalar(e: Any) -> ir.Literal | None:
    """`vec3(2.2)` (a constant vector with every component equal) as the scalar literal 2.2."""
    if not isinstance(e, ir.Construct) or not isinstance(e.type, Vector) or not e.args:
        return None
    if not all(isinstance(a, ir.Literal) and isinstance(a.type, Scalar) for a in e.args):
        return None
    first = e.args[0]
    if len(e.args) not in (1, e.type.size) or first.type.kind is not e.type.kind:
        return None
    if any(a.value != first.value or type(a.value) is not type(first.value) for a in e.args):
        return None
    if isinstance(first.value, float) and (first.value != first.value):  # NaN: keep the vector
        return None
    return ir.Literal(first.value, first.type, first.span)


def _scalarise_splats(args: tuple[Any, ...], result: Type) -> tuple[Any, ...]:
    """`args` with splat constant vectors made scalars, where another argument (not itself a
    splat constant) is a vector of the result's type and so carries the shape."""
    if not isinstance(result, Vector):
        return args
    splats = [_splat_scalar(a) for a in args]
    if not any(splats) or not any(s is None and a.type == result for s, a in zip(splats, args, strict=True)):
        return args
    return tuple(a if s is None else s for s, a in zip(splats, args, strict=True))


def _scalar_pair(e: Any) -> bool:
    """`vec2(x, y)` of two scalars."""
    return (
        isinstance(e, ir.Construct)
        and isinstance(e.type, Vector)
        and len(e.args) == 2
        and all(isinstance(a.type, Scalar) for a in e.args)
    )


def _program_structs(p: ir.Program) -> list[StructType]:
    """Every struct type the program's code can hold: listed ones first, then any reached
    through uniform blocks, signatures and fields."""
    out: dict[str, StructType] = {}

    def add(t: Type | None) -> None:
        if isinstance(t, StructType) and t.name not in out:
            out[t.name] = t
            for f in t.fields:
                add(f.type)

    for st in p.structs:
        add(st)
    for b in p.uniforms:
        add(b.type)
    for f in p.functions:
        add(f.return_type)
        for prm in f.params:
            add(prm.type)
    for e in p.entry_points:
        add(e.input.type if e.input is not None else None)
        add(e.return_type)
    return list(out.values())


def _has_return(stmts: list[ir.Stmt]) -> bool:
    return any(isinstance(s, (ir.Return, ir.Discard)) for s in statements(stmts))


def _loop_exits(stmts: list[ir.Stmt]) -> set[str]:
    """'break'/'continue' that target the loop whose body is `stmts` (not nested loops')."""
    out: set[str] = set()
    for s in stmts:
        if isinstance(s, ir.Break):
            out.add("break")
        elif isinstance(s, ir.Continue):
            out.add("continue")
        elif isinstance(s, ir.If):
            out |= _loop_exits(s.then) | _loop_exits(s.orelse)
    return out


# ---------------------------------------------------------------------------------------------
# Emission state


@dataclass(frozen=True)
class _Loop:
    id: int
    masked: bool
    var: str | None = None  # the loop's lane mask (masked loops)
    cont: str | None = None  # lanes that hit `continue` this iteration


@dataclass(frozen=True)
class _Ctx:
    """Where a statement runs. `mask` names the running lanes (None: every lane the function
    was entered with). `merge`: the mask is narrower than that (some lanes are elsewhere or
    have left), so values must merge with `_ret` and, unless `full`, assignments merge too.
    `full`: every live lane of the function (not yet returned / discarded) is here."""

    mask: str | None
    merge: bool
    loop: _Loop | None
    loop_uniform: bool  # every lane that began this loop iteration is here
    full: bool
    dead: bool = False  # no lane runs the rest of this block
    py_exit: bool = False  # and Python control has left it too (return / break / continue)
    # in a masked loop whose body takes no derivatives: what a value holds in the lanes
    # outside `mask` is never seen (every write merges under the mask and no neighbour reads
    # it), so texture reads may skip those lanes (`sample_lod(..., mask=)`)
    sparse: bool = False


class _Emit(Exception):
    """An IR construct the NumPy backend cannot express (a bug in an earlier stage)."""


@dataclass
class _FnInfo:
    pyname: str
    takes_mask: bool
    resources: list[str]  # resource keyword names, in signature order
    derivatives: bool


# ---------------------------------------------------------------------------------------------
# Module writer


class _ModuleWriter:
    def __init__(self, program: ir.Program, loops: LoopTables) -> None:
        self.p = program
        self.loops = loops  # which `for` loops fill or read a table of hoisted values
        self.t = load_table("numpy")
        self.w = Writer()
        self.names = Namer(_names(), _MODULE_NAMES)
        self.struct_py: dict[str, str] = {}
        self.field_py: dict[str, dict[str, str]] = {}
        self.structs: dict[str, StructType] = {}
        self.fn_info: dict[str, _FnInfo] = {}
        self.uniform_py: dict[str, str] = {}  # block name -> instance variable
        self.texture_py: dict[str, str] = {}
        self.dtype = self.t["dtypes"]

    # names ------------------------------------------------------------------------------
    def module_name(self, want: str) -> str:
        return self.names.claim(want)

    # entry --------------------------------------------------------------------------------
    def emit(self) -> Emitted:
        p = self.p
        # Entry points keep their names (the module's API), then helpers, structs, resources.
        entry_py = {e.name: self.module_name(e.name) for e in p.entry_points}
        entry_py_body = {e.name: self.module_name(e.name + "_body") for e in p.entry_points}
        for f in p.functions:
            self.fn_info[f.name] = _FnInfo(self.module_name(f.name), False, [], False)
        for st in _program_structs(p):
            self.structs[st.name] = st
        for name, st in self.structs.items():
            self.struct_py[name] = self.module_name(name)
            fmap: dict[str, str] = {}
            for f in st.fields:
                # NamedTuple fields can't start with `_`
                fname = "f" + f.name if f.name.startswith("_") or keyword.iskeyword(f.name) else f.name
                while fname in fmap.values():
                    fname += "_"
                fmap[f.name] = fname
            self.field_py[name] = fmap
        for b in p.uniforms:
            self.uniform_py[b.name] = self.module_name(b.instance)
        for t in p.textures:
            self.texture_py[t.name] = self.module_name(t.name)

        self.header()
        self.emit_structs()
        self.emit_uniform_blocks()
        if p.functions:
            self.section("Helpers")
        for f in p.functions:
            self.emit_helper(f)
        meta: dict[str, Any] = {}
        for e in p.entry_points:
            self.section(f"Entry point `{e.name}` ({e.stage.value})")
            wrapper, body = entry_py[e.name], entry_py_body[e.name]
            discards = self.emit_entry_body(e, body)
            meta[e.name] = self.emit_entry_wrapper(e, wrapper, body, discards)
        self.w.line()
        self.w.line()
        self.w.line("# Interface of each entry point: what `shaderkit.runtime.numpy_runner` checks inputs against.")
        text = "ENTRY_POINTS = " + pprint.pformat(meta, indent=1, width=100, sort_dicts=False)
        for ln in text.splitlines():
            self.w.line(ln)
        return self.w.finish()

    def section(self, title: str) -> None:
        """A banner comment; the function after it brings its own two blank lines."""
        self.w.line()
        self.w.line()
        self.w.line("# " + "-" * 93)
        self.w.line(f"# {title}")

    def header(self) -> None:
        p = self.p
        opts = ", ".join(f"{k}={v!r}" for k, v in sorted(p.options.items())) or "none"
        effect, path = docstring_text(p.effect), docstring_text(p.path)  # outside text: kept inert
        doc = f'''"""NumPy reference module for effect `{effect}` ({path}); options: {opts}.

Generated by shaderkit's NumPy backend: each DSL function is a Python function with the same
name; each entry point `e` has its code in `e_body(...)` and a wrapper `e(**inputs)` that takes
keyword arrays and returns a dict of outputs (see ENTRY_POINTS).

Values carry a leading invocation axis: scalars are `(N,)`, vecN `(N, n)`, matN `(N, n, n)`
with `m[:, i]` being column i (so an element is `m[k, col, row]`, the transpose of NumPy's
row-major reading; `sk.matmul` implements the language's column-major `@`). Values that are
the same in every lane (literals, uniforms) keep a lead of `()` or `(1,)` and broadcast.
dtypes are exactly float32 / int32 / uint32 / bool; int arithmetic wraps at 32 bits.

Data-dependent control flow runs under lane masks (`_then1`, `_loop2` ...): both sides of
an `if` run for the lanes that take them, assignments merge with `sk.merge(mask, new, old)`,
loops run while any lane is active, and `return` stores into `_ret` for the returning lanes.
"""'''
        for ln in doc.splitlines():
            self.w.line(ln)
        self.w.line()
        for ln in self.t["module"]["header"]:
            self.w.line(ln)

    def emit_structs(self) -> None:
        for name, s in self.structs.items():
            cls = self.struct_py[name]
            self.w.line()
            self.w.line()
            self.w.line(f"class {cls}(NamedTuple):")
            self.w.indent()
            what = {
                StructKind.STRUCT: "Struct",
                StructKind.UNIFORMS: "Uniform block",
                StructKind.ATTRIBUTES: "Vertex inputs (Attributes)",
                StructKind.VARYINGS: "Varyings",
            }[s.kind]
            self.w.line(f'"""{what} `{name}`: one array per field, lanes first; update with `._replace`."""')
            for f in s.fields:
                note = f"  # {f.type}" + (f", builtin.{f.builtin}" if f.builtin else "")
                self.w.line(f"{self.field_py[name][f.name]}: np.ndarray{note}")
            self.w.dedent()

    def emit_uniform_blocks(self) -> None:
        if not self.p.uniforms:
            return
        blocks: dict[str, Any] = {}
        for b in self.p.uniforms:
            fields: dict[str, Any] = {}
            for f in b.fields:
                fields[f.name] = {
                    "type": str(f.type),
                    "kind": component_kind(f.type),
                    "shape": array_shape(f.type),
                    "default": f.default,
                }
            blocks[b.name] = {"block": b.name, "instance": self.uniform_py[b.name], "fields": fields}
        self.w.line()
        self.w.line()
        self.w.line("# Uniform blocks: field types and declared defaults (matrices column by column).")
        text = "UNIFORM_BLOCKS = " + pprint.pformat(blocks, indent=1, width=100, sort_dicts=False)
        for ln in text.splitlines():
            self.w.line(ln)

    # resources used by code -------------------------------------------------------------------
    def resources_of(self, body: list[ir.Stmt]) -> tuple[list[str], bool]:
        """The resource keywords (uniform instances, then textures) a body reads, including
        through its callees, and whether it takes derivatives."""
        names: set[str] = set()
        deriv = False
        derivs = set(self.t["texture"]["derivative_builtins"])
        for e in body_expressions(body):
            if isinstance(e, ir.UniformRef):
                names.add(self.uniform_py[e.block])
            elif isinstance(e, ir.TextureRef):
                names.add(self.texture_py[e.name])
            elif isinstance(e, ir.Call) and e.function in self.fn_info:
                names.update(self.fn_info[e.function].resources)
                deriv |= self.fn_info[e.function].derivatives
            elif isinstance(e, ir.BuiltinCall) and e.name in derivs:
                deriv = True
        textures = set(self.texture_py.values())
        return sorted(names, key=lambda n: (n in textures, n)), deriv

    # functions --------------------------------------------------------------------------------
    def _run_function(self, fw_args: dict[str, Any]) -> _FunctionWriter:
        def walk(nonuniform: set[str]) -> tuple[_FunctionWriter, set[str]]:
            fw = _FunctionWriter(self, nonuniform=nonuniform, **fw_args)
            fw.run()
            return fw, fw.found_nonuniform

        return converge(walk)  # the uniformity analysis (shaderkit.ir.passes.uniformity)

    def emit_helper(self, f: ir.Function) -> None:
        info = self.fn_info[f.name]
        info.resources, info.derivatives = self.resources_of(f.body)
        fw = self._run_function(
            dict(
                name=info.pyname,
                params=[(p.name, p.type) for p in f.params],
                return_type=f.return_type,
                body=f.body,
                span=f.span,
                entry=None,
                resources=info.resources,
                doc=self._signature_doc(f.source_name or f.name, f.params, f.return_type, f.span),
            )
        )
        info.takes_mask = fw.takes_mask
        self.w.line()
        self.w.line()
        fw.flush(self.w)

    def _signature_doc(self, name: str, params: list[ir.Param], ret: Type, span: Span) -> str:
        args = ", ".join(f"{p.name}: {p.type}" for p in params)
        where = f"  [{docstring_text(span.file)}:{span.line}]" if span.line else ""
        return f"{name}({args}) -> {ret}{where}"

    def emit_entry_body(self, e: ir.EntryPoint, body_name: str) -> bool:
        resources, _ = self.resources_of(e.body)
        params = [(e.input.name, e.input.type)] if e.input is not None else []
        args = f"{e.input.name}: {e.input.type}" if e.input is not None else ""
        where = f"  [{docstring_text(e.span.file)}:{e.span.line}]" if e.span.line else ""
        fw = self._run_function(
            dict(
                name=body_name,
                params=params,
                return_type=e.return_type,
                body=e.body,
                span=e.span,
                entry=e,
                resources=resources,
                doc=f"{e.stage.value} entry {e.name}({args}) -> {e.return_type}{where}",
            )
        )
        self.w.line()
        self.w.line()
        fw.flush(self.w)
        self._entry_resources = resources
        return fw.discard_entry  # a `discard` anywhere, reachable or not (as runtime.inputs reads it)

    def emit_entry_wrapper(self, e: ir.EntryPoint, wrapper: str, body: str, discards: bool) -> dict[str, Any]:
        w = self.w
        resources = self._entry_resources
        st = e.input.type if e.input is not None else None
        fields = list(st.fields) if isinstance(st, StructType) else []
        inputs: dict[str, Any] = {}
        kw: list[str] = []
        for f in fields:
            spec = {"type": str(f.type), "kind": component_kind(f.type), "shape": array_shape(f.type)}
            if f.builtin:
                spec["builtin"] = f.builtin
            if e.stage is ir.Stage.COMPUTE or (
                e.stage is ir.Stage.VERTEX and f.builtin in ("vertex_index", "instance_index")
            ):
                spec["required"] = False
                spec["computed"] = True
            elif e.stage is ir.Stage.FRAGMENT and f.builtin == "position":
                spec["required"] = False
                kw.append(f.name)
            else:
                spec["required"] = True
                kw.append(f.name)
            inputs[f.name] = spec
        # The entry's declared resources plus whatever its code (and helpers) actually reads.
        uniforms = {
            self.uniform_py[b.name]: b.name
            for b in self.p.uniforms
            if b.name in e.uniforms or self.uniform_py[b.name] in resources
        }
        textures = {
            self.texture_py[t.name]: {"texture": t.name, "filter": t.filter, "wrap": t.wrap}
            for t in self.p.textures
            if t.name in e.textures or self.texture_py[t.name] in resources
        }
        # Stage-input keywords are the field names (the interface); the wrapper's own names
        # must not be shadowed by them, and a resource keyword that meets one gets a `_`.
        reserved = _MODULE_NAMES | _WRAPPER_NAMES | set(self.struct_py.values()) | {body}
        clash = sorted(set(kw) & reserved)
        if clash:
            raise ShaderkitError([
                Diagnostic(
                    "E080",
                    f"stage input `{clash[0]}` is a name the NumPy module reserves",
                    e.span,
                    "the NumPy entry takes stage inputs as keywords of that name: choose another field name",
                )
            ])  # fmt: skip
        res_kw: dict[str, str] = {}
        for r in list(uniforms) + list(textures):
            k = r
            while k in kw or k in reserved or k in res_kw.values():
                k += "_"
            res_kw[r] = k
        uniforms = {res_kw[r]: b for r, b in uniforms.items()}
        textures = {res_kw[r]: {**t, "variable": r} for r, t in textures.items()}
        res_var = {k: r for r, k in res_kw.items()}
        rt = e.return_type
        outputs: dict[str, Any] = {}
        if e.stage is ir.Stage.VERTEX and isinstance(rt, StructType):
            for f in rt.fields:
                outputs[f.name] = {"type": str(f.type), "kind": component_kind(f.type), "shape": array_shape(f.type)}
                if f.builtin:
                    outputs[f.name]["builtin"] = f.builtin
        elif e.stage is ir.Stage.FRAGMENT:
            outputs["color"] = {"type": str(rt), "kind": component_kind(rt), "shape": array_shape(rt)}
            if discards:
                outputs["discarded"] = {"type": "bool", "kind": "bool", "shape": ()}
        else:
            outputs["value"] = {"type": str(rt), "kind": component_kind(rt), "shape": array_shape(rt)}

        sig = ", ".join(
            [f"{k}=None" for k in kw]
            + [f"{k}=None" for k in uniforms]
            + [f"{k}=None" for k in textures]
            + ["_grid=None", "_n=None", "**uniform_fields"]
        )
        w.line()
        w.line()
        w.line(f"def {wrapper}(*, {sig}):", e.span)
        w.indent()
        doc_in = ", ".join(f"{k}: {inputs[k]['type']}" for k in kw) or "none"
        w.line(f'"""Run {e.stage.value} entry `{e.name}` on N invocations (see ENTRY_POINTS["{e.name}"]).')
        w.line()
        w.line(f"Stage inputs (N, ...) arrays: {doc_in}. Uniforms: dicts of fields or per-field keywords.")
        w.line(f"Returns {{{', '.join(repr(k) for k in outputs)}}} with a leading N axis.")
        if e.stage is ir.Stage.FRAGMENT:
            w.line("`_grid=(H, W)` makes lanes an H x W row-major grid (derivatives, `position`).")
        elif e.stage is ir.Stage.COMPUTE:
            w.line("`_grid=(X, Y, Z)` is the dispatch size in invocations.")
        w.line('"""')
        grid_for_ctx = "_grid" if e.stage is ir.Stage.FRAGMENT else "None"
        w.line(f"with sk.invocation({grid_for_ctx}):")
        w.indent()
        given = ", ".join(k for k in kw if not inputs[k].get("builtin")) or ""
        w.line(f"_lanes = sk.lane_count(_n, _grid{', ' + given if given else ''})")
        known = sorted({f.name for b in uniforms.values() for f in self.p.uniform_block(b).fields})
        w.line(f"sk.check_uniform_keywords({e.name!r}, uniform_fields, {tuple(known)!r})")
        args: list[str] = []
        if st is not None and isinstance(st, StructType):
            parts = []
            for f in fields:
                fp = self.field_py[st.name][f.name]
                spec = inputs[f.name]
                if e.stage is ir.Stage.COMPUTE:
                    val = f"sk.compute_builtin({f.builtin or f.name!r}, _grid, {tuple(e.workgroup_size)!r})"
                elif spec.get("computed"):
                    val = f"sk.vertex_builtin({f.builtin!r}, _lanes, {spec['kind']!r})"
                elif e.stage is ir.Stage.FRAGMENT and f.builtin == "position":
                    val = f"sk.frag_position({f.name}, _lanes, _grid)"
                else:
                    typ = f"{spec['type']!r}, {spec['kind']!r}, {spec['shape']!r}"
                    val = f"sk.as_input({f.name}, {f.name!r}, {typ}, _lanes)"
                parts.append(f"{fp}={val}")
            w.line(f"_input = {self.struct_py[st.name]}(")
            w.indent()
            for ptxt in parts:
                w.line(ptxt + ",")
            w.dedent()
            w.line(")")
            args.append("_input")
        for k, b in uniforms.items():
            cls = self.struct_py[self.p.uniform_block(b).type.name]
            w.line(f"{res_var[k]} = sk.uniform_block({cls}, {k}, UNIFORM_BLOCKS[{b!r}], uniform_fields)")
        for k, spec in textures.items():
            tex = f"{spec['texture']!r}, {spec['filter']!r}, {spec['wrap']!r}"
            w.line(f"{res_var[k]} = sk.bind_texture({k}, {tex})")
        call = f"{body}({', '.join(args + [f'{r}={r}' for r in resources])})"
        if e.stage is ir.Stage.FRAGMENT:
            if discards:
                w.line(f"_color, _discarded = {call}")
                w.line('return {"color": sk.lanes_out(_color, _lanes),')
                w.line('        "discarded": sk.lanes_out(_discarded, _lanes)}')
            else:
                w.line(f'return {{"color": sk.lanes_out({call}, _lanes)}}')
        elif e.stage is ir.Stage.VERTEX and isinstance(rt, StructType):
            w.line(f"_out = {call}")
            w.line("return {")
            w.indent()
            for f in rt.fields:
                w.line(f"{f.name!r}: sk.lanes_out(_out.{self.field_py[rt.name][f.name]}, _lanes),")
            w.dedent()
            w.line("}")
        else:
            w.line(f'return {{"value": sk.lanes_out({call}, _lanes)}}')
        w.dedent()
        w.dedent()
        meta: dict[str, Any] = {
            "stage": e.stage.value,
            "function": wrapper,
            "body": body,
            "input_struct": st.name if isinstance(st, StructType) else None,
            "inputs": inputs,
            "uniforms": uniforms,
            "textures": textures,
            "outputs": outputs,
            "discards": discards,
        }
        if e.stage is ir.Stage.COMPUTE:
            meta["workgroup_size"] = tuple(e.workgroup_size)
        return meta


# ---------------------------------------------------------------------------------------------
# Function writer


class _FunctionWriter:
    def __init__(
        self,
        mod: _ModuleWriter,
        *,
        name: str,
        params: list[tuple[str, Type]],
        return_type: Type,
        body: list[ir.Stmt],
        span: Span,
        entry: ir.EntryPoint | None,
        resources: list[str],
        doc: str,
        nonuniform: set[str],
    ) -> None:
        self.m = mod
        self.t = mod.t
        self.name = name
        self.params = params
        self.param_names = {p for p, _ in params}
        self.ret = return_type
        self.body = body
        self.span = span
        self.entry = entry
        self.resources = resources
        self.doc = doc
        self.nonuniform = nonuniform
        self.found_nonuniform: set[str] = set()
        self.lines: list[tuple[int, str, Span | None]] = []
        self.depth = 1
        self.cur_span: Span | None = span
        self.counter = 0
        self.exit_log: list[tuple[str, int | None]] = []
        self.ref_log: list[tuple[str, int, bool]] = []  # (python name, scope level, written)
        self.uses_mask_param = False
        self.need_done = False
        self.need_ret = False
        self.uniformity = Uniformity(nonuniform, self._masked)
        self.depth_stack: list[int] = []
        self.can_hoist = True  # False while writing a Python `while` header (evaluated per iteration)
        # names
        self.names = mod.names.child()
        self.scopes: list[dict[str, str]] = [{}]
        self.decl_py: dict[int, str] = {}
        self.hoisted: dict[str, Type] = {}  # pyname -> type, zero-initialised at the top
        # Table.name -> (list, loop var, names, scope level of the list)
        self.tables: dict[str, tuple[str, str, list[str], int]] = {}
        self.is_helper = entry is None
        self.discard_entry = (
            entry is not None
            and entry.stage is ir.Stage.FRAGMENT
            and any(isinstance(s, ir.Discard) for s in statements(body))
        )

    # ------------------------------------------------------------------ naming
    def fresh(self, base: str) -> str:
        """A backend temporary (`_i3`): user names never start with `_` (see `_user_name`)."""
        self.counter += 1
        return f"{base}{self.counter}"

    def lookup(self, name: str, write: bool = False) -> str:
        """The Python name of local `name`, logged (with its scope level) for loop compaction."""
        for level in range(len(self.scopes) - 1, -1, -1):
            py = self.scopes[level].get(name)
            if py is not None:
                self.ref_log.append((py, level, write))
                return py
        raise _Emit(f"{self.name}: unknown local {name!r}")

    def _new_local(self, want: str) -> str:
        return self.names.claim(want)

    def prepare_names(self) -> None:
        """Bind parameters; find locals that must live at function scope (declared twice with
        one type, or read where no declaration of them is in scope, e.g. after the block that
        declared them or before their declaration in a loop body): those are zero-initialised
        at the top and their declarations become assignments, so masked lanes keep values."""
        self.names = self.m.names.child()
        fn_scope: dict[str, str] = {}
        for pname, _ in self.params:
            fn_scope[pname] = self._new_local(pname)
        self.scopes = [fn_scope]
        declared: dict[str, Type] = {}
        hoist: set[str] = set()
        visible: list[set[str]] = [set(fn_scope)]

        def refs(e: Any) -> None:
            for x in expressions(e):
                if isinstance(x, ir.Local) and not any(x.name in v for v in visible):
                    hoist.add(x.name)

        def block(stmts: list[ir.Stmt], extra: set[str] | None = None) -> None:
            visible.append(set(extra or ()))
            for s in stmts:
                for e in statement_expressions(s):
                    refs(e)
                if isinstance(s, ir.Declare):
                    if declared.get(s.name) == s.type:
                        hoist.add(s.name)
                    declared.setdefault(s.name, s.type)
                    visible[-1].add(s.name)
                elif isinstance(s, ir.If):
                    block(s.then)
                    block(s.orelse)
                elif isinstance(s, ir.ForRange) and (t := self.m.loops.reads(s)) is not None:
                    block(s.body, {s.var} | set(t.names))
                elif isinstance(s, ir.ForRange):
                    block(s.body, {s.var})
                elif isinstance(s, ir.While):
                    block(s.body)
            visible.pop()

        block(self.body)
        self.hoist_names = {n for n in hoist if n in declared}
        self.declared_types = declared
        for n in sorted(self.hoist_names):
            py = self._new_local(n)
            fn_scope[n] = py
            self.hoisted[py] = declared[n]

    def bind_declare(self, s: ir.Declare) -> tuple[str, bool]:
        """Python name for a declaration and whether it is a function-scope (hoisted) local.
        A redeclaration with another type is a new variable and gets its own name."""
        if s.name in self.hoist_names and self.declared_types[s.name] == s.type:
            return self.scopes[0][s.name], True
        py = self.decl_py.get(id(s))
        if py is None:
            py = self.decl_py[id(s)] = self._new_local(s.name)
        self.scopes[-1][s.name] = py
        return py, False

    # ------------------------------------------------------------------ lines
    def emit(self, text: str) -> None:
        self.lines.append((self.depth, text, self.cur_span))

    def new_id(self) -> int:
        self.counter += 1
        return self.counter

    # ------------------------------------------------------------------ uniformity
    def uniform(self, e: Any) -> bool:
        """True if `e` has the same value in every lane (and so a lead of () or (1,))."""
        return self.uniformity.uniform(e)

    def _masked(self, function: str) -> bool | None:
        """Whether helper `function` takes a lane mask (None: not a helper written yet)."""
        info = self.m.fn_info.get(function)
        return None if info is None else info.takes_mask

    def mark_nonuniform(self, name: str) -> None:
        """Local `name` (IR name) may differ between lanes."""
        self.found_nonuniform.add(name)

    # ------------------------------------------------------------------ driver
    def run(self) -> None:
        self.prepare_names()
        base_mask = "_mask" if self.is_helper else None
        ctx = _Ctx(mask=base_mask, merge=False, loop=None, loop_uniform=True, full=True)
        self.found_nonuniform |= self.nonuniform
        self.found_nonuniform |= {p for p, _ in self.params}
        end = self.block(self.body, ctx)
        self.cur_span = None
        if not end.py_exit:
            tail = ", _discarded" if self.discard_entry else ""
            if isinstance(self.ret, VoidType):
                self.emit("return" if not tail else f"return None{tail}")
            elif self.need_ret:
                self.emit(f"return _ret{tail}")
            else:
                self.emit(f"return {self.zero(self.ret)}{tail}")

    @property
    def takes_mask(self) -> bool:
        return self.uses_mask_param

    def flush(self, w: Writer) -> None:
        params = [self.scopes[0][p] for p, _ in self.params]
        kw = list(self.resources)
        if self.is_helper and self.uses_mask_param:
            kw.append("_mask=None")
        sig = ", ".join(params + (["*"] + kw if kw else []))
        w.line(f"def {self.name}({sig}):", self.span)
        w.indent()
        w.line(f'"""{self.doc}"""', self.span)
        if self.is_helper and self.uses_mask_param:
            w.line("if _mask is None:  # called for all lanes")
            w.indent()
            w.line("_mask = sk.all_lanes()")
            w.dedent()
        for py, t in self.hoisted.items():
            w.line(f"{py} = {self.zero(t)}")
        if self.need_done:
            w.line("_done = np.False_  # lanes that have returned")
        if self.need_ret:
            w.line(f"_ret = {self.zero(self.ret)}  # the value of the lanes that returned")
        if self.discard_entry:
            w.line("_discarded = np.False_")
        w.dedent()
        for depth, text, span in self.lines:
            w.depth += depth
            w.line(text, span)
            w.depth -= depth

    # ------------------------------------------------------------------ statements
    def mask_ref(self, ctx: _Ctx) -> str | None:
        if ctx.mask == "_mask":
            self.uses_mask_param = True
        return ctx.mask

    def block(self, stmts: list[ir.Stmt], ctx: _Ctx) -> _Ctx:
        for s in stmts:
            if ctx.dead:
                break
            self.cur_span = getattr(s, "span", None)
            ctx = self.stmt(s, ctx)
        return ctx

    def scoped(self, stmts: list[ir.Stmt], ctx: _Ctx) -> _Ctx:
        """A block with its own scope for the locals it declares."""
        self.scopes.append({})
        try:
            return self.block(stmts, ctx)
        finally:
            self.scopes.pop()

    def body_block(self, stmts: list[ir.Stmt], ctx: _Ctx) -> _Ctx:
        """An indented block; `pass` when it emitted nothing."""
        self.depth += 1
        n = len(self.lines)
        out = self.scoped(stmts, ctx)
        if len(self.lines) == n:
            self.emit("pass")
        self.depth -= 1
        return out

    def stmt(self, s: ir.Stmt, ctx: _Ctx) -> _Ctx:
        if isinstance(s, ir.Declare):
            return self.stmt_declare(s, ctx)
        if isinstance(s, ir.Assign):
            return self.stmt_assign(s, ctx)
        if isinstance(s, ir.If):
            return self.stmt_if(s, ctx)
        if isinstance(s, ir.ForRange):
            if (t := self.m.loops.fills(s)) is not None:
                return self.stmt_tabulate(s, t, ctx)
            if (t := self.m.loops.reads(s)) is not None:
                return self.stmt_tabled_for(s, t, ctx)
            return self.stmt_for(s, ctx)
        if isinstance(s, ir.While):
            return self.stmt_while(s, ctx)
        if isinstance(s, ir.Break):
            return self.stmt_break(ctx)
        if isinstance(s, ir.Continue):
            return self.stmt_continue(ctx)
        if isinstance(s, ir.Return):
            return self.stmt_return(s, ctx)
        if isinstance(s, ir.Discard):
            return self.stmt_discard(ctx)
        raise _Emit(f"unknown statement {type(s).__name__}")

    @staticmethod
    def must_merge(ctx: _Ctx) -> bool:
        """Assignments merge only where some live lane is not running: lanes that returned
        or were discarded never read a local again, so after `if c: return` the rest of the
        function assigns plainly."""
        return ctx.merge and not ctx.full

    def stmt_declare(self, s: ir.Declare, ctx: _Ctx) -> _Ctx:
        val = self.expr_text(s.value, ctx) if s.value is not None else self.zero(s.type)
        uniform_val = s.value is None or self.uniform(s.value)
        py, hoisted = self.bind_declare(s)
        if hoisted:
            self.ref_log.append((py, 0, True))
        if hoisted and self.must_merge(ctx):
            self.emit(f"{py} = sk.merge({self.mask_ref(ctx)}, {val}, {py})")
            self.mark_nonuniform(s.name)
        else:
            self.emit(f"{py} = {val}")
            if not uniform_val:
                self.mark_nonuniform(s.name)
        return ctx

    def stmt_assign(self, s: ir.Assign, ctx: _Ctx) -> _Ctx:
        steps: list[Any] = []
        node: Any = s.target
        while not isinstance(node, ir.Local):
            if not isinstance(node, (ir.FieldAccess, ir.Swizzle, ir.Index)):
                raise _Emit(f"cannot assign to {type(node).__name__}")
            steps.insert(0, node)
            node = node.base
        val = self.expr_text(s.value, ctx)
        py = self.lookup(node.name, write=True)
        mask = self.mask_ref(ctx) if self.must_merge(ctx) else None
        if (
            not self.uniform(s.value)
            or mask is not None
            or any(isinstance(st, ir.Index) and not self.uniform(st.index) for st in steps)
        ):
            self.mark_nonuniform(node.name)
        if not steps:
            self.emit(f"{py} = sk.merge({mask}, {val}, {py})" if mask else f"{py} = {val}")
            return ctx
        self.emit(f"{py} = {self.update_text(py, node.type, steps, val, mask, ctx)}")
        return ctx

    def update_text(self, base: str, base_type: Type, steps: list[Any], val: str, mask: str | None, ctx: _Ctx) -> str:
        """A functional update of `base` along `steps` (field / swizzle / index) to `val`."""
        if not steps:
            return f"sk.merge({mask}, {val}, {base})" if mask else val
        st, rest = steps[0], steps[1:]
        if isinstance(st, ir.FieldAccess):
            if not isinstance(base_type, StructType):
                raise _Emit("field access on a non-struct")
            f = self.m.field_py[base_type.name][st.field]
            inner = self.update_text(f"{base}.{f}", st.type, rest, val, mask, ctx)
            return f"{base}._replace({f}={inner})"
        mtxt = f", {mask}" if mask and not rest else ""
        if isinstance(st, ir.Swizzle):
            comps = tuple(st.components)
            if rest:
                sub = f"{base}[..., {self.index_key(comps)}]"
                val = self.update_text(sub, st.type, rest, val, mask, ctx)
            return f"sk.set_components({base}, {comps!r}, {val}{mtxt})"
        if isinstance(st, ir.Index):
            idx_lit = st.index.value if isinstance(st.index, ir.Literal) else None
            idx = str(int(idx_lit)) if idx_lit is not None else self.hoist_index(st.index, ctx)
            if isinstance(base_type, Matrix):
                if rest:
                    sub = f"{base}[..., {idx}, :]" if idx_lit is not None else f"sk.column({base}, {idx})"
                    val = self.update_text(sub, st.type, rest, val, mask, ctx)
                return f"sk.set_column({base}, {idx}, {val}{mtxt})"
            if rest:
                raise _Emit("indexing a scalar component further")
            if idx_lit is not None:
                return f"sk.set_components({base}, ({idx},), {val}{mtxt})"
            return f"sk.set_component({base}, {idx}, {val}{mtxt})"
        raise _Emit(f"bad assignment target {type(st).__name__}")

    def hoist_index(self, e: Any, ctx: _Ctx) -> str:
        text, prec = self.expr(e, ctx)
        if isinstance(e, ir.Local):
            return text
        tmp = self.fresh("_i")
        self.emit(f"{tmp} = {text}")
        return tmp

    # -- if
    def stmt_if(self, s: ir.If, ctx: _Ctx) -> _Ctx:
        mark = len(self.exit_log)
        if self.uniform(s.cond):
            cond, _ = self.expr(s.cond, ctx, bare=True)
            self.emit(f"if {cond}:")
            c1 = self.body_block(s.then, ctx)
            c2 = ctx
            if s.orelse:
                self.emit("else:")
                c2 = self.body_block(s.orelse, ctx)
            if s.orelse and c1.dead and c2.dead:
                return replace(ctx, dead=True, py_exit=c1.py_exit and c2.py_exit)
            return self.after_exits(ctx, mark)
        k = self.new_id()
        cond, prec = self.expr(s.cond, ctx)
        base = self.mask_ref(ctx)
        cname = cond
        if s.orelse and not (prec >= _P_ATOM and cond.isidentifier()):
            cname = f"_c{k}"
            self.emit(f"{cname} = {cond}")
            prec = _P_ATOM
        then_m, else_m = f"_then{k}", f"_else{k}"
        ctext = cname if prec > _P_AND else f"({cname})"
        self.emit(f"{then_m} = {base} & {ctext}" if base else f"{then_m} = {cname}")
        self.emit(f"if {then_m}.any():")
        sub = _Ctx(mask=then_m, merge=True, loop=ctx.loop, loop_uniform=False, full=False, sparse=ctx.sparse)
        c1 = self.body_block(s.then, sub)
        c2_dead = False
        if s.orelse:
            self.emit(f"{else_m} = {base} & ~{cname}" if base else f"{else_m} = ~{cname}")
            self.emit(f"if {else_m}.any():")
            c2_dead = self.body_block(s.orelse, replace(sub, mask=else_m)).dead
        if c1.dead and c2_dead:
            return replace(ctx, dead=True)
        return self.after_exits(ctx, mark)

    def after_exits(self, ctx: _Ctx, mark: int) -> _Ctx:
        """Narrow the running mask after a statement in which some lanes left (masked
        break / continue / return since `mark`)."""
        kinds = set()
        for kind, loop_id in self.exit_log[mark:]:
            if kind == "return" or (ctx.loop is not None and loop_id == ctx.loop.id):
                kinds.add(kind)
        if not kinds:
            return ctx
        loop = ctx.loop
        terms: list[str] = []
        if "break" in kinds and loop is not None and loop.var and ctx.mask != loop.var:
            terms.append(loop.var)
        if "continue" in kinds and loop is not None and loop.cont:
            terms.append(f"~{loop.cont}")
        if "return" in kinds:
            terms.append("~_done")
        if not terms:
            return replace(ctx, loop_uniform=False)
        base = self.mask_ref(ctx)
        name = "_active" if base in (None, "_mask") else base
        self.emit(f"{name} = {' & '.join(([base] if base else []) + terms)}")
        return replace(ctx, mask=name, merge=True, loop_uniform=False)

    # -- loops
    def loop_is_python(self, trip_uniform: bool, body: list[ir.Stmt], ctx: _Ctx) -> bool:
        if not trip_uniform:
            return False
        if not ctx.full and _has_return(body):
            return False  # a return would have to end the Python loop for some lanes only
        return not self.divergent_exits(body)

    def divergent_exits(self, stmts: list[ir.Stmt]) -> bool:
        """Would a loop with this body see some lanes leave while others stay?"""
        for s in stmts:
            if isinstance(s, ir.If):
                if not self.uniform(s.cond):
                    if _loop_exits(s.then) or _loop_exits(s.orelse) or _has_return(s.then) or _has_return(s.orelse):
                        return True
                elif self.divergent_exits(s.then) or self.divergent_exits(s.orelse):
                    return True
            elif isinstance(s, (ir.ForRange, ir.While)) and _has_return(s.body):
                return True
        return False

    def stmt_for(self, s: ir.ForRange, ctx: _Ctx) -> _Ctx:
        if s.step == 0:
            raise _Emit("range() step must not be zero")
        trip_uniform = self.uniform(s.start) and self.uniform(s.stop)
        outer_level = len(self.scopes)
        self.scopes.append({})
        try:
            var = self._loop_var(s.var)
            if self.loop_is_python(trip_uniform, s.body, ctx):
                start, _ = self.expr(s.start, ctx, bare=True)
                stop, _ = self.expr(s.stop, ctx, bare=True)
                self.emit(f"for {var} in sk.irange({start}, {stop}, {s.step}):")
                self.body_block(s.body, replace(ctx, loop=_Loop(self.new_id(), False), loop_uniform=True))
                return ctx
            k = self.new_id()
            base = self.mask_ref(ctx)
            extra_w: list[str] = []
            extra_r: list[str] = []
            if trip_uniform:
                start, _ = self.expr(s.start, ctx, bare=True)
                stop, _ = self.expr(s.stop, ctx, bare=True)
                head = [f"for {var} in sk.irange({start}, {stop}, {s.step}):"]
                test = None
            else:
                if not self.uniform(s.start):
                    self.mark_nonuniform(s.var)
                stop_name = f"_stop{k}"
                self.emit(f"{var} = {self.expr_text(s.start, ctx)}")
                self.emit(f"{stop_name} = {self.expr_text(s.stop, ctx)}")
                head = ["while True:"]
                test = f"({var} {'<' if s.step > 0 else '>'} {stop_name})"
                extra_w, extra_r = [var], [stop_name]
            tail = [] if trip_uniform else [f"{var} = {var} + {s.step}"]
            return self.masked_loop(s.body, ctx, k, base, head, test, tail, outer_level, extra_w, extra_r)
        finally:
            self.scopes.pop()

    def stmt_tabulate(self, s: ir.ForRange, t: Table, ctx: _Ctx) -> _Ctx:
        """The values an outer loop would recompute, once per iteration of this inner loop's
        range, kept in a list (`shaderkit.ir.passes.hoist`: `s` fills `t`)."""
        table = self._new_local(t.name)
        level = len(self.scopes) - 1
        self.scopes.append({})
        try:
            var = self._loop_var(s.var)
            start, _ = self.expr(s.start, ctx, bare=True)
            stop, _ = self.expr(s.stop, ctx, bare=True)
            self.emit(f"{table} = []  # hoisted: the same in every iteration of the loop below")
            self.emit(f"for {var} in sk.irange({start}, {stop}, {s.step}):")
            self.depth += 1
            self.scopes.append({})
            sub = replace(ctx, loop=_Loop(self.new_id(), False), loop_uniform=True)
            self.block(s.body, sub)
            names = [self.scopes[-1].get(n) or self.lookup(n) for n in t.names]
            self.scopes.pop()
            self.emit(f"{table}.append({_tuple_text(names)})")
            self.depth -= 1
            self.tables[t.name] = (table, var, names, level)
        finally:
            self.scopes.pop()
        return ctx

    def stmt_tabled_for(self, s: ir.ForRange, t: Table, ctx: _Ctx) -> _Ctx:
        """A loop whose hoisted values come from its table `t`, one tuple per iteration."""
        if t.name not in self.tables:
            raise _Emit("a tabled loop without its table")
        if not self.loop_is_python(self.uniform(s.start) and self.uniform(s.stop), s.body, ctx):
            raise _Emit("a tabled loop must be lane-uniform")
        table, var, names, level = self.tables[t.name]
        # read like a local: a compacting loop around this one (the table was built before it)
        # gathers the table's per-lane values to its lanes and restores them after it
        self.ref_log.append((table, level, False))
        self.scopes.append(dict(zip([s.var, *t.names], [var, *names], strict=True)))
        try:
            start, _ = self.expr(s.start, ctx, bare=True)
            stop, _ = self.expr(s.stop, ctx, bare=True)
            bound = f"({_tuple_items(names)},)" if len(names) == 1 else f"({_tuple_items(names)})"
            self.emit(f"for {var}, {bound} in zip(sk.irange({start}, {stop}, {s.step}), {table}):")
            self.body_block(s.body, replace(ctx, loop=_Loop(self.new_id(), False), loop_uniform=True))
        finally:
            self.scopes.pop()
        return ctx

    def _loop_var(self, name: str) -> str:
        py = self._new_local(name)
        self.scopes[-1][name] = py
        return py

    def stmt_while(self, s: ir.While, ctx: _Ctx) -> _Ctx:
        trip_uniform = self.uniform(s.cond)
        if self.loop_is_python(trip_uniform, s.body, ctx):
            self.can_hoist = False
            cond, _ = self.expr(s.cond, ctx, bare=True)
            self.can_hoist = True
            self.emit(f"while {cond}:")
            self.body_block(s.body, replace(ctx, loop=_Loop(self.new_id(), False), loop_uniform=True))
            return ctx
        k = self.new_id()
        base = self.mask_ref(ctx)
        return self.masked_loop(s.body, ctx, k, base, ["while True:"], s.cond, [], len(self.scopes), [], [])

    def masked_loop(
        self,
        body: list[ir.Stmt],
        ctx: _Ctx,
        k: int,
        base: str | None,
        head: list[str],
        test: str | Any,
        tail: list[str],
        outer_level: int,
        extra_w: list[str],
        extra_r: list[str],
    ) -> _Ctx:
        """A loop that runs while any lane is active. Once at most half of its lanes are still
        active (and there are many), it continues on those lanes only (`sk.LoopLanes`
        gathers the values the body uses and scatters what it wrote back afterwards), unless
        the body takes derivatives, which need the lanes in their grid positions."""
        mark = len(self.exit_log)
        loop_var = f"_loop{k}"
        lanes = f"_lanes{k}"
        compact = not self.m.resources_of(body)[1]
        self.emit(f"{loop_var} = {base or 'np.True_'}")
        if compact:
            self.emit(f"{lanes} = sk.LoopLanes()")
        for h in head:
            self.emit(h)
        self.depth += 1
        ref_mark = len(self.ref_log)
        if test is not None:
            if not isinstance(test, str):  # a while condition, evaluated for every iteration
                cond, prec = self.expr(test, ctx)
                test = cond if prec > _P_AND else f"({cond})"
            self.emit(f"{loop_var} = {loop_var} & {test}")
        self.emit(f"if not {loop_var}.any():")
        self.emit("    break")
        compact_at = len(self.lines)
        body_mask = loop_var
        cont = None
        if "continue" in _loop_exits(body):
            cont = f"_cont{k}"
            body_mask = f"_body{k}"
            self.emit(f"{cont} = np.False_")
            self.emit(f"{body_mask} = {loop_var}")
        sub = _Ctx(
            mask=body_mask, merge=True, loop=_Loop(k, True, loop_var, cont), loop_uniform=True, full=False,
            sparse=compact,
        )
        end = self.scoped(body, sub)
        has_ret = _has_return(body)
        if not end.py_exit:
            # Lanes that returned leave the loop. A return under a masked `if` narrowed the
            # mask already (`after_exits`), but not one straight in the body (or under an `if`
            # that folded to True, or under `continue`'s own body mask): narrow it here.
            if has_ret and (body_mask != loop_var or end.dead):
                self.emit(f"{loop_var} = {loop_var} & ~_done")
            for t in tail:
                self.emit(t)
        self.depth -= 1
        if compact:
            written: list[str] = []
            read: list[str] = []
            for py, level, w in self.ref_log[ref_mark:]:
                if level < outer_level:
                    (written if w else read).append(py)
            if has_ret:
                written += ["_done", "_ret"] if self.need_ret else ["_done"]
                if self.discard_entry:
                    written.append("_discarded")
            written = list(dict.fromkeys(written + extra_w))
            read = [r for r in dict.fromkeys(read + extra_r) if r not in written]
            wt = _tuple_text(written)
            rt = _tuple_text(read)
            depth = self.lines[compact_at - 1][0]
            lines = [
                (depth, f"if {lanes}.worth_compacting({loop_var}):", self.cur_span),
                (
                    depth + 1,
                    f"{_tuple_text([loop_var] + written)}, {rt} = {lanes}.compact({loop_var}, {wt}, {rt})",
                    self.cur_span,
                ),
            ]
            self.lines[compact_at:compact_at] = lines
            if written:
                self.emit(f"{_tuple_items(written)}{',' if len(written) == 1 else ''} = {lanes}.expand({wt})")
            if read:
                self.emit(f"{_tuple_items(read)}{',' if len(read) == 1 else ''} = {lanes}.restore({rt})")
        return self.after_exits(ctx, mark)

    def stmt_break(self, ctx: _Ctx) -> _Ctx:
        loop = ctx.loop
        if loop is None:
            raise _Emit("break outside a loop")
        if not loop.masked or ctx.loop_uniform:
            self.emit("break")  # every lane of this iteration leaves: a plain Python break
            return replace(ctx, dead=True, py_exit=True)
        self.emit(f"{loop.var} = {loop.var} & ~{ctx.mask}")
        self.exit_log.append(("break", loop.id))
        return replace(ctx, dead=True)

    def stmt_continue(self, ctx: _Ctx) -> _Ctx:
        loop = ctx.loop
        if loop is None:
            raise _Emit("continue outside a loop")
        if not loop.masked:
            self.emit("continue")
            return replace(ctx, dead=True, py_exit=True)
        self.emit(f"{loop.cont} = {loop.cont} | {ctx.mask}")
        self.exit_log.append(("continue", loop.id))
        return replace(ctx, dead=True)

    def stmt_return(self, s: ir.Return, ctx: _Ctx) -> _Ctx:
        tail = ", _discarded" if self.discard_entry else ""
        val = self.expr_text(s.value, ctx) if s.value is not None else None
        if ctx.full:
            if val is None:
                self.emit(f"return None{tail}" if tail else "return")
            elif ctx.merge:
                self.need_ret = True
                self.emit(f"return sk.merge({self.mask_ref(ctx)}, {val}, _ret){tail}")
            else:
                self.emit(f"return {val}{tail}")
            return replace(ctx, dead=True, py_exit=True)
        mask = self.mask_ref(ctx)
        self.need_done = True
        if val is not None:
            self.need_ret = True
            self.emit(f"_ret = sk.merge({mask}, {val}, _ret)")
        self.emit(f"_done = _done | {mask}")
        self.exit_log.append(("return", None))
        return replace(ctx, dead=True)

    def stmt_discard(self, ctx: _Ctx) -> _Ctx:
        if not self.discard_entry:
            raise _Emit("discard outside a fragment entry point")
        if ctx.full and not ctx.merge:
            self.emit(f"return {self.zero(self.ret)}, np.True_")
            return replace(ctx, dead=True, py_exit=True)
        mask = self.mask_ref(ctx)
        if ctx.full:
            self.need_ret = True
            self.emit(f"return _ret, _discarded | {mask}")
            return replace(ctx, dead=True, py_exit=True)
        self.need_done = True
        self.emit(f"_discarded = _discarded | {mask}")
        self.emit(f"_done = _done | {mask}")
        self.exit_log.append(("return", None))
        return replace(ctx, dead=True)

    # ------------------------------------------------------------------ values
    def zero(self, t: Type) -> str:
        if isinstance(t, Scalar):
            return self.literal_text(ir.Literal(False if t.kind is Kind.BOOL else 0, t), bare=False)
        if isinstance(t, (Vector, Matrix)):
            dt = self.t["dtypes"][component_kind(t)]
            return f"np.zeros({(1,) + array_shape(t)!r}, {dt})"
        if isinstance(t, StructType):
            cls = self.m.struct_py[t.name]
            fm = self.m.field_py[t.name]
            return f"{cls}(" + ", ".join(f"{fm[f.name]}={self.zero(f.type)}" for f in t.fields) + ")"
        if isinstance(t, VoidType):
            return "None"
        raise _Emit(f"no zero value for {t}")

    def literal_text(self, e: ir.Literal, bare: bool) -> str:
        t = e.type
        kind = t.kind if isinstance(t, Scalar) else Kind.FLOAT
        if kind is Kind.BOOL:
            if bare:
                return "True" if e.value else "False"
            return self.t["literals"]["true" if e.value else "false"]
        if kind is Kind.FLOAT:
            text = _float_text(float(e.value))
        else:
            text = str(_wrap_int(int(e.value), kind))
        if bare and "np." not in text:
            return text
        return f"{self.t['dtypes'][kind.value]}({text})"

    def expr_text(self, e: Any, ctx: _Ctx, bare: bool = False) -> str:
        return self.expr(e, ctx, bare)[0]

    @staticmethod
    def wrap(tp: tuple[str, int], min_prec: int) -> str:
        return parenthesise(tp[0], tp[1], min_prec)

    def expr(self, e: Any, ctx: _Ctx, bare: bool = False) -> tuple[str, int]:
        """Python text for expression `e` and its precedence. `bare` allows a literal to be a
        plain Python number (NumPy then casts it to the other operand's dtype).

        A subexpression nested deeper than `_MAX_DEPTH` is bound to a temporary first, so
        the module compiles (and imports) at Python's default recursion limit even for the
        longest operator chains the language accepts."""
        self.depth_stack.append(0)
        text, prec = self._expr(e, ctx, bare)
        d = self.depth_stack.pop() + 1
        if d > _MAX_DEPTH and self.can_hoist:
            tmp = self.fresh("_e")
            self.emit(f"{tmp} = {text}")
            text, prec, d = tmp, _P_ATOM, 1
        if self.depth_stack:
            self.depth_stack[-1] = max(self.depth_stack[-1], d)
        return text, prec

    def _expr(self, e: Any, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        return _EXPR_WRITERS[e.__class__](self, e, ctx, bare)

    def _unknown(self, e: Any, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        raise _Emit(f"unknown expression {type(e).__name__}")

    def _literal(self, e: ir.Literal, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        text = self.literal_text(e, bare)
        return text, (_P_UNARY if text.startswith("-") else _P_ATOM)

    def _local(self, e: ir.Local | ir.StageInput, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        return self.lookup(e.name), _P_ATOM

    def _uniform(self, e: ir.UniformRef, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        return self.m.uniform_py[e.block], _P_ATOM

    def _texture(self, e: ir.TextureRef, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        return self.m.texture_py[e.name], _P_ATOM

    def _field(self, e: ir.FieldAccess, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        bt = e.base.type
        if not isinstance(bt, StructType):
            raise _Emit(f"field access on {bt}")
        base = self.wrap(self.expr(e.base, ctx), _P_ATOM)
        return f"{base}.{self.m.field_py[bt.name][e.field]}", _P_ATOM

    def _swizzle(self, e: ir.Swizzle, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        b = e.base
        if isinstance(b, ir.BuiltinCall) and b.name in self.t["texture"]["swizzle_fused"]:
            letters = "".join(_RGBA[c] for c in e.components)
            return self.builtin(b, ctx, extra=f'swizzle="{letters}"'), _P_ATOM
        base = self.wrap(self.expr(b, ctx), _P_ATOM)
        return f"{base}[..., {self.index_key(tuple(e.components))}]", _P_ATOM

    def _index(self, e: ir.Index, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        base = self.wrap(self.expr(e.base, ctx), _P_ATOM)
        is_mat = isinstance(e.base.type, Matrix)
        if isinstance(e.index, ir.Literal):
            k = int(e.index.value)
            return (f"{base}[..., {k}, :]" if is_mat else f"{base}[..., {k}]"), _P_ATOM
        idx = self.expr_text(e.index, ctx)
        return f"sk.{'column' if is_mat else 'component'}({base}, {idx})", _P_ATOM

    def _select(self, e: ir.Select, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        cond = self.expr(e.cond, ctx)
        a = self.expr_text(e.if_true, ctx)
        b = self.expr_text(e.if_false, ctx)
        if isinstance(e.type, StructType):
            return f"sk.select({cond[0]}, {a}, {b})", _P_ATOM
        r = _rank(e.type)  # the condition gets trailing axes to broadcast over components
        c = self.wrap(cond, _P_ATOM) + ("[..., None]" if r == 1 else "[..., None, None]") if r else cond[0]
        return f"np.where({c}, {a}, {b})", _P_ATOM

    @staticmethod
    def index_key(comps: tuple[int, ...]) -> str:
        if len(comps) == 1:
            return str(comps[0])
        lo, hi = comps[0], comps[-1]
        if list(comps) == list(range(lo, hi + 1)):
            return f"{lo if lo else ''}:{hi + 1}"
        return "[" + ", ".join(str(c) for c in comps) + "]"

    def unary(self, e: ir.Unary, ctx: _Ctx, bare: bool) -> tuple[str, int]:
        kind = e.type.kind if isinstance(e.type, (Scalar, Vector)) else Kind.FLOAT
        op = self.t["unary"][e.op.name]
        # A bare Python literal under `-` stays a number NumPy casts; `~True` would be -2.
        inner_bare = bare and e.op is ir.UnaryOp.NEG and kind in (Kind.FLOAT, Kind.INT)
        x = self.expr(e.operand, ctx, inner_bare)
        return f"{op}{self.wrap(x, _P_UNARY)}", _P_UNARY

    def binary(self, e: ir.Binary, ctx: _Ctx) -> tuple[str, int]:
        op = e.op
        lt, rt = e.left.type, e.right.type
        kind = component_kind(lt) if isinstance(lt, (Scalar, Vector, Matrix)) else None
        left, right = e.left, e.right
        if op.name in _SPLAT_AS_SCALAR_OPS:
            left, right = _scalarise_splats((left, right), e.type)
        lbare = not isinstance(right, ir.Literal)
        rbare = not isinstance(left, ir.Literal)
        L = self.expr(left, ctx, lbare)
        R = self.expr(right, ctx, rbare)
        funcs = self.t["functions"]
        if op is ir.BinaryOp.MATMUL:
            return f"{funcs['MATMUL']}({L[0]}, {R[0]})", _P_ATOM
        if op in (ir.BinaryOp.FLOOR_DIV, ir.BinaryOp.FLOOR_MOD) and kind == "float":
            return f"{funcs[op.name + '_float']}({L[0]}, {R[0]})", _P_ATOM
        if op in (ir.BinaryOp.SHL, ir.BinaryOp.SHR):
            lit = e.right.value if isinstance(e.right, ir.Literal) else None
            if lit is None or not 0 <= int(lit) < 32:
                return f"{funcs[op.name]}({L[0]}, {R[0]})", _P_ATOM
        if op in (ir.BinaryOp.EQ, ir.BinaryOp.NE) and isinstance(lt, (Vector, Matrix)) and isinstance(e.type, Scalar):
            sym = "==" if op is ir.BinaryOp.EQ else "!="
            red = funcs["ALL_EQUAL" if op is ir.BinaryOp.EQ else "ANY_DIFFERENT"]
            axis = "-1" if isinstance(lt, Vector) else "(-2, -1)"
            inner = f"{self.wrap(L, _P_CMP + 1)} {sym} {self.wrap(R, _P_CMP + 1)}"
            return f"{red}({inner}, axis={axis})", _P_ATOM
        table = self.t["binary"]
        spec = table.get(kind, {}).get(op.name) if kind in ("int", "uint") else None
        spec = spec or table.get(op.name)
        if spec is None:
            raise _Emit(f"operator {op.value} on {lt}")
        sym, prec = spec["op"], int(spec["prec"])
        # scalar op vector/matrix: give the (non-literal) scalar trailing axes to broadcast
        L = self.expand_scalar(L, lt, rt, left)
        R = self.expand_scalar(R, rt, lt, right)
        if prec == _P_CMP:
            return f"{self.wrap(L, _P_CMP + 1)} {sym} {self.wrap(R, _P_CMP + 1)}", _P_CMP
        if op.name in _SPLAT_AS_SCALAR_OPS and self.broadcasts(e, left, right):
            return f"{funcs[op.name + '_broadcast']}({L[0]}, {R[0]})", _P_ATOM
        if op is ir.BinaryOp.POW:
            return f"{self.wrap(L, _P_POW + 1)} ** {self.wrap(R, _P_UNARY)}", _P_POW
        return f"{self.wrap(L, prec)} {sym} {self.wrap(R, prec + 1)}", prec

    def broadcasts(self, e: ir.Binary, left: Any, right: Any) -> bool:
        """Does float vector `left op right` have one operand broadcast over the other's lanes
        or components (shapes `(N, n)` with `(1, n)` or `(N, 1)`, or `(N, 1)` with `(1, n)`)?
        A literal scalar and a lane-uniform scalar (`(1, 1)`) broadcast cheaply already."""
        if not isinstance(e.type, Vector) or e.type.kind is not Kind.FLOAT:
            return False
        if isinstance(left, ir.Literal) or isinstance(right, ir.Literal):
            return False
        lu, ru = self.uniform(left), self.uniform(right)
        if lu and ru:
            return False
        for a, au, bu in ((left, lu, ru), (right, ru, lu)):
            if isinstance(a.type, Scalar) and not au:
                return True  # (N, 1) against any vector
            if isinstance(a.type, Vector) and au and not bu:
                return True  # (1, n) against a per-lane value
        # A helper's vector parameter counts as per-lane here but may be lane-uniform at a call
        # site (`uv * size` in `mip_level(uv, size)` with `size = texture_size(...)`): the column
        # form checks the shapes when it runs and does the plain operation when they agree.
        # (A scalar next to it, `(1, 1)` at most, broadcasts cheaply: only vector with vector.)
        return (
            self.is_helper
            and isinstance(left.type, Vector)
            and isinstance(right.type, Vector)
            and any(isinstance(a, ir.Local) and a.name in self.param_names for a in (left, right))
        )

    def expand_scalar(self, x: tuple[str, int], t: Type, other: Type, node: Any) -> tuple[str, int]:
        if not isinstance(t, Scalar) or isinstance(node, ir.Literal):
            return x
        if isinstance(other, Vector):
            return f"{self.wrap(x, _P_ATOM)}[..., None]", _P_ATOM
        if isinstance(other, Matrix):
            return f"{self.wrap(x, _P_ATOM)}[..., None, None]", _P_ATOM
        return x

    def call(self, e: ir.Call, ctx: _Ctx) -> str:
        info = self.m.fn_info.get(e.function)
        if info is None:
            raise _Emit(f"call of unknown helper {e.function!r}")
        args = [self.expr_text(a, ctx) for a in e.args]
        kw = [f"{r}={r}" for r in info.resources]
        if info.takes_mask and ctx.mask is not None:
            kw.append(f"_mask={self.mask_ref(ctx)}")
        return f"{info.pyname}({', '.join(args + kw)})"

    def builtin(self, e: ir.BuiltinCall, ctx: _Ctx, extra: str | None = None) -> str:
        spelling = self.t["builtins"].get(e.name)
        if spelling is None:
            raise _Emit(f"built-in {e.name!r} has no NumPy spelling")
        # NumPy ufuncs cast a plain Python number to the array operand's dtype; everything
        # else gets typed literals so no float64 sneaks in.
        call_args = e.args
        if e.name in _SPLAT_AS_SCALAR_BUILTINS:
            call_args = _scalarise_splats(call_args, e.type)
        ufunc = spelling.startswith("np.") and any(not isinstance(a, ir.Literal) for a in call_args)
        lod_arg = 2 if e.name in ("sample_lod", "texel_fetch") else 1 if e.name == "texture_size" else -1
        args = []
        for i, a in enumerate(call_args):
            if i == 1 and e.name == "sample_lod" and _scalar_pair(a):
                # the coordinate's components as they are: the sampler computes each axis'
                # texel indices once per array (an invariant x with a varying y reuses x's)
                args.append(f"({self.expr_text(a.args[0], ctx)}, {self.expr_text(a.args[1], ctx)})")
            else:
                args.append(self.expr_text(a, ctx, bare=ufunc or i == lod_arg))
        if extra:
            args.append(extra)
        if e.name == "sample_lod" and ctx.sparse and ctx.mask is not None:
            args.append(f"mask={self.mask_ref(ctx)}")
        return f"{spelling}({', '.join(args)})"

    def construct(self, e: ir.Construct, ctx: _Ctx) -> str:
        t = e.type
        if isinstance(t, StructType):
            fm = self.m.field_py[t.name]
            parts = [f"{fm[f.name]}={self.expr_text(a, ctx)}" for f, a in zip(t.fields, e.args, strict=True)]
            return f"{self.m.struct_py[t.name]}({', '.join(parts)})"
        # sk.vecN / matN write into a typed array: plain literals are cast exactly once
        args = [self.expr_text(a, ctx, bare=True) for a in e.args]
        return f"sk.{t.name}({', '.join(args)})"

    def convert(self, e: ir.Convert, ctx: _Ctx) -> tuple[str, int]:
        src = e.operand.type
        dst = component_kind(e.type)
        x = self.expr(e.operand, ctx)
        if component_kind(src) == dst:
            return x
        if dst == "bool":
            return f"{self.wrap(x, _P_CMP + 1)} != 0", _P_CMP
        return f"{self.wrap(x, _P_ATOM)}.astype({self.t['dtypes'][dst]})", _P_ATOM


_EXPR_WRITERS: ExprWriters[Callable[..., tuple[str, int]]] = ExprWriters({
    ir.Literal: _FunctionWriter._literal,
    ir.Local: _FunctionWriter._local,
    ir.StageInput: _FunctionWriter._local,
    ir.UniformRef: _FunctionWriter._uniform,
    ir.TextureRef: _FunctionWriter._texture,
    ir.FieldAccess: _FunctionWriter._field,
    ir.Swizzle: _FunctionWriter._swizzle,
    ir.Index: _FunctionWriter._index,
    ir.Unary: _FunctionWriter.unary,
    ir.Binary: lambda w, e, ctx, bare: w.binary(e, ctx),
    ir.Select: _FunctionWriter._select,
    ir.Call: lambda w, e, ctx, bare: (w.call(e, ctx), _P_ATOM),
    ir.BuiltinCall: lambda w, e, ctx, bare: (w.builtin(e, ctx), _P_ATOM),
    ir.Construct: lambda w, e, ctx, bare: (w.construct(e, ctx), _P_ATOM),
    ir.Convert: lambda w, e, ctx, bare: w.convert(e, ctx),
}, default=_FunctionWriter._unknown)  # fmt: skip


def _tuple_items(names: list[str]) -> str:
    return ", ".join(names)


def _tuple_text(names: list[str]) -> str:
    if len(names) == 1:
        return f"({names[0]},)"
    return f"({', '.join(names)})"
