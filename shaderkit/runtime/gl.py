"""Run the emitted glsl330 on a real OpenGL driver (moderngl, EGL): `run_gl`.

What runs (docs/runtime.md says why each measures the real thing):
- vertex entries: the *unchanged* glsl330 vertex shader, under transform feedback capturing
  `gl_Position` and every `v_<field>` varying (rasterisation discarded);
- fragment entries: the backend's emitted code with a harness `main` and interface
  (`shaderkit.backends.glsl_harness`): a full-screen triangle over an `(H, W)` framebuffer with
  `RGBA32F` attachments (colour, alive flag), Varyings read from float / integer textures with
  `texelFetch(tex, ivec2(gl_FragCoord.xy), 0)`;
- compute entries: glsl330 has no compute stage, so none (`GlUnavailable` says so; NumPy and
  WebGPU cover compute).

Threads and the caller's GL state: one context per process, created on first use and owned by
one thread (`shaderkit-gl`, `shaderkit.runtime.owner`), which runs all GL work; a call from any
thread queues its job there and waits for the result. Chosen over a context per thread because
an EGL context is current in one thread at a time and moderngl objects are not thread-safe, and
one owner keeps one set of compiled programs (a context per thread would compile and hold
everything once per thread). It also means the calling thread's current GL context (a user's
own moderngl context, a renderer's) is never touched: EGL's current context is per thread, and
no shaderkit GL call makes anything current on the caller's thread.

Caches (`shaderkit.runtime.caches`): programs, render targets, input textures, buffers and
uploaded textures are kept and reused, so a repeated call costs uploads, one draw and a read;
they are bounded by bytes (`set_cache_limit`, `SHADERKIT_RUNTIME_CACHE_MB`, 256 MB by default,
least recently used released first, at the end of a run), and an Effect's programs are
released when the Effect is garbage-collected. A run that fails releases what it made for
itself (`finally`), so the next run starts clean. A run of 0 invocations returns empty outputs
without asking the driver to draw nothing. The inputs/outputs contract is the NumPy runner's
(see `shaderkit.runtime.inputs`).

What every GPU runtime shares (availability, describe, limits, the cache knobs, the reset after
a fork, the call order of a run) is `shaderkit.runtime.backend.DeviceBackend`; `GlBackend`
(`BACKEND`, registered as "glsl") fills in its hooks, and the module functions call it.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import hashlib
import re
from collections.abc import Callable, Iterator, Mapping
from typing import Any, TypeVar

import numpy as np

from shaderkit.backends.common import Emitted
from shaderkit.backends.glsl import emit_glsl
from shaderkit.backends.glsl_harness import (
    FragmentHarness,
    emit_fragment_harness,
    glsl_resource_names,
    vertex_varyings,
)
from shaderkit.diagnostics import NO_SPAN, Diagnostic, ShaderkitError
from shaderkit.ir import nodes as ir
from shaderkit.ir.types import Kind
from shaderkit.runtime.backend import DeviceBackend
from shaderkit.runtime.caches import PROGRAM_BYTES, ByteLru, Owners, default_limit
from shaderkit.runtime.inputs import Prepared, rgba
from shaderkit.runtime.limits import DeviceLimits
from shaderkit.runtime.owner import OwnerThread
from shaderkit.runtime.textures import mip_chain
from shaderkit.runtime.tiling import run_fragment_tiled, run_lanes_batched
from shaderkit.runtime.uniforms import pack_block

__all__ = ["BACKEND", "GlBackend", "GlUnavailable", "available", "cache_stats", "describe", "driver_diagnostics",
           "gl_proc", "limits", "preserve_current_context", "run_gl", "set_cache_limit", "unavailable_reason"]

DRIVER_CODE = "E903"  # the OpenGL driver rejected emitted (or harness) GLSL

# A triangle covering the viewport: ids 0, 1, 2 -> (-1, -1), (3, -1), (-1, 3); CCW. z = 0 and
# w = 1 give gl_FragCoord.z = 0.5 and .w = 1, the NumPy runner's default `position`.
_FULLSCREEN_VS = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

_GL_TEXTURE_WRAP_S, _GL_TEXTURE_WRAP_T = 0x2802, 0x2803
_GL_MIRRORED_REPEAT = 0x8370
T = TypeVar("T")


class GlUnavailable(RuntimeError):
    """No OpenGL context (moderngl or EGL missing), or the stage can't run on GL."""


