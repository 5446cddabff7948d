"""The NumPy backend: emitted modules, vectorised over invocations and masked like a SIMT GPU.

Programs are built as IR by hand (and, where the front end is available, compiled from effect
source), emitted, loaded and run on many lanes at once; every lane is checked against a plain
scalar interpreter of the same IR written here (Python control flow, one lane at a time), so
divergent `if`s, loops with data-dependent break / continue, early returns in helpers called
under a mask, and `discard` must give exactly what running each invocation alone gives.
"""

from __future__ import annotations

import contextlib
import linecache
import os
import random
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from shaderkit.backends.numpy import emit_numpy
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import (
    BOOL,
    FLOAT,
    INT,
    TEXTURE,
    UINT,
    Field,
    Kind,
    Matrix,
    Scalar,
    StructKind,
    StructType,
    Type,
    Vector,
)
from shaderkit.runtime import npshader as sk
from shaderkit.runtime.numpy_runner import ShaderInputError, load_module, run_numpy
from shaderkit.targets import load_table

F32 = np.float32
V2, V3, V4 = Vector(Kind.FLOAT, 2), Vector(Kind.FLOAT, 3), Vector(Kind.FLOAT, 4)
IV2, IV3 = Vector(Kind.INT, 2), Vector(Kind.INT, 3)
UV3 = Vector(Kind.UINT, 3)
M2, M3 = Matrix(2), Matrix(3)
BO = ir.BinaryOp
ROOT = Path(__file__).resolve().parent.parent

# ---------------------------------------------------------------------------------------------
# IR builders


def lit(v: bool | int | float, t: Type | None = None) -> ir.Literal:
    if t is None:
        t = BOOL if isinstance(v, bool) else INT if isinstance(v, int) else FLOAT
    return ir.Literal(v, t)


def loc(name: str, t: Type = FLOAT) -> ir.Local:
    return ir.Local(name, t)


def bop(op: ir.BinaryOp, a, b, t: Type | None = None) -> ir.Binary:
    if t is None:
        if op in ir.COMPARISONS or op in (BO.AND, BO.OR):
            t = BOOL
        elif isinstance(a.type, Scalar) and not isinstance(b.type, Scalar):
            t = b.type
        else:
            t = a.type
    return ir.Binary(op, a, b, t)


def call(name: str, *args, t: Type = FLOAT) -> ir.Call:
    return ir.Call(name, tuple(args), t)


def bi(name: str, *args, t: Type | None = None) -> ir.BuiltinCall:
    return ir.BuiltinCall(name, tuple(args), t or args[0].type)


def vec(t: Type, *args) -> ir.Construct:
    return ir.Construct(t, tuple(args))


def swz(e, comps: str) -> ir.Swizzle:
    idx = tuple(("xyzw".index(c) if c in "xyzw" else "rgba".index(c)) for c in comps)
    kind = e.type.kind
    return ir.Swizzle(e, idx, Scalar(kind) if len(idx) == 1 else Vector(kind, len(idx)))


def fa(e, name: str) -> ir.FieldAccess:
    return ir.FieldAccess(e, name, e.type.field(name).type)


def conv(e, t: Type) -> ir.Convert:
    return ir.Convert(e, t)


def fn(name: str, params: list[tuple[str, Type]], ret: Type, body: list) -> ir.Function:
    return ir.Function(name, [ir.Param(n, t) for n, t in params], ret, body, source_name=name)


V2F = StructType("V2F", (Field("position", V4, "position"), Field("uv", V2), Field("n", INT)), StructKind.VARYINGS)
VIN = ir.StageInput("v", V2F)
UV = fa(VIN, "uv")
PARAMS_T = StructType("Params", (Field("k", FLOAT), Field("count", INT), Field("m", M2)), StructKind.UNIFORMS)
PARAMS = ir.UniformBlock(
    "Params",
    "params",
    [
        ir.UniformField("k", FLOAT, 0.5, 0, 0),
        ir.UniformField("count", INT, 3, 4, 4),
        ir.UniformField("m", M2, ((1.0, 2.0), (3.0, 4.0)), 16, 16),
    ],
    0,
    48,
    32,
    PARAMS_T,
)
P = ir.UniformRef("Params", PARAMS_T)


def program(entries, functions=(), structs=(), textures=(), uniforms=(PARAMS,)) -> ir.Program:
    structs = list(structs) or [V2F, PARAMS_T]
    return ir.Program(
        "t", "t.py", {}, structs, list(uniforms), list(textures), list(functions), list(entries), ir.RenderState(), {}
    )


def frag(body, name: str = "fs", ret: Type = V4) -> ir.EntryPoint:
    return ir.EntryPoint(name, ir.Stage.FRAGMENT, VIN, ret, body, ["Params"], [], [])


# ---------------------------------------------------------------------------------------------
# A scalar reference: the IR run one lane at a time with Python control flow


class _Return(Exception):
    def __init__(self, value):
        self.value = value


class _Break(Exception):
    pass


class _Continue(Exception):
    pass


class _Discard(Exception):
    pass


_DT = {Kind.FLOAT: np.float32, Kind.INT: np.int32, Kind.UINT: np.uint32, Kind.BOOL: np.bool_}


def _kind(t: Type) -> Kind:
    return Kind.FLOAT if isinstance(t, Matrix) else t.kind  # type: ignore[union-attr]


def _wrap(v: int, kind: Kind):
    if kind is Kind.UINT:
        return np.uint32(v % 2**32)
    return np.int32((v + 2**31) % 2**32 - 2**31)


def _elementwise(f, a, b, kind: Kind):
    a, b = np.broadcast_arrays(np.asarray(a), np.asarray(b))
    out = np.array([_wrap(f(int(x), int(y)), kind) for x, y in zip(a.reshape(-1), b.reshape(-1), strict=True)])
    out = out.astype(_DT[kind]).reshape(a.shape)
    return out[()] if out.ndim == 0 else out


def _lane(x):
    """One lane of the vectorised layout: scalar -> (1,), vector (n,) -> (1, n), matrix -> (1, n, n)."""
    a = np.asarray(x)
    return a[None, ...] if a.ndim else a.reshape(1)


