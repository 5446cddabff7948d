"""Run the emitted WGSL on a real WebGPU implementation (wgpu-py): `run_webgpu`.

What runs (docs/runtime.md says why each measures the real thing), always the WGSL backend's
whole module compiled by naga, with a harness appended (`shaderkit.backends.wgsl_harness`):
- vertex entries: a generated `@compute` wrapper calls `<entry>_body` per vertex (WebGPU vertex
  shaders can't write storage buffers) and stores every Varyings field, `position` in the GL
  convention (the `@vertex` wrapper's flip is not applied);
- fragment entries: a real render pass over an `(H, W)` target, `rgba32float` colour and an
  `r32float` alive flag, the Varyings read from a storage buffer by pixel;
- compute entries: the real `@compute` entry, `out_data` read back.

Textures are `rgba32float` with every `mip_chain` level uploaded when the device has
`float32-filterable` (asked for whenever the adapter offers it), else `rgba16float` (describe()
says so; the tolerance for that case is in docs/runtime.md).

The wgpu instance is restricted to Vulkan unless `SHADERKIT_WGPU_BACKENDS` says otherwise
(e.g. `GL`): wgpu's GL adapter makes its own EGL context current and breaks moderngl in the
same process (ARCHITECTURE.md), so use it from a process without `shaderkit.runtime.gl`.

Threads: wgpu has no per-thread current state (unlike GL: the device and queue may be used from
any thread), but runs share cached buffers, targets and input textures, so one lock serialises
every run (and every public call here) instead of an owner thread: the same safety for an
uncontended lock's cost. Nothing here touches any GL context.

Caches (`shaderkit.runtime.caches`): modules, pipelines, layouts, targets, input textures,
buffers and uploaded textures are kept between runs, bounded by bytes (`set_cache_limit`,
`SHADERKIT_RUNTIME_CACHE_MB`, 256 MB by default, least recently used released first, at the end
of a run); an Effect's modules and pipelines are released when it is garbage-collected (at once
when the runtime is idle, else at the start of the next call). A run of 0 invocations returns
empty outputs: wgpu aborts the process on a 0-sized dispatch or buffer binding.

What every GPU runtime shares (availability, describe, limits, the cache knobs, the reset after
a fork, the call order of a run) is `shaderkit.runtime.backend.DeviceBackend`; `WebGpuBackend`
(`BACKEND`, registered as "wgsl") fills in its hooks, and the module functions call it.
"""

from __future__ import annotations

import hashlib
import os
import threading
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from shaderkit.backends.common import Emitted
from shaderkit.backends.wgsl_harness import (
    GROUP,
    IN_BINDING,
    OUT_BINDING,
    PARAMS_BINDING,
    WORKGROUP,
    Slot,
    WgslHarness,
    emit_wgsl_harness,
)
from shaderkit.diagnostics import ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind, Scalar, Vector
from shaderkit.runtime.backend import DeviceBackend
from shaderkit.runtime.caches import PROGRAM_BYTES, ByteLru, Owners, default_limit
from shaderkit.runtime.inputs import Prepared, ShaderInputError, rgba
from shaderkit.runtime.limits import DeviceLimits
from shaderkit.runtime.textures import mip_chain
from shaderkit.runtime.tiling import run_fragment_tiled, run_lanes_batched
from shaderkit.runtime.uniforms import pack_block

__all__ = ["BACKEND", "WebGpuBackend", "WebGpuUnavailable", "available", "cache_stats", "describe", "limits",
           "open_device", "run_webgpu", "set_cache_limit", "unavailable_reason"]

T = TypeVar("T")
_WRAP = {"repeat": "repeat", "clamp": "clamp-to-edge", "mirror": "mirror-repeat"}


class WebGpuUnavailable(RuntimeError):
    """wgpu is missing or finds no adapter; the message says why."""