class _Gl:
    """The process's context and everything cached on it; touched only on the owner thread."""

    def __init__(self) -> None:
        self.ctx: Any = None
        self.error: str | None = None
        self.limits: DeviceLimits | None = None  # read once, on the owner thread
        self.cache = ByteLru(default_limit())  # programs, targets, inputs, buffers, textures
        self.owners = Owners()
        self.samplers: dict[tuple[str, str], Any] = {}  # at most 2 filters x 3 wraps
        self.scratch: Any = None
        self._procs: dict[str, Any] = {}
        # per-Program emitted code, by owner token (dropped when the program is collected)
        self.emitted: dict[tuple[int, str, bool], Any] = {}

    def started(self) -> bool:
        return self.ctx is not None

    def context(self) -> Any:
        if self.ctx is not None:
            return self.ctx
        if self.error is not None:
            raise GlUnavailable(self.error)
        try:
            import moderngl

            self.ctx = moderngl.create_context(standalone=True, backend="egl")
        except Exception as exc:  # ImportError, or moderngl.Error when EGL finds no display
            self.error = f"no OpenGL context through EGL: {type(exc).__name__}: {exc}"
            raise GlUnavailable(self.error) from exc
        if self.ctx.version_code < 330:
            self.error = f"OpenGL {self.ctx.version_code} is older than 3.3 ({self.ctx.info['GL_RENDERER']})"
            self.ctx.release()
            self.ctx = None
            raise GlUnavailable(self.error)
        return self.ctx

    # -- raw GL for what moderngl does not expose (mirrored repeat, glIs* for the tests)

    def proc(self, name: str, proto: Any) -> Any:
        fn = self._procs.get(name)
        if fn is None:
            fn = self._procs[name] = gl_proc(name, proto)
        return fn

    def sampler_parameteri(self, glo: int, pname: int, value: int) -> None:
        proto = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int)
        self.proc("glSamplerParameteri", proto)(glo, pname, value)

    def cached(self, program: ir.Program, key: str, flag: bool, make: Callable[[], T]) -> T:
        k = (self.owners.token(program), key, flag)
        hit = self.emitted.get(k)
        if hit is None:
            hit = self.emitted[k] = make()
        return hit

    def drain(self) -> None:
        """Release what belonged to programs collected since the last job."""
        for tok in self.owners.drain():
            self.cache.forget_owner(tok)
            for k in [k for k in self.emitted if k[0] == tok]:
                del self.emitted[k]


_GL = _Gl()
_EGL_DRAW, _EGL_READ = 0x3059, 0x305A


def _on_gl(fn: Callable[..., T], *args: Any) -> T:
    """`fn(*args)` on the GL thread, after releasing what collected programs left."""
    def job() -> T:
        _GL.drain()
        return fn(*args)

    return _OWNER.call(job)


class GlBackend(DeviceBackend):
    """The OpenGL runtime behind `Effect.run(backend="glsl")` (`shaderkit.runtime.backend`)."""

    name, target, title = "glsl", "glsl330", "OpenGL"
    stages = ("vertex", "fragment")
    unavailable = GlUnavailable
    cache_kinds = ("program", "target", "input", "buffer", "texture")
    fork_why = "the driver's threads don't survive a fork"  # seen: the child's first upload hangs

    def serial(self, fn: Callable[..., T], *args: Any) -> T:
        return _on_gl(fn, *args)

    def state(self) -> _Gl:
        return _GL

    def new_state(self) -> _Gl:
        global _GL
        _GL = _Gl()
        _GL.owners.on_dead = lambda: _OWNER.post(_GL.drain)
        return _GL

    def start(self) -> None:
        _GL.context()

    def device_line(self) -> str:
        info = _GL.context().info
        return f"OpenGL: {info['GL_RENDERER']} / {info['GL_VERSION']}"

    def device_limits(self) -> DeviceLimits:
        """A texture, a render target and its viewport share one per-side bound here."""
        info = _GL.context().info
        side = min(int(info["GL_MAX_TEXTURE_SIZE"]), int(info["GL_MAX_RENDERBUFFER_SIZE"]),
                   *(int(d) for d in info["GL_MAX_VIEWPORT_DIMS"]))
        return DeviceLimits("glsl", self.device_line(), side)

    def stage_refusal(self, stage: str) -> str | None:
        if stage == "compute":
            return "glsl330 has no compute stage; compute entries run on NumPy and WebGPU"
        return None

    def run_prepared(self, program: ir.Program, prep: Prepared, lim: DeviceLimits) -> dict[str, np.ndarray]:
        entry = prep.iface.entry.name
        if prep.iface.entry.stage is ir.Stage.VERTEX:
            return run_lanes_batched(prep, lim.batch_lanes(), lambda p: _run_vertex(program, entry, p))
        return run_fragment_tiled(prep, lim.tile_side(), lambda p: _run_fragment(program, entry, p))

    def after_failure(self) -> None:
        if _GL.ctx is not None:
            _GL.ctx.clear_errors()  # a failed call's GL error must not be reported by the next run

    def extra_stats(self) -> dict[str, int]:
        return {"emitted": len(_GL.emitted)}


