"""The inputs/outputs contract every runner shares, checked in one place.

`check_call` is the one implementation of the argument checks: the NumPy runner calls it with
its module's `ENTRY_POINTS` / `UNIFORM_BLOCKS` tables, and `prepare` (the GL and WebGPU runs)
with the same tables built from the IR (`interface`), so a bad call gets the same message on
every backend. The contract (normative text in `shaderkit.runtime.numpy_runner`): stage-input
fields by name as `lead + shape(T)` arrays (`lead` = `(N,)` or `(H, W)`), uniforms as
`{field: value}` or `{block or instance: {field: value}}` over the declared defaults, textures
as float `(H, W, C)` arrays, `grid` for fragment runs without inputs and for compute dispatches.

A matrix uniform given as an array is a *math* matrix, `(n, n)` with `value[r, c]` = row r,
column c (so `np.array([[1, 2], [3, 4]]) @ v` means what `m @ v` does); it is turned into
columns here. A tuple of tuples is taken as columns, the IR's (and the declared defaults') form.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from shaderkit.ir import nodes as ir
from shaderkit.ir.types import StructType, Type, array_shape, component_kind
from shaderkit.runtime import npshader as sk
from shaderkit.runtime.limits import check_memory
from shaderkit.runtime.npshader import ShaderInputError, Texture, as_array, check_range

__all__ = ["Checked", "Interface", "Prepared", "ShaderInputError", "check_call", "check_entry", "check_grid",
           "check_run_memory", "did_you_mean", "drop_unsampled",
           "entry_discards", "interface", "prepare", "rgba"]


# ---------------------------------------------------------------------------------------------
# The checks (shared with the NumPy runner)


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _kind_ok(arr: np.ndarray, kind: str) -> bool:
    return arr.dtype.kind == {"float": "f", "int": "i", "uint": "u", "bool": "b"}[kind]


def _np_dtype(kind: str) -> type:
    return {"float": np.float32, "int": np.int32, "uint": np.uint32, "bool": np.bool_}[kind]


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


def did_you_mean(name: str, known: Collection[str]) -> str:
    """` (did you mean 'x'?)` for the closest known name, or nothing."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def drop_unsampled(textures: Mapping[str, Any] | None, sampled: Collection[str],
                   declared: Collection[str]) -> Mapping[str, Any] | None:
    """`textures` without the ones the effect declares but this variant's entry doesn't sample,
    so one set of test textures serves every variant; a name the effect doesn't declare at all
    is refused here, with the closest declared one."""
    if not isinstance(textures, Mapping):
        return textures  # check_call names the wrong type
    for k in textures:
        if isinstance(k, str) and k not in sampled and k not in declared:
            raise ShaderInputError(f"the effect declares no texture {k!r}{did_you_mean(k, declared)}; "
                                   f"its textures: {', '.join(sorted(declared)) or 'none'}")
    return {k: v for k, v in textures.items() if k in sampled or k not in declared}


def _instance_for(key: str, uniforms: dict[str, str]) -> str | None:
    if key in uniforms:
        return key
    for inst, block in uniforms.items():
        if block == key:
            return inst
    return None


_GRID_MAX = 2**31 - 1  # a side no driver or array index goes beyond


def check_entry(entry: Any) -> str:
    """`entry` is an entry point's name."""
    if not isinstance(entry, str):
        raise ShaderInputError(f"entry must be an entry point's name (str), got {type(entry).__name__} {entry!r}")
    return entry


