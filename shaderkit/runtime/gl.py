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

One context per process, created on first use; programs, textures, samplers, framebuffers and
input textures are cached and reused, so a repeated call costs uploads, one draw and a read.
The inputs/outputs contract is the NumPy runner's (see `shaderkit.runtime.inputs`).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import hashlib
import re
import weakref
from collections import OrderedDict
from collections.abc import Iterator, Mapping
from typing import Any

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
from shaderkit.runtime.inputs import Prepared, prepare, rgba
from shaderkit.runtime.limits import DeviceLimits, check_textures, texture_sizes
from shaderkit.runtime.textures import mip_chain
from shaderkit.runtime.tiling import run_fragment_tiled, run_lanes_batched
from shaderkit.runtime.uniforms import pack_block

__all__ = ["GlUnavailable", "available", "describe", "driver_diagnostics", "limits", "run_gl", "unavailable_reason"]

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
_TEXTURE_CACHE = 32  # uploaded images kept (by content)


class GlUnavailable(RuntimeError):
    """No OpenGL context (moderngl or EGL missing), or the stage can't run on GL."""


class _Gl:
    """The process's context and everything cached on it."""

    def __init__(self) -> None:
        self.ctx: Any = None
        self.error: str | None = None
        self.programs: dict[tuple, Any] = {}
        self.textures: OrderedDict[tuple, Any] = OrderedDict()
        self.samplers: dict[tuple[str, str], Any] = {}
        self.targets: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        self.inputs: dict[tuple, Any] = {}
        self.buffers: dict[tuple, Any] = {}
        self.empty_vao: dict[int, Any] = {}
        self.scratch: Any = None
        self._sampler_parameteri: Any = None
        # per-Program caches (IR Programs are unhashable dataclasses: keyed by id, with a
        # weakref so a recycled id is never mistaken for the old program)
        self.emitted: dict[tuple[int, str, bool], tuple[weakref.ref, Any]] = {}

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
            self.ctx = None
            raise GlUnavailable(self.error)
        return self.ctx

    # -- raw GL for what moderngl does not expose (mirrored repeat)

    def sampler_parameteri(self, glo: int, pname: int, value: int) -> None:
        if self._sampler_parameteri is None:
            addr = _egl().eglGetProcAddress(b"glSamplerParameteri")
            if not addr:
                raise GlUnavailable("eglGetProcAddress found no glSamplerParameteri")
            proto = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int)
            self._sampler_parameteri = proto(addr)
        self._sampler_parameteri(glo, pname, value)

    @contextlib.contextmanager
    def current(self) -> Iterator[Any]:
        """This context made current for the block; whatever EGL context was current before
        (another moderngl context used without `with`) is current again afterwards."""
        ctx = self.context()
        egl = _egl()
        saved = (egl.eglGetCurrentDisplay(), egl.eglGetCurrentSurface(_EGL_DRAW),
                 egl.eglGetCurrentSurface(_EGL_READ), egl.eglGetCurrentContext())
        try:
            with ctx:
                yield ctx
        finally:
            if saved[3] and saved[3] != egl.eglGetCurrentContext():
                egl.eglMakeCurrent(*saved)

    def cached(self, program: ir.Program, key: str, flag: bool, make: Any) -> Any:
        k = (id(program), key, flag)
        hit = self.emitted.get(k)
        if hit is not None and hit[0]() is program:
            return hit[1]
        value = make()
        if len(self.emitted) > 512:  # forget what belonged to programs that are gone
            self.emitted = {key: v for key, v in self.emitted.items() if v[0]() is not None}
        self.emitted[k] = (weakref.ref(program), value)
        return value


_GL = _Gl()
_EGL_DRAW, _EGL_READ = 0x3059, 0x305A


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


def available() -> bool:
    return unavailable_reason() is None


def unavailable_reason() -> str | None:
    """None when a GL context can be made, else why not (for skips)."""
    try:
        _GL.context()
    except GlUnavailable as exc:
        return str(exc)
    return None


def describe() -> str:
    """What runs the GLSL here, e.g. 'OpenGL: llvmpipe (LLVM 15.0.6, 256 bits) / 4.5 (Core
    Profile) Mesa 22.3.6'."""
    with _GL.current() as ctx:
        info = ctx.info
    return f"OpenGL: {info['GL_RENDERER']} / {info['GL_VERSION']}"


@functools.cache
def limits() -> DeviceLimits:
    """The driver's size limits (`shaderkit.runtime.limits`): a texture, a render target and
    its viewport share one per-side bound here."""
    with _GL.current() as ctx:
        info = ctx.info
    side = min(int(info["GL_MAX_TEXTURE_SIZE"]), int(info["GL_MAX_RENDERBUFFER_SIZE"]),
               *(int(d) for d in info["GL_MAX_VIEWPORT_DIMS"]))
    return DeviceLimits("glsl", describe(), side)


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


def _program(emitted: Emitted, fragment: str | None, varyings: tuple[str, ...], what: str) -> Any:
    key = (emitted.text, fragment, varyings)
    prog = _GL.programs.get(key)
    if prog is not None:
        return prog
    ctx = _GL.context()
    import moderngl

    try:
        if fragment is None:
            prog = ctx.program(vertex_shader=emitted.text, varyings=list(varyings))
        else:
            prog = ctx.program(vertex_shader=_FULLSCREEN_VS, fragment_shader=fragment)
    except moderngl.Error as exc:
        raise ShaderkitError(driver_diagnostics(str(exc), emitted, what)) from None
    _GL.programs[key] = prog
    return prog