BACKEND = GlBackend()
_OWNER = OwnerThread("shaderkit-gl", on_fork=BACKEND.after_fork)
_GL.owners.on_dead = lambda: _OWNER.post(_GL.drain)


@functools.cache
def _egl() -> Any:
    """libEGL (the one moderngl's EGL backend loaded) with the few entry points used here."""
    lib = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
    vp = ctypes.c_void_p
    for name, res, args in (("eglGetProcAddress", vp, [ctypes.c_char_p]), ("eglGetCurrentDisplay", vp, []),
                            ("eglGetCurrentSurface", vp, [ctypes.c_int]), ("eglGetCurrentContext", vp, []),
                            ("eglMakeCurrent", ctypes.c_uint, [vp, vp, vp, vp])):
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    return lib


def gl_proc(name: str, proto: Any) -> Any:
    """A GL entry point moderngl does not wrap (`glSamplerParameteri` for mirrored repeat,
    `glTexImage2D` per mip level, `glIs*`), through eglGetProcAddress, typed by `proto`
    (a `ctypes.CFUNCTYPE`). Callers keep what they look up."""
    addr = _egl().eglGetProcAddress(name.encode())
    if not addr:
        raise GlUnavailable(f"eglGetProcAddress found no {name}")
    return proto(addr)


@contextlib.contextmanager
def preserve_current_context() -> Iterator[None]:
    """The calling thread's current EGL display, draw / read surfaces and context, as they were
    on entry, current again on exit (also when nothing was current: then nothing is). For code
    that must make its own context current on the caller's thread (the renderer): moderngl's
    `with ctx:` leaves *no* context current on exit, and creating a context makes it current."""
    egl = _egl()
    saved = (egl.eglGetCurrentDisplay(), egl.eglGetCurrentSurface(_EGL_DRAW),
             egl.eglGetCurrentSurface(_EGL_READ), egl.eglGetCurrentContext())
    try:
        yield
    finally:
        now = (egl.eglGetCurrentDisplay(), egl.eglGetCurrentSurface(_EGL_DRAW),
               egl.eglGetCurrentSurface(_EGL_READ), egl.eglGetCurrentContext())
        if now != saved:
            if saved[3]:
                egl.eglMakeCurrent(*saved)
            elif now[0]:
                egl.eglMakeCurrent(now[0], None, None, None)  # nothing was current: release ours


def available() -> bool:
    return BACKEND.available()


def unavailable_reason() -> str | None:
    """None when a GL context can be made, else why not (for skips)."""
    return BACKEND.unavailable_reason()


def describe() -> str:
    """What runs the GLSL here, e.g. 'OpenGL: llvmpipe (LLVM 15.0.6, 256 bits) / 4.5 (Core
    Profile) Mesa 22.3.6'."""
    return BACKEND.describe()


def limits() -> DeviceLimits:
    """The driver's size limits (`shaderkit.runtime.limits`): a texture, a render target and
    its viewport share one per-side bound here."""
    return BACKEND.limits()


def set_cache_limit(nbytes: int) -> int:
    """Bound what the GL runtime keeps between runs to `nbytes` (enforced at once and at the
    end of every run, least recently used first); returns the previous limit."""
    return BACKEND.set_cache_limit(nbytes)


def cache_stats() -> dict[str, int]:
    """What the GL runtime holds now: entries by kind (`program`, `target`, `input`, `buffer`,
    `texture`), `bytes` (as counted), `limit`, `effects` (programs with a live token) and
    `emitted` (emitted code kept per program)."""
    return BACKEND.cache_stats()


def _gl_object_exists(kind: str, glo: int) -> bool:
    """The driver's answer (glIsProgram / glIsFramebuffer / glIsTexture / glIsBuffer): whether
    a GL object name is still alive. For tests of the release rules."""
    proto = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)
    name = {"program": "glIsProgram", "framebuffer": "glIsFramebuffer", "texture": "glIsTexture",
            "buffer": "glIsBuffer", "vertex_array": "glIsVertexArray"}[kind]
    return bool(_on_gl(lambda: _GL.proc(name, proto)(glo)))


