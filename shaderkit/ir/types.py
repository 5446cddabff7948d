"""The type system shared by the checker, the IR and every backend.

Types are small values compared and hashed by their fields, never changed once made (by
convention, as the IR's expressions and `Span`: see `shaderkit/ir/nodes.py`). Names (`float`,
`vec3`, `mat4` ...) are the language's own; each backend spells them through its table in `targets/`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Kind(Enum):
    FLOAT = "float"
    INT = "int"
    UINT = "uint"
    BOOL = "bool"


_VEC_PREFIX = {Kind.FLOAT: "vec", Kind.INT: "ivec", Kind.UINT: "uvec", Kind.BOOL: "bvec"}


class Type:
    """Base of every type."""

    name: str

    @property
    def is_numeric(self) -> bool:
        return False


@dataclass(unsafe_hash=True)
class Scalar(Type):
    kind: Kind

    @property
    def name(self) -> str:  # type: ignore[override]
        return self.kind.value

    @property
    def is_numeric(self) -> bool:
        return self.kind is not Kind.BOOL

    def __str__(self) -> str:
        return self.name


@dataclass(unsafe_hash=True)
class Vector(Type):
    kind: Kind
    size: int

    @property
    def name(self) -> str:  # type: ignore[override]
        return f"{_VEC_PREFIX[self.kind]}{self.size}"

    @property
    def scalar(self) -> Scalar:
        return Scalar(self.kind)

    @property
    def is_numeric(self) -> bool:
        return self.kind is not Kind.BOOL

    def __str__(self) -> str:
        return self.name


@dataclass(unsafe_hash=True)
class Matrix(Type):
    """A square float matrix, column-major: `size` columns of `vec<size>`."""

    size: int

    @property
    def name(self) -> str:  # type: ignore[override]
        return f"mat{self.size}"

    @property
    def column(self) -> Vector:
        return Vector(Kind.FLOAT, self.size)

    @property
    def is_numeric(self) -> bool:
        return True

    def __str__(self) -> str:
        return self.name


class StructKind(Enum):
    STRUCT = "Struct"
    UNIFORMS = "Uniforms"
    ATTRIBUTES = "Attributes"
    VARYINGS = "Varyings"


@dataclass(unsafe_hash=True)
class Field:
    name: str
    type: Type
    builtin: str | None = None  # "position", "global_invocation_id", ... for Varyings/Attributes


@dataclass(eq=False)
class StructType(Type):
    """A named struct. Identity is the (unique, mangled) name."""

    name: str  # type: ignore[misc]
    fields: tuple[Field, ...]
    kind: StructKind = StructKind.STRUCT

    def field(self, name: str) -> Field | None:
        for f in self.fields:
            if f.name == name:
                return f
        return None

    def __eq__(self, other: object) -> bool:
        return isinstance(other, StructType) and other.name == self.name

    def __hash__(self) -> int:
        return hash(("struct", self.name))

    def __str__(self) -> str:
        return self.name


@dataclass(unsafe_hash=True)
class TextureType(Type):
    name: str = "Texture2D"  # type: ignore[misc]

    def __str__(self) -> str:
        return self.name


@dataclass(unsafe_hash=True)
class VoidType(Type):
    name: str = "None"  # type: ignore[misc]

    def __str__(self) -> str:
        return "None"


FLOAT = Scalar(Kind.FLOAT)
INT = Scalar(Kind.INT)
UINT = Scalar(Kind.UINT)
BOOL = Scalar(Kind.BOOL)
VOID = VoidType()
TEXTURE = TextureType()


def vec(kind: Kind, n: int) -> Type:
    """`Scalar` for n == 1, else `Vector`."""
    return Scalar(kind) if n == 1 else Vector(kind, n)


def kind_of(t: Type) -> Kind | None:
    if isinstance(t, (Scalar, Vector)):
        return t.kind
    if isinstance(t, Matrix):
        return Kind.FLOAT
    return None


def component_kind(t: Type) -> str:
    """The component kind's name (`float` for matrices); a TypeError for non-numeric types."""
    k = kind_of(t)
    if k is None:
        raise TypeError(f"{t} has no component kind")
    return k.value


def array_shape(t: Type) -> tuple[int, ...]:
    """The NumPy shape of one value: () for scalars, (n,) for vectors, (n, n) for matrices."""
    if isinstance(t, Scalar):
        return ()
    if isinstance(t, Vector):
        return (t.size,)
    if isinstance(t, Matrix):
        return (t.size, t.size)
    raise TypeError(f"{t} has no array shape")


def width(t: Type) -> int:
    """Number of components of a scalar or vector (1 for scalars)."""
    if isinstance(t, Vector):
        return t.size
    if isinstance(t, Scalar):
        return 1
    raise TypeError(f"{t} has no width")


def with_kind(t: Type, kind: Kind) -> Type:
    """The same shape with another component kind (vec3 -> bvec3)."""
    if isinstance(t, Scalar):
        return Scalar(kind)
    if isinstance(t, Vector):
        return Vector(kind, t.size)
    raise TypeError(f"{t} has no component kind")


BUILTIN_TYPES: dict[str, Type] = {
    "float": FLOAT,
    "int": INT,
    "uint": UINT,
    "bool": BOOL,
    "Texture2D": TEXTURE,
}
for _k in Kind:
    for _n in (2, 3, 4):
        BUILTIN_TYPES[Vector(_k, _n).name] = Vector(_k, _n)
for _n in (2, 3, 4):
    BUILTIN_TYPES[f"mat{_n}"] = Matrix(_n)
