"""Option values: parsing what a user passes (`--option TAPS=5`, `options={"TAPS": 5}`)."""

from __future__ import annotations

from shaderkit.ir.types import Kind, Scalar, Type


def coerce_option_value(value: object, t: Type, choices: list[object] | None) -> object:
    """The option value as the option's type; raises ValueError with a user-facing message."""
    assert isinstance(t, Scalar)
    v: object
    if isinstance(value, str):
        text = value.strip()
        if t.kind is Kind.BOOL:
            low = text.lower()
            if low in ("true", "1", "yes", "on"):
                v = True
            elif low in ("false", "0", "no", "off"):
                v = False
            else:
                raise ValueError(f"expected True or False, got {value!r}")
        elif t.kind is Kind.FLOAT:
            try:
                v = float(text)
            except ValueError:
                raise ValueError(f"expected a float, got {value!r}") from None
        else:
            try:
                v = int(text, 0)
            except ValueError:
                raise ValueError(f"expected an integer, got {value!r}") from None
    else:
        v = value
        if t.kind is Kind.BOOL and not isinstance(v, bool):
            raise ValueError(f"expected True or False, got {value!r}")
        if t.kind in (Kind.INT, Kind.UINT) and (isinstance(v, bool) or not isinstance(v, int)):
            raise ValueError(f"expected an integer, got {value!r}")
        if t.kind is Kind.FLOAT:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"expected a float, got {value!r}")
            v = float(v)
    if t.kind is Kind.FLOAT:
        from shaderkit.check.fold import f32

        v = f32(float(v))  # choices are float32 values: `0.1` names the choice written `0.1`
    if choices is not None and v not in choices:
        raise ValueError(f"{v!r} is not one of its choices {choices}")
    return v