# ---------------------------------------------------------------------------------------------
# Driver messages -> DSL lines

# Mesa: `0:12(5): error: ...`; NVIDIA: `0(12) : error C1008: ...`; others `ERROR: 0:12: ...`.
_DRIVER_LINE = re.compile(
    r"^\s*(?:ERROR:\s*)?\d+[:(](?P<line>\d+)\)?(?:\((?P<col>\d+)\))?\s*:\s*(?P<sev>error|warning)?[^:]*:?\s*(?P<msg>.*)$",
    re.IGNORECASE,
)


def driver_diagnostics(message: str, emitted: Emitted, what: str) -> list[Diagnostic]:
    """The driver's compile/link log as diagnostics at the DSL lines `emitted` maps to."""
    diags: list[Diagnostic] = []
    fallback = next((s for s in emitted.source_map if s is not None), None)
    for raw in message.splitlines():
        m = _DRIVER_LINE.match(raw)
        if m is None or (m.group("sev") or "error").lower() != "error":
            continue
        line = int(m.group("line"))
        span = emitted.span_of_line(line) or fallback or NO_SPAN
        diags.append(Diagnostic(DRIVER_CODE, f"OpenGL driver: {m.group('msg').strip()}", span,
                                notes=[f"{what}, emitted line {line}: {_line_text(emitted, line)}"]))
    if not diags:
        text = " ".join(message.split())
        diags.append(Diagnostic(DRIVER_CODE, f"OpenGL driver: {text}", fallback or NO_SPAN, notes=[what]))
    return diags


def _line_text(emitted: Emitted, line: int) -> str:
    lines = emitted.text.splitlines()
    return lines[line - 1].strip() if 1 <= line <= len(lines) else "?"


class _Prog:
    """A linked program and its attribute-less vertex array (made on first use)."""

    def __init__(self, prog: Any) -> None:
        self.prog, self.vao = prog, None

    def empty_vao(self) -> Any:
        if self.vao is None:
            self.vao = _GL.context().vertex_array(self.prog, [])
        return self.vao

    def release(self) -> None:
        if self.vao is not None:
            self.vao.release()
        self.prog.release()


def _release(obj: Any) -> None:
    obj.release()


def _release_all(objs: tuple[Any, ...]) -> None:
    for o in objs:
        o.release()


def _program(owner: int, emitted: Emitted, fragment: str | None, varyings: tuple[str, ...], what: str) -> _Prog:
    key = ("program", emitted.text, fragment, varyings)
    hit = _GL.cache.get(key, owner)
    if hit is not None:
        return hit
    ctx = _GL.context()
    import moderngl

    try:
        if fragment is None:
            prog = ctx.program(vertex_shader=emitted.text, varyings=list(varyings))
        else:
            prog = ctx.program(vertex_shader=_FULLSCREEN_VS, fragment_shader=fragment)
    except moderngl.Error as exc:
        raise ShaderkitError(driver_diagnostics(str(exc), emitted, what)) from None
    return _GL.cache.put(key, _Prog(prog), PROGRAM_BYTES, _Prog.release, "program", owner)


# ---------------------------------------------------------------------------------------------
# Resources


def _texture(image: np.ndarray) -> Any:
    """An RGBA32F texture holding `mip_chain(image)` (every level uploaded, none generated)."""
    data = rgba(image)
    key = ("texture", data.shape, hashlib.blake2b(data.tobytes(), digest_size=16).digest())
    tex = _GL.cache.get(key)
    if tex is not None:
        return tex
    ctx = _GL.context()
    levels = mip_chain(data)
    h, w = data.shape[:2]
    tex = ctx.texture((w, h), 4, levels[0].tobytes(), dtype="f4")
    try:
        if len(levels) > 1:
            tex.build_mipmaps()  # allocates every level; each is overwritten with our own below
            for k, lvl in enumerate(levels[1:], start=1):
                tex.write(lvl.tobytes(), level=k)
    except BaseException:
        tex.release()
        raise
    return _GL.cache.put(key, tex, sum(lvl.nbytes for lvl in levels), _release, "texture")


