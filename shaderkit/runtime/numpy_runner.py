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

`_common_lead`, `_instance_for`, `_kind_ok` and `_np_dtype` are shared with
`shaderkit.runtime.inputs` so every backend's runner reports the same messages.
"""

from __future__ import annotations

import itertools
import linecache
import sys
import types
from typing import Any

import numpy as np

from shaderkit.backends.common import Emitted
from shaderkit.runtime.npshader import ShaderInputError, Texture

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
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 20000))  # long operator chains compile to deep ASTs
    try:
        code = compile(text, filename, "exec")
    finally:
        sys.setrecursionlimit(limit)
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


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _kind_ok(arr: np.ndarray, kind: str) -> bool:
    return arr.dtype.kind == {"float": "f", "int": "i", "uint": "u", "bool": "b"}[kind]


def _lead_candidates(arr: np.ndarray, shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """The lead shapes `arr` can have for a field of trailing `shape` (scalars may omit k = 1)."""
    out = []
    if shape == ():
        if arr.ndim >= 2 and arr.shape[-1] == 1:
            out.append(arr.shape[:-1])  # the documented (..., 1) form first
        out.append(arr.shape)
    elif arr.shape[arr.ndim - len(shape) :] == shape:
        out.append(arr.shape[: arr.ndim - len(shape)])
    return [c for c in out if len(c) in (1, 2)]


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
    if entry not in table:
        raise ShaderInputError(f"no entry point {entry!r}; entry points: {', '.join(table)}")
    meta = table[entry]
    fn = getattr(module, meta["function"])
    stage = meta["stage"]
    inputs = dict(inputs or {})
    uniforms = dict(uniforms or {})
    textures = dict(textures or {})

    # ---- stage inputs
    fields = meta["inputs"]
    accepted = {k for k, f in fields.items() if not f.get("computed")}
    for k in inputs:
        if k not in accepted:
            kinds = ", ".join(sorted(accepted)) or "none"
            why = " (a builtin computed by the runner)" if k in fields else ""
            raise ShaderInputError(f"entry {entry!r} has no stage input {k!r}{why}; its inputs: {kinds}")
    for k, f in fields.items():
        if f.get("required") and k not in inputs:
            raise ShaderInputError(
                f"entry {entry!r}: missing stage input {k!r} ({f['type']}, shape (..., "
                f"{', '.join(str(s) for s in f['shape']) or '1'}))"
            )
    arrays: dict[str, np.ndarray] = {}
    for k, v in inputs.items():
        f = fields[k]
        a = np.asarray(v)
        if not _kind_ok(a, f["kind"]):
            raise ShaderInputError(
                f"stage input {k!r}: expected {f['type']} ({f['kind']} components), got dtype {a.dtype}"
            )
        arrays[k] = a

    if stage == "compute":
        if grid is None or len(grid) != 3:
            raise ShaderInputError(f"compute entry {entry!r} needs grid=(X, Y, Z), got {grid!r}")
        wgs = meta.get("workgroup_size", (1, 1, 1))
        if any(int(g) % int(s) for g, s in zip(grid, wgs, strict=True)):
            raise ShaderInputError(f"grid {tuple(grid)} is not a multiple of the workgroup size {tuple(wgs)}")
        lead: tuple[int, ...] = (int(grid[2]), int(grid[1]), int(grid[0]))
        flat_inputs: dict[str, np.ndarray] = {}
        call_grid: tuple[int, ...] | None = tuple(int(g) for g in grid)
    else:
        lead = _common_lead(entry, arrays, fields, grid)
        n = int(np.prod(lead))
        flat_inputs = {}
        for k, a in arrays.items():
            shape = tuple(fields[k]["shape"])
            flat_inputs[k] = np.ascontiguousarray(a.reshape((n,) + shape), dtype=_np_dtype(fields[k]["kind"]))
        call_grid = lead if (stage == "fragment" and len(lead) == 2) else None

    # ---- uniforms: flat {field: v} or nested {block/instance: {...}}
    blocks = getattr(module, "UNIFORM_BLOCKS", {})
    per_instance: dict[str, dict[str, Any]] = {inst: {} for inst in meta["uniforms"]}
    for k, v in uniforms.items():
        inst = _instance_for(k, meta["uniforms"])
        if inst is not None and isinstance(v, dict):
            per_instance[inst].update(v)
            continue
        owners = [i for i, b in meta["uniforms"].items() if k in blocks[b]["fields"]]
        if not owners:
            known = sorted({f for b in meta["uniforms"].values() for f in blocks[b]["fields"]})
            raise ShaderInputError(
                f"entry {entry!r} reads no uniform {k!r}" + (f"; uniform fields: {', '.join(known)}" if known else "")
            )
        if len(owners) > 1:
            raise ShaderInputError(f"uniform field {k!r} is in several blocks; pass {{block: {{...}}}}")
        per_instance[owners[0]][k] = v
    for inst, vals in per_instance.items():  # math matrices -> columns
        for k, v in vals.items():
            f = blocks[meta["uniforms"][inst]]["fields"].get(k)
            if f is not None and len(f["shape"]) == 2 and not isinstance(v, tuple):
                m = np.asarray(v)
                if m.shape[-2:] == tuple(f["shape"]):
                    vals[k] = np.swapaxes(m, -1, -2)

    # ---- textures
    tex_meta = meta["textures"]
    bound: dict[str, Any] = {}
    for k, v in textures.items():
        inst = k if k in tex_meta else next((i for i, t in tex_meta.items() if t["texture"] == k), None)
        if inst is None:
            raise ShaderInputError(
                f"entry {entry!r} samples no texture {k!r}; its textures: {', '.join(tex_meta) or 'none'}"
            )
        if not isinstance(v, Texture):
            a = np.asarray(v)
            if a.ndim != 3 or not 1 <= a.shape[-1] <= 4 or a.dtype.kind != "f":
                raise ShaderInputError(
                    f"texture {k!r}: expected a float (H, W, C) array with C in 1..4, "
                    f"got {a.dtype} {_shape_text(a.shape)}"
                )
        bound[inst] = v
    for inst in tex_meta:
        if inst not in bound:
            raise ShaderInputError(f"entry {entry!r}: texture {inst!r} is not bound")

    kwargs: dict[str, Any] = dict(flat_inputs)
    kwargs.update(per_instance)
    kwargs.update(bound)
    out = fn(**kwargs, _grid=call_grid, _n=int(np.prod(lead)))
    results: dict[str, np.ndarray] = {}
    for k, v in out.items():
        spec = meta["outputs"][k]
        shape = tuple(spec["shape"])
        if k == "discarded":
            results[k] = v.reshape(lead)
        else:
            results[k] = v.reshape(lead + (shape or (1,)))
    return results


def _np_dtype(kind: str) -> type:
    return {"float": np.float32, "int": np.int32, "uint": np.uint32, "bool": np.bool_}[kind]


def _instance_for(key: str, uniforms: dict[str, str]) -> str | None:
    if key in uniforms:
        return key
    for inst, block in uniforms.items():
        if block == key:
            return inst
    return None


def _common_lead(
    entry: str, arrays: dict[str, np.ndarray], fields: dict[str, Any], grid: tuple[int, ...] | None
) -> tuple[int, ...]:
    """The one invocation lead every input agrees on: `(N,)` or `(H, W)`."""
    candidates: set[tuple[int, ...]] | None = None
    if grid is not None:
        if len(grid) not in (1, 2):
            raise ShaderInputError(f"grid must be (N,) or (H, W) for this entry, got {tuple(grid)}")
        candidates = {tuple(int(g) for g in grid)}
    for k, a in arrays.items():
        shape = tuple(fields[k]["shape"])
        cands = _lead_candidates(a, shape)
        if not cands:
            want = (
                "(N, "
                + ", ".join(str(s) for s in shape or (1,))
                + ") or (H, W, "
                + ", ".join(str(s) for s in shape or (1,))
                + ")"
            )
            raise ShaderInputError(
                f"stage input {k!r} ({fields[k]['type']}): expected shape {want}, got {_shape_text(a.shape)}"
            )
        if candidates is None:
            candidates = set(cands)
            first = k
            continue
        joint = candidates & set(cands)
        if not joint:
            raise ShaderInputError(
                f"stage input {k!r} has shape {_shape_text(a.shape)}, which does not match the "
                f"invocations {' or '.join(_shape_text(c) for c in sorted(candidates))} "
                f"of {first if grid is None else 'grid'!r}"
            )
        candidates = joint
    if not candidates:
        raise ShaderInputError(f"entry {entry!r}: no stage inputs; pass grid=(H, W) or (N,)")
    # Prefer the reading where scalars carry their trailing k = 1 (the documented form).
    for k, a in arrays.items():
        if tuple(fields[k]["shape"]) == () and a.ndim >= 2 and a.shape[-1] == 1 and a.shape[:-1] in candidates:
            return a.shape[:-1]
    return sorted(candidates, key=len)[0]