class _Wgpu:
    def __init__(self) -> None:
        self.device: Any = None
        self.adapter: Any = None
        self.error: str | None = None
        self.limits: DeviceLimits | None = None  # read once, under the lock
        self.texture_format = "rgba32float"
        self.float_targets = True  # False: the adapter can't render to rgba32float (bits via rgba32uint)
        # modules, pipelines, layouts, targets, inputs, buffers, textures
        self.cache = ByteLru(default_limit())
        self.owners = Owners()
        self.samplers: dict[tuple[str, str], Any] = {}  # at most 2 filters x 3 wraps
        self.harnesses: dict[tuple[int, str, bool, bool], WgslHarness] = {}  # by owner token

    def drain(self) -> None:
        """Release what belonged to programs collected since the last call (lock held)."""
        for tok in self.owners.drain():
            self.cache.forget_owner(tok)
            for k in [k for k in self.harnesses if k[0] == tok]:
                del self.harnesses[k]

    def started(self) -> bool:
        return self.device is not None

    def get_device(self) -> Any:
        if self.device is not None:
            return self.device
        if self.error is not None:
            raise WebGpuUnavailable(self.error)
        try:
            self.adapter, self.device, features = open_device(("float32-filterable",), "shaderkit-runtime")
        except WebGpuUnavailable as exc:
            self.error = str(exc)
            raise
        half = os.environ.get("SHADERKIT_WGPU_TEXTURES") == "rgba16float"
        self.texture_format = "rgba32float" if features and not half else "rgba16float"
        return self.device


def open_device(wanted: tuple[str, ...], label: str) -> tuple[Any, Any, set[str]]:
    """`(adapter, device, features)`: a device with those of the `wanted` features the
    adapter offers (the runtime's and the renderer's: each keeps its own device, with its own
    features). `WebGpuUnavailable` says why not; callers remember it."""
    from shaderkit.validate import naga

    try:
        adapter = naga.request_adapter("high-performance")
        features = {f for f in wanted if f in adapter.features}
        device = adapter.request_device_sync(required_features=sorted(features), label=label)
    except naga.NagaUnavailable as exc:
        raise WebGpuUnavailable(str(exc)) from exc
    except Exception as exc:  # wgpu raises plain RuntimeErrors when no backend works
        detail = str(exc).strip() or "(no message)"
        raise WebGpuUnavailable(f"wgpu could not create a device: {type(exc).__name__}: {detail}") from exc
    return adapter, device, features


_W = _Wgpu()
_LOCK = threading.Lock()  # not re-entrant: public functions take it, internal ones never do


def _locked(fn: Callable[..., T], *args: Any) -> T:
    with _LOCK:
        _W.drain()
        return fn(*args)


def _release_when_idle() -> None:
    """A program was collected (any thread, maybe inside a run): release its objects now if no
    call is running, else the next call does."""
    if _LOCK.acquire(blocking=False):
        try:
            _W.drain()
        finally:
            _LOCK.release()


_W.owners.on_dead = _release_when_idle


def _drop(_: Any) -> None:
    """wgpu-py objects are released when the last reference goes (no cycles hold them)."""


class WebGpuBackend(DeviceBackend):
    """The WebGPU runtime behind `Effect.run(backend="wgsl")` (`shaderkit.runtime.backend`)."""

    name, target, title = "wgsl", "wgsl", "WebGPU"
    unavailable = WebGpuUnavailable
    cache_kinds = ("module", "pipeline", "layout", "target", "input", "buffer", "texture")
    fork_why = "wgpu-native's threads and locks don't survive a fork"

    def serial(self, fn: Callable[..., T], *args: Any) -> T:
        return _locked(fn, *args)

    def state(self) -> _Wgpu:
        return _W

    def new_state(self) -> _Wgpu:
        global _W, _LOCK
        _W, _LOCK = _Wgpu(), threading.Lock()  # the parent's lock may have been held at the fork
        _W.owners.on_dead = _release_when_idle
        return _W

    def start(self) -> None:
        _W.get_device()

    def device_line(self) -> str:
        info = _W.adapter.info
        return (f"WebGPU: {info['device']} ({info['adapter_type']}) via {info['backend_type']}, "
                f"textures {_W.texture_format}")

    def device_limits(self) -> DeviceLimits:
        lim = _W.device.limits
        return DeviceLimits("wgsl", self.device_line(), int(lim["max-texture-dimension-2d"]),
                            max_lanes=int(lim["max-compute-workgroups-per-dimension"]) * WORKGROUP,
                            max_workgroups=int(lim["max-compute-workgroups-per-dimension"]),
                            max_storage_binding=int(lim["max-storage-buffer-binding-size"]))

    def run_prepared(self, program: ir.Program, prep: Prepared, lim: DeviceLimits) -> dict[str, np.ndarray]:
        e = prep.iface.entry
        if e.stage is ir.Stage.VERTEX:
            h = _harness(program, e.name, False)  # lanes per batch: its buffers fit one binding
            cap = lim.max_storage_binding // (16 * max(len(h.inputs), h.out_slots, 1))
            return run_lanes_batched(prep, lim.batch_lanes(cap), lambda p: _run_vertex(program, e, p))
        if e.stage is ir.Stage.FRAGMENT:
            return run_fragment_tiled(prep, lim.tile_side(), lambda p: _run_fragment(program, e, p))
        _check_dispatch(e, prep, lim)
        return _run_compute(program, e, prep)

    def extra_stats(self) -> dict[str, int]:
        return {"harnesses": len(_W.harnesses)}


