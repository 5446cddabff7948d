"""Load a module emitted by the NumPy backend and run its entry points on NumPy arrays.

`load_module` executes the emitted text as a real module whose source lives in `linecache`,
so tracebacks and debuggers (pdb, IDEs) show the generated lines. `run_numpy` is what
`Effect.run(backend="numpy")` calls: it checks the arrays against the entry's interface
(`ENTRY_POINTS` in the module), flattens `(H, W, k)` grids to N = H * W lanes, runs the
entry and reshapes every output back.

Array conventions at this boundary (the same for every backend's runner):
- a stage-input field of type T is `lead + shape(T)` with a trailing component axis always
  (`k = 1` for scalars: `(N, 1)` / `(H, W, 1)`; a scalar given as `(N,)` or `(H, W)` is accepted
  too when that is unambiguous), `lead` = `(N,)` or `(H, W)`; matrices are `lead + (n, n)`
  with `m[..., i, :]` being column i;
- outputs come back as `lead + shape(T)` with the same trailing `k = 1` for scalars, except the
  fragment `discarded` mask, which is `lead` (one bool per invocation);
- compute entries run on `grid=(X, Y, Z)` and return `{"value": (Z, Y, X, k)}`;
- a matrix uniform given here is a math matrix, `(n, n)` with `value[r, c]` = row r, column c
  (as `shaderkit.runtime.inputs` takes it for GL and WebGPU), and is turned into columns for
  the module; the module's own wrappers and the declared defaults take columns (IR form).

The checks themselves live in `shaderkit.runtime.inputs.check_call`, which the GL and WebGPU
runners call too, so every backend's runner reports the same messages.
"""

from __future__ import annotations

import itertools
import linecache
import sys
import types
from typing import Any

import numpy as np

from shaderkit.backends.common import Emitted
from shaderkit.passes import tree_pass
from shaderkit.runtime.backend import warn_texture_limits
from shaderkit.runtime.inputs import (  # noqa: F401  (re-exported: the helpers used to live here)
    _common_lead,
    _instance_for,
    _kind_ok,
    _lead_candidates,
    _np_dtype,
    _shape_text,
    check_call,
    check_entry,
)
from shaderkit.runtime.limits import texture_sizes
from shaderkit.runtime.npshader import ShaderInputError

__all__ = ["ShaderInputError", "load_module", "run_numpy"]

_counter = itertools.count()


def load_module(emitted: Emitted, name: str) -> types.ModuleType:
    """Execute `emitted.text` as a fresh module called `name`. The text is registered in
    `linecache` under a unique file name, so tracebacks and debuggers show the generated
    source; `module.__emitted__` keeps the `Emitted` (and so its source map)."""
    filename = f"<shaderkit-numpy {name} #{next(_counter)}>"
    text = emitted.text
    linecache.cache[filename] = (len(text), None, text.splitlines(keepends=True), filename)
    mod = types.ModuleType(name)
    mod.__file__ = filename
    mod.__emitted__ = emitted  # type: ignore[attr-defined]
    with tree_pass():  # long operator chains compile to deep ASTs
        code = compile(text, filename, "exec")
    # Dataclass-like machinery (NamedTuple) looks the module up by name while executing.
    prev = sys.modules.get(name)
    sys.modules[name] = mod
    try:
        exec(code, mod.__dict__)
    finally:
        if prev is None:
            del sys.modules[name]
        else:
            sys.modules[name] = prev
    return mod


def run_numpy(
    module: types.ModuleType,
    entry: str,
    inputs: dict[str, Any] | None = None,
    uniforms: dict[str, Any] | None = None,
    textures: dict[str, Any] | None = None,
    grid: tuple[int, ...] | None = None,
) -> dict[str, np.ndarray]:
    """Run `entry` of an emitted module.

    inputs: stage-input fields by name, each `lead + shape` (see the module docstring).
    uniforms: `{field: value}`, or `{block or instance name: {field: value}}`; missing fields
        take their declared defaults; values are one value each (`shape(T)`), never per lane;
        a matrix is a math matrix (`value[r, c]`, so `value @ v` means what `m @ v` does).
    textures: by name, `(H, W, C)` float arrays or `npshader.Texture`s.
    grid: `(H, W)` for a fragment entry without array inputs (or to confirm their grid);
        `(X, Y, Z)` for a compute entry (required).
    Raises `ShaderInputError` (a `ValueError`) naming what was expected and what was given.
    """
    table = getattr(module, "ENTRY_POINTS", None)
    if table is None:
        raise ShaderInputError(f"module {module.__name__!r} is not a shaderkit NumPy module")
    if check_entry(entry) not in table:
        raise ShaderInputError(f"no entry point {entry!r}; entry points: {', '.join(table)}")
    meta = table[entry]
    fn = getattr(module, meta["function"])
    c = check_call(entry, meta, getattr(module, "UNIFORM_BLOCKS", {}), inputs, uniforms, textures, grid)
    warn_texture_limits(texture_sizes(c.textures))  # NumPy takes any size; say which GPU backends can't
    kwargs: dict[str, Any] = dict(c.inputs)
    kwargs.update(c.uniforms)
    kwargs.update(c.textures)
    lead = c.lead
    out = fn(**kwargs, _grid=c.call_grid, _n=c.n)
    results: dict[str, np.ndarray] = {}
    for k, v in out.items():
        spec = meta["outputs"][k]
        shape = tuple(spec["shape"])
        if k == "discarded":
            results[k] = v.reshape(lead)
        else:
            results[k] = v.reshape(lead + (shape or (1,)))
    return results
