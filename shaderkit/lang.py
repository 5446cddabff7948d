"""Names of the effect language, for editors and linters: `from shaderkit.lang import *`.

The compiler never imports this module for an effect (it parses effects, never runs them); it
only exists so that an effect file is valid, lint-clean Python. Calling anything here raises.
"""

from __future__ import annotations

from typing import Any

PI = 3.141592653589793
TAU = 6.283185307179586
E = 2.718281828459045


def _compiled_only(*_args: Any, **_kwargs: Any) -> Any:
    raise RuntimeError("shaderkit effects are compiled, not run: use shaderkit.load(path).run(...)")


class _Type:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        _compiled_only()


class float_(_Type): ...


def _vector_types() -> dict[str, type]:
    names = [f"{p}{n}" for p in ("vec", "ivec", "uvec", "bvec") for n in (2, 3, 4)] + ["mat2", "mat3", "mat4"]
    return {n: type(n, (_Type,), {}) for n in names}


globals().update(_vector_types())


class uint(_Type): ...


class Uniforms: ...


class Struct: ...


class Attributes: ...


class Varyings: ...


class Texture2D(_Type): ...


class RenderState(_Type): ...


class _Builtin:
    def __getattr__(self, name: str) -> Any:
        return name


builtin = _Builtin()


def option(default: Any, choices: list[Any] | None = None) -> Any:
    return default


def requires(condition: Any, requirement: Any = None) -> None: ...


def vertex(fn: Any) -> Any:
    return fn


def fragment(fn: Any) -> Any:
    return fn


def compute(workgroup_size: tuple[int, int, int] = (1, 1, 1)) -> Any:
    return lambda fn: fn


_BUILTINS = (
    "abs sign floor ceil fract round trunc mod min max clamp saturate mix step smoothstep sqrt inversesqrt pow "
    "exp exp2 log log2 sin cos tan asin acos atan atan2 radians degrees length distance dot cross normalize "
    "reflect refract faceforward transpose determinant any all sample sample_lod texel_fetch texture_size dpdx "
    "dpdy fwidth discard"
).split()
globals().update({name: _compiled_only for name in _BUILTINS})

__all__ = [
    "PI", "TAU", "E", "uint", "Uniforms", "Struct", "Attributes", "Varyings", "Texture2D", "RenderState",
    "builtin", "option", "requires", "vertex", "fragment", "compute", *_vector_types(), *_BUILTINS,
]