BACKEND = WebGpuBackend()
os.register_at_fork(after_in_child=BACKEND.after_fork)


def available() -> bool:
    return BACKEND.available()


def unavailable_reason() -> str | None:
    return BACKEND.unavailable_reason()


def describe() -> str:
    """e.g. 'WebGPU: llvmpipe (LLVM 15.0.6, 256 bits) (CPU) via Vulkan, textures rgba32float'."""
    return BACKEND.describe()


def limits() -> DeviceLimits:
    """The device's size limits (`shaderkit.runtime.limits`)."""
    return BACKEND.limits()


def _check_dispatch(e: ir.EntryPoint, prep: Prepared, lim: DeviceLimits) -> None:
    """A compute grid can't be tiled (its builtins and `num_workgroups` would change): refuse
    one the device can't dispatch or whose results don't fit one storage binding."""
    assert prep.grid is not None
    groups = [g // s for g, s in zip(prep.grid, e.workgroup_size, strict=True)]
    if max(groups) > lim.max_workgroups:
        raise ShaderInputError(f"grid {tuple(prep.grid)} is {tuple(groups)} workgroups of "
                               f"{tuple(e.workgroup_size)}; the WebGPU device ({lim.device}) dispatches at most "
                               f"{lim.max_workgroups} per dimension")
    t = e.return_type
    stride = {1: 4, 2: 8, 3: 16, 4: 16}[t.size if isinstance(t, Vector) else 1]  # as _run_compute lays it out
    if prep.n * stride > lim.max_storage_binding:
        raise ShaderInputError(f"grid {tuple(prep.grid)}: {prep.n:,} results of {stride} bytes exceed the "
                               f"{lim.max_storage_binding:,}-byte storage binding of the WebGPU device ({lim.device})")


def texture_format() -> str:
    """`rgba32float`, or `rgba16float` where the device can't filter 32-bit floats."""
    def job() -> str:
        _W.get_device()
        return _W.texture_format

    return _locked(job)


def set_cache_limit(nbytes: int) -> int:
    """Bound what the WebGPU runtime keeps between runs to `nbytes` (enforced at once and at
    the end of every run, least recently used first); returns the previous limit."""
    return BACKEND.set_cache_limit(nbytes)


def cache_stats() -> dict[str, int]:
    """What the WebGPU runtime holds now: entries by kind (`module`, `pipeline`, `layout`,
    `target`, `input`, `buffer`, `texture`), `bytes` (as counted), `limit`, `effects`,
    `harnesses`."""
    return BACKEND.cache_stats()


# ---------------------------------------------------------------------------------------------
# Modules, pipelines, resources


def _module(owner: int, emitted: Emitted) -> Any:
    key = ("module", emitted.text)
    mod = _W.cache.get(key, owner)
    if mod is not None:
        return mod
    import wgpu

    from shaderkit.validate.naga import parse_naga_error

    try:
        mod = _W.device.create_shader_module(code=emitted.text, label="shaderkit-harness")
    except wgpu.GPUError as exc:
        raise ShaderkitError([parse_naga_error(str(getattr(exc, "message", None) or exc), emitted)]) from None
    return _W.cache.put(key, mod, PROGRAM_BYTES, _drop, "module", owner)


def _group0_entries(program: ir.Program, e: ir.EntryPoint, harness: WgslHarness) -> list[dict]:
    import wgpu

    vis = wgpu.ShaderStage.COMPUTE if e.stage is not ir.Stage.FRAGMENT else wgpu.ShaderStage.FRAGMENT
    filterable = "float"  # rgba32float with float32-filterable, or rgba16float
    out: list[dict] = []
    for name in e.uniforms:
        b = program.uniform_block(name)
        out.append({"binding": b.binding, "visibility": vis, "buffer": {"type": "uniform"}})
    for name in e.textures:
        t = program.texture(name)
        out.append({"binding": t.wgsl_texture_binding, "visibility": vis,
                    "texture": {"sample_type": filterable, "view_dimension": "2d"}})
        out.append({"binding": t.wgsl_sampler_binding, "visibility": vis, "sampler": {"type": "filtering"}})
    if e.stage is ir.Stage.COMPUTE:
        out.append({"binding": _out_binding(program), "visibility": vis, "buffer": {"type": "storage"}})
    return out


def _out_binding(program: ir.Program) -> int:
    return len(program.uniforms) + 2 * len(program.textures)  # docs/conventions.md


def _group1_entries(stage: ir.Stage) -> list[dict]:
    import wgpu

    if stage is ir.Stage.COMPUTE:
        return []
    if stage is ir.Stage.FRAGMENT:
        return [{"binding": IN_BINDING, "visibility": wgpu.ShaderStage.FRAGMENT,
                 "texture": {"sample_type": "uint", "view_dimension": "2d-array"}}]
    vis = wgpu.ShaderStage.COMPUTE
    return [{"binding": IN_BINDING, "visibility": vis, "buffer": {"type": "read-only-storage"}},
            {"binding": PARAMS_BINDING, "visibility": vis, "buffer": {"type": "uniform"}},
            {"binding": OUT_BINDING, "visibility": vis, "buffer": {"type": "storage"}}]


def _layout(entries: list[dict]) -> tuple[str, Any]:
    key = ("layout", repr(entries))
    lay = _W.cache.get(key)
    if lay is None:
        lay = _W.cache.put(key, _W.device.create_bind_group_layout(entries=entries), 1024, _drop, "layout")
    return key[1], lay


def _pipeline(owner: int, program: ir.Program, e: ir.EntryPoint, harness: WgslHarness) -> tuple[Any, Any, Any]:
    k0, g0 = _layout(_group0_entries(program, e, harness))
    k1, g1 = _layout(_group1_entries(e.stage)) if e.stage is not ir.Stage.COMPUTE else ("", None)
    key = ("pipeline", harness.emitted.text, harness.entry, k0, k1)  # layouts by content: ids recycle
    hit = _W.cache.get(key, owner)
    if hit is not None:
        return hit, g0, g1
    import wgpu

    from shaderkit.validate.naga import parse_naga_error

    mod = _module(owner, harness.emitted)
    layout = _W.device.create_pipeline_layout(bind_group_layouts=[g0] + ([g1] if g1 is not None else []))
    try:
        if e.stage is ir.Stage.FRAGMENT:
            pipe = _W.device.create_render_pipeline(
                layout=layout,
                vertex={"module": mod, "entry_point": harness.vertex},
                primitive={"topology": "triangle-list", "cull_mode": "none"},
                fragment={"module": mod, "entry_point": harness.entry, "targets": _target_formats()},
            )
        else:
            pipe = _W.device.create_compute_pipeline(layout=layout,
                                                     compute={"module": mod, "entry_point": harness.entry})
    except wgpu.GPUError as exc:
        d = parse_naga_error(str(getattr(exc, "message", None) or exc), harness.emitted)
        d.notes.insert(0, f"while creating the {e.stage.value} pipeline for entry point {e.name!r}")
        raise ShaderkitError([d]) from None
    return _W.cache.put(key, pipe, PROGRAM_BYTES, _drop, "pipeline", owner), g0, g1


def _buffer(key: tuple, data: bytes, usage: int, size: int = 0) -> Any:
    """A cached buffer of at least `size` (or `len(data)`) bytes, holding `data` at 0."""
    key = ("buffer",) + key
    buf = _W.cache.get(key)
    size = max(16, len(data), size)
    if buf is None or buf.size < size:
        _W.cache.discard(key)
        buf = _W.cache.put(key, _W.device.create_buffer(size=size, usage=usage), size, _drop, "buffer")
    if data:
        _W.device.queue.write_buffer(buf, 0, data)
    return buf


def _texture_view(image: np.ndarray) -> Any:
    import wgpu

    data = rgba(image)
    fmt = _W.texture_format
    key = ("texture", fmt, data.shape, hashlib.blake2b(data.tobytes(), digest_size=16).digest())
    view = _W.cache.get(key)
    if view is not None:
        return view
    levels = mip_chain(data)
    h, w = data.shape[:2]
    tex = _W.device.create_texture(size=(w, h, 1), mip_level_count=len(levels), format=fmt,
                                   usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
    for k, lvl in enumerate(levels):
        lh, lw = lvl.shape[:2]
        px = lvl if fmt == "rgba32float" else lvl.astype(np.float16)
        _W.device.queue.write_texture({"texture": tex, "mip_level": k, "origin": (0, 0, 0)}, px.tobytes(),
                                      {"offset": 0, "bytes_per_row": lw * px.itemsize * 4, "rows_per_image": lh},
                                      (lw, lh, 1))
    view = tex.create_view()
    nbytes = sum(lvl.size for lvl in levels) * (4 if fmt == "rgba32float" else 2)
    return _W.cache.put(key, view, nbytes, _drop, "texture")


def _sampler(filt: str, wrap: str) -> Any:
    s = _W.samplers.get((filt, wrap))
    if s is None:
        mode = "linear" if filt == "linear" else "nearest"
        s = _W.samplers[(filt, wrap)] = _W.device.create_sampler(
            address_mode_u=_WRAP[wrap], address_mode_v=_WRAP[wrap], mag_filter=mode, min_filter=mode,
            mipmap_filter=mode, lod_max_clamp=32.0)
    return s


def _group0(program: ir.Program, e: ir.EntryPoint, prep: Prepared, layout: Any, extra: list[dict]) -> Any:
    import wgpu

    entries: list[dict] = []
    for name in e.uniforms:
        b = program.uniform_block(name)
        buf = _buffer(("ubo", b.binding), pack_block(b, prep.uniforms[name], "wgsl"),
                      wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        entries.append({"binding": b.binding, "resource": {"buffer": buf, "offset": 0, "size": b.wgsl_size}})
    for name in e.textures:
        t = program.texture(name)
        entries.append({"binding": t.wgsl_texture_binding, "resource": _texture_view(prep.textures[name])})
        entries.append({"binding": t.wgsl_sampler_binding, "resource": _sampler(t.filter, t.wrap)})
    return _W.device.create_bind_group(layout=layout, entries=entries + extra)


def _pack_slots(prep: Prepared, slots: list[Slot], padded: bool = False) -> np.ndarray:
    """`(n, slots, 4)` u32: each field's bits in its slot (fragment runs: over the padded target)."""
    data = {s.field: prep.padded_input(s.field) if padded else prep.inputs[s.field] for s in slots}
    n = prep.n if not padded else int(np.prod(prep.padded_target))
    out = np.zeros((n, max(len(slots), 1), 4), np.uint32)
    for s in slots:
        out[:, s.slot, : s.width] = data[s.field].reshape(n, s.width).view(np.uint32)
    return out


def _input_layers(prep: Prepared, slots: list[Slot], hh: int, ww: int) -> Any:
    """The fragment inputs as an `rgba32uint` texture array, one layer per slot (a cached
    texture per size, rewritten each run)."""
    import wgpu

    # >= 2 layers: wgpu's GL backend guesses a 1-layer texture is a plain 2D one (and warns)
    layers = max(len(slots), 2)
    key = ("input", hh, ww, layers)
    hit = _W.cache.get(key)
    if hit is None:
        tex = _W.device.create_texture(size=(ww, hh, layers), format="rgba32uint",
                                       usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
        hit = _W.cache.put(key, (tex, tex.create_view(dimension="2d-array")), hh * ww * layers * 16, _drop,
                           "input")
    tex, view = hit
    packed = _pack_slots(prep, slots, padded=True)
    if packed.shape[1] < layers:
        packed = np.concatenate([packed, np.zeros((packed.shape[0], layers - packed.shape[1], 4), np.uint32)], 1)
    data = np.ascontiguousarray(packed.transpose(1, 0, 2))  # layer-major
    _W.device.queue.write_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)}, data.tobytes(),
                                  {"offset": 0, "bytes_per_row": ww * 16, "rows_per_image": hh}, (ww, hh, layers))
    return view


def _unpack_slot(raw: np.ndarray, s: Slot) -> np.ndarray:
    bits = np.ascontiguousarray(raw[:, s.slot, : s.width])
    return bits.view({Kind.FLOAT: np.float32, Kind.INT: np.int32, Kind.UINT: np.uint32}[s.kind])


def _harness(program: ir.Program, entry: str, explicit: bool) -> WgslHarness:
    k = (_W.owners.token(program), entry, explicit, _W.float_targets)
    hit = _W.harnesses.get(k)
    if hit is None:
        hit = _W.harnesses[k] = emit_wgsl_harness(program, entry, explicit, uint_targets=not _W.float_targets)
    return hit


# ---------------------------------------------------------------------------------------------
# Stages



def _usage_in() -> int:
    import wgpu

    return wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST


def _usage_params() -> int:
    import wgpu

    return wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST


def _run_vertex(program: ir.Program, e: ir.EntryPoint, prep: Prepared) -> dict[str, np.ndarray]:
    import wgpu

    h = _harness(program, e.name, False)
    pipe, g0l, g1l = _pipeline(_W.owners.token(program), program, e, h)
    n = prep.n
    sk_in = _buffer(("in",), _pack_slots(prep, h.inputs).tobytes(), _usage_in())
    params = _buffer(("params",), np.array([n, 0, 0, 0], np.uint32).tobytes(), _usage_params())
    out_size = n * h.out_slots * 16
    sk_out = _buffer(("out",), b"", wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC, out_size)
    bg0 = _group0(program, e, prep, g0l, [])
    bg1 = _W.device.create_bind_group(layout=g1l, entries=[
        {"binding": IN_BINDING, "resource": {"buffer": sk_in, "offset": 0, "size": sk_in.size}},
        {"binding": PARAMS_BINDING, "resource": {"buffer": params, "offset": 0, "size": 16}},
        {"binding": OUT_BINDING, "resource": {"buffer": sk_out, "offset": 0, "size": out_size}},
    ])
    enc = _W.device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg0)
    cp.set_bind_group(GROUP, bg1)
    cp.dispatch_workgroups((n + WORKGROUP - 1) // WORKGROUP, 1, 1)
    cp.end()
    _W.device.queue.submit([enc.finish()])
    # read_buffer maps a staging copy and so waits for the dispatch (on_submitted_work_done_sync
    # is broken in wgpu-py 0.32)
    raw = np.frombuffer(_W.device.queue.read_buffer(sk_out, 0, out_size), np.uint32).reshape(n, h.out_slots, 4)
    return {s.field: prep.shape_output(s.field, _unpack_slot(raw, s)) for s in h.outputs}


def _target_formats() -> list[dict]:
    if _W.float_targets:
        return [{"format": "rgba32float"}, {"format": "r32float"}]
    return [{"format": "rgba32uint"}, {"format": "r32uint"}]


def _target(hh: int, ww: int) -> tuple[Any, Any]:
    import wgpu

    key = ("target", hh, ww, _W.float_targets)
    t = _W.cache.get(key)
    if t is None:
        usage = wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC
        color, alive = (f["format"] for f in _target_formats())
        t = _W.cache.put(key, (_W.device.create_texture(size=(ww, hh, 1), format=color, usage=usage),
                               _W.device.create_texture(size=(ww, hh, 1), format=alive, usage=usage)),
                         hh * ww * 20, _drop, "target")
    return t


def _read_texture(tex: Any, hh: int, ww: int, comps: int) -> np.ndarray:
    raw = _W.device.queue.read_texture({"texture": tex, "mip_level": 0, "origin": (0, 0, 0)},
                                       {"offset": 0, "bytes_per_row": ww * comps * 4, "rows_per_image": hh},
                                       (ww, hh, 1))
    bits = np.frombuffer(raw, np.uint32).reshape(hh * ww, comps)
    return bits.view(np.float32) if comps == 4 else (bits != 0).astype(np.float32)  # colour bits, flag


def _run_fragment(program: ir.Program, e: ir.EntryPoint, prep: Prepared) -> dict[str, np.ndarray]:
    explicit = any(f.get("builtin") == "position" and k in prep.inputs for k, f in prep.iface.inputs.items())
    h = _harness(program, e.name, explicit)
    try:
        pipe, g0l, g1l = _pipeline(_W.owners.token(program), program, e, h)
    except ShaderkitError as exc:
        if not (_W.float_targets and "is not renderable" in str(exc)):
            raise
        _W.float_targets = False  # wgpu's GL backend: render the same bits through rgba32uint
        h = _harness(program, e.name, explicit)
        pipe, g0l, g1l = _pipeline(_W.owners.token(program), program, e, h)
    hh, ww = prep.padded_target  # even: every 2x2 quad lies inside the target
    bg0 = _group0(program, e, prep, g0l, [])
    bg1 = _W.device.create_bind_group(layout=g1l, entries=[
        {"binding": IN_BINDING, "resource": _input_layers(prep, h.inputs, hh, ww)}])
    color, alive = _target(hh, ww)
    enc = _W.device.create_command_encoder()
    rp = enc.begin_render_pass(color_attachments=[
        {"view": color.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0)},
        {"view": alive.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0)},
    ])
    rp.set_pipeline(pipe)
    rp.set_bind_group(0, bg0)
    rp.set_bind_group(GROUP, bg1)
    rp.draw(3)
    rp.end()
    _W.device.queue.submit([enc.finish()])
    out = {"color": prep.shape_output("color", prep.crop(_read_texture(color, hh, ww, 4)).copy())}
    if prep.iface.discards:
        out["discarded"] = prep.shape_output("discarded", prep.crop(_read_texture(alive, hh, ww, 1))[:, 0] == 0.0)
    return out


