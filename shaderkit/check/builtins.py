"""Built-in functions: their overloads and how a call's argument types resolve.

Each built-in has a *family* that says how its arguments relate. Resolution picks the
component kind and width from the arguments, lets integer literals adapt to a float context,
and splats scalar arguments to the vector width, so the IR only ever holds calls whose
component-wise arguments share one type (WGSL requires it; GLSL accepts it).
"""

from __future__ import annotations

from dataclasses import dataclass

from shaderkit.ir.types import (
    BOOL,
    FLOAT,
    INT,
    Kind,
    Matrix,
    Scalar,
    TextureType,
    Type,
    Vector,
)

F = frozenset({Kind.FLOAT})
FI = frozenset({Kind.FLOAT, Kind.INT})
FIU = frozenset({Kind.FLOAT, Kind.INT, Kind.UINT})


@dataclass(unsafe_hash=True)
class Builtin:
    name: str
    family: str  # see `resolve`
    arity: int
    kinds: frozenset[Kind] = F
    splat: tuple[int, ...] = ()  # argument positions that may be a scalar when others are vectors
    fragment_only: bool = False
    doc: str = ""


def _cw(name: str, arity: int = 1, kinds=F, splat=(), doc="") -> Builtin:
    return Builtin(name, "componentwise", arity, kinds, splat, doc=doc)


BUILTINS: dict[str, Builtin] = {
    b.name: b
    for b in [
        _cw("abs", kinds=FI), _cw("sign", kinds=FI),
        _cw("floor"), _cw("ceil"), _cw("fract"), _cw("round", doc="half to even"), _cw("trunc"),
        _cw("mod", 2, splat=(1,)), _cw("min", 2, FIU, splat=(0, 1)), _cw("max", 2, FIU, splat=(0, 1)),
        _cw("clamp", 3, FIU, splat=(1, 2)), _cw("saturate"), _cw("mix", 3, splat=(2,)),
        _cw("step", 2, splat=(0,)), _cw("smoothstep", 3, splat=(0, 1)),
        _cw("sqrt"), _cw("inversesqrt"), _cw("pow", 2, splat=(1,)), _cw("exp"), _cw("exp2"), _cw("log"),
        _cw("log2"), _cw("sin"), _cw("cos"), _cw("tan"), _cw("asin"), _cw("acos"), _cw("atan"),
        _cw("atan2", 2), _cw("radians"), _cw("degrees"),
        Builtin("length", "reduce", 1), Builtin("distance", "reduce", 2), Builtin("dot", "reduce", 2),
        Builtin("cross", "cross", 2), _cw("normalize"), _cw("reflect", 2), Builtin("refract", "refract", 3),
        _cw("faceforward", 3),
        Builtin("transpose", "matrix", 1), Builtin("determinant", "matrix", 1),
        Builtin("any", "bvec", 1), Builtin("all", "bvec", 1),
        Builtin("sample", "texture", 2, fragment_only=True), Builtin("sample_lod", "texture", 3),
        Builtin("texel_fetch", "texture", 3), Builtin("texture_size", "texture", 2),
        Builtin("dpdx", "componentwise", 1, F, fragment_only=True),
        Builtin("dpdy", "componentwise", 1, F, fragment_only=True),
        Builtin("fwidth", "componentwise", 1, F, fragment_only=True),
    ]
}

# Arguments a texture built-in may leave out, with their default (the mip level).
TEXTURE_DEFAULTS = {"texel_fetch": 2, "texture_size": 1}

BUILTIN_CONSTANTS = {
    "PI": 3.141592653589793,
    "TAU": 6.283185307179586,
    "E": 2.718281828459045,
}


class ResolveError(Exception):
    def __init__(self, message: str, arg: int | None = None, hint: str | None = None):
        super().__init__(message)
        self.message = message
        self.arg = arg
        self.hint = hint


@dataclass
class Resolved:
    return_type: Type
    arg_types: list[Type]  # the type each argument must be coerced to (splats included)


def _width(t: Type) -> int | None:
    cls = t.__class__  # (the type classes have no subclasses)
    if cls is Vector:
        return t.size  # type: ignore[attr-defined]
    if cls is Scalar:
        return 1
    return None


def _shape(kind: Kind, n: int) -> Type:
    return Scalar(kind) if n == 1 else Vector(kind, n)