class Scalar1:
    """Runs IR for one invocation. Values: NumPy scalars, vectors `(n,)`, matrices `(n, n)`
    stored `[col, row]` (as the backend), structs as dicts."""

    def __init__(self, prog: ir.Program, uniforms: dict[str, dict], textures: dict[str, sk.Texture]):
        self.p = prog
        self.uniforms = uniforms
        self.textures = textures
        self.builtins = load_table("numpy")["builtins"]

    # -- entry points
    def run_entry(self, entry: ir.EntryPoint, inp: dict):
        env = {entry.input.name: inp} if entry.input is not None else {}
        try:
            self.block(entry.body, env)
        except _Return as r:
            return r.value, False
        except _Discard:
            return None, True
        raise AssertionError("entry fell off its end")

    def call_fn(self, f: ir.Function, args):
        env = {p.name: a for p, a in zip(f.params, args, strict=True)}
        try:
            self.block(f.body, env)
        except _Return as r:
            return r.value
        raise AssertionError(f"{f.name} fell off its end")

    # -- statements
    def block(self, stmts, env) -> None:
        for s in stmts:
            self.stmt(s, env)

    def stmt(self, s, env) -> None:
        if isinstance(s, ir.Declare):
            env[s.name] = self.eval(s.value, env) if s.value is not None else self.zero(s.type)
        elif isinstance(s, ir.Assign):
            path = []
            node = s.target
            while not isinstance(node, ir.Local):
                path.insert(0, node)
                node = node.base
            env[node.name] = self.update(env[node.name], path, self.eval(s.value, env), env)
        elif isinstance(s, ir.If):
            self.block(s.then if bool(self.eval(s.cond, env)) else s.orelse, env)
        elif isinstance(s, ir.ForRange):
            i = int(self.eval(s.start, env))
            stop = int(self.eval(s.stop, env))
            while (i < stop) if s.step > 0 else (i > stop):
                env[s.var] = np.int32(i)
                try:
                    self.block(s.body, env)
                except _Continue:
                    pass
                except _Break:
                    break
                i += s.step
        elif isinstance(s, ir.While):
            while bool(self.eval(s.cond, env)):
                try:
                    self.block(s.body, env)
                except _Continue:
                    continue
                except _Break:
                    break
        elif isinstance(s, ir.Break):
            raise _Break
        elif isinstance(s, ir.Continue):
            raise _Continue
        elif isinstance(s, ir.Return):
            raise _Return(self.eval(s.value, env) if s.value is not None else None)
        elif isinstance(s, ir.Discard):
            raise _Discard
        else:
            raise AssertionError(s)

    def update(self, base, path, value, env):
        if not path:
            return value
        step, rest = path[0], path[1:]
        if isinstance(step, ir.FieldAccess):
            out = dict(base)
            out[step.field] = self.update(base[step.field], rest, value, env)
            return out
        out = np.array(base)
        if isinstance(step, ir.Swizzle):
            comps = list(step.components)
            sub = out[comps] if len(comps) > 1 else out[comps[0]]
            out[comps if len(comps) > 1 else comps[0]] = self.update(sub, rest, value, env)
            return out
        k = min(max(int(self.eval(step.index, env)), 0), out.shape[0] - 1)
        out[k] = self.update(out[k], rest, value, env)
        return out

    def zero(self, t: Type):
        if isinstance(t, Scalar):
            return _DT[t.kind](0)
        if isinstance(t, Vector):
            return np.zeros(t.size, _DT[t.kind])
        if isinstance(t, Matrix):
            return np.zeros((t.size, t.size), np.float32)
        return {f.name: self.zero(f.type) for f in t.fields}  # type: ignore[attr-defined]

    # -- expressions
    def eval(self, e, env):
        if isinstance(e, ir.Literal):
            k = e.type.kind
            return _DT[k](e.value) if k in (Kind.FLOAT, Kind.BOOL) else _wrap(int(e.value), k)
        if isinstance(e, (ir.Local, ir.StageInput)):
            return env[e.name]
        if isinstance(e, ir.UniformRef):
            return self.uniforms[e.block]
        if isinstance(e, ir.TextureRef):
            return self.textures[e.name]
        if isinstance(e, ir.FieldAccess):
            return self.eval(e.base, env)[e.field]
        if isinstance(e, ir.Swizzle):
            b = self.eval(e.base, env)
            return b[e.components[0]] if len(e.components) == 1 else b[list(e.components)]
        if isinstance(e, ir.Index):
            b = self.eval(e.base, env)
            return b[min(max(int(self.eval(e.index, env)), 0), b.shape[0] - 1)]
        if isinstance(e, ir.Unary):
            x = self.eval(e.operand, env)
            k = _kind(e.type)
            if e.op is ir.UnaryOp.NOT:
                return np.bool_(not bool(x))
            if e.op is ir.UnaryOp.BIT_NOT:
                return ~x
            if k is Kind.FLOAT:
                return -x
            return _elementwise(lambda a, _: -a, x, x, k)
        if isinstance(e, ir.Binary):
            return self.binary(e, env)
        if isinstance(e, ir.Select):
            return self.eval(e.if_true if bool(self.eval(e.cond, env)) else e.if_false, env)
        if isinstance(e, ir.Call):
            return self.call_fn(self.p.function(e.function), [self.eval(a, env) for a in e.args])
        if isinstance(e, ir.BuiltinCall):
            f = eval(self.builtins[e.name], {"np": np, "sk": sk})  # noqa: S307 - our own table
            args = [self.eval(a, env) for a in e.args]
            args = [a if isinstance(a, sk.Texture) else _lane(a) for a in args]
            return f(*args)[0]
        if isinstance(e, ir.Construct):
            return self.construct(e, env)
        if isinstance(e, ir.Convert):
            x = self.eval(e.operand, env)
            dst = _kind(e.type)
            if dst is Kind.BOOL:
                return np.asarray(x) != 0 if np.ndim(x) else np.bool_(x != 0)
            if dst is Kind.FLOAT:
                return np.asarray(x).astype(np.float32)[()]
            vals = np.atleast_1d(np.asarray(x))
            out = np.array([_wrap(int(v), dst) for v in vals], _DT[dst])  # int() truncates toward 0
            return out[0] if np.ndim(x) == 0 else out
        raise AssertionError(e)

    def binary(self, e: ir.Binary, env):
        a, b = self.eval(e.left, env), self.eval(e.right, env)
        op, k = e.op, _kind(e.left.type)
        if op is BO.MATMUL:
            am = a.T.astype(np.float64) if np.ndim(a) == 2 else a.astype(np.float64)
            bm = b.T.astype(np.float64) if np.ndim(b) == 2 else b.astype(np.float64)
            r = am @ bm
            return (r.T if r.ndim == 2 else r).astype(np.float32)
        if op in (BO.AND, BO.OR):
            return np.bool_(bool(a) and bool(b)) if op is BO.AND else np.bool_(bool(a) or bool(b))
        if op in ir.COMPARISONS:
            if isinstance(e.type, Scalar) and np.ndim(a) >= 1:
                return np.bool_(np.all(a == b)) if op is BO.EQ else np.bool_(np.any(a != b))
            f = {BO.LT: np.less, BO.LE: np.less_equal, BO.GT: np.greater, BO.GE: np.greater_equal,
                 BO.EQ: np.equal, BO.NE: np.not_equal}[op]  # fmt: skip
            return f(a, b)
        if k in (Kind.INT, Kind.UINT):
            f = {
                BO.ADD: lambda x, y: x + y,
                BO.SUB: lambda x, y: x - y,
                BO.MUL: lambda x, y: x * y,
                BO.FLOOR_DIV: lambda x, y: x // y,  # Python's floor division
                BO.FLOOR_MOD: lambda x, y: x % y,
                BO.BIT_AND: lambda x, y: x & y,
                BO.BIT_OR: lambda x, y: x | y,
                BO.BIT_XOR: lambda x, y: x ^ y,
                BO.SHL: lambda x, y: x << (y & 31),
                BO.SHR: lambda x, y: x >> (y & 31),
            }[op]
            return _elementwise(f, a, b, k)
        if op is BO.ADD:
            return a + b
        if op is BO.SUB:
            return a - b
        if op is BO.MUL:
            return a * b
        if op is BO.DIV:
            return a / b
        if op is BO.FLOOR_DIV:
            return np.floor(a / b)
        if op is BO.FLOOR_MOD:
            return a - b * np.floor(a / b)
        if op is BO.POW:
            return np.power(a, b)
        raise AssertionError(op)

    def construct(self, e: ir.Construct, env):
        t = e.type
        args = [self.eval(a, env) for a in e.args]
        if isinstance(t, StructType):
            return {f.name: a for f, a in zip(t.fields, args, strict=True)}
        if isinstance(t, Vector):
            if len(args) == 1 and np.ndim(args[0]) == 0:
                return np.full(t.size, args[0], _DT[t.kind])
            return np.concatenate([np.atleast_1d(np.asarray(a)) for a in args]).astype(_DT[t.kind])
        n = t.size  # type: ignore[union-attr]
        if len(args) == 1 and np.ndim(args[0]) == 0:
            return (np.eye(n) * float(args[0])).astype(np.float32)
        if len(args) == 1:
            m = np.eye(n, dtype=np.float32)
            c = min(n, args[0].shape[0])
            m[:c, :c] = args[0][:c, :c]
            return m
        if len(args) == n:
            return np.array(args, np.float32)
        return np.array(args, np.float32).reshape(n, n)


def scalar_uniforms(prog: ir.Program, given: dict | None = None) -> dict[str, dict]:
    out = {}
    for b in prog.uniforms:
        vals = {f.name: f.default for f in b.fields}
        vals.update((given or {}).get(b.name, {}))
        out[b.name] = {f.name: np.asarray(vals[f.name], _DT[_kind(f.type)])[()] for f in b.fields}
    return out


