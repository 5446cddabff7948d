"""Regression: a derivative on an empty `(0, W)` fragment grid divides by zero in NumPy.

Found by: tests/test_hostile.py (every library entry point run with a 0 in its lead; the
parallax entry's `dpdx` in `mip_level`).
Bug: `npshader._ddx_grid` took the components per lane as `a.size // (h * w)` with h = 0:
ZeroDivisionError (a raw traceback) instead of an empty result.
What must hold: derivative-using entries return NumPy's empty outputs for `(0, W)` and `(H, 0)`
grids, and GL returns the same shapes.
"""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("cut", ["rows", "columns"])
def test_derivatives_of_an_empty_grid(cut: str) -> None:
    from test_runtime_gl import fragment_inputs, numpy_of, probe, textures_of

    from shaderkit.runtime.numpy_runner import run_numpy

    e = probe()
    inp = {k: (v[:0] if cut == "rows" else v[:, :0]) for k, v in fragment_inputs(8, 6).items()}
    out = run_numpy(numpy_of(e), "deriv", inp, textures=textures_of(e, "deriv"))
    shape = (0, 6, 4) if cut == "rows" else (8, 0, 4)
    assert out["color"].shape == shape and out["color"].dtype == np.float32
    from shaderkit.runtime import gl

    if gl.unavailable_reason() is None:
        assert gl.run_gl(e, "deriv", inp, textures=textures_of(e, "deriv"))["color"].shape == shape