def resolve(b: Builtin, types: list[Type], literal_int: list[bool]) -> Resolved:
    """Pick the overload for argument `types`; `literal_int[i]` says arg i is an int literal
    (which may become a float or uint)."""
    fam = b.family
    if fam in ("componentwise", "reduce", "cross", "refract"):
        return _resolve_numeric(b, types, literal_int)
    if fam == "matrix":
        t = types[0]
        if not isinstance(t, Matrix):
            raise ResolveError(f"`{b.name}` takes a matrix, not `{t}`", 0)
        return Resolved(FLOAT if b.name == "determinant" else t, [t])
    if fam == "bvec":
        t = types[0]
        if not (isinstance(t, Vector) and t.kind is Kind.BOOL):
            raise ResolveError(f"`{b.name}` takes a bool vector (bvec2..4), not `{t}`", 0,
                               "compare vectors component-wise with `lessThan`-style code such as `step`")
        return Resolved(BOOL, [t])
    if fam == "texture":
        return _resolve_texture(b, types, literal_int)
    raise AssertionError(fam)


def _resolve_numeric(b: Builtin, types: list[Type], literal_int: list[bool]) -> Resolved:
    # one pass: the widths, and the component kind, which comes from the non-literal arguments
    widths = []
    kind: Kind | None = None
    mixed = False
    for i, t in enumerate(types):
        w = _width(t)
        if w is None:
            what = "a matrix" if isinstance(t, Matrix) else f"`{t}`"
            raise ResolveError(f"`{b.name}` does not take {what}", i,
                               "use `@` for matrix products" if isinstance(t, Matrix) else None)
        widths.append(w)
        if not literal_int[i]:
            k = t.kind  # type: ignore[attr-defined]
            if kind is None:
                kind = k
            elif k is not kind:
                mixed = True
    if mixed:
        kinds = {t.kind for t, lit in zip(types, literal_int, strict=True) if not lit}  # type: ignore[union-attr]
        names = " and ".join(sorted(k.value for k in kinds))
        raise ResolveError(f"`{b.name}` arguments mix {names}", None,
                           "convert explicitly, e.g. `float(i)`")
    if kind is None:  # all integer literals: `max(0, 1)` is int, `sqrt(4)` is float
        kind = Kind.INT if Kind.INT in b.kinds else Kind.FLOAT
    if kind not in b.kinds:
        allowed = "/".join(k.value for k in sorted(b.kinds, key=lambda k: k.value))
        bad = next(i for i, t in enumerate(types) if getattr(t, "kind", None) is kind)
        hint = "convert with `float(...)`" if kind in (Kind.INT, Kind.UINT) and Kind.FLOAT in b.kinds else None
        raise ResolveError(f"`{b.name}` takes {allowed} values, not `{types[bad]}`", bad, hint)

    fam = b.family
    if fam == "cross":
        want = Vector(Kind.FLOAT, 3)
        for i, w in enumerate(widths):
            if w != 3:
                raise ResolveError(f"`cross` takes two vec3, not `{types[i]}`", i)
        return Resolved(want, [want, want])
    if fam == "refract":
        n = widths[0]
        if widths[1] != n:
            raise ResolveError(f"`refract` takes I and N of one type, got `{types[0]}` and `{types[1]}`", 1)
        if widths[2] != 1:
            raise ResolveError("`refract`'s eta is a float", 2)
        t = _shape(Kind.FLOAT, n)
        return Resolved(t, [t, t, FLOAT])

    n = max(widths, default=1)
    for w in widths:
        if w != 1 and w != n:  # two vector widths
            shown = ", ".join(f"`{t}`" for t in types)
            raise ResolveError(f"`{b.name}` arguments have different widths: {shown}")
    for i, w in enumerate(widths):
        if w == 1 and n > 1 and i not in b.splat and not literal_int[i]:
            raise ResolveError(f"argument {i + 1} of `{b.name}` must be a `{_shape(kind, n)}`, not `{types[i]}`", i)
    t = _shape(kind, n)
    if fam == "reduce":
        if b.name == "dot" and n == 1:
            raise ResolveError("`dot` takes vectors", 0, "for scalars write `a * b`")
        return Resolved(FLOAT, [t] * len(types))
    return Resolved(t, [t] * len(types))


def _resolve_texture(b: Builtin, types: list[Type], literal_int: list[bool]) -> Resolved:
    if not isinstance(types[0], TextureType):
        raise ResolveError(f"the first argument of `{b.name}` must be a Texture2D, not `{types[0]}`", 0)
    vec2, ivec2 = Vector(Kind.FLOAT, 2), Vector(Kind.INT, 2)
    vec4 = Vector(Kind.FLOAT, 4)
    if b.name in ("sample", "sample_lod"):
        want = [types[0], vec2] + ([FLOAT] if b.name == "sample_lod" else [])
        ret: Type = vec4
    elif b.name == "texel_fetch":
        want, ret = [types[0], ivec2, INT], vec4
    else:
        want, ret = [types[0], INT], ivec2
    for i, (t, w) in enumerate(zip(types, want, strict=True)):
        if t == w:
            continue
        if literal_int[i] and isinstance(w, Scalar):
            continue
        raise ResolveError(f"argument {i + 1} of `{b.name}` must be `{w}`, not `{t}`", i)
    return Resolved(ret, want)