def check_against_scalar(
    prog: ir.Program,
    entry: str,
    inputs: dict[str, np.ndarray],
    textures: dict[str, np.ndarray] | None = None,
    uniforms: dict | None = None,
    rtol: float = 0.0,
) -> dict[str, np.ndarray]:
    """Run `entry` vectorised (flat lanes) and one lane at a time; they must agree exactly
    (NaN equal to NaN) unless `rtol` is given."""
    mod = load_module(emit_numpy(prog), "under_test")
    textures = textures or {}
    out = run_numpy(mod, entry, inputs, uniforms or {}, textures)
    e = prog.entry(entry)
    st_ = e.input.type if e.input is not None else None
    n = next(iter(inputs.values())).shape[0]
    texs = {}
    for t in prog.textures:
        if t.name in textures:
            texs[t.name] = sk.Texture(textures[t.name], t.filter, t.wrap)
    interp = Scalar1(prog, scalar_uniforms(prog, uniforms), texs)
    with np.errstate(all="ignore"):
        for k in range(n):
            lane_in = {}
            for f in st_.fields:
                if f.name in inputs:
                    a = inputs[f.name][k]
                    lane_in[f.name] = a[0] if isinstance(f.type, Scalar) else a
                else:  # the fragment position of flat lanes: one row of pixels
                    lane_in[f.name] = np.array([k + 0.5, 0.5, 0.5, 1.0], np.float32)
            value, discarded = interp.run_entry(e, lane_in)
            if e.stage is ir.Stage.FRAGMENT:
                if "discarded" in out:
                    assert out["discarded"][k] == discarded, f"lane {k}: discarded"
                if discarded:
                    continue
                got = out["color"][k]
            elif e.stage is ir.Stage.VERTEX:
                for fname, want in value.items():
                    _same(out[fname][k], np.atleast_1d(want), rtol, f"lane {k} {fname}")
                continue
            else:
                got = out["value"].reshape(n, -1)[k]
            _same(got, np.atleast_1d(value), rtol, f"lane {k}")
    return out


def _same(got, want, rtol: float, what: str) -> None:
    got = np.asarray(got)
    assert got.dtype == np.asarray(want).dtype, f"{what}: dtype {got.dtype} != {np.asarray(want).dtype}"
    if rtol:
        np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol, err_msg=what)
    else:
        np.testing.assert_array_equal(got, want, err_msg=what)


def lanes_uv(n: int, seed: int = 0, lo: float = -0.5, hi: float = 1.5) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "uv": (rng.random((n, 2)) * (hi - lo) + lo).astype(F32),
        "n": rng.integers(-1, 7, (n, 1)).astype(np.int32),
    }


def function_text(module_text: str, name: str) -> str:
    """The source of function `name` in an emitted module."""
    start = module_text.index(f"def {name}(")
    end = module_text.find("\ndef ", start + 1)
    return module_text[start : end if end > 0 else None]


# ---------------------------------------------------------------------------------------------
# Straight-line code


def test_straight_line_code_has_no_masks_and_keeps_dtypes():
    body = [
        ir.Declare("a", FLOAT, bop(BO.MUL, swz(UV, "x"), lit(2.0))),
        ir.Declare("i", INT, conv(loc("a"), INT)),
        ir.Declare("w", V3, vec(V3, UV, bi("fract", loc("a")))),
        ir.Assign(swz(loc("w", V3), "xz"), vec(V2, lit(1.0), conv(loc("i", INT), FLOAT))),
        ir.Return(vec(V4, loc("w", V3), bop(BO.MUL, fa(P, "k"), lit(3.0)))),
    ]
    prog = program([frag(body)])
    body_text = function_text(emit_numpy(prog).text, "fs_body")
    assert "_then" not in body_text and "merge" not in body_text and "_loop" not in body_text
    out = check_against_scalar(prog, "fs", lanes_uv(32))
    assert out["color"].dtype == np.float32 and out["color"].shape == (32, 4)
    assert "discarded" not in out


def test_uniform_control_flow_is_plain_python():
    # conditions on uniforms and literals only: Python if / for / while, no lane masks
    body = [
        ir.Declare("acc", FLOAT, lit(0.0)),
        ir.ForRange("i", lit(0), fa(P, "count"), 1, [
            ir.If(bop(BO.EQ, loc("i", INT), lit(1)), [ir.Continue()]),
            ir.Assign(loc("acc"), bop(BO.ADD, loc("acc"), swz(UV, "x"))),
        ]),
        ir.Declare("j", INT, lit(0)),
        ir.While(bop(BO.LT, loc("j", INT), lit(3)), [ir.Assign(loc("j", INT), bop(BO.ADD, loc("j", INT), lit(1)))]),
        ir.If(bop(BO.GT, fa(P, "k"), lit(0.25)), [
            ir.Return(vec(V4, loc("acc"), conv(loc("j", INT), FLOAT), lit(0.0), lit(1.0))),
        ]),
        ir.Return(vec(V4, lit(0.0))),
    ]  # fmt: skip
    prog = program([frag(body)])
    text = function_text(emit_numpy(prog).text, "fs_body")
    assert "for i in sk.irange(0, params.count, 1):" in text
    assert "while j < 3:" in text and "if params.k > 0.25:" in text
    assert "_then" not in text and "sk.merge" not in text
    check_against_scalar(prog, "fs", lanes_uv(16))
    check_against_scalar(prog, "fs", lanes_uv(16), uniforms={"Params": {"k": 0.1, "count": 5}})


# ---------------------------------------------------------------------------------------------
# Divergent control flow


def test_divergent_if_else_merges_only_active_lanes():
    x = swz(UV, "x")
    body = [
        ir.Declare("a", FLOAT, lit(1.0)),
        ir.Declare("b", V2, UV),
        ir.If(bop(BO.GT, x, lit(0.5)), [
            ir.Assign(loc("a"), bop(BO.MUL, x, lit(3.0))),
            ir.If(bop(BO.LT, swz(UV, "y"), lit(0.2)), [ir.Assign(swz(loc("b", V2), "y"), lit(-1.0))]),
        ], [
            ir.Assign(loc("a"), bop(BO.SUB, lit(0.0), x)),
            ir.Assign(loc("b", V2), swz(loc("b", V2), "yx")),
        ]),
        ir.Return(vec(V4, loc("a"), loc("b", V2), lit(1.0))),
    ]  # fmt: skip
    check_against_scalar(program([frag(body)]), "fs", lanes_uv(64))


def test_loop_with_data_dependent_break_and_continue():
    # for i in range(v.n): if i == floor(uv.x * 4): continue; acc += ...; if acc > uv.y * 3: break
    i = loc("i", INT)
    body = [
        ir.Declare("acc", FLOAT, lit(0.0)),
        ir.Declare("last", INT, lit(-1)),
        ir.ForRange("i", lit(0), fa(VIN, "n"), 1, [
            ir.If(bop(BO.EQ, i, conv(bi("floor", bop(BO.MUL, swz(UV, "x"), lit(4.0))), INT)), [ir.Continue()]),
            ir.Assign(loc("acc"), bop(BO.ADD, loc("acc"), bop(BO.ADD, conv(i, FLOAT), lit(0.5)))),
            ir.Assign(loc("last", INT), i),
            ir.If(bop(BO.GT, loc("acc"), bop(BO.MUL, swz(UV, "y"), lit(3.0))), [ir.Break()]),
        ]),
        ir.Return(vec(V4, loc("acc"), conv(loc("last", INT), FLOAT), lit(0.0), lit(1.0))),
    ]  # fmt: skip
    prog = program([frag(body)])
    text = emit_numpy(prog).text
    assert "_cont" in text and "_loop" in text
    check_against_scalar(prog, "fs", lanes_uv(128, seed=1))


def test_while_with_data_dependent_condition_and_negative_step_range():
    x = loc("x")
    body = [
        ir.Declare("x", FLOAT, bop(BO.ADD, swz(UV, "x"), lit(1.0))),
        ir.Declare("steps", INT, lit(0)),
        ir.While(bop(BO.AND, bop(BO.LT, x, lit(20.0)), bop(BO.LT, loc("steps", INT), lit(50))), [
            ir.Assign(x, bop(BO.MUL, x, bop(BO.ADD, lit(1.1), swz(UV, "y")))),
            ir.Assign(loc("steps", INT), bop(BO.ADD, loc("steps", INT), lit(1))),
        ]),
        ir.Declare("down", INT, lit(0)),
        ir.ForRange("k", fa(VIN, "n"), lit(-2), -2, [
            ir.Assign(loc("down", INT), bop(BO.ADD, loc("down", INT), loc("k", INT))),
        ]),
        ir.Return(vec(V4, x, conv(loc("steps", INT), FLOAT), conv(loc("down", INT), FLOAT), lit(1.0))),
    ]  # fmt: skip
    check_against_scalar(program([frag(body)]), "fs", lanes_uv(128, seed=2, lo=0.0, hi=1.0))


