"""Hypothesis strategies that write random, well-typed shaderkit effects as source text.

    programs() -> st.SearchStrategy[Generated]     # Generated.source, .options, .entries

Every generated program is valid (it compiles) and *defined on every target*: it stays inside the
domains where GLSL, WGSL and NumPy agree on the result (docs/fuzzing.md lists them). To make that
checkable rather than hoped for, every expression the writer builds carries a `Val`:

- its type and an interval `[lo, hi]` holding every component's value;
- `exact`: the value is a dyadic rational with few bits, computed without rounding on every
  target whatever the driver reassociates or fuses, so it may feed the discontinuous operations
  (`floor`, `fract`, `step`, `//`, `%`, comparisons, `int()`, conditions, loop bounds, indices);
- `err`: a bound on how far any target's value may be from the exact mathematical one (rounding
  of each operation, propagated through a Lipschitz bound of the next).

A value whose error bound leaves the budget of its entry point (a third of the documented
tolerance: `crossval.TOLERANCES`) is never built: the writer picks something simpler. Locals,
parameters and returns are "slots" with a declared interval, exactness and error bound; every
assignment is fitted to its slot (clamped into the interval), so loops, branches and early
returns keep the bounds true on every path.

Shrinking: every choice is a `sampled_from`/`integers` draw whose first option is the simplest,
so hypothesis shrinks a failure toward a short program made of leaves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from hypothesis import strategies as st

GRID = 16  # the differential check's fragment grid: uv = (2x + 1) / 32 exactly (5 bits)
UV_BITS = 5
TEX_SIZE = 64  # crossval.procedural_texture

# crossval.TOLERANCES: the tolerance family an entry's built-ins put it in, loosest last
FAMILIES = ("arithmetic", "texture", "transcendental", "derivative")
TOLERANCE = {"arithmetic": 1e-5, "texture": 2e-5, "transcendental": 2e-4, "derivative": 2e-3}
# What the writer lets an error bound reach: two targets differ by at most twice the bound, so a
# third of the tolerance leaves a 1.5x margin (and every rounding is counted as a whole ulp).
BUDGET = {f: t / 3 for f, t in TOLERANCE.items()}
ARITH_BUDGET, TRANS_BUDGET = BUDGET["arithmetic"], BUDGET["transcendental"]
MAX_MAG = 4096.0  # no approximate float beyond this
MAX_INT = 1 << 15  # ints stay far from wrapping
EXACT_BITS = 10  # fractional bits an exact float may have
EXACT_LIMIT = float(1 << 21)  # |value| * 2**bits below this: exactly representable, margin included
EPS = 2.0**-23

# Features the writer leaves out while a known bug makes them fail: each name is the subject of
# an xfail(strict=True) test in tests/regressions/ (the file is named in the comment). When the
# lead fixes the bug, the regression test XPASSes (strict: the suite fails), and its entry here
# is deleted in the same commit, so the fuzzer covers the feature again.
KNOWN_BUGS: frozenset[str] = frozenset({
    "while_counter",  # tests/regressions/test_regress_mesa_loop_counter_equals_start.py (a Mesa bug)
})
# The names each of those features means (a feature not listed here is not a name).
AVOIDED_NAMES: dict[str, set[str]] = {}

TRANSCENDENTAL = frozenset("sin cos tan asin acos atan atan2 exp exp2 log log2 pow inversesqrt".split())

# Identifiers that are reserved or special in GLSL or WGSL (or look like the backends' own
# names): a local, parameter or helper may use them; the backends must rename.
HOSTILE_NAMES = (
    "input", "output", "texture", "sampler", "main", "loop", "var", "let", "fn", "ptr", "ref", "mod_",
    "common", "filter", "active", "half", "fixed", "out_color", "gl_Position", "gl_x", "__x", "x__y",
    "select", "bitcast", "uniform", "buffer", "shared", "precision", "highp", "layout", "flat", "smooth",
    "centroid", "sample_", "patch", "subroutine", "struct", "const", "discard_", "switch", "case", "default",
    "do", "goto", "static", "inline", "vec", "float2", "f32", "i32", "u32", "array", "mat", "atomic",
    "workgroup", "storage", "private", "function", "override", "alias", "enable", "requires_", "diagnostic",
    "unsafe", "virtual", "volatile", "union", "template", "this", "typedef", "namespace", "extern",
    "external", "interface", "packed", "noperspective", "invariant", "precise", "coherent", "restrict",
    "readonly", "writeonly", "resource", "superp", "lowp", "mediump", "v_uv", "fs_body", "vs_body", "p_",
    "np", "math", "numpy", "lanes", "mask", "_grid", "_n", "self", "cls", "lambda_", "None_", "True_", "match", "type",
    "print", "exec", "row_major", "sizeof", "cast", "using", "inout", "noncoherent",
)


# ---------------------------------------------------------------------------------------------
# Types and values


@dataclass(frozen=True)
class Ty:
    kind: str  # float | int | uint | bool | mat
    n: int = 1  # vector width (1: scalar) or matrix size

    @property
    def name(self) -> str:
        if self.kind == "mat":
            return f"mat{self.n}"
        if self.n == 1:
            return self.kind
        return {"float": "vec", "int": "ivec", "uint": "uvec", "bool": "bvec"}[self.kind] + str(self.n)

    @property
    def is_vector(self) -> bool:
        return self.kind != "mat" and self.n > 1

    @property
    def floaty(self) -> bool:
        return self.kind in ("float", "mat")

    def of(self, n: int) -> Ty:
        return Ty(self.kind, n)


FLOAT, INT, UINT, BOOL = Ty("float"), Ty("int"), Ty("uint"), Ty("bool")
VEC2, VEC3, VEC4 = Ty("float", 2), Ty("float", 3), Ty("float", 4)


@dataclass(frozen=True)
class Val:
    """A generated expression and what is known about its value (see the module docstring)."""

    text: str
    ty: Ty
    lo: float = 0.0
    hi: float = 0.0
    exact: bool = True
    bits: int = 0  # fractional bits of an exact float
    err: float = 0.0
    const: bool = False  # folds at compile time
    family: str = "arithmetic"  # the tolerance family its (unfolded) built-ins need
    rel: float = 0.0  # relative part of the error bound: |got - exact| <= err + rel * |exact|

    @property
    def total(self) -> float:
        """The whole error bound as an absolute one."""
        return self.err + self.rel * self.mag

    @property
    def mag(self) -> float:
        return max(abs(self.lo), abs(self.hi))

    @property
    def minabs(self) -> float:
        return 0.0 if self.lo <= 0.0 <= self.hi else min(abs(self.lo), abs(self.hi))


def rnd(mag: float) -> float:
    """One rounding of a float32 result of magnitude up to `mag` (one ulp, for margin)."""
    return max(mag, 2.0**-126) * EPS


def fmt_float(x: float) -> str:
    s = repr(float(x))
    return s if ("." in s or "e" in s) else s + ".0"


def fmt_int(i: int) -> str:
    return str(int(i)) if i >= 0 else f"({int(i)})"


def dyadic_bits(x: float) -> int:
    b = 0
    while x != math.floor(x) and b < 60:
        x *= 2.0
        b += 1
    return b


def float_val(text: str, ty: Ty, lo: float, hi: float, *, exact: bool, bits: int = 0, err: float = 0.0,
              rel: float = 0.0, rounding: float = 1.0, const: bool = False, family: str = "arithmetic") -> Val:
    """A float result: exact when the inputs were and it is representable, otherwise its
    relative error grows by `rounding` ulps (the final rounding is relative to the result;
    intermediate roundings the caller adds to `err`)."""
    lo, hi = min(lo, hi), max(lo, hi)
    mag = max(abs(lo), abs(hi))
    if exact and (bits > EXACT_BITS or mag * 2.0**bits > EXACT_LIMIT):
        exact = False
    if const:  # folded by the compiler: every target gets the same literal
        err = rel = 0.0
    elif not exact:
        rel = rel + rounding * EPS
        bits = 0
    else:
        err = rel = 0.0
    return Val(text, ty, lo, hi, exact, bits, err, const, "arithmetic" if const else family, rel)


def hull(*vals: Val) -> tuple[float, float]:
    return min(v.lo for v in vals), max(v.hi for v in vals)


def iv_mul(a: Val, b: Val) -> tuple[float, float]:
    ps = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi]
    return min(ps), max(ps)


def iv_fn(f: Callable[[float], float], lo: float, hi: float, samples: int = 64) -> tuple[float, float]:
    """The range of a smooth `f` on [lo, hi], from samples, widened by the sampling error."""
    if hi - lo < 1e-12:
        y = f(lo)
        return y, y
    ys = [f(lo + (hi - lo) * k / samples) for k in range(samples + 1)]
    pad = 0.02 * (max(ys) - min(ys)) + 1e-6
    return min(ys) - pad, max(ys) + pad


def lipschitz(df: Callable[[float], float], lo: float, hi: float) -> float:
    """A bound on |f'| over [lo, hi] (sampled, with margin)."""
    return 1.1 * max(abs(df(lo + (hi - lo) * k / 64)) for k in range(65)) + 1e-9


@dataclass
class Slot:
    """A named place holding a value: a local, a parameter, a loop variable, a uniform field."""

    name: str
    ty: Ty
    lo: float
    hi: float
    exact: bool
    bits: int = 0
    err: float = 0.0
    writable: bool = True
    const: bool = False
    local: bool = False  # a local the function computed (outputs are made of these)
    rel: float = 0.0

    def read(self) -> Val:
        return Val(self.name, self.ty, self.lo, self.hi, self.exact, self.bits, self.err, self.const, rel=self.rel)

    def admits(self, v: Val) -> bool:
        """`v`'s error bound fits the slot's (exactness and interval are fitted separately)."""
        return v.err <= self.err and v.rel <= self.rel


@dataclass
class Helper:
    name: str
    params: list[Slot]
    defaults: dict[str, Val]  # parameter -> default (a literal)
    ret: Slot  # the declared return value (name unused)
    family: str
    texture_param: str | None = None  # name of a Texture2D parameter
    uniform_param: str | None = None  # name of a uniform-block parameter


@dataclass
class Flags:
    family: str = "arithmetic"  # the loosest tolerance family used so far

    def use(self, family: str) -> None:
        if FAMILIES.index(family) > FAMILIES.index(self.family):
            self.family = family


@dataclass
class Scope:
    """Where code is being written: visible slots, the function kind, loops around."""

    slots: list[Slot]
    stage: str  # fragment | vertex | compute | helper
    ret: Slot | None  # a plain return value, or None for a Varyings return (vertex)
    flags: Flags
    helpers: list[Helper]
    loop_depth: int = 0
    block_depth: int = 0
    uniform_cf: bool = True  # no data-dependent branch yet (derivatives are allowed)
    texture: str | None = None  # a Texture2D usable here
    uniform_block: str | None = None  # a uniform block instance usable here (its slots are in `slots`)
    varyings: list[Slot] | None = None  # the vertex entry's outputs
    inputs: list[Slot] = field(default_factory=list)  # raw stage inputs (approximate floats)
    anchor: str = "0.0"  # a float no compiler can fold (an input), for `anchored`
    returned: list[Val] = field(default_factory=list)  # every value a `return` gave

    @property
    def budget(self) -> float:
        return BUDGET[self.flags.family]

    def accepts(self, v: Val) -> bool:
        """Whether `v` may be used: finite, and its error bound within the budget of the family
        the entry will be in once `v` is part of it."""
        if v.ty.kind in ("bool", "int", "uint"):
            return True
        if not v.exact and v.mag > MAX_MAG:
            return False
        family = max(self.flags.family, v.family, key=FAMILIES.index)
        # |got - exact| <= err + rel |e| <= budget * max(1, |e|) for every |e| >= minabs
        return v.err / max(1.0, v.minabs) + v.rel <= BUDGET[family]

    def child(self, **kw: object) -> Scope:
        return replace(self, **kw)


@dataclass
class Generated:
    """One generated effect: its source, the option values to compile it with, its entries."""

    source: str
    options: dict[str, object]
    entries: list[str]

    def __repr__(self) -> str:  # hypothesis prints this for a falsifying example
        opts = f"options={self.options!r}\n" if self.options else ""
        return f"Generated(\n{opts}----\n{self.source}----)"


# ---------------------------------------------------------------------------------------------
# The writer


SWIZZLE = "xyzw"
RGBA = "rgba"


