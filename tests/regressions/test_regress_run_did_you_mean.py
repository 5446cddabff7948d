"""A misspelled stage input or uniform name in `run()` was refused with the list of names only;
now the closest name comes first ("did you mean"), on every backend (one check, `check_call`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shaderkit.api import load
from shaderkit.crossval.inputs import make_case
from shaderkit.runtime.npshader import ShaderInputError

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fade():  # type: ignore[no-untyped-def]
    return load(ROOT / "library" / "fade.py")


def _fragment(effect):  # type: ignore[no-untyped-def]
    return next(e for e in effect.program.entry_points if e.stage.value == "fragment")


@pytest.mark.parametrize("backend", ["numpy", "glsl"])
def test_misspelled_input_and_uniform(fade, backend: str) -> None:  # type: ignore[no-untyped-def]
    ep = _fragment(fade)
    name = ep.input.type.fields[0].name
    with pytest.raises(ShaderInputError, match=rf"no stage input '{name}x' \(did you mean '{name}'\?\)"):
        fade.run(ep.name, backend, inputs={name + "x": np.zeros((2, 2, 2), np.float32)})
    case = make_case(fade.program, ep.name, 4)  # every input valid: the uniform is what's wrong
    block = fade.program.uniforms[0]
    field = block.fields[0].name
    with pytest.raises(ShaderInputError, match=rf"reads no uniform '{field[:-1]}' \(did you mean '{field}'\?\)"):
        fade.run(ep.name, backend, inputs=case.inputs, uniforms={field[:-1]: 1.0})