def find_fn() -> ir.Function:
    """find(x, n): the first i in range(n) with (i + 1) * x > 1, with an early return inside the
    loop and a loop-carried value, or -(sum) if none."""
    i, x = loc("i", INT), loc("x")
    return fn("find", [("x", FLOAT), ("n", INT)], FLOAT, [
        ir.Declare("s", FLOAT, lit(0.0)),
        ir.ForRange("i", lit(0), loc("n", INT), 1, [
            ir.Assign(loc("s"), bop(BO.ADD, loc("s"), x)),
            ir.If(bop(BO.GT, bop(BO.MUL, conv(bop(BO.ADD, i, lit(1)), FLOAT), x), lit(1.0)), [
                ir.Return(bop(BO.ADD, conv(i, FLOAT), loc("s"))),
            ]),
        ]),
        ir.Return(bop(BO.SUB, lit(0.0), loc("s"))),
    ])  # fmt: skip


def test_early_return_inside_a_loop_in_a_helper_called_under_a_mask():
    body = [
        ir.Declare("r", FLOAT, lit(7.0)),
        ir.If(bop(BO.GT, swz(UV, "y"), lit(0.3)), [
            ir.Assign(loc("r"), call("find", swz(UV, "x"), fa(VIN, "n"))),
        ]),
        ir.Return(vec(V4, loc("r"), call("find", swz(UV, "y"), lit(3)), lit(0.0), lit(1.0))),
    ]  # fmt: skip
    prog = program([frag(body)], functions=[find_fn()])
    text = emit_numpy(prog).text
    assert "def find(x, n, *, _mask=None):" in text
    assert "find(v.uv[..., 0], v.n, _mask=_then" in text
    check_against_scalar(prog, "fs", lanes_uv(200, seed=3, lo=0.0, hi=1.2))


def test_helper_loop_only_runs_for_the_callers_lanes():
    # count(x) loops while x > 0 by x's own step: lanes with x <= 0 or step 0 would never end
    x = loc("x")
    count = fn("count", [("x", FLOAT)], INT, [
        ir.Declare("c", INT, lit(0)),
        ir.Declare("y", FLOAT, x),
        ir.While(bop(BO.GT, loc("y"), lit(0.0)), [
            ir.Assign(loc("y"), bop(BO.SUB, loc("y"), bop(BO.MUL, x, lit(0.25)))),
            ir.Assign(loc("c", INT), bop(BO.ADD, loc("c", INT), lit(1))),
        ]),
        ir.Return(loc("c", INT)),
    ])  # fmt: skip
    body = [
        ir.Declare("c", INT, lit(-1)),
        ir.If(bop(BO.GT, swz(UV, "x"), lit(0.0)), [ir.Assign(loc("c", INT), call("count", swz(UV, "x"), t=INT))]),
        ir.Return(vec(V4, conv(loc("c", INT), FLOAT))),
    ]
    uv = lanes_uv(64, seed=4)
    uv["uv"][::3, 0] = 0.0  # x = 0: infinite for an unmasked lane
    check_against_scalar(program([frag(body)], functions=[count]), "fs", uv)


def test_discard_and_returns():
    x, y = swz(UV, "x"), swz(UV, "y")
    body = [
        ir.If(bop(BO.LT, x, lit(0.0)), [ir.Return(vec(V4, lit(1.0), lit(0.0), lit(0.0), lit(1.0)))]),
        ir.ForRange("i", lit(0), lit(4), 1, [
            ir.If(bop(BO.GT, bop(BO.MUL, y, conv(loc("i", INT), FLOAT)), lit(2.5)), [ir.Discard()]),
        ]),
        ir.If(bop(BO.GT, x, lit(1.0)), [ir.If(bop(BO.GT, y, lit(0.5)), [ir.Discard()], [ir.Return(vec(V4, y))])]),
        ir.Return(vec(V4, x)),
    ]  # fmt: skip
    prog = program([frag(body)])
    out = check_against_scalar(prog, "fs", lanes_uv(256, seed=5, lo=-0.5, hi=1.5))
    assert out["discarded"].dtype == np.bool_ and out["discarded"].any() and not out["discarded"].all()


def test_nested_loops_inner_break_outer_continue():
    i, j = loc("i", INT), loc("j", INT)
    body = [
        ir.Declare("acc", FLOAT, lit(0.0)),
        ir.ForRange("i", lit(0), lit(5), 1, [
            ir.If(bop(BO.EQ, bop(BO.FLOOR_MOD, bop(BO.ADD, i, fa(VIN, "n")), lit(3)), lit(0)), [ir.Continue()]),
            ir.ForRange("j", lit(0), fa(VIN, "n"), 1, [
                ir.If(bop(BO.GT, conv(bop(BO.MUL, i, j), FLOAT), bop(BO.MUL, swz(UV, "x"), lit(8.0))), [ir.Break()]),
                ir.Assign(loc("acc"), bop(BO.ADD, loc("acc"), conv(j, FLOAT))),
            ]),
            ir.If(bop(BO.GT, loc("acc"), lit(20.0)), [ir.Break()]),
        ]),
        ir.Return(vec(V4, loc("acc"))),
    ]  # fmt: skip
    check_against_scalar(program([frag(body)]), "fs", lanes_uv(200, seed=6))


def test_struct_swizzle_index_and_matrix_updates_under_masks():
    S = StructType("S", (Field("p", V3), Field("m", M2), Field("k", INT)))
    s = loc("s", S)
    idx = conv(bi("floor", bop(BO.MUL, swz(UV, "y"), lit(3.0))), INT)
    body = [
        ir.Declare("s", S, None),
        ir.Assign(fa(s, "m"), vec(M2, lit(1.0))),
        ir.If(bop(BO.GT, swz(UV, "x"), lit(0.5)), [
            ir.Assign(swz(fa(s, "p"), "zx"), UV),
            ir.Assign(ir.Index(fa(s, "p"), idx, FLOAT), lit(9.0)),
            ir.Assign(ir.Index(fa(s, "m"), lit(1), V2), vec(V2, swz(UV, "y"), lit(5.0))),
            ir.Assign(ir.Swizzle(ir.Index(fa(s, "m"), bop(BO.FLOOR_MOD, idx, lit(2)), V2), (1,), FLOAT), lit(-3.0)),
            ir.Assign(fa(s, "k"), bop(BO.ADD, idx, lit(10))),
        ]),
        ir.Declare("q", V2, bop(BO.MATMUL, fa(s, "m"), UV, V2)),
        ir.Return(vec(V4, fa(s, "p"), bop(BO.ADD, swz(loc("q", V2), "x"), conv(fa(s, "k"), FLOAT)))),
    ]  # fmt: skip
    check_against_scalar(program([frag(body)], structs=[V2F, PARAMS_T, S]), "fs", lanes_uv(100, seed=7), rtol=1e-6)


def test_select_on_vectors_and_structs_and_vector_equality():
    S = StructType("S2", (Field("a", FLOAT), Field("b", V2)))
    c = bop(BO.GT, swz(UV, "x"), swz(UV, "y"))
    sa = vec(S, lit(1.0), UV)
    sb = vec(S, swz(UV, "y"), swz(UV, "yx"))
    body = [
        ir.Declare("t", S, ir.Select(c, sa, sb, S)),
        ir.Declare("w", V2, ir.Select(bop(BO.LT, swz(UV, "x"), lit(0.5)), UV, vec(V2, lit(0.0)), V2)),
        ir.Declare("same", BOOL, bop(BO.EQ, fa(loc("t", S), "b"), UV)),
        ir.Declare("diff", BOOL, bop(BO.NE, vec(V2, swz(UV, "x")), UV)),
        ir.Return(vec(V4, fa(loc("t", S), "a"), swz(loc("w", V2), "x"), conv(loc("same", BOOL), FLOAT),
                      conv(loc("diff", BOOL), FLOAT))),
    ]  # fmt: skip
    uv = lanes_uv(64, seed=8)
    uv["uv"][:8, 1] = uv["uv"][:8, 0]
    check_against_scalar(program([frag(body)], structs=[V2F, PARAMS_T, S]), "fs", uv)


# ---------------------------------------------------------------------------------------------
# Integer semantics


AB = StructType("AB", (Field("a", INT), Field("b", INT)), StructKind.ATTRIBUTES)
AB_IN = ir.StageInput("c", AB)
A_, B_ = fa(AB_IN, "a"), fa(AB_IN, "b")