def _mapping(value: Any, what: str, form: str) -> dict[str, Any]:
    """A `{name: value}` argument (None: empty), keys checked to be names."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ShaderInputError(f"{what} must be a dict {form}, got {type(value).__name__}")
    for k in value:
        if not isinstance(k, str):
            raise ShaderInputError(f"{what}: keys are names (str), got {type(k).__name__} {k!r}")
    return dict(value)


def check_grid(grid: Any) -> tuple[int, ...] | None:
    """`grid` as a tuple of whole, non-negative sizes (a float is refused, never truncated)."""
    if grid is None:
        return None
    if isinstance(grid, np.ndarray) and grid.ndim == 1:
        grid = grid.tolist()
    if not isinstance(grid, (tuple, list)):
        raise ShaderInputError(f"grid must be a tuple of sizes, (H, W), (N,) or (X, Y, Z), got {type(grid).__name__} "
                               f"{grid!r}")
    out = []
    for g in grid:
        if isinstance(g, (bool, np.bool_)) or not isinstance(g, (int, np.integer)):
            raise ShaderInputError(f"grid {tuple(grid)!r}: sizes must be whole numbers (int), got "
                                   f"{type(g).__name__} {g!r}")
        if not 0 <= int(g) <= _GRID_MAX:
            raise ShaderInputError(f"grid {tuple(grid)!r}: each size must be in 0 .. {_GRID_MAX}, got {int(g)}")
        out.append(int(g))
    return tuple(out)


def _common_lead(
    entry: str, arrays: dict[str, np.ndarray], fields: dict[str, Any], grid: tuple[int, ...] | None
) -> tuple[int, ...]:
    """The one invocation lead every input agrees on: `(N,)` or `(H, W)`."""
    candidates: set[tuple[int, ...]] | None = None
    if grid is not None:
        if len(grid) not in (1, 2):
            raise ShaderInputError(f"grid must be (N,) or (H, W) for this entry, got {tuple(grid)}")
        candidates = {tuple(grid)}
    for k, a in arrays.items():
        shape = tuple(fields[k]["shape"])
        cands = _lead_candidates(a, shape)
        if not cands:
            dims = ", ".join(str(s) for s in shape or (1,))
            raise ShaderInputError(
                f"stage input {k!r} ({fields[k]['type']}): expected shape (N, {dims}) or (H, W, {dims}), "
                f"got {_shape_text(a.shape)}"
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


@dataclass
class Checked:
    """One call's arguments, checked: what an entry wrapper takes."""

    lead: tuple[int, ...]  # (N,) | (H, W) | compute (Z, Y, X)
    inputs: dict[str, np.ndarray]  # field -> (N,) + shape, exact dtype
    call_grid: tuple[int, ...] | None  # fragment (H, W) or compute (X, Y, Z); None for flat lanes
    uniforms: dict[str, dict[str, Any]]  # instance -> the given fields (matrices now columns)
    textures: dict[str, Any]  # texture instance -> an (H, W, C) float array or a Texture

    @property
    def n(self) -> int:
        return int(np.prod(self.lead))


def check_call(
    entry: str,
    meta: dict[str, Any],
    blocks: dict[str, Any],
    inputs: Mapping[str, Any] | None,
    uniforms: Mapping[str, Any] | None,
    textures: Mapping[str, Any] | None,
    grid: tuple[int, ...] | None,
) -> Checked:
    """Check a call of `entry` against its interface `meta` (an `ENTRY_POINTS` entry) and the
    uniform blocks `blocks` (`UNIFORM_BLOCKS`); raise `ShaderInputError` naming what was
    expected and what was given."""
    check_entry(entry)
    stage = meta["stage"]
    given = _mapping(inputs, "inputs", "{field: array}")
    uniforms = _mapping(uniforms, "uniforms", "{field: value} or {block: {field: value}}")
    textures = _mapping(textures, "textures", "{texture: (H, W, C) array}")
    grid = check_grid(grid)
    fields = meta["inputs"]
    accepted = {k for k, f in fields.items() if not f.get("computed")}
    for k in given:
        if k not in accepted:
            kinds = ", ".join(sorted(accepted)) or "none"
            why = " (a builtin computed by the runner)" if k in fields else ""
            hint = "" if why else did_you_mean(k, accepted)
            raise ShaderInputError(f"entry {entry!r} has no stage input {k!r}{why}{hint}; its inputs: {kinds}")
    for k, f in fields.items():
        if f.get("required") and k not in given:
            raise ShaderInputError(
                f"entry {entry!r}: missing stage input {k!r} ({f['type']}, shape (..., "
                f"{', '.join(str(s) for s in f['shape']) or '1'}))"
            )
    arrays: dict[str, np.ndarray] = {}
    for k, v in given.items():
        f = fields[k]
        a = as_array(v, f"stage input {k!r}")
        check_range(a, f["type"], f["kind"], f"stage input {k!r}")
        if not _kind_ok(a, f["kind"]):
            raise ShaderInputError(
                f"stage input {k!r}: expected {f['type']} ({f['kind']} components), got dtype {a.dtype}"
            )
        arrays[k] = a

    flat: dict[str, np.ndarray] = {}
    if stage == "compute":
        if grid is None or len(grid) != 3:
            raise ShaderInputError(f"compute entry {entry!r} needs grid=(X, Y, Z), got {grid!r}")
        wgs = meta.get("workgroup_size", (1, 1, 1))
        if any(int(g) % int(s) for g, s in zip(grid, wgs, strict=True)):
            raise ShaderInputError(f"grid {tuple(grid)} is not a multiple of the workgroup size {tuple(wgs)}")
        lead: tuple[int, ...] = (grid[2], grid[1], grid[0])
        call_grid: tuple[int, ...] | None = grid
        _check_run_memory(entry, meta, lead, grid)
    else:
        lead = _common_lead(entry, arrays, fields, grid)
        _check_run_memory(entry, meta, lead, grid)
        n = int(np.prod(lead))
        for k, a in arrays.items():
            shape = tuple(fields[k]["shape"])
            flat[k] = np.ascontiguousarray(a.reshape((n,) + shape), dtype=_np_dtype(fields[k]["kind"]))
        call_grid = lead if (stage == "fragment" and len(lead) == 2) else None
    return Checked(lead, flat, call_grid, _check_uniforms(entry, meta, blocks, uniforms),
                   _check_textures(entry, meta, textures))