def _run_compute(program: ir.Program, e: ir.EntryPoint, prep: Prepared) -> dict[str, np.ndarray]:
    import wgpu

    h = _harness(program, e.name, False)
    pipe, g0l, _ = _pipeline(_W.owners.token(program), program, e, h)
    t = e.return_type
    width = t.size if isinstance(t, Vector) else 1
    assert isinstance(t, (Scalar, Vector))
    stride = {1: 4, 2: 8, 3: 16, 4: 16}[width]  # WGSL array<T> element stride
    n = prep.n
    size = n * stride
    out = _buffer(("out_data",), b"", wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC, size)
    bg0 = _group0(program, e, prep, g0l,
                  [{"binding": _out_binding(program), "resource": {"buffer": out, "offset": 0, "size": size}}])
    assert prep.grid is not None
    groups = [g // s for g, s in zip(prep.grid, e.workgroup_size, strict=True)]
    enc = _W.device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg0)
    cp.dispatch_workgroups(*groups)
    cp.end()
    _W.device.queue.submit([enc.finish()])
    dtype = {Kind.FLOAT: np.float32, Kind.INT: np.int32, Kind.UINT: np.uint32}[t.kind]  # no bool in storage
    raw = np.frombuffer(_W.device.queue.read_buffer(out, 0, size), dtype).reshape(n, stride // 4)[:, :width]
    return {"value": prep.shape_output("value", np.ascontiguousarray(raw))}


def run_webgpu(
    program: Any,
    entry: str,
    inputs: Mapping[str, Any] | None = None,
    uniforms: Mapping[str, Any] | None = None,
    textures: Mapping[str, Any] | None = None,
    grid: tuple[int, ...] | None = None,
) -> dict[str, np.ndarray]:
    """Run `entry` of `program` (an IR `Program`, or an `Effect`) on WebGPU; the arguments and
    the result are exactly `run_numpy`'s. Raises `ShaderInputError` for bad arguments,
    `ShaderkitError` (E901) when naga or the driver rejects the module, `WebGpuUnavailable`
    without an adapter. The call order is `DeviceBackend.run`'s (arguments, then under the
    lock: device limits, empty runs, the device)."""
    return BACKEND.run(program, entry, inputs, uniforms, textures, grid)