def run_ints(exprs: list, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A vertex entry over int attributes a, b whose (flat) int varying `r` is `exprs`,
    checked lane by lane against the scalar reference; returns r as (N, len(exprs))."""
    rt = Vector(Kind.INT, len(exprs))
    out_t = StructType("ABOut", (Field("position", V4, "position"), Field("r", rt)), StructKind.VARYINGS)
    ret = ir.Return(vec(out_t, vec(V4, lit(0.0)), vec(rt, *exprs)))
    entry = ir.EntryPoint("k", ir.Stage.VERTEX, AB_IN, out_t, [ret], [], [], [])
    out = check_against_scalar(
        program([entry], structs=[AB, out_t], uniforms=()), "k", {"a": a[:, None], "b": b[:, None]}
    )
    assert out["r"].dtype == np.int32
    return out["r"]


def test_int_floor_division_and_modulo_signs():
    a = np.array([7, -7, 7, -7, 0, -1, 6, -(2**31)], np.int32)
    b = np.array([2, 2, -2, -2, 3, 5, -3, 7], np.int32)
    out = run_ints([bop(BO.FLOOR_DIV, A_, B_), bop(BO.FLOOR_MOD, A_, B_)], a, b)
    np.testing.assert_array_equal(out[:, 0], [x // y for x, y in zip(a.tolist(), b.tolist(), strict=True)])
    np.testing.assert_array_equal(out[:, 1], [x % y for x, y in zip(a.tolist(), b.tolist(), strict=True)])


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(-(2**31), 2**31 - 1)), min_size=4, max_size=12))
def test_int_arithmetic_wraps_at_32_bits(pairs):
    a = np.array([p[0] for p in pairs], np.int32)
    b = np.array([p[1] for p in pairs], np.int32)
    exprs = [bop(BO.MUL, A_, B_), bop(BO.ADD, A_, B_), bop(BO.SUB, bop(BO.SHL, A_, lit(3)), B_),
             ir.Unary(ir.UnaryOp.NEG, A_, INT)]  # fmt: skip
    out = run_ints(exprs, a, b)
    w = lambda v: (v + 2**31) % 2**32 - 2**31  # noqa: E731
    aa, bb = a.tolist(), b.tolist()
    np.testing.assert_array_equal(out[:, 0], [w(x * y) for x, y in zip(aa, bb, strict=True)])
    np.testing.assert_array_equal(out[:, 1], [w(x + y) for x, y in zip(aa, bb, strict=True)])
    np.testing.assert_array_equal(out[:, 2], [w((x << 3) - y) for x, y in zip(aa, bb, strict=True)])
    np.testing.assert_array_equal(out[:, 3], [w(-x) for x in aa])


def test_uint_and_bit_operations_and_conversions():
    ab = StructType(
        "UV1", (Field("position", V4, "position"), Field("u", UINT), Field("f", FLOAT)), StructKind.VARYINGS
    )
    inp = ir.StageInput("c", ab)
    u, f = fa(inp, "u"), fa(inp, "f")
    body = [
        ir.Declare("x", UINT, bop(BO.SUB, u, lit(3, UINT))),  # wraps below 0
        ir.Declare("y", UINT, bop(BO.SHR, bop(BO.BIT_XOR, loc("x", UINT), lit(0xFFFF, UINT)), lit(4, UINT))),
        ir.Declare("z", INT, conv(f, INT)),  # truncates toward zero
        ir.Declare("nz", BOOL, conv(f, BOOL)),
        ir.Declare("nb", INT, ir.Unary(ir.UnaryOp.BIT_NOT, loc("z", INT), INT)),
        ir.Return(vec(V4, conv(loc("y", UINT), FLOAT), conv(loc("z", INT), FLOAT), conv(loc("nz", BOOL), FLOAT),
                      conv(loc("nb", INT), FLOAT))),
    ]  # fmt: skip
    entry = ir.EntryPoint("f", ir.Stage.FRAGMENT, inp, V4, body, [], [], [])
    inputs = {
        "u": np.array([[0], [1], [5], [2**32 - 1]], np.uint32),
        "f": np.array([[-1.7], [0.0], [2.9], [-0.2]], F32),
    }
    out = check_against_scalar(program([entry], structs=[ab], uniforms=()), "f", inputs)["color"]
    np.testing.assert_array_equal(out[:, 1], [-1, 0, 2, 0])
    np.testing.assert_array_equal(out[:, 2], [1, 0, 1, 1])


CS = StructType(
    "CS",
    (Field("gid", UV3, "global_invocation_id"), Field("lid", UV3, "local_invocation_id"),
     Field("idx", UINT, "local_invocation_index")),
    StructKind.ATTRIBUTES,
)  # fmt: skip


def test_compute_entry_grid_and_builtins():
    c = ir.StageInput("c", CS)
    gid = fa(c, "gid")
    ret = vec(Vector(Kind.UINT, 2), bop(BO.ADD, swz(gid, "x"), bop(BO.MUL, swz(gid, "y"), lit(10, UINT))), fa(c, "idx"))
    entry = ir.EntryPoint("k", ir.Stage.COMPUTE, c, Vector(Kind.UINT, 2), [ir.Return(ret)], [], [], [], (2, 2, 1))
    mod = load_module(emit_numpy(program([entry], structs=[CS], uniforms=())), "cs")
    out = run_numpy(mod, "k", grid=(4, 2, 1))["value"]
    assert out.shape == (1, 2, 4, 2) and out.dtype == np.uint32
    np.testing.assert_array_equal(out[0, :, :, 0], [[0, 1, 2, 3], [10, 11, 12, 13]])
    np.testing.assert_array_equal(out[0, :, :, 1], [[0, 1, 0, 1], [2, 3, 2, 3]])
    with pytest.raises(ShaderInputError, match="multiple of the workgroup size"):
        run_numpy(mod, "k", grid=(3, 2, 1))


# ---------------------------------------------------------------------------------------------
# Random programs against the scalar reference


class _Gen:
    """Random structured programs: nested ifs, loops with data-dependent break / continue,
    early returns, a helper called under a mask, discard."""

    def __init__(self, rng: random.Random):
        self.r = rng
        self.n = 0

    def name(self, base: str) -> str:
        self.n += 1
        return f"{base}{self.n}"

    def fexpr(self, vars_: list, depth: int = 0):
        r = self.r.random()
        if depth >= 2 or r < 0.3:
            return loc(self.r.choice(vars_)) if self.r.random() < 0.75 else lit(round(self.r.uniform(-2, 2), 2))
        k = self.r.randrange(7)
        a, b = self.fexpr(vars_, depth + 1), self.fexpr(vars_, depth + 1)
        if k == 0:
            return bop(BO.ADD, a, b)
        if k == 1:
            return bop(BO.SUB, a, b)
        if k == 2:
            return bop(BO.MUL, a, lit(round(self.r.uniform(-1.5, 1.5), 2)))
        if k == 3:
            return bi(self.r.choice(["min", "max"]), a, b)
        if k == 4:
            return bi("abs", a)
        if k == 5:
            return bop(BO.FLOOR_MOD, a, lit(1.5))
        return ir.Select(self.cond(vars_, depth + 1), a, b, FLOAT)

    def cond(self, vars_: list, depth: int = 0):
        c = bop(self.r.choice([BO.LT, BO.GT, BO.LE, BO.GE]), self.fexpr(vars_, depth + 1), self.fexpr(vars_, depth + 1))
        if depth < 1 and self.r.random() < 0.25:
            return bop(self.r.choice([BO.AND, BO.OR]), c, self.cond(vars_, depth + 1))
        return c

    def stmts(self, vars_: list, targets: list, depth: int, in_loop: bool, can_return: bool, count: int = 3):
        out = []
        for _ in range(self.r.randint(1, count)):
            k = self.r.random()
            if k < 0.4 or depth >= 3:
                out.append(ir.Assign(loc(self.r.choice(targets)), self.fexpr(vars_)))
            elif k < 0.6:
                orelse = self.stmts(vars_, targets, depth + 1, in_loop, can_return, 2) if self.r.random() < 0.5 else []
                out.append(
                    ir.If(self.cond(vars_), self.stmts(vars_, targets, depth + 1, in_loop, can_return, 2), orelse)
                )
            elif k < 0.72:
                i = self.name("i")
                stop = loc("n", INT) if self.r.random() < 0.5 else lit(self.r.randint(0, 5))
                body = self.stmts(vars_ + [i + "f"], targets, depth + 1, True, can_return, 3)
                body.insert(0, ir.Declare(i + "f", FLOAT, conv(loc(i, INT), FLOAT)))
                out.append(ir.ForRange(i, lit(self.r.randint(-1, 1)), stop, 1, body))
            elif k < 0.8:
                w = self.name("w")
                out.append(ir.Declare(w, INT, lit(0)))
                guard = bop(BO.LT, loc(w, INT), lit(6))
                body = [ir.Assign(loc(w, INT), bop(BO.ADD, loc(w, INT), lit(1)))]
                body += self.stmts(vars_, targets, depth + 1, True, can_return, 2)
                out.append(ir.While(bop(BO.AND, guard, self.cond(vars_)), body))
            elif in_loop and k < 0.9:
                out.append(ir.If(self.cond(vars_), [self.r.choice([ir.Break(), ir.Continue()])]))
            elif can_return:
                out.append(ir.If(self.cond(vars_), [ir.Return(self.fexpr(vars_))]))
        return out

    def program(self) -> ir.Program:
        vars_ = ["x", "y", "a", "b"]
        h_body = [ir.Declare("a", FLOAT, loc("x")), ir.Declare("b", FLOAT, loc("y"))]
        h_body += self.stmts(vars_, ["a", "b"], 0, False, True, 4)
        h_body.append(ir.Return(bop(BO.ADD, loc("a"), loc("b"))))
        helper = fn("h", [("x", FLOAT), ("y", FLOAT), ("n", INT)], FLOAT, h_body)
        u, v = swz(UV, "x"), swz(UV, "y")
        e_vars = ["x", "y", "a", "b"]
        body = [
            ir.Declare("x", FLOAT, u),
            ir.Declare("y", FLOAT, v),
            ir.Declare("n", INT, fa(VIN, "n")),
            ir.Declare("a", FLOAT, lit(0.0)),
            ir.Declare("b", FLOAT, lit(1.0)),
            ir.If(self.cond(e_vars), [ir.Assign(loc("a"), call("h", loc("x"), loc("y"), loc("n", INT)))],
                  [ir.Assign(loc("a"), call("h", loc("y"), loc("x"), lit(2)))]),
        ]  # fmt: skip
        body += self.stmts(e_vars, ["a", "b"], 1, False, False, 3)
        if self.r.random() < 0.4:
            body.append(ir.If(self.cond(e_vars), [ir.Discard()]))
        if self.r.random() < 0.5:
            body.append(ir.If(self.cond(e_vars), [ir.Return(vec(V4, loc("b")))]))
        body.append(ir.Return(vec(V4, loc("a"), loc("b"), call("h", loc("b"), loc("a"), loc("n", INT)), lit(1.0))))
        return program([frag(body)], functions=[helper])


@pytest.mark.parametrize("compact", [False, True], ids=["plain", "compacting"])
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=124269)  # a table hoisted before a compacting loop is gathered with its lanes
def test_random_programs_match_the_scalar_reference(compact, seed):
    prog = _Gen(random.Random(seed)).program()
    with min_lanes(1 if compact else sk.LoopLanes.MIN_LANES):  # 1: loops compact at every chance
        check_against_scalar(prog, "fs", lanes_uv(48, seed=seed % 1000, lo=-1.0, hi=2.0))


@contextlib.contextmanager
def min_lanes(n: int):
    """Loops compact to their active lanes from `n` lanes on (`LoopLanes.MIN_LANES`)."""
    saved = sk.LoopLanes.MIN_LANES
    sk.LoopLanes.MIN_LANES = n
    try:
        yield
    finally:
        sk.LoopLanes.MIN_LANES = saved


# ---------------------------------------------------------------------------------------------
# Textures, derivatives and fragment position through emitted code

TEX = ir.Texture("t", "linear", "repeat", 0, 1, 1, 2)
TREF = ir.TextureRef("t", TEXTURE)


def test_texture_builtins_in_emitted_code():
    body = [
        ir.Declare("a", FLOAT, swz(bi("sample_lod", TREF, UV, lit(1.0), t=V4), "g")),
        ir.Declare("s", IV2, bi("texture_size", TREF, lit(1), t=IV2)),
        ir.Declare("f", V4, bi("texel_fetch", TREF, vec(IV2, lit(1), lit(2)), lit(0), t=V4)),
        ir.Return(vec(V4, loc("a"), conv(swz(loc("s", IV2), "x"), FLOAT), swz(loc("f", V4), "xw"))),
    ]
    entry = ir.EntryPoint("fs", ir.Stage.FRAGMENT, VIN, V4, body, [], ["t"], [])
    prog = program([entry], textures=[TEX], uniforms=())
    text = emit_numpy(prog).text
    assert 'sk.sample_lod(t, v.uv, 1.0, swizzle="g")' in text
    img = np.random.default_rng(9).random((8, 4, 2), dtype=F32)
    out = check_against_scalar(prog, "fs", lanes_uv(40, seed=9, lo=-2, hi=3), textures={"t": img})["color"]
    np.testing.assert_array_equal(out[:, 1], 2)  # level 1 of a 4-wide texture
    np.testing.assert_array_equal(out[:, 2:], np.tile([img[2, 1, 0], 1.0], (40, 1)))


def test_derivatives_and_position_on_a_grid():
    pos = fa(VIN, "position")
    body = [
        ir.Declare("d", V2, bi("dpdx", UV)),
        ir.Return(vec(V4, swz(pos, "xy"), swz(loc("d", V2), "x"), swz(bi("fwidth", UV), "y"))),
    ]
    prog = program([frag(body)])
    mod = load_module(emit_numpy(prog), "deriv")
    h, w = 4, 6
    y, x = np.mgrid[0:h, 0:w].astype(F32)
    uvs = np.stack([x * x / 10, y / 4], axis=-1)
    out = run_numpy(mod, "fs", {"uv": uvs, "n": np.zeros((h, w, 1), np.int32)})["color"]
    assert out.shape == (h, w, 4)
    np.testing.assert_array_equal(out[..., 0], x + 0.5)
    np.testing.assert_array_equal(out[..., 1], y + 0.5)
    np.testing.assert_allclose(out[0, :, 2], np.array([1, 1, 5, 5, 9, 9]) / 10, rtol=1e-6)
    np.testing.assert_allclose(out[..., 3], 0.25)
    flat = run_numpy(mod, "fs", {"uv": uvs.reshape(-1, 2), "n": np.zeros((h * w, 1), np.int32)})["color"]
    np.testing.assert_array_equal(flat[:, 2:], 0)  # flat lanes: no derivatives
    np.testing.assert_array_equal(flat[:, 0], np.arange(h * w) + 0.5)


# ---------------------------------------------------------------------------------------------
# The module, the runner, errors


def simple_program() -> ir.Program:
    body = [ir.Return(vec(V4, UV, bop(BO.MUL, fa(P, "k"), conv(fa(VIN, "n"), FLOAT)), lit(1.0)))]
    return program([frag(body)])


def test_module_is_importable_on_its_own(tmp_path):
    text = emit_numpy(simple_program()).text
    path = tmp_path / "effect_numpy.py"
    path.write_text(text)
    import importlib.util

    spec = importlib.util.spec_from_file_location("effect_numpy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    out = mod.fs(uv=np.zeros((3, 2), F32), n=np.ones(3, np.int32), params={"k": 2.0})
    np.testing.assert_array_equal(out["color"], [[0, 0, 2, 1]] * 3)
    assert set(mod.ENTRY_POINTS["fs"]) >= {"stage", "inputs", "outputs", "uniforms", "textures"}
    assert mod.ENTRY_POINTS["fs"]["inputs"]["uv"] == {"type": "vec2", "kind": "float", "shape": (2,), "required": True}
    # per-field uniform keywords work too
    assert mod.fs(uv=np.zeros((1, 2), F32), n=np.ones(1, np.int32), k=3.0)["color"][0, 2] == 3.0


def test_tracebacks_show_the_generated_source():
    em = emit_numpy(simple_program())
    mod = load_module(em, "tb")
    filename = mod.fs_body.__code__.co_filename
    assert linecache.getline(filename, 1).startswith('"""NumPy reference module')
    try:
        mod.fs_body(None, params=None)
    except AttributeError:
        tb = traceback.format_exc()
    assert "return sk.vec4(v.uv" in tb and filename in tb
    line = mod.fs_body.__code__.co_firstlineno
    assert em.span_of_line(line) is not None


def test_runner_validates_inputs():
    mod = load_module(emit_numpy(simple_program()), "val")
    n = np.zeros((4, 1), np.int32)
    with pytest.raises(ShaderInputError, match="no stage input 'uvv'"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 2), F32), "uvv": 1, "n": n})
    with pytest.raises(ShaderInputError, match="missing stage input 'uv'"):
        run_numpy(mod, "fs", {"n": n})
    with pytest.raises(ShaderInputError, match=r"expected shape \(N, 2\) or \(H, W, 2\), got \(4, 3\)"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 3), F32), "n": n})
    with pytest.raises(ShaderInputError, match="float components"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 2), np.int64), "n": n})
    with pytest.raises(ShaderInputError, match="does not match"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 2), F32), "n": np.zeros((5, 1), np.int32)})
    with pytest.raises(ShaderInputError, match="reads no uniform 'kk'"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 2), F32), "n": n}, {"kk": 1.0})
    with pytest.raises(ShaderInputError, match="expected shape"):
        run_numpy(mod, "fs", {"uv": np.zeros((4, 2), F32), "n": n}, {"k": np.ones(4)})  # never per lane
    with pytest.raises(ShaderInputError, match="no entry point"):
        run_numpy(mod, "vs", {})
    assert issubclass(ShaderInputError, ValueError)
    # grids flatten and come back; scalars may carry k = 1 or not; nested uniform dicts work
    out = run_numpy(mod, "fs", {"uv": np.ones((2, 3, 2), F32), "n": np.ones((2, 3), np.int32)}, {"Params": {"k": 4.0}})
    assert out["color"].shape == (2, 3, 4) and out["color"][1, 2, 2] == 4.0