def _components(spec: dict[str, Any]) -> int:
    return math.prod(spec["shape"]) if spec["shape"] else 1


def _lane_values(meta: dict[str, Any]) -> int:
    """32-bit values one invocation moves: its stage inputs, its outputs and a position."""
    return 4 + sum(_components(f) for f in meta["inputs"].values()) + sum(
        _components(f) for f in meta["outputs"].values())


def _check_run_memory(entry: str, meta: dict[str, Any], lead: tuple[int, ...], grid: tuple[int, ...] | None) -> None:
    """The run's estimated footprint against the memory limit, before anything is allocated."""
    what = f"entry {entry!r}" + (f" with grid {grid}" if grid is not None else f" over {_shape_text(lead)} lanes")
    check_memory(what, math.prod(lead), _lane_values(meta))


def check_run_memory(program: ir.Program, entry: str, lanes: int, what: str) -> None:
    """Refuse (`ShaderInputError`) `lanes` invocations of `entry` over the memory limit: what a
    caller that makes the inputs itself (crossval) checks before making them."""
    check_memory(what, lanes, _lane_values(interface(program, entry).meta))


def _check_uniforms(entry: str, meta: dict[str, Any], blocks: dict[str, Any],
                    uniforms: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Route `{field: v}` / `{block or instance: {...}}` to instances; math matrices -> columns."""
    per_instance: dict[str, dict[str, Any]] = {inst: {} for inst in meta["uniforms"]}
    for k, v in uniforms.items():
        inst = _instance_for(k, meta["uniforms"])
        owners = [i for i, b in meta["uniforms"].items() if k in blocks[b]["fields"]]
        if inst is not None and isinstance(v, Mapping):
            per_instance[inst].update(_mapping(v, f"uniforms[{k!r}]", "{field: value}"))
            continue
        if inst is not None and not owners:
            raise ShaderInputError(f"uniforms[{k!r}]: block {k!r} takes a dict {{field: value}}, "
                                   f"got {type(v).__name__}")
        if not owners:
            known = sorted({f for b in meta["uniforms"].values() for f in blocks[b]["fields"]})
            raise ShaderInputError(
                f"entry {entry!r} reads no uniform {k!r}{did_you_mean(k, [*known, *meta['uniforms']])}"
                + (f"; uniform fields: {', '.join(known)}" if known else "")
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
    return per_instance


def _check_textures(entry: str, meta: dict[str, Any], textures: dict[str, Any]) -> dict[str, Any]:
    tex_meta = meta["textures"]
    bound: dict[str, Any] = {}
    for k, v in textures.items():
        inst = k if k in tex_meta else next((i for i, t in tex_meta.items() if t["texture"] == k), None)
        if inst is None:
            raise ShaderInputError(
                f"entry {entry!r} samples no texture {k!r}{did_you_mean(k, tex_meta)}; "
                f"its textures: {', '.join(tex_meta) or 'none'}"
            )
        if not isinstance(v, Texture):
            a = as_array(v, f"texture {k!r}")
            if a.ndim != 3 or not 1 <= a.shape[-1] <= 4 or a.dtype.kind != "f" or 0 in a.shape:
                raise ShaderInputError(
                    f"texture {k!r}: expected a float (H, W, C) array with H, W >= 1 and C in 1..4, "
                    f"got {a.dtype} {_shape_text(a.shape)}"
                )
        bound[inst] = v
    for inst in tex_meta:
        if inst not in bound:
            raise ShaderInputError(f"entry {entry!r}: texture {inst!r} is not bound")
    return bound


# ---------------------------------------------------------------------------------------------
# The IR's view of an entry (GL and WebGPU runs)


def _spec(t: Type, **extra: Any) -> dict[str, Any]:
    return {"type": str(t), "kind": component_kind(t), "shape": array_shape(t), **extra}


def entry_discards(e: ir.EntryPoint) -> bool:
    """Whether a fragment entry can discard (a `Discard` anywhere in its body; helpers can't)."""

    def walk(body: list[ir.Stmt]) -> bool:
        for s in body:
            if isinstance(s, ir.Discard):
                return True
            if isinstance(s, ir.If) and (walk(s.then) or walk(s.orelse)):
                return True
            if isinstance(s, (ir.ForRange, ir.While)) and walk(s.body):
                return True
        return False

    return e.stage is ir.Stage.FRAGMENT and walk(e.body)


@dataclass
class Interface:
    """One entry point's interface in the NumPy module's `ENTRY_POINTS` format."""

    entry: ir.EntryPoint
    inputs: dict[str, dict[str, Any]]
    outputs: dict[str, dict[str, Any]]
    blocks: dict[str, ir.UniformBlock]  # instance -> block
    textures: dict[str, ir.Texture]
    discards: bool

    @property
    def stage(self) -> str:
        return self.entry.stage.value

    @property
    def meta(self) -> dict[str, Any]:
        """This entry as the NumPy module's `ENTRY_POINTS` describes it."""
        return {"stage": self.stage, "inputs": self.inputs, "outputs": self.outputs,
                "uniforms": {inst: b.name for inst, b in self.blocks.items()},
                "textures": {n: {"texture": n, "filter": t.filter, "wrap": t.wrap} for n, t in self.textures.items()},
                "workgroup_size": tuple(self.entry.workgroup_size)}

    @property
    def block_tables(self) -> dict[str, Any]:
        """The blocks as the module's `UNIFORM_BLOCKS` describes them."""
        return {b.name: {"block": b.name, "instance": inst,
                         "fields": {f.name: _spec(f.type, default=f.default) for f in b.fields}}
                for inst, b in self.blocks.items()}


def interface(program: ir.Program, entry: str) -> Interface:
    """The interface of `entry` built from the IR, field for field what the NumPy backend emits."""
    check_entry(entry)
    try:
        e = program.entry(entry)
    except KeyError:
        names = ", ".join(x.name for x in program.entry_points)
        raise ShaderInputError(f"no entry point {entry!r}; entry points: {names}") from None
    fields = e.input.type.fields if e.input is not None and isinstance(e.input.type, StructType) else ()
    inputs: dict[str, dict[str, Any]] = {}
    for f in fields:
        extra: dict[str, Any] = {"builtin": f.builtin} if f.builtin else {}
        if e.stage is ir.Stage.COMPUTE:
            inputs[f.name] = _spec(f.type, **extra, required=False, computed=True)
        elif e.stage is ir.Stage.FRAGMENT and f.builtin == "position":
            inputs[f.name] = _spec(f.type, **extra, required=False)
        else:
            inputs[f.name] = _spec(f.type, **extra, required=True)
    outputs: dict[str, dict[str, Any]] = {}
    discards = entry_discards(e)
    if e.stage is ir.Stage.VERTEX and isinstance(e.return_type, StructType):
        for f in e.return_type.fields:
            outputs[f.name] = _spec(f.type, **({"builtin": f.builtin} if f.builtin else {}))
    elif e.stage is ir.Stage.FRAGMENT:
        outputs["color"] = _spec(e.return_type)
        if discards:
            outputs["discarded"] = {"type": "bool", "kind": "bool", "shape": ()}
    else:
        outputs["value"] = _spec(e.return_type)
    blocks = {program.uniform_block(n).instance: program.uniform_block(n) for n in e.uniforms}
    textures = {n: program.texture(n) for n in e.textures}
    return Interface(e, inputs, outputs, blocks, textures, discards)


@dataclass
class Prepared:
    """Checked, canonical arguments of one run."""

    iface: Interface
    lead: tuple[int, ...]  # (N,) | (H, W) | compute (Z, Y, X)
    inputs: dict[str, np.ndarray]  # field -> (N,) + shape, exact dtype
    uniforms: dict[str, dict[str, np.ndarray]]  # block name -> field -> canonical value
    textures: dict[str, np.ndarray]  # texture name -> float32 (H, W, C)
    grid: tuple[int, int, int] | None = None  # compute dispatch (X, Y, Z) in invocations

    @property
    def target(self) -> tuple[int, int]:
        """A fragment run's render target (H, W); flat `(N,)` lanes are one row of N pixels
        (as NumPy's `position`; NumPy's derivatives are 0 there, a GPU's are not)."""
        return (self.lead[0], self.lead[1]) if len(self.lead) == 2 else (1, self.lead[0])

    @property
    def n(self) -> int:
        return int(np.prod(self.lead))

    @property
    def padded_target(self) -> tuple[int, int]:
        """The target rounded up to even sizes: GPUs shade 2x2 quads, so an odd last row or
        column has helper pixels outside the target (see `padded_input`)."""
        h, w = self.target
        return h + h % 2, w + w % 2

    def padded_input(self, name: str) -> np.ndarray:
        """Field `name` over `padded_target`, `(H2 * W2, k)`: an extra column / row extrapolated
        linearly from the last two (what a GPU's interpolated varyings give a helper pixel, and
        what makes its derivatives NumPy's "difference with the left / upper neighbour");
        integers repeat the edge."""
        h, w = self.target
        a = self.inputs[name].reshape(h, w, -1)
        if w % 2:
            a = np.concatenate([a, _extend(a[:, -1:], a[:, -2:-1] if w > 1 else a[:, -1:])], axis=1)
        if h % 2:
            a = np.concatenate([a, _extend(a[-1:], a[-2:-1] if h > 1 else a[-1:])], axis=0)
        return np.ascontiguousarray(a.reshape(-1, a.shape[-1]))

    def crop(self, flat: np.ndarray) -> np.ndarray:
        """A `(H2 * W2, ...)` read of the padded target back to the `N` lanes."""
        h, w = self.target
        h2, w2 = self.padded_target
        if (h2, w2) == (h, w):
            return flat
        return np.ascontiguousarray(flat.reshape((h2, w2) + flat.shape[1:])[:h, :w]).reshape((h * w,) + flat.shape[1:])

    def shape_output(self, name: str, flat: np.ndarray) -> np.ndarray:
        """A flat `(N, ...)` output in the contract's shape (`lead + shape`, k = 1 for scalars)."""
        if name == "discarded":
            return flat.reshape(self.lead)
        shape = tuple(self.iface.outputs[name]["shape"])
        return flat.reshape(self.lead + (shape or (1,)))


def prepare(
    program: ir.Program,
    entry: str,
    inputs: Mapping[str, Any] | None = None,
    uniforms: Mapping[str, Any] | None = None,
    textures: Mapping[str, Any] | None = None,
    grid: tuple[int, ...] | None = None,
) -> Prepared:
    """Check one run's arguments against `entry`'s interface; raise `ShaderInputError` (the
    NumPy runner's messages) or return them canonical."""
    iface = interface(program, entry)
    c = check_call(entry, iface.meta, iface.block_tables, inputs, uniforms, textures, grid)
    dispatch = c.call_grid if iface.entry.stage is ir.Stage.COMPUTE else None
    return Prepared(iface, c.lead, c.inputs, _uniform_values(iface, c.uniforms), _texture_values(c.textures),
                    dispatch)  # type: ignore[arg-type]


def _extend(last: np.ndarray, prev: np.ndarray) -> np.ndarray:
    if last.dtype.kind != "f":
        return last
    return (last + (last - prev)).astype(last.dtype)


def _uniform_values(iface: Interface, given: dict[str, dict[str, Any]]) -> dict[str, dict[str, np.ndarray]]:
    """Every field of every block the entry reads, by block name: the declared default or the
    given value, checked and made exact-dtype by the NumPy runtime's own `uniform_block`."""
    tables = iface.block_tables
    out: dict[str, dict[str, np.ndarray]] = {}
    for inst, b in iface.blocks.items():
        checked = sk.uniform_block(lambda **kw: kw, given.get(inst, {}), tables[b.name])
        out[b.name] = {k: np.asarray(a)[0] for k, a in checked.items()}
    return out


def _texture_values(bound: dict[str, Any]) -> dict[str, np.ndarray]:
    return {k: np.ascontiguousarray(v.levels[0] if isinstance(v, Texture) else v, dtype=np.float32)
            for k, v in bound.items()}


def rgba(image: np.ndarray) -> np.ndarray:
    """`(H, W, C)` as `(H, W, 4)` float32 with the missing channels 0 and alpha 1 (the sampling
    rule), so every runtime uploads RGBA and samples the same values."""
    h, w, c = image.shape
    if c == 4:
        return np.ascontiguousarray(image, np.float32)
    out = np.zeros((h, w, 4), np.float32)
    out[..., 3] = 1.0
    out[..., :c] = image
    return out