class Writer:
    """Writes one program, drawing every choice from hypothesis."""

    def __init__(self, draw: Callable, *, allow_textures: bool = True, allow_derivatives: bool = True,
                 avoid: frozenset[str] = KNOWN_BUGS) -> None:
        self._draw = draw
        self.avoid = avoid
        self.used: set[str] = set()
        self.counter = 0
        self.allow_textures = allow_textures
        self.allow_derivatives = allow_derivatives

    # -- choices (the first option is the simplest: that's what shrinking moves toward)
    def pick(self, options: list | tuple):
        return self._draw(st.sampled_from(list(options)))

    def num(self, lo: int, hi: int) -> int:
        return self._draw(st.integers(lo, hi))

    def coin(self) -> bool:
        return self._draw(st.booleans())

    def rare(self, n: int = 4) -> bool:
        """True about once in `n` draws (shrinks to False)."""
        return self._draw(st.integers(0, n - 1)) == n - 1

    def fresh(self, prefix: str) -> str:
        if self.rare(12):
            name = self.pick(HOSTILE_NAMES)
            avoided = set().union(*(AVOIDED_NAMES.get(f, set()) for f in self.avoid))
            if name not in self.used and name not in avoided:
                self.used.add(name)
                return name
        while True:
            name = f"{prefix}{self.counter}"
            self.counter += 1
            if name not in self.used:
                self.used.add(name)
                return name

    # -- leaves
    def float_literal(self, lo: float = -4.0, hi: float = 4.0) -> Val:
        k = self.num(int(lo * 8), int(hi * 8))
        x = k / 8.0
        return Val(fmt_float(x), FLOAT, x, x, True, dyadic_bits(x), 0.0, const=True)

    def int_literal(self, lo: int = -8, hi: int = 8) -> Val:
        i = self.num(lo, hi)
        return Val(fmt_int(i), INT, i, i, True, const=True)

    def literal(self, ty: Ty) -> Val:
        """The simplest value of `ty`, built only from literals."""
        if ty.kind == "float":
            if ty.n == 1:
                return self.float_literal()
            parts = [self.float_literal() for _ in range(ty.n)] if self.coin() else [self.float_literal()]
            return self.construct(ty, parts)
        if ty.kind == "int":
            if ty.n == 1:
                return self.int_literal()
            parts = [self.int_literal() for _ in range(ty.n)]
            return self.construct(ty, parts)
        if ty.kind == "uint":
            i = self.num(0, 9)
            v = Val(f"uint({i})", UINT, i, i, True, const=True)
            if ty.n == 1:
                return v
            return self.construct(ty, [v] * ty.n if self.coin() else [v])
        if ty.kind == "bool":
            b = self.coin()
            v = Val(str(b), BOOL, int(b), int(b), True, const=True)
            if ty.n == 1:
                return v
            return self.construct(ty, [v] * ty.n)
        d = self.float_literal(-2.0, 2.0)
        return Val(f"mat{ty.n}({d.text})", ty, min(d.lo, 0.0), max(d.hi, 0.0), True, d.bits, 0.0, True)

    def construct(self, ty: Ty, parts: list[Val]) -> Val:
        """`vecN(...)`/`ivecN(...)`... from scalars and vectors whose widths add up to N (or one
        scalar, a splat). Conversions follow GLSL (int -> float exact for small ints)."""
        text = f"{ty.name}({', '.join(p.text for p in parts)})"
        lo, hi = hull(*parts)
        if ty.kind == "bool":
            return Val(text, ty, 0, 1, True)
        exact = all(p.exact for p in parts)
        bits = max(p.bits for p in parts)
        err = max(p.err for p in parts)
        rel = max(p.rel for p in parts)
        const = all(p.const for p in parts)
        if ty.kind == "float":
            return float_val(text, ty, lo, hi, exact=exact, bits=bits, err=err, rel=rel, rounding=0.0, const=const)
        return Val(text, ty, math.trunc(lo), math.trunc(hi), True, 0, 0.0, const)

    def leaf(self, scope: Scope, ty: Ty, exact: bool = False) -> Val:
        """A literal, a slot of type `ty`, or a component/swizzle of a vector slot; values that
        vary per invocation (inputs, locals, uniforms) are preferred over constants."""

        def usable(s: Slot) -> bool:
            return s.exact or not exact

        options: list[Callable[[], Val | None]] = [lambda: self.literal(ty)]
        for const, weight in ((False, 4), (True, 1)):
            pool = [s for s in scope.slots if usable(s) and s.const == const]
            same = [s.read() for s in pool if s.ty == ty]
            if same:
                options += [lambda same=same: self.pick(same)] * weight
            wider = [s.read() for s in pool if ty.kind != "mat" and s.ty.kind == ty.kind and s.ty.is_vector]
            if wider:
                options += [lambda wider=wider: self.swizzle(self.pick(wider), ty.n)] * weight
        if ty.kind == "float" and ty.n > 1:
            cols = [s.read() for s in scope.slots if s.ty == Ty("mat", ty.n) and usable(s)]
            if cols:
                options.append(lambda: self.column(self.pick(cols), self.int_literal(0, ty.n - 1)))
        out = options[self.pick(range(len(options)))]()
        return out if out is not None else self.literal(ty)

    def swizzle(self, v: Val, n: int) -> Val:
        """`v.xz`, `v.bgr`, `v.x`: n components of vector `v` (repeats allowed when reading)."""
        letters = RGBA if self.rare(3) else SWIZZLE
        comps = "".join(letters[self.num(0, v.ty.n - 1)] for _ in range(n))
        return replace(v, text=f"{self.atom(v)}.{comps}", ty=v.ty.of(n), const=v.const)

    def column(self, m: Val, i: Val) -> Val:
        return replace(m, text=f"{self.atom(m)}[{i.text}]", ty=Ty("float", m.ty.n))

    @staticmethod
    def atom(v: Val) -> str:
        """`v` as something a `.x` or `[i]` can follow: a name, a field, or one call."""
        t = v.text
        if t.replace("_", "").replace(".", "").isalnum():
            return t
        head, paren, _ = t.partition("(")
        if paren and head.replace("_", "").isalnum() and t.endswith(")"):
            depth = 0
            for k in range(len(head), len(t)):
                depth += {"(": 1, ")": -1}.get(t[k], 0)
                if depth == 0 and k < len(t) - 1:
                    break  # `f(a) + g(b)`: the first call closes before the end
            else:
                return t
        return f"({t})"

    # -- expressions
    def expr(self, scope: Scope, ty: Ty, depth: int, exact: bool = False) -> Val:
        """A value of type `ty` (exact: bit-identical on every target)."""
        for _ in range(2):
            v = self._expr(scope, ty, depth, exact) if depth > 0 else None
            if v is not None and v.ty == ty and (v.exact or not exact) and scope.accepts(v):
                scope.flags.use(v.family)
                return v
            if depth <= 0:
                break
        return self.leaf(scope, ty, exact)

    def _expr(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        if ty.kind == "float":
            return self.float_expr(scope, ty.n, depth, exact)
        if ty.kind == "int":
            return self.int_expr(scope, ty.n, depth)
        if ty.kind == "uint":
            return self.uint_expr(scope, ty.n, depth)
        if ty.kind == "bool":
            return self.bool_expr(scope, ty.n, depth)
        return self.mat_expr(scope, ty.n, depth, exact)

    def sub(self, scope: Scope, ty: Ty, depth: int, exact: bool = False) -> Val:
        return self.expr(scope, ty, depth - 1, exact)

    # ---- float scalars and vectors
    def float_expr(self, scope: Scope, n: int, depth: int, exact: bool) -> Val | None:
        ty = Ty("float", n)
        helpers = any(h.ret.ty == ty for h in scope.helpers)
        fragment = scope.stage == "fragment" and scope.uniform_cf and self.allow_derivatives
        # (weight, applies, production): only what can apply is drawn from
        table: list[tuple[int, bool, Callable[[], Val | None]]] = [
            (1, True, lambda: self.leaf(scope, ty, exact)),
            (4, True, lambda: self.f_arith(scope, ty, depth, exact)),
            (1, True, lambda: self.f_unary(scope, ty, depth, exact)),
            (2, True, lambda: self.f_exact_builtin(scope, ty, depth)),
            (1, True, lambda: self.f_minmax(scope, ty, depth, exact)),
            (1, True, lambda: self.f_divide(scope, ty, depth, exact)),
            (1, True, lambda: self.f_floor_ops(scope, ty, depth)),
            (1, True, lambda: self.f_power(scope, ty, depth, exact)),
            (1, True, lambda: self.f_ternary(scope, ty, depth, exact)),
            (1, True, lambda: self.f_convert(scope, ty, depth)),
            (2, n > 1, lambda: self.f_construct(scope, ty, depth, exact)),
            (1, True, lambda: self.f_swizzle(scope, ty, depth, exact)),
            (2, helpers, lambda: self.call_helper(scope, ty, depth, exact)),
            (3, fragment and n <= 2, lambda: self.f_derivative(scope, ty)),
            (1, any(s.ty == ty for s in scope.inputs), lambda: self.f_quantised_input(scope, ty)),
            (1, True, lambda: self.f_matrix(scope, ty, depth, exact)),
            (2, n == 1, lambda: self.f_reduce(scope, depth, exact)),
            (5, not exact, lambda: self.f_smooth(scope, ty, depth)),
            (2, not exact, lambda: self.f_mix(scope, ty, depth)),
            (3, not exact and n > 1, lambda: self.f_geometric(scope, ty, depth)),
            (2, not exact and scope.texture is not None and self.allow_textures,
             lambda: self.f_texture(scope, ty, depth)),
            # where implicit-LOD `sample` is allowed (top of a fragment entry) it is rare: more often
            (4, not exact and fragment and scope.texture is not None and self.allow_textures,
             lambda: self.f_texture(scope, ty, depth)),
        ]
        choices = [make for weight, applies, make in table if applies for _ in range(weight)]
        return choices[self.pick(range(len(choices)))]()

    def f_arith(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        op = self.pick(["+", "-", "*"])
        a = self.sub(scope, ty, depth, exact)
        # a scalar operand broadcasts: `v * 2.0`, `0.5 + v`
        bty = FLOAT if ty.n > 1 and self.rare(3) else ty
        b = self.sub(scope, bty, depth, exact)
        if self.rare(3):
            a, b = b, a
        return self.arith(op, a, b, ty)

    def arith(self, op: str, a: Val, b: Val, ty: Ty) -> Val:
        bt = b.text
        if b.const and b.ty.n == 1 and b.lo == int(b.lo) and b.ty.kind == "float" and not a.const and self.rare(3):
            bt = fmt_int(int(b.lo))  # an int literal adapts to the float context: `x * 2`
        text = f"({a.text} {op} {bt})"
        exact = a.exact and b.exact
        if op == "*":  # relative errors add; absolute ones scale by the other factor
            lo, hi = iv_mul(a, b)
            err = a.err * b.mag * (1 + b.rel) + b.err * a.mag * (1 + a.rel) + a.err * b.err
            rel = a.rel + b.rel + a.rel * b.rel
            bits = a.bits + b.bits
        else:  # a sum's error is absolute: the inputs' relative parts scale with the inputs
            lo, hi = (a.lo + b.lo, a.hi + b.hi) if op == "+" else (a.lo - b.hi, a.hi - b.lo)
            err, rel, bits = a.total + b.total, 0.0, max(a.bits, b.bits)
        return float_val(text, ty, lo, hi, exact=exact, bits=bits, err=err, rel=rel, const=a.const and b.const)

    def f_unary(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        a = self.sub(scope, ty, depth, exact)
        if self.coin():
            return replace(a, text=f"(-{a.text})", lo=-a.hi, hi=-a.lo)
        lo = 0.0 if a.lo <= 0 <= a.hi else a.minabs
        return replace(a, text=f"abs({a.text})", lo=lo, hi=a.mag)

    def f_exact_builtin(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """floor ceil trunc round fract sign step: discontinuous, so only on exact values."""
        name = self.pick(["floor", "ceil", "trunc", "round", "fract", "sign", "step", "saturate"])
        a = self.sub(scope, ty, depth, exact=True)
        if name == "fract":
            return replace(a, text=f"fract({a.text})", lo=0.0, hi=1.0, const=a.const)
        if name == "sign":
            return Val(f"sign({a.text})", ty, -1.0, 1.0, True, 0, 0.0, a.const)
        if name == "saturate":
            return replace(a, text=f"saturate({a.text})", lo=max(0.0, min(a.lo, 1.0)), hi=min(1.0, max(a.hi, 0.0)))
        if name == "step":
            edge = self.sub(scope, FLOAT if self.coin() else ty, depth, exact=True)
            return Val(f"step({edge.text}, {a.text})", ty, 0.0, 1.0, True, 0, 0.0, a.const and edge.const)
        lo, hi = math.floor(a.lo), math.ceil(a.hi)
        return Val(f"{name}({a.text})", ty, lo, hi, True, 0, 0.0, a.const)

    def f_minmax(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        name = self.pick(["min", "max", "clamp"])
        a = self.sub(scope, ty, depth, exact)
        if name == "clamp":
            lo = self.float_literal(-4.0, 3.0)
            hi = self.float_literal(lo.lo, 4.0)
            rlo, rhi = min(max(a.lo, lo.lo), hi.lo), max(min(a.hi, hi.lo), lo.lo)
            return replace(a, text=f"clamp({a.text}, {lo.text}, {hi.text})", lo=rlo, hi=rhi,
                           bits=max(a.bits, lo.bits, hi.bits), const=a.const)
        b = self.sub(scope, FLOAT if ty.n > 1 and self.rare(3) else ty, depth, exact)
        if name == "min":
            lo, hi = min(a.lo, b.lo), min(a.hi, b.hi)
        else:
            lo, hi = max(a.lo, b.lo), max(a.hi, b.hi)
        return Val(f"{name}({a.text}, {b.text})", ty, lo, hi, a.exact and b.exact, max(a.bits, b.bits),
                   max(a.err, b.err), a.const and b.const, rel=max(a.rel, b.rel))

    def f_divide(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        a = self.sub(scope, ty, depth, exact)
        if exact or self.coin():  # by a power of two: exact
            k = self.num(1, 3)
            d = 2.0**k * (-1.0 if self.rare(3) else 1.0)
            lo, hi = sorted((a.lo / d, a.hi / d))
            return float_val(f"({a.text} / {fmt_float(d)})", ty, lo, hi, exact=a.exact, bits=a.bits + k,
                             err=a.err / abs(d), rel=a.rel, rounding=0.0, const=a.const)
        b = self.sub(scope, FLOAT if self.coin() else ty, depth)
        # `x / (abs(y) + 1.0)`: the divisor is at least 1
        dhi = b.mag + 1.0
        lo, hi = min(a.lo, a.lo / dhi), max(a.hi, a.hi / dhi)
        # the divisor's error is relative to it (it is >= 1): it adds to the quotient's relative error
        rel = a.rel + b.total + EPS
        return float_val(f"({a.text} / (abs({b.text}) + 1.0))", ty, lo, hi, exact=False, err=a.err, rel=rel,
                         rounding=3.0,
                         const=a.const and b.const)

    def f_floor_ops(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """Python's floor division and modulo on floats, by a power of two (exact everywhere)."""
        a = self.sub(scope, ty, depth, exact=True)
        k = self.num(-2, 2)
        d = 2.0**k * (-1.0 if self.rare(3) else 1.0)
        op = self.pick(["//", "%", "mod"])
        if op == "//":
            q = sorted((a.lo / d, a.hi / d))
            return Val(f"({a.text} // {fmt_float(d)})", ty, math.floor(q[0]), math.floor(q[1]), True, 0, 0.0, a.const)
        if op == "mod":
            d = abs(d)
            return Val(f"mod({a.text}, {fmt_float(d)})", ty, 0.0, d, True, max(a.bits, max(0, -k)), 0.0, a.const)
        lo, hi = (0.0, d) if d > 0 else (d, 0.0)
        return Val(f"({a.text} % {fmt_float(d)})", ty, lo, hi, True, max(a.bits, max(0, -k)), 0.0, a.const)

    def f_power(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        form = self.pick(["2", "pow", "3", "4", "-1", "-2"] if not exact else ["2", "3"])
        a = self.sub(scope, ty, depth, exact)
        if form in ("2", "4"):
            p = int(form)
            lo = 0.0 if a.lo <= 0 <= a.hi else a.minabs**p
            return float_val(f"({self.atom(a)} ** {p})", ty, lo, a.mag**p, exact=a.exact, bits=a.bits * p,
                             err=p * a.err * a.mag ** (p - 1) * 1.01, rel=p * a.rel * 1.01, rounding=float(p),
                             const=a.const)
        if form == "3":
            return float_val(f"({self.atom(a)} ** 3)", ty, a.lo**3, a.hi**3, exact=a.exact, bits=a.bits * 3,
                             err=3 * a.err * a.mag**2 * 1.01, rel=3 * a.rel * 1.01, rounding=3.0, const=a.const)
        base_lo, base_hi = a.minabs + 1.0, a.mag + 1.0
        base = f"(abs({a.text}) + 1.0)"
        if form in ("-1", "-2"):
            p = -int(form)
            return float_val(f"({base} ** {form})", ty, base_hi**-p, base_lo**-p, exact=False,
                             rel=p * a.total * 1.01, rounding=4.0 * p, const=a.const)
        if self.coin():
            # pow(base, e) with a literal exponent, or a bounded computed one
            e = self.float_literal(-2.0, 2.0)
        else:
            e0 = self.sub(scope, FLOAT if self.coin() else ty, depth)
            e = replace(e0, text=f"clamp({e0.text}, -2.0, 2.0)", lo=max(-2.0, min(e0.lo, 2.0)),
                        hi=min(2.0, max(e0.hi, -2.0)))
        corners = [b**x for b in (base_lo, base_hi) for x in (e.lo, e.hi)]
        lo, hi = min(corners), max(corners)
        lx = max(abs(x) * b ** (x - 1) for b in (base_lo, base_hi) for x in (e.lo, e.hi))
        ly = max(abs(math.log(b)) * b**x for b in (base_lo, base_hi) for x in (e.lo, e.hi))
        err = lx * a.total + ly * e.total + 2.0**-18 * hi
        if e.const and e.ty.n == 1 and self.coin():
            text = f"({base} ** {e.text})"
        else:
            text = f"pow({base}, {e.text})"
        return float_val(text, ty, lo, hi, exact=False, err=err, rounding=4.0, const=a.const and e.const,
                         family="transcendental")

    def f_ternary(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        c = self.sub(scope, BOOL, depth)
        a = self.sub(scope, ty, depth, exact)
        b = self.sub(scope, ty, depth, exact)
        lo, hi = hull(a, b)
        return Val(f"({a.text} if {c.text} else {b.text})", ty, lo, hi, a.exact and b.exact, max(a.bits, b.bits),
                   max(a.err, b.err), a.const and b.const and c.const, rel=max(a.rel, b.rel))

    def f_convert(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """`float(i)`, `float(b)`, `vec3(iv)`: small ints convert exactly."""
        kind = self.pick(["int", "uint", "bool"])
        a = self.sub(scope, Ty(kind, ty.n), depth)
        lo, hi = (0.0, 1.0) if kind == "bool" else (float(a.lo), float(a.hi))
        return Val(f"{ty.name}({a.text})", ty, lo, hi, True, 0, 0.0, a.const)

    def f_construct(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        if ty.n == 1:
            return None
        widths = self.split_width(ty.n)
        parts = [self.sub(scope, Ty("float", w), depth, exact) for w in widths]
        return self.construct(ty, parts)

    def split_width(self, n: int) -> list[int]:
        form = self.pick(["scalars", "splat", "vector"])
        if form == "splat":
            return [1]
        if form == "scalars" or n == 2:
            return [1] * n
        first = self.num(2, n - 1) if n > 2 else 1
        rest = n - first
        return [first, rest] if self.coin() else [rest, first]

    def f_swizzle(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        width = self.num(2, 4)
        v = self.sub(scope, Ty("float", width), depth, exact)
        if self.coin() or ty.n > 1:
            return self.swizzle(v, ty.n)
        i = self.num(0, width - 1)
        return replace(v, text=f"{self.atom(v)}[{i}]", ty=ty)

    def f_smooth(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """A continuous function of one argument, its argument moved into the function's
        well-conditioned domain (`abs(x) + c`, `clamp`)."""
        name = self.pick(["sin", "smoothstep", "sqrt", "exp", "cos", "log", "atan2", "atan", "exp2", "log2",
                          "inversesqrt", "tan", "asin", "acos", "radians", "degrees"])
        a = self.sub(scope, ty, depth)
        fn = SMOOTH[name]
        if name == "smoothstep":
            e0 = self.float_literal(-2.0, 1.5)
            e1 = self.float_literal(e0.lo + 0.25, 2.0)
            width = e1.lo - e0.lo
            err = a.total * 1.5 / width + 8 * EPS
            return float_val(f"smoothstep({e0.text}, {e1.text}, {a.text})", ty, 0.0, 1.0, exact=False, err=err,
                             rounding=4.0, const=a.const)
        if name == "atan2":
            x = self.sub(scope, ty, depth)
            xlo = x.minabs + 0.5
            # atan2(y, x) with x >= 0.5: away from the branch cut and the origin
            err = 2.0 * (a.total + x.total) + 2.0**-18
            return float_val(f"atan2({a.text}, (abs({x.text}) + 0.5))", ty, -math.pi / 2, math.pi / 2, exact=False,
                             err=err / min(1.0, xlo), rounding=4.0, const=a.const and x.const,
                             family="transcendental")
        arg, lo, hi = self.into_domain(a, fn)
        ylo, yhi = iv_fn(fn.f, lo, hi)
        family = "transcendental" if name in TRANSCENDENTAL else "arithmetic"
        if fn.dlog is not None:  # exp, sqrt ...: an input error becomes a relative output error
            rel = lipschitz(fn.dlog, lo, hi) * a.total + fn.rel_err
            return float_val(f"{name}({arg})", ty, ylo, yhi, exact=False, err=fn.abs_err, rel=rel, rounding=fn.ulps,
                             const=a.const, family=family)
        err = lipschitz(fn.df, lo, hi) * a.total + fn.abs_err + fn.rel_err * max(abs(ylo), abs(yhi))
        return float_val(f"{name}({arg})", ty, ylo, yhi, exact=False, err=err, rounding=fn.ulps, const=a.const,
                         family=family)

    def into_domain(self, a: Val, fn: Smooth) -> tuple[str, float, float]:
        """The argument text and its interval, moved into `fn`'s domain when needed."""
        lo, hi = a.lo, a.hi
        if fn.positive is not None:
            if lo >= fn.positive:
                return a.text, lo, hi
            return f"(abs({a.text}) + {fmt_float(fn.positive)})", a.minabs + fn.positive, a.mag + fn.positive
        if fn.domain is not None:
            dlo, dhi = fn.domain
            if dlo <= lo and hi <= dhi:
                return a.text, lo, hi
            return (f"clamp({a.text}, {fmt_float(dlo)}, {fmt_float(dhi)})", min(max(lo, dlo), dhi),
                    max(min(hi, dhi), dlo))
        return a.text, lo, hi

    def f_mix(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        a = self.sub(scope, ty, depth)
        b = self.sub(scope, ty, depth)
        t0 = self.sub(scope, FLOAT if self.coin() else ty, depth)
        t = replace(t0, text=f"saturate({t0.text})", lo=max(0.0, min(t0.lo, 1.0)), hi=min(1.0, max(t0.hi, 0.0)))
        lo, hi = hull(a, b)
        err = a.total + b.total + t.total * (b.mag + a.mag) + 3 * rnd(max(a.mag, b.mag))
        return float_val(f"mix({a.text}, {b.text}, {t.text})", ty, lo, hi, exact=False, err=err, rounding=2.0,
                         const=a.const and b.const and t.const)

    def f_geometric(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """normalize reflect refract faceforward cross: vectors only."""
        if ty.n == 1:
            return None
        name = self.pick((["cross"] if ty.n == 3 else []) + ["reflect", "normalize", "faceforward", "refract"])
        if name == "normalize":
            a = self.sub(scope, ty, depth)
            # abs(v) + 0.5 has length >= 0.5 * sqrt(n): well conditioned
            lmin = 0.5 * math.sqrt(ty.n)
            err = 2.0 * a.total / lmin + 4 * EPS
            return float_val(f"normalize((abs({a.text}) + 0.5))", ty, 0.0, 1.0, exact=False, err=err, rounding=4.0,
                             const=a.const)
        if name == "cross":
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            m = 2 * a.mag * b.mag
            err = 2 * (a.total * b.mag + b.total * a.mag) + 3 * rnd(m)
            return float_val(f"cross({a.text}, {b.text})", ty, -m, m, exact=False, err=err, const=a.const and b.const)
        if name == "faceforward":
            # faceforward(N, I, Nref) picks a sign from dot(Nref, I): exact I and Nref
            nv = self.sub(scope, ty, depth)
            i = self.sub(scope, ty, depth, exact=True)
            r = self.sub(scope, ty, depth, exact=True)
            return Val(f"faceforward({nv.text}, {i.text}, {r.text})", ty, -nv.mag, nv.mag, nv.exact, nv.bits, nv.err,
                       nv.const and i.const and r.const, rel=nv.rel)
        a = self.sub(scope, ty, depth)
        nrm = self.sub(scope, ty, depth)
        n_text = f"normalize((abs({nrm.text}) + 0.5))"
        n_err = 2.0 * nrm.total / (0.5 * math.sqrt(ty.n)) + 4 * EPS
        if name == "reflect":
            # I - 2 dot(N, I) N with |N| = 1
            m = a.mag * (1 + 2 * ty.n)
            err = a.total * (1 + 2 * ty.n) + 4 * ty.n * a.mag * n_err + 4 * rnd(m)
            return float_val(f"reflect({a.text}, {n_text})", ty, -m, m, exact=False, err=err,
                             const=a.const and nrm.const)
        # refract(I, N, eta) with I, N unit and eta <= 0.875: k = 1 - eta^2 (1 - dot^2) >= 0.23
        eta = self.float_literal(0.25, 0.875)
        i_text = f"normalize((abs({a.text}) + 0.5))"
        i_err = 2.0 * a.total / (0.5 * math.sqrt(ty.n)) + 4 * EPS
        err = 8.0 * (i_err + n_err) + 16 * EPS
        return float_val(f"refract({i_text}, {n_text}, {eta.text})", ty, -2.0, 2.0, exact=False, err=err,
                         rounding=4.0, const=a.const and nrm.const)

    def f_reduce(self, scope: Scope, depth: int, exact: bool) -> Val | None:
        """length distance dot determinant -> float."""
        n = self.num(2, 4)
        vt = Ty("float", n)
        name = self.pick(["dot", "length", "distance", "determinant"] if not exact else ["dot", "determinant"])
        if name == "determinant":
            m = self.sub(scope, Ty("mat", n), depth, exact)
            terms = math.factorial(n)
            bound = terms * m.mag**n
            err = terms * n * m.total * m.mag ** (n - 1) + terms * n * rnd(bound)
            return float_val(f"determinant({m.text})", FLOAT, -bound, bound, exact=m.exact, bits=m.bits * n, err=err,
                             const=m.const)
        a = self.sub(scope, vt, depth, exact)
        if name == "length":
            return float_val(f"length({a.text})", FLOAT, 0.0, a.mag * math.sqrt(n), exact=False,
                             err=a.err * math.sqrt(n) + n * rnd(n * a.mag**2) / max(a.minabs, 1.0), rel=a.rel,
                             rounding=2.0 + n, const=a.const)
        b = self.sub(scope, vt, depth, exact)
        if name == "distance":
            m = (a.mag + b.mag) * math.sqrt(n)
            return float_val(f"distance({a.text}, {b.text})", FLOAT, 0.0, m, exact=False,
                             err=math.sqrt(n) * (a.total + b.total) + 2 * n * rnd(m),
                             rounding=2.0 + n, const=a.const and b.const)
        lo, hi = iv_mul(a, b)
        err = n * (a.total * b.mag + b.total * a.mag + a.total * b.total) + n * rnd(n * max(abs(lo), abs(hi)))
        return float_val(f"dot({a.text}, {b.text})", FLOAT, n * min(lo, 0), n * max(hi, 0), exact=a.exact and b.exact,
                         bits=a.bits + b.bits, err=err, rounding=float(n), const=a.const and b.const)

    def f_matrix(self, scope: Scope, ty: Ty, depth: int, exact: bool) -> Val | None:
        """`m @ v`, `v @ m`, a column `m[i]`, an element `m[i][j]`."""
        if ty.n == 1:
            n = self.num(2, 4)
            m = self.sub(scope, Ty("mat", n), depth, exact)
            i, j = self.num(0, n - 1), self.num(0, n - 1)
            return replace(m, text=f"{self.atom(m)}[{i}][{j}]", ty=FLOAT)
        n = ty.n
        m = self.sub(scope, Ty("mat", n), depth, exact)
        if self.rare(4):
            return self.column(m, self.int_literal(0, n - 1))
        v = self.sub(scope, ty, depth, exact)
        text = f"({m.text} @ {v.text})" if self.coin() else f"({v.text} @ {m.text})"
        lo, hi = iv_mul(m, v)
        err = n * (m.total * v.mag + v.total * m.mag + m.total * v.total) + n * rnd(n * max(abs(lo), abs(hi)))
        return float_val(text, ty, n * min(lo, 0), n * max(hi, 0), exact=m.exact and v.exact, bits=m.bits + v.bits,
                         err=err, rounding=float(n), const=m.const and v.const)

    def f_texture(self, scope: Scope, ty: Ty, depth: int) -> Val | None:
        """texel_fetch / sample_lod (texture family) / sample (implicit LOD: derivative family,
        fragment code in uniform control flow only)."""
        if scope.texture is None or not self.allow_textures:
            return None
        t = scope.texture
        implicit = scope.stage == "fragment" and scope.uniform_cf and self.allow_derivatives
        form = self.pick((["sample"] if implicit else []) + ["texel_fetch", "sample_lod"])
        if form == "texel_fetch":
            xy = self.sub(scope, Ty("int", 2), depth)
            coord = xy.text if (0 <= xy.lo and xy.hi < TEX_SIZE) else f"clamp({xy.text}, 0, {TEX_SIZE - 1})"
            # the texel's float32 value as stored: the same on every target
            v = Val(f"texel_fetch({t}, {coord})", VEC4, 0.0, 1.0, False, 0, 0.0, family="texture")
        elif form == "sample":
            k = self.num(-2, 2)
            v = Val(f"sample({t}, (v.uv * {fmt_float(2.0**k)}))", VEC4, -0.01, 1.01, False, 0, 2e-4,
                    family="derivative")
        else:
            uv = self.sub(scope, VEC2, depth)
            lod = self.pick(["0.0", "1.0", "0.5", "2.0"])
            # bilinear: |d value / d uv| <= TEX_SIZE (adjacent texels differ by at most 1)
            err = uv.total * TEX_SIZE + 2e-6
            v = Val(f"sample_lod({t}, {uv.text}, {lod})", VEC4, -0.01, 1.01, False, 0, err, family="texture")
        return v if ty.n == 4 else self.swizzle(v, ty.n)

    def f_derivative(self, scope: Scope, ty: Ty) -> Val | None:
        """dpdx / dpdy / fwidth of a linear function of uv: exact (k / GRID) on every target.
        Fragment code in uniform control flow only."""
        if not (scope.stage == "fragment" and scope.uniform_cf and self.allow_derivatives) or ty.n > 2:
            return None
        name = self.pick(["dpdx", "dpdy", "fwidth"])
        k = 2.0 ** self.num(-1, 2)
        arg = f"(v.uv * {fmt_float(k)})" if ty.n == 2 else f"(v.uv.{self.pick('xy')} * {fmt_float(k)})"
        d = k / GRID
        lo = 0.0 if name == "fwidth" else -d
        return Val(f"{name}({arg})", ty, lo, d, True, dyadic_bits(d), 0.0, family="derivative")

    def f_quantised_input(self, scope: Scope, ty: Ty) -> Val | None:
        """`floor(a.pos * 4.0)`: an exact value from a raw float input (x * 2**k is exact)."""
        raw = [s for s in scope.inputs if s.ty == ty]
        if not raw:
            return None
        s = self.pick(raw)
        k = 2.0 ** self.num(0, 3)
        return Val(f"floor({s.name} * {fmt_float(k)})", ty, math.floor(s.lo * k), math.ceil(s.hi * k), True, 0, 0.0)

    # ---- ints
    def int_expr(self, scope: Scope, n: int, depth: int) -> Val | None:
        ty = Ty("int", n)
        form = self.pick(["leaf", "arith", "arith", "floordiv", "bits", "shift", "unary", "minmax", "convert",
                          "construct", "swizzle", "ternary", "call", "texture_size"])
        if form == "leaf":
            return self.leaf(scope, ty)
        if form == "arith":
            op = self.pick(["+", "-", "*"])
            a = self.sub(scope, ty, depth)
            b = self.sub(scope, INT if n > 1 and self.rare(3) else ty, depth)
            if op == "*":
                lo, hi = iv_mul(a, b)
            elif op == "+":
                lo, hi = a.lo + b.lo, a.hi + b.hi
            else:
                lo, hi = a.lo - b.hi, a.hi - b.lo
            return self.int_val(f"({a.text} {op} {b.text})", ty, lo, hi, a.const and b.const)
        if form == "floordiv":
            a = self.sub(scope, ty, depth)
            d = self.pick([2, 3, -2, 5, -3, 7, 1, -1, 4, -4])
            op = self.pick(["//", "%"])
            if op == "//":
                q = sorted((a.lo / d, a.hi / d))
                return self.int_val(f"({a.text} // {fmt_int(d)})", ty, math.floor(q[0]), math.floor(q[1]), a.const)
            lo, hi = (0, d - 1) if d > 0 else (d + 1, 0)
            return self.int_val(f"({a.text} % {fmt_int(d)})", ty, lo, hi, a.const)
        if form == "bits":
            op = self.pick(["&", "|", "^"])
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            p = 1 << max(1, int(max(a.mag, b.mag) + 1).bit_length())
            lo = -p if (a.lo < 0 or b.lo < 0) else 0
            return self.int_val(f"({a.text} {op} {b.text})", ty, lo, p, a.const and b.const)
        if form == "shift":
            a = self.sub(scope, ty, depth)
            s = self.num(0, 3)
            if self.coin():
                return self.int_val(f"({a.text} << {s})", ty, a.lo * 2**s, a.hi * 2**s, a.const)
            return self.int_val(f"({a.text} >> {s})", ty, math.floor(a.lo / 2**s), math.floor(a.hi / 2**s), a.const)
        if form == "unary":
            a = self.sub(scope, ty, depth)
            op = self.pick(["-", "~", "abs", "sign"])
            if op == "-":
                return self.int_val(f"(-{a.text})", ty, -a.hi, -a.lo, a.const)
            if op == "~":
                return self.int_val(f"(~{a.text})", ty, -a.hi - 1, -a.lo - 1, a.const)
            if op == "abs":
                return self.int_val(f"abs({a.text})", ty, 0 if a.lo <= 0 <= a.hi else a.minabs, a.mag, a.const)
            return self.int_val(f"sign({a.text})", ty, -1, 1, a.const)
        if form == "minmax":
            name = self.pick(["min", "max", "clamp"])
            a = self.sub(scope, ty, depth)
            if name == "clamp":
                lo = self.num(-8, 4)
                hi = self.num(lo, 8)
                return self.int_val(f"clamp({a.text}, {fmt_int(lo)}, {fmt_int(hi)})", ty, min(max(a.lo, lo), hi),
                                    max(min(a.hi, hi), lo), a.const)
            b = self.sub(scope, ty, depth)
            f = min if name == "min" else max
            return self.int_val(f"{name}({a.text}, {b.text})", ty, f(a.lo, b.lo), f(a.hi, b.hi), a.const and b.const)
        if form == "convert":
            src = self.pick(["float", "uint", "bool"])
            a = self.sub(scope, Ty(src, n), depth, exact=(src == "float"))
            if src == "bool":
                return Val(f"{ty.name}({a.text})", ty, 0, 1, True, 0, 0.0, a.const)
            if src == "uint" and a.hi > MAX_INT:
                return None
            # float -> int truncates toward zero
            return self.int_val(f"{ty.name}({a.text})", ty, math.trunc(a.lo), math.trunc(a.hi), a.const)
        if form == "construct" and n > 1:
            parts = [self.sub(scope, Ty("int", w), depth) for w in self.split_width(n)]
            return self.construct(ty, parts)
        if form == "swizzle":
            width = self.num(2, 4)
            v = self.sub(scope, Ty("int", width), depth)
            if n == 1 and self.coin():
                idx = self.index_expr(scope, width, depth)
                return replace(v, text=f"{self.atom(v)}[{idx.text}]", ty=ty, const=v.const and idx.const)
            return self.swizzle(v, n)
        if form == "ternary":
            c = self.sub(scope, BOOL, depth)
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            lo, hi = hull(a, b)
            return self.int_val(f"({a.text} if {c.text} else {b.text})", ty, lo, hi, a.const and b.const and c.const)
        if form == "call":
            return self.call_helper(scope, ty, depth, True)
        if form == "texture_size" and scope.texture is not None:
            v = Val(f"texture_size({scope.texture})", Ty("int", 2), TEX_SIZE, TEX_SIZE, True)
            return v if n == 2 else self.swizzle(v, n)
        return None

    def int_val(self, text: str, ty: Ty, lo: float, hi: float, const: bool = False) -> Val | None:
        lo, hi = int(min(lo, hi)), int(max(lo, hi))
        if max(abs(lo), abs(hi)) > MAX_INT:
            return None
        return Val(text, ty, lo, hi, True, 0, 0.0, const)

    def index_expr(self, scope: Scope, width: int, depth: int) -> Val:
        """An int index in [0, width): a literal, or a computed one clamped into range."""
        if self.coin():
            return self.int_literal(0, width - 1)
        i = self.sub(scope, INT, depth)
        if 0 <= i.lo and i.hi < width:
            return i
        return Val(f"clamp({i.text}, 0, {width - 1})", INT, 0, width - 1, True, const=i.const)

    # ---- uints
    def uint_expr(self, scope: Scope, n: int, depth: int) -> Val | None:
        ty = Ty("uint", n)
        form = self.pick(["leaf", "arith", "floordiv", "bits", "shift", "minmax", "convert", "swizzle", "construct"])
        if form == "leaf":
            return self.leaf(scope, ty)
        if form == "arith":
            op = self.pick(["+", "*", "-"])
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            if op == "-":
                if a.lo < b.hi:  # no wrap below zero
                    return None
                return self.uint_val(f"({a.text} - {b.text})", ty, a.lo - b.hi, a.hi - b.lo, a.const and b.const)
            lo, hi = (a.lo + b.lo, a.hi + b.hi) if op == "+" else (a.lo * b.lo, a.hi * b.hi)
            return self.uint_val(f"({a.text} {op} {b.text})", ty, lo, hi, a.const and b.const)
        if form == "floordiv":
            a = self.sub(scope, ty, depth)
            d = self.pick([2, 3, 5, 4, 1])
            if self.coin():
                return self.uint_val(f"({a.text} // {d})", ty, a.lo // d, a.hi // d, a.const)
            return self.uint_val(f"({a.text} % {d})", ty, 0, d - 1, a.const)
        if form == "bits":
            op = self.pick(["&", "|", "^"])
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            p = 1 << int(max(a.hi, b.hi) + 1).bit_length()
            return self.uint_val(f"({a.text} {op} {b.text})", ty, 0, p, a.const and b.const)
        if form == "shift":
            a = self.sub(scope, ty, depth)
            s = self.num(0, 3)
            if self.coin():
                return self.uint_val(f"({a.text} << {s})", ty, a.lo * 2**s, a.hi * 2**s, a.const)
            return self.uint_val(f"({a.text} >> {s})", ty, a.lo // 2**s, a.hi // 2**s, a.const)
        if form == "minmax":
            a, b = self.sub(scope, ty, depth), self.sub(scope, ty, depth)
            const = a.const and b.const
            if self.coin():
                return self.uint_val(f"min({a.text}, {b.text})", ty, min(a.lo, b.lo), min(a.hi, b.hi), const)
            return self.uint_val(f"max({a.text}, {b.text})", ty, max(a.lo, b.lo), max(a.hi, b.hi), const)
        if form == "convert":
            a = self.sub(scope, Ty("int", n), depth)
            if a.lo >= 0:
                return self.uint_val(f"{ty.name}({a.text})", ty, a.lo, a.hi, a.const)
            return self.uint_val(f"{ty.name}(abs({a.text}))", ty, 0, a.mag, a.const)
        if form == "swizzle":
            v = self.sub(scope, Ty("uint", self.num(2, 4)), depth)
            return self.swizzle(v, n)
        if form == "construct" and n > 1:
            parts = [self.sub(scope, Ty("uint", w), depth) for w in self.split_width(n)]
            return self.construct(ty, parts)
        return None

    def uint_val(self, text: str, ty: Ty, lo: float, hi: float, const: bool = False) -> Val | None:
        lo, hi = int(lo), int(hi)
        if lo < 0 or hi > MAX_INT:
            return None
        return Val(text, ty, lo, hi, True, 0, 0.0, const)

    # ---- bools
    def bool_expr(self, scope: Scope, n: int, depth: int) -> Val | None:
        ty = Ty("bool", n)
        if n > 1:
            if self.coin():
                parts = [self.sub(scope, BOOL, depth) for _ in range(n)]
                return Val(f"{ty.name}({', '.join(p.text for p in parts)})", ty, 0, 1, True)
            src = self.sub(scope, Ty(self.pick(["int", "float", "uint"]), n), depth, exact=True)
            return Val(f"{ty.name}({src.text})", ty, 0, 1, True)
        form = self.pick(["leaf", "compare", "compare", "logic", "not", "any", "chain", "vec_eq", "convert"])
        if form == "leaf":
            return self.leaf(scope, BOOL)
        if form == "compare":
            kind = self.pick(["float", "int", "uint"])
            a = self.sub(scope, Ty(kind), depth, exact=True)
            b = self.sub(scope, Ty(kind), depth, exact=True)
            op = self.pick(["<", "<=", ">", ">=", "==", "!="])
            return Val(f"({a.text} {op} {b.text})", BOOL, 0, 1, True, const=a.const and b.const)
        if form == "chain":
            a = self.sub(scope, FLOAT, depth, exact=True)
            lo = self.float_literal(-2.0, 1.0)
            hi = self.float_literal(lo.lo, 2.0)
            return Val(f"({lo.text} <= {a.text} < {hi.text})", BOOL, 0, 1, True, const=a.const)
        if form == "logic":
            op = self.pick(["and", "or"])
            a, b = self.sub(scope, BOOL, depth), self.sub(scope, BOOL, depth)
            return Val(f"({a.text} {op} {b.text})", BOOL, 0, 1, True, const=a.const and b.const)
        if form == "not":
            a = self.sub(scope, BOOL, depth)
            return Val(f"(not {a.text})", BOOL, 0, 1, True, const=a.const)
        if form == "any":
            v = self.sub(scope, Ty("bool", self.num(2, 4)), depth)
            return Val(f"{self.pick(['any', 'all'])}({v.text})", BOOL, 0, 1, True)
        if form == "vec_eq":
            vt = Ty(self.pick(["float", "int"]), self.num(2, 4))
            a, b = self.sub(scope, vt, depth, exact=True), self.sub(scope, vt, depth, exact=True)
            return Val(f"({a.text} {self.pick(['==', '!='])} {b.text})", BOOL, 0, 1, True)
        src = self.sub(scope, Ty(self.pick(["int", "float"])), depth, exact=True)
        return Val(f"bool({src.text})", BOOL, 0, 1, True, const=src.const)

    # ---- matrices
    def mat_expr(self, scope: Scope, n: int, depth: int, exact: bool) -> Val | None:
        ty = Ty("mat", n)
        form = self.pick(["leaf", "columns", "scalars", "diagonal", "block", "matmul", "add", "scale", "transpose",
                          "call"])
        if form == "leaf":
            return self.leaf(scope, ty, exact)
        if form == "columns":
            cols = [self.sub(scope, Ty("float", n), depth, exact) for _ in range(n)]
            return self.mat_of(ty, cols)
        if form == "scalars":
            parts = [self.sub(scope, FLOAT, 1, exact) for _ in range(n * n)]
            return self.mat_of(ty, parts)
        if form == "diagonal":
            d = self.sub(scope, FLOAT, depth, exact)
            return replace(d, text=f"{ty.name}({d.text})", ty=ty, lo=min(d.lo, 0.0), hi=max(d.hi, 0.0))
        if form == "block":
            big = self.num(n, 4)
            m = self.sub(scope, Ty("mat", big), depth, exact)
            if big == n:
                return m
            return replace(m, text=f"{ty.name}({m.text})", ty=ty, lo=min(m.lo, 0.0), hi=max(m.hi, 1.0))
        if form == "matmul":
            a, b = self.sub(scope, ty, depth, exact), self.sub(scope, ty, depth, exact)
            lo, hi = iv_mul(a, b)
            err = n * (a.total * b.mag + b.total * a.mag + a.total * b.total) + n * rnd(n * max(abs(lo), abs(hi)))
            return float_val(f"({a.text} @ {b.text})", ty, n * min(lo, 0), n * max(hi, 0), exact=a.exact and b.exact,
                             bits=a.bits + b.bits, err=err, rounding=float(n), const=a.const and b.const)
        if form == "add":
            a, b = self.sub(scope, ty, depth, exact), self.sub(scope, ty, depth, exact)
            return self.arith(self.pick(["+", "-"]), a, b, ty)
        if form == "scale":
            a = self.sub(scope, ty, depth, exact)
            if self.coin():
                s = self.sub(scope, FLOAT, depth, exact)
                return self.arith("*", a, s, ty) if self.coin() else self.arith("*", s, a, ty)
            k = self.num(1, 2)
            return float_val(f"({a.text} / {fmt_float(2.0**k)})", ty, a.lo / 2**k, a.hi / 2**k, exact=a.exact,
                             bits=a.bits + k, err=a.err / 2**k, rel=a.rel, rounding=0.0, const=a.const)
        if form == "transpose":
            a = self.sub(scope, ty, depth, exact)
            return replace(a, text=f"transpose({a.text})")
        return self.call_helper(scope, ty, depth, exact)

    def mat_of(self, ty: Ty, parts: list[Val]) -> Val:
        lo, hi = hull(*parts)
        return Val(f"{ty.name}({', '.join(p.text for p in parts)})", ty, min(lo, 0.0), max(hi, 0.0),
                   all(p.exact for p in parts), max(p.bits for p in parts), max(p.err for p in parts),
                   all(p.const for p in parts), rel=max(p.rel for p in parts))

    # ---- helper calls
    def call_helper(self, scope: Scope, ty: Ty, depth: int, exact: bool, only: Helper | None = None) -> Val | None:
        cands = [h for h in scope.helpers if h.ret.ty == ty and (h.ret.exact or not exact) and only in (None, h)
                 and (h.texture_param is None or scope.texture is not None)
                 and (h.uniform_param is None or scope.uniform_block is not None)]
        if not cands:
            return None
        h = self.pick(cands)
        args: list[str] = []
        keyword = self.rare(4)
        for p in h.params:
            if p.name in h.defaults and self.coin():
                continue  # leave it to its default
            if p.ty.kind == "texture":
                a = scope.texture or ""
            elif p.ty.kind == "uniform":
                a = scope.uniform_block or ""
            else:
                a = self.fit(scope, self.sub(scope, p.ty, depth, p.exact), p).text
            args.append(f"{p.name}={a}" if keyword else a)
        if keyword and self.coin():
            args.reverse()
        scope.flags.use(h.family)
        r = h.ret
        return Val(f"{h.name}({', '.join(args)})", r.ty, r.lo, r.hi, r.exact, r.bits, r.err, rel=r.rel)

    # -- fitting a value into a slot
    def fit(self, scope: Scope, v: Val, slot: Slot) -> Val:
        """`v` made to satisfy `slot`: clamped into its interval, quantised to its bits; a
        literal instead when it can't be (inexact for an exact slot, too much error)."""
        if (slot.exact and not v.exact) or not slot.admits(v):
            v = self.literal(slot.ty)
        if slot.exact and slot.ty.floaty and v.bits > slot.bits:
            if slot.ty.kind == "mat":
                v = self.literal(slot.ty)
            else:
                q = 2.0**slot.bits
                v = Val(f"(floor({v.text} * {fmt_float(q)}) / {fmt_float(q)})", v.ty, math.floor(v.lo * q) / q,
                        math.ceil(v.hi * q) / q, True, slot.bits, 0.0, v.const)
        return self._clamp(v, slot)

    def _clamp(self, v: Val, slot: Slot) -> Val:
        if v.ty.kind == "bool" or (slot.lo <= v.lo and v.hi <= slot.hi):
            return v
        if v.ty.kind == "mat":  # no clamp for matrices: a diagonal literal inside the interval
            d = self.float_literal(max(-2.0, slot.lo), min(2.0, slot.hi))
            return Val(f"{v.ty.name}({d.text})", v.ty, min(d.lo, 0.0), max(d.hi, 0.0), True, d.bits, 0.0, True)
        if v.ty.kind == "float":
            lo, hi = fmt_float(slot.lo), fmt_float(slot.hi)
        else:
            lo, hi = str(int(slot.lo)), str(int(slot.hi))
        return replace(v, text=f"clamp({v.text}, {lo}, {hi})", lo=max(min(v.lo, slot.hi), slot.lo),
                       hi=min(max(v.hi, slot.lo), slot.hi))

    def slot_for(self, scope: Scope, name: str, v: Val) -> Slot:
        """A new local's declared interval: the first value's, widened (0 included: Python
        scoping makes a local assigned in a branch visible, zero, after it)."""
        if v.ty.kind == "bool":
            return Slot(name, v.ty, 0, 1, True)
        if v.ty.kind in ("int", "uint"):
            lo = min(v.lo, 0, -16 if v.ty.kind == "int" else 0)
            hi = max(v.hi, 16)
            return Slot(name, v.ty, max(lo, -1024), min(hi, 1024), True)
        mag = max(v.mag, 1.0)
        bound = min(64.0, 2.0 ** math.ceil(math.log2(mag)))
        err = 0.0 if v.exact else max(v.err, scope.budget / 4)
        rel = 0.0 if v.exact else max(v.rel, scope.budget / 4)
        return Slot(name, v.ty, -bound, bound, v.exact, max(v.bits, 3) if v.exact else 0, err, rel=rel)

    # -- statements
    def local_type(self) -> Ty:
        return self.pick([FLOAT, VEC2, VEC3, VEC4, INT, FLOAT, VEC3, BOOL, Ty("int", 2), UINT, Ty("mat", 2),
                          Ty("mat", 3), Ty("mat", 4), Ty("int", 3), Ty("uint", 2), Ty("bool", 2), Ty("int", 4)])

    def writable(self, scope: Scope, pred: Callable[[Slot], bool] = lambda s: True) -> list[Slot]:
        return [s for s in scope.slots if s.writable and pred(s)]

    def block(self, scope: Scope, lines: list[str], indent: str, count: int) -> None:
        """`count` statements; a block never ends in a bare `return`/`break` (what follows
        would be dead code)."""
        start = len(lines)
        for _ in range(count):
            kinds = ["local", "local", "assign", "augassign", "component", "if", "for", "while", "early_return"]
            if scope.helpers:
                kinds += ["call", "call"]
            if scope.loop_depth:
                kinds += ["break", "continue"]
            if scope.stage == "fragment":
                kinds.append("discard")
            kinds += ["pass"]
            kind = self.pick(kinds)
            if kind in ("if", "for", "while") and (scope.block_depth >= 2 or (kind != "if" and scope.loop_depth >= 2)):
                kind = "local"
            getattr(self, f"s_{kind}")(scope, lines, indent)
        if len(lines) == start:
            lines.append(f"{indent}pass")

    def depth(self) -> int:
        return self.num(1, 3)

    def s_local(self, scope: Scope, lines: list[str], indent: str) -> None:
        ty = self.local_type()
        exact = ty.kind in ("int", "uint", "bool") or self.coin()
        name = self.fresh("x")
        v = self.expr(scope, ty, self.depth(), exact)
        slot = self.slot_for(scope, name, v)
        v = self.fit(scope, v, slot)
        form = self.pick(["plain", "annotated", "zero"])
        if form == "zero" and scope.block_depth == 0:
            lines.append(f"{indent}{name}: {ty.name}")  # declared, zero
        elif form == "annotated":
            lines.append(f"{indent}{name}: {ty.name} = {v.text}")
        else:
            lines.append(f"{indent}{name} = {v.text}")
        scope.slots.append(replace(slot, local=True))

    def s_call(self, scope: Scope, lines: list[str], indent: str) -> None:
        """`x = h(...)`: a helper's result in a new local."""
        h = self.pick(scope.helpers)
        v = self.call_helper(scope, h.ret.ty, self.depth(), False, only=h)
        if v is None:
            return self.s_local(scope, lines, indent)
        name = self.fresh("x")
        slot = self.slot_for(scope, name, v)
        lines.append(f"{indent}{name} = {self.fit(scope, v, slot).text}")
        scope.slots.append(replace(slot, local=True))

    def s_assign(self, scope: Scope, lines: list[str], indent: str) -> None:
        targets = self.writable(scope)
        if not targets:
            return self.s_local(scope, lines, indent)
        t = self.pick(targets)
        v = self.fit(scope, self.expr(scope, t.ty, self.depth(), t.exact), t)
        lines.append(f"{indent}{t.name} = {v.text}")

    def s_augassign(self, scope: Scope, lines: list[str], indent: str) -> None:
        targets = self.writable(scope, lambda s: s.ty.kind != "bool")
        if not targets:
            return self.s_local(scope, lines, indent)
        t = self.pick(targets)
        self.update(scope, lines, indent, t, t.name, t.read())

    def update(self, scope: Scope, lines: list[str], indent: str, slot: Slot, target: str, cur: Val) -> None:
        """`target op= e` when the result provably stays in `slot`, else `target = fit(target op e)`."""
        ty = cur.ty
        ops = {"float": ["+", "-", "*", "/", "//", "%", "**"],
               "int": ["+", "-", "*", "//", "%", "&", "|", "^", "<<", ">>"],
               "uint": ["+", "*", "//", "%", "&", "|", "^", ">>"], "mat": ["@", "+", "-", "*"]}[ty.kind]
        op = self.pick(ops)
        d = self.depth()
        res: Val | None
        if ty.kind == "float" or ty.kind == "mat":
            if op in ("+", "-"):
                e = self.expr(scope, ty, d, slot.exact)
                res = self.arith(op, cur, e, ty)
            elif op == "*":
                e = self.expr(scope, FLOAT if (ty.kind == "mat" or self.coin()) else ty, d, slot.exact)
                res = self.arith("*", cur, e, ty)
            elif op == "@":
                e = self.expr(scope, ty, d, slot.exact)
                lo, hi = iv_mul(cur, e)
                n = ty.n
                err = n * (cur.total * e.mag + e.total * cur.mag + cur.total * e.total) + n * rnd(
                    n * max(abs(lo), abs(hi)))
                res = float_val(f"({cur.text} @ {e.text})", ty, n * min(lo, 0), n * max(hi, 0),
                                exact=cur.exact and e.exact, bits=cur.bits + e.bits, err=err, rounding=float(n))
            elif op == "/":
                k = self.num(1, 2)
                e = Val(fmt_float(2.0**k), FLOAT, 2.0**k, 2.0**k, True, 0, 0.0, True)
                res = float_val(f"({cur.text} / {e.text})", ty, cur.lo / 2**k, cur.hi / 2**k, exact=cur.exact,
                                bits=cur.bits + k, err=cur.err / 2**k, rel=cur.rel, rounding=0.0)
            elif op == "**":
                e = Val("2", INT, 2, 2, True, const=True)
                lo = 0.0 if cur.lo <= 0 <= cur.hi else cur.minabs**2
                res = float_val(f"({cur.text} ** 2)", ty, lo, cur.mag**2, exact=cur.exact, bits=cur.bits * 2,
                                err=2 * cur.err * cur.mag * 1.01, rel=2 * cur.rel * 1.01, rounding=2.0)
            else:  # // and % by a power of two: exact values only
                if not slot.exact:
                    return self.s_assign(scope, lines, indent)
                k = self.num(-1, 2)
                dv = 2.0**k
                e = Val(fmt_float(dv), FLOAT, dv, dv, True, max(0, -k), 0.0, True)
                if op == "//":
                    res = Val(f"({cur.text} // {e.text})", ty, math.floor(cur.lo / dv), math.floor(cur.hi / dv), True)
                else:
                    res = Val(f"({cur.text} % {e.text})", ty, 0.0, dv, True, max(cur.bits, e.bits))
        else:
            if op in ("//", "%"):
                dv = self.pick([2, 3, -2, 5, -3]) if ty.kind == "int" else self.pick([2, 3, 5])
                e = Val(fmt_int(dv), INT, dv, dv, True, const=True)
                if op == "//":
                    q = sorted((cur.lo / dv, cur.hi / dv))
                    res = Val(f"({cur.text} // {e.text})", ty, math.floor(q[0]), math.floor(q[1]), True)
                else:
                    res = Val(f"({cur.text} % {e.text})", ty, min(0, dv + 1), max(0, dv - 1), True)
            elif op in ("<<", ">>"):
                sh = self.num(0, 2)
                e = Val(str(sh), INT, sh, sh, True, const=True)
                if op == "<<":
                    res = Val(f"({cur.text} << {sh})", ty, cur.lo * 2**sh, cur.hi * 2**sh, True)
                else:
                    res = Val(f"({cur.text} >> {sh})", ty, math.floor(cur.lo / 2**sh), math.floor(cur.hi / 2**sh), True)
            else:
                e = self.expr(scope, ty, d)
                if op in ("&", "|", "^"):
                    p = 1 << max(1, int(max(cur.mag, e.mag) + 1).bit_length())
                    lo = -p if (cur.lo < 0 or e.lo < 0) else 0
                    res = Val(f"({cur.text} {op} {e.text})", ty, lo, p, True)
                elif op == "*":
                    lo, hi = iv_mul(cur, e)
                    res = Val(f"({cur.text} * {e.text})", ty, lo, hi, True)
                elif op == "+":
                    res = Val(f"({cur.text} + {e.text})", ty, cur.lo + e.lo, cur.hi + e.hi, True)
                else:
                    res = Val(f"({cur.text} - {e.text})", ty, cur.lo - e.hi, cur.hi - e.lo, True)
            if res.mag > MAX_INT:
                return
        if not scope.accepts(res):
            return
        scope.flags.use(res.family)
        in_range = slot.lo <= res.lo and res.hi <= slot.hi
        keeps = (res.exact or not slot.exact) and slot.admits(res) and (
            not slot.exact or not ty.floaty or res.bits <= slot.bits)
        form = self.pick(["augmented", "plain"])
        if keeps and in_range and form == "augmented":
            lines.append(f"{indent}{target} {op}= {e.text}")
        elif keeps and ty.kind != "mat" and form == "augmented":
            # the augmented form, then back into the slot's interval (nothing reads in between)
            lines.append(f"{indent}{target} {op}= {e.text}")
            lines.append(f"{indent}{target} = {self._clamp(replace(res, text=target), slot).text}")
        else:
            lines.append(f"{indent}{target} = {self.fit(scope, res, slot).text}")

    def s_component(self, scope: Scope, lines: list[str], indent: str) -> None:
        """`v.xz = e`, `v[i] = e`, `v.y += e`, `m[i] = column`, `m[i][j] = e`."""
        targets = self.writable(scope, lambda s: s.ty.is_vector or s.ty.kind == "mat")
        if not targets:
            return self.s_local(scope, lines, indent)
        t = self.pick(targets)
        if t.ty.kind == "mat":
            i = self.index_expr(scope, t.ty.n, 2)
            if self.coin():
                part = Slot(f"{t.name}[{i.text}]", Ty("float", t.ty.n), t.lo, t.hi, t.exact, t.bits, t.err, rel=t.rel)
            else:
                j = self.int_literal(0, t.ty.n - 1)
                part = Slot(f"{t.name}[{i.text}][{j.text}]", FLOAT, t.lo, t.hi, t.exact, t.bits, t.err, rel=t.rel)
        else:
            form = self.pick(["swizzle", "index"])
            if form == "index":
                i = self.index_expr(scope, t.ty.n, 2)
                part = Slot(f"{t.name}[{i.text}]", t.ty.of(1), t.lo, t.hi, t.exact, t.bits, t.err, rel=t.rel)
            else:
                k = self.num(1, t.ty.n)
                comps = self.draw_distinct(t.ty.n, k)
                letters = RGBA if self.rare(3) else SWIZZLE
                sw = "".join(letters[c] for c in comps)
                part = Slot(f"{t.name}.{sw}", t.ty.of(k), t.lo, t.hi, t.exact, t.bits, t.err, rel=t.rel)
        if part.ty.kind != "bool" and self.coin():
            self.update(scope, lines, indent, part, part.name, part.read())
            return
        v = self.fit(scope, self.expr(scope, part.ty, self.depth(), part.exact), part)
        lines.append(f"{indent}{part.name} = {v.text}")

    def draw_distinct(self, n: int, k: int) -> list[int]:
        pool = list(range(n))
        out = []
        for _ in range(k):
            c = self.pick(pool)
            pool.remove(c)
            out.append(c)
        return out

    def cond(self, scope: Scope) -> Val:
        """A condition; one that folds to a constant is drawn again (once)."""
        c = self.expr(scope, BOOL, self.num(1, 3))
        return self.expr(scope, BOOL, self.num(1, 3)) if c.const else c

    def nested(self, scope: Scope, **kw: object) -> Scope:
        return scope.child(block_depth=scope.block_depth + 1, uniform_cf=False, **kw)

    def s_if(self, scope: Scope, lines: list[str], indent: str) -> None:
        inner = indent + "    "
        lines.append(f"{indent}if {self.cond(scope).text}:")
        self.block(self.nested(scope), lines, inner, self.num(1, 3))
        for _ in range(self.num(0, 2)):
            lines.append(f"{indent}elif {self.cond(scope).text}:")
            self.block(self.nested(scope), lines, inner, self.num(1, 2))
        if self.coin():
            lines.append(f"{indent}else:")
            self.block(self.nested(scope), lines, inner, self.num(1, 2))
        scope.uniform_cf = False

    def s_for(self, scope: Scope, lines: list[str], indent: str) -> None:
        name = self.fresh("i")
        form = self.pick(["n", "ab", "abs", "dynamic"])
        if form == "n":
            n = self.num(0, 6)
            spec, lo, hi = f"range({n})", 0, max(n - 1, 0)
        elif form == "ab":
            a = self.num(-4, 4)
            b = self.num(a, a + 6)
            spec, lo, hi = f"range({fmt_int(a)}, {fmt_int(b)})", a, max(b - 1, a)
        elif form == "abs":
            a = self.num(-6, 6)
            step = self.pick([2, -1, -2, 3, 1, -3])
            b = a + step * self.num(0, 4) + self.num(0, 1) * (1 if step > 0 else -1)
            spec = f"range({fmt_int(a)}, {fmt_int(b)}, {fmt_int(step)})"
            lo, hi = min(a, b), max(a, b)
        else:
            stop = self.expr(scope, INT, 2)
            if not (-8 <= stop.lo and stop.hi <= 8):
                stop = Val(f"clamp({stop.text}, 0, 6)", INT, max(min(stop.lo, 6), 0), min(max(stop.hi, 0), 6), True)
            start = self.int_literal(-2, 2) if self.coin() else Val("0", INT, 0, 0, True, const=True)
            spec = f"range({stop.text})" if start.text == "0" else f"range({start.text}, {stop.text})"
            lo, hi = min(start.lo, stop.lo), max(start.hi, stop.hi)
        var = Slot(name, INT, lo, hi, True, writable=False)
        lines.append(f"{indent}for {name} in {spec}:")
        scope.slots.append(var)
        self.block(self.nested(scope, loop_depth=scope.loop_depth + 1), lines, indent + "    ", self.num(1, 3))
        scope.slots.remove(var)  # visible only inside its loop
        scope.uniform_cf = False

    def s_while(self, scope: Scope, lines: list[str], indent: str) -> None:
        counter = self.fresh("n")
        cap = self.num(1, 6)
        lines.append(f"{indent}{counter} = 0")
        cond = f"{counter} < {cap}"
        if self.coin():
            cond += f" and {self.cond(scope).text}"
        lines.append(f"{indent}while {cond}:")
        lines.append(f"{indent}    {counter} += 1")
        # the counter is the loop's own: nothing else writes it, so the loop ends. While Mesa
        # miscompiles `counter == 0` in the body (KNOWN_BUGS "while_counter"), the body can't read it.
        if "while_counter" not in self.avoid:
            scope.slots.append(Slot(counter, INT, 0, cap, True, writable=False, local=True))
        self.block(self.nested(scope, loop_depth=scope.loop_depth + 1), lines, indent + "    ", self.num(1, 3))
        scope.uniform_cf = False

    def s_break(self, scope: Scope, lines: list[str], indent: str) -> None:
        lines.append(f"{indent}if {self.cond(scope).text}:")
        lines.append(f"{indent}    break")

    def s_continue(self, scope: Scope, lines: list[str], indent: str) -> None:
        lines.append(f"{indent}if {self.cond(scope).text}:")
        lines.append(f"{indent}    continue")

    def s_discard(self, scope: Scope, lines: list[str], indent: str) -> None:
        lines.append(f"{indent}if {self.cond(scope).text}:")
        lines.append(f"{indent}    discard()")
        scope.uniform_cf = False

    def s_pass(self, scope: Scope, lines: list[str], indent: str) -> None:
        comment = self.pick(["pass", "'a comment'", '"""a docstring-like comment"""'])
        lines.append(f"{indent}{comment}")

    def s_early_return(self, scope: Scope, lines: list[str], indent: str) -> None:
        c = self.cond(scope)
        lines.append(f"{indent}if {c.text}:")
        lines.append(f"{indent}    return {self.return_value(scope)}")
        scope.uniform_cf = False

    def return_value(self, scope: Scope, final: bool = False) -> str:
        """What a `return` gives: fitted to the function's declared return (for an entry,
        mostly built from its locals, so the output depends on the computation)."""
        if scope.varyings is not None:
            fields = []
            for f in scope.varyings:
                v = self.output(scope, f.ty) if final else self.expr(scope, f.ty, self.depth(), f.exact)
                v = self.fit(scope, v, f)
                text = self.anchored(scope, v) if final and f.name == "position" else v.text
                fields.append(f"{f.name}={text}")
            return f"V({', '.join(fields)})"
        assert scope.ret is not None
        v = self.output(scope, scope.ret.ty) if final or scope.stage != "helper" else self.expr(
            scope, scope.ret.ty, self.depth(), scope.ret.exact)
        v = self.fit(scope, v, scope.ret)
        scope.returned.append(v)
        return self.anchored(scope, v) if final and scope.stage != "helper" else v.text

    def output(self, scope: Scope, ty: Ty) -> Val:
        """A value of `ty` made mostly of the function's locals."""
        locals_ = [s for s in scope.slots if s.local][-6:]
        if not locals_ or ty.kind == "bool" or self.rare(5):
            return self.expr(scope, ty, self.depth(), ty.kind != "float")
        parts: list[Val] = []
        width = 0
        for s in reversed(locals_):
            if width >= ty.n:
                break
            v = self.as_kind(s.read(), ty.kind)
            if v is None:
                continue
            if v.ty.n > ty.n - width:
                v = self.swizzle(v, ty.n - width)
            parts.append(v)
            width += v.ty.n
        if ty.kind == "mat":
            return self.expr(scope, ty, self.depth())
        if not parts:
            return self.expr(scope, ty, self.depth(), ty.kind != "float")
        if width < ty.n:
            parts.append(self.expr(scope, ty.of(ty.n - width), 1, ty.kind != "float"))
        if len(parts) == 1 and parts[0].ty == ty:
            return parts[0]
        return self.construct(ty, parts)

    def as_kind(self, v: Val, kind: str) -> Val | None:
        """`v` as a vector/scalar of component kind `kind` (a matrix gives its first column)."""
        if v.ty.kind == "mat":
            v = replace(v, text=f"{v.text}[0]", ty=Ty("float", v.ty.n))
        if v.ty.kind == kind:
            return v
        if kind == "float":
            lo, hi = (0.0, 1.0) if v.ty.kind == "bool" else (float(v.lo), float(v.hi))
            return Val(f"{Ty(kind, v.ty.n).name}({v.text})", Ty(kind, v.ty.n), lo, hi, True)
        if kind == "int" and v.ty.kind in ("uint", "bool"):
            return Val(f"{Ty(kind, v.ty.n).name}({v.text})", Ty(kind, v.ty.n), v.lo, v.hi, True)
        if kind == "uint" and v.ty.kind == "bool":
            return Val(f"{Ty(kind, v.ty.n).name}({v.text})", Ty(kind, v.ty.n), 0, 1, True)
        return None

    def anchored(self, scope: Scope, v: Val) -> str:
        """The final value, plus `0.0 * <built-in>` of the entry's loosest family: the tolerance
        `crossval.family_of` picks from the IR is then the one the writer budgeted for, even
        where the built-in that needed it folded away or sits in dead code."""
        fam = scope.flags.family
        if fam == "arithmetic" or v.ty.kind != "float":
            return v.text
        x = scope.anchor
        term = {"texture": f"texel_fetch({scope.texture}, ivec2(0, 0)).x", "transcendental": f"sin({x})",
                "derivative": f"dpdx({x})"}[fam]
        return f"({v.text} + {term} * 0.0)"

    # -- the program
    def program(self) -> Generated:
        out: list[str] = []
        if self.rare(4):
            out += ['"""A generated effect."""', ""]
        out += ["from shaderkit.lang import *", ""]
        module: list[Slot] = []
        options: dict[str, object] = {}
        self.constants(out, module)
        self.options(out, module, options)
        texture = None
        if self.allow_textures and self.rare(3):
            texture = "tex"
            wrap = self.pick(["repeat", "clamp", "mirror"])
            out += [f'tex = Texture2D(filter="linear", wrap="{wrap}")', ""]
        if self.rare(6):
            out += [f'state = RenderState(blend="{self.pick(["opaque", "alpha", "additive"])}", cull="none")', ""]
        uniforms = self.uniform_block(out)
        stages = self.pick(["fragment", "vertex+fragment", "vertex", "fragment+compute", "compute", "all"])
        has_k, has_w = self.coin(), self.rare(3)
        self.stage_structs(out, stages, has_k, has_w)
        helpers: list[Helper] = []
        for _ in range(self.num(0, 3)):
            helpers.append(self.helper(out, module, helpers, texture, uniforms))
        entries = []
        if "vertex" in stages or stages == "all":
            entries.append(self.vertex_entry(out, module, helpers, texture, uniforms, has_k, has_w))
        if "fragment" in stages or stages == "all":
            entries.append(self.fragment_entry(out, module, helpers, texture, uniforms, has_k, has_w))
        if "compute" in stages or stages == "all":
            entries.append(self.compute_entry(out, module, helpers, texture, uniforms))
        return Generated("\n".join(out).rstrip() + "\n", options, entries)

    def constants(self, out: list[str], module: list[Slot]) -> None:
        for _ in range(self.num(0, 2)):
            name = f"K{len(module)}"
            ty = self.pick([FLOAT, INT, VEC2, VEC3])
            v = self.literal(ty)
            if ty == FLOAT and module and module[-1].ty == FLOAT and self.coin():
                prev = module[-1]
                v = self.arith("+", prev.read(), v, FLOAT)  # a constant defined by another
            out.append(f"{name}: {ty.name} = {v.text}" if self.coin() else f"{name} = {v.text}")
            module.append(Slot(name, ty, v.lo, v.hi, v.exact, v.bits, v.err, writable=False, const=True, rel=v.rel))
        if module:
            out.append("")

    def options(self, out: list[str], module: list[Slot], options: dict[str, object]) -> None:
        """Compile-time options; the program is valid for every value, and `options` picks the
        variant the differential check compiles."""
        if self.coin():
            name = f"F{len(options)}"
            out.append(f"{name} = option({self.coin()})")
            options[name] = self.coin()
            module.append(Slot(name, BOOL, 0, 1, True, writable=False, const=True))
        if self.coin():
            name = f"M{len(options)}"
            out.append(f"{name} = option(2, choices=[1, 2, 3])")
            options[name] = self.pick([2, 1, 3])
            module.append(Slot(name, INT, 1, 3, True, writable=False, const=True))
        if self.rare(3):
            name = f"G{len(options)}"
            out.append(f"{name} = option(0.5, choices=[0.25, 0.5, 1.0])")
            options[name] = self.pick([0.5, 0.25, 1.0])
            module.append(Slot(name, FLOAT, 0.25, 1.0, True, 2, writable=False, const=True))
        if options:
            out.append("")

    def uniform_block(self, out: list[str]) -> list[Slot] | None:
        """`class P(Uniforms)` with defaults (the runtimes bind the defaults): a std140 / WGSL
        layout test with every field type."""
        if not self.coin():
            return None
        out.append("class P(Uniforms):")
        slots = []
        for k in range(self.num(1, 5)):
            types = [FLOAT, VEC3, VEC2, VEC4, INT, Ty("mat", 3), BOOL, UINT, Ty("int", 3), Ty("mat", 2), Ty("mat", 4),
                     Ty("uint", 2), Ty("int", 2)]
            ty = self.pick(types)
            v = self.literal(ty)
            name = f"u{k}"
            out.append(f"    {name}: {ty.name} = {v.text}")
            slots.append(Slot(f"p.{name}", ty, v.lo, v.hi, True, v.bits, 0.0, writable=False))
        out.append("")
        return slots

    def stage_structs(self, out: list[str], stages: str, has_k: bool, has_w: bool) -> None:
        out += ["class A(Attributes):", "    pos: vec2", "    ai: int", "    aw: float", ""]
        out += ["class V(Varyings):", "    position: vec4 = builtin.position", "    uv: vec2"]
        if has_k:
            out.append("    k: int")
        if has_w:
            out.append("    w: float")
        out.append("")
        if "compute" in stages or stages == "all":
            out += ["class CS(Attributes):", "    gid: uvec3 = builtin.global_invocation_id",
                    "    lidx: uint = builtin.local_invocation_index", ""]

    def params_text(self, params: list[Slot], defaults: dict[str, Val]) -> str:
        parts = []
        for p in params:
            tyname = {"texture": "Texture2D", "uniform": "P"}.get(p.ty.kind, p.ty.name)
            d = defaults.get(p.name)
            parts.append(f"{p.name}: {tyname}" + (f" = {d.text}" if d is not None else ""))
        return ", ".join(parts)

    def helper(self, out: list[str], module: list[Slot], helpers: list[Helper], texture: str | None,
               uniforms: list[Slot] | None) -> Helper:
        name = self.fresh("h")
        params: list[Slot] = []
        defaults: dict[str, Val] = {}
        for _ in range(self.num(0, 3)):
            ty = self.local_type()
            bound = self.pick([4.0, 1.0, 16.0, 64.0])
            exact = ty.kind in ("int", "uint", "bool") or self.coin()
            if ty.kind in ("int", "uint"):
                lo, hi = (0 if ty.kind == "uint" else -int(bound)), int(bound)
            else:
                lo, hi = -bound, bound
            p = Slot(self.fresh("a"), ty, lo, hi, exact, 4 if exact else 0, 0.0 if exact else ARITH_BUDGET / 4,
                     rel=0.0 if exact else ARITH_BUDGET / 4)
            params.append(p)
        tex_param = uni_param = None
        if texture is not None and self.rare(3):
            tex_param = self.fresh("t")
            params.insert(0, Slot(tex_param, Ty("texture"), 0, 0, True, writable=False))
        if uniforms is not None and self.rare(3):
            uni_param = self.fresh("q")
            params.append(Slot(uni_param, Ty("uniform"), 0, 0, True, writable=False))
        last = params[-1] if params else None
        if last is not None and last.ty.kind not in ("mat", "texture", "uniform") and self.rare(3):
            defaults[last.name] = self._clamp(self.literal(last.ty), last)  # only the last: Python's rule
        rty = self.local_type()
        rexact = rty.kind in ("int", "uint", "bool") or self.coin()
        bound = self.pick([4.0, 1.0, 16.0, 64.0])
        ret = Slot("", rty, -bound if rty.kind != "uint" else 0, bound, rexact, 4 if rexact else 0,
                   0.0 if rexact else TRANS_BUDGET, rel=0.0 if rexact else TRANS_BUDGET)
        visible = [p for p in params if p.ty.kind not in ("texture", "uniform")]
        if uni_param is not None and uniforms is not None:
            visible += [replace(u, name=f"{uni_param}.{u.name.split('.', 1)[1]}") for u in uniforms]
        scope = Scope(slots=[*module, *visible], stage="helper", ret=ret, flags=Flags(), helpers=list(helpers),
                      texture=tex_param, uniform_block=None)
        scope.anchor = next((p.name for p in params if p.ty == FLOAT), "0.0")
        out.append(f"def {name}({self.params_text(params, defaults)}) -> {rty.name}:")
        lines: list[str] = []
        self.block(scope, lines, "    ", self.num(0, 4))
        lines.append(f"    return {self.return_value(scope)}")
        out += lines + [""]
        err = max((v.err for v in scope.returned), default=0.0)
        rel = max((v.rel for v in scope.returned), default=0.0)
        return Helper(name, params, defaults, replace(ret, err=err, rel=rel), scope.flags.family, tex_param, uni_param)

    def entry_scope(self, module: list[Slot], helpers: list[Helper], texture: str | None,
                    uniforms: list[Slot] | None, stage: str, inputs: list[Slot], ret: Slot | None) -> Scope:
        slots = [*module, *inputs, *(uniforms or [])]
        return Scope(slots=slots, stage=stage, ret=ret, flags=Flags(), helpers=helpers, texture=texture,
                     uniform_block="p" if uniforms is not None else None,
                     inputs=[s for s in inputs if s.ty.kind == "float" and not s.exact])

    def entry_params(self, first: str, uniforms: list[Slot] | None) -> str:
        params = [first] + (["p: P"] if uniforms is not None else [])
        return ", ".join(reversed(params) if self.rare(3) else params)

    def fragment_entry(self, out: list[str], module: list[Slot], helpers: list[Helper], texture: str | None,
                       uniforms: list[Slot] | None, has_k: bool, has_w: bool) -> str:
        inputs = [Slot("v.uv", VEC2, 0.0, 1.0, True, UV_BITS, writable=False)]
        if has_k:
            inputs.append(Slot("v.k", INT, -3, 3, True, writable=False))
        if has_w:
            inputs.append(Slot("v.w", FLOAT, 0.0, 1.0, False, 0, 0.0, writable=False))
        if self.rare(4):
            # the window position: pixel centres, depth 0.5, 1 / w = 1
            inputs.append(Slot("v.position", VEC4, 0.0, float(GRID), True, 1, writable=False))
        ret = Slot("", VEC4, -64.0, 64.0, False, 0, BUDGET["derivative"])
        scope = self.entry_scope(module, helpers, texture, uniforms, "fragment", inputs, ret)
        scope.anchor = "v.uv.x"
        out += ["@fragment", f"def fs({self.entry_params('v: V', uniforms)}) -> vec4:"]
        self.entry_body(scope, out)
        return "fs"

    def vertex_entry(self, out: list[str], module: list[Slot], helpers: list[Helper], texture: str | None,
                     uniforms: list[Slot] | None, has_k: bool, has_w: bool) -> str:
        inputs = [Slot("a.pos", VEC2, -1.0, 1.0, False, 0, 0.0, writable=False),
                  Slot("a.ai", INT, -8, 8, True, writable=False),
                  Slot("a.aw", FLOAT, 0.0, 1.0, False, 0, 0.0, writable=False)]
        varyings = [Slot("position", VEC4, -64.0, 64.0, False, 0, 0.0), Slot("uv", VEC2, -64.0, 64.0, False, 0, 0.0)]
        if has_k:
            varyings.append(Slot("k", INT, -64, 64, True))
        if has_w:
            varyings.append(Slot("w", FLOAT, -64.0, 64.0, False, 0, 0.0))
        scope = self.entry_scope(module, helpers, texture, uniforms, "vertex", inputs, None)
        scope.varyings = varyings
        scope.anchor = "a.pos.x"
        out += ["@vertex", f"def vs({self.entry_params('a: A', uniforms)}) -> V:"]
        self.entry_body(scope, out)
        return "vs"

    def compute_entry(self, out: list[str], module: list[Slot], helpers: list[Helper], texture: str | None,
                      uniforms: list[Slot] | None) -> str:
        wg = self.pick([(4, 4, 1), (8, 8, 1), (16, 1, 1), (1, 1, 1)])
        inputs = [Slot("c.gid", Ty("uint", 3), 0, GRID - 1, True, writable=False),
                  Slot("c.lidx", UINT, 0, wg[0] * wg[1] - 1, True, writable=False)]
        rty = self.pick([VEC4, FLOAT, INT, Ty("int", 2), UINT, Ty("uint", 3), VEC2])
        if rty.kind == "float":
            ret = Slot("", rty, -64.0, 64.0, False, 0, BUDGET["derivative"])
        else:
            ret = Slot("", rty, 0 if rty.kind == "uint" else -1024, 1024, True)
        scope = self.entry_scope(module, helpers, texture, uniforms, "compute", inputs, ret)
        scope.anchor = "float(c.gid.x)"
        out += [f"@compute(workgroup_size={wg})", f"def cs({self.entry_params('c: CS', uniforms)}) -> {rty.name}:"]
        self.entry_body(scope, out)
        return "cs"

    def entry_body(self, scope: Scope, out: list[str]) -> None:
        lines: list[str] = []
        self.block(scope, lines, "    ", self.num(2, 7))
        ret = scope.ret
        if ret is not None:  # the output may carry the error the entry's family allows
            scope.ret = replace(ret, err=scope.budget / 2, rel=scope.budget / 2) if not ret.exact else ret
        if scope.varyings is not None:
            scope.varyings = [replace(f, err=scope.budget / 2, rel=scope.budget / 2) if not f.exact else f
                              for f in scope.varyings]
        lines.append(f"    return {self.return_value(scope, final=True)}")
        out += lines + [""]


def programs(*, textures: bool = True, derivatives: bool = True,
             avoid: frozenset[str] = KNOWN_BUGS) -> st.SearchStrategy[Generated]:
    """Random well-typed effects inside every target's defined domain (module docstring);
    `avoid` leaves out features with a known bug (`KNOWN_BUGS`; pass `frozenset()` for all)."""

    @st.composite
    def build(draw: Callable) -> Generated:
        return Writer(draw, allow_textures=textures, allow_derivatives=derivatives, avoid=avoid).program()

    return build()


@dataclass(frozen=True)
class Smooth:
    """A continuous float function, for `Writer.f_smooth`."""

    f: Callable[[float], float]
    df: Callable[[float], float]
    positive: float | None = None  # argument made `abs(x) + positive`
    domain: tuple[float, float] | None = None  # argument clamped into it
    abs_err: float = 0.0
    rel_err: float = 0.0
    ulps: float = 1.0
    dlog: Callable[[float], float] | None = None  # d ln f / dx, for functions whose error is relative


_T_ERR = 2.0**-19  # transcendental functions: what the model allows a driver (abs and relative)

SMOOTH: dict[str, Smooth] = {
    "sin": Smooth(math.sin, math.cos, domain=(-16.0, 16.0), abs_err=_T_ERR),
    "cos": Smooth(math.cos, lambda x: -math.sin(x), domain=(-16.0, 16.0), abs_err=_T_ERR),
    "tan": Smooth(math.tan, lambda x: 1 / math.cos(x) ** 2, domain=(-1.25, 1.25), abs_err=_T_ERR, rel_err=_T_ERR),
    "asin": Smooth(math.asin, lambda x: 1 / math.sqrt(1 - x * x), domain=(-0.875, 0.875), abs_err=_T_ERR),
    "acos": Smooth(math.acos, lambda x: -1 / math.sqrt(1 - x * x), domain=(-0.875, 0.875), abs_err=_T_ERR),
    "atan": Smooth(math.atan, lambda x: 1 / (1 + x * x), abs_err=_T_ERR),
    "exp": Smooth(math.exp, math.exp, domain=(-6.0, 6.0), rel_err=_T_ERR, dlog=lambda x: 1.0),
    "exp2": Smooth(lambda x: 2.0**x, lambda x: math.log(2) * 2.0**x, domain=(-8.0, 8.0), rel_err=_T_ERR,
                   dlog=lambda x: math.log(2)),
    "log": Smooth(math.log, lambda x: 1 / x, positive=0.5, abs_err=_T_ERR),
    "log2": Smooth(math.log2, lambda x: 1 / (x * math.log(2)), positive=0.5, abs_err=_T_ERR),
    "sqrt": Smooth(math.sqrt, lambda x: 0.5 / math.sqrt(x), positive=0.25, ulps=3.0, dlog=lambda x: 0.5 / x),
    "inversesqrt": Smooth(lambda x: 1 / math.sqrt(x), lambda x: -0.5 * x**-1.5, positive=0.25, rel_err=_T_ERR,
                          dlog=lambda x: 0.5 / x),
    "radians": Smooth(math.radians, lambda x: math.pi / 180, ulps=2.0),
    "degrees": Smooth(math.degrees, lambda x: 180 / math.pi, ulps=2.0),
    "smoothstep": Smooth(lambda x: x, lambda x: 1.0),  # handled in f_smooth
    "atan2": Smooth(lambda x: x, lambda x: 1.0),  # handled in f_smooth
}