def test_matrix_uniforms_are_math_matrices_at_the_runner():
    body = [ir.Return(vec(V4, bop(BO.MATMUL, fa(P, "m"), UV, V2), swz(ir.Index(fa(P, "m"), lit(1), V2), "xy")))]
    mod = load_module(emit_numpy(program([frag(body)])), "mat")
    inputs = {"uv": np.array([[1.0, 0.0], [0.0, 1.0]], F32), "n": np.zeros((2, 1), np.int32)}
    m = np.array([[1.0, 2.0], [3.0, 4.0]], F32)  # rows (1, 2) and (3, 4)
    out = run_numpy(mod, "fs", inputs, {"m": m})["color"]
    np.testing.assert_array_equal(out[:, :2], [m @ [1, 0], m @ [0, 1]])
    np.testing.assert_array_equal(out[0, 2:], m[:, 1])  # m[1] is column 1
    # the declared default ((1, 2), (3, 4)) is IR form: columns (1, 2) and (3, 4)
    out = run_numpy(mod, "fs", inputs)["color"]
    np.testing.assert_array_equal(out[0, :2], [1, 2])


def test_vertex_entry_outputs_every_varying():
    A = StructType("A", (Field("pos", V2),), StructKind.ATTRIBUTES)
    VO = StructType("VO", (Field("position", V4, "position"), Field("uv", V2), Field("s", FLOAT)), StructKind.VARYINGS)
    a = ir.StageInput("a", A)
    pos = fa(a, "pos")
    ret = vec(VO, vec(V4, pos, lit(0.0), lit(1.0)), bop(BO.ADD, bop(BO.MUL, pos, lit(0.5)), lit(0.5)), lit(2.0))
    entry = ir.EntryPoint("vs", ir.Stage.VERTEX, a, VO, [ir.Return(ret)], [], [], [])
    prog = program([entry], structs=[A, VO], uniforms=())
    out = check_against_scalar(prog, "vs", {"pos": np.array([[-1, -1], [1, 1], [0, 1]], F32)})
    assert set(out) == {"position", "uv", "s"}
    assert out["s"].shape == (3, 1) and out["s"].dtype == np.float32  # uniform value broadcast to every lane
    np.testing.assert_array_equal(out["uv"][1], [1, 1])