# ---------------------------------------------------------------------------------------------
# Resources


def _texture(image: np.ndarray) -> Any:
    """An RGBA32F texture holding `mip_chain(image)` (every level uploaded, none generated)."""
    data = rgba(image)
    key = (data.shape, hashlib.blake2b(data.tobytes(), digest_size=16).digest())
    tex = _GL.textures.get(key)
    if tex is not None:
        _GL.textures.move_to_end(key)
        return tex
    ctx = _GL.context()
    levels = mip_chain(data)
    h, w = data.shape[:2]
    tex = ctx.texture((w, h), 4, levels[0].tobytes(), dtype="f4")
    if len(levels) > 1:
        tex.build_mipmaps()  # allocates every level; each is overwritten with our own below
        for k, lvl in enumerate(levels[1:], start=1):
            tex.write(lvl.tobytes(), level=k)
    _GL.textures[key] = tex
    while len(_GL.textures) > _TEXTURE_CACHE:
        _, old = _GL.textures.popitem(last=False)
        old.release()
    return tex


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
    buf = _GL.buffers.get(key)
    if buf is None or buf.size != len(data):
        if buf is not None:
            buf.release()
        buf = _GL.buffers[key] = _GL.context().buffer(data)
    else:
        buf.write(data)
    return buf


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


def _empty_vao(prog: Any) -> Any:
    vao = _GL.empty_vao.get(id(prog))
    if vao is None:
        vao = _GL.empty_vao[id(prog)] = _GL.context().vertex_array(prog, [])
    return vao


# ---------------------------------------------------------------------------------------------
# Stages

_FMT = {"float": "f", "int": "i", "uint": "u"}
_NP = {"float": np.float32, "int": np.int32, "uint": np.uint32}


def _run_vertex(program: ir.Program, entry: str, prep: Prepared) -> dict[str, np.ndarray]:
    import moderngl

    ctx = _GL.context()
    emitted = _GL.cached(program, entry, False, lambda: emit_glsl(program, entry, "glsl330"))
    outs, attrs, blocks = _GL.cached(program, entry + "#vary", False, lambda: vertex_varyings(program, entry))
    _, samplers = _GL.cached(program, entry + "#names", False, lambda: glsl_resource_names(program, entry))
    prog = _program(emitted, None, tuple(v for _, v in outs), f"{entry} (glsl330 vertex shader)")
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
    out_buf = _buffer(("tfb", dtype.itemsize * n), bytes(dtype.itemsize * n))
    vao = ctx.vertex_array(prog, content) if content else _empty_vao(prog)
    _scratch_target()
    vao.transform(out_buf, mode=moderngl.POINTS, vertices=n)
    if content:
        vao.release()
    rec = np.frombuffer(out_buf.read(), dtype=dtype, count=n)
    return {f: prep.shape_output(f, np.ascontiguousarray(rec[f]).reshape((n, -1))) for f, _ in out_specs}


def _target(h: int, w: int) -> tuple[Any, Any, Any]:
    t = _GL.targets.get((h, w))
    if t is None:
        ctx = _GL.context()
        color = ctx.texture((w, h), 4, dtype="f4")
        alive = ctx.texture((w, h), 1, dtype="f4")
        t = _GL.targets[(h, w)] = (ctx.framebuffer(color_attachments=[color, alive]), color, alive)
    return t


def _input_texture(slot: int, kind: Kind, h: int, w: int, data: np.ndarray) -> Any:
    key = (slot, kind, h, w)
    tex = _GL.inputs.get(key)
    dt = {Kind.FLOAT: "f4", Kind.INT: "i4", Kind.UINT: "u4"}[kind]
    if tex is None:
        import moderngl

        tex = _GL.context().texture((w, h), 4, dtype=dt)
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)  # integer textures are incomplete otherwise
        _GL.inputs[key] = tex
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
    explicit = any(f.get("builtin") == "position" and k in prep.inputs for k, f in prep.iface.inputs.items())
    harness: FragmentHarness = _GL.cached(program, entry, explicit,
                                          lambda: emit_fragment_harness(program, entry, explicit))
    prog = _program(harness.emitted, harness.emitted.text, (), f"{entry} (glsl330 fragment harness)")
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
    _empty_vao(prog).render(moderngl.TRIANGLES, vertices=3)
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
    for compute entries."""
    program = getattr(program, "program", program)
    prep = prepare(program, entry, inputs, uniforms, textures, grid)
    stage = prep.iface.entry.stage
    if stage is ir.Stage.COMPUTE:
        raise GlUnavailable("glsl330 has no compute stage; compute entries run on NumPy and WebGPU")
    # Made current around each run: another moderngl context in the process (a renderer's, a
    # test's) takes over the thread's current context when it is created or entered.
    lim = limits()  # textures over the driver's size are refused, larger targets tiled
    check_textures(texture_sizes(prep.textures), lim)
    with _GL.current():
        if stage is ir.Stage.VERTEX:
            return run_lanes_batched(prep, lim.batch_lanes(), lambda p: _run_vertex(program, entry, p))
        return run_fragment_tiled(prep, lim.tile_side(), lambda p: _run_fragment(program, entry, p))