def _sampler(filt: str, wrap: str) -> Any:
    s = _GL.samplers.get((filt, wrap))
    if s is not None:
        return s
    import moderngl

    ctx = _GL.context()
    f = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR) if filt == "linear" else (
        moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
    s = ctx.sampler(filter=f, repeat_x=wrap == "repeat", repeat_y=wrap == "repeat")
    if wrap == "mirror":
        for pname in (_GL_TEXTURE_WRAP_S, _GL_TEXTURE_WRAP_T):
            _GL.sampler_parameteri(s._glo, pname, _GL_MIRRORED_REPEAT)
    _GL.samplers[(filt, wrap)] = s
    return s


def _buffer(key: tuple, data: bytes) -> Any:
    """A cached buffer holding `data` (replaced when the size changes). The old one leaves the
    cache before the new one is made, so a failure can't leave a released buffer cached."""
    key = ("buffer",) + key
    buf = _GL.cache.get(key)
    if buf is not None and buf.size == len(data):
        buf.write(data)
        return buf
    _GL.cache.discard(key)
    return _GL.cache.put(key, _GL.context().buffer(data), len(data), _release, "buffer")


def _bind_resources(prog: Any, prep: Prepared, program: ir.Program, blocks: dict[str, str],
                    samplers: dict[str, str]) -> None:
    for name, values in prep.uniforms.items():
        b = program.uniform_block(name)
        glsl = blocks.get(name)
        member = prog.get(glsl, None) if glsl else None
        if member is None:
            continue  # declared but optimised away by the driver
        member.binding = b.binding
        _buffer(("ubo", b.binding), pack_block(b, values, "std140")).bind_to_uniform_block(b.binding)
    for name, image in prep.textures.items():
        t = program.texture(name)
        member = prog.get(samplers.get(name, ""), None)
        if member is None:
            continue
        member.value = t.unit
        _texture(image).use(t.unit)
        _sampler(t.filter, t.wrap).use(t.unit)


def _scratch_target() -> None:
    """Transform feedback still draws: EGL's surfaceless context has no default framebuffer,
    so a 1x1 one is bound (else GL_INVALID_FRAMEBUFFER_OPERATION and nothing is captured)."""
    ctx = _GL.context()
    if _GL.scratch is None:
        _GL.scratch = ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1), 4, dtype="f4")])
    _GL.scratch.use()


# ---------------------------------------------------------------------------------------------
# Stages

_FMT = {"float": "f", "int": "i", "uint": "u"}
_NP = {"float": np.float32, "int": np.int32, "uint": np.uint32}


def _run_vertex(program: ir.Program, entry: str, prep: Prepared) -> dict[str, np.ndarray]:
    import moderngl

    ctx = _GL.context()
    owner = _GL.owners.token(program)
    emitted = _GL.cached(program, entry, False, lambda: emit_glsl(program, entry, "glsl330"))
    outs, attrs, blocks = _GL.cached(program, entry + "#vary", False, lambda: vertex_varyings(program, entry))
    _, samplers = _GL.cached(program, entry + "#names", False, lambda: glsl_resource_names(program, entry))
    p = _program(owner, emitted, None, tuple(v for _, v in outs), f"{entry} (glsl330 vertex shader)")
    prog = p.prog
    _bind_resources(prog, prep, program, blocks, samplers)
    n = prep.n
    content = []
    for fname, spec in prep.iface.inputs.items():
        glsl = attrs.get(fname)
        if glsl is None or prog.get(glsl, None) is None:
            continue  # unused attribute, removed by the driver
        arr = prep.inputs[fname]
        k = int(np.prod(spec["shape"])) if spec["shape"] else 1
        buf = _buffer(("attr", fname, arr.dtype.str), np.ascontiguousarray(arr).tobytes())
        content.append((buf, f"{k}{_FMT[spec['kind']]}", glsl))
    out_specs = [(f, prep.iface.outputs[f]) for f, _ in outs]
    dtype = np.dtype([(f, _NP[s["kind"]], (int(np.prod(s["shape"])) if s["shape"] else 1,)) for f, s in out_specs])
    out_buf = _buffer(("tfb",), bytes(dtype.itemsize * n))  # one, resized: not one per size
    vao = ctx.vertex_array(prog, content) if content else p.empty_vao()
    try:
        _scratch_target()
        vao.transform(out_buf, mode=moderngl.POINTS, vertices=n)
    finally:
        if content:
            vao.release()  # its own, per run: released on failure too
    rec = np.frombuffer(out_buf.read(), dtype=dtype, count=n)
    return {f: prep.shape_output(f, np.ascontiguousarray(rec[f]).reshape((n, -1))) for f, _ in out_specs}


