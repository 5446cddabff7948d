"""Tolerances per built-in family (docs/runtime.md has the measurements behind each number), and
the family an entry point gets: the loosest among the built-ins it reaches."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, kind_of
from shaderkit.ir.walk import body_expressions
from shaderkit.testing import ulp_diff

__all__ = ["HALF_TEXTURES", "TOLERANCES", "Tolerance", "family_of"]


@dataclass(frozen=True)
class Tolerance:
    """An element passes when `|a - e| <= atol * max(1, |e|)` or it is within `ulps` float32
    steps; integer and bool outputs must be equal."""

    family: str
    atol: float
    ulps: int

    def ok(self, a: np.ndarray, e: np.ndarray) -> np.ndarray:
        err = np.abs(a.astype(np.float64) - e.astype(np.float64))
        return (err <= self.atol * np.maximum(1.0, np.abs(e.astype(np.float64)))) | (
            ulp_diff(a, e) <= self.ulps)


    def scaled(self, factor: float) -> Tolerance:
        return Tolerance(self.family, self.atol * factor, self.ulps)


# Ordered loosest last: an entry gets the loosest family it reaches.
TOLERANCES: dict[str, Tolerance] = {
    "arithmetic": Tolerance("arithmetic", 1e-5, 8),
    "texture": Tolerance("texture", 2e-4, 16),
    "transcendental": Tolerance("transcendental", 5e-4, 64),
    "derivative": Tolerance("derivative", 2e-3, 64),
    "fract": Tolerance("fract", 5e-3, 64),
    "implicit-lod": Tolerance("implicit-lod", 2e-2, 64),
}
HALF_TEXTURES = 2e-3  # floor for texture-reading entries when textures are rgba16float
TRANSCENDENTAL = frozenset("sin cos tan asin acos atan atan2 exp exp2 log log2 pow inversesqrt".split())
DERIVATIVE = frozenset(("dpdx", "dpdy", "fwidth"))
IMPLICIT_LOD = frozenset(("sample",))  # the driver's LOD from quad derivatives (approximate log2)
TEXTURE = frozenset(("sample_lod", "texel_fetch"))
FRACT = frozenset(("fract", "mod"))  # and float `%` / `//`: they keep the absolute error of big values


def family_of(program: ir.Program, entry: str) -> Tolerance:
    """The loosest family among the built-ins `entry` and the helpers it reaches call."""
    e = program.entry(entry)
    bodies = [e.body] + [program.function(f).body for f in e.functions]
    found = {"arithmetic"}
    floor_ops = (ir.BinaryOp.FLOOR_MOD, ir.BinaryOp.FLOOR_DIV)
    for body in bodies:
        for x in body_expressions(body):
            if isinstance(x, ir.BuiltinCall):
                for fam, names in (("derivative", DERIVATIVE), ("transcendental", TRANSCENDENTAL),
                                   ("texture", TEXTURE), ("fract", FRACT), ("implicit-lod", IMPLICIT_LOD)):
                    if x.name in names:
                        found.add(fam)
            elif isinstance(x, ir.Binary) and x.op is ir.BinaryOp.POW:
                found.add("transcendental")
            elif isinstance(x, ir.Binary) and x.op in floor_ops and kind_of(x.type) is Kind.FLOAT:
                found.add("fract")
    order = list(TOLERANCES)
    return TOLERANCES[max(found, key=order.index)]