def test_a_resource_named_like_a_stage_input_gets_its_own_keyword():
    t = ir.Texture("uv", "nearest", "clamp", 0, 1, 1, 2)
    body = [ir.Return(bi("sample_lod", ir.TextureRef("uv", TEXTURE), UV, lit(0.0), t=V4))]
    entry = ir.EntryPoint("fs", ir.Stage.FRAGMENT, VIN, V4, body, [], ["uv"], [])
    mod = load_module(emit_numpy(program([entry], textures=[t], uniforms=())), "clash")
    assert "uv_" in mod.ENTRY_POINTS["fs"]["textures"]
    img = np.arange(4, dtype=F32).reshape(1, 4, 1)
    inputs = {"uv": np.array([[0.6, 0.5]], F32), "n": np.zeros((1, 1), np.int32)}
    out = run_numpy(mod, "fs", inputs, textures={"uv": img})  # by texture name too
    np.testing.assert_array_equal(out["color"], [[2, 0, 0, 1]])
    assert mod.fs(uv=inputs["uv"], n=inputs["n"][:, 0], uv_=img)["color"][0, 0] == 2


def test_a_stage_input_named_like_the_module_is_a_diagnostic():
    from shaderkit.diagnostics import ShaderkitError

    vin = StructType("VS", (Field("position", V4, "position"), Field("np", FLOAT)), StructKind.VARYINGS)
    entry = ir.EntryPoint(
        "fs", ir.Stage.FRAGMENT, ir.StageInput("v", vin), V4, [ir.Return(vec(V4, lit(0.0)))], [], [], []
    )
    with pytest.raises(ShaderkitError) as err:
        emit_numpy(program([entry], structs=[vin], uniforms=()))
    assert err.value.diagnostics[0].code == "E080"


def test_names_that_collide_with_the_module_are_renamed():
    body = [
        ir.Declare("np", FLOAT, swz(UV, "x")),
        ir.Declare("_done", FLOAT, lit(2.0)),
        ir.If(bop(BO.GT, loc("np"), lit(0.5)), [ir.Return(vec(V4, loc("np")))]),
        ir.Return(vec(V4, loc("_done"))),
    ]
    prog = program([frag(body)], functions=[fn("sk", [("x", FLOAT)], FLOAT, [ir.Return(loc("x"))])])
    check_against_scalar(prog, "fs", lanes_uv(16))


# ---------------------------------------------------------------------------------------------
# Effects compiled from source (the front end)


def _compile(text: str, path: str = "effect.py", options: dict | None = None) -> ir.Program:
    compiler = pytest.importorskip("shaderkit.compiler")
    return compiler.compile_source(text, path, options)


# LANGUAGE.md's CRT example, one of the golden inputs (its NumPy module: tests/out/numpy/crt.numpy.py).
CRT = (Path(__file__).parent / "in" / "crt.py").read_text(encoding="utf-8")


@pytest.mark.parametrize("curved", [True, False])
def test_crt_example_from_the_language_page(curved):
    prog = _compile(CRT, "crt.py", {"CURVED": curved})
    rng = np.random.default_rng(11)
    screen = rng.random((24, 32, 3), dtype=F32)
    uv = rng.random((300, 2), dtype=F32) * 1.2 - 0.1
    out = check_against_scalar(prog, "crt", {"uv": uv}, textures={"screen": screen})["color"]
    outside = (uv < 0).any(-1) | (uv > 1).any(-1)
    if not curved:
        np.testing.assert_array_equal(out[outside], [[0, 0, 0, 1]] * int(outside.sum()))
    mod = load_module(emit_numpy(prog), "crt")
    vs = run_numpy(mod, "fullscreen", {"pos": np.array([[-1, -1], [1, 1]], F32)})
    np.testing.assert_array_equal(vs["uv"], [[0, 0], [1, 1]])
    np.testing.assert_array_equal(vs["position"], [[-1, -1, 0, 1], [1, 1, 0, 1]])
    # a grid run: (H, W, 2) uv in, (H, W, 4) out
    grid = run_numpy(mod, "crt", {"uv": uv[:256].reshape(16, 16, 2)}, textures={"screen": screen})
    np.testing.assert_array_equal(grid["color"].reshape(-1, 4), out[:256])