def _target(h: int, w: int) -> tuple[Any, Any, Any]:
    key = ("target", h, w)
    t = _GL.cache.get(key)
    if t is None:
        ctx = _GL.context()
        color = ctx.texture((w, h), 4, dtype="f4")
        alive = ctx.texture((w, h), 1, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[color, alive])
        t = _GL.cache.put(key, (fbo, color, alive), h * w * 20, _release_all, "target")
    return t


def _input_texture(slot: int, kind: Kind, h: int, w: int, data: np.ndarray) -> Any:
    key = ("input", slot, kind, h, w)
    tex = _GL.cache.get(key)
    dt = {Kind.FLOAT: "f4", Kind.INT: "i4", Kind.UINT: "u4"}[kind]
    if tex is None:
        import moderngl

        tex = _GL.context().texture((w, h), 4, dtype=dt)
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)  # integer textures are incomplete otherwise
        _GL.cache.put(key, tex, h * w * 16, _release, "input")
    tex.write(data.tobytes())
    return tex


def _pad4(a: np.ndarray, n: int, dtype: type) -> np.ndarray:
    flat = a.reshape(n, -1)
    if flat.shape[1] == 4:
        return np.ascontiguousarray(flat, dtype)
    out = np.zeros((n, 4), dtype)
    out[:, : flat.shape[1]] = flat
    return out


def _run_fragment(program: ir.Program, entry: str, prep: Prepared) -> dict[str, np.ndarray]:
    import moderngl

    ctx = _GL.context()
    owner = _GL.owners.token(program)
    explicit = any(f.get("builtin") == "position" and k in prep.inputs for k, f in prep.iface.inputs.items())
    harness: FragmentHarness = _GL.cached(program, entry, explicit,
                                          lambda: emit_fragment_harness(program, entry, explicit))
    p = _program(owner, harness.emitted, harness.emitted.text, (), f"{entry} (glsl330 fragment harness)")
    prog = p.prog
    _bind_resources(prog, prep, program, harness.blocks, harness.textures)
    h, w = prep.padded_target  # even: every 2x2 quad lies inside the target
    n = h * w
    unit = max((t.unit for t in program.textures), default=-1) + 1
    ctx.clear_samplers(unit, unit + len(harness.inputs))  # texelFetch units: no sampler objects
    for i, hi in enumerate(harness.inputs):
        member = prog.get(hi.sampler, None)
        if member is None:
            continue  # a Varyings field the entry never reads
        data = _pad4(prep.padded_input(hi.field), n, {Kind.FLOAT: np.float32, Kind.INT: np.int32,
                                                        Kind.UINT: np.uint32}[hi.kind])
        _input_texture(i, hi.kind, h, w, data).use(unit + i)
        member.value = unit + i
    fbo, color, alive = _target(h, w)
    fbo.use()
    fbo.viewport = (0, 0, w, h)
    fbo.clear(0.0, 0.0, 0.0, 0.0)
    ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST | moderngl.CULL_FACE)
    p.empty_vao().render(moderngl.TRIANGLES, vertices=3)
    # row 0 of the read is window y = 0, the lanes' row 0 (the contract's convention)
    col = np.frombuffer(fbo.read(components=4, attachment=0, dtype="f4"), np.float32).reshape(n, 4)
    out = {"color": prep.shape_output("color", prep.crop(col).copy())}
    if prep.iface.discards:
        flag = np.frombuffer(fbo.read(components=1, attachment=1, dtype="f4"), np.float32)
        out["discarded"] = prep.shape_output("discarded", prep.crop(flag) == 0.0)
    return out


def run_gl(
    program: Any,
    entry: str,
    inputs: Mapping[str, Any] | None = None,
    uniforms: Mapping[str, Any] | None = None,
    textures: Mapping[str, Any] | None = None,
    grid: tuple[int, ...] | None = None,
) -> dict[str, np.ndarray]:
    """Run `entry` of `program` (an IR `Program`, or an `Effect`) on OpenGL; the arguments and
    the result are exactly `run_numpy`'s. Raises `ShaderInputError` for bad arguments,
    `ShaderkitError` when the driver rejects the shader, `GlUnavailable` without a context or
    for compute entries. Safe from any thread (the work runs on the GL thread; see the module
    docstring); the caller's own current GL context is left as it was. The call order is
    `DeviceBackend.run`'s (arguments, limits, empty runs, then the driver)."""
    return BACKEND.run(program, entry, inputs, uniforms, textures, grid)