def test_the_longest_operator_chain_imports_at_the_default_recursion_limit(tmp_path):
    chain = " + ".join(["v.uv.x"] * 2000)  # the front end's limit
    src = (
        "from shaderkit.lang import *\n"
        "class V2F(Varyings):\n    position: vec4 = builtin.position\n    uv: vec2\n"
        f"@fragment\ndef fs(v: V2F) -> vec4:\n    a = {chain}\n    return vec4(a)\n"
    )
    (tmp_path / "chain_numpy.py").write_text(emit_numpy(_compile(src, "chain.py")).text)
    code = "import chain_numpy, numpy as np; print(chain_numpy.fs(uv=np.ones((1, 2), np.float32))['color'][0, 0])"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "2000.0"


def library_effects() -> list[Path]:
    return sorted(p for p in (ROOT / "library").glob("*.py") if not p.name.startswith("_"))


def _random_input(spec: dict, lead: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    shape = lead + tuple(spec["shape"] or (1,))
    if spec["kind"] == "float":
        return (rng.random(shape) * 2 - 0.5).astype(F32)
    if spec["kind"] == "int":
        return rng.integers(-3, 8, shape).astype(np.int32)
    if spec["kind"] == "uint":
        return rng.integers(0, 8, shape).astype(np.uint32)
    return rng.random(shape) > 0.5


@pytest.mark.parametrize("path", library_effects(), ids=lambda p: p.stem)
def test_library_effects_run_and_match_the_scalar_reference(path):
    """Every library effect (every option variant, up to 12): the module loads, every entry
    runs on a grid, outputs have exact dtypes, and flat lanes match the scalar reference."""
    api = pytest.importorskip("shaderkit.api")
    compiler = pytest.importorskip("shaderkit.compiler")
    text = path.read_text()
    modules = compiler.load_modules(text, str(path), None)
    space = api.option_space(compiler.option_decls(modules))
    rng = np.random.default_rng(len(path.stem))
    for opts in space[:12]:
        prog = compiler.check_program(modules, opts)
        mod = load_module(emit_numpy(prog), prog.effect)
        for e in prog.entry_points:
            meta = mod.ENTRY_POINTS[e.name]
            texs = {k: rng.random((16, 8, 4), dtype=F32) for k in meta["textures"]}
            if e.stage is ir.Stage.COMPUTE:
                out = run_numpy(mod, e.name, {}, {}, texs, grid=(4, 2, 1))
                assert out["value"].dtype != np.float64
                continue
            specs = {k: s for k, s in meta["inputs"].items() if s.get("required")}
            grid_in = {k: _random_input(s, (6, 8), rng) for k, s in specs.items()}
            out = run_numpy(mod, e.name, grid_in, {}, texs, grid=(6, 8) if not grid_in else None)
            for k, v in out.items():
                assert v.shape[:2] == (6, 8), (e.name, k, v.shape)
                assert v.dtype in (np.float32, np.int32, np.uint32, np.bool_), (e.name, k, v.dtype)
            if specs:
                flat = {k: v.reshape(48, *v.shape[2:])[:12] for k, v in grid_in.items()}
                check_against_scalar(prog, e.name, flat, textures=texs, rtol=2e-5)


# ---------------------------------------------------------------------------------------------
# Performance: 32-layer parallax occlusion loop vs the same algorithm in hand-written NumPy


def _pom_program(layers: int = 32) -> ir.Program:
    VV = StructType("PV", (Field("position", V4, "position"), Field("uv", V2), Field("view", V3)), StructKind.VARYINGS)
    PT = StructType("PP", (Field("scale", FLOAT),), StructKind.UNIFORMS)
    blk = ir.UniformBlock("PP", "params", [ir.UniformField("scale", FLOAT, 0.05, 0, 0)], 0, 16, 16, PT)
    tex = ir.Texture("height", "linear", "repeat", 0, 1, 1, 2)
    v = ir.StageInput("v", VV)
    pp = ir.UniformRef("PP", PT)
    t = ir.TextureRef("height", TEXTURE)

    def depth_at(x):
        return bop(BO.SUB, lit(1.0), swz(bi("sample_lod", t, x, lit(0.0), t=V4), "x"))

    view, uv, d, h = loc("view", V3), loc("uv", V2), loc("depth"), loc("h")
    body = [
        ir.Declare("view", V3, bi("normalize", fa(v, "view"))),
        ir.Declare("delta", V2, bop(BO.DIV, bop(BO.MUL, bop(BO.DIV, swz(view, "xy"), swz(view, "z")), fa(pp, "scale")),
                                    lit(float(layers)))),
        ir.Declare("uv", V2, fa(v, "uv")),
        ir.Declare("depth", FLOAT, lit(0.0)),
        ir.Declare("h", FLOAT, depth_at(uv)),
        ir.ForRange("i", lit(0), lit(layers), 1, [
            ir.If(bop(BO.GE, d, h), [ir.Break()]),
            ir.Assign(uv, bop(BO.SUB, uv, loc("delta", V2))),
            ir.Assign(d, bop(BO.ADD, d, lit(1.0 / layers))),
            ir.Assign(h, depth_at(uv)),
        ]),
        ir.Return(vec(V4, uv, d, lit(1.0))),
    ]  # fmt: skip
    e = ir.EntryPoint("pom", ir.Stage.FRAGMENT, v, V4, body, ["PP"], ["height"], [])
    return ir.Program("pom", "pom.py", {}, [VV, PT], [blk], [tex], [], [e], ir.RenderState(), {})


def _pom_by_hand(uv: np.ndarray, view: np.ndarray, hmap: np.ndarray, scale: float, layers: int = 32):
    """What a careful NumPy programmer writes: bilinear repeat sampling with `take`, and the
    march continuing on the lanes still above the height field only."""
    H, W = hmap.shape
    flat = hmap.reshape(-1)

    def bilinear(p):
        x = p[:, 0] * F32(W) - F32(0.5)
        y = p[:, 1] * F32(H) - F32(0.5)
        x0, y0 = np.floor(x), np.floor(y)
        fx, fy = x - x0, y - y0
        x0, y0 = x0.astype(np.intp), y0.astype(np.intp)
        x1, y1 = (x0 + 1) & (W - 1), ((y0 + 1) & (H - 1)) * W
        x0, y0 = x0 & (W - 1), (y0 & (H - 1)) * W
        t00, t01, t10, t11 = flat.take(y0 + x0), flat.take(y0 + x1), flat.take(y1 + x0), flat.take(y1 + x1)
        top = t00 + (t01 - t00) * fx
        bot = t10 + (t11 - t10) * fx
        return top + (bot - top) * fy

    view = view / np.sqrt((view * view).sum(-1, keepdims=True))
    delta = view[:, :2] / view[:, 2:3] * F32(scale) / F32(layers)
    out_uv, out_d = uv.copy(), np.zeros(len(uv), F32)
    idx = np.arange(len(uv))
    cuv, cd, cdelta = uv, out_d.copy(), delta
    ch = F32(1) - bilinear(cuv)
    step = F32(1.0 / layers)
    for _ in range(layers):
        act = ~(cd >= ch)
        if not act.all():
            done = ~act
            out_uv[idx[done]], out_d[idx[done]] = cuv[done], cd[done]
            idx, cuv, cd, ch, cdelta = idx[act], cuv[act], cd[act], ch[act], cdelta[act]
        if not len(idx):
            break
        cuv = cuv - cdelta
        cd = cd + step
        ch = F32(1) - bilinear(cuv)
    out_uv[idx], out_d[idx] = cuv, cd
    return out_uv, out_d


def _pom_inputs(size: int):
    rng = np.random.default_rng(1)
    a = np.arange(256)
    hmap = (0.5 + 0.5 * np.sin(a[:, None] * 0.05) * np.cos(a[None, :] * 0.07)).astype(F32)
    uvs = rng.random((size * size, 2), dtype=F32)
    views = rng.normal(size=(size * size, 3)).astype(F32)
    views[:, 2] = np.abs(views[:, 2]) + 0.5
    return hmap, uvs, views


def test_pom_loop_matches_hand_written_numpy():
    mod = load_module(emit_numpy(_pom_program()), "pom")
    hmap, uvs, views = _pom_inputs(64)
    tex = sk.Texture(hmap[:, :, None], "linear", "repeat")
    got = mod.pom(uv=uvs, view=views, params={"scale": 0.05}, height=tex)["color"]
    huv, hd = _pom_by_hand(uvs, views, hmap, 0.05)
    np.testing.assert_array_equal(got[:, :2], huv)
    np.testing.assert_array_equal(got[:, 2], hd)
